"""Harmonic-balance predictions for fitting: amplitudes, their stability, regime margins.

The fit of response points needs, at every trial parameter set and in
milliseconds, (1) the harmonic-balance amplitude that a measured point
belongs to and (2) which steady motions are stable at a point, to judge an
observed regime.  Exact periodic orbits and their Floquet multipliers
(:mod:`sloshsim.stability`) cost seconds per frequency; they check the fit
afterwards.  Here stability comes from the *slow flow* of the one-harmonic
ansatz (Krylov–Bogoliubov averaging; derivation in ``docs/calibration.md`` §2):
with q = a cos θ + b sin θ, q′ = −a sin θ + b cos θ (θ = Ωt, ′ = d/dθ) and ρ
the residual of :mod:`sloshsim.response`,

    a′ =  ⟨sin θ · M(q)⁻¹ ρ⟩ / ν²,     b′ = −⟨cos θ · M(q)⁻¹ ρ⟩ / ν²,

and a harmonic-balance solution X = (A, B, D, E) is stable when every
eigenvalue of the Jacobian of this flow has a negative real part.  For planar
solutions its out-of-plane block gives the Mathieu tongue, and the jumps (folds)
come from the same averaging of ρ itself (:func:`planar_in_plane_matrix`), whose
fixed points are exactly the planar solutions; for rotary ones it gives the torus point where the
swirl turns erratic.  Against the exact Floquet edges of the default tank's
regime map (C = 1.8, α = 2/3, γ = 0.005) the edges agree within 4e-4 in ν
(tests/test_calibrate.py).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal, overload

import numpy as np

from .. import response
from .._typing import ArrayLike, FloatArray
from ..response._planar import PLANAR_DRAG

if TYPE_CHECKING:
    from ..model import BauerModel
    from ._common import BoolArray

__all__ = [
    "slow_flow_matrix",
    "slow_flow_growth",
    "planar_in_plane_matrix",
    "Solutions",
    "solutions",
    "growths",
    "polish_nonplanar",
    "margins",
    "label",
    "STABLE_TOL",
]

#: An eigenvalue of the slow flow counts as decaying when Re λ <= STABLE_TOL (in units of
#: 1/θ): the undamped model's neutral eigenvalues come out at ~1e-10.
STABLE_TOL = 1e-8

_N = 64
_TAU = 2.0 * np.pi * np.arange(_N) / _N
_COS, _SIN = np.cos(_TAU), np.sin(_TAU)


def _averaged(model: BauerModel, nu: ArrayLike, f: float, X: ArrayLike) -> FloatArray:
    """(⟨cos (M⁻¹ρ)_η⟩, ⟨sin (M⁻¹ρ)_η⟩, ⟨cos (M⁻¹ρ)_ζ⟩, ⟨sin (M⁻¹ρ)_ζ⟩), shape (..., 4)."""
    C2, al, ga, p = model.C**2, model.alpha, model.gamma, model.order
    X = np.asarray(X, dtype=float)
    nu = np.asarray(nu, dtype=float)[..., None]
    A, B, D, E = (X[..., k, None] for k in range(4))
    eta, zeta = A * _COS + B * _SIN, D * _COS + E * _SIN
    de, dz = -A * _SIN + B * _COS, -D * _SIN + E * _COS
    r2 = eta * eta + zeta * zeta
    v2 = de * de + dz * dz
    sig = 1.0 + al * r2 ** (p - 1) if p > 1 else 1.0 + al + 0.0 * r2
    # ρ = ν² M q″ + 2γν M q′ + ν² C² |q′|² q + σ q − ν² f cos θ e_η with q″ = −q;
    # M⁻¹ρ = ν² q″ + 2γν q′ + M⁻¹(ν² C² |q′|² q + σ q − ν² f cos θ e_η).
    g1 = nu * nu * C2 * v2 * eta + sig * eta - nu * nu * f * _COS
    g2 = nu * nu * C2 * v2 * zeta + sig * zeta
    proj = C2 * (eta * g1 + zeta * g2) / (1.0 + C2 * r2)
    m1 = -nu * nu * eta + 2 * ga * nu * de + g1 - proj * eta
    m2 = -nu * nu * zeta + 2 * ga * nu * dz + g2 - proj * zeta
    if model.drag:
        # The drag M δ w q̇ is, like the viscous term, inside M: M⁻¹ρ gains δ ν² w′ q′ with
        # w′ = √(|q′|² + C²(q·q′)²) (docs/model.md §4), averaged here exactly, not by harmonic balance.
        dw = model.drag * nu * nu * np.sqrt(v2 + C2 * (eta * de + zeta * dz) ** 2)
        m1 = m1 + dw * de
        m2 = m2 + dw * dz
    return np.stack(
        [np.mean(m1 * _COS, -1), np.mean(m1 * _SIN, -1), np.mean(m2 * _COS, -1), np.mean(m2 * _SIN, -1)], axis=-1
    )


def slow_flow_matrix(model: BauerModel, nu: ArrayLike, f: float, X: ArrayLike) -> FloatArray:
    """Jacobian of the slow flow (a′, b′, d′, e′) at harmonic-balance solutions X, shape (..., 4, 4).

    Parameters
    ----------
    model : BauerModel
    nu : float or array broadcasting with X[..., 0]
        ν = Ω/ω_s.
    f : float
        y0/a.
    X : array (..., 4)
        (A, B, D, E) of η = A cos θ + B sin θ, ζ = D cos θ + E sin θ.

    Returns
    -------
    array (..., 4, 4), per unit θ.  For a planar X it is block-diagonal:
    in-plane (A, B) and out-of-plane (D, E).
    """
    X = np.asarray(X, dtype=float)
    nu = np.broadcast_to(np.asarray(nu, dtype=float), X.shape[:-1])
    h = 1e-7 * np.maximum(1.0, np.max(np.abs(X), axis=-1, keepdims=True))
    J = np.empty(X.shape + (4,))
    for k in range(4):
        e = np.zeros(4)
        e[k] = 1.0
        J[..., :, k] = (_averaged(model, nu, f, X + h * e) - _averaged(model, nu, f, X - h * e)) / (2 * h)
    # (a′, b′) = (P_sin, −P_cos)/ν² per component.
    S = np.zeros((4, 4))
    S[0, 1] = S[2, 3] = 1.0
    S[1, 0] = S[3, 2] = -1.0
    return np.einsum("ij,...jk->...ik", S, J) / (nu * nu)[..., None, None]


def planar_in_plane_matrix(model: BauerModel, nu: ArrayLike, f: float, X: ArrayLike) -> FloatArray:
    """In-plane (A, B) Jacobian of the slow flow whose equilibria are the planar harmonic balance's, (..., 2, 2).

    The averaged flow of :func:`slow_flow_matrix` projects M(q)⁻¹ρ; its equilibria
    are not the Ritz solutions (which project ρ) and, with the drag, it averages the
    exact |q̇| q̇ where the planar harmonic balance uses its equivalent
    γ_eq = γ + (4/3π) δ ν R.  At a planar solution X the Jacobian is then taken off
    the flow's fixed point: near a fold, where the two fixed points part most, its
    verdict on the large-amplitude solution is arbitrary (0.976 of ω_s at 0.17 % of
    the ZARM tank: Re λ ≈ 1e-8 without drag, 2e-4 with δ = 1e-4, while the exact orbit
    nearest the fold is stable).  Here the same averaging projects ρ itself: with
    q = a cos θ + b sin θ and a′ cos θ + b′ sin θ = 0,
    ν² L (a′, b′) = −½ (R_c, R_s), L = 2[[−⟨M s c⟩, ⟨M c²⟩], [−⟨M s²⟩, ⟨M s c⟩]],
    (R_c, R_s) the planar Ritz conditions of :func:`sloshsim.response.ritz_residual`
    with γ → γ_eq.  For M = 1 this is the slow flow of :func:`slow_flow_matrix`; for
    any M its fixed points are the harmonic-balance solutions and its determinant
    vanishes at their folds (:func:`sloshsim.response.planar_folds`), so the middle
    solution between two folds is the saddle and the others are nodes or foci.
    """
    X = np.asarray(X, dtype=float)
    nu = np.broadcast_to(np.asarray(nu, dtype=float), X.shape[:-1])
    base = model.replace(gamma=0.0, drag=0.0)
    unit = model.replace(gamma=1.0, drag=0.0)
    kd = PLANAR_DRAG * model.drag

    def ritz(Y: FloatArray) -> FloatArray:
        r0 = response.ritz_residual(base, nu, f, Y)[..., :2]
        r1 = response.ritz_residual(unit, nu, f, Y)[..., :2]
        geq = model.gamma + kd * nu * np.hypot(Y[..., 0], Y[..., 1])
        return r0 + geq[..., None] * (r1 - r0)

    h = 1e-7 * np.maximum(1.0, np.max(np.abs(X), axis=-1, keepdims=True))
    dR = np.empty(X.shape[:-1] + (2, 2))
    for k in range(2):
        e = np.zeros(4)
        e[k] = 1.0
        dR[..., :, k] = (ritz(X + h * e) - ritz(X - h * e)) / (2 * h)
    eta = X[..., 0, None] * _COS + X[..., 1, None] * _SIN
    M = 1.0 + model.C**2 * eta * eta
    msc, mcc, mss = (2.0 * np.mean(M * w, -1) for w in (_SIN * _COS, _COS * _COS, _SIN * _SIN))
    L = np.stack([np.stack([-msc, mcc], -1), np.stack([-mss, msc], -1)], -2)
    return -0.5 * np.linalg.solve(L, dR) / (nu * nu)[..., None, None]


def _growth(mat: FloatArray) -> FloatArray:
    if mat.shape[0] == 0:
        return np.zeros(0)
    return np.max(np.linalg.eigvals(mat).real, axis=-1)


def slow_flow_growth(
    model: BauerModel,
    nu: ArrayLike,
    f: float,
    X: ArrayLike,
    *,
    block: Literal["all", "in-plane", "out-of-plane"] = "all",
) -> FloatArray:
    """Largest real part of the slow flow's eigenvalues at X (..., 4): negative when stable.

    ``block`` "all" (default), "in-plane" ((A, B) block) or "out-of-plane" ((D, E) block,
    meaningful for planar X only).  Per unit θ = Ωt.
    """
    mat = slow_flow_matrix(model, nu, f, X)
    if block == "in-plane":
        mat = mat[..., :2, :2]
    elif block == "out-of-plane":
        mat = mat[..., 2:, 2:]
    flat = mat.reshape((-1,) + mat.shape[-2:])
    return _growth(flat).reshape(mat.shape[:-2])


class Solutions:
    """Every harmonic-balance solution at frequencies ``nu`` (n,) for one y0/a, with its growth rate.

    Attributes
    ----------
    nu : (n,)
    planar : list of (k_i, 4) arrays, the planar solutions (D = E = 0) at each ν.
    planar_growth : list of (k_i,) arrays, max Re λ of the slow flow (all four directions).
    planar_in_plane : list of (k_i,) arrays, max Re λ of the in-plane flow whose equilibria
        the planar solutions are (:func:`planar_in_plane_matrix`).
    nonplanar : list of (m_i, 4) arrays (E > 0 of each mirror pair).
    nonplanar_growth : list of (m_i,) arrays.
    """

    def __init__(
        self,
        nu: FloatArray,
        planar: list[FloatArray],
        planar_growth: list[FloatArray],
        planar_in_plane: list[FloatArray],
        nonplanar: list[FloatArray],
        nonplanar_growth: list[FloatArray],
    ) -> None:
        self.nu = nu
        self.planar = planar
        self.planar_growth = planar_growth
        self.planar_in_plane = planar_in_plane
        self.nonplanar = nonplanar
        self.nonplanar_growth = nonplanar_growth


def _rows(arr4: FloatArray) -> list[FloatArray]:
    return [row[np.all(np.isfinite(row), axis=1)] for row in arr4]


@overload
def _row_growths(
    model: BauerModel, f: float, nu: ArrayLike, rows: Sequence[FloatArray], *, in_plane: Literal[False] = False
) -> list[FloatArray]: ...
@overload
def _row_growths(
    model: BauerModel, f: float, nu: ArrayLike, rows: Sequence[FloatArray], *, in_plane: Literal[True]
) -> tuple[list[FloatArray], list[FloatArray]]: ...
def _row_growths(
    model: BauerModel, f: float, nu: ArrayLike, rows: Sequence[FloatArray], *, in_plane: bool = False
) -> list[FloatArray] | tuple[list[FloatArray], list[FloatArray]]:
    """max Re λ of every solution of every row in one vectorized call, split back per row.

    Returns the list of (k_i,) arrays of the full slow flow and, with ``in_plane`` (planar
    rows only), also that of the in-plane flow of :func:`planar_in_plane_matrix`.
    """
    counts = [len(r) for r in rows]
    if sum(counts) == 0:
        empty = [np.zeros(0) for _ in rows]
        return (empty, list(empty)) if in_plane else empty
    X = np.concatenate([r for r in rows if len(r)])
    nus = np.repeat(np.asarray(nu, dtype=float), counts)
    mat = slow_flow_matrix(model, nus, f, X)
    cuts = np.cumsum(counts)[:-1]
    full = np.split(np.max(np.linalg.eigvals(mat).real, axis=-1), cuts)
    if not in_plane:
        return full
    inp = np.max(np.linalg.eigvals(planar_in_plane_matrix(model, nus, f, X)).real, axis=-1)
    return full, np.split(inp, cuts)


def growths(model: BauerModel, f: float, nu: ArrayLike, rows: Sequence[FloatArray]) -> list[FloatArray]:
    """max Re λ of the slow flow for every solution of ``rows`` (a list over ``nu`` of (k_i, 4) arrays)."""
    return _row_growths(model, f, nu, rows)


def solutions(model: BauerModel, f: float, nu: ArrayLike, *, nonplanar: bool = True) -> Solutions:
    """Planar (closed form) and, if asked, nonplanar (damped Ritz, solved numerically) solutions."""
    nu = np.asarray(nu, dtype=float)
    pr = response.planar(model, nu, f)
    P = np.stack([pr.A, pr.B, np.zeros_like(pr.A), np.zeros_like(pr.A)], axis=-1)
    planar = _rows(P)
    pg, pin = _row_growths(model, f, nu, planar, in_plane=True)
    if nonplanar:
        npr = response.nonplanar(model, nu, f)
        nonpl = _rows(np.stack([npr.A, npr.B, npr.D, npr.E], axis=-1))
        ng = _row_growths(model, f, nu, nonpl)
    else:
        nonpl = [np.zeros((0, 4)) for _ in nu]
        ng = [np.zeros(0) for _ in nu]
    return Solutions(nu, planar, pg, pin, nonpl, ng)


def polish_nonplanar(
    model: BauerModel, nu: ArrayLike, f: float, X0: ArrayLike, *, iters: int = 12, tol: float = 1e-12
) -> tuple[FloatArray, BoolArray]:
    """Newton on the Ritz conditions from nearby solutions X0 (m, 4) at ν (m,); (X, converged (m,)).

    Used for small parameter changes (finite differences), where a full
    search of the nonplanar solutions would cost 0.2 s.  A solution counts as
    converged only if it stays nonplanar and inside the tank.
    """
    X = np.array(X0, dtype=float, copy=True)
    nu = np.asarray(nu, dtype=float)
    if X.size == 0:
        return X, np.zeros(0, bool)
    for _ in range(iters):
        R, Jx, _ = response.ritz_residual(model, nu, f, X, jacobian=True)
        try:
            step = np.linalg.solve(Jx, -R[..., None])[..., 0]
        except np.linalg.LinAlgError:
            return X, np.zeros(len(X), bool)
        X = X + step
        if np.all(np.max(np.abs(step), axis=-1) < tol):
            break
    R = response.ritz_residual(model, nu, f, X)
    ok = (
        (np.max(np.abs(R), axis=-1) < 1e-9)
        & (np.hypot(X[:, 2], X[:, 3]) > 1e-6)
        & (np.linalg.norm(X.reshape(-1, 2, 2), ord=2, axis=(1, 2)) < 1.0)
    )
    return X, ok


#: Growth rate assigned where a kind of solution does not exist: it counts as unstable, and
#: a margin that must be interpolated towards a fold (where the stable solution's rate is
#: ~0) gets an edge within one grid step of it.
_ABSENT = 1e-3


def label(planar_margin: float, rotary_margin: float) -> str:
    """The regime (a :class:`sloshsim.stability.Regime` value) that the two stability margins say."""
    from ..stability import Regime

    planar, rotary = planar_margin > 0, rotary_margin > 0
    if planar and rotary:
        return Regime.BOTH.value
    return (Regime.PLANAR if planar else Regime.ROTARY if rotary else Regime.ERRATIC).value


def margins(sol: Solutions) -> tuple[FloatArray, FloatArray]:
    """(planar, rotary) stability margins at each ν: −(growth rate) of the most stable solution.

    Positive where a stable planar / rotary solution exists; −_ABSENT where none exists at all.
    """
    pm = np.array([-np.min(g) if len(g) else -_ABSENT for g in sol.planar_growth])
    rm = np.array([-np.min(g) if len(g) else -_ABSENT for g in sol.nonplanar_growth])
    return pm, rm
