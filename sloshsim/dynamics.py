"""The equations of motion of one Bauer slosh mass (docs/model.md §4, eqs. 2.12–2.13).

State ``s = (η, ζ, η̇, ζ̇)`` in physical time (rates in 1/s), q = (η, ζ) = (y, z)/a
in the tank frame.  With M(q) = I + C² q qᵀ and F(t) = −ÿ_T(t)/a,

    M(q) (q̈ + 2ωγ q̇ + δ w q̇) + C² |q̇|² q + ω² [1 + α |q|^(2p−2)] q = F(t) e_η

so q̈ = −2ωγ q̇ − δ w q̇ + M⁻¹ g with g = F e_η − C²|q̇|² q − ω² σ(q) q,
σ = 1 + α|q|^(2p−2), and M⁻¹ = I − C² q qᵀ / (1 + C²|q|²) (Sherman–Morrison).
δ = ``model.drag`` is the quadratic damping: w = |v|/a = sqrt(|q̇|² + C² (q·q̇)²)
is the mass's speed relative to the paraboloid, so the drag force is
−m δ |v| v / a.  With δ = 0 every drag term is skipped (Bauer's equations, the
same floating-point operations as without the option).

This module is the single place where the equations live: the reference ODE,
the periodic-orbit shooting, the Floquet analysis and the tests all call it.
The Jacobian is analytic (derivation in ``docs/derivations.md``) and written
once, in component arithmetic (``_tangent_entries``): :func:`tangent` evaluates
it over any batch of states, with coefficients per mode and forcing on both
axes (the period map, the planner's shooting), and
:func:`make_variational_rhs` on plain floats, one state at a time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from scipy.integrate import solve_ivp

from ._typing import ArrayLike, FloatArray
from .excitation import Excitation, Harmonic, as_excitation

if TYPE_CHECKING:
    from .model import BauerModel

__all__ = [
    "mass_matrix",
    "mass_matrix_inverse",
    "acceleration",
    "make_rhs",
    "Coefficients",
    "tangent",
    "jacobian",
    "energy",
    "flow",
    "flow_with_monodromy",
    "make_variational_rhs",
]


def mass_matrix(C: float, q: ArrayLike) -> FloatArray:
    """M(q) = I + C² q qᵀ, shape (..., 2, 2)."""
    q = np.asarray(q, dtype=float)
    return np.eye(2) + C * C * q[..., :, None] * q[..., None, :]


def mass_matrix_inverse(C: float, q: ArrayLike) -> FloatArray:
    """M(q)⁻¹ = I − C² q qᵀ / (1 + C²|q|²), shape (..., 2, 2)."""
    q = np.asarray(q, dtype=float)
    c2 = C * C
    denom = 1.0 + c2 * np.sum(q * q, axis=-1)
    return np.eye(2) - c2 * q[..., :, None] * q[..., None, :] / denom[..., None, None]


def _spring_factor(alpha: float, p: int, r2: float | FloatArray) -> float | FloatArray:
    """σ = 1 + α |q|^(2p−2) (elementwise in r2 = |q|²)."""
    if p == 1:
        return 1.0 + alpha + 0.0 * r2
    return 1.0 + alpha * r2 ** (p - 1)


def acceleration(model: BauerModel, state: ArrayLike, forcing: ArrayLike) -> FloatArray:
    """q̈ for ``state`` (..., 4) and nondimensional forcing F = −ÿ_T/a (1/s², broadcast).

    Vectorized over leading axes; returns shape (..., 2).
    """
    s = np.asarray(state, dtype=float)
    eta, zeta, de, dz = s[..., 0], s[..., 1], s[..., 2], s[..., 3]
    c2 = model.C**2
    w2 = model.omega**2
    r2 = eta * eta + zeta * zeta
    v2 = de * de + dz * dz
    sig = _spring_factor(model.alpha, model.order, r2)
    g1 = np.asarray(forcing, dtype=float) - c2 * v2 * eta - w2 * sig * eta
    g2 = -c2 * v2 * zeta - w2 * sig * zeta
    proj = c2 * (eta * g1 + zeta * g2) / (1.0 + c2 * r2)
    d = 2.0 * model.omega * model.gamma
    q1 = g1 - proj * eta - d * de
    q2 = g2 - proj * zeta - d * dz
    if model.drag:
        dw = model.drag * np.sqrt(v2 + c2 * (eta * de + zeta * dz) ** 2)
        q1 = q1 - dw * de
        q2 = q2 - dw * dz
    return np.stack([q1, q2], axis=-1)


def make_rhs(model: BauerModel, excitation: Excitation) -> Callable[[float, Sequence[float] | FloatArray], list[float]]:
    """``f(t, s)`` for :func:`scipy.integrate.solve_ivp` (scalar arithmetic: fast)."""
    excitation = as_excitation(excitation)  # anything else (a TankMotion, a RigidMotion) in one line
    c2 = model.C**2
    w2 = model.omega**2
    d = 2.0 * model.omega * model.gamma
    alpha = model.alpha
    pm1 = model.order - 1
    forcing = _forcing_function(model, excitation)
    drag = model.drag

    def rhs(t: float, s: Sequence[float] | FloatArray) -> list[float]:
        eta, zeta, de, dz = s
        r2 = eta * eta + zeta * zeta
        sig = 1.0 + alpha * r2**pm1
        k = c2 * (de * de + dz * dz) + w2 * sig
        g1 = forcing(t) - k * eta
        g2 = -k * zeta
        proj = c2 * (eta * g1 + zeta * g2) / (1.0 + c2 * r2)
        return [de, dz, g1 - proj * eta - d * de, g2 - proj * zeta - d * dz]

    def rhs_drag(t: float, s: Sequence[float] | FloatArray) -> list[float]:
        eta, zeta, de, dz = s
        r2 = eta * eta + zeta * zeta
        sig = 1.0 + alpha * r2**pm1
        v2 = de * de + dz * dz
        k = c2 * v2 + w2 * sig
        g1 = forcing(t) - k * eta
        g2 = -k * zeta
        proj = c2 * (eta * g1 + zeta * g2) / (1.0 + c2 * r2)
        qv = eta * de + zeta * dz
        dd = d + drag * math.sqrt(v2 + c2 * qv * qv)
        return [de, dz, g1 - proj * eta - dd * de, g2 - proj * zeta - dd * dz]

    return rhs_drag if drag else rhs


class Coefficients(Protocol):
    """What the equations read of a model: one slosh mass's C, ω, α, γ and order p.

    A :class:`~sloshsim.BauerModel` has them as numbers; the planner's modes
    (:class:`sloshsim.plan._shoot.ModeArrays`) as arrays, one entry per mode, that
    broadcast with the states' leading axes.  The quadratic damping δ is read as
    an optional ``drag`` attribute (number or array; absent: 0).
    """

    @property
    def C(self) -> float | FloatArray: ...
    @property
    def omega(self) -> float | FloatArray: ...
    @property
    def alpha(self) -> float | FloatArray: ...
    @property
    def gamma(self) -> float | FloatArray: ...
    @property
    def order(self) -> int | FloatArray: ...


def _spring(alpha: float, order: int) -> Callable[[Any], tuple[Any, Any]]:
    """r2 ↦ (σ, s) of one slosh mass: σ = 1 + α|q|^(2p−2) and ∇σ = s q, s = α (2p−2) |q|^(2p−4).

    Elementwise in r2 = |q|² (plain floats stay floats).
    """
    p = int(order)
    if p == 1:
        return lambda r2: (1.0 + alpha + 0.0 * r2, 0.0 * r2)
    coef = alpha * (2 * p - 2)
    return lambda r2: (1.0 + alpha * r2 ** (p - 1), coef * r2 ** (p - 2))


def _spring_terms(alpha: Any, order: Any, r2: Any) -> tuple[Any, Any]:
    """(σ, s) of :func:`_spring` for one order or for an array of orders (one per mode) that broadcasts with r2."""
    if np.ndim(order) == 0:
        return _spring(alpha, order)(r2)
    pm1 = np.asarray(order, dtype=float) - 1.0
    sig = 1.0 + alpha * np.where(pm1 > 0, r2 ** np.maximum(pm1, 0.0), 1.0)
    gs = alpha * 2.0 * pm1 * np.where(pm1 > 1, r2 ** np.maximum(pm1 - 1.0, 0.0), 1.0)
    return sig, gs


def _inverse_or_zero(w: Any) -> Any:
    """1/w where w > 0, 0 where w = 0 (a float for a float, else an array)."""
    if np.ndim(w) == 0:
        return 1.0 / w if w > 0.0 else 0.0
    w = np.asarray(w, dtype=float)
    return np.divide(1.0, w, out=np.zeros_like(w), where=w > 0.0)


def _tangent_entries(
    c2: Any, w2: Any, d: Any, sig: Any, gs: Any, e: Any, z: Any, de: Any, dz: Any, f1: Any, f2: Any, dr: Any = 0.0
) -> tuple[Any, ...]:
    """The rates' entries and their derivatives, the one place the Jacobian is written.

    Component arithmetic: it takes plain floats (the variational equations' inner
    loop) or arrays that broadcast (batches of states, one coefficient per mode).
    ``c2`` = C², ``w2`` = ω², ``d`` = 2ωγ, ``sig`` and ``gs`` from
    :func:`_spring_terms`, the state (e, z, de, dz) = (η, ζ, η̇, ζ̇), the forcing
    (f1, f2) on (η, ζ) and ``dr`` = δ, the quadratic damping.  With
    g = F − (C²|q̇|² + ω²σ) q, u = M⁻¹ g and the speed W = sqrt(|q̇|² + C²(q·q̇)²):

    * q̈ = u − 2ωγ q̇ − δ W q̇: (h1, h2);
    * M⁻¹ = I − C² q qᵀ / (1 + C²|q|²): (m00, m01, m11);
    * ∂q̈/∂q = M⁻¹ [∂g/∂q − C² ((q·u) I + q uᵀ)] − δ C² (q·q̇)/W q̇ q̇ᵀ,
      ∂g/∂q = −C²|q̇|² I − ω² (σ I + q ∇σᵀ): (a00, a01, a10, a11);
    * ∂q̈/∂q̇ = −2ωγ I − 2C² M⁻¹ q q̇ᵀ − δ (W I + q̇ (M q̇)ᵀ / W), with
      M⁻¹ q = q / (1 + C²|q|²): (b00, b01, b10, b11).

    The drag −δ W q̇ is O(|q̇|²), so it is differentiable at q̇ = 0 too, with
    derivative 0 (W itself is not: its gradient has no limit there); the entries
    use the exact derivative where W > 0 and that 0 where W = 0.  With δ = 0
    (a number) the drag terms are skipped, not added as zeros.

    Returns (h1, h2, m00, m01, m11, a00, a01, a10, a11, b00, b01, b10, b11).
    """
    r2 = e * e + z * z
    k = c2 * (de * de + dz * dz) + w2 * sig
    g1 = f1 - k * e
    g2 = f2 - k * z
    den = 1.0 + c2 * r2
    proj = c2 * (e * g1 + z * g2) / den
    u1 = g1 - proj * e
    u2 = g2 - proj * z
    m00 = 1.0 - c2 * e * e / den
    m01 = -c2 * e * z / den
    m11 = 1.0 - c2 * z * z / den
    qw = e * u1 + z * u2
    diag = -k - c2 * qw
    e00 = diag - w2 * gs * e * e - c2 * e * u1
    e01 = -w2 * gs * e * z - c2 * e * u2
    e10 = -w2 * gs * z * e - c2 * z * u1
    e11 = diag - w2 * gs * z * z - c2 * z * u2
    a00 = m00 * e00 + m01 * e10
    a01 = m00 * e01 + m01 * e11
    a10 = m01 * e00 + m11 * e10
    a11 = m01 * e01 + m11 * e11
    f = 2.0 * c2 / den
    b00 = -d - f * e * de
    b01 = -f * e * dz
    b10 = -f * z * de
    b11 = -d - f * z * dz
    h1 = u1 - d * de
    h2 = u2 - d * dz
    if np.ndim(dr) or dr:
        qv = e * de + z * dz
        W = (de * de + dz * dz + c2 * qv * qv) ** 0.5
        dW = dr * W
        h1 = h1 - dW * de
        h2 = h2 - dW * dz
        inv = dr * _inverse_or_zero(W)
        # ∂(δW q̇)/∂q = δ C² (q·q̇)/W q̇ q̇ᵀ; ∂(δW q̇)/∂q̇ = δ W I + δ q̇ (M q̇)ᵀ / W.
        cq = inv * c2 * qv
        a00 = a00 - cq * de * de
        a01 = a01 - cq * de * dz
        a10 = a10 - cq * dz * de
        a11 = a11 - cq * dz * dz
        p1 = inv * (de + c2 * qv * e)
        p2 = inv * (dz + c2 * qv * z)
        b00 = b00 - dW - de * p1
        b01 = b01 - de * p2
        b10 = b10 - dz * p1
        b11 = b11 - dW - dz * p2
    return h1, h2, m00, m01, m11, a00, a01, a10, a11, b00, b01, b10, b11


def tangent(
    model: Coefficients, state: ArrayLike, forcing: ArrayLike = 0.0, cross: ArrayLike = 0.0
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The rates ṡ, their Jacobian ∂ṡ/∂s and ∂ṡ/∂F at ``state`` (..., 4), vectorized over its leading axes.

    ``forcing`` is F = −ÿ_T/a on η and ``cross`` the same across the excitation
    axis, on ζ (1/s², each broadcast to the leading axes; a move in the plane has
    both).  ``model``'s coefficients may be arrays that broadcast with the leading
    axes (:class:`Coefficients`).

    Returns
    -------
    rates : (..., 4) ṡ = (η̇, ζ̇, η̈, ζ̈).
    jacobian : (..., 4, 4) ∂ṡ/∂s (docs/derivations.md).
    forcing_gain : (..., 4, 2) ∂ṡ/∂(F_η, F_ζ): zero over M⁻¹.
    """
    s = np.asarray(state, dtype=float)
    e, z, de, dz = s[..., 0], s[..., 1], s[..., 2], s[..., 3]
    c2 = np.asarray(model.C, dtype=float) ** 2
    omega = np.asarray(model.omega, dtype=float)
    d = 2.0 * omega * np.asarray(model.gamma, dtype=float)
    sig, gs = _spring_terms(np.asarray(model.alpha, dtype=float), model.order, e * e + z * z)
    f1 = np.asarray(forcing, dtype=float)
    f2 = np.asarray(cross, dtype=float)
    drag = getattr(model, "drag", 0.0)
    dr = np.asarray(drag, dtype=float) if np.ndim(drag) else float(drag)
    h1, h2, m00, m01, m11, a00, a01, a10, a11, b00, b01, b10, b11 = _tangent_entries(
        c2, omega * omega, d, sig, gs, e, z, de, dz, f1, f2, dr
    )
    lead = np.broadcast_shapes(e.shape, np.shape(h1), np.shape(a00), np.shape(b00))
    rates = np.empty(lead + (4,))
    rates[..., 0] = de
    rates[..., 1] = dz
    rates[..., 2] = h1
    rates[..., 3] = h2
    J = np.zeros(lead + (4, 4))
    J[..., 0, 2] = J[..., 1, 3] = 1.0
    J[..., 2, 0] = a00
    J[..., 2, 1] = a01
    J[..., 3, 0] = a10
    J[..., 3, 1] = a11
    J[..., 2, 2] = b00
    J[..., 2, 3] = b01
    J[..., 3, 2] = b10
    J[..., 3, 3] = b11
    gain = np.zeros(lead + (4, 2))
    gain[..., 2, 0] = m00
    gain[..., 2, 1] = gain[..., 3, 0] = m01
    gain[..., 3, 1] = m11
    return rates, J, gain


def jacobian(model: Coefficients, state: ArrayLike, forcing: ArrayLike = 0.0, cross: ArrayLike = 0.0) -> FloatArray:
    """∂ṡ/∂s at ``state`` (..., 4) with forcing F = −ÿ_T/a (broadcast): shape (..., 4, 4).

    One state gives one 4×4 matrix, n states (n, 4) a batch (n, 4, 4).  With u = M⁻¹ g:
    ∂q̈/∂q̇ = −2ωγ I − 2C² M⁻¹ q q̇ᵀ and ∂q̈/∂q = M⁻¹ [∂g/∂q − C² ((q·u) I + q uᵀ)],
    where ∂g/∂q = −C²|q̇|² I − ω² (σ I + q ∇σᵀ), ∇σ = α (2p−2) |q|^(2p−4) q; the
    drag's terms (δ > 0) are in :func:`_tangent_entries` (0 where q̇ = 0).
    ``cross`` is the forcing on ζ (a move in the plane).  See :func:`tangent`.
    """
    return tangent(model, state, forcing, cross)[1]


def energy(model: BauerModel, state: ArrayLike) -> FloatArray:
    """E = ½ q̇ᵀ M q̇ + ½ ω² |q|² + (α ω² / 2p) |q|^(2p), per unit m_s a² (1/s²).

    Multiply by m_s a² for joules.  Vectorized over leading axes of ``state``.
    Unforced, dE/dt = −(2ωγ W² + δ W³) with W² = q̇ᵀ M q̇ (W = |v|/a, the speed).
    """
    s = np.asarray(state, dtype=float)
    eta, zeta, de, dz = s[..., 0], s[..., 1], s[..., 2], s[..., 3]
    r2 = eta * eta + zeta * zeta
    p = model.order
    w2 = model.omega**2
    kin = 0.5 * (de * de + dz * dz + model.C**2 * (eta * de + zeta * dz) ** 2)
    pot = 0.5 * w2 * r2 + model.alpha * w2 / (2 * p) * r2**p
    return kin + pot


# -- flows for shooting and Floquet analysis ---------------------------------


def flow(
    model: BauerModel,
    excitation: Excitation,
    state0: ArrayLike,
    t0: float,
    t1: float,
    *,
    rtol: float = 1e-11,
    atol: float = 1e-13,
) -> FloatArray:
    """State at ``t1`` starting from ``state0`` at ``t0`` (DOP853)."""
    rhs = make_rhs(model, excitation)
    s0 = np.asarray(state0, float)
    _check_start(rhs, t0, s0)
    sol = solve_ivp(rhs, (t0, t1), s0, method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"integration failed: {sol.message}")
    return sol.y[:, -1]


def _check_start(rhs: Callable[[float, Any], Any], t0: float, y0: FloatArray) -> None:
    """RuntimeError unless the rates ``rhs(t0, y0)`` at the start of a flow are finite.

    From non-finite rates at its first point solve_ivp's first step is NaN and
    it rejects that step for ever (a NaN or infinite excitation, or a
    non-finite ``state0``, would hang the flow); non-finite rates later on
    only shorten its steps until it gives up.  One evaluation per flow.
    """
    if not np.all(np.isfinite(rhs(t0, y0))):
        raise RuntimeError(
            f"integration failed: the equations' rates are non-finite at the start, t = {t0:g} s "
            "(a non-finite or out-of-domain start state, or the excitation's acceleration NaN or infinite there?)"
        )


def _forcing_function(model: BauerModel, excitation: Excitation) -> Callable[[float], float]:
    """F(t) = −ÿ_T(t)/a as a scalar function (harmonic forcing inlined)."""
    inv_a = 1.0 / model.radius
    if isinstance(excitation, Harmonic):
        amp = excitation.frequency**2 * excitation.amplitude * inv_a
        Om = excitation.frequency
        return lambda t: amp * math.cos(Om * t)
    acc = excitation.acceleration
    return lambda t: -acc(t) * inv_a


def make_variational_rhs(model: BauerModel, excitation: Excitation) -> Callable[[float, FloatArray], FloatArray]:
    """``f(t, y)`` for y = (s, Φ row-major) (20,): ṡ and Φ̇ = J(s, t) Φ.

    The Jacobian of :func:`jacobian` in scalar arithmetic (the same entries, one
    state at a time): a few times faster than building 4×4 arrays at every
    evaluation, which is what shooting and Floquet analysis spend their time on.
    """
    c2 = model.C**2
    w2 = model.omega**2
    d = 2.0 * model.omega * model.gamma
    dr = model.drag
    spring = _spring(model.alpha, model.order)
    forcing = _forcing_function(model, excitation)
    entries = _tangent_entries

    def rhs(t: float, y: FloatArray) -> FloatArray:
        eta, zeta, de, dz = y[0], y[1], y[2], y[3]
        sig, gs = spring(eta * eta + zeta * zeta)
        h1, h2, _, _, _, a00, a01, a10, a11, b00, b01, b10, b11 = entries(
            c2, w2, d, sig, gs, eta, zeta, de, dz, forcing(t), 0.0, dr
        )
        P0, P1, P2, P3 = y[4:8], y[8:12], y[12:16], y[16:20]
        out = np.empty(20)
        out[0] = de
        out[1] = dz
        out[2] = h1
        out[3] = h2
        out[4:8] = P2
        out[8:12] = P3
        out[12:16] = a00 * P0 + a01 * P1 + b00 * P2 + b01 * P3
        out[16:20] = a10 * P0 + a11 * P1 + b10 * P2 + b11 * P3
        return out

    return rhs


def flow_with_monodromy(
    model: BauerModel,
    excitation: Excitation,
    state0: ArrayLike,
    t0: float,
    t1: float,
    *,
    rtol: float = 1e-11,
    atol: float = 1e-13,
) -> tuple[FloatArray, FloatArray]:
    """State at ``t1`` and the state-transition matrix Φ(t1, t0) = ∂s(t1)/∂s(t0).

    Integrates the variational equations Φ̇ = J(s, t) Φ with the analytic
    Jacobian beside the state (20 equations, :func:`make_variational_rhs`).
    Over one forcing period of a periodic orbit Φ is the monodromy matrix.
    """
    y0 = np.concatenate([np.asarray(state0, float), np.eye(4).ravel()])
    rhs = make_variational_rhs(model, excitation)
    _check_start(rhs, t0, y0)
    sol = solve_ivp(rhs, (t0, t1), y0, method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"integration failed: {sol.message}")
    return sol.y[:4, -1], sol.y[4:, -1].reshape(4, 4)
