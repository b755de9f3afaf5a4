"""Shooting for the planner: the slosh modes under a parameterized path, with exact sensitivities.

The path's parameters p (spline coefficients and the duration T) set the tank's
inputs u(τ) on normalized time τ = t/T ∈ [0, 1]; every mode obeys
dx/dτ = T f(x, u(τ)).  Fixed-step RK4 integrates the modes together with their
sensitivities S = ∂x/∂p, by the same RK4 stages (the variational equations
dS/dτ = T (f_x S + f_u ∂u/∂p) + f ∂T/∂p), so that S is the exact derivative of
the discrete solution and the optimizer's gradients agree with its values to
round-off.  Three sets of equations, all the reference engine's:

* ``"lateral"``: a straight lateral move, each mode in the excitation plane,
  x = (η, η̇): η̈ = (F − (C²η̇² + ω²σ)η)/(1 + C²η²) − 2ωγη̇, F = −ÿ/a,
  σ = 1 + α η^(2p−2) (sloshsim.dynamics with ζ ≡ 0, which a planar move keeps);
* ``"planar"``: a move in the plane, x = (η, ζ, η̇, ζ̇), forcing (−ÿ/a, −ẍ/a)
  on (η, ζ): the full equations (2.12–2.13) with a second forcing component, and
  their Jacobian, from :func:`sloshsim.dynamics.tangent`;
* ``"tilt"``: lateral move and pitch, x = (η, η̇), the total system's exact
  pitch kinematics (sloshsim._total_eqs), derivatives by complex step;
* ``"rigid"``: any rigid motion, x = (η, ζ, η̇, ζ̇) in the tank frame, inputs the
  drive (f, Ω, Ω̇) of :mod:`sloshsim._rigid_eqs` (the reference engine's equations
  under a RigidMotion), derivatives by complex step; the map from a path's
  parameters to the drive is :mod:`sloshsim.plan._rigid`'s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING, Literal, TypeAlias, get_args

import numpy as np

from .. import _rigid_eqs as reqs
from .. import _total_eqs as eqs
from .._typing import ArrayLike, FloatArray
from ..dynamics import tangent

if TYPE_CHECKING:
    from ..model import BauerModel

__all__ = ["ModeArrays", "KINDS", "N_INPUTS", "N_STATES", "rhs", "shoot"]

#: The four sets of equations.
Kind: TypeAlias = Literal["lateral", "planar", "tilt", "rigid"]
#: Every mode's state, as the forward pass holds it: one tuple of nx floats per mode.
ModeStates: TypeAlias = Sequence[Sequence[float]]
#: The forward pass's right-hand side: every mode's state rates at the inputs u.
Forward: TypeAlias = Callable[[ModeStates, Sequence[float]], Sequence[tuple[float, ...]]]
#: (f, f_x, f_u) of :func:`rhs`.
Derivatives: TypeAlias = tuple[FloatArray, FloatArray, FloatArray]

KINDS: tuple[Kind, ...] = get_args(Kind)
N_STATES: dict[Kind, int] = {"lateral": 2, "planar": 4, "tilt": 2, "rigid": 4}
#: Inputs u: lateral F = −ÿ/a; planar (F_η, F_ζ); tilt (ÿ m/s², φ, φ̇, φ̈); rigid the drive
#: (f m/s², Ω rad/s, Ω̇ rad/s²), tank frame.
N_INPUTS: dict[Kind, int] = {"lateral": 1, "planar": 2, "tilt": 4, "rigid": 9}


class ModeArrays:
    """Per-mode parameters as arrays (N,): the model's modes, the pivot for pitch."""

    def __init__(self, modes: Iterable[BauerModel], pivot: float = 0.0, linear: bool = False) -> None:
        self.modes = tuple(modes)
        self.n = len(self.modes)
        self.a = float(self.modes[0].radius)
        self.g = float(self.modes[0].gravity)
        # linear: the modes linearized (C = α = 0), the planner's first stage.
        self.C = np.array([0.0 if linear else m.C for m in self.modes])
        self.w = np.array([m.omega for m in self.modes])
        self.alpha = np.array([0.0 if linear else m.alpha for m in self.modes])
        self.gamma = np.array([m.gamma for m in self.modes])
        self.p = np.array([m.order for m in self.modes], dtype=float)
        self.H = np.array([m.height for m in self.modes])
        self.pivot = float(pivot)
        self.linear = linear
        self.c2 = self.C * self.C
        self.w2 = self.w * self.w
        self.damp = 2.0 * self.w * self.gamma
        # the quadratic damping δ per mode; a number 0 when no mode has one (its terms skipped, not added as zeros)
        drags = np.array([m.drag for m in self.modes], dtype=float)
        self.drag: FloatArray | float = drags if np.any(drags) and not linear else 0.0

    # The names of sloshsim.dynamics.Coefficients, so that the equations' Jacobian takes every mode at once.
    @property
    def omega(self) -> FloatArray:
        """ω of every mode, rad/s (N,)."""
        return self.w

    @property
    def order(self) -> FloatArray:
        """p of every mode (N,)."""
        return self.p


def _lateral(ma: ModeArrays, x: FloatArray, u: FloatArray) -> Derivatives:
    """Broadcast over leading axes: x (..., N, 2), u (..., 1)."""
    eta, de = x[..., 0], x[..., 1]
    F = u[..., 0:1]
    c2, w2, al, pm1 = ma.c2, ma.w2, ma.alpha, ma.p - 1.0
    r2 = eta * eta
    pw = np.where(pm1 > 0, r2 ** np.maximum(pm1, 0.0), 1.0)
    dpw = np.where(pm1 > 0, 2.0 * pm1 * eta * r2 ** np.maximum(pm1 - 1.0, 0.0), 0.0)  # d(η^(2p−2))/dη
    k = c2 * de * de + w2 * (1.0 + al * pw)
    D = 1.0 + c2 * r2
    N = F - k * eta
    acc = N / D - ma.damp * de
    dN_deta = -k - eta * w2 * al * dpw
    dN_dde = -2.0 * c2 * de * eta
    fx = np.zeros(x.shape + (2,))
    fx[..., 0, 1] = 1.0
    fx[..., 1, 0] = (dN_deta * D - N * 2.0 * c2 * eta) / (D * D)
    fx[..., 1, 1] = dN_dde / D - ma.damp
    if np.ndim(ma.drag):
        # −δ W η̇ with W = |η̇| sqrt(1 + C²η²), the speed along the paraboloid in the plane
        sq = np.sqrt(D)
        ad = np.abs(de)
        acc = acc - ma.drag * ad * sq * de
        fx[..., 1, 0] -= ma.drag * ad * de * c2 * eta / sq
        fx[..., 1, 1] -= 2.0 * ma.drag * ad * sq
    f = np.stack([de, acc], axis=-1)
    fu = np.zeros(x.shape + (1,))
    fu[..., 1, 0] = 1.0 / D
    return f, fx, fu


def _planar(ma: ModeArrays, x: FloatArray, u: FloatArray) -> Derivatives:
    """(2.12–2.13) with forcing (F_η, F_ζ): :func:`sloshsim.dynamics.tangent` with every mode's
    coefficients, broadcast over leading axes: x (..., N, 4), u (..., 2)."""
    f, fx, fu = tangent(ma, x, u[..., None, 0], u[..., None, 1])
    return f, fx, fu


_CS = 1e-30  # complex step: exact derivatives to round-off


def _tilt(ma: ModeArrays, x: FloatArray, u: FloatArray) -> Derivatives:
    """Exact pitch kinematics (sloshsim._total_eqs) in the excitation plane, derivatives by complex step;
    broadcast over leading axes: x (..., N, 2), u (..., 4) = (ÿ, φ, φ̇, φ̈)."""
    eta, de = x[..., 0], x[..., 1]
    lead = eta.shape
    h = 1j * _CS
    # Seven evaluations at once: real, then +ih along η, η̇, ÿ, φ, φ̇, φ̈.
    dirs = np.zeros((7, 6), dtype=complex)
    dirs[np.arange(1, 7), np.arange(6)] = h
    shape = (7,) + (1,) * len(lead)
    E = eta[None] + dirs[:, 0].reshape(shape)
    DE = de[None] + dirs[:, 1].reshape(shape)
    us = [u[..., j : j + 1][None] + dirs[:, 2 + j].reshape(shape) for j in range(4)]
    zero = np.zeros_like(E)
    g1, _g2 = eqs.slosh_rhs(
        ma.a,
        ma.C,
        ma.H,
        ma.pivot,
        ma.w,
        ma.alpha,
        ma.gamma,
        ma.p,
        ma.g,
        E,
        zero,
        DE,
        zero,
        us[0],
        np.cos(us[1]),
        np.sin(us[1]),
        us[2],
        us[3],
    )
    acc = g1 / (1.0 + ma.c2 * E * E)  # M⁻¹ G in the plane (ζ = 0)
    if np.ndim(ma.drag):
        # −δ W η̇, W = sqrt(η̇²(1 + C²η²)): the principal root is |η̇| sqrt(1 + C²η²), its complex step exact
        acc = acc - ma.drag * np.sqrt(DE * DE * (1.0 + ma.c2 * E * E)) * DE
    dacc = acc[1:].imag / _CS  # (6, ..., N): ∂/∂(η, η̇, ÿ, φ, φ̇, φ̈)
    f = np.stack([de, acc[0].real], axis=-1)
    fx = np.zeros(x.shape + (2,))
    fx[..., 0, 1] = 1.0
    fx[..., 1, 0] = dacc[0]
    fx[..., 1, 1] = dacc[1]
    fu = np.zeros(x.shape + (4,))
    fu[..., 1, :] = np.moveaxis(dacc[2:], 0, -1)
    return f, fx, fu


def _rigid(ma: ModeArrays, x: FloatArray, u: FloatArray) -> Derivatives:
    """Any rigid motion (sloshsim._rigid_eqs), q̈ = M⁻¹G − δ W q̇ as the reference engine forms it,
    derivatives by complex step; broadcast over leading axes: x (..., N, 4), u (..., 9) = (f, Ω, Ω̇)."""
    lead = x.shape[:-1]
    h = 1j * _CS
    # 14 evaluations at once: real, then +ih along η, ζ, η̇, ζ̇ and the nine inputs.
    nd = 13
    dirs = np.zeros((nd + 1, nd), dtype=complex)
    dirs[np.arange(1, nd + 1), np.arange(nd)] = h
    shape = (nd + 1,) + (1,) * len(lead)
    q = [x[..., j][None] + dirs[:, j].reshape(shape) for j in range(4)]
    us = [u[..., j : j + 1][None] + dirs[:, 4 + j].reshape(shape) for j in range(9)]
    eta, zeta, de, dz = q
    g1, g2 = reqs.slosh_rhs(ma.a, ma.C, ma.H, ma.pivot, ma.w, ma.alpha, ma.gamma, ma.p, ma.g, *q, *us)
    proj = ma.c2 * (eta * g1 + zeta * g2) / (1.0 + ma.c2 * (eta * eta + zeta * zeta))
    q1, q2 = g1 - proj * eta, g2 - proj * zeta
    if np.ndim(ma.drag):
        qv = eta * de + zeta * dz
        dw = ma.drag * np.sqrt(de * de + dz * dz + ma.c2 * qv * qv)
        q1, q2 = q1 - dw * de, q2 - dw * dz
    d1, d2 = q1[1:].imag / _CS, q2[1:].imag / _CS  # (13, ..., N)
    f = np.stack([x[..., 2], x[..., 3], q1[0].real, q2[0].real], axis=-1)
    fx = np.zeros(x.shape + (4,))
    fx[..., 0, 2] = 1.0
    fx[..., 1, 3] = 1.0
    fx[..., 2, :] = np.moveaxis(d1[:4], 0, -1)
    fx[..., 3, :] = np.moveaxis(d2[:4], 0, -1)
    fu = np.zeros(x.shape + (9,))
    fu[..., 2, :] = np.moveaxis(d1[4:], 0, -1)
    fu[..., 3, :] = np.moveaxis(d2[4:], 0, -1)
    return f, fx, fu


_RHS: dict[Kind, Callable[[ModeArrays, FloatArray, FloatArray], Derivatives]] = {
    "lateral": _lateral,
    "planar": _planar,
    "tilt": _tilt,
    "rigid": _rigid,
}


def rhs(kind: Kind, ma: ModeArrays, x: ArrayLike, u: ArrayLike) -> Derivatives:
    """(f (..., N, nx), f_x (..., N, nx, nx), f_u (..., N, nx, nu)) at states ``x`` (..., N, nx), inputs ``u`` (..., nu)."""
    return _RHS[kind](ma, np.asarray(x, dtype=float), np.atleast_1d(np.asarray(u, dtype=float)))


# -- the forward pass: plain floats, one mode at a time ---------------------------------------------


def _forward_lateral(ma: ModeArrays) -> Forward:
    params = [
        (float(c2), float(w2), float(al), int(p) - 1, float(d))
        for c2, w2, al, p, d in zip(ma.c2, ma.w2, ma.alpha, ma.p, ma.damp)
    ]

    def f(states: ModeStates, u: Sequence[float]) -> Sequence[tuple[float, ...]]:
        F = u[0]
        out = []
        for (eta, de), (c2, w2, al, pm1, d) in zip(states, params):
            r2 = eta * eta
            k = c2 * de * de + w2 * (1.0 + al * (r2**pm1 if pm1 else 1.0))
            out.append((de, (F - k * eta) / (1.0 + c2 * r2) - d * de))
        return out

    return f


def _forward_planar(ma: ModeArrays) -> Forward:
    params = [
        (float(c2), float(w2), float(al), int(p) - 1, float(d))
        for c2, w2, al, p, d in zip(ma.c2, ma.w2, ma.alpha, ma.p, ma.damp)
    ]

    def f(states: ModeStates, u: Sequence[float]) -> Sequence[tuple[float, ...]]:
        F1, F2 = u[0], u[1]
        out = []
        for (eta, zeta, de, dz), (c2, w2, al, pm1, d) in zip(states, params):
            r2 = eta * eta + zeta * zeta
            k = c2 * (de * de + dz * dz) + w2 * (1.0 + al * (r2**pm1 if pm1 else 1.0))
            g1 = F1 - k * eta
            g2 = F2 - k * zeta
            proj = c2 * (eta * g1 + zeta * g2) / (1.0 + c2 * r2)
            out.append((de, dz, g1 - proj * eta - d * de, g2 - proj * zeta - d * dz))
        return out

    return f


def _forward_tilt(ma: ModeArrays) -> Forward:
    params = [
        (ma.a, float(C), float(H), ma.pivot, float(w), float(al), float(ga), int(p), ma.g)
        for C, H, w, al, ga, p in zip(ma.C, ma.H, ma.w, ma.alpha, ma.gamma, ma.p)
    ]
    slosh = eqs.slosh_rhs
    cos, sin = math.cos, math.sin

    def f(states: ModeStates, u: Sequence[float]) -> Sequence[tuple[float, ...]]:
        ydd, ph, phd, phdd = u[0], u[1], u[2], u[3]
        c, s_ = cos(ph), sin(ph)
        out = []
        for (eta, de), pr in zip(states, params):
            g1, _ = slosh(*pr, eta, 0.0, de, 0.0, ydd, c, s_, phd, phdd)
            out.append((de, g1 / (1.0 + pr[1] * pr[1] * eta * eta)))
        return out

    return f


def _forward_rigid(ma: ModeArrays) -> Forward:
    params = [
        (ma.a, float(C), float(H), ma.pivot, float(w), float(al), float(ga), int(p), ma.g)
        for C, H, w, al, ga, p in zip(ma.C, ma.H, ma.w, ma.alpha, ma.gamma, ma.p)
    ]
    slosh = reqs.slosh_rhs

    def f(states: ModeStates, u: Sequence[float]) -> Sequence[tuple[float, ...]]:
        out = []
        for (eta, zeta, de, dz), pr in zip(states, params):
            try:
                g1, g2 = slosh(*pr, eta, zeta, de, dz, *u)
            except OverflowError:
                # A trial point of the optimizer far outside the model's domain (the powers of a float
                # raise where its products give inf): NaN, as the other kinds' arithmetic gives there.
                g1 = g2 = math.nan
            c2 = pr[1] * pr[1]
            proj = c2 * (eta * g1 + zeta * g2) / (1.0 + c2 * (eta * eta + zeta * zeta))
            out.append((de, dz, g1 - proj * eta, g2 - proj * zeta))
        return out

    return f


def _with_drag(f: Forward, ma: ModeArrays) -> Forward:
    """``f`` with every mode's quadratic damping −δ W q̇ added to its accelerations (``f`` itself without drag).

    W = sqrt(|q̇|² + C²(q·q̇)²): in the plane (η, η̇) that is |η̇| sqrt(1 + C²η²).
    """
    if not np.ndim(ma.drag):
        return f
    pars = [(float(dr), float(c2)) for dr, c2 in zip(np.asarray(ma.drag), ma.c2)]
    sqrt = math.sqrt

    def f_drag(states: ModeStates, u: Sequence[float]) -> Sequence[tuple[float, ...]]:
        out: list[tuple[float, ...]] = []
        for s, r, (dr, c2) in zip(states, f(states, u), pars):
            if len(s) == 2:  # (η, η̇)
                eta, de = s
                out.append((r[0], r[1] - dr * abs(de) * sqrt(1.0 + c2 * eta * eta) * de))
            else:  # (η, ζ, η̇, ζ̇)
                eta, zeta, de, dz = s
                qv = eta * de + zeta * dz
                dw = dr * sqrt(de * de + dz * dz + c2 * qv * qv)
                out.append((r[0], r[1], r[2] - dw * de, r[3] - dw * dz))
        return out

    return f_drag


_FORWARD: dict[Kind, Callable[[ModeArrays], Forward]] = {
    "lateral": _forward_lateral,
    "planar": _forward_planar,
    "tilt": _forward_tilt,
    "rigid": _forward_rigid,
}


def shoot(
    kind: Kind,
    ma: ModeArrays,
    T: float,
    U: FloatArray,
    dU: FloatArray,
    n: int,
    t_column: int | None,
    x0: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """RK4 over τ ∈ [0, 1] in ``n`` steps, with sensitivities.

    The state is integrated in plain floats; then the Jacobians at all 4n stages are
    evaluated at once, and each step's sensitivity map S_{k+1} = Φ_k S_k + Γ_k (what RK4
    does to the variational equations) is assembled for all steps together.

    Parameters
    ----------
    U : (2n+1, nu) inputs at the nodes and midpoints τ = 0, h/2, h, …, 1.
    dU : (2n+1, nu, P) their derivatives with respect to the P parameters.
    t_column : index of the duration T among the parameters (None: T fixed).
    x0 : (N, nx) start (default rest).

    Returns
    -------
    X : (n+1, N, nx) states at the nodes; S : (n+1, N, nx, P) their sensitivities.
    """
    nx = N_STATES[kind]
    N = ma.n
    P = dU.shape[2]
    f = _with_drag(_FORWARD[kind](ma), ma)
    h = 1.0 / n
    hh = 0.5 * h
    Ul = U.tolist()
    x = [tuple(0.0 for _ in range(nx)) for _ in range(N)] if x0 is None else [tuple(map(float, r)) for r in x0]
    X = np.empty((n + 1, N, nx))
    X[0] = x
    stages = np.empty((n, 4, N, nx))
    sixth = h / 6.0
    rng = range(nx)
    for i in range(n):
        j = 2 * i
        k1 = f(x, Ul[j])
        x2 = [tuple(xs[m] + hh * T * ks[m] for m in rng) for xs, ks in zip(x, k1)]
        k2 = f(x2, Ul[j + 1])
        x3 = [tuple(xs[m] + hh * T * ks[m] for m in rng) for xs, ks in zip(x, k2)]
        k3 = f(x3, Ul[j + 1])
        x4 = [tuple(xs[m] + h * T * ks[m] for m in rng) for xs, ks in zip(x, k3)]
        k4 = f(x4, Ul[j + 2])
        stages[i, 0], stages[i, 1], stages[i, 2], stages[i, 3] = x, x2, x3, x4
        x = [
            tuple(xs[m] + sixth * T * (a[m] + 2.0 * b[m] + 2.0 * c[m] + d[m]) for m in rng)
            for xs, a, b, c, d in zip(x, k1, k2, k3, k4)
        ]
        X[i + 1] = x
    # Stage inputs: node, midpoint, midpoint, next node.
    idx = 2 * np.arange(n)[:, None] + np.array([0, 1, 1, 2])[None, :]
    Us = U[idx]  # (n, 4, nu)
    fv, fx, fu = _RHS[kind](ma, stages, Us)  # (n, 4, N, nx[, nx | nu])
    A = T * fx
    B = T * np.einsum("ksnxu,ksup->ksnxp", fu, dU[idx])
    if t_column is not None:
        B[..., t_column] += fv
    eye = np.eye(nx)
    mm = np.matmul
    P1, q1 = A[:, 0], B[:, 0]
    P2 = mm(A[:, 1], eye + hh * P1)
    q2 = mm(A[:, 1], hh * q1) + B[:, 1]
    P3 = mm(A[:, 2], eye + hh * P2)
    q3 = mm(A[:, 2], hh * q2) + B[:, 2]
    P4 = mm(A[:, 3], eye + h * P3)
    q4 = mm(A[:, 3], h * q3) + B[:, 3]
    Phi = eye + sixth * (P1 + 2.0 * P2 + 2.0 * P3 + P4)  # (n, N, nx, nx)
    Gam = sixth * (q1 + 2.0 * q2 + 2.0 * q3 + q4)  # (n, N, nx, P)
    S = np.empty((n + 1, N, nx, P))
    S[0] = 0.0
    cur = S[0]
    for i in range(n):
        cur = mm(Phi[i], cur) + Gam[i]
        S[i + 1] = cur
    return X, S
