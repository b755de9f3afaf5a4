"""The period map P(u0; ν) of one model and forcing, with its exact derivatives.

A fixed-step 8th-order Runge–Kutta integration over one forcing period whose
variational part is the exact derivative of the discrete map (the monodromy
∂P/∂u0 and ∂P/∂ν), from the rates and the analytic Jacobian at every stage at
once (:func:`sloshsim.dynamics.tangent`, vectorized over states), and the
conversion between physical and nondimensional states.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _dop853 as _dop
from .._typing import ArrayLike, FloatArray
from ..dynamics import jacobian, make_rhs, tangent
from ..excitation import Harmonic
from ..model import BauerModel

# -- the Runge–Kutta tableau ---------------------------------------------------
# The 12-stage, 8th-order Dormand–Prince scheme (the propagating part of
# DOP853, kept with its published source in sloshsim._dop853), used here with a
# fixed step: the error estimator is not needed because the step count is fixed
# and checked against solve_ivp in the tests.
_S = _dop.STAGES
_A = np.array(_dop.A, dtype=float)
_B = np.array(_dop.B, dtype=float)
_C = np.array(_dop.C, dtype=float)
_A_ROWS = [(_A[i, :i].copy()) for i in range(_S)]
_A_SPARSE = [[(j, float(_A[i, j])) for j in range(i) if _A[i, j] != 0.0] for i in range(_S)]
_B_SPARSE = [(j, float(_B[j])) for j in range(_S) if _B[j] != 0.0]


#: ∂ṡ/∂s at many states at once, (n, 4, 4) for states (n, 4): :func:`sloshsim.dynamics.jacobian`,
#: which is vectorized over states (kept under this name for the code that imports it from here).
jacobian_batch = jacobian


# -- the period map ----------------------------------------------------------


@dataclass(frozen=True)
class MapValue:
    """P(u0; ν) and its derivatives (nondimensional state u; no derivatives: None)."""

    end: FloatArray  # (4,) u(2π)
    monodromy: FloatArray | None  # (4, 4) ∂u(2π)/∂u0 (None when evaluated with derivatives=False)
    dnu: FloatArray | None  # (4,) ∂u(2π)/∂ν (None when evaluated with derivatives=False)
    mean_angular_momentum: float  # orbit average of η ζ' − ζ η' (units of ω_s)
    max_r: float  # max |q| over the RK stages
    max_eta: float  # max |η|
    max_zeta: float  # max |ζ|


class PeriodMap:
    """The period map of one model and excitation amplitude, as a function of (u0, ν).

    Parameters
    ----------
    model : BauerModel
    forcing : float
        f = y0/a (>= 0).
    steps : int
        Runge–Kutta steps per forcing period (fixed; 64 keeps the map within
        ~1e-12 of an adaptive DOP853 at rtol 1e-12 for |q| up to ~0.5).
    """

    def __init__(self, model: BauerModel, forcing: float, *, steps: int = 64) -> None:
        self.model = model
        self.unit = model.replace(omega=1.0)
        self.forcing = float(forcing)
        self.steps = int(steps)
        self.evaluations = 0

    def __call__(self, u0: Sequence[float] | FloatArray, nu: float, *, derivatives: bool = True) -> MapValue:
        self.evaluations += 1
        unit = self.unit
        f0 = self.forcing
        n = self.steps
        rhs = make_rhs(unit, Harmonic(f0 * unit.radius, nu))
        H = 2.0 * math.pi / nu / n  # step in τ
        # The state loop is sequential, so it runs on Python floats: numpy's
        # per-call overhead on 4-vectors would cost more than the arithmetic.
        # Only the nonzero entries of the tableau are used.
        ha = [[(j, H * a) for j, a in cols] for cols in _A_SPARSE]
        hb = [(j, H * b) for j, b in _B_SPARSE]
        hc = [H * c for c in _C]
        stages: list[list[float]] = []
        # stage derivatives; every K[i] is set before it is read (the placeholders never are)
        K: list[Sequence[float]] = [()] * _S
        y0, y1, y2, y3 = (float(x) for x in u0)
        for step in range(n):
            t = step * H
            yi = [y0, y1, y2, y3]
            stages.append(yi)
            K[0] = rhs(t, yi)
            for i in range(1, _S):
                s0, s1, s2, s3 = y0, y1, y2, y3
                for j, a in ha[i]:
                    k = K[j]
                    s0 += a * k[0]
                    s1 += a * k[1]
                    s2 += a * k[2]
                    s3 += a * k[3]
                yi = [s0, s1, s2, s3]
                stages.append(yi)
                K[i] = rhs(t + hc[i], yi)
            for j, b in hb:
                k = K[j]
                y0 += b * k[0]
                y1 += b * k[1]
                y2 += b * k[2]
                y3 += b * k[3]
        y = np.array([y0, y1, y2, y3])
        Y = np.array(stages).reshape(n, _S, 4)
        # Stage states of every step; the rest is vectorized over them.
        flat = Y.reshape(-1, 4)
        r2 = flat[:, 0] ** 2 + flat[:, 1] ** 2
        L = flat[:, 0] * flat[:, 3] - flat[:, 1] * flat[:, 2]
        mean_L = float(np.sum(L.reshape(n, _S) @ _B) / n)
        max_r = float(np.sqrt(r2.max()))
        ext = (max_r, float(np.abs(flat[:, 0]).max()), float(np.abs(flat[:, 1]).max()))
        if not derivatives:
            return MapValue(y, None, None, mean_L, *ext)
        theta = ((np.arange(n)[:, None] + _C[None, :]) * (2.0 * math.pi / n)).reshape(-1)
        F = nu * nu * f0 * np.cos(theta)
        # In phase time θ: du/dθ = g = f/ν, ∂g/∂u = J/ν,
        # ∂g/∂ν = −g/ν + 2 f0 cos θ (0, 0, M⁻¹e_η)  (F = ν² f0 cos θ).
        rates, J, gain = tangent(unit, flat, F)
        G = J / nu
        gval = rates / nu
        P: FloatArray = 2.0 * f0 * np.cos(theta)[:, None] * gain[:, :, 0]  # ∂ṡ/∂F = (0, 0, M⁻¹e_η)
        P -= gval / nu
        # Augmented 5×5 local propagators, vectorized over steps.
        G = G.reshape(n, _S, 4, 4)
        P = P.reshape(n, _S, 4)
        h = 2.0 * math.pi / n
        E = np.zeros((4, 5))
        E[:, :4] = np.eye(4)
        Ls = np.empty((_S, n, 4, 5))
        Z: FloatArray
        for i in range(_S):
            if i == 0:
                Z = np.broadcast_to(E, (n, 4, 5))
            else:
                Z = E + h * np.tensordot(_A_ROWS[i], Ls[:i], axes=(0, 0))
            Li = G[:, i] @ Z
            Li[:, :, 4] += P[:, i]
            Ls[i] = Li
        R = E + h * np.tensordot(_B, Ls, axes=(0, 0))  # (n, 4, 5)
        M = np.zeros((n, 5, 5))
        M[:, :4, :] = R
        M[:, 4, 4] = 1.0
        # Ordered product M_{n-1} … M_0 by pairwise reduction.
        while M.shape[0] > 1:
            if M.shape[0] % 2:
                M = np.concatenate([M[1:2] @ M[0:1], M[2:]])
                continue
            M = M[1::2] @ M[0::2]
        M = M[0]
        return MapValue(y, M[:4, :4].copy(), M[:4, 4].copy(), mean_L, *ext)


def to_physical(model: BauerModel, u: ArrayLike) -> FloatArray:
    """Nondimensional u = (η, ζ, η̇/ω, ζ̇/ω) → physical (η, ζ, η̇, ζ̇)."""
    s = np.array(u, dtype=float)
    s[..., 2:] *= model.omega
    return s


def to_unit(model: BauerModel, s: ArrayLike) -> FloatArray:
    """Physical state → nondimensional u."""
    u = np.array(s, dtype=float)
    u[..., 2:] /= model.omega
    return u


def _derivatives(mv: MapValue) -> tuple[FloatArray, FloatArray]:
    """(monodromy, ∂P/∂ν) of a map value; the continuation always evaluates the map with them."""
    if mv.monodromy is None or mv.dnu is None:
        raise ValueError("the period map was evaluated without derivatives (derivatives=False)")
    return mv.monodromy, mv.dnu
