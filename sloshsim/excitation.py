"""Prescribed lateral tank motion y_T(t) along the excitation axis (paper's y).

Every excitation gives the tank displacement, velocity and acceleration at any
time (scalar or array), in m, m/s and m/s².  The slosh mass feels the inertial
force −m_s ÿ_T in the tank frame (docs/model.md §2).  Engines call only
:meth:`Excitation.acceleration`; the other two are for plots, renders and the
force reported on the tank.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeAlias, overload

import numpy as np
import numpy.typing as npt

from . import _validate as v
from ._typing import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .liquid import LiquidModel
    from .model import BauerModel
    from .pendulum import PendulumModel

__all__ = ["Excitation", "Harmonic", "Chirp", "Prescribed", "Still", "as_excitation"]

#: Times given as an array (or a list of them): the excitation's values come back
#: as a float64 array of the same shape.  (A 0-d array comes back as a float,
#: which the overloads cannot tell from an array.)
ArrayTimes: TypeAlias = npt.NDArray[Any] | Sequence[float]


class Excitation:
    """Base class.  To write a new excitation:

    1. implement ``displacement(t)``, ``velocity(t)`` and ``acceleration(t)``,
       each vectorized over ``t`` (s) and returning floats for scalar ``t``;
    2. set ``max_frequency`` (rad/s), the highest circular frequency it
       contains: engines use it to choose output sampling;
    3. implement ``to_dict()`` returning a JSON-able dict with a ``"type"`` key
       so that a saved trajectory can name the excitation it came from;
    4. optionally set ``breakpoints`` (s), the times where the acceleration or one
       of its derivatives jumps (the knots of a piecewise polynomial, the ends of a
       window): the reference engines restart their integration there, so that no
       step straddles a corner, whose error the step control cannot see.
    """

    if TYPE_CHECKING:
        # Read-only to the type checker (engines only read them): a subclass may make them
        # properties, dataclass fields or attributes it declares (``max_frequency: float``).
        @property
        def max_frequency(self) -> float: ...
        @property
        def breakpoints(self) -> tuple[float, ...]: ...
    else:
        max_frequency: float = 0.0
        breakpoints: tuple[float, ...] = ()

    @overload
    def displacement(self, t: float) -> float: ...
    @overload
    def displacement(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def displacement(self, t: ArrayLike) -> float | FloatArray: ...
    def displacement(self, t: ArrayLike) -> float | FloatArray:  # pragma: no cover - interface
        raise NotImplementedError

    @overload
    def velocity(self, t: float) -> float: ...
    @overload
    def velocity(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def velocity(self, t: ArrayLike) -> float | FloatArray: ...
    def velocity(self, t: ArrayLike) -> float | FloatArray:  # pragma: no cover - interface
        raise NotImplementedError

    @overload
    def acceleration(self, t: float) -> float: ...
    @overload
    def acceleration(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def acceleration(self, t: ArrayLike) -> float | FloatArray: ...
    def acceleration(self, t: ArrayLike) -> float | FloatArray:  # pragma: no cover - interface
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:  # pragma: no cover - interface
        raise NotImplementedError


def _out(x: ArrayLike) -> float | FloatArray:
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x


@dataclass(frozen=True)
class Still(Excitation):
    """No tank motion."""

    @property
    def max_frequency(self) -> float:
        return 0.0

    @overload
    def displacement(self, t: float) -> float: ...
    @overload
    def displacement(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def displacement(self, t: ArrayLike) -> float | FloatArray: ...
    def displacement(self, t: ArrayLike) -> float | FloatArray:
        return _out(np.zeros_like(np.asarray(t, dtype=float)))

    velocity = displacement
    acceleration = displacement

    def to_dict(self) -> dict[str, Any]:
        return {"type": "Still"}


@dataclass(frozen=True)
class Harmonic(Excitation):
    """y_T(t) = y0 cos Ωt.

    Parameters
    ----------
    amplitude : float
        y0, m (>= 0).
    frequency : float
        Ω, rad/s (> 0).  Use :meth:`from_hz` or :meth:`from_ratio` for Hz or ν.
    """

    amplitude: float
    frequency: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", v.nonnegative("amplitude", self.amplitude))
        object.__setattr__(self, "frequency", v.positive("frequency", self.frequency))

    @classmethod
    def from_hz(cls, amplitude: float, hz: float) -> Harmonic:
        return cls(amplitude, 2.0 * math.pi * v.positive("frequency (Hz)", hz))

    @classmethod
    def from_ratio(cls, model: BauerModel | LiquidModel | PendulumModel, nu: float, forcing: float) -> Harmonic:
        """ν = Ω/ω_s and f = y0/a for ``model``."""
        nu = v.positive("nu", nu)
        forcing = v.nonnegative("forcing", forcing)
        return cls(forcing * model.radius, nu * model.omega)

    @property
    def max_frequency(self) -> float:
        return self.frequency

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.frequency

    @overload
    def displacement(self, t: float) -> float: ...
    @overload
    def displacement(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def displacement(self, t: ArrayLike) -> float | FloatArray: ...
    def displacement(self, t: ArrayLike) -> float | FloatArray:
        return _out(self.amplitude * np.cos(self.frequency * np.asarray(t, dtype=float)))

    @overload
    def velocity(self, t: float) -> float: ...
    @overload
    def velocity(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def velocity(self, t: ArrayLike) -> float | FloatArray: ...
    def velocity(self, t: ArrayLike) -> float | FloatArray:
        return _out(-self.amplitude * self.frequency * np.sin(self.frequency * np.asarray(t, dtype=float)))

    @overload
    def acceleration(self, t: float) -> float: ...
    @overload
    def acceleration(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def acceleration(self, t: ArrayLike) -> float | FloatArray: ...
    def acceleration(self, t: ArrayLike) -> float | FloatArray:
        return _out(-self.amplitude * self.frequency**2 * np.cos(self.frequency * np.asarray(t, dtype=float)))

    def to_dict(self) -> dict[str, Any]:
        return {"type": "Harmonic", "amplitude": self.amplitude, "frequency": self.frequency}


@dataclass(frozen=True)
class Chirp(Excitation):
    """Linear frequency sweep y_T(t) = y0 cos φ(t), then the end frequency held.

    The instantaneous frequency ω(t) = φ'(t) is the linear sweep from
    ``start_frequency`` Ω0 at t = 0 to ``end_frequency`` Ω1 at t =
    ``sweep_time`` T (rad/s, s; rate r = (Ω1 − Ω0)/T, negative for a
    down-sweep), held at Ω1 after it: min/max(Ω0 + r t, Ω1).  Ω0 and Ω1 bound
    it for any duration.  So that y_T, ẏ_T and ÿ_T = −y0 (ω² cos φ + ω' sin φ)
    stay continuous, the corner of that profile at T is rounded by a parabola
    over the blend τ = min(2π/Ω1, T) (one period of the end frequency) centred
    on T, where the rate falls linearly from r to zero:

        ω = Ω0 + r t                           t ≤ t1 = T − τ/2,
        ω = ω(t1) + r (s − s²/2τ), s = t − t1,  t1 < t < t2 = T + τ/2,
        ω = Ω1                                 t ≥ t2   (ω(t2) = Ω0 + r T).
    """

    amplitude: float
    start_frequency: float
    end_frequency: float
    sweep_time: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", v.nonnegative("amplitude", self.amplitude))
        object.__setattr__(self, "start_frequency", v.positive("start_frequency", self.start_frequency))
        object.__setattr__(self, "end_frequency", v.positive("end_frequency", self.end_frequency))
        object.__setattr__(self, "sweep_time", v.positive("sweep_time", self.sweep_time))

    @property
    def rate(self) -> float:
        """dΩ/dt of the linear part, rad/s²."""
        return (self.end_frequency - self.start_frequency) / self.sweep_time

    @property
    def blend(self) -> float:
        """τ, s: length of the rounded corner centred on ``sweep_time``."""
        return min(2.0 * math.pi / self.end_frequency, self.sweep_time)

    @property
    def max_frequency(self) -> float:
        return max(self.start_frequency, self.end_frequency)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The ends of the rounded corner, T ∓ τ/2 (where ω'' jumps, and so does the jerk)."""
        t1 = self.sweep_time - 0.5 * self.blend
        return tuple(t for t in (t1, t1 + self.blend) if t > 0.0)

    def _phase_frequency_rate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """φ, ω = φ' and ω' at times ``t`` (arrays)."""
        t = np.asarray(t, dtype=float)
        w0, r, tau = self.start_frequency, self.rate, self.blend
        t1 = self.sweep_time - 0.5 * tau
        w1 = w0 + r * t1
        ph1 = w0 * t1 + 0.5 * r * t1 * t1
        ph2 = ph1 + w1 * tau + r * tau * tau / 3.0
        s = np.clip(t - t1, 0.0, tau)
        lin = t <= t1
        hold = t >= t1 + tau
        ph = np.where(
            lin,
            w0 * t + 0.5 * r * t * t,
            np.where(
                hold, ph2 + self.end_frequency * (t - t1 - tau), ph1 + w1 * s + r * (0.5 * s * s - s**3 / (6.0 * tau))
            ),
        )
        w = np.where(lin, w0 + r * t, np.where(hold, self.end_frequency, w1 + r * (s - 0.5 * s * s / tau)))
        dw = np.where(lin, r, np.where(hold, 0.0, r * (1.0 - s / tau)))
        return ph, w, dw

    @overload
    def instantaneous_frequency(self, t: float) -> float: ...
    @overload
    def instantaneous_frequency(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def instantaneous_frequency(self, t: ArrayLike) -> float | FloatArray: ...
    def instantaneous_frequency(self, t: ArrayLike) -> float | FloatArray:
        """ω(t) = φ'(t), rad/s."""
        return _out(self._phase_frequency_rate(t)[1])

    def _phase(self, t: ArrayLike) -> FloatArray:
        return self._phase_frequency_rate(t)[0]

    @overload
    def displacement(self, t: float) -> float: ...
    @overload
    def displacement(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def displacement(self, t: ArrayLike) -> float | FloatArray: ...
    def displacement(self, t: ArrayLike) -> float | FloatArray:
        return _out(self.amplitude * np.cos(self._phase(t)))

    @overload
    def velocity(self, t: float) -> float: ...
    @overload
    def velocity(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def velocity(self, t: ArrayLike) -> float | FloatArray: ...
    def velocity(self, t: ArrayLike) -> float | FloatArray:
        ph, w, _ = self._phase_frequency_rate(t)
        return _out(-self.amplitude * w * np.sin(ph))

    @overload
    def acceleration(self, t: float) -> float: ...
    @overload
    def acceleration(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def acceleration(self, t: ArrayLike) -> float | FloatArray: ...
    def acceleration(self, t: ArrayLike) -> float | FloatArray:
        ph, w, dw = self._phase_frequency_rate(t)
        return _out(-self.amplitude * (w**2 * np.cos(ph) + dw * np.sin(ph)))

    def motion(self, t: float) -> tuple[float, float, float]:
        """(y_T, ẏ_T, ÿ_T) at one time ``t`` (s) in plain floats, for an engine's inner loop.

        The same function as :meth:`displacement`, :meth:`velocity` and
        :meth:`acceleration` (tested equal), without numpy's per-call cost.
        """
        w0, r, tau = self.start_frequency, self.rate, self.blend
        t1 = self.sweep_time - 0.5 * tau
        if t <= t1:
            w, dw, ph = w0 + r * t, r, w0 * t + 0.5 * r * t * t
        else:
            w1 = w0 + r * t1
            ph1 = w0 * t1 + 0.5 * r * t1 * t1
            s = t - t1
            if s >= tau:
                w, dw = self.end_frequency, 0.0
                ph = ph1 + w1 * tau + r * tau * tau / 3.0 + w * (s - tau)
            else:
                w = w1 + r * (s - 0.5 * s * s / tau)
                dw = r * (1.0 - s / tau)
                ph = ph1 + w1 * s + r * (0.5 * s * s - s * s * s / (6.0 * tau))
        c, sn = math.cos(ph), math.sin(ph)
        y0 = self.amplitude
        return y0 * c, -y0 * w * sn, -y0 * (w * w * c + dw * sn)

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "Chirp",
            "amplitude": self.amplitude,
            "start_frequency": self.start_frequency,
            "end_frequency": self.end_frequency,
            "sweep_time": self.sweep_time,
        }


@dataclass(frozen=True)
class PiecewiseTable:
    """One function of time as a piecewise polynomial: the form the compiled physics evaluates.

    A :class:`Prescribed` whose three functions (acceleration, displacement,
    velocity) each have a ``piecewise()`` method returning one of these — a
    planned move's path, a measured record's spline — runs in the compiled
    MuJoCo plugin; calling the table is what the plugin computes, to the bit.

    Attributes
    ----------
    breaks : tuple of float
        x_0 < … < x_n, s.
    coefficients : tuple of tuples of float
        Per piece i, its polynomial in u = t − x_i, highest power first
        (Horner's rule from 0.0).
    before, after : float
        The value before x_0 and after x_n.
    closed : bool
        True: the pieces hold on [x_0, x_n] (the outside values for t < x_0,
        t > x_n); False: on (x_0, x_n) only (the outside values at the ends too).
    """

    breaks: tuple[float, ...]
    coefficients: tuple[tuple[float, ...], ...]
    before: float
    after: float
    closed: bool

    def __post_init__(self) -> None:
        n = len(self.coefficients)
        if n < 1 or len(self.breaks) != n + 1 or len({len(c) for c in self.coefficients}) != 1:
            raise ValueError(
                f"breaks must be one more than the pieces, all of one degree (got {len(self.breaks)} "
                f"breaks for {n} pieces)"
            )

    def __call__(self, t: float) -> float:
        x = self.breaks
        if self.closed:
            if t < x[0]:
                return self.before
            if t > x[-1]:
                return self.after
        else:
            if t <= x[0]:
                return self.before
            if t >= x[-1]:
                return self.after
        n = len(self.coefficients)
        i = min(max(bisect.bisect_right(x, t) - 1, 0), n - 1)
        u = t - x[i]
        acc = 0.0
        for a in self.coefficients[i]:
            acc = acc * u + a
        return acc

    def numbers(self) -> list[float]:
        """closed, before, after, pieces, coefficients a piece, the breaks, the coefficients (C: ``table_eval``)."""
        out = [float(self.closed), float(self.before), float(self.after)]
        out += [float(len(self.coefficients)), float(len(self.coefficients[0]))]
        out += [float(b) for b in self.breaks]
        out += [float(a) for c in self.coefficients for a in c]
        return out


@dataclass(frozen=True)
class Prescribed(Excitation):
    """A user-given tank acceleration ÿ_T(t) (m/s²), optionally with y_T and ẏ_T.

    ``acceleration`` must accept a float time and return a float; arrays are
    handled by looping when the function is not vectorized.  ``max_frequency``
    (rad/s) sets output sampling; displacement and velocity are reported as NaN
    when not given.  ``breakpoints`` (s) are the times where the acceleration or
    one of its derivatives jumps (a piecewise polynomial's knots); the reference
    engines restart their integration there.
    """

    accel: Callable[[float], float]
    max_frequency: float = 0.0
    disp: Callable[[float], float] | None = None
    vel: Callable[[float], float] | None = None
    name: str = field(default="prescribed")
    breakpoints: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if not callable(self.accel):
            raise ValueError(f"acceleration must be callable (got {self.accel!r})")
        object.__setattr__(self, "max_frequency", v.nonnegative("max_frequency", self.max_frequency))
        try:
            bp = np.asarray(self.breakpoints, dtype=float).ravel()
        except (TypeError, ValueError):
            raise ValueError(f"breakpoints must be a sequence of times in s (got {self.breakpoints!r})") from None
        if not np.all(np.isfinite(bp)):
            raise ValueError(f"breakpoints must be finite times in s (got {self.breakpoints!r})")
        object.__setattr__(self, "breakpoints", tuple(float(b) for b in np.unique(bp)))

    @staticmethod
    def _eval(fn: Callable[[float], float], t: ArrayLike) -> float | FloatArray:
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            return float(fn(float(t)))
        return np.array([float(fn(float(ti))) for ti in t.ravel()]).reshape(t.shape)

    @overload
    def acceleration(self, t: float) -> float: ...
    @overload
    def acceleration(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def acceleration(self, t: ArrayLike) -> float | FloatArray: ...
    def acceleration(self, t: ArrayLike) -> float | FloatArray:
        return self._eval(self.accel, t)

    @overload
    def displacement(self, t: float) -> float: ...
    @overload
    def displacement(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def displacement(self, t: ArrayLike) -> float | FloatArray: ...
    def displacement(self, t: ArrayLike) -> float | FloatArray:
        if self.disp is None:
            return _out(np.full(np.shape(t), np.nan))
        return self._eval(self.disp, t)

    @overload
    def velocity(self, t: float) -> float: ...
    @overload
    def velocity(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def velocity(self, t: ArrayLike) -> float | FloatArray: ...
    def velocity(self, t: ArrayLike) -> float | FloatArray:
        if self.vel is None:
            return _out(np.full(np.shape(t), np.nan))
        return self._eval(self.vel, t)

    def to_dict(self) -> dict[str, Any]:
        return {"type": "Prescribed", "name": self.name, "max_frequency": self.max_frequency}


def as_excitation(excitation: Excitation | None, name: str = "excitation") -> Excitation:
    """``None`` means no tank motion; anything else must be an :class:`Excitation` (``name``: the
    parameter the error names)."""
    if excitation is None:
        return Still()
    if not isinstance(excitation, Excitation):
        raise ValueError(
            f"{name} must be an Excitation (Harmonic, Chirp, Prescribed, Still) or None "
            f"(got {type(excitation).__name__} {excitation!r:.60})"
        )
    return excitation


def excitation_from_dict(d: Mapping[str, Any] | None) -> Excitation | None:
    """Rebuild a saved excitation; a Prescribed one cannot be rebuilt (None)."""
    if not d:
        return None
    kind = d.get("type")
    args = {k: val for k, val in d.items() if k != "type"}
    if kind == "Harmonic":
        return Harmonic(**args)
    if kind == "Chirp":
        return Chirp(**args)
    if kind == "Still":
        return Still()
    return None
