"""Input shapers: ZV, ZVD (Singer & Seering 1990) and EI (Singhose, Seering & Singer 1994).

A shaper is a sequence of impulses A_i at times t_i (Σ A_i = 1, A_i > 0); a
command convolved with it, Σ A_i y(t − t_i), reaches the same end point t_n
later.  For a linear oscillator of frequency ω and damping ratio γ the
residual vibration after the shaped command is V(ω, γ) times that of the
unshaped one (each measured at the end of its command), with

    V(ω, γ) = e^(−γω t_n) |Σ_i A_i e^(γω t_i) e^(i ω √(1−γ²) t_i)|

(Singer & Seering's percentage vibration).  ZV makes V = 0 at the design
frequency, ZVD also ∂V/∂ω = 0 there, EI lets V rise to the tolerance V_tol
at the design frequency with exact zeros on either side, which widens the band
of frequencies where V ≤ V_tol.  Several modes: one shaper per mode, convolved.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, get_args, overload

import numpy as np
import numpy.typing as npt
from scipy.optimize import fsolve

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..excitation import ArrayTimes
from ..motion import PitchWarning, TankMotion
from ..rigid import RigidMotion
from ._path import Path, as_path
from ._wave import Model, modes_of

if TYPE_CHECKING:
    from ._path import PathSource
    from ._result import Move

#: A shaper's kind: zero vibration, zero vibration and derivative, extra-insensitive.
ShaperKind: TypeAlias = Literal["zv", "zvd", "ei"]

__all__ = ["Shaper", "shaper", "KINDS", "EI_TOLERANCE"]

KINDS: tuple[ShaperKind, ...] = get_args(ShaperKind)
#: Default tolerable vibration V_tol of the EI shaper (5 %, Singhose's usual choice).
EI_TOLERANCE = 0.05


def _impulse_sum(
    amplitudes: FloatArray, times: FloatArray, omega: ArrayLike, gamma: float
) -> tuple[npt.NDArray[np.complex128], FloatArray]:
    """S(ω) = Σ A_i e^(γω t_i) e^(i ω_d t_i) and V = e^(−γω t_n)|S| for arrays ω."""
    om = np.asarray(omega, dtype=float)[..., None]
    wd = om * math.sqrt(1.0 - gamma * gamma)
    S = np.sum(amplitudes * np.exp(gamma * om * times + 1j * wd * times), axis=-1)
    return S, np.exp(-gamma * om[..., 0] * times[-1]) * np.abs(S)


def _ei(gamma: float, V: float) -> tuple[FloatArray, FloatArray]:
    """EI impulses for ω = 1: V(1) = V_tol, ∂V/∂ω(1) = 0, exact zeros below and above.

    Undamped, the solution is Singhose's closed form A = ((1+V)/4, (1−V)/2, (1+V)/4)
    at t = (0, T/2, T); damped it is solved from there (Newton, the six conditions:
    the hump's value and slope, the real and imaginary parts at the two zeros).
    """
    period = 2.0 * math.pi / math.sqrt(1.0 - gamma * gamma)
    a1, a2 = (1.0 + V) / 4.0, (1.0 - V) / 2.0
    zero = math.acos(-(1.0 - V) / (1.0 + V)) / math.pi
    if gamma == 0.0:
        return np.array([a1, a2, a1]), np.array([0.0, period / 2.0, period])

    def amps(x: FloatArray) -> FloatArray:
        return np.array([x[0], x[1], 1.0 - x[0] - x[1]])

    def eqs(x: FloatArray, g: float) -> list[float]:
        A, times = amps(x), np.array([0.0, x[2], x[3]])
        lam = complex(g, math.sqrt(1.0 - g * g))
        e = A * np.exp(lam * times)
        S, dS = np.sum(e), np.sum(lam * times * e)
        decay = math.exp(-g * times[-1])
        # V(1) and dV/dω at ω = 1, analytically (nested finite differences would be noise).
        Vm = decay * abs(S)
        dV = decay * (-g * times[-1] * abs(S) + (S.conjugate() * dS).real / abs(S))
        Z, _ = _impulse_sum(A, times, np.array([x[4], x[5]]), g)
        return [Vm - V, dV, Z[0].real, Z[0].imag, Z[1].real, Z[1].imag]

    x = np.array([a1, a2, period / 2.0, period, zero, 2.0 - zero])
    # Continuation in the damping: the damped solution moves smoothly away from Singhose's.
    for g in np.linspace(0.0, gamma, 1 + int(math.ceil(gamma / 0.02)))[1:]:
        x, _info, ier, msg = fsolve(eqs, x, args=(g,), full_output=True, xtol=1e-13)
        if ier != 1 or np.max(np.abs(eqs(x, g))) > 1e-9:
            raise ValueError(f"gamma must allow an EI shaper (no solution at damping ratio {g:.4g}: {msg})")
    A, times = amps(x), np.array([0.0, x[2], x[3]])
    if np.any(A <= 0) or not (0 < times[1] < times[2]):
        raise ValueError(f"gamma must allow an EI shaper with positive impulses (got damping ratio {gamma:g})")
    return A, times


@dataclass(frozen=True)
class Shaper:
    """A sequence of impulses: amplitudes A_i (sum 1) at times t_i (s, the first at 0).

    Attributes
    ----------
    amplitudes, times : (n,) arrays
    kind : str
        ``"zv"``, ``"zvd"``, ``"ei"`` (or ``"zv*zvd"``… for a convolution).
    design : tuple of (ω, γ) pairs
        The frequencies (rad/s) and damping ratios it was designed for, one per mode.
    tolerance : float or None
        V_tol of an EI shaper.
    """

    amplitudes: FloatArray
    times: FloatArray
    kind: str
    design: tuple[tuple[float, float], ...] = ()
    tolerance: float | None = None

    def __post_init__(self) -> None:
        A = np.asarray(self.amplitudes, dtype=float)
        t = np.asarray(self.times, dtype=float)
        if A.ndim != 1 or A.shape != t.shape or A.size == 0:
            raise ValueError(f"amplitudes and times must be 1-D arrays of one length (got {A.shape}, {t.shape})")
        order = np.argsort(t, kind="stable")
        object.__setattr__(self, "amplitudes", A[order])
        object.__setattr__(self, "times", t[order])

    @classmethod
    def design_for(
        cls, kind: ShaperKind, omega: float, gamma: float = 0.0, *, insensitivity: float | None = None
    ) -> Shaper:
        """The ``kind`` shaper of one mode of circular frequency ``omega`` (rad/s) and damping ratio ``gamma``.

        ZV: A = (1, K)/(1 + K) at (0, T_d/2); ZVD: A = (1, 2K, K²)/(1 + K)² at (0, T_d/2, T_d),
        with K = exp(−γπ/√(1 − γ²)) and T_d = 2π/(ω√(1 − γ²)) (Singer & Seering 1990).
        EI: V = ``insensitivity`` (default 0.05) at ω with zeros on either side (Singhose,
        Seering & Singer 1994): A = ((1+V)/4, (1−V)/2, (1+V)/4) at (0, T/2, T) undamped.
        """
        kind = v.choice("kind", kind, KINDS)
        omega = v.positive("omega", omega)
        gamma = v.in_range("gamma", gamma, 0.0, 1.0, closed=False) if gamma != 0 else 0.0
        if kind != "ei" and insensitivity is not None:
            raise ValueError(
                f"insensitivity is the EI shaper's tolerable vibration; a {kind!r} shaper takes none "
                f"(got {insensitivity!r})"
            )
        wd = omega * math.sqrt(1.0 - gamma * gamma)
        Td = 2.0 * math.pi / wd
        K = math.exp(-gamma * math.pi / math.sqrt(1.0 - gamma * gamma))
        tol = None
        if kind == "zv":
            A, t = np.array([1.0, K]) / (1.0 + K), np.array([0.0, Td / 2.0])
        elif kind == "zvd":
            A, t = np.array([1.0, 2.0 * K, K * K]) / (1.0 + K) ** 2, np.array([0.0, Td / 2.0, Td])
        else:
            tol = (
                EI_TOLERANCE
                if insensitivity is None
                else v.in_range("insensitivity", insensitivity, 0.0, 0.5, closed=False)
            )
            A, t = _ei(gamma, tol)
            t = t / omega
        return cls(A, t, kind, ((omega, gamma),), tol)

    # -- properties ------------------------------------------------------------------------
    @property
    def delay(self) -> float:
        """t_n, s: how much later the shaped command ends."""
        return float(self.times[-1])

    @overload
    def vibration(self, omega: float, gamma: float = 0.0) -> float: ...
    @overload
    def vibration(self, omega: ArrayTimes, gamma: float = 0.0) -> FloatArray: ...
    @overload
    def vibration(self, omega: ArrayLike, gamma: float = 0.0) -> float | FloatArray: ...
    def vibration(self, omega: ArrayLike, gamma: float = 0.0) -> float | FloatArray:
        """Singer & Seering's V(ω, γ): residual of the shaped over the unshaped command (arrays ω, rad/s)."""
        _, V = _impulse_sum(self.amplitudes, self.times, np.asarray(omega, dtype=float), float(gamma))
        return float(V) if np.ndim(omega) == 0 else V

    def insensitivity(self, tolerance: float = 0.05, mode: int = 0, *, span: float = 0.6) -> tuple[float, float]:
        """(ω_lo/ω, ω_hi/ω): the band around design frequency ``mode`` where V ≤ ``tolerance``.

        Found on a fine grid of ±``span`` with the edges refined by bisection.  A band that
        reaches the grid's edge is returned at the edge.
        """
        tolerance = v.in_range("tolerance", tolerance, 0.0, 1.0, closed=False)
        w0, g0 = self.design[mode]
        r = np.linspace(1.0 - span, 1.0 + span, 4801)
        Vr = self.vibration(r * w0, g0)
        centre = int(np.argmin(np.abs(r - 1.0)))
        # An EI shaper's hump touches its tolerance: round-off must not close the band.
        limit = tolerance * (1.0 + 1e-12)
        if Vr[centre] > limit:
            return (1.0, 1.0)

        def edge(step: int) -> float:
            i = centre
            while 0 < i + step < len(r) and Vr[i + step] <= limit:
                i += step
            if not 0 < i + step < len(r):
                return float(r[i])
            lo, hi = r[i], r[i + step]
            for _ in range(60):
                m = 0.5 * (lo + hi)
                lo, hi = (m, hi) if self.vibration(m * w0, g0) <= limit else (lo, m)
            return float(lo)

        return edge(-1), edge(+1)

    def convolve(self, other: Shaper) -> Shaper:
        """Both shapers in series (impulses at t_i + t_j with A_i B_j; coincident times merged)."""
        t = (self.times[:, None] + other.times[None, :]).ravel()
        A = (self.amplitudes[:, None] * other.amplitudes[None, :]).ravel()
        order = np.argsort(t, kind="stable")
        t, A = t[order], A[order]
        tt, AA = [t[0]], [A[0]]
        for ti, ai in zip(t[1:], A[1:]):
            if ti - tt[-1] <= 1e-12 * max(1.0, abs(ti)):
                AA[-1] += ai
            else:
                tt.append(ti)
                AA.append(ai)
        tol = self.tolerance if self.tolerance is not None else other.tolerance
        return Shaper(np.array(AA), np.array(tt), f"{self.kind}*{other.kind}", self.design + other.design, tol)

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "amplitudes": self.amplitudes.tolist(),
            "times_s": self.times.tolist(),
            "delay_s": self.delay,
            "design": [{"omega_rad_s": w, "gamma": g} for w, g in self.design],
            "tolerance": self.tolerance,
        }

    # -- shaping -------------------------------------------------------------------------------
    def shape_path(self, path: Path) -> Path:
        """Σ A_i y(t − t_i) of a :class:`Path`."""
        return Path.weighted_sum([path.shifted(t) for t in self.times], self.amplitudes)

    @overload
    def apply(self, command: TankMotion, *, duration: float | None = None) -> TankMotion: ...
    @overload
    def apply(self, command: RigidMotion, *, duration: float | None = None) -> RigidMotion: ...
    @overload
    def apply(self, command: PathSource, *, duration: float | None = None) -> Move: ...
    def apply(
        self, command: PathSource | TankMotion | RigidMotion, *, duration: float | None = None
    ) -> Move | TankMotion | RigidMotion:
        """The shaped command, as an excitation.

        Parameters
        ----------
        command : Excitation, TankMotion, RigidMotion, planned move, Path or samples
            A path from rest to rest: a planned move or :class:`~sloshsim.plan.Path`
            (exact), an excitation with its displacement (a ``Prescribed`` with ``disp``,
            sampled over ``duration`` and interpolated by a quintic spline), samples
            ``(t, y)`` (two arrays or an (n, 2) array, likewise), or a
            :class:`~sloshsim.TankMotion` (its lateral motion and pitch each shaped), or a
            :class:`~sloshsim.RigidMotion` (each moving component shaped: the shaper is
            linear, so a path in 3-D is shaped as its three coordinates are; its angles
            likewise, as a TankMotion's pitch).

        Returns
        -------
        Move (a ``Prescribed`` with displacement, rate and acceleration) or, for a
        TankMotion, a TankMotion of two shaped Prescribed motions; for a RigidMotion, a
        RigidMotion of shaped components (the still ones kept still).
        """
        from ._result import Move

        if isinstance(command, RigidMotion):
            shaped = {c: self.apply(command.component(c), duration=duration) for c in command.moving}
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PitchWarning)  # the command's tilt, already warned of
                return RigidMotion(**shaped, pivot=command.pivot)
        if isinstance(command, TankMotion):
            lateral = self.apply(command.lateral, duration=duration)
            pitch = self.apply(command.pitch, duration=duration) if command.pitches else command.pitch
            return TankMotion(lateral=lateral, pitch=pitch, pivot=command.pivot)
        base = as_path(command, duration=duration)
        return Move.from_path(self.shape_path(base), method=f"{self.kind}-shaped", shaper=self, base=base)


def shaper(
    model: Model,
    kind: ShaperKind = "zvd",
    *,
    modes: int | Sequence[int] | npt.NDArray[np.integer] | None = None,
    insensitivity: float | None = None,
) -> Shaper:
    """An input shaper for the slosh modes of ``model`` (one per mode, convolved).

    Parameters
    ----------
    model : BauerModel or LiquidModel
        Each mode's linear ω_n and damping ratio γ_n set its shaper.
    kind : ``"zv"``, ``"zvd"`` or ``"ei"``
        Zero vibration (delay T_d/2), zero vibration and derivative (delay T_d),
        extra-insensitive (delay T_d, V ≤ ``insensitivity`` over the widest band);
        docs/planning.md lists each one's frequency-error tolerance.
    modes : sequence of int, optional
        1-based modes to shape for (default: all of a LiquidModel's; a BauerModel has one).
    insensitivity : float, optional
        V_tol of the EI shaper, in (0, 0.5) (default 0.05); ZV and ZVD take none.

    Returns
    -------
    Shaper
    """
    kind = v.choice("kind", kind, KINDS)
    all_modes = modes_of(model)
    if modes is None:
        picked = list(range(1, len(all_modes) + 1))
    else:
        picked = [v.integer_at_least("modes", n, 1) for n in np.atleast_1d(modes).tolist()]
        if not picked or max(picked) > len(all_modes) or len(set(picked)) != len(picked):
            raise ValueError(f"modes must be distinct mode numbers in 1..{len(all_modes)} (got {modes!r})")
    # One shaper per picked mode (there is at least one), convolved in order.
    shapers = [
        Shaper.design_for(kind, all_modes[n - 1].omega, all_modes[n - 1].gamma, insensitivity=insensitivity)
        for n in picked
    ]
    out = shapers[0]
    for s in shapers[1:]:
        out = out.convolve(s)
    return out
