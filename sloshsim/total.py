"""The reference engine of the total liquid system (§2.1.4; derivation in docs/total_system.md).

Independent of MuJoCo: N slosh masses on their paraboloids in a tank that
translates by y(t) and pitches by φ(t) about a pivot z_P above the quiescent
c.g., with the exact kinematics of :mod:`sloshsim._derivation` (the generated
:mod:`sloshsim._total_eqs`); the nonsloshing mass m0 (I0) and the sphere (I_s,
c_s) ride along.  Under prescribed motion the modes do not couple (each sees
only the tank's motion), so the state is (η_n, ζ_n, η̇_n, ζ̇_n) per mode, then
the sphere's rate ψ̇ relative to the tank if I_s > 0:

    M(q_n) (q̈_n + δ_n W_n q̇_n) = G(q_n, q̇_n; ÿ, φ, φ̇, φ̈),      M = I + C_n² q_n q_nᵀ,
    I_s (φ̈ + ψ̈) = −c_s ψ̇.

δ_n W_n q̇_n is mode n's quadratic damping (``drag``, docs/model.md §4), with
W_n = sqrt(|q̇_n|² + C_n² (q_n·q̇_n)²) its speed relative to its paraboloid in
the tank frame (whatever the tank does); skipped for δ_n = 0.

The liquid's force and moment on the tank (tank frame, about the pivot) are
Newton's −Σ m (r̈ − g) and −Σ ρ̃ × m (r̈ − g) over the masses, −I0 φ̈ for the
rotation of m0 and +c_s ψ̇ from the sphere's damper.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, TypeAlias, cast

import numpy as np

from . import _total_eqs as eqs
from . import _total_rigid as general
from ._motionfn import scalar_motion
from ._typing import ArrayLike, FloatArray
from .excitation import Excitation
from .motion import TankMotion, as_motion
from .rigid import RigidMotion
from .trajectory import Trajectory

if TYPE_CHECKING:
    from ._integrate import Initial, IVPMethod
    from .model import BauerModel, LiquidModel

__all__ = [
    "state_size",
    "initial_state",
    "make_rhs",
    "mode_accelerations",
    "reactions",
    "fields",
    "assemble",
    "simulate",
]

#: A mode's parameters in the argument order of :mod:`sloshsim._total_eqs`: (a, C, H, z_P, ω, α, γ, p, g).
_Params: TypeAlias = tuple[float, float, float, float, float, float, float, int, float]
#: The tank's motion at t as the equations take it: (ÿ, cos φ, sin φ, φ̇, φ̈).
_Drive: TypeAlias = tuple[float, float, float, float, float]
#: The same at sample times, and φ: (ÿ, cos φ, sin φ, φ̇, φ̈, φ).
_DriveArrays: TypeAlias = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]
#: A tank motion as the functions here take it (an excitation: lateral only; None: still).
_Motion: TypeAlias = TankMotion | RigidMotion | Excitation | None


def _route(liquid: LiquidModel, motion: _Motion) -> TankMotion | RigidMotion:
    """The motion as this module's equations (a TankMotion) or the general ones (a RigidMotion) take it.

    A RigidMotion that only moves y and pitch becomes its TankMotion unless the model asks for
    the general equations (``general_motion``); one that moves more needs that model.
    """
    if isinstance(motion, RigidMotion):
        if liquid.general_motion:
            return motion
        planar = motion.as_tank_motion()
        if planar is None:
            raise ValueError(
                f"motion must move only y and pitch for a LiquidModel with general_motion=False (got a "
                f"RigidMotion moving {', '.join(motion.moving)}): run it through liquid.prepare(motion)"
            )
        return planar
    if liquid.general_motion:
        from .rigid import as_rigid

        return as_rigid(motion)
    return as_motion(motion)


def _params(mode: BauerModel, pivot: float) -> _Params:
    return (mode.radius, mode.C, mode.height, pivot, mode.omega, mode.alpha, mode.gamma, mode.order, mode.gravity)


def _has_sphere(liquid: LiquidModel) -> bool:
    return liquid.sphere_inertia > 0.0


def state_size(liquid: LiquidModel) -> int:
    """4 per mode, plus 1 for the sphere's rate when I_s > 0 (``liquid.state_size``)."""
    return liquid.state_size


def initial_state(liquid: LiquidModel, initial: Initial = None) -> FloatArray:
    """The start of every mode and the sphere (:meth:`sloshsim.LiquidModel.initial_state`)."""
    return liquid.initial_state(initial)


def _drive(motion: TankMotion) -> Callable[[float], _Drive]:
    lat = scalar_motion(motion.lateral)
    pit = scalar_motion(motion.pitch)

    def drive(t: float) -> _Drive:
        ydd = lat(t)[2]
        ph, phd, phdd = pit(t)
        return ydd, math.cos(ph), math.sin(ph), phd, phdd

    return drive


def make_rhs(liquid: LiquidModel, motion: _Motion) -> Callable[[float, Sequence[float] | FloatArray], list[float]]:
    """``f(t, s)`` for :func:`scipy.integrate.solve_ivp` (scalar arithmetic per mode)."""
    motion = _route(liquid, motion)
    if isinstance(motion, RigidMotion):
        return general.make_rhs(liquid, motion)
    params = [_params(m, motion.pivot) for m in liquid.modes]
    drive = _drive(motion)
    slosh_rhs = eqs.slosh_rhs
    N = liquid.n_modes
    sphere = _has_sphere(liquid)
    cs_over_is = liquid.sphere_damping / liquid.sphere_inertia if sphere else 0.0
    drags = [m.drag for m in liquid.modes]

    def rhs(t: float, s: Sequence[float] | FloatArray) -> list[float]:
        ydd, c, sn, phd, phdd = drive(t)
        out = [0.0] * (4 * N + (1 if sphere else 0))
        for n in range(N):
            i = 4 * n
            eta, zeta, de, dz = s[i], s[i + 1], s[i + 2], s[i + 3]
            pr = params[n]
            g1, g2 = slosh_rhs(*pr, eta, zeta, de, dz, ydd, c, sn, phd, phdd)
            c2 = pr[1] * pr[1]
            proj = c2 * (eta * g1 + zeta * g2) / (1.0 + c2 * (eta * eta + zeta * zeta))
            out[i] = de
            out[i + 1] = dz
            out[i + 2] = g1 - proj * eta
            out[i + 3] = g2 - proj * zeta
            if drags[n]:
                qv = eta * de + zeta * dz
                dw = drags[n] * math.sqrt(de * de + dz * dz + c2 * qv * qv)
                out[i + 2] -= dw * de
                out[i + 3] -= dw * dz
        if sphere:
            out[-1] = -phdd - cs_over_is * s[-1]
        return out

    return rhs


def _drive_arrays(motion: TankMotion, t: ArrayLike) -> _DriveArrays:
    t = np.asarray(t, dtype=float)
    ones = np.ones_like(t)
    ydd = np.asarray(motion.lateral.acceleration(t), dtype=float) * ones
    ph = np.asarray(motion.pitch.displacement(t), dtype=float) * ones
    phd = np.asarray(motion.pitch.velocity(t), dtype=float) * ones
    phdd = np.asarray(motion.pitch.acceleration(t), dtype=float) * ones
    return ydd, np.cos(ph), np.sin(ph), phd, phdd, ph


def mode_accelerations(liquid: LiquidModel, motion: _Motion, t: ArrayLike, states: ArrayLike) -> FloatArray:
    """(n, N, 2) q̈ of every mode at the samples ``t`` (n,) for ``states`` (n, ``liquid.state_size``)."""
    motion = _route(liquid, motion)
    if isinstance(motion, RigidMotion):
        return general.mode_accelerations(liquid, motion, t, states)
    states = np.asarray(states, dtype=float)
    ydd, c, sn, phd, phdd, _ = _drive_arrays(motion, t)
    out = np.empty((len(states), liquid.n_modes, 2))
    for n, m in enumerate(liquid.modes):
        eta, zeta, de, dz = (states[:, 4 * n + k] for k in range(4))
        g1, g2 = eqs.slosh_rhs(*_params(m, motion.pivot), eta, zeta, de, dz, ydd, c, sn, phd, phdd)
        out[:, n, 0], out[:, n, 1] = general.mode_qdd(m, eta, zeta, de, dz, g1, g2)
    return out


def reactions(
    liquid: LiquidModel, motion: _Motion, t: ArrayLike, states: ArrayLike, qdd: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """Force (n, 3) and moment (n, 3) of the liquid on the tank (columns as :class:`~sloshsim.Trajectory`).

    ``qdd``: the modes' accelerations if already known (else from the equations).
    """
    motion = _route(liquid, motion)
    if isinstance(motion, RigidMotion):
        return general.reactions(liquid, motion, t, states, qdd)
    states = np.asarray(states, dtype=float)
    if qdd is None:
        qdd = mode_accelerations(liquid, motion, t, states)
    ydd, c, sn, phd, phdd, _ = _drive_arrays(motion, t)
    zero = np.zeros_like(ydd)
    force = np.zeros((len(states), 3))
    moment = np.zeros((len(states), 3))
    for n, m in enumerate(liquid.modes):
        eta, zeta, de, dz = (states[:, 4 * n + k] for k in range(4))
        r = eqs.reactions(
            *_params(m, motion.pivot), eta, zeta, de, dz, ydd, c, sn, phd, phdd, qdd[:, n, 0], qdd[:, n, 1]
        )
        force += m.mass * np.column_stack(r[:3])
        moment += m.mass * np.column_stack(r[3:])
    if liquid.rigid_mass > 0.0:
        # m0 is a mass point held at (0, 0, H0) of the tank frame: the kinematics of a slosh
        # mass at rest on a flat paraboloid (C = 0; ω, α, γ, p do not enter the reactions).
        rigid: _Params = (liquid.radius, 0.0, liquid.rigid_height, motion.pivot, 1.0, 0.0, 0.0, 2, liquid.gravity)
        r = eqs.reactions(*rigid, zero, zero, zero, zero, ydd, c, sn, phd, phdd, zero, zero)
        force += liquid.rigid_mass * np.column_stack(r[:3])
        moment += liquid.rigid_mass * np.column_stack(r[3:])
    # The rotation of m0 (inertia I0 about its own transverse axis) and the sphere's damper.
    moment[:, 0] -= liquid.rigid_inertia * phdd
    if _has_sphere(liquid):
        moment[:, 0] += liquid.sphere_damping * states[:, -1]
    return force, moment


def fields(
    liquid: LiquidModel,
    motion: _Motion,
    t: ArrayLike,
    states: ArrayLike,
    *,
    force: FloatArray | None = None,
    moment: FloatArray | None = None,
    mode_vertical: FloatArray | None = None,
) -> dict[str, Any]:
    """The :class:`~sloshsim.Trajectory` fields from states (n, ``liquid.state_size``); force,
    moment and rises from the equations unless given (an engine reports its own)."""
    motion = _route(liquid, motion)
    if isinstance(motion, RigidMotion):
        return general.fields(liquid, motion, t, states, force=force, moment=moment, mode_vertical=mode_vertical)
    t = np.asarray(t, dtype=float)
    states = np.asarray(states, dtype=float).reshape(len(t), state_size(liquid))
    if force is None or moment is None:
        f, mo = reactions(liquid, motion, t, states)
        force = f if force is None else force
        moment = mo if moment is None else moment
    modes, mode_vertical, e = general.mode_fields(liquid, states, mode_vertical)
    rate = states[:, -1] if _has_sphere(liquid) else np.zeros(len(t))
    e = e + 0.5 * liquid.sphere_inertia * rate**2
    ones = np.ones_like(t)
    return {
        "t": t,
        "eta": modes[:, 0, 0],
        "zeta": modes[:, 0, 1],
        "eta_dot": modes[:, 0, 2],
        "zeta_dot": modes[:, 0, 3],
        "vertical": mode_vertical[:, 0],
        "force": force,
        "energy": e,
        "tank": np.asarray(motion.lateral.displacement(t), dtype=float) * ones,
        "moment": moment,
        "pitch": np.asarray(motion.pitch.displacement(t), dtype=float) * ones,
        "modes": modes,
        "mode_vertical": mode_vertical,
        "sphere_rate": rate,
    }


def assemble(
    liquid: LiquidModel,
    motion: _Motion,
    t: ArrayLike,
    states: ArrayLike,
    *,
    engine: str = "reference",
    meta: dict[str, Any] | None = None,
    force: FloatArray | None = None,
    moment: FloatArray | None = None,
    mode_vertical: FloatArray | None = None,
) -> Trajectory:
    """A :class:`~sloshsim.Trajectory` from states (n, ``liquid.state_size``) (:func:`fields`)."""
    motion = _route(liquid, motion)
    got = fields(liquid, motion, t, states, force=force, moment=moment, mode_vertical=mode_vertical)
    return Trajectory(**got, model=liquid, excitation=motion, engine=engine, meta=meta or {})


def simulate(
    liquid: LiquidModel,
    motion: _Motion = None,
    duration: float | None = None,
    *,
    initial: Initial = None,
    t_eval: ArrayLike | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: IVPMethod = "DOP853",
) -> Trajectory:
    """Integrate the total liquid system from t = 0 to ``duration`` (s).

    Parameters
    ----------
    liquid : LiquidModel
    motion : TankMotion, RigidMotion, Excitation or None
        Prescribed tank motion (an excitation: lateral only; None: still; a
        RigidMotion that moves more than y and pitch runs the general equations,
        :mod:`sloshsim._total_rigid`).
    duration : float
        s (> 0).
    initial : preset, 4 numbers or (N, 4) array
        See :func:`initial_state`.
    t_eval : (n,) array, optional
        Output times in [0, duration]; default 50 per shortest period (the
        highest mode's, or the motion's).
    rtol, atol : float
        Tolerances of :func:`scipy.integrate.solve_ivp`.

    Returns
    -------
    Trajectory
        With ``modes``, ``force`` and ``moment`` of the whole liquid, ``pitch``
        and ``sphere_rate``.

    Raises
    ------
    SloshDivergence
        If a slosh mass reaches the tank wall (|q_n| = 1) or the state turns
        non-finite; the trajectory up to then is attached.
    """
    from .reference import simulate as run

    # reference.simulate's annotation predates RigidMotion; LiquidModel.prepare takes it.
    return run(liquid, cast(Any, motion), duration, initial=initial, t_eval=t_eval, rtol=rtol, atol=atol, method=method)
