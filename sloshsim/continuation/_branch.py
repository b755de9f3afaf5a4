"""What a continuation returns: branches of periodic orbits, their events, and its error."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from .._typing import ArrayLike, FloatArray

#: Complex float arrays (Floquet multipliers) and boolean masks, beside the shared FloatArray.
ComplexArray: TypeAlias = npt.NDArray[np.complex128]
BoolArray: TypeAlias = npt.NDArray[np.bool_]

#: A multiplier counts as unstable when |μ| > 1 + STABILITY_TOL.  The margin
#: keeps the neutral multipliers of an undamped orbit (|μ| = 1 up to the
#: integration error, ~1e-12) from being read as unstable.
STABILITY_TOL = 1e-7


class ContinuationError(RuntimeError):
    """A corrector or a continuation could not converge.

    Attributes
    ----------
    last_nu : float or None
        ν of the last point reached on the branch (None: not even the start).
    last_state : ndarray (4,) or None
        Physical state of that point.
    """

    def __init__(self, message: str, last_nu: float | None = None, last_state: ArrayLike | None = None) -> None:
        self.last_nu = last_nu
        self.last_state: FloatArray | None = None if last_state is None else np.array(last_state, dtype=float)
        self._message = message
        where = "no point reached" if last_nu is None else f"last point reached ν = {last_nu:.10g}"
        super().__init__(f"{message} ({where})")

    def __reduce__(self) -> tuple[type[ContinuationError], tuple[str, float | None, FloatArray | None]]:
        # regime_map(workers > 1) raises it in a worker process: rebuild it from
        # the original arguments, not from the formatted message.
        return (type(self), (self._message, self.last_nu, self.last_state))


# -- branches, events -----------------------------------------------------------


class BranchKind(str, enum.Enum):
    """Which family a branch of periodic orbits belongs to: planar (ζ ≡ 0) or a swirl direction."""

    PLANAR = "planar"
    ROTARY_POSITIVE = "rotary+"  # clockwise swirl seen from above (η ζ̇ − ζ η̇ > 0)
    ROTARY_NEGATIVE = "rotary-"


class BranchEnd(str, enum.Enum):
    """Why the continuation of a branch stopped (its value says it in words)."""

    RANGE = "left the ν range"
    PLANAR = "returned to the planar branch"
    WALL = "amplitude reached the wall limit"


class EventKind(str, enum.Enum):
    """What happens at a point located on a branch: a fold or a change of stability."""

    FOLD = "fold"  # dν/ds = 0: a jump point of a sweep
    PITCHFORK = "pitchfork"  # planar: out-of-plane multiplier through +1 (rotary branch born)
    PERIOD_DOUBLING = "period doubling"  # a multiplier through −1
    TORUS = "torus"  # a complex pair through |μ| = 1 (Neimark–Sacker)
    STABILITY = "stability change"  # a real multiplier through +1 that is not a fold


@dataclass(frozen=True)
class Event:
    """A located special point of a branch.

    Attributes
    ----------
    kind : EventKind
    nu : float
        ν at the point (located to ~1e-10).
    state0 : ndarray (4,)
        Physical state of the orbit at t = 0 (tank at y_T = +y0).
    index : int
        The event lies between branch points ``index − 1`` and ``index``.
    multipliers : ndarray (4,) complex
        Floquet multipliers at the point.
    """

    kind: EventKind
    nu: float
    state0: FloatArray
    index: int
    multipliers: ComplexArray


@dataclass(frozen=True, eq=False)
class Branch:
    """A continued branch of periodic orbits, ordered by arclength.

    N = number of points.

    Attributes
    ----------
    kind : BranchKind
    forcing : float
        f = y0/a.
    nu : ndarray (n,)
    states : ndarray (n, 4)
        Physical orbit states at t = 0.
    multipliers : ndarray (n, 4) complex
        Floquet multipliers; for planar branches columns 0–1 are the in-plane
        pair and 2–3 the out-of-plane pair.
    stable : ndarray (n,) bool
        All |μ| <= 1 + STABILITY_TOL.
    max_r, max_eta, max_zeta : ndarray (n,)
        max |q|, |η|, |ζ| over the orbit (sampled at the Runge–Kutta stages).
    events : tuple of Event
    end : BranchEnd
        Why the branch stops.
    evaluations : int
        Period-map integrations spent on it.
    """

    kind: BranchKind
    forcing: float
    nu: FloatArray
    states: FloatArray
    multipliers: ComplexArray
    stable: BoolArray
    max_r: FloatArray
    max_eta: FloatArray
    max_zeta: FloatArray
    events: tuple[Event, ...]
    end: BranchEnd
    evaluations: int = 0

    def __len__(self) -> int:
        return len(self.nu)

    def stable_intervals(self) -> list[tuple[float, float]]:
        """ν-intervals [(lo, hi), …] covered by stable orbits of this branch.

        Each maximal run of stable points, closed by the located events that
        bound it, covers [min ν, max ν] of the run (ν is continuous along the
        branch, and inside a run its extrema are at the ends or at folds, which
        are events).
        """
        out: list[tuple[float, float]] = []
        n = len(self.nu)
        ev_by_index: dict[int, list[float]] = {}
        for ev in self.events:
            ev_by_index.setdefault(ev.index, []).append(ev.nu)
        k = 0
        while k < n:
            if not self.stable[k]:
                k += 1
                continue
            j = k
            while j + 1 < n and self.stable[j + 1]:
                j += 1
            vals = list(self.nu[k : j + 1])
            for idx in range(k, j + 2):
                if idx in ev_by_index and (idx != k or k > 0) and (idx != j + 1 or j + 1 < n):
                    vals.extend(ev_by_index[idx])
            out.append((float(min(vals)), float(max(vals))))
            k = j + 1
        return out

    def count_at(self, nu: float) -> int:
        """How many orbits of this branch have frequency ratio ``nu``."""
        x = self.nu - nu
        return int(np.sum(np.sign(x[1:]) != np.sign(x[:-1])))
