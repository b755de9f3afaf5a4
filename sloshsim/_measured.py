"""A measured motion: a quintic smoothing spline of sampled displacements, with its acceleration.

:func:`tank_acceleration` turns a record's displacements into the
:class:`MeasuredMotion` that drives the record fit (:func:`sloshsim.calibrate.fit_record`)
and marks the free decay of the backbone fit; the same spline and noise estimate
smooth a rigid motion's sampled poses (:meth:`sloshsim.RigidMotion.from_poses`).
It sits with the parameters, below calibration, so that both can use it.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import _validate as v
from ._typing import ArrayLike, FloatArray
from .excitation import PiecewiseTable, Prescribed

if TYPE_CHECKING:
    from scipy.interpolate import PPoly, UnivariateSpline

__all__ = ["MeasuredMotion", "tank_acceleration", "MOVES"]

#: A record whose smoothed displacement spans less than this many noise σ does not move the
#: tank (a spline through pure noise spans ~0.4 σ; a 3 mm move read to 20 µm, ~260 σ).
MOVES = 5.0


class _Piecewise:
    """A piecewise polynomial evaluated at a float in plain Python (bisect + Horner, ~1 µs).

    The reference engine calls the tank acceleration a dozen times per step;
    numpy's per-call overhead would cost more than the integration.  Outside
    [start, end] the value is 0: before the record the tank was at rest, after
    it nothing is known and nothing is needed.
    """

    def __init__(self, ppoly: PPoly) -> None:
        self.x = [float(b) for b in ppoly.x]
        self.c = [tuple(float(c) for c in ppoly.c[:, i]) for i in range(ppoly.c.shape[1])]
        self.start, self.end = self.x[0], self.x[-1]
        self.n = len(self.c)

    def __call__(self, t: float) -> float:
        if t < self.start or t > self.end:
            return 0.0
        i = bisect.bisect_right(self.x, t) - 1
        i = 0 if i < 0 else (self.n - 1 if i >= self.n else i)
        d = t - self.x[i]
        r = 0.0
        for c in self.c[i]:
            r = r * d + c
        return r

    def piecewise(self) -> PiecewiseTable:
        """The same function as a :class:`~sloshsim.excitation.PiecewiseTable` (0 outside), for the compiled physics."""
        return PiecewiseTable(tuple(self.x), tuple(self.c), 0.0, 0.0, closed=True)


@dataclass(frozen=True, eq=False)
class MeasuredMotion:
    """The tank's path from measured displacements: a quintic smoothing spline.

    Attributes
    ----------
    t0 : float
        Time of the first sample, s; the spline's time origin (engines start at 0).
    spline : scipy.interpolate.UnivariateSpline
        y_T(t − t0), m, degree 5.
    noise : float
        The displacement noise σ the smoothing was set for, m.
    knots : int
        Knots FITPACK placed.
    """

    t0: float
    spline: UnivariateSpline
    noise: float
    knots: int

    def displacement(self, t: ArrayLike) -> FloatArray:
        """y_T at record times ``t`` (s), m."""
        return self.spline(np.asarray(t, dtype=float) - self.t0)

    def acceleration(self, t: ArrayLike) -> FloatArray:
        """ÿ_T at record times ``t`` (s), m/s²."""
        return self.spline.derivative(2)(np.asarray(t, dtype=float) - self.t0)

    def check_moves(self, t: ArrayLike, source: str) -> None:
        """One error line when the smoothed displacement at ``t`` spans less than :data:`MOVES` noise σ.

        A fit that simulates the liquid from rest under this motion has then nothing to
        fit: the tank never moved (a constant record) or its motion is lost in the noise.
        """
        span = float(np.ptp(self.displacement(t)))
        if not span > MOVES * self.noise:
            raise ValueError(
                f"{source}: the record does not excite the liquid: the tank's displacement y_m spans "
                f"{span:.3g} m once smoothed, less than {MOVES:g} times its noise σ ({self.noise:.3g} m); "
                f"the fit simulates the liquid from rest under the measured motion and needs the tank to move"
            )

    def excitation(self, max_frequency: float) -> Prescribed:
        """The motion as a :class:`sloshsim.Prescribed` excitation in engine time (0 at the first sample)."""
        from scipy.interpolate import BSpline, PPoly

        def fast(spl: UnivariateSpline) -> _Piecewise:
            # FITPACK's full knot vector, coefficients and degree (a private attribute the stubs omit).
            t, c, k = spl._eval_args  # type: ignore[attr-defined]
            # from_spline takes a BSpline (scipy's documentation); the stubs admit only a (t, c, k) tuple.
            return _Piecewise(PPoly.from_spline(BSpline(t, c, k)))  # type: ignore[arg-type]

        return Prescribed(
            fast(self.spline.derivative(2)),
            max_frequency=max_frequency,
            disp=fast(self.spline),
            vel=fast(self.spline.derivative(1)),
            name="measured tank motion",
        )


def _noise_estimate(y: ArrayLike) -> float:
    """σ of white noise on a smooth signal from its 4th differences: 1.4826 · median|Δ⁴y| / √70.

    Δ⁴ of a signal sampled many times per period of its content is ~0, while
    Δ⁴ of white noise has variance C(8, 4) σ² = 70 σ²; the median makes a few
    steep samples (the start of a move) harmless.  Quantised samples (an encoder's
    steps q, :func:`_quantum`) have at least the rounding noise q/√12.
    """
    d = np.diff(np.asarray(y, dtype=float), 4)
    sigma = float(1.4826 * np.median(np.abs(d)) / math.sqrt(70.0)) if d.size else 0.0
    return max(sigma, _quantum(y) / math.sqrt(12.0))


def _quantum(y: ArrayLike) -> float:
    """The resolution q of quantised samples (an encoder's step), m; 0 if they are not quantised.

    Positions read from an encoder are multiples of its step: every change between
    samples is a whole number of the smallest one.  The rounding error is then uniform
    over ±q/2, σ = q/√12 — while the tank stands still the samples do not change
    at all and the 4th differences' median reads 0, which would leave the spline
    to follow every step (an acceleration error larger than the acceleration).
    """
    steps = np.abs(np.diff(np.asarray(y, dtype=float)))
    steps = steps[steps > 0]
    if steps.size < 10:
        return 0.0
    q = float(np.min(steps))
    if q <= 1e-12 * float(np.max(steps)):
        return 0.0
    k = steps / q
    return q if bool(np.all(np.abs(k - np.round(k)) < 1e-3 * np.maximum(k, 1.0))) else 0.0


def tank_acceleration(
    t: ArrayLike, y: ArrayLike, *, noise: float | None = None, rest_before: float = 0.0
) -> MeasuredMotion:
    """Smooth measured tank displacements y (m) at times t (s) into a path with an acceleration.

    Parameters
    ----------
    t, y : arrays (n,)
        Strictly increasing times, s, and displacements, m.
    noise : float, optional
        Standard deviation of the displacement noise, m (>= 0).  Default: estimated
        from the 4th differences of ``y`` (:func:`_noise_estimate`).
    rest_before : float
        s (>= 0): the tank stood still at its first position for this long before
        the record; the spline is fitted to the record preceded by that rest (the
        median of the first samples), so that its free end does not invent an
        acceleration at the start.

    Returns
    -------
    MeasuredMotion

    Notes
    -----
    FITPACK's quintic smoothing spline (``UnivariateSpline(k=5, s=n σ²)``) is the
    smoothest spline with Σ(y_i − s(t_i))² <= n σ²: it keeps every feature above the
    noise and places knots only where the motion needs them.  Its second
    derivative, the acceleration, is a C² cubic spline with a few knots per move,
    so the integrator meets no kinks (a cubic smoothing spline's acceleration is
    piecewise linear with a kink at every sample, which slows DOP853 tenfold).
    σ is floored at 1e-9 of the displacement's range so that noiseless data still
    get a spline of finite size.
    """
    from scipy.interpolate import UnivariateSpline

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    sigma = _noise_estimate(y) if noise is None else v.nonnegative("noise", noise)
    sigma = max(sigma, 1e-9 * (float(np.ptp(y)) or 1.0))
    rest_before = v.nonnegative("rest_before", rest_before)
    dt = float(np.median(np.diff(t)))
    n_pad = int(math.ceil(rest_before / dt)) if rest_before > 0 else 0
    tt = np.concatenate([t[0] - dt * np.arange(n_pad, 0, -1), t])
    yy = np.concatenate([np.full(n_pad, float(np.median(y[: min(20, len(y))]))), y])
    spl = UnivariateSpline(tt - t[0], yy, k=5, s=len(tt) * sigma**2)
    return MeasuredMotion(t0=float(t[0]), spline=spl, noise=sigma, knots=len(spl.get_knots()))
