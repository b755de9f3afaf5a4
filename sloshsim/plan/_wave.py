"""Wall wave heights of a run and of a mode state: what the planner bounds and reports.

Mode n's slosh mass at a q_n = a (η_n, ζ_n) raises the free surface at the wall
by x̄_n = a |q_n| / K_n (eq. 2.7 for mode n, ``CylindricalTank.mode_wave_factor``)
in the direction of q_n.  The wall wave at azimuth θ is Σ_n (a/K_n) q_n·(cos θ, sin θ),
so its largest value round the wall is |Σ_n (a/K_n) q_n|: that is the wave height
of a state.  After the move the tank is at rest and each mode swings freely; its
largest excursion r_n solves V_n(r_n) = E_n (its energy, eq. of docs/model.md §4), so
Σ_n (a/K_n) r_n bounds every later wave height (damping only lowers it).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, TypeAlias, cast, overload

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..excitation import ArrayTimes
from ..model import BauerModel, LiquidModel
from ..system import check_model
from ..tank import bessel_roots

if TYPE_CHECKING:
    from .._typing import Tank
    from ..trajectory import Trajectory

#: What the planner plans for: one slosh mode or a model of several.
Model: TypeAlias = BauerModel | LiquidModel

__all__ = ["modes_of", "wave_factors", "wave_height", "free_amplitude", "measure"]


def modes_of(model: Model) -> tuple[BauerModel, ...]:
    """The slosh modes (BauerModel objects) of a BauerModel or a LiquidModel (``model.slosh_modes``)."""
    return check_model(model).slosh_modes


def _run_model(run: Trajectory, model: Model | None) -> Model:
    """``model``, or else the run's own model (a ValueError unless it has slosh modes)."""
    m = run.model if model is None else model
    modes_of(cast(Model, m))
    return cast(Model, m)


def wave_factors(model: Model, tank: Tank | None = None) -> FloatArray:
    """(N,) K_n: slosh-mass displacement per wall wave amplitude of each mode.

    From ``tank`` (or a LiquidModel's own tank) if given: ``tank.mode_wave_factor(n)``.
    Otherwise the cylinder's (2.7) written with the model's own frequencies,
    K_n = (ε_n² − 1) g / (2 ω_n² a), which is the same number for a cylinder's
    linear-theory parameters (ω_n² = (g/a) ε_n tanh(ε_n h/a)).
    """
    modes = modes_of(model)
    tank = tank if tank is not None else getattr(model, "tank", None)
    if tank is not None and hasattr(tank, "mode_wave_factor"):
        return np.array([float(tank.mode_wave_factor(n)) for n in range(1, len(modes) + 1)])
    eps = bessel_roots(len(modes))
    return np.array([(e * e - 1.0) * m.gravity / (2.0 * m.omega**2 * m.radius) for e, m in zip(eps, modes)])


def wave_height(run: Trajectory, model: Model | None = None, *, tank: Tank | None = None) -> FloatArray:
    """(n,) wall wave height of a :class:`~sloshsim.Trajectory`, m: |Σ_n (a/K_n) q_n| at each sample."""
    model = _run_model(run, model)
    K = wave_factors(model, tank)
    a = modes_of(model)[0].radius
    q = np.asarray(run.modes)[:, :, :2]
    w = np.einsum("tnk,n->tk", q, a / K)
    return np.hypot(w[:, 0], w[:, 1])


@overload
def free_amplitude(mode: BauerModel, energy: float) -> float: ...
@overload
def free_amplitude(mode: BauerModel, energy: ArrayTimes) -> FloatArray: ...
@overload
def free_amplitude(mode: BauerModel, energy: ArrayLike) -> float | FloatArray: ...
def free_amplitude(mode: BauerModel, energy: ArrayLike) -> float | FloatArray:
    """r/a reached by a free swing of ``energy`` (per unit m a², 1/s²): V(r) = E.

    V = ½ω²u + αω² u^p/(2p), u = (r/a)²; Newton's method in u (convex, increasing).
    """
    E = np.maximum(np.asarray(energy, dtype=float), 0.0)
    w2, al, p = mode.omega**2, mode.alpha, mode.order
    u = 2.0 * E / w2
    if al > 0:
        for _ in range(60):
            F = 0.5 * w2 * u + al * w2 * u**p / (2 * p) - E
            dF = 0.5 * w2 + 0.5 * al * w2 * u ** (p - 1)
            step = F / dF
            u = np.maximum(u - step, 0.0)
            if np.all(np.abs(step) <= 1e-15 * np.maximum(u, 1e-300)):
                break
    return np.sqrt(u)


def measure(run: Trajectory, end: float, model: Model | None = None, *, tank: Tank | None = None) -> dict[str, float]:
    """Peak wave height up to ``end`` (s) and the largest after it, m, from a run's samples.

    Returns ``{"peak_wave_m", "residual_wave_m", "residual_bound_m"}``; the bound is the
    free-swing bound Σ_n (a/K_n) r_n of the state at the first sample at or after ``end``.
    """
    model = _run_model(run, model)
    w = wave_height(run, model, tank=tank)
    t = np.asarray(run.t)
    during = t <= end + 1e-12
    after = t >= end - 1e-12
    modes = modes_of(model)
    K = wave_factors(model, tank)
    i = int(np.argmax(after)) if np.any(after) else len(t) - 1
    from ..dynamics import energy

    bound = 0.0
    for n, m in enumerate(modes):
        E = float(energy(m, np.asarray(run.modes)[i, n]))
        bound += m.radius * float(free_amplitude(m, E)) / K[n]
    return {
        "peak_wave_m": float(np.max(w[during])) if np.any(during) else 0.0,
        "residual_wave_m": float(np.max(w[after])) if np.any(after) else math.nan,
        "residual_bound_m": float(bound),
    }
