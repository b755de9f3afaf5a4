"""The general Ritz conditions, and what every response solver shares.

:func:`hb_equivalent` (the Bauer model whose harmonic balance is that of a
model), the checks of ν, f and p, the wave-height conversion, the spring
moments S_c, S_s of the nonplanar conditions, the drag's equivalent damping
matrix of an elliptic orbit (:func:`drag_matrix`), :func:`ritz_residual` (the
four conditions in (A, B, D, E) with their Jacobian) and the batched real
roots of many polynomials that the closed forms come down to.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Literal, TypeAlias, overload

import numpy as np
from numpy.polynomial import polynomial as P
from scipy.special import ellipe, elliprd

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..linear import wave_factor
from ..model import BauerModel
from ..system import check_model

if TYPE_CHECKING:
    from ..pendulum import PendulumModel
    from ..tank import CylindricalTank

    #: A model harmonic balance accepts: Bauer's, or the pendulum through its third-order equivalent.
    HBModel: TypeAlias = BauerModel | PendulumModel

#: A root of a response polynomial counts as real when |Im| ≤ REAL_TOL (1 + |root|).
#: Near a fold the two merging roots are a complex pair with imaginary parts of
#: order sqrt(machine ε); this tolerance keeps them, polished afterwards.
REAL_TOL = 1e-7


# -- model handling --------------------------------------------------------------


def hb_equivalent(model: HBModel) -> BauerModel:
    """The Bauer model whose harmonic balance is that of ``model``.

    A BauerModel is returned unchanged.  A PendulumModel (length L) expanded
    to third order in the displacement is the paraboloid with C = a/L and a
    cubic spring α = ½ (a/L)², p = 2: the rise of the bob is
    r²/2L + r⁴/8L³ + …, so its potential g(r²/2L + r⁴/8L³) gives ω_s² and
    the quartic (α ω_s²/4) r⁴; the kinetic energy's extra term
    (a/L)⁴ |q|² (q·q̇)² is of fifth order in the equations (docs/harmonic_balance.md §5).
    """
    return check_model(model).equivalent_bauer()


def _planar_only(bm: BauerModel, what: str) -> BauerModel:
    """``bm``; a ValueError if it has a drag, which harmonic balance carries for planar motion only."""
    if bm.drag:
        raise ValueError(
            f"drag must be 0 for {what} (got {bm.drag:g}): harmonic balance carries the quadratic "
            "damping for planar motion only; the engines and the exact orbits (sloshsim.periodic) carry it"
        )
    return bm


def _nu(nu: ArrayLike) -> FloatArray:
    return v.positive_array("nu", nu)


def _forcing(forcing: float) -> float:
    return v.nonnegative("forcing", forcing)


def _order(model: BauerModel) -> int:
    return v.integer_at_least("order", model.order, 1)


def _wave(model: HBModel, tank: CylindricalTank | None) -> float:
    """1/K for amplitude → x̄_w/a, or NaN when no conversion is possible."""
    try:
        return 1.0 / wave_factor(model, tank)
    except ValueError:
        if tank is not None:
            raise
        return math.nan


def _avg_cs(m: int, n: int) -> float:
    """⟨cos^(2m) τ sin^(2n) τ⟩ over a period = (2m−1)!! (2n−1)!! / (2^(m+n) (m+n)!)."""

    def dfact(k: int) -> int:
        return math.prod(range(k, 0, -2)) if k > 0 else 1

    return dfact(2 * m - 1) * dfact(2 * n - 1) / (2 ** (m + n) * math.factorial(m + n))


def spring_moments(order: int) -> tuple[FloatArray, FloatArray]:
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


@functools.cache
def _spring_moments(p: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    # Cached: the nonplanar Newton iterations ask for them at every step.
    c = tuple(2 * math.comb(p - 1, k) * _avg_cs(k + 1, p - 1 - k) for k in range(p))
    s = tuple(2 * math.comb(p - 1, k) * _avg_cs(k, p - k) for k in range(p))
    return c, s


# -- the drag's equivalent damping --------------------------------------------------


def drag_matrix(X: ArrayLike) -> FloatArray:
    """The drag's equivalent damping matrix K of the orbit q = (A, D) cos τ + (B, E) sin τ, shape (..., 2, 2).

    K q′ is the first harmonic of |q′| q′ (the drag's speed without its C² part,
    docs/harmonic_balance.md §4a).  With the orbit's semi-axes a ≥ b (singular
    values of [[A, B], [D, E]]), m = 1 − b²/a², the major axis u and the complete
    elliptic integral E(m) and Carlson's R_D = R_D(0, 1 − m, 1),

        K = k₂ I + (k₁ − k₂) u uᵀ,   k₁ = (4a/π)[⅔ E − (1 − m) R_D/9],
                                      k₂ = (4a/π)[⅓ E + (1 − m) R_D/9];

    a circle (m = 0) gives K = a I, a line (b = 0) k₁ = (8/3π) a (the planar
    equivalent, 2 × ``PLANAR_DRAG`` × a).  No cancellation anywhere: exact to a
    few units of round-off (scipy's ellipe, elliprd).
    """
    X = np.asarray(X, dtype=float)
    if X.ndim == 0 or X.shape[-1] != 4 or not np.all(np.isfinite(X)):
        raise ValueError(f"X must be finite (A, B, D, E), shape (..., 4) (got shape {X.shape})")
    return _drag_matrix(X)


def _drag_matrix(X: FloatArray) -> FloatArray:
    """:func:`drag_matrix` without the check of X (the solvers' inner loops)."""
    A, B, D, E = (X[..., k] for k in range(4))
    s11, s22, s12 = A * A + B * B, D * D + E * E, A * D + B * E
    diff = np.hypot(s11 - s22, 2.0 * s12)  # λ₁ − λ₂ of S = [[s11, s12], [s12, s22]]
    lam1 = 0.5 * (s11 + s22 + diff)
    det = (A * E - B * D) ** 2  # λ₁ λ₂, without the cancellation of s11 s22 − s12²
    zero = lam1 <= 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        l1 = np.where(zero, 1.0, lam1)
        y = np.clip(det / l1 / l1, 0.0, 1.0)  # 1 − m = b²/a²
        m = np.clip(diff / l1, 0.0, 1.0)
        yrd = np.where(y > 0.0, y * elliprd(0.0, np.where(y > 0.0, y, 1.0), 1.0), 0.0)
        el = ellipe(m)
        a = np.sqrt(l1)
        k1 = np.where(zero, 0.0, 4.0 * a / math.pi * (2.0 * el / 3.0 - yrd / 9.0))
        k2 = np.where(zero, 0.0, 4.0 * a / math.pi * (el / 3.0 + yrd / 9.0))
        dd = np.where(diff > 0.0, diff, 1.0)
        c2 = np.where(diff > 0.0, (s11 - s22) / dd, 0.0)  # cos 2φ, sin 2φ of the major axis
        s2 = np.where(diff > 0.0, 2.0 * s12 / dd, 0.0)
    h = 0.5 * (k1 - k2)
    K = np.empty(X.shape[:-1] + (2, 2))
    K[..., 0, 0] = k2 + h * (1.0 + c2)
    K[..., 1, 1] = k2 + h * (1.0 - c2)
    K[..., 0, 1] = K[..., 1, 0] = h * s2
    return K


def _drag_matrix_jacobian(X: FloatArray) -> FloatArray:
    """∂K/∂X_k by central differences of :func:`drag_matrix`, shape (..., 4, 2, 2).

    Only Newton's convergence and the continuation's tangent use it (the residual
    itself is exact); the step 1e-6 (1 + max|X|) gives ~1e-11 relative.
    """
    h = 1e-6 * (1.0 + np.max(np.abs(X), axis=-1))[..., None, None]
    steps = np.concatenate([np.eye(4), -np.eye(4)]) * h  # (..., 8, 4): all eight in one call
    K = _drag_matrix(X[..., None, :] + steps)
    return (K[..., :4, :, :] - K[..., 4:, :, :]) / (2.0 * h[..., None])


# -- the general Ritz conditions ----------------------------------------------------


@overload
def ritz_residual(
    model: HBModel, nu: ArrayLike, forcing: float, X: ArrayLike, *, jacobian: Literal[False] = False
) -> FloatArray: ...
@overload
def ritz_residual(
    model: HBModel, nu: ArrayLike, forcing: float, X: ArrayLike, *, jacobian: Literal[True]
) -> tuple[FloatArray, FloatArray, FloatArray]: ...


def ritz_residual(
    model: HBModel, nu: ArrayLike, forcing: float, X: ArrayLike, *, jacobian: bool = False
) -> FloatArray | tuple[FloatArray, FloatArray, FloatArray]:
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
        ρ (:mod:`sloshsim.response`); zero at a harmonic-balance solution.  The
        averages are computed by an N-point rule exact for the trigonometric
        polynomials involved (N = 4p + 8 > 2p + 2, their degree).
        With a drag δ the residual gains ν² δ M(q) K q′, K = :func:`drag_matrix`
        (the drag's equivalent damping, docs/harmonic_balance.md §4a), whose
        ∂K/∂X in the Jacobian is by central differences.
    """
    bm = hb_equivalent(model)
    p = _order(bm)
    C2, al, ga = bm.C**2, bm.alpha, bm.gamma
    X = np.asarray(X, dtype=float)
    nu = np.asarray(nu, dtype=float)[..., None]  # (..., 1) over nodes
    N = 4 * p + 8
    tau = 2.0 * np.pi * np.arange(N) / N
    c, s = np.cos(tau), np.sin(tau)
    ac = X[..., [0, 2]]
    as_ = X[..., [1, 3]]
    q = ac[..., None, :] * c[:, None] + as_[..., None, :] * s[:, None]  # (..., N, 2)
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
    rho = (
        nu2[..., None] * Mddq
        + 2 * ga * nu[..., None] * Mdq
        + nu2[..., None] * C2 * v2[..., None] * q
        + sig[..., None] * q
    )
    dr = bm.drag
    if dr:
        K = _drag_matrix(X)
        Kdq = np.einsum("...ij,...nj->...ni", K, dq)
        q_Kdq = np.sum(q * Kdq, axis=-1)
        MKdq = Kdq + C2 * q * q_Kdq[..., None]
        rho = rho + dr * nu2[..., None] * MKdq
    rho[..., 0] -= nu2 * forcing * c
    basis = np.stack([c, s], axis=0)  # (2, N)
    proj = 2.0 / N * np.einsum("...ni,kn->...ik", rho, basis)  # (..., 2 comps, 2 harmonics)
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
    J_q = (
        n2 * C2 * (q_ddq[..., None, None] * eye + qq_dd)
        + 2 * ga * n1 * C2 * (q_dq[..., None, None] * eye + qq_d)
        + (n2 * C2 * v2[..., None, None] + sig[..., None, None]) * eye
        + q[..., :, None] * grad_sig[..., None, :]
    )
    if dr:
        J_dq = J_dq + dr * n2 * np.einsum("...nij,...jk->...nik", M, K)
        J_q = J_q + dr * n2 * C2 * (q_Kdq[..., None, None] * eye + q[..., :, None] * Kdq[..., None, :])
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
    drho = (
        np.einsum("...nij,njk->...nik", J_q - J_ddq, dq_dX)  # q'' = −q
        + np.einsum("...nij,njk->...nik", J_dq, ddq_dX)
    )
    if dr:
        # K depends on the orbit: ν² δ M (∂K/∂X_k) q′
        dK = _drag_matrix_jacobian(X)
        dKdq = np.einsum("...kij,...nj->...nik", dK, dq)
        drho = drho + dr * n2 * np.einsum("...nij,...njk->...nik", M, dKdq)
    Jx = 2.0 / N * np.einsum("...nik,hn->...ihk", drho, basis).reshape(drho.shape[:-3] + (4, 4))
    drho_dnu = 2 * nu[..., None] * (Mddq + C2 * v2[..., None] * q) + 2 * ga * Mdq
    if dr:
        drho_dnu = drho_dnu + 2 * dr * nu[..., None] * MKdq
    drho_dnu[..., 0] -= 2 * nu * forcing * c
    Jn = (2.0 / N * np.einsum("...ni,kn->...ik", drho_dnu, basis)).reshape(R.shape)
    return R, Jx, Jn


# -- real roots of many polynomials ------------------------------------------------


def _roots_rows(C: ArrayLike) -> list[FloatArray]:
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
        x = np.where(real, z.real, np.nan).T  # (k, m)
        dc = c[:, 1:] * np.arange(1, k + 1)
        for _ in range(3):
            d = P.polyval(x, dc.T, tensor=False)
            x = np.where(d != 0, x - P.polyval(x, c.T, tensor=False) / np.where(d != 0, d, 1.0), x)
        x = np.sort(x, axis=0)  # NaN last
        keep = np.isfinite(x)
        keep[1:] &= x[1:] != x[:-1]  # distinct (np.unique per row, without its cost)
        for j, r in enumerate(rows):
            out[r] = x[keep[:, j], j]
    return out
