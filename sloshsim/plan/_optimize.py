"""The optimised rest-to-rest move: a spline path, shooting on the nonlinear modes, SLSQP.

The tank's acceleration is ÿ(t) = (L/T²) s''(t/T), s'' a cubic B-spline on M
uniform intervals of [0, 1] that starts and ends at zero (acceleration
continuous, jerk bounded); its coefficients c and, for the shortest move, the
duration T are the unknowns.  s(1) = D/L and s'(1) = 0 are two linear equations
in c, met exactly.  Bounds on the acceleration and the rate hold on the whole
path through the convex-hull property of B-splines: |s''| ≤ max |c_j| and
|s'| ≤ max |d_j|, d the (linear in c) coefficients of its antiderivative; the
pitch of a tilted move is a cubic spline whose angle, rate and acceleration vanish
at both ends, bounded the same way.  The residual and the peak wave come from shooting
(:mod:`sloshsim.plan._shoot`).  docs/planning.md gives the reasons for the choices.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, TypedDict

import numpy as np
import numpy.typing as npt
from scipy.interpolate import BSpline
from scipy.optimize import minimize

from .._typing import ArrayLike, FloatArray
from ._path import Path
from ._rigid import N_PATH, drive_jacobian
from ._shoot import N_INPUTS, Kind, ModeArrays, shoot
from ._wave import Model, free_amplitude, wave_factors

if TYPE_CHECKING:
    from .._typing import Tank
    from ..model import BauerModel

__all__ = ["Basis", "Problem", "Solution", "MIN_JERK_PEAK_ACCELERATION", "MIN_JERK_PEAK_VELOCITY"]

#: The minimum-jerk move's peak acceleration and rate per D/T² and D/T: 10/√3 and 15/8.
MIN_JERK_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)
MIN_JERK_PEAK_VELOCITY = 1.875
#: RK4 steps of the shooting per period of the fastest mode, and per knot interval at least.
STEPS_PER_PERIOD = 40
STEPS_PER_INTERVAL = 6
#: Largest |q_n| (r/a) the planner lets a slosh mass reach: the model's domain is inside the tank.
WALL = 0.95
#: Sharpness of the aggregated wall constraint (it overestimates the largest |q|²/WALL² by <= log(count)/ρ).
KS_RHO = 200.0
#: The peak-wave bound holds at the RK4 nodes with this margin (the wave between nodes rises by about
#: (ωh)²/8 = 0.3 % at 40 steps per period).
NODE_MARGIN = 0.005
#: An end-state row of a leaning move whose value and gradient are below this (units of 1 % of the
#: radius, per unit coefficient) is not forced by the path (Problem._forced_rows).
UNFORCED = 1e-9
#: Weight of the pitch's smoothness, mean (φ'')² per (1°)² · 100, against the lateral path's ∫ s''².
TILT_WEIGHT = 1e-3


class Constraint(TypedDict):
    """An SLSQP constraint as :func:`scipy.optimize.minimize` takes it: values and their Jacobian."""

    type: Literal["eq", "ineq"]
    fun: Callable[[FloatArray], FloatArray]
    jac: Callable[[FloatArray], FloatArray]


class Basis:
    """Cubic B-splines on M uniform intervals of [0, 1] (clamped knots), with the integrals the problem needs."""

    def __init__(self, M: int) -> None:
        self.M = int(M)
        self.knots = np.concatenate([[0.0] * 3, np.linspace(0.0, 1.0, self.M + 1), [1.0] * 3])
        self.nb = self.M + 3
        eye = np.eye(self.nb)
        self._splines = [BSpline(self.knots, eye[j], 3, extrapolate=False) for j in range(self.nb)]
        # Gauss–Legendre per interval (4 points: exact to degree 7).
        gx, gw = np.polynomial.legendre.leggauss(4)
        edges = np.linspace(0.0, 1.0, self.M + 1)
        half = 0.5 * np.diff(edges)
        xq = (edges[:-1, None] + half[:, None] * (gx[None, :] + 1.0)).ravel()
        wq = (half[:, None] * gw[None, :]).ravel()
        B = self.design(xq)
        self.integral = wq @ B  # ∫ B_j
        self.moment = (wq * (1.0 - xq)) @ B  # ∫ (1 − τ) B_j: s(1) = Σ c_j this
        self.gram = B.T @ (wq[:, None] * B)  # ∫ B_i B_j
        # Coefficients of ∫0^τ B_j (degree 4), one column per j: the rate's convex hull.
        self.rate_hull = np.column_stack([self._splines[j].antiderivative().c[: self.nb + 1] for j in range(self.nb)])

    def integrated(self, x: ArrayLike, n: int) -> FloatArray:
        """(len(x), nb) values of the basis's ``n``-th antiderivative from 0 at ``x`` ∈ [0, 1]."""
        xc = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        return np.column_stack([s.antiderivative(n)(xc) for s in self._splines])

    def design(self, x: ArrayLike, nu: int = 0) -> FloatArray:
        """(len(x), nb) values of the basis (or its ``nu``-th derivative) at ``x``."""
        xc = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        cols = [(s if nu == 0 else s.derivative(nu))(xc) for s in self._splines]
        return np.nan_to_num(np.column_stack(cols))


@dataclass(eq=False)
class Solution:
    """What the optimizer found: coefficients, duration, its own prediction, SLSQP's report.

    ``residual`` (the free-swing bound of the end state, m) is given by
    :meth:`Problem.minimize_residual` only (NaN from :meth:`Problem.solve`).
    """

    x: FloatArray
    success: bool
    message: str
    nit: int
    violation: float
    T: float
    fun: float
    residual: float = math.nan


class Problem:
    """One rest-to-rest planning problem (see :func:`sloshsim.plan.rest_to_rest`).

    ``kind``: ``"lateral"`` (straight, no pitch), ``"planar"`` (a 2-vector distance: the
    excitation axis y and the cross axis), ``"tilt"`` (straight, with pitch).
    """

    def __init__(
        self,
        model: Model,
        modes: Iterable[BauerModel],
        kind: Kind,
        target: ArrayLike,
        *,
        M: int,
        n: int,
        tank: Tank | None = None,
        pivot: float = 0.0,
        max_velocity: float | None = None,
        max_acceleration: float | None = None,
        max_wave: float | None = None,
        residual: float | None = None,
        max_tilt: float | None = None,
        linear: bool = False,
        turn: float | Path | None = None,
        lean: bool = False,
    ) -> None:
        self.kind = kind
        self.modes = tuple(modes)
        self.ma = ModeArrays(self.modes, pivot, linear=linear)
        self.target = np.atleast_1d(np.asarray(target, dtype=float))
        self.L = float(np.max(np.abs(self.target)))
        self.unit = self.target / self.L  # s_k(1)
        self.axes = len(self.target)
        # Translation axes (the hull bounds apply to them); the rigid kind's planned turn is one more
        # axis of the same family, in units of its angle (scales: each axis's s(1) = 1 distance).
        self.n_trans = self.axes
        self.scales = [self.L] * self.axes
        self.turn_path: Path | None = turn if isinstance(turn, Path) else None
        self.turn = None if turn is None or isinstance(turn, Path) else float(turn)
        self.lean = bool(lean)
        if self.turn is not None:
            self.axes += 1
            self.unit = np.append(self.unit, 1.0)
            self.scales.append(self.turn)
        self.basis = Basis(M)
        self.n = int(n)
        if kind == "rigid" and lean:
            # The lean's angular acceleration follows the snap, continuous but with a kink at every
            # knot: knots on RK4 nodes keep the steps' order (inside a step a kink costs it).
            self.n = int(M) * math.ceil(self.n / int(M))
        self.tau = np.linspace(0.0, 1.0, 2 * self.n + 1)  # nodes and midpoints
        b = self.basis
        self.B2 = b.design(self.tau)  # s'' basis at the stages
        self.free = np.arange(1, b.nb - 1)  # s''(0) = s''(1) = 0
        if kind == "rigid" and lean:
            # The lean's rate is a function of the jerk and its angular acceleration of the snap:
            # s''' and s'''' vanish at both ends too, so that the tank starts and ends leaning at rest
            # with its angular acceleration continuous, zero at both ends, as the path's acceleration
            # is.  (With the jerk alone held, Ω̇ stepped at t = 0 and at the end — 44 rad/s² on the
            # docs' move — and MuJoCo's fixed step left a residual of 1e-4 m against the reference's
            # 2e-9 m; with the snap held too, 1.1e-7 m, as upright planned moves.)
            self.free = np.arange(3, b.nb - 3)
        self.K = len(self.free)
        if kind == "tilt":
            self.P0, self.P1, self.P2 = (b.design(self.tau, nu) for nu in (0, 1, 2))
            # φ = φ' = φ'' = 0 at both ends: the pitch's acceleration is continuous, as the path's.
            self.free_tilt = np.arange(3, b.nb - 3)
            self.Kt = len(self.free_tilt)
        else:
            self.Kt = 0
        if kind == "rigid":
            # Jerk and snap (the lean's rates), the rate and the position (the turn) at the stages.
            self.B3, self.B4 = b.design(self.tau, 1), b.design(self.tau, 2)
            self.I1, self.I2 = b.integrated(self.tau, 1), b.integrated(self.tau, 2)
        self.Kn = wave_factors(model, tank)[: len(self.modes)]
        self.wave_weight = self.ma.a / self.Kn  # wall wave per unit η of each mode
        self.vmax, self.amax, self.max_wave = max_velocity, max_acceleration, max_wave
        self.residual, self.max_tilt = residual, max_tilt
        self.wave_scale = 0.01 * self.ma.a
        self._cache_key: tuple[tuple[float, ...], float | None] | None = None
        self._cache: tuple[FloatArray, FloatArray]

    # -- parameters ------------------------------------------------------------------------------
    def n_params(self, free_time: bool) -> int:
        return self.K * self.axes + self.Kt + (1 if free_time else 0)

    def split(self, x: ArrayLike, T_fixed: float | None) -> tuple[list[FloatArray], FloatArray, float]:
        x = np.asarray(x, dtype=float)
        cs = [x[k * self.K : (k + 1) * self.K] for k in range(self.axes)]
        d = x[self.axes * self.K : self.axes * self.K + self.Kt]
        T = float(x[-1]) if T_fixed is None else float(T_fixed)
        return cs, d, T

    def full(self, c: ArrayLike) -> FloatArray:
        out = np.zeros(self.basis.nb)
        out[self.free] = c
        return out

    def full_tilt(self, d: ArrayLike) -> FloatArray:
        out = np.zeros(self.basis.nb)
        out[self.free_tilt] = d
        return out

    def min_jerk_coefficients(self) -> list[FloatArray]:
        """The minimum-jerk s'' = 60τ − 180τ² + 120τ³ in the basis (exactly representable), per axis."""
        tau = np.linspace(0.0, 1.0, 4 * self.basis.nb)
        B = self.basis.design(tau)[:, self.free]
        s2 = 60 * tau - 180 * tau**2 + 120 * tau**3
        c, *_ = np.linalg.lstsq(B, s2, rcond=None)
        return [u * c for u in self.unit]

    # -- linear constraints ------------------------------------------------------------------------
    def linear_equalities(self, free_time: bool) -> tuple[FloatArray, FloatArray]:
        """(A, b): s'(1) = 0 and s(1) = D_k/L per axis."""
        P = self.n_params(free_time)
        rows, rhs = [], []
        for k in range(self.axes):
            for vec, val in ((self.basis.integral, 0.0), (self.basis.moment, self.unit[k])):
                r = np.zeros(P)
                r[k * self.K : (k + 1) * self.K] = vec[self.free]
                rows.append(r)
                rhs.append(val)
        return np.array(rows), np.array(rhs)

    # -- inputs and shooting ---------------------------------------------------------------------
    def inputs(self, x: ArrayLike, T_fixed: float | None) -> tuple[float, FloatArray, FloatArray]:
        """U (2n+1, nu) and dU (2n+1, nu, P) at the RK4 stages."""
        cs, d, T = self.split(x, T_fixed)
        free_time = T_fixed is None
        P = self.n_params(free_time)
        nu = N_INPUTS[self.kind]
        U = np.zeros((len(self.tau), nu))
        dU = np.zeros((len(self.tau), nu, P))
        Bf = self.B2[:, self.free]
        a = self.ma.a
        if self.kind in ("lateral", "planar"):
            scale = -self.L / (a * T * T)  # F = −ÿ/a
            for k in range(self.axes):
                U[:, k] = scale * (Bf @ cs[k])
                dU[:, k, k * self.K : (k + 1) * self.K] = scale * Bf
                if free_time:
                    dU[:, k, -1] = -2.0 * U[:, k] / T
        elif self.kind == "rigid":
            return T, *self._rigid_inputs(cs, T, free_time, P)
        else:
            ydd = (self.L / (T * T)) * (Bf @ cs[0])
            Pf = [M[:, self.free_tilt] for M in (self.P0, self.P1, self.P2)]
            off = self.K
            U[:, 0] = ydd
            dU[:, 0, : self.K] = (self.L / (T * T)) * Bf
            U[:, 1] = Pf[0] @ d
            dU[:, 1, off : off + self.Kt] = Pf[0]
            U[:, 2] = (Pf[1] @ d) / T
            dU[:, 2, off : off + self.Kt] = Pf[1] / T
            U[:, 3] = (Pf[2] @ d) / (T * T)
            dU[:, 3, off : off + self.Kt] = Pf[2] / (T * T)
            if free_time:
                dU[:, 0, -1] = -2.0 * ydd / T
                dU[:, 2, -1] = -U[:, 2] / T
                dU[:, 3, -1] = -2.0 * U[:, 3] / T
        return T, U, dU

    def path_quantities(self, cs: list[FloatArray], T: float, free_time: bool, P: int) -> tuple[FloatArray, FloatArray]:
        """The rigid kind's twelve path quantities q (2n+1, 12) at the stages and ∂q/∂p (2n+1, 12, P).

        Axes (along y, across x, up z) are world Y, X, Z; acceleration, jerk and snap scale by
        L/T², L/T³, L/T⁴; the turn ρ = Θ s(τ), ρ̇ = Θ s'/T, ρ̈ = Θ s''/T².
        """
        Q = np.zeros((len(self.tau), N_PATH))
        dQ = np.zeros((len(self.tau), N_PATH, P))
        world = (1, 0, 2)
        for k in range(self.n_trans):
            sl = slice(k * self.K, (k + 1) * self.K)
            for j, (Bm, power) in enumerate(((self.B2, 2), (self.B3, 3), (self.B4, 4))):
                Bs = (self.L / T**power) * Bm[:, self.free]
                col = 3 * j + world[k]
                Q[:, col] = Bs @ cs[k]
                dQ[:, col, sl] = Bs
                if free_time:
                    dQ[:, col, -1] = -power * Q[:, col] / T
        if self.turn is not None:
            k = self.n_trans
            sl = slice(k * self.K, (k + 1) * self.K)
            for col, (Bm, power) in zip((9, 10, 11), ((self.I2, 0), (self.I1, 1), (self.B2, 2))):
                Bs = (self.turn / T**power) * Bm[:, self.free]
                Q[:, col] = Bs @ cs[k]
                dQ[:, col, sl] = Bs
                if free_time:
                    dQ[:, col, -1] = -power * Q[:, col] / T
        elif self.turn_path is not None:
            t = T * self.tau
            tp = self.turn_path
            Q[:, 9], Q[:, 10], Q[:, 11] = tp.displacement(t), tp.velocity(t), tp.acceleration(t)
        return Q, dQ

    def _rigid_inputs(self, cs: list[FloatArray], T: float, free_time: bool, P: int) -> tuple[FloatArray, FloatArray]:
        Q, dQ = self.path_quantities(cs, T, free_time, P)
        U, dUdQ = drive_jacobian(Q, self.ma.g, self.lean)
        return U, np.einsum("suq,sqp->sup", dUdQ, dQ)

    def evaluate(self, x: ArrayLike, T_fixed: float | None) -> tuple[FloatArray, FloatArray]:
        """Shoot at ``x`` (cached): node states (n+1, N, nx) and sensitivities (n+1, N, nx, P)."""
        key = (tuple(np.asarray(x, dtype=float).tolist()), T_fixed)
        if key != self._cache_key:
            T, U, dU = self.inputs(x, T_fixed)
            X, S = shoot(self.kind, self.ma, T, U, dU, self.n, None if T_fixed is not None else dU.shape[2] - 1)
            self._cache = (X, S)
            self._cache_key = key
        return self._cache

    # -- what is constrained ---------------------------------------------------------------------
    def _wave_rows(self, X: FloatArray, S: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Wall wave components at the nodes (n+1, c) and their gradients (n+1, c, P); c = 1 or 2."""
        w = self.wave_weight
        comps = 2 if self.kind in ("planar", "rigid") else 1
        W = np.einsum("knc,n->kc", X[:, :, :comps], w)
        dW = np.einsum("kncp,n->kcp", S[:, :, :comps, :], w)
        return W, dW

    def terminal(self, x: ArrayLike, T_fixed: float | None) -> tuple[FloatArray, FloatArray]:
        """The end state of every mode, in units of 1 % of the radius (η) and of it per 1/ω_n (rates)."""
        X, S = self.evaluate(x, T_fixed)
        nx = X.shape[2]
        half = nx // 2
        scale = np.ones((len(self.modes), nx)) / 0.01
        scale[:, half:] /= self.ma.w[:, None]
        z = (X[-1] * scale).ravel()
        dz = (S[-1] * scale[:, :, None]).reshape(-1, S.shape[3])
        return z, dz

    def mode_energy(self, xe: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Energy per unit m a² (1/s²) of each mode's end state and its gradient in the state."""
        ma = self.ma
        nx = xe.shape[1]
        half = nx // 2
        q, dq = xe[:, :half], xe[:, half:]
        r2 = np.sum(q * q, axis=1)
        qv = np.sum(q * dq, axis=1)
        p = ma.p
        pot = 0.5 * ma.w2 * r2 + ma.alpha * ma.w2 / (2.0 * p) * r2**p
        kin = 0.5 * (np.sum(dq * dq, axis=1) + ma.c2 * qv * qv)
        dE = np.zeros_like(xe)
        dE[:, :half] = (ma.c2 * qv)[:, None] * dq + (ma.w2 * (1.0 + ma.alpha * r2 ** (p - 1.0)))[:, None] * q
        dE[:, half:] = dq + (ma.c2 * qv)[:, None] * q
        return pot + kin, dE

    def residual_bound(self, x: ArrayLike, T_fixed: float | None, delta: float) -> tuple[float, FloatArray]:
        """Σ_n sqrt(w_n² + δ²), w_n the free-swing wave bound of mode n (m), and its gradient."""
        X, S = self.evaluate(x, T_fixed)
        xe, Se = X[-1], S[-1]
        E, dE = self.mode_energy(xe)
        total, grad = 0.0, np.zeros(S.shape[3])
        for n, mode in enumerate(self.modes):
            ma = self.ma
            r = float(free_amplitude(mode, E[n])) if not self.ma.linear else math.sqrt(max(2 * E[n] / ma.w2[n], 0))
            u = r * r
            alpha = 0.0 if self.ma.linear else mode.alpha
            du_dE = 1.0 / (0.5 * ma.w2[n] + 0.5 * alpha * ma.w2[n] * u ** (mode.order - 1))
            wn = self.wave_weight[n]
            val = math.sqrt(wn * wn * u + delta * delta)
            total += val
            grad += (0.5 * wn * wn / val) * du_dE * (dE[n] @ Se[n])
        return total, grad

    # -- the optimization ----------------------------------------------------------------------------
    def solve(
        self,
        x0: ArrayLike,
        T_fixed: float | None,
        *,
        T_bounds: tuple[float, float] | None = None,
        T_ref: float = 1.0,
        mu: float = 1e-3,
        maxiter: int = 200,
        tilt_weight: float = TILT_WEIGHT,
    ) -> Solution:
        """SLSQP from ``x0``; T free if ``T_fixed`` is None. Returns a :class:`Solution`."""
        free_time = T_fixed is None
        P = self.n_params(free_time)
        A, b = self.linear_equalities(free_time)
        gram = self.basis.gram[np.ix_(self.free, self.free)]
        J0 = float(np.sum([c @ gram @ c for c in self.min_jerk_coefficients()]))
        # The pitch's own cost: its acceleration (φ'' small); normalized by a 1° tilt over the move.
        Pt2 = self.P2[:, self.free_tilt] if self.kind == "tilt" else None
        tilt_norm = (math.radians(1.0)) ** 2 * 100.0

        def smooth(x: FloatArray) -> tuple[float, FloatArray]:
            cs, d, T = self.split(x, T_fixed)
            val = float(sum(c @ gram @ c for c in cs)) / J0
            g = np.zeros(P)
            for k, c in enumerate(cs):
                g[k * self.K : (k + 1) * self.K] = 2.0 * (gram @ c) / J0
            if Pt2 is not None:  # a tilted move
                w = tilt_weight / tilt_norm
                s2 = Pt2 @ d
                val += w * float(np.mean(s2 * s2))
                g[self.K : self.K + self.Kt] += w * 2.0 * (Pt2.T @ s2) / len(s2)
            return val, g

        def objective(x: FloatArray) -> tuple[float, FloatArray]:
            val, g = smooth(x)
            if free_time:
                val, g = mu * val, mu * g
                # (T/T_ref)², not T/T_ref: the same minimizer, and curvature in T for SLSQP's
                # quasi-Newton matrix (a linear objective leaves it near singular and its QP slow).
                val += (float(x[-1]) / T_ref) ** 2
                g[-1] += 2.0 * float(x[-1]) / T_ref**2
            return val, g

        cons: list[Constraint] = [{"type": "eq", "fun": lambda x: A @ x - b, "jac": lambda x: A}]
        if self.residual is None:
            rows = self._forced_rows(x0, T_fixed)
            if rows is None:
                cons.append(
                    {
                        "type": "eq",
                        "fun": lambda x: self.terminal(x, T_fixed)[0],
                        "jac": lambda x: self.terminal(x, T_fixed)[1],
                    }
                )
            elif len(rows):
                cons.append(
                    {
                        "type": "eq",
                        "fun": lambda x: self.terminal(x, T_fixed)[0][rows],
                        "jac": lambda x: self.terminal(x, T_fixed)[1][rows],
                    }
                )
        else:
            R = float(self.residual)
            delta = 1e-3 * R / len(self.modes)
            cons.append(
                {
                    "type": "ineq",
                    "fun": lambda x: np.array([1.0 - self.residual_bound(x, T_fixed, delta)[0] / R]),
                    "jac": lambda x: -self.residual_bound(x, T_fixed, delta)[1][None, :] / R,
                }
            )
        cons.extend(self._path_constraints(T_fixed, T_ref))
        # SLSQP's quasi-Newton matrix starts at the identity: in variables where the objective's
        # Hessian is the identity (the coefficients whitened by the Cholesky factor of their
        # Gram matrix, T in units of T_ref) it needs a few iterations where it needed dozens.
        W = self._whitening(gram, J0, Pt2, free_time, mu, T_ref, tilt_weight / tilt_norm)
        x_start = np.asarray(x0, dtype=float)
        y0 = np.linalg.solve(W, x_start)
        wcons: list[Constraint] = []
        for con in cons:
            wcons.append(
                {
                    "type": con["type"],
                    "fun": (lambda f: lambda y: f(W @ y))(con["fun"]),
                    "jac": (lambda j: lambda y: np.atleast_2d(j(W @ y)) @ W)(con["jac"]),
                }
            )

        def wobjective(y: FloatArray) -> tuple[float, FloatArray]:
            val, g = objective(W @ y)
            return val, W.T @ g

        bounds = None
        if free_time:
            if T_bounds is None:
                raise ValueError("T_bounds must be given when the duration is free (T_fixed None)")
            lo, hi = T_bounds
            bounds = [(None, None)] * (P - 1) + [(lo / W[-1, -1], hi / W[-1, -1])]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            # scipy-stubs types a constraint dict's fun as scalar-valued and its jac as a vector;
            # SLSQP takes (and scipy documents) vector-valued constraints with their Jacobian matrices.
            res = minimize(  # type: ignore[call-overload]
                wobjective,
                y0,
                jac=True,
                method="SLSQP",
                constraints=wcons,
                bounds=bounds,
                options={"maxiter": maxiter, "ftol": 1e-12},
            )
        res.x = W @ res.x
        x = res.x
        viol = 0.0
        for con in cons:
            val = np.atleast_1d(con["fun"](x))
            viol = max(viol, float(np.max(np.abs(val))) if con["type"] == "eq" else float(max(0.0, -np.min(val))))
        return Solution(
            x=x,
            success=bool(res.success),
            message=str(res.message),
            nit=int(res.nit),
            violation=viol,
            T=self.split(x, T_fixed)[2],
            fun=float(res.fun),
        )

    def _forced_rows(self, x0: ArrayLike, T_fixed: float | None) -> npt.NDArray[np.intp] | None:
        """The rigid kind's end-state rows that the path moves (None: all of them, every other kind).

        A leaning tank whose pivot is at a mode's height does not force that mode at all (η ≡ 0 is
        an exact solution): its rows are zero to round-off with a round-off gradient, which SLSQP's
        QP cannot take (it spends every iteration); they hold for any path and are left out.
        """
        if self.kind != "rigid" or not self.lean:
            return None
        z, dz = self.terminal(np.asarray(x0, dtype=float), T_fixed)
        cols = dz[:, : self.K * self.axes]
        # In the rows' units (1 % of the radius per unit coefficient, of order 1 to 100 when forced).
        keep = (np.max(np.abs(cols), axis=1) > UNFORCED) | (np.abs(z) > UNFORCED)
        return np.flatnonzero(keep)

    def _whitening(
        self,
        gram: FloatArray,
        J0: float,
        Pt2: FloatArray | None,
        free_time: bool,
        mu: float,
        T_ref: float,
        tilt_w: float,
    ) -> FloatArray:
        """W with x = W y: y's objective Hessian is the identity (block by block).

        ``Pt2``: the pitch's φ'' basis at the stages (a tilted move; else None).
        """
        P = self.n_params(free_time)
        W = np.zeros((P, P))
        scale = mu if free_time else 1.0
        H = 2.0 * scale * gram / J0
        # Fixed duration: the whole Cholesky factor (an almost quadratic problem, solved in a few
        # iterations).  Free duration: its diagonal only (measured: the shortest-move problem,
        # whose solution presses on the bounds, needs fewer iterations so).
        Rinv = np.diag(1.0 / np.sqrt(np.diag(H))) if free_time else np.linalg.inv(np.linalg.cholesky(H).T)
        for k in range(self.axes):
            sl = slice(k * self.K, (k + 1) * self.K)
            W[sl, sl] = Rinv
        if Pt2 is not None:  # a tilted move
            sl = slice(self.axes * self.K, self.axes * self.K + self.Kt)
            H = 2.0 * scale * tilt_w * (Pt2.T @ Pt2) / len(Pt2)
            W[sl, sl] = np.linalg.inv(np.linalg.cholesky(H + 1e-12 * np.trace(H) / len(H) * np.eye(len(H))).T)
        if free_time:
            W[-1, -1] = T_ref / math.sqrt(2.0)
        return W

    def minimize_residual(self, x0: ArrayLike, T: float) -> Solution:
        """The path of duration ``T`` with the smallest residual within the bounds, from ``x0``.

        Its ``residual`` is the free-swing bound Σ_n (a/K_n) r_n, m; ``violation`` that of the
        bounds (the residual is not constrained).
        """
        A, b = self.linear_equalities(False)
        cons: list[Constraint] = [{"type": "eq", "fun": lambda x: A @ x - b, "jac": lambda x: A}]
        cons.extend(self._path_constraints(T, T))
        scale = self.wave_scale

        def objective(x: FloatArray) -> tuple[float, FloatArray]:
            X, S = self.evaluate(x, T)
            E, dE = self.mode_energy(X[-1])
            val, g = 0.0, np.zeros(S.shape[3])
            for n in range(len(self.modes)):
                # Σ w_n² with the linear amplitude (smooth at rest), in units of 1 % of the radius.
                wn2 = (self.wave_weight[n] / scale) ** 2 * 2.0 / self.ma.w2[n]
                val += wn2 * E[n]
                g += wn2 * (dE[n] @ S[-1][n])
            return val, g

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            # As in solve: scipy-stubs' constraint dicts are scalar-valued, SLSQP's vector-valued.
            res = minimize(  # type: ignore[call-overload]
                objective,
                np.asarray(x0, dtype=float),
                jac=True,
                method="SLSQP",
                constraints=cons,
                options={"maxiter": 300, "ftol": 1e-14},
            )
        viol = 0.0
        for con in cons:
            val = np.atleast_1d(con["fun"](res.x))
            viol = max(viol, float(np.max(np.abs(val))) if con["type"] == "eq" else float(max(0.0, -np.min(val))))
        return Solution(
            x=res.x,
            success=bool(res.success),
            message=str(res.message),
            nit=int(res.nit),
            violation=viol,
            T=T,
            fun=float(res.fun),
            residual=float(self.residual_bound(res.x, T, 0.0)[0]),
        )

    def _path_constraints(self, T_fixed: float | None, T_ref: float) -> list[Constraint]:
        """The peak wave (if bounded), the tank wall and the convex-hull bounds, as SLSQP constraints."""
        cons: list[Constraint] = []
        if self.max_wave is not None:
            # At the nodes, with a margin for the wave between them (a quarter of (ωh)²/8).
            mw = float(self.max_wave) * (1.0 - NODE_MARGIN)

            def wave_fun(x: FloatArray) -> FloatArray:
                X, S = self.evaluate(x, T_fixed)
                W, _ = self._wave_rows(X, S)
                if W.shape[1] == 1:
                    return np.concatenate([1.0 - W[1:, 0] / mw, 1.0 + W[1:, 0] / mw])
                return 1.0 - np.sum(W[1:] ** 2, axis=1) / mw**2

            def wave_jac(x: FloatArray) -> FloatArray:
                X, S = self.evaluate(x, T_fixed)
                W, dW = self._wave_rows(X, S)
                if W.shape[1] == 1:
                    return np.concatenate([-dW[1:, 0] / mw, dW[1:, 0] / mw])
                return -2.0 * np.einsum("kc,kcp->kp", W[1:], dW[1:]) / mw**2

            cons.append({"type": "ineq", "fun": wave_fun, "jac": wave_jac})
        cons.append(
            {
                "type": "ineq",
                "fun": lambda x: np.array([self._wall(x, T_fixed)[0]]),
                "jac": lambda x: self._wall(x, T_fixed)[1][None, :],
            }
        )
        hull = self._hull_constraints(T_fixed, T_ref)
        if hull is not None:
            cons.append(hull)
        return cons

    def _wall(self, x: ArrayLike, T_fixed: float | None) -> tuple[float, FloatArray]:
        """1 − KS(|q_n|²/WALL²) over nodes and modes (≥ 0: every mass inside the tank), and its gradient.

        The Kreisselmeier–Steinhauser function KS(v) = max v + log Σ exp(ρ(v − max v))/ρ is a
        smooth upper bound of the largest v (by at most log(count)/ρ): one constraint row.
        """
        X, S = self.evaluate(x, T_fixed)
        comps = 2 if self.kind in ("planar", "rigid") else 1
        q = X[1:, :, :comps]
        v = np.sum(q * q, axis=2) / WALL**2  # (n, N)
        top = float(np.max(v))
        e = np.exp(KS_RHO * (v - top))
        ks = top + math.log(float(np.sum(e))) / KS_RHO
        wts = e / np.sum(e)
        dv = 2.0 * np.einsum("knc,kncp->knp", q, S[1:, :, :comps, :]) / WALL**2
        return 1.0 - ks, -np.einsum("kn,knp->p", wts, dv)

    def _hull_constraints(self, T_fixed: float | None, T_ref: float) -> Constraint | None:
        """Convex-hull bounds on acceleration, rate and tilt as one block of linear-in-c inequalities."""
        free_time = T_fixed is None
        P = self.n_params(free_time)
        blocks: list[tuple[str, slice, FloatArray, float]] = []
        # Rate hull coefficients per unit c; the first (s'(0) = 0) and the last (s'(1), an equality)
        # are not inequalities: kept, they make the QP's constraints degenerate.
        Rv = self.basis.rate_hull[1:-1, self.free]
        for k in range(self.n_trans):
            sl = slice(k * self.K, (k + 1) * self.K)
            if self.amax is not None:
                blocks.append(("acc", sl, np.eye(self.K), self.amax))
            if self.vmax is not None:
                blocks.append(("vel", sl, Rv, self.vmax))
        if self.kind == "tilt" and self.max_tilt is not None:
            blocks.append(("tilt", slice(self.K, self.K + self.Kt), np.eye(self.Kt), self.max_tilt))
        if not blocks:
            return None
        L = self.L

        def limit(kind: str, bound: float, T: float) -> tuple[float, float]:
            # |c_j| ≤ amax T²/L, |d_j| ≤ vmax T/L, |φ_j| ≤ max_tilt; and d/dT of each.
            if kind == "acc":
                return bound * T * T / L, 2.0 * bound * T / L
            if kind == "vel":
                return bound * T / L, bound / L
            return bound, 0.0

        def fun(x: FloatArray) -> FloatArray:
            T = float(x[-1]) if T_fixed is None else float(T_fixed)
            out = []
            for kind, sl, Mx, bound in blocks:
                lim, _ = limit(kind, bound, T)
                y = Mx @ x[sl]
                out.append((lim - y) / lim)
                out.append((lim + y) / lim)
            return np.concatenate(out)

        def jac(x: FloatArray) -> FloatArray:
            T = float(x[-1]) if T_fixed is None else float(T_fixed)
            rows = []
            for kind, sl, Mx, bound in blocks:
                lim, dlim = limit(kind, bound, T)
                y = Mx @ x[sl]
                for sign in (-1.0, 1.0):
                    J = np.zeros((Mx.shape[0], P))
                    J[:, sl] = sign * Mx / lim
                    if free_time:
                        # d/dT of (lim + sign y)/lim = −sign y dlim/lim².
                        J[:, -1] = -sign * y * dlim / lim**2
                    rows.append(J)
            return np.vstack(rows)

        return {"type": "ineq", "fun": fun, "jac": jac}
