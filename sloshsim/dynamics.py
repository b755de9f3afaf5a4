"""The equations of motion of one Bauer slosh mass (MODEL.md §4, eqs. 2.12–2.13).

State ``s = (η, ζ, η̇, ζ̇)`` in physical time (rates in 1/s), q = (η, ζ) = (y, z)/a
in the tank frame.  With M(q) = I + C² q qᵀ and F(t) = −ÿ_T(t)/a,

    M(q) (q̈ + 2ωγ q̇) + C² |q̇|² q + ω² [1 + α |q|^(2p−2)] q = F(t) e_η

so q̈ = −2ωγ q̇ + M⁻¹ g with g = F e_η − C²|q̇|² q − ω² σ(q) q, σ = 1 + α|q|^(2p−2),
and M⁻¹ = I − C² q qᵀ / (1 + C²|q|²) (Sherman–Morrison).

This module is the single place where the equations live: the reference ODE,
the periodic-orbit shooting, the Floquet analysis and the tests all call it.
The Jacobian is analytic (derivation in ``docs/derivations.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.integrate import solve_ivp

from ._typing import ArrayLike, FloatArray
from .excitation import Excitation, Harmonic

if TYPE_CHECKING:
    from .model import BauerModel

__all__ = [
    "mass_matrix",
    "mass_matrix_inverse",
    "acceleration",
    "make_rhs",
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
    return np.stack([g1 - proj * eta - d * de, g2 - proj * zeta - d * dz], axis=-1)


def make_rhs(model: BauerModel, excitation: Excitation) -> Callable[[float, Sequence[float] | FloatArray], list[float]]:
    """``f(t, s)`` for :func:`scipy.integrate.solve_ivp` (scalar arithmetic: fast)."""
    c2 = model.C**2
    w2 = model.omega**2
    d = 2.0 * model.omega * model.gamma
    alpha = model.alpha
    pm1 = model.order - 1
    forcing = _forcing_function(model, excitation)

    def rhs(t: float, s: Sequence[float] | FloatArray) -> list[float]:
        eta, zeta, de, dz = s
        r2 = eta * eta + zeta * zeta
        sig = 1.0 + alpha * r2**pm1
        k = c2 * (de * de + dz * dz) + w2 * sig
        g1 = forcing(t) - k * eta
        g2 = -k * zeta
        proj = c2 * (eta * g1 + zeta * g2) / (1.0 + c2 * r2)
        return [de, dz, g1 - proj * eta - d * de, g2 - proj * zeta - d * dz]

    return rhs


def jacobian(model: BauerModel, state: ArrayLike, forcing: float) -> FloatArray:
    """∂ṡ/∂s (4×4) at one ``state`` with forcing F = −ÿ_T/a.

    With w = M⁻¹ g:  ∂q̈/∂q̇ = −2ωγ I − 2C² M⁻¹ q q̇ᵀ and
    ∂q̈/∂q = M⁻¹ [∂g/∂q − C² ((q·w) I + q wᵀ)], where
    ∂g/∂q = −C²|q̇|² I − ω² (σ I + q ∇σᵀ), ∇σ = α (2p−2) |q|^(2p−4) q.
    """
    s = np.asarray(state, dtype=float)
    q = s[:2]
    dq = s[2:]
    C = model.C
    c2 = C * C
    w2 = model.omega**2
    p = model.order
    r2 = float(q @ q)
    v2 = float(dq @ dq)
    sig = float(_spring_factor(model.alpha, p, r2))
    g = np.array([forcing, 0.0]) - (c2 * v2 + w2 * sig) * q
    Minv = mass_matrix_inverse(C, q)
    w = Minv @ g
    if p == 1:
        grad_sig = np.zeros(2)
    else:
        grad_sig = model.alpha * (2 * p - 2) * r2 ** (p - 2) * q
    dg_dq = -(c2 * v2 + w2 * sig) * np.eye(2) - w2 * np.outer(q, grad_sig)
    dM_w = c2 * (float(q @ w) * np.eye(2) + np.outer(q, w))
    J = np.zeros((4, 4))
    J[0, 2] = J[1, 3] = 1.0
    J[2:, :2] = Minv @ (dg_dq - dM_w)
    J[2:, 2:] = -2.0 * model.omega * model.gamma * np.eye(2) - 2.0 * c2 * Minv @ np.outer(q, dq)
    return J


def energy(model: BauerModel, state: ArrayLike) -> FloatArray:
    """E = ½ q̇ᵀ M q̇ + ½ ω² |q|² + (α ω² / 2p) |q|^(2p), per unit m_s a² (1/s²).

    Multiply by m_s a² for joules.  Vectorized over leading axes of ``state``.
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

    The Jacobian of :func:`jacobian` written in scalar arithmetic, using
    M⁻¹ q = q / (1 + C²|q|²) so that ∂q̈/∂q̇ = −2ωγ I − 2C² q q̇ᵀ / (1 + C²|q|²):
    a few times faster than building 4×4 arrays at every evaluation, which is
    what shooting and Floquet analysis spend their time on.
    """
    c2 = model.C**2
    w2 = model.omega**2
    d = 2.0 * model.omega * model.gamma
    alpha = model.alpha
    p = model.order
    pm1 = p - 1
    gs_coef = alpha * (2 * p - 2)
    forcing = _forcing_function(model, excitation)

    def rhs(t: float, y: FloatArray) -> FloatArray:
        eta, zeta, de, dz = y[0], y[1], y[2], y[3]
        r2 = eta * eta + zeta * zeta
        sig = 1.0 + alpha * r2**pm1
        k = c2 * (de * de + dz * dz) + w2 * sig
        g1 = forcing(t) - k * eta
        g2 = -k * zeta
        den = 1.0 + c2 * r2
        proj = c2 * (eta * g1 + zeta * g2) / den
        u1 = g1 - proj * eta
        u2 = g2 - proj * zeta
        # M⁻¹ entries
        m00 = 1.0 - c2 * eta * eta / den
        m01 = -c2 * eta * zeta / den
        m11 = 1.0 - c2 * zeta * zeta / den
        # ∂g/∂q − C²((q·w) I + q wᵀ)
        gs = gs_coef * r2 ** (p - 2) if p >= 2 else 0.0
        qw = eta * u1 + zeta * u2
        diag = -k - c2 * qw
        e00 = diag - w2 * gs * eta * eta - c2 * eta * u1
        e01 = -w2 * gs * eta * zeta - c2 * eta * u2
        e10 = -w2 * gs * zeta * eta - c2 * zeta * u1
        e11 = diag - w2 * gs * zeta * zeta - c2 * zeta * u2
        a00 = m00 * e00 + m01 * e10
        a01 = m00 * e01 + m01 * e11
        a10 = m01 * e00 + m11 * e10
        a11 = m01 * e01 + m11 * e11
        f = 2.0 * c2 / den
        b00 = -d - f * eta * de
        b01 = -f * eta * dz
        b10 = -f * zeta * de
        b11 = -d - f * zeta * dz
        P0, P1, P2, P3 = y[4:8], y[8:12], y[12:16], y[16:20]
        out = np.empty(20)
        out[0] = de
        out[1] = dz
        out[2] = u1 - d * de
        out[3] = u2 - d * dz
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
