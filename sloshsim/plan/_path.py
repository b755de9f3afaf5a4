"""Rest-to-rest paths as piecewise polynomials: evaluation, exact peaks, shifting and summing.

A :class:`Path` is y(t) (m) on [t0, t1] as a piecewise polynomial (a scipy
``PPoly``), held at y(t0) before and at y(t1) after with zero rate and
acceleration.  The engines evaluate the tank motion at every right-hand side
or integrator stage with a float time, so the path keeps a plain-Python copy
of its coefficients and evaluates by bisection and Horner's rule (a microsecond,
against ten for ``PPoly.__call__`` on a scalar).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, TypeAlias, overload

import numpy as np
from scipy.interpolate import BSpline, PPoly, make_interp_spline

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..excitation import ArrayTimes, Excitation, PiecewiseTable, Prescribed
from ..motion import TankMotion

if TYPE_CHECKING:
    from ._result import Move

    #: What a shaper shapes: a Path, a planned Move or an excitation with its displacement, or
    #: samples ``(t, y)`` (two arrays or an (n, 2) array).  (A planned TiltedMove, a TankMotion,
    #: gives its lateral path too.)
    PathSource: TypeAlias = "Path | Excitation | ArrayLike"

__all__ = ["Path", "min_jerk", "spline_path", "sampled_path", "as_path", "REST_RATE", "REST_ACCELERATION"]


def _path_of(move: Move) -> Path:
    """A Move's path (one made without it has none: it cannot be sampled, timed or predicted)."""
    if move.path is None:
        raise ValueError(f"the move must have its path (got a {type(move).__name__} without one: use Move.from_path)")
    return move.path


def _taylor_shift(c: FloatArray, dx: FloatArray) -> FloatArray:
    """PPoly coefficients (k+1, m) of pieces re-expanded about x + dx (highest power first)."""
    k = c.shape[0] - 1
    out = np.zeros_like(c)
    # p(u) = Σ_j a_j u^j with a_j = c[k - j]; p(u + dx) = Σ_i (Σ_{j>=i} a_j C(j, i) dx^(j-i)) u^i.
    for i in range(k + 1):
        acc = np.zeros(c.shape[1])
        for j in range(i, k + 1):
            acc = acc + c[k - j] * math.comb(j, i) * dx ** (j - i)
        out[k - i] = acc
    return out


class _PathFunction:
    """y, ẏ or ÿ of a :class:`Path` for one float time, and its piecewise polynomial for the compiled physics."""

    def __init__(self, path: Path, coeffs: list[list[float]], before: float, after: float) -> None:
        self._path, self._coeffs, self._before, self._after = path, coeffs, before, after

    def __call__(self, t: float) -> float:
        return self._path._scalar(self._coeffs, t, self._before, self._after)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, _PathFunction)
            and other._path is self._path
            and other._coeffs is self._coeffs
            and (other._before, other._after) == (self._before, self._after)
        )

    def __hash__(self) -> int:
        return hash((id(self._path), id(self._coeffs)))

    def piecewise(self) -> PiecewiseTable:
        """The same function as a :class:`~sloshsim.excitation.PiecewiseTable` (the ends outside)."""
        return PiecewiseTable(
            tuple(self._path._x), tuple(tuple(c) for c in self._coeffs), self._before, self._after, closed=False
        )


class Path:
    """A rest-to-rest path y(t), m: a piecewise polynomial on [t0, t1], held outside.

    Parameters
    ----------
    ppoly : scipy.interpolate.PPoly
        y(t) on its breakpoints [t0, …, t1] (one axis).  Rate and acceleration
        are its derivatives; both should vanish at t0 and t1 for a rest-to-rest
        move (:func:`min_jerk`, :func:`spline_path` and shaped paths do).

    Attributes
    ----------
    start, end : float
        t0, t1, s.
    """

    def __init__(self, ppoly: PPoly) -> None:
        if not isinstance(ppoly, PPoly) or ppoly.c.ndim != 2:
            raise ValueError(f"ppoly must be a one-axis scipy PPoly (got {type(ppoly).__name__})")
        # Degree at least 2, so that the acceleration is a polynomial of its own.
        if ppoly.c.shape[0] < 3:
            ppoly = PPoly(np.vstack([np.zeros((3 - ppoly.c.shape[0], ppoly.c.shape[1])), ppoly.c]), ppoly.x)
        self._pp = ppoly
        self._dpp = ppoly.derivative()
        self._ddpp = ppoly.derivative(2)
        self.start = float(ppoly.x[0])
        self.end = float(ppoly.x[-1])
        self._y0 = float(ppoly(self.start))
        self._y1 = float(ppoly(self.end))
        self._x = [float(x) for x in ppoly.x]
        self._c = [[float(a) for a in col] for col in ppoly.c.T]
        self._dc = [[float(a) for a in col] for col in self._dpp.c.T]
        self._ddc = [[float(a) for a in col] for col in self._ddpp.c.T]

    # -- evaluation ------------------------------------------------------------------------
    @property
    def ppoly(self) -> PPoly:
        """y(t) as a PPoly on [start, end]."""
        return self._pp

    @property
    def duration(self) -> float:
        """end − start, s."""
        return self.end - self.start

    @property
    def distance(self) -> float:
        """y(end) − y(start), m."""
        return self._y1 - self._y0

    def _scalar(self, coeffs: Sequence[Sequence[float]], t: float, outside_start: float, outside_end: float) -> float:
        if t <= self.start:
            return outside_start
        if t >= self.end:
            return outside_end
        x = self._x
        i = bisect.bisect_right(x, t) - 1
        u = t - x[i]
        acc = 0.0
        for a in coeffs[i]:
            acc = acc * u + a
        return acc

    def y(self, t: float) -> float:
        """y(t) for one float time (the engines' fast path)."""
        return self._scalar(self._c, t, self._y0, self._y1)

    def ydot(self, t: float) -> float:
        """ẏ(t) for one float time."""
        return self._scalar(self._dc, t, 0.0, 0.0)

    def yddot(self, t: float) -> float:
        """ÿ(t) for one float time."""
        return self._scalar(self._ddc, t, 0.0, 0.0)

    def _vector(self, pp: PPoly, t: ArrayLike, before: float, after: float) -> float | FloatArray:
        t = np.asarray(t, dtype=float)
        out = np.where(t <= self.start, before, np.where(t >= self.end, after, pp(np.clip(t, self.start, self.end))))
        return float(out) if out.ndim == 0 else out

    @overload
    def displacement(self, t: float) -> float: ...
    @overload
    def displacement(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def displacement(self, t: ArrayLike) -> float | FloatArray: ...
    def displacement(self, t: ArrayLike) -> float | FloatArray:
        """y(t), m (arrays)."""
        return self._vector(self._pp, t, self._y0, self._y1)

    @overload
    def velocity(self, t: float) -> float: ...
    @overload
    def velocity(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def velocity(self, t: ArrayLike) -> float | FloatArray: ...
    def velocity(self, t: ArrayLike) -> float | FloatArray:
        """ẏ(t), m/s (arrays)."""
        return self._vector(self._dpp, t, 0.0, 0.0)

    @overload
    def acceleration(self, t: float) -> float: ...
    @overload
    def acceleration(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def acceleration(self, t: ArrayLike) -> float | FloatArray: ...
    def acceleration(self, t: ArrayLike) -> float | FloatArray:
        """ÿ(t), m/s² (arrays)."""
        return self._vector(self._ddpp, t, 0.0, 0.0)

    def _peak(self, pp: PPoly) -> float:
        """max |pp| on [start, end], exactly: at the breakpoints and the roots of pp'."""
        cand = [self.start, self.end, *self._x]
        roots = pp.derivative().roots(extrapolate=False)
        cand.extend(float(r) for r in np.atleast_1d(roots) if np.isfinite(r))
        return float(np.max(np.abs(pp(np.clip(np.array(cand), self.start, self.end)))))

    @property
    def peak_velocity(self) -> float:
        """max |ẏ|, m/s (exact: the piecewise polynomial's extrema)."""
        return self._peak(self._dpp)

    @property
    def peak_acceleration(self) -> float:
        """max |ÿ|, m/s² (exact)."""
        return self._peak(self._ddpp)

    # -- making new paths -------------------------------------------------------------------
    def shifted(self, dt: float) -> Path:
        """The same path ``dt`` s later."""
        return Path(PPoly(self._pp.c.copy(), self._pp.x + float(dt)))

    def to_excitation(self, name: str = "path") -> Prescribed:
        """A :class:`~sloshsim.Prescribed` with this acceleration, displacement and velocity.

        Its functions are the path's piecewise polynomials (``piecewise()``), so
        MuJoCo runs it in the compiled physics.
        """
        breaks = tuple(float(b) for b in self._pp.x)
        acc, disp, vel = self.functions()
        return Prescribed(acc, disp=disp, vel=vel, name=name, breakpoints=breaks)

    def functions(self) -> tuple[_PathFunction, _PathFunction, _PathFunction]:
        """ÿ, y and ẏ as functions of one float time that also give their piecewise polynomials."""
        return (
            _PathFunction(self, self._ddc, 0.0, 0.0),
            _PathFunction(self, self._c, self._y0, self._y1),
            _PathFunction(self, self._dc, 0.0, 0.0),
        )

    @staticmethod
    def weighted_sum(paths: Iterable[Path], weights: Iterable[float]) -> Path:
        """Σ w_i y_i(t) as one piecewise polynomial on the union of the breakpoints."""
        paths = list(paths)
        weights = [float(w) for w in weights]
        breaks = np.unique(np.concatenate([p._pp.x for p in paths]))
        # Merge breakpoints closer than round-off (shifts by sums of shaper times).
        keep = np.concatenate([[True], np.diff(breaks) > 1e-12 * max(1.0, float(np.max(np.abs(breaks))))])
        breaks = breaks[keep]
        deg = max(p._pp.c.shape[0] for p in paths) - 1
        left, mid = breaks[:-1], 0.5 * (breaks[:-1] + breaks[1:])
        c = np.zeros((deg + 1, len(left)))
        for p, w in zip(paths, weights):
            # Each path's pieces about the midpoints of the new intervals (inside one of its own
            # pieces: no breakpoint of it lies inside a new interval), shifted to the left ends.
            inside = (mid > p.start) & (mid < p.end)
            if np.any(inside):
                idx = np.clip(np.searchsorted(p._pp.x, mid[inside], side="right") - 1, 0, p._pp.c.shape[1] - 1)
                cp = p._pp.c[:, idx]
                cp = np.vstack([np.zeros((deg + 1 - cp.shape[0], cp.shape[1])), cp])
                c[:, inside] += w * _taylor_shift(cp, left[inside] - p._pp.x[idx])
            after = mid >= p.end
            c[-1, after] += w * p._y1
            before = mid <= p.start
            c[-1, before] += w * p._y0
        return Path(PPoly(c, breaks))


def min_jerk(distance: float, duration: float, start: float = 0.0) -> Path:
    """The minimum-jerk rest-to-rest move y = D (10τ³ − 15τ⁴ + 6τ⁵), τ = (t − start)/T.

    Its peak rate is 1.875 D/T and its peak acceleration 5.7735 D/T² (10/√3).
    """
    D = v.finite("distance", distance)
    T = v.positive("duration", duration)
    # Highest power first, in u = t − start.
    c = np.array([[6 * D / T**5], [-15 * D / T**4], [10 * D / T**3], [0.0], [0.0], [0.0]])
    return Path(PPoly(c, np.array([start, start + T])))


def spline_path(coefficients: ArrayLike, duration: float, distance: float, *, knots: FloatArray) -> Path:
    """y(t) = D s(t/T) with s'' the cubic B-spline of ``coefficients`` on ``knots`` over [0, 1].

    s(0) = s'(0) = 0; the caller's coefficients make s(1) = 1 and s'(1) = 0.
    """
    T = float(duration)
    s2 = BSpline(knots, np.asarray(coefficients, dtype=float), 3, extrapolate=False)
    s = s2.antiderivative(2)
    pp = PPoly.from_spline(s.tck)
    # Keep [0, 1] only (the clamped knots repeat the ends).
    x = pp.x
    sel = (x[:-1] >= 0.0) & (x[1:] <= 1.0) & (np.diff(x) > 0)
    c = pp.c[:, sel] * float(distance)
    xs = np.append(x[:-1][sel], 1.0)
    # Time scaling: u_t = T u_τ, so the coefficient of u^j scales by T^-j.
    k = c.shape[0] - 1
    powers = np.arange(k, -1, -1)
    c = c / T ** powers[:, None]
    return Path(PPoly(c, xs * T))


#: A sampled path is at rest at an end when the rate and acceleration of the spline through it
#: (not made to vanish there) are below these fractions of their peaks.
REST_RATE, REST_ACCELERATION = 1e-2, 5e-2


def sampled_path(t: ArrayLike, y: ArrayLike) -> Path:
    """A path through samples (t_i, y_i): a quintic interpolating spline with zero rate and
    acceleration at both ends (a rest-to-rest path given as points).

    ValueError if the samples do not start and end at rest: the spline through them with
    no end conditions (not-a-knot) has a rate or acceleration there above REST_RATE and
    REST_ACCELERATION of its peak.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape != t.shape or t.size < 4:
        raise ValueError(
            f"a sampled path must be two 1-D arrays (t, y) of one length >= 4 (got shapes {t.shape} and {y.shape})"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("a sampled path must have finite times and positions")
    if np.any(np.diff(t) <= 0):
        raise ValueError("a sampled path's times must be strictly increasing")
    free = make_interp_spline(t, y, k=5)
    tt = np.linspace(t[0], t[-1], 8 * t.size)
    for nu, frac, what in ((1, REST_RATE, "rate"), (2, REST_ACCELERATION, "acceleration")):
        vals = free(tt, nu)
        peak = float(np.max(np.abs(vals)))
        for end, val in ((t[0], vals[0]), (t[-1], vals[-1])):
            if peak > 0 and abs(float(val)) > frac * peak:
                raise ValueError(
                    f"the path must start and end at rest: its {what} at t = {end:g} s is {float(val):.4g}, "
                    f"{abs(float(val)) / peak:.0%} of its peak (shapers shape rest-to-rest moves)"
                )
    # scipy-stubs types bc_type as two floats or a name; scipy documents (and takes) the two lists
    # of (derivative order, value) pairs given here.
    ends = ([(1, 0.0), (2, 0.0)], [(1, 0.0), (2, 0.0)])
    spl = make_interp_spline(t, y, k=5, bc_type=ends)  # type: ignore[arg-type]
    pp = PPoly.from_spline(spl.tck)
    x = pp.x
    sel = (x[:-1] >= t[0]) & (x[1:] <= t[-1]) & (np.diff(x) > 0)
    return Path(PPoly(pp.c[:, sel], np.append(x[:-1][sel], t[-1])))


#: The longest span an excitation is sampled over to be shaped, s (400 samples a second).
_MAX_SAMPLED_SPAN = 1.0e5


def as_path(source: PathSource | TankMotion, *, duration: float | None = None) -> Path:
    """A :class:`Path` from a Path, a sampled path ``(t, y)`` (two arrays or an (n, 2) array), a
    planned move, or an excitation with displacement (sampled over ``duration``)."""
    if duration is not None:  # refused even where it is not needed: a wrong value is a wrong call
        v.in_range("duration", duration, 0.0, _MAX_SAMPLED_SPAN, closed=False)
    if isinstance(source, Path):
        return source
    inner = getattr(source, "path", None)
    if isinstance(inner, Path):
        return inner
    if isinstance(source, Excitation):
        if duration is None:
            raise ValueError(
                "duration must be given to shape an excitation that is not a planned path "
                "(the span over which it is sampled, s)"
            )
        T = v.positive("duration", duration)
        t = np.linspace(0.0, T, max(400, int(T * 400)))
        y = np.asarray(source.displacement(t), dtype=float) * np.ones_like(t)
        if not np.all(np.isfinite(y)):
            raise ValueError(
                f"the excitation must give its displacement to be shaped (a Prescribed needs disp; "
                f"got {getattr(source, 'name', type(source).__name__)!r} without it)"
            )
        return sampled_path(t, y)
    if isinstance(source, (tuple, list)) and len(source) == 2:
        return sampled_path(source[0], source[1])
    # A TankMotion without a planned path is not samples (numpy would raise a TypeError on it).
    if not isinstance(source, (str, bytes, TankMotion)):
        arr = np.asarray(source, dtype=float)
        if arr.ndim == 2 and arr.shape[1] == 2:
            return sampled_path(arr[:, 0], arr[:, 1])
    raise ValueError(
        f"the path must be a Path, a planned move, an Excitation or samples (t, y) (got {type(source).__name__})"
    )
