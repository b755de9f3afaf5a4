"""Frequency response by harmonic balance (Ritz), MODEL.md §5; derivations in docs/harmonic_balance.md.

With τ = Ωt and the equation of MODEL.md §4 divided by ω_s², the residual of a
trial motion q(τ) is

    ρ = ν² M(q) q'' + 2γν M(q) q' + ν² C² |q'|² q + σ(q) q − ν² f cos τ e_η,

σ = 1 + α|q|^(2p−2).  The Ritz conditions make ρ orthogonal to cos τ and
sin τ.  For η = A cos τ + B sin τ, ζ = D cos τ + E sin τ that is four
algebraic equations in (A, B, D, E) (:func:`ritz_residual`, with an analytic
Jacobian).  The special cases have closed forms:

* planar, damped, amplitude R and lag ψ (η = R cos(τ − ψ)), any order p:
  ``R [1 + ακ_p R^(2p−2)] − ν² R (1 + ½C²R²) = ν² f cos ψ`` and
  ``2γν R (1 + ¼C²R²) = ν² f sin ψ``; as a function of R, ν² solves a
  quadratic, so the whole curve, folds included, is exact;
* nonplanar undamped (B = D = 0), any p, eqs. (2.19–2.20) with the spring
  moments S_c, S_s of :func:`spring_moments`; for p = 2 a cubic in A.

Every function here takes a :class:`sloshsim.BauerModel` or a
:class:`sloshsim.pendulum.PendulumModel`; the pendulum enters through its
expansion to the same (third) order as Bauer's equations, which is Bauer's
model with C = a/L, α = ½(a/L)², p = 2 (:func:`hb_equivalent`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P
from scipy.optimize import brentq

from . import _validate as v
from .linear import spring_mass_response, wave_factor
from .model import BauerModel, kappa
from .periodic import PeriodicOrbit, shoot, state_from_amplitudes

__all__ = [
    "hb_equivalent",
    "spring_moments",
    "ritz_residual",
    "PlanarResponse",
    "planar",
    "PlanarCurve",
    "planar_curve",
    "Fold",
    "planar_folds",
    "NonplanarResponse",
    "nonplanar",
    "NonplanarCurve",
    "nonplanar_curve",
    "backbone",
    "linear",
    "periodic_orbit",
]

#: A root of a response polynomial counts as real when |Im| ≤ REAL_TOL (1 + |root|).
#: Near a fold the two merging roots are a complex pair with imaginary parts of
#: order sqrt(machine ε); this tolerance keeps them, polished afterwards.
REAL_TOL = 1e-7


# -- model handling --------------------------------------------------------------

def hb_equivalent(model) -> BauerModel:
    """The Bauer model whose harmonic balance is that of ``model``.

    A BauerModel is returned unchanged.  A PendulumModel (length L) expanded
    to third order in the displacement is the paraboloid with C = a/L and a
    cubic spring α = ½ (a/L)², p = 2: the rise of the bob is
    r²/2L + r⁴/8L³ + …, so its potential g(r²/2L + r⁴/8L³) gives ω_s² and
    the quartic (α ω_s²/4) r⁴; the kinetic energy's extra term
    (a/L)⁴ |q|² (q·q̇)² is of fifth order in the equations (docs/harmonic_balance.md §5).
    """
    if isinstance(model, BauerModel):
        return model
    if getattr(model, "kind", None) == "pendulum":
        lam = model.radius / model.length
        return BauerModel(radius=model.radius, omega=model.omega, C=lam, alpha=0.5 * lam * lam,
                          gamma=model.gamma, order=2, mass=model.mass, gravity=model.gravity)
    raise ValueError(f"model must be a BauerModel or a PendulumModel (got {type(model).__name__})")


def _nu(nu) -> np.ndarray:
    return v.positive_array("nu", nu)


def _forcing(forcing) -> float:
    return v.nonnegative("forcing", forcing)


def _order(model) -> int:
    return v.integer_at_least("order", model.order, 1)


def _wave(model, tank):
    """1/K for amplitude → x̄_w/a, or NaN when no conversion is possible."""
    try:
        return 1.0 / wave_factor(model, tank)
    except ValueError:
        if tank is not None:
            raise
        return math.nan


def _avg_cs(m: int, n: int) -> float:
    """⟨cos^(2m) τ sin^(2n) τ⟩ over a period = (2m−1)!! (2n−1)!! / (2^(m+n) (m+n)!)."""
    def dfact(k):
        return math.prod(range(k, 0, -2)) if k > 0 else 1
    return dfact(2 * m - 1) * dfact(2 * n - 1) / (2 ** (m + n) * math.factorial(m + n))


def spring_moments(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients of the spring moments of the nonplanar Ritz conditions.

    For η = A cos τ, ζ = E sin τ and r² = A² cos² τ + E² sin² τ,

        S_c = 2⟨r^(2p−2) cos² τ⟩ = Σ_k c_k A^(2k) E^(2(p−1−k)),
        S_s = 2⟨r^(2p−2) sin² τ⟩ = Σ_k s_k A^(2k) E^(2(p−1−k)),   k = 0 … p−1,

    with c_k = 2 C(p−1, k) ⟨cos^(2k+2) sin^(2(p−1−k))⟩ and
    s_k = 2 C(p−1, k) ⟨cos^(2k) sin^(2(p−k))⟩.  Returns (c, s), each shape (p,).
    p = 2: S_c = ¾A² + ¼E², S_s = ¼A² + ¾E².  The planar case E = 0 gives κ_p.
    """
    c, s = _spring_moments(v.integer_at_least("order", order, 1))
    return np.array(c), np.array(s)


@functools.lru_cache(maxsize=None)
def _spring_moments(p: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    # Cached: the nonplanar Newton iterations ask for them at every step.
    c = tuple(2 * math.comb(p - 1, k) * _avg_cs(k + 1, p - 1 - k) for k in range(p))
    s = tuple(2 * math.comb(p - 1, k) * _avg_cs(k, p - k) for k in range(p))
    return c, s


# -- the general Ritz conditions ----------------------------------------------------

def ritz_residual(model, nu, forcing, X, *, jacobian: bool = False):
    """Ritz (Galerkin) conditions for η = A cos τ + B sin τ, ζ = D cos τ + E sin τ.

    Parameters
    ----------
    model : BauerModel or PendulumModel (its third-order equivalent is used)
    nu : float or array broadcasting with X[..., 0]
    forcing : float
    X : array (..., 4)
        (A, B, D, E).
    jacobian : bool
        Also return ∂R/∂X (..., 4, 4) and ∂R/∂ν (..., 4), analytic.

    Returns
    -------
    R : array (..., 4)
        2⟨ρ_η cos τ⟩, 2⟨ρ_η sin τ⟩, 2⟨ρ_ζ cos τ⟩, 2⟨ρ_ζ sin τ⟩ of the residual
        ρ (module docstring); zero at a harmonic-balance solution.  The
        averages are computed by an N-point rule exact for the trigonometric
        polynomials involved (N = 4p + 8 > 2p + 2, their degree).
    """
    bm = hb_equivalent(model)
    p = _order(bm)
    C2, al, ga = bm.C**2, bm.alpha, bm.gamma
    X = np.asarray(X, dtype=float)
    nu = np.asarray(nu, dtype=float)[..., None]          # (..., 1) over nodes
    N = 4 * p + 8
    tau = 2.0 * np.pi * np.arange(N) / N
    c, s = np.cos(tau), np.sin(tau)
    ac = X[..., [0, 2]]
    as_ = X[..., [1, 3]]
    q = ac[..., None, :] * c[:, None] + as_[..., None, :] * s[:, None]       # (..., N, 2)
    dq = -ac[..., None, :] * s[:, None] + as_[..., None, :] * c[:, None]
    ddq = -q
    r2 = np.sum(q * q, axis=-1)
    v2 = np.sum(dq * dq, axis=-1)
    sig = 1.0 + al * (r2 ** (p - 1) if p > 1 else np.ones_like(r2))
    q_ddq = np.sum(q * ddq, axis=-1)
    q_dq = np.sum(q * dq, axis=-1)
    nu2 = nu * nu
    # M v = v + C² q (q·v)
    Mddq = ddq + C2 * q * q_ddq[..., None]
    Mdq = dq + C2 * q * q_dq[..., None]
    rho = (nu2[..., None] * Mddq + 2 * ga * nu[..., None] * Mdq + nu2[..., None] * C2 * v2[..., None] * q
           + sig[..., None] * q)
    rho[..., 0] -= nu2 * forcing * c
    basis = np.stack([c, s], axis=0)                     # (2, N)
    proj = 2.0 / N * np.einsum("...ni,kn->...ik", rho, basis)   # (..., 2 comps, 2 harmonics)
    R = proj.reshape(proj.shape[:-2] + (4,))
    if not jacobian:
        return R
    eye = np.eye(2)
    qq_dd = q[..., :, None] * ddq[..., None, :]
    qq_d = q[..., :, None] * dq[..., None, :]
    if p > 1:
        grad_sig = al * (2 * p - 2) * (r2 ** (p - 2))[..., None] * q
    else:
        grad_sig = np.zeros_like(q)
    n2 = nu2[..., None, None]
    n1 = nu[..., None, None]
    M = eye + C2 * q[..., :, None] * q[..., None, :]
    J_ddq = n2 * M
    J_dq = 2 * ga * n1 * M + 2 * n2 * C2 * q[..., :, None] * dq[..., None, :]
    J_q = (n2 * C2 * (q_ddq[..., None, None] * eye + qq_dd)
           + 2 * ga * n1 * C2 * (q_dq[..., None, None] * eye + qq_d)
           + (n2 * C2 * v2[..., None, None] + sig[..., None, None]) * eye
           + q[..., :, None] * grad_sig[..., None, :])
    # ∂q/∂X_k at the nodes: columns (A, B, D, E) → shape (N, 2, 4)
    dq_dX = np.zeros((N, 2, 4))
    dq_dX[:, 0, 0] = c
    dq_dX[:, 0, 1] = s
    dq_dX[:, 1, 2] = c
    dq_dX[:, 1, 3] = s
    ddq_dX = np.zeros((N, 2, 4))
    ddq_dX[:, 0, 0] = -s
    ddq_dX[:, 0, 1] = c
    ddq_dX[:, 1, 2] = -s
    ddq_dX[:, 1, 3] = c
    drho = (np.einsum("...nij,njk->...nik", J_q - J_ddq, dq_dX)     # q'' = −q
            + np.einsum("...nij,njk->...nik", J_dq, ddq_dX))
    Jx = 2.0 / N * np.einsum("...nik,hn->...ihk", drho, basis).reshape(drho.shape[:-3] + (4, 4))
    drho_dnu = 2 * nu[..., None] * (Mddq + C2 * v2[..., None] * q) + 2 * ga * Mdq
    drho_dnu[..., 0] -= 2 * nu * forcing * c
    Jn = (2.0 / N * np.einsum("...ni,kn->...ik", drho_dnu, basis)).reshape(R.shape)
    return R, Jx, Jn


# -- planar response --------------------------------------------------------------

def _roots_rows(C) -> list[np.ndarray]:
    """Real roots of many polynomials at once (rows of C, low → high coefficients).

    Companion matrices of equal degree are solved in one batched eigenvalue
    call; real roots are polished by three Newton steps.  Returns one sorted
    array of distinct real roots per row.
    """
    C = np.atleast_2d(np.asarray(C, dtype=float))
    n, d1 = C.shape
    scale = np.max(np.abs(C), axis=1)
    nz = np.abs(C) > 1e-14 * scale[:, None]
    deg = np.where(scale > 0, d1 - 1 - np.argmax(nz[:, ::-1], axis=1), 0)
    out = [np.array([])] * n
    for k in np.unique(deg):
        if k < 1:
            continue
        rows = np.flatnonzero(deg == k)
        c = C[rows, : k + 1]
        comp = np.zeros((len(rows), k, k))
        comp[:, np.arange(1, k), np.arange(k - 1)] = 1.0
        comp[:, :, k - 1] = -c[:, :k] / c[:, k:]
        z = np.linalg.eigvals(comp)
        real = np.abs(z.imag) <= REAL_TOL * (1.0 + np.abs(z))
        x = np.where(real, z.real, np.nan).T                      # (k, m)
        dc = c[:, 1:] * np.arange(1, k + 1)
        for _ in range(3):
            d = P.polyval(x, dc.T, tensor=False)
            x = np.where(d != 0, x - P.polyval(x, c.T, tensor=False) / np.where(d != 0, d, 1.0), x)
        for j, r in enumerate(rows):
            xr = x[:, j]
            out[r] = np.unique(xr[np.isfinite(xr)])
    return out


def _labels(signed):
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

    model: object
    nu: np.ndarray
    forcing: float
    amplitude: np.ndarray
    phase: np.ndarray
    A: np.ndarray
    B: np.ndarray
    wave_height: np.ndarray
    branch: np.ndarray

    @property
    def count(self) -> np.ndarray:
        """(n,) number of solutions at each ν."""
        return np.sum(np.isfinite(self.amplitude), axis=1)

    def select(self, label: str) -> np.ndarray:
        """(n,) signed amplitude of the branch ``label`` (first match; NaN where absent)."""
        out = np.full(len(self.nu), np.nan)
        for i in range(len(self.nu)):
            hits = np.flatnonzero(self.branch[i] == label)
            if hits.size:
                out[i] = self.amplitude[i, hits[0]]
        return out


def _planar_solutions(bm: BauerModel, nus, f: float):
    """For each ν: list of (R, ψ) of the planar Ritz conditions."""
    p = bm.order
    C2, al, ga, kap = bm.C**2, bm.alpha, bm.gamma, kappa(bm.order)
    nus = np.asarray(nus, dtype=float)
    x = nus * nus
    n = len(x)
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
    damp = np.polynomial.polynomial.polymul([1.0, 0.25 * C2], [1.0, 0.25 * C2])    # (1 + ¼C²u)²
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


def planar(model, nu, forcing, *, tank=None, max_amplitude: float = 1.0) -> PlanarResponse:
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
    tan ψ = 2γν(1 + ¼C²u) / P1(u).  ~20 µs per frequency.
    """
    nus = _nu(nu)
    f = _forcing(forcing)
    bm = hb_equivalent(model)
    _order(bm)
    rmax = v.positive("max_amplitude", max_amplitude)
    sols = [sorted((rp for rp in row if rp[0] < rmax), key=lambda rp: rp[0] if rp[1] <= math.pi / 2 else -rp[0])
            for row in _planar_solutions(bm, nus, f)]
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
    return PlanarResponse(model=model, nu=nus, forcing=f, amplitude=amp, phase=psi, A=R * np.cos(psi),
                          B=R * np.sin(psi), wave_height=amp * _wave(model, tank), branch=lab)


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

    model: object
    forcing: float
    amplitude: np.ndarray
    nu: np.ndarray
    phase: np.ndarray
    wave_height: np.ndarray


def _planar_quadratic(bm, f, u):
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


def _quadratic_roots(a2, a1, a0):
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
    same = (np.isnan(lo) & ~np.isnan(hi))
    lo = np.where(same, hi, lo)
    hi = np.where(same, np.nan, hi)
    return lo, hi


def planar_curve(model, forcing, amplitude, *, wave_height: bool = False, tank=None) -> PlanarCurve:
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
    (u s2² − f²) x² + u(4γ² s3² − 2 s1 s2) x + u s1² = 0.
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
    if bm.gamma == 0.0:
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
    Q = 2 * bm.gamma * nu * (1 + 0.25 * bm.C**2 * u[:, None])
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
    kind: str


def planar_folds(model, forcing, *, max_amplitude: float = 0.99, n_grid: int = 4000) -> list[Fold]:
    """Every fold of the planar response with R ≤ ``max_amplitude``, to machine precision.

    A fold is where dν/dR = 0 along the exact curve (:func:`planar_curve`):
    F(u, x) = 0 and ∂F/∂u = 0.  Sign changes of ∂F/∂u along each column on a
    grid of ``n_grid`` amplitudes bracket them; Brent's method finds them.
    Folds closer together than the grid spacing can be missed.
    """
    f = _forcing(forcing)
    bm = hb_equivalent(model)
    _order(bm)
    Rmax = v.in_range("max_amplitude", max_amplitude, 0.0, 10.0, closed=False)
    n_grid = v.integer_at_least("n_grid", n_grid, 10)
    p = bm.order
    C2, al, ga, kap = bm.C**2, bm.alpha, bm.gamma, kappa(p)

    def col(u, j):
        lo, hi = _quadratic_roots(*_planar_quadratic(bm, f, u))
        return (lo, hi)[j]

    def dF_du(u, x):
        s1 = 1.0 + al * kap * u ** (p - 1)
        s2 = 1.0 + 0.5 * C2 * u
        s3 = 1.0 + 0.25 * C2 * u
        ds1 = al * kap * (p - 1) * u ** (p - 2) if p > 1 else 0.0 * u
        ds2 = 0.5 * C2
        ds3 = 0.25 * C2
        return (x * x * (s2 * s2 + 2 * u * s2 * ds2)
                + x * ((-2 * s1 * s2 + 4 * ga * ga * s3 * s3)
                       + u * (-2 * (ds1 * s2 + s1 * ds2) + 8 * ga * ga * s3 * ds3))
                + s1 * s1 + 2 * u * s1 * ds1)

    R = np.linspace(Rmax / n_grid, Rmax, n_grid)
    u = R * R
    folds = []
    for j in (0, 1):
        x = col(u, j)
        g = dF_du(u, x)
        for i in np.flatnonzero(np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (np.sign(g[:-1]) * np.sign(g[1:]) < 0)):
            def h(uu):
                return float(dF_du(uu, col(np.array([uu]), j)[0]))
            try:
                us = brentq(h, u[i], u[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps)
            except ValueError:
                continue
            xs = float(col(np.array([us]), j)[0])
            if not np.isfinite(xs):
                continue
            Rs = math.sqrt(us)
            nu_s = math.sqrt(xs)
            P1 = (1 - xs) + al * kap * us ** (p - 1) - 0.5 * xs * C2 * us
            Q = 2 * ga * nu_s * (1 + 0.25 * C2 * us)
            # ν has a max along the curve where x at neighbouring amplitudes is lower.
            kind = "max" if x[i] < xs and x[i + 1] < xs else "min"
            folds.append(Fold(nu=nu_s, amplitude=Rs, phase=math.atan2(Q, P1), branch=j, kind=kind))
    return sorted(folds, key=lambda fo: fo.amplitude)


# -- nonplanar response --------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class NonplanarResponse:
    """Every nonplanar harmonic-balance solution at each frequency.

    η = A cos Ωt + B sin Ωt, ζ = D cos Ωt + E sin Ωt; undamped B = D = 0.
    Of each mirror pair (ζ → −ζ is a symmetry) the one with E > 0 is reported
    (the swirl direction is not preferred).  Arrays (n, k), NaN-padded,
    sorted by A at each ν.

    Attributes
    ----------
    model, nu (n,), forcing
    A, B, D, E : (n, k)
    wave_height_eta, wave_height_zeta : (n, k) wall wave amplitudes x̄_w/a
        along and across the excitation: sqrt(A² + B²)/K and sqrt(D² + E²)/K,
        signed by A and E.
    """

    model: object
    nu: np.ndarray
    forcing: float
    A: np.ndarray
    B: np.ndarray
    D: np.ndarray
    E: np.ndarray
    wave_height_eta: np.ndarray
    wave_height_zeta: np.ndarray

    @property
    def count(self) -> np.ndarray:
        return np.sum(np.isfinite(self.A), axis=1)

    def solution(self, i: int, j: int) -> dict:
        """The (A, B, D, E) of solution j at frequency index i."""
        return {k: float(getattr(self, k)[i, j]) for k in "ABDE"}


def _nonplanar_p2(bm, nus, f):
    """Undamped p = 2 closed form: for each ν, list of (A, E²)."""
    C2, al = bm.C**2, bm.alpha
    x = np.asarray(nus, dtype=float) ** 2
    # Cubic in A from eliminating E² (MODEL.md §5):
    # (α² − 2C²αx) A³ + (2C²x² − 2C²x − αx + α) A + (C²x² − 3/2 αx) f = 0
    c = np.column_stack([(C2 * x * x - 1.5 * al * x) * f, 2 * C2 * x * x - 2 * C2 * x - al * x + al,
                         np.zeros_like(x), al * al - 2 * C2 * al * x])
    out = []
    for xi, roots in zip(x, _roots_rows(c)):
        # E² from the second Ritz condition divided by E (exact for it):
        den = 0.75 * al - 0.5 * xi * C2
        if den == 0.0:
            out.append([])
            continue
        out.append([(A, (xi - 1.0 - 0.5 * xi * C2 * A * A - 0.25 * al * A * A) / den) for A in roots if A != 0.0])
    return out


def _g1g2(bm, x, f, A, w):
    """Undamped nonplanar Ritz conditions G1 (η, cos) and G2/E (ζ, sin) at A, w = E²."""
    p = bm.order
    cc, ss = _spring_moments(p)
    a2 = A * A
    Sc = sum(cc[k] * a2**k * w ** (p - 1 - k) for k in range(p))
    Ss = sum(ss[k] * a2**k * w ** (p - 1 - k) for k in range(p))
    C2, al = bm.C**2, bm.alpha
    g1 = -x * A - 0.5 * C2 * x * A * (a2 - w) + A * (1.0 + al * Sc) - x * f
    g2 = -x + 0.5 * C2 * x * (a2 - w) + 1.0 + al * Ss
    return g1, g2


def _g_jac(bm, x, f, A, w):
    """∂(G1, G2/E)/∂(A, w)."""
    p = bm.order
    cc, ss = _spring_moments(p)
    a2 = A * A
    C2, al = bm.C**2, bm.alpha
    Sc = sum(cc[k] * a2**k * w ** (p - 1 - k) for k in range(p))
    dSc_da2 = sum(cc[k] * k * a2 ** (k - 1) * w ** (p - 1 - k) for k in range(1, p))
    dSc_dw = sum(cc[k] * (p - 1 - k) * a2**k * w ** (p - 2 - k) for k in range(p - 1))
    dSs_da2 = sum(ss[k] * k * a2 ** (k - 1) * w ** (p - 1 - k) for k in range(1, p))
    dSs_dw = sum(ss[k] * (p - 1 - k) * a2**k * w ** (p - 2 - k) for k in range(p - 1))
    g1A = -x - 0.5 * C2 * x * (3 * a2 - w) + 1.0 + al * Sc + A * al * dSc_da2 * 2 * A
    g1w = 0.5 * C2 * x * A + A * al * dSc_dw
    g2A = C2 * x * A + al * dSs_da2 * 2 * A
    g2w = -0.5 * C2 * x + al * dSs_dw
    return np.array([[g1A, g1w], [g2A, g2w]])


def _newton_aw_batch(bm, x, f, A, w, iters=30):
    """Newton on (G1, G2/E) in (A, w = E²) at many (x = ν², A, w) at once.

    Returns (A, w, converged), each shape (m,); converged means both
    conditions hold to 1e-11 (1 + x + f).
    """
    A, w, x = (np.array(z, dtype=float) for z in (A, w, x))
    done = np.zeros(len(A), dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for _ in range(iters):
            act = np.flatnonzero(~done)
            if act.size == 0:
                break
            g1, g2 = _g1g2(bm, x[act], f, A[act], w[act])
            (j11, j12), (j21, j22) = _g_jac(bm, x[act], f, A[act], w[act])
            det = j11 * j22 - j12 * j21
            dA = (-g1 * j22 + g2 * j12) / det
            dw = (-g2 * j11 + g1 * j21) / det
            A[act] += dA
            w[act] += dw
            small = (np.abs(dA) <= 1e-15 * (1 + np.abs(A[act]))) & (np.abs(dw) <= 1e-15 * (1 + np.abs(w[act])))
            done[act[small | ~np.isfinite(dA) | ~np.isfinite(dw)]] = True
        g1, g2 = _g1g2(bm, x, f, A, w)
        ok = (np.isfinite(A) & np.isfinite(w) & (np.abs(g1) <= 1e-11 * (1 + np.abs(x) + abs(f)))
              & (np.abs(g2) <= 1e-11 * (1 + np.abs(x) + abs(f))))
    return A, w, ok


@dataclass(frozen=True, eq=False)
class NonplanarCurve:
    """The undamped nonplanar curve as a function of A (exact).

    For each A (n,), up to k solutions (ν, E) of the two Ritz conditions:
    nu, E have shape (n, k), NaN-padded; E > 0.
    """

    model: object
    forcing: float
    A: np.ndarray
    nu: np.ndarray
    E: np.ndarray


def _curve_points(bm, f, A):
    """For each A (array): list of (x, w) on the undamped nonplanar curve (any p)."""
    p = bm.order
    cc, ss = _spring_moments(p)
    C2, al = bm.C**2, bm.alpha
    A = np.asarray(A, dtype=float)
    a2 = A * A
    n = len(A)
    # S(a2, w) as polynomials in w: coefficient of w^(p−1−k) is c_k a2^k.
    Sc = np.zeros((n, p))
    Ss = np.zeros((n, p))
    for k in range(p):
        Sc[:, p - 1 - k] += cc[k] * a2**k
        Ss[:, p - 1 - k] += ss[k] * a2**k
    # From G1: x (A + ½C²A(a2 − w) + f) = A (1 + α Sc);  from G2/E: x (1 − ½C²(a2 − w)) = 1 + α Ss.
    n1 = al * A[:, None] * Sc
    n1[:, 0] += A
    d1 = np.column_stack([A + 0.5 * C2 * A * a2 + f, -0.5 * C2 * A])
    n2 = al * Ss
    n2[:, 0] += 1.0
    d2 = np.column_stack([1.0 - 0.5 * C2 * a2, np.full(n, 0.5 * C2)])
    poly = np.zeros((n, p + 1))
    for i in range(p):
        for j in range(2):
            poly[:, i + j] += n1[:, i] * d2[:, j] - n2[:, i] * d1[:, j]
    out = []
    for i, roots in enumerate(_roots_rows(poly)):
        pts = []
        if A[i] != 0:
            for w in roots[roots > 0]:
                den = d2[i, 0] + d2[i, 1] * w
                if den == 0:
                    continue
                x = P.polyval(w, n2[i]) / den
                if x > 0:
                    pts.append((x, w))
        out.append(pts)
    return out


def nonplanar_curve(model, forcing, A) -> NonplanarCurve:
    """The undamped nonplanar response ν(A), E(A) for any spring order p (exact).

    Eliminating ν² between the two Ritz conditions leaves a polynomial of
    degree p in w = E² for each A; each positive root gives ν² > 0 back.

    Parameters
    ----------
    model : BauerModel or PendulumModel (damping ignored)
    forcing : float (>= 0)
    A : array (n,), nonzero amplitudes of η (the cos Ωt part, signed).
    """
    f = _forcing(forcing)
    bm = hb_equivalent(model)
    _order(bm)
    A = np.atleast_1d(np.asarray(A, dtype=float))
    if np.any(~np.isfinite(A)):
        raise ValueError(f"A must be finite (got {A!r})")
    pts = _curve_points(bm, f, A)
    k = max(1, max(len(s) for s in pts))
    nu = np.full((len(A), k), np.nan)
    E = np.full((len(A), k), np.nan)
    for i, s in enumerate(sorted(s_, key=lambda t: t[0]) for s_ in pts):
        for j, (x, w) in enumerate(s):
            nu[i, j] = math.sqrt(x)
            E[i, j] = math.sqrt(w)
    return NonplanarCurve(model=model, forcing=f, A=A, nu=nu, E=E)


def _nonplanar_general(bm, nus, f, n_grid=3000):
    """Undamped nonplanar solutions at each ν for any p, from the exact curve ν(A).

    The curve is sampled at ``n_grid`` amplitudes in (−1, 1); each crossing
    of a requested ν between neighbouring samples (same root index) is
    refined by Newton on the two Ritz conditions in (A, E²).
    """
    A = np.concatenate([-np.geomspace(1.0, 1e-6, n_grid // 2), np.geomspace(1e-6, 1.0, n_grid // 2)])
    pts = [sorted(row, key=lambda t: t[1]) for row in _curve_points(bm, f, A)]
    k = max([len(s) for s in pts] + [0])
    X = np.full((len(A), k), np.nan)
    W = np.full((len(A), k), np.nan)
    for i, s in enumerate(pts):
        for j, (x, w) in enumerate(s):
            X[i, j], W[i, j] = x, w
    # Every crossing of every requested ν first, then one batched Newton for all.
    idx, a0, w0 = [], [], []
    for i_nu, nu in enumerate(nus):
        x = nu * nu
        for j in range(k):
            d = X[:, j] - x
            hit = np.flatnonzero(np.isfinite(d[:-1]) & np.isfinite(d[1:]) & (np.sign(d[:-1]) * np.sign(d[1:]) <= 0)
                                 & (np.sign(A[:-1]) == np.sign(A[1:])))
            den = d[hit] - d[hit + 1]
            t = np.where(den != 0, d[hit] / np.where(den != 0, den, 1.0), 0.5)
            idx.extend([i_nu] * len(hit))
            a0.extend(A[hit] + t * (A[hit + 1] - A[hit]))
            w0.extend(W[hit, j] + t * (W[hit + 1, j] - W[hit, j]))
    out = [[] for _ in nus]
    if not idx:
        return out
    idx = np.array(idx)
    As, ws, ok = _newton_aw_batch(bm, np.asarray(nus, dtype=float)[idx] ** 2, f, np.array(a0), np.array(w0))
    for i_nu, Ar, wr, good in zip(idx, As, ws, ok):
        if not good or wr <= 0:
            continue
        sols = out[i_nu]
        if not any(abs(Ar - s[0]) < 1e-9 * (1 + abs(s[0])) and abs(wr - s[1]) < 1e-9 for s in sols):
            sols.append((float(Ar), float(wr)))
    return out


def _homotopy_gamma(bm, nu, f, X0):
    """Follow a solution from γ = 0 to bm.gamma at fixed ν (adaptive steps); None if it folds.

    Each step starts Newton from the secant predictor through the last two
    solutions, so that a converging step needs a few iterations; Newton is
    therefore given few (a start that folds in γ is abandoned after the step
    has been halved ten times, and most of the cost of a failed start is
    the Newton iterations spent on the halvings).
    """
    g_target = bm.gamma
    g, X, dg = 0.0, np.array(X0, dtype=float), g_target / 4.0
    g_prev, X_prev = None, None
    while g < g_target:
        g_next = min(g_target, g + dg)
        guess = X if g_prev is None else X + (X - X_prev) * ((g_next - g) / (g - g_prev))
        Xn = _newton_fixed(bm.replace(gamma=g_next), nu, f, guess, iters=_HOMOTOPY_NEWTON)
        if Xn is None:
            dg *= 0.5
            if dg < g_target * 1e-3:
                return None
            continue
        g_prev, X_prev, g, X = g, X, g_next, Xn
        dg = min(2.0 * dg, g_target)
    return X


#: Newton iterations per homotopy step (from the secant predictor, 3–5 suffice).
_HOMOTOPY_NEWTON = 10
#: Equal steps of the batched homotopy in γ (:func:`_homotopy_gamma_batch`).
_HOMOTOPY_STEPS = 16


def _homotopy_gamma_batch(bm, nus, f, X0, steps=_HOMOTOPY_STEPS):
    """Many solutions at once from γ = 0 to bm.gamma at fixed ν, in ``steps`` equal steps.

    Each step starts a batched Newton from the secant predictor 2X_k − X_(k−1).
    Returns (X (m, 4), ok (m,)); a start whose Newton fails at some step (the
    solution folds in γ, i.e. the damped branch does not reach that ν) is
    dropped.
    """
    nus = np.asarray(nus, dtype=float)
    X = np.array(X0, dtype=float)
    ok = np.ones(len(X), dtype=bool)
    X_prev = X.copy()
    for k in range(1, steps + 1):
        act = np.flatnonzero(ok)
        if act.size == 0:
            break
        guess = 2.0 * X[act] - X_prev[act] if k > 1 else X[act]
        with np.errstate(invalid="ignore", over="ignore"):
            Xn, good = _newton_batch(bm.replace(gamma=bm.gamma * k / steps), nus[act], f, guess)
        good &= np.max(np.abs(np.where(np.isfinite(Xn), Xn, np.inf)), axis=1) < 10.0
        X_prev[act], X[act] = X[act], np.where(good[:, None], Xn, X[act])
        ok[act[~good]] = False
    return X, ok


def _nonplanar_damped(bm, nus, f, *, max_steps=3000, max_branches=6, max_starts=8):
    """Damped nonplanar solutions (A, B, D, E) by continuation from the undamped ones.

    Starting points: every undamped nonplanar solution on a probe grid of ν,
    carried to the model's γ at fixed ν by a homotopy in γ (all at once,
    :func:`_homotopy_gamma_batch`).  The starts, smallest amplitude first,
    are traced by pseudo-arclength continuation in (X, ν) both ways until the
    branch joins the planar solution (D, E → 0), closes, or leaves |q| < 1,
    and cut at each requested ν; each cut is refined by Newton at fixed ν.
    Starts already on a traced branch are skipped, so that every branch any
    start reaches is traced once (an undamped solution set can have branches
    of larger amplitude only, e.g. the second rotary branch for p = 3).
    If no start survives the batched homotopy, the first ``max_starts``
    are retried with adaptive steps (:func:`_homotopy_gamma`).
    """
    undamped = bm.replace(gamma=0.0)
    lo, hi = float(np.min(nus)), float(np.max(nus))
    probe = np.linspace(max(0.05, lo - 0.1), hi + 0.1, 25)
    und = _nonplanar_p2_or_general(undamped, probe, f)
    cands = [(nu, A, w) for nu, sols in zip(probe, und) for A, w in sols]
    cands.sort(key=lambda c: c[1] ** 2 + c[2])       # small amplitudes first
    starts = []
    if cands:
        nu0s = np.array([c[0] for c in cands])
        X0s = np.array([[A, 0.0, 0.0, math.sqrt(w)] for _, A, w in cands])
        Xs, ok = _homotopy_gamma_batch(bm, nu0s, f, X0s)
        starts = [(nu0, X) for nu0, X, good in zip(nu0s, Xs, ok) if good]
        if not starts:
            starts = [(nu0, _homotopy_gamma(bm, nu0, f, [A, 0.0, 0.0, math.sqrt(w)]))
                      for nu0, A, w in cands[:max_starts]]
    branches = []
    for nu0, X0 in starts:
        if len(branches) >= max_branches:
            break
        if X0 is None or abs(X0[2]) + abs(X0[3]) < 1e-6:
            continue
        if any(_on_branch(b, nu0, X0) for b in branches):
            continue
        branches.append(_trace(bm, f, nu0, X0, max_steps=max_steps))
    # Cut every branch at every requested ν, then refine all cuts at once
    # (ritz_residual is vectorized, so one batched Newton serves them all).
    idx, guesses = [], []
    for b in branches:
        for i_nu, nu in enumerate(nus):
            d = b[:, 4] - nu
            for i in np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) <= 0):
                t = d[i] / (d[i] - d[i + 1]) if d[i] != d[i + 1] else 0.5
                idx.append(i_nu)
                guesses.append(b[i, :4] + t * (b[i + 1, :4] - b[i, :4]))
    out = [[] for _ in nus]
    if not idx:
        return out
    idx = np.array(idx)
    Xs, ok = _newton_batch(bm, nus[idx], f, np.array(guesses))
    for i_nu, X, good in zip(idx, Xs, ok):
        if not good or abs(X[2]) + abs(X[3]) < 1e-6:
            continue
        if X[3] < 0:
            X = X * np.array([1, 1, -1, -1])
        if not any(np.max(np.abs(X - s)) < 1e-8 for s in out[i_nu]):
            out[i_nu].append(X)
    return out


def _newton_batch(bm, nus, f, X0, iters=30, tol=1e-13):
    """Newton on the Ritz conditions at many (ν, X) at once; returns (X (m, 4), converged (m,))."""
    X = np.array(X0, dtype=float)
    done = np.zeros(len(X), dtype=bool)
    for _ in range(iters):
        act = ~done
        if not np.any(act):
            break
        R, J, _ = ritz_residual(bm, nus[act], f, X[act], jacobian=True)
        bad = np.abs(np.linalg.det(J)) < 1e-300
        J[bad] = np.eye(4)
        d = np.linalg.solve(J, -R[..., None])[..., 0]
        d[bad] = np.nan
        X[act] += d
        small = np.max(np.abs(d), axis=1) <= tol * (1 + np.max(np.abs(X[act]), axis=1))
        sub = np.flatnonzero(act)
        done[sub[small | ~np.all(np.isfinite(d), axis=1)]] = True
    R = ritz_residual(bm, nus, f, np.where(np.isfinite(X), X, 0.0))
    ok = np.all(np.isfinite(X), axis=1) & (np.max(np.abs(R), axis=1) < 1e-10)
    return X, ok


def _on_branch(branch, nu0, X0, tol=5e-3):
    """Whether (X0, ν0) or its mirror (ζ → −ζ) lies within ``tol`` of the traced polyline."""
    pts = np.concatenate([branch[:, :4], branch[:, 4:5]], axis=1)
    y = np.concatenate([X0, [nu0]])
    a, seg = pts[:-1], pts[1:] - pts[:-1]
    len2 = np.maximum(np.sum(seg * seg, axis=1), 1e-300)
    d = np.inf
    for yy in (y, y * np.array([1, 1, -1, -1, 1])):
        t = np.clip(np.sum((yy - a) * seg, axis=1) / len2, 0.0, 1.0)
        near = a + t[:, None] * seg
        d = min(d, float(np.min(np.linalg.norm(near - yy, axis=1))) if len(a) else float(np.linalg.norm(pts[0] - yy)))
    return d < tol


def _newton_fixed(bm, nu, f, X0, iters=40, tol=1e-13):
    X = np.array(X0, dtype=float)
    for _ in range(iters):
        R, J, _ = ritz_residual(bm, nu, f, X, jacobian=True)
        try:
            d = np.linalg.solve(J, -R)
        except np.linalg.LinAlgError:
            return None
        X = X + d
        if not np.all(np.isfinite(X)) or np.max(np.abs(X)) > 10:
            return None
        if np.max(np.abs(d)) <= tol * (1 + np.max(np.abs(X))):
            R = ritz_residual(bm, nu, f, X)
            return X if np.max(np.abs(R)) < 1e-10 else None
    return None


def _trace(bm, f, nu0, X0, *, max_steps, h0=1e-2, hmin=1e-7, hmax=4e-2):
    """Pseudo-arclength continuation of the Ritz conditions in Y = (A, B, D, E, ν)."""
    Y0 = np.concatenate([X0, [nu0]])

    def tangent(Y, prev=None):
        _, Jx, Jn = ritz_residual(bm, Y[4], f, Y[:4], jacobian=True)
        Jf = np.concatenate([Jx, Jn[:, None]], axis=1)
        # Null vector of the 4×5 Jacobian.
        _, _, vt = np.linalg.svd(Jf)
        t = vt[-1]
        if prev is not None and t @ prev < 0:
            t = -t
        return t

    pieces = []
    closed = False
    for direction in (1.0, -1.0):
        if closed:
            pieces.append(Y0[None, :])
            break
        Y = Y0.copy()
        t = tangent(Y) * direction
        h = h0
        pts = [Y.copy()]
        for _ in range(max_steps // 2):
            ok = False
            while h >= hmin:
                Yp = Y + h * t
                Z = Yp.copy()
                for it in range(12):
                    R, Jx, Jn = ritz_residual(bm, Z[4], f, Z[:4], jacobian=True)
                    G = np.concatenate([R, [t @ (Z - Yp)]])
                    JJ = np.vstack([np.concatenate([Jx, Jn[:, None]], axis=1), t])
                    try:
                        d = np.linalg.solve(JJ, -G)
                    except np.linalg.LinAlgError:
                        break
                    Z = Z + d
                    if np.max(np.abs(d)) < 1e-13:
                        ok = np.max(np.abs(ritz_residual(bm, Z[4], f, Z[:4]))) < 1e-10
                        break
                if ok:
                    break
                h *= 0.5
            if not ok:
                break
            # The branch ends on the planar solution (a pitchfork, D = E = 0);
            # a step across it lands on the mirror branch (−D, −E): the
            # out-of-plane vector reversing marks it.
            if Z[2] * Y[2] + Z[3] * Y[3] < 0:
                break
            t = tangent(Z, t)
            Y = Z
            pts.append(Y.copy())
            if len(pts) > 10 and np.linalg.norm(Y - Y0) < 1.5 * h:
                closed = True
                break
            if it <= 3:
                h = min(hmax, 1.5 * h)
            # Stop where the branch joins the planar solution (its out-of-plane
            # part vanishes; beyond it lies the mirror image or the planar branch).
            if np.hypot(Y[2], Y[3]) < 1e-4 * (1.0 + np.hypot(Y[0], Y[1])) or Y[4] <= 0.02 or Y[4] > 10.0:
                break
            if (Y[0] ** 2 + Y[1] ** 2 + Y[2] ** 2 + Y[3] ** 2) > 2.0:
                break
        pieces.append(np.array(pts))
    return np.concatenate([pieces[1][::-1], pieces[0][1:]], axis=0)


def _nonplanar_p2_or_general(bm, nus, f):
    if bm.order == 2:
        return [[(A, w) for A, w in row if w > 0] for row in _nonplanar_p2(bm, nus, f)]
    return _nonplanar_general(bm, nus, f)


def nonplanar(model, nu, forcing, *, method: str = "auto", tank=None,
              max_amplitude: float = 1.0) -> NonplanarResponse:
    """Every nonplanar harmonic-balance solution at each ν.

    Parameters
    ----------
    model : BauerModel or PendulumModel (order p >= 1)
    nu : float or array (n,)
        ν = Ω/ω_s (> 0).
    forcing : float
        f = y0/a (>= 0).
    method : {"auto", "closed", "numeric"}
        Undamped only: ``"closed"`` the p = 2 closed form (a cubic in A, MODEL.md §5),
        ``"numeric"`` the general-p Ritz conditions solved numerically
        (:func:`nonplanar_curve` plus Newton), ``"auto"`` closed for p = 2.
        With damping the four conditions in (A, B, D, E) are always solved by
        Newton with the analytic Jacobian of :func:`ritz_residual`, continued
        along the branch from the undamped solution.
    tank : CylindricalTank, optional
        For wave heights.
    max_amplitude : float
        Solutions whose orbit reaches |q| >= this (the largest singular value
        of [[A, B], [D, E]]) are dropped; default 1, the tank wall.

    Returns
    -------
    NonplanarResponse
    """
    nus = _nu(nu)
    f = _forcing(forcing)
    bm = hb_equivalent(model)
    p = _order(bm)
    v.choice("method", method, ("auto", "closed", "numeric"))
    if method == "closed" and p != 2:
        raise ValueError(f"method='closed' needs order p = 2 (got order = {p}); use 'numeric'")
    if bm.gamma > 0:
        sols = [[tuple(X) for X in s] for s in _nonplanar_damped(bm, nus, f)]
    else:
        if method == "numeric" or p != 2:
            raw = _nonplanar_general(bm, nus, f)
        else:
            raw = _nonplanar_p2_or_general(bm, nus, f)
        sols = [[(A, 0.0, 0.0, math.sqrt(w)) for A, w in s if w > 0] for s in raw]
    rmax = v.positive("max_amplitude", max_amplitude)
    sols = [[X for X in s if np.linalg.norm(np.reshape(X, (2, 2)), 2) < rmax] for s in sols]
    k = max(1, max(len(s) for s in sols))
    arr = np.full((len(nus), k, 4), np.nan)
    for i, s in enumerate(sols):
        for j, X in enumerate(sorted(s)):
            arr[i, j] = X
    A, B, D, E = (arr[..., i] for i in range(4))
    inv_k = _wave(model, tank)
    return NonplanarResponse(model=model, nu=nus, forcing=f, A=A, B=B, D=D, E=E,
                             wave_height_eta=np.copysign(np.hypot(A, B), A) * inv_k,
                             wave_height_zeta=np.copysign(np.hypot(D, E), E) * inv_k)


# -- backbones and the linear limit ---------------------------------------------------------

def backbone(model, amplitude, kind: str = "planar", *, wave_height: bool = False, exact: bool = False,
             tank=None) -> np.ndarray:
    """Free-vibration frequency ν = Ω/ω_s versus amplitude (y0 = 0, undamped).

    Parameters
    ----------
    model : BauerModel or PendulumModel
    amplitude : float or array
        Amplitude of η (planar) or radius |q| of the circular motion (rotary),
        >= 0; wall wave height x̄_w/a when ``wave_height`` is True.
    kind : {"planar", "rotary"}
        planar: ν² = (1 + ακ_p A^(2p−2)) / (1 + ½C²A²);
        rotary: ν² = 1 + αA^(2p−2) (independent of C; exact for Bauer's
        model, since a circular orbit has constant |q| and q·q̇ = 0).
    exact : bool
        PendulumModel, rotary only: the exact conical pendulum
        ν² = 1/sqrt(1 − (a/L)² A²) instead of its third-order expansion.

    Returns
    -------
    float or array of ν, the shape of ``amplitude``.
    """
    v.choice("kind", kind, ("planar", "rotary"))
    bm = hb_equivalent(model)
    p = _order(bm)
    amp = np.asarray(amplitude, dtype=float)
    if np.any(~np.isfinite(amp)) or np.any(amp < 0):
        raise ValueError(f"amplitude must be finite and >= 0 (got {amplitude!r})")
    A = amp / _wave(model, tank) if wave_height else amp
    if exact:
        if getattr(model, "kind", None) != "pendulum" or kind != "rotary":
            raise ValueError("exact=True is for the rotary backbone of a PendulumModel")
        lam2 = (model.radius / model.length) ** 2
        with np.errstate(invalid="ignore"):
            out = np.sqrt(1.0 / np.sqrt(1.0 - lam2 * A * A))
    elif kind == "planar":
        out = np.sqrt((1.0 + bm.alpha * kappa(p) * A ** (2 * p - 2)) / (1.0 + 0.5 * bm.C**2 * A * A))
    else:
        out = np.sqrt(1.0 + bm.alpha * A ** (2 * p - 2))
    return float(out) if out.ndim == 0 else out


def linear(model, nu, forcing, *, tank=None):
    """The linear spring-mass response (:func:`sloshsim.linear.spring_mass_response`)."""
    return spring_mass_response(model, nu, forcing, tank=tank)


# -- exact periodic orbits ---------------------------------------------------------------------

_GUESSES = ("in-phase", "out-of-phase", "middle", "rotary")


def periodic_orbit(model, nu, forcing, *, guess=None, tol: float = 1e-11, max_iter: int = 30) -> PeriodicOrbit:
    """The exact T-periodic orbit near a harmonic-balance solution (by shooting).

    Parameters
    ----------
    model : BauerModel or PendulumModel (the exact orbit uses the model's own equations)
    nu : float
        ν = Ω/ω_s (> 0).
    forcing : float
        f = y0/a (>= 0).
    guess : None, "in-phase", "out-of-phase", "middle", "rotary", or array (4,)
        Which harmonic-balance solution to start from (None: "in-phase" when
        it exists, else "out-of-phase"), or an explicit state (η, ζ, η̇, ζ̇)
        at t = 0.  "rotary" takes the nonplanar solution closest to a circle
        (for another one pass its state from :func:`nonplanar` through
        :func:`sloshsim.periodic.state_from_amplitudes`).
    tol, max_iter : see :func:`sloshsim.periodic.shoot`.

    Returns
    -------
    PeriodicOrbit, with ``harmonic_balance`` and ``hb_error`` set when the
    guess came from harmonic balance.
    """
    nu = v.positive("nu", nu)
    f = _forcing(forcing)
    if guess is not None and not isinstance(guess, str):
        s0 = np.asarray(guess, dtype=float)
        if s0.shape != (4,):
            raise ValueError(f"guess must be one of {_GUESSES}, None or a 4-state (got {guess!r})")
        return shoot(model, nu, f, s0, tol=tol, max_iter=max_iter)
    if guess is None:
        pr = planar(model, nu, f)
        labels = list(pr.branch[0])
        guess = "in-phase" if "in-phase" in labels else "out-of-phase"
    v.choice("guess", guess, _GUESSES)
    if guess == "rotary":
        npr = nonplanar(model, nu, f)
        if npr.count[0] == 0:
            raise ValueError(f"no nonplanar harmonic-balance solution at nu = {nu:g}, forcing = {f:g}")
        # The most nearly circular solution: largest ratio of the singular
        # values of [[A, B], [D, E]] (1 for a circle, 0 for a line).
        roundness = [np.divide(*np.linalg.svd(np.reshape(list(npr.solution(0, j).values()), (2, 2)),
                                              compute_uv=False)[::-1]) for j in range(npr.count[0])]
        hb = npr.solution(0, int(np.argmax(roundness)))
        planar_flag = False
    else:
        pr = planar(model, nu, f)
        hits = np.flatnonzero(pr.branch[0] == guess)
        if hits.size == 0:
            raise ValueError(f"no {guess!r} planar harmonic-balance solution at nu = {nu:g}, forcing = {f:g} "
                             f"(branches there: {[b for b in pr.branch[0] if b]})")
        j = hits[0]
        hb = {"A": float(pr.A[0, j]), "B": float(pr.B[0, j]), "D": 0.0, "E": 0.0}
        planar_flag = True
    s0 = state_from_amplitudes(model, nu, hb)
    return shoot(model, nu, f, s0, planar=planar_flag, tol=tol, max_iter=max_iter, harmonic_balance=hb)
