"""The planar response (ζ ≡ 0) in closed form: every solution at each ν, the curve ν(R), its folds.

Damped or not and for any spring order p, the planar Ritz conditions give ν²
as a root of a quadratic for each amplitude R (:func:`planar_curve`, folds
included), and the amplitudes at a given ν as the real roots of one
polynomial (:func:`planar`); :func:`planar_folds` locates the jump points.

The quadratic damping δ (``drag``) enters as the equivalent viscous damping of
its first harmonic, γ_eq = γ + (4/3π) δ ν R (docs/model.md §5), which depends on
R and ν: at a given ν the amplitudes are then the positive roots of one
polynomial in R (not in R²), and at a given R the frequencies those of a quartic
in ν.  With δ = 0 the drag-free closed forms are used unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, TypeVar

import numpy as np
import numpy.typing as npt
from numpy.polynomial import polynomial as P
from scipy.optimize import brentq

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..model import BauerModel, kappa
from ._ritz import _forcing, _nu, _order, _roots_rows, _wave, hb_equivalent

if TYPE_CHECKING:
    from ..tank import CylindricalTank
    from ._ritz import HBModel

#: An amplitude² (or ν²) or an array of them: the closed forms work on either.
_U = TypeVar("_U", float, FloatArray)


def _labels(signed: Sequence[float]) -> list[str]:
    """Branch labels by sign and size: the smallest of each sign is the main branch."""
    out = []
    pos = sorted(a for a in signed if a > 0)
    neg = sorted((a for a in signed if a < 0), key=abs)
    for a in signed:
        if a == 0:
            out.append("rest")
        elif a > 0:
            out.append("in-phase" if a == pos[0] else "middle")
        else:
            out.append("out-of-phase" if a == neg[0] else "middle")
    return out


@dataclass(frozen=True, eq=False)
class PlanarResponse:
    """Every planar harmonic-balance solution at each frequency.

    Arrays have shape (n, k): n frequencies, k = the largest number of
    solutions at any of them; missing entries are NaN (and label "").
    Solutions at each ν are sorted by signed amplitude.

    Attributes
    ----------
    model : the model asked about.
    nu : (n,) ν = Ω/ω_s.
    forcing : f = y0/a.
    amplitude : (n, k) signed amplitude of η: +R when η lags y_T by less
        than 90° (in phase), −R otherwise.
    phase : (n, k) lag ψ in [0, π]: η = R cos(Ωt − ψ); 0 or π undamped.
    A, B : (n, k) Fourier coefficients, η = A cos Ωt + B sin Ωt.
    wave_height : (n, k) signed wall wave amplitude x̄_w/a = amplitude / K
        (eq. 2.7; NaN if the model's ω_s is no tank frequency and no tank was given).
    branch : (n, k) labels "in-phase", "out-of-phase", "middle" (a second
        solution of the same sign: the branch between two folds), "rest".
    """

    model: HBModel
    nu: FloatArray
    forcing: float
    amplitude: FloatArray
    phase: FloatArray
    A: FloatArray
    B: FloatArray
    wave_height: FloatArray
    branch: npt.NDArray[np.object_]

    @property
    def count(self) -> npt.NDArray[np.intp]:
        """(n,) number of solutions at each ν."""
        return np.sum(np.isfinite(self.amplitude), axis=1)

    def select(self, label: str) -> FloatArray:
        """(n,) signed amplitude of the branch ``label`` (first match; NaN where absent)."""
        out = np.full(len(self.nu), np.nan)
        for i in range(len(self.nu)):
            hits = np.flatnonzero(self.branch[i] == label)
            if hits.size:
                out[i] = self.amplitude[i, hits[0]]
        return out


#: The first harmonic of |sin τ| sin τ is (8/3π) sin τ: a planar drag's equivalent viscous damping is (4/3π) δ ν R.
PLANAR_DRAG = 4.0 / (3.0 * math.pi)


def _drag_solutions(bm: BauerModel, nus: FloatArray, f: float) -> list[list[tuple[float, float]]]:
    """(R, ψ) at each ν with the drag: the positive roots of one polynomial in R.

    R² P1(R²)² + 4ν² R² s3² (γ + kδνR)² − ν⁴ f² = 0, P1 = (1 − ν²) + ακ R^(2p−2) − ½ν²C²R²,
    s3 = 1 + ¼C²R², k = 4/3π (the sine condition with γ_eq = γ + kδνR, squared and added
    to the cosine one).
    """
    p = bm.order
    C2, al, ga, kap = bm.C**2, bm.alpha, bm.gamma, kappa(p)
    kd = PLANAR_DRAG * bm.drag
    s3 = [1.0, 0.0, 0.25 * C2]
    out = []
    for nu in nus:
        x = nu * nu
        p1 = np.zeros(max(3, 2 * p - 1))
        p1[0] = 1.0 - x
        p1[2] += -0.5 * x * C2
        p1[2 * p - 2] += al * kap
        spring = P.polymul([0.0, 0.0, 1.0], P.polymul(p1, p1))
        damp = (
            4.0 * x * P.polymul([0.0, 0.0, 1.0], P.polymul(P.polymul(s3, s3), P.polymul([ga, kd * nu], [ga, kd * nu])))
        )
        poly = P.polyadd(spring, damp)
        poly[0] -= x * x * f * f
        sols = []
        for R in _roots_rows(poly)[0]:
            if R > 0:
                Pc = R * P.polyval(R, p1)
                Qs = 2 * (ga + kd * nu * R) * nu * R * (1 + 0.25 * C2 * R * R)
                sols.append((float(R), math.atan2(Qs, Pc)))
        out.append(sols)
    return out


def _planar_solutions(bm: BauerModel, nus: ArrayLike, f: float) -> list[list[tuple[float, float]]]:
    """For each ν: list of (R, ψ) of the planar Ritz conditions."""
    p = bm.order
    C2, al, ga, kap = bm.C**2, bm.alpha, bm.gamma, kappa(bm.order)
    nus = np.asarray(nus, dtype=float)
    x = nus * nus
    n = len(x)
    if bm.drag:
        return _drag_solutions(bm, nus, f)
    if ga == 0.0:
        # A [ (1 − x) + ακ A^(2p−2) − ½ x C² A² ] − x f = 0, signed A.
        c = np.zeros((n, max(3, 2 * p - 1) + 1))
        c[:, 0] = -x * f
        c[:, 1] += 1.0 - x
        c[:, 3] += -0.5 * x * C2
        c[:, 2 * p - 1] += al * kap
        return [[(abs(A), 0.0 if A >= 0 else math.pi) for A in roots] for roots in _roots_rows(c)]
    # u = R²:  u P1(u)² + 4γ² x u (1 + ¼C²u)² − x² f² = 0,  P1 = (1 − x) + ακ u^(p−1) − ½xC² u.
    m = max(2, p)
    p1 = np.zeros((n, m))
    p1[:, 0] = 1.0 - x
    p1[:, 1] += -0.5 * x * C2
    p1[:, p - 1] += al * kap
    poly = np.zeros((n, 2 * m))
    for i in range(m):
        for j in range(m):
            poly[:, i + j + 1] += p1[:, i] * p1[:, j]
    damp = np.polynomial.polynomial.polymul([1.0, 0.25 * C2], [1.0, 0.25 * C2])  # (1 + ¼C²u)²
    for i, cf in enumerate(damp):
        poly[:, i + 1] += 4 * ga * ga * x * cf
    poly[:, 0] -= x * x * f * f
    out = []
    for i, roots in enumerate(_roots_rows(poly)):
        sols = []
        for u in roots[roots > 0]:
            R = math.sqrt(u)
            Pc = R * P.polyval(u, p1[i])
            Qs = 2 * ga * nus[i] * R * (1 + 0.25 * C2 * u)
            sols.append((R, math.atan2(Qs, Pc)))
        out.append(sols)
    return out


def planar(
    model: HBModel,
    nu: ArrayLike,
    forcing: float,
    *,
    tank: CylindricalTank | None = None,
    max_amplitude: float = 1.0,
) -> PlanarResponse:
    """Every planar (ζ ≡ 0) harmonic-balance solution at each ν.

    Parameters
    ----------
    model : BauerModel or PendulumModel
    nu : float or array (n,)
        ν = Ω/ω_s (> 0).
    forcing : float
        f = y0/a (>= 0).
    tank : CylindricalTank, optional
        For wave heights (otherwise inferred from ω_s; see :func:`sloshsim.linear.wave_factor`).
    max_amplitude : float
        Solutions with R >= this are dropped (default 1: the mass would pass
        the wall; harmonic balance has formal roots far outside the tank).

    Returns
    -------
    PlanarResponse

    Notes
    -----
    Undamped: the real roots of the polynomial (eq. 2.17)
    A[(1 − ν²) + ακ_p A^(2p−2) − ½ν²C²A²] = ν² f.  Damped: the positive roots
    u = R² of u P1(u)² + 4γ²ν² u (1 + ¼C²u)² = ν⁴f² (eqs. 2.15–2.16), then
    tan ψ = 2γν(1 + ¼C²u) / P1(u).  ~20 µs per frequency.  With drag δ, γ is
    γ_eq = γ + (4/3π) δ ν R and the condition a polynomial in R (its positive roots).
    """
    nus = _nu(nu)
    f = _forcing(forcing)
    bm = hb_equivalent(model)
    _order(bm)
    rmax = v.positive("max_amplitude", max_amplitude)
    sols = [
        sorted((rp for rp in row if rp[0] < rmax), key=lambda rp: rp[0] if rp[1] <= math.pi / 2 else -rp[0])
        for row in _planar_solutions(bm, nus, f)
    ]
    k = max(1, max(len(s) for s in sols))
    n = len(nus)
    R = np.full((n, k), np.nan)
    psi = np.full((n, k), np.nan)
    lab = np.full((n, k), "", dtype=object)
    for i, s in enumerate(sols):
        signed = [r if ps <= math.pi / 2 else -r for r, ps in s]
        for j, ((r, ps), name) in enumerate(zip(s, _labels(signed))):
            R[i, j] = r
            psi[i, j] = ps
            lab[i, j] = name
    amp = np.where(psi <= math.pi / 2, R, -R)
    return PlanarResponse(
        model=model,
        nu=nus,
        forcing=f,
        amplitude=amp,
        phase=psi,
        A=R * np.cos(psi),
        B=R * np.sin(psi),
        wave_height=amp * _wave(model, tank),
        branch=lab,
    )


@dataclass(frozen=True, eq=False)
class PlanarCurve:
    """The planar response curve as a function of amplitude (exact, multi-valued in ν).

    Attributes
    ----------
    amplitude : (n,) R = |η| amplitude (>= 0) given.
    nu : (n, 2) the two frequencies with that amplitude, lower first (NaN if none):
        undamped, column 0 is the in-phase branch (A = +R) and column 1 the
        out-of-phase one (A = −R); damped, they meet at the peak.
    phase : (n, 2) lag ψ in [0, π] there.
    wave_height : (n,) R / K.
    """

    model: HBModel
    forcing: float
    amplitude: FloatArray
    nu: FloatArray
    phase: FloatArray
    wave_height: FloatArray


def _planar_quadratic(bm: BauerModel, f: float, u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Coefficients (a2, a1, a0) of F(u, x) = a2 x² + a1 x + a0 with x = ν², at u = R²."""
    p = bm.order
    C2, al, ga, kap = bm.C**2, bm.alpha, bm.gamma, kappa(bm.order)
    s1 = 1.0 + al * kap * u ** (p - 1)
    s2 = 1.0 + 0.5 * C2 * u
    s3 = 1.0 + 0.25 * C2 * u
    a2 = u * s2 * s2 - f * f
    a1 = u * (-2.0 * s1 * s2 + 4.0 * ga * ga * s3 * s3)
    a0 = u * s1 * s1
    return a2, a1, a0


def _drag_curve(bm: BauerModel, f: float, R: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(lower, upper) ν² at each amplitude R with the drag: the positive roots of a quartic in ν.

    G(R, ν) = R² P1² + 4ν²R² s3² (γ + kδνR)² − ν⁴f² = 0 with P1 = s1 − ν² s2:
    (u s2² − f² + 4k²δ²u² s3²) ν⁴ + 8γkδ u R s3² ν³ + u (4γ² s3² − 2 s1 s2) ν² + u s1² = 0.
    """
    p = bm.order
    C2, ga, kd = bm.C**2, bm.gamma, PLANAR_DRAG * bm.drag
    u = R * R
    s1 = 1.0 + bm.alpha * kappa(p) * u ** (p - 1)
    s2 = 1.0 + 0.5 * C2 * u
    s3 = 1.0 + 0.25 * C2 * u
    rows = np.stack(
        [
            u * s1 * s1,
            0.0 * u,
            u * (4.0 * ga * ga * s3 * s3 - 2.0 * s1 * s2),
            8.0 * ga * kd * u * R * s3 * s3,
            u * s2 * s2 - f * f + 4.0 * kd * kd * u * u * s3 * s3,
        ],
        axis=-1,
    )
    lo = np.full(len(R), np.nan)
    hi = np.full(len(R), np.nan)
    for i, roots in enumerate(_roots_rows(rows)):
        pos = roots[roots > 0]
        if u[i] > 0 and pos.size:
            lo[i] = pos[0] ** 2
            hi[i] = pos[-1] ** 2 if pos.size > 1 else np.nan
    return lo, hi


def _drag_residual(bm: BauerModel, f: float, R: Any, nu: Any) -> Any:
    """G(R, ν) of :func:`_drag_curve` (complex R allowed: its derivative by complex step), of scalars or arrays."""
    p = bm.order
    C2, kd = bm.C**2, PLANAR_DRAG * bm.drag
    u = R * R
    x = nu * nu
    P1 = (1.0 - x) + bm.alpha * kappa(p) * u ** (p - 1) - 0.5 * x * C2 * u
    s3 = 1.0 + 0.25 * C2 * u
    geq = bm.gamma + kd * nu * R
    return u * P1 * P1 + 4.0 * x * u * s3 * s3 * geq * geq - x * x * f * f


def _drag_folds(bm: BauerModel, f: float, Rmax: float, n_grid: int) -> list[Fold]:
    """:func:`planar_folds` with the drag: ∂G/∂R = 0 on the curve (complex-step derivative, Brent)."""

    def col(R: float, j: int) -> float:
        return float(_drag_curve(bm, f, np.array([R]))[j][0])

    def dG(R: float, j: int) -> float:
        x = col(R, j)
        if not np.isfinite(x):
            return math.nan
        return _drag_residual(bm, f, complex(R, 1e-30), math.sqrt(x)).imag / 1e-30

    R = np.linspace(Rmax / n_grid, Rmax, n_grid)
    folds: list[Fold] = []
    curves = _drag_curve(bm, f, R)  # both columns in one batched root solve
    for j in (0, 1):
        X = curves[j]
        # ∂G/∂R on the grid, all at once (the complex step of dG)
        with np.errstate(invalid="ignore"):
            g = _drag_residual(bm, f, R + 1e-30j, np.sqrt(X)).imag / 1e-30
        for i in np.flatnonzero(np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (np.sign(g[:-1]) * np.sign(g[1:]) < 0)):
            ends = {float(R[i]): float(g[i]), float(R[i + 1]): float(g[i + 1])}

            def h(r: float, j: int = j, ends: dict[float, float] = ends) -> float:
                return ends[r] if r in ends else dG(r, j)

            try:
                Rs = brentq(h, R[i], R[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps)
            except ValueError:
                continue
            xs = col(Rs, j)
            if not np.isfinite(xs):
                continue
            nu_s = math.sqrt(xs)
            us = Rs * Rs
            P1 = (1 - xs) + bm.alpha * kappa(bm.order) * us ** (bm.order - 1) - 0.5 * xs * bm.C**2 * us
            Q = 2 * (bm.gamma + PLANAR_DRAG * bm.drag * nu_s * Rs) * nu_s * (1 + 0.25 * bm.C**2 * us)
            kind: Literal["min", "max"] = "max" if X[i] < xs and X[i + 1] < xs else "min"
            folds.append(Fold(nu=nu_s, amplitude=Rs, phase=math.atan2(Q, P1), branch=j, kind=kind))
    return sorted(folds, key=lambda fo: fo.amplitude)


def _quadratic_roots(a2: ArrayLike, a1: ArrayLike, a0: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Both roots (lower, upper) of a2 x² + a1 x + a0, positive only, NaN otherwise (stable form)."""
    a2, a1, a0 = np.broadcast_arrays(*(np.asarray(z, dtype=float) for z in (a2, a1, a0)))
    disc = a1 * a1 - 4 * a2 * a0
    # A double root (the undamped backbone at f = 0, or the peak) can come out
    # slightly negative by rounding.
    disc = np.where((disc < 0) & (disc > -1e-13 * a1 * a1), 0.0, disc)
    with np.errstate(invalid="ignore", divide="ignore"):
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        qq = -0.5 * (a1 + np.copysign(sq, a1))
        r1 = qq / a2
        r2 = a0 / qq
        lin = np.abs(a2) <= 1e-15 * (np.abs(a1) + np.abs(a0))
        r1 = np.where(lin, -a0 / a1, r1)
        r2 = np.where(lin, np.nan, r2)
    lo = np.fmin(r1, r2)
    hi = np.fmax(r1, r2)
    lo = np.where(lo > 0, lo, np.nan)
    hi = np.where(hi > 0, hi, np.nan)
    same = np.isnan(lo) & ~np.isnan(hi)
    lo = np.where(same, hi, lo)
    hi = np.where(same, np.nan, hi)
    return lo, hi


def planar_curve(
    model: HBModel,
    forcing: float,
    amplitude: ArrayLike,
    *,
    wave_height: bool = False,
    tank: CylindricalTank | None = None,
) -> PlanarCurve:
    """The planar response ν(R) in closed form: for each amplitude R, every ν with it.

    Parameters
    ----------
    model : BauerModel or PendulumModel
    forcing : float
        f = y0/a (>= 0).
    amplitude : array (n,)
        R = |η| amplitude (>= 0), or x̄_w/a when ``wave_height`` is True.
    wave_height : bool
        Interpret ``amplitude`` as wall wave height x̄_w/a (converted by eq. 2.7).
    tank : CylindricalTank, optional

    Returns
    -------
    PlanarCurve

    Notes
    -----
    Eliminating ψ from the Ritz conditions gives, with u = R², s1 = 1 + ακ u^(p−1),
    s2 = 1 + ½C²u, s3 = 1 + ¼C²u and x = ν²:
    (u s2² − f²) x² + u(4γ² s3² − 2 s1 s2) x + u s1² = 0.  With drag δ, γ is
    γ_eq = γ + kδνR (k = 4/3π) and this a quartic in ν (:func:`_drag_curve`);
    its lowest and highest positive roots are the two columns.
    """
    f = _forcing(forcing)
    bm = hb_equivalent(model)
    _order(bm)
    amp = np.atleast_1d(np.asarray(amplitude, dtype=float))
    if np.any(~np.isfinite(amp)) or np.any(amp < 0):
        raise ValueError(f"amplitude must be finite and >= 0 (got {amplitude!r})")
    inv_k = _wave(model, tank)
    R = amp / inv_k if wave_height else amp
    u = R * R
    if bm.drag:
        lo, hi = _drag_curve(bm, f, R)
    elif bm.gamma == 0.0:
        # Undamped the quadratic factors: x (R s2 ± f) = R s1 (eq. 2.17), exact
        # even where the roots merge (f = 0: both are the backbone).
        s1 = 1.0 + bm.alpha * kappa(bm.order) * u ** (bm.order - 1)
        s2 = 1.0 + 0.5 * bm.C**2 * u
        with np.errstate(divide="ignore", invalid="ignore"):
            lo = R * s1 / (R * s2 + f)
            hi = R * s1 / (R * s2 - f)
        lo = np.where((lo > 0) & np.isfinite(lo), lo, np.nan)
        hi = np.where((hi > 0) & np.isfinite(hi), hi, np.nan)
    else:
        lo, hi = _quadratic_roots(*_planar_quadratic(bm, f, u))
    nu = np.sqrt(np.stack([lo, hi], axis=-1))
    p = bm.order
    x = nu * nu
    P1 = (1 - x) + bm.alpha * kappa(p) * (u ** (p - 1))[:, None] - 0.5 * x * bm.C**2 * u[:, None]
    Q = 2 * (bm.gamma + PLANAR_DRAG * bm.drag * nu * R[:, None]) * nu * (1 + 0.25 * bm.C**2 * u[:, None])
    phase = np.where(np.isfinite(nu), np.arctan2(Q, P1), np.nan)
    return PlanarCurve(model=model, forcing=f, amplitude=R, nu=nu, phase=phase, wave_height=R * inv_k)


@dataclass(frozen=True)
class Fold:
    """A fold (jump point) of the planar response: ν is extremal along the curve.

    Attributes: nu, amplitude (R >= 0), phase (ψ), branch (0 = lower-ν column of
    :class:`PlanarCurve`, 1 = upper), kind ("min" or "max" of ν along the curve).
    """

    nu: float
    amplitude: float
    phase: float
    branch: int
    kind: Literal["min", "max"]


def planar_folds(model: HBModel, forcing: float, *, max_amplitude: float = 0.99, n_grid: int = 4000) -> list[Fold]:
    """Every fold of the planar response with R ≤ ``max_amplitude``, to machine precision.

    A fold is where dν/dR = 0 along the exact curve (:func:`planar_curve`):
    F(u, x) = 0 and ∂F/∂u = 0.  Sign changes of ∂F/∂u along each column on a
    grid of ``n_grid`` amplitudes bracket them; Brent's method finds them.
    Folds closer together than the grid spacing can be missed.  With drag δ the
    curve is G(R, ν) = 0 of :func:`_drag_curve` and a fold is where ∂G/∂R = 0.
    """
    f = _forcing(forcing)
    bm = hb_equivalent(model)
    _order(bm)
    Rmax = v.in_range("max_amplitude", max_amplitude, 0.0, 10.0, closed=False)
    n_grid = v.integer_at_least("n_grid", n_grid, 10)
    if bm.drag:
        return _drag_folds(bm, f, Rmax, n_grid)
    p = bm.order
    C2, al, ga, kap = bm.C**2, bm.alpha, bm.gamma, kappa(p)

    def col(u: FloatArray, j: int) -> FloatArray:
        lo, hi = _quadratic_roots(*_planar_quadratic(bm, f, u))
        return (lo, hi)[j]

    def dF_du(u: _U, x: _U) -> _U:
        s1 = 1.0 + al * kap * u ** (p - 1)
        s2 = 1.0 + 0.5 * C2 * u
        s3 = 1.0 + 0.25 * C2 * u
        ds1 = al * kap * (p - 1) * u ** (p - 2) if p > 1 else 0.0 * u
        ds2 = 0.5 * C2
        ds3 = 0.25 * C2
        return (
            x * x * (s2 * s2 + 2 * u * s2 * ds2)
            + x * ((-2 * s1 * s2 + 4 * ga * ga * s3 * s3) + u * (-2 * (ds1 * s2 + s1 * ds2) + 8 * ga * ga * s3 * ds3))
            + s1 * s1
            + 2 * u * s1 * ds1
        )

    R = np.linspace(Rmax / n_grid, Rmax, n_grid)
    u = R * R
    folds: list[Fold] = []
    for j in (0, 1):
        x = col(u, j)
        g = dF_du(u, x)
        for i in np.flatnonzero(np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (np.sign(g[:-1]) * np.sign(g[1:]) < 0)):
            # the bracket's ends keep the values whose signs were tested: a scalar
            # evaluation may round differently from the vectorised one
            ends = {float(u[i]): float(g[i]), float(u[i + 1]): float(g[i + 1])}

            def h(uu: float, j: int = j, ends: dict[float, float] = ends) -> float:
                if uu in ends:
                    return ends[uu]
                return float(dF_du(uu, col(np.array([uu]), j)[0]))

            try:
                us = brentq(h, u[i], u[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps)
            except ValueError:  # the column is not real (NaN) somewhere inside the bracket
                continue
            xs = float(col(np.array([us]), j)[0])
            if not np.isfinite(xs):
                continue
            Rs = math.sqrt(us)
            nu_s = math.sqrt(xs)
            P1 = (1 - xs) + al * kap * us ** (p - 1) - 0.5 * xs * C2 * us
            Q = 2 * ga * nu_s * (1 + 0.25 * C2 * us)
            # ν has a max along the curve where x at neighbouring amplitudes is lower.
            kind: Literal["min", "max"] = "max" if x[i] < xs and x[i + 1] < xs else "min"
            folds.append(Fold(nu=nu_s, amplitude=Rs, phase=math.atan2(Q, P1), branch=j, kind=kind))
    return sorted(folds, key=lambda fo: fo.amplitude)
