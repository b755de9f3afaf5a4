"""The spherical pendulum's MuJoCo engine: a ball joint on a tank slide, RK4, no callback.

``mjcf/pendulum.xml`` set from a :class:`~sloshsim.pendulum.PendulumModel` by
element name (:func:`pendulum_spec`), and :func:`simulate`, the ``"pendulum"``
entry of :data:`sloshsim.analog._SIMULATORS` (run it as
``sloshsim.analog.simulate(pendulum_model, ...)``).  The model and its equations
stay in :mod:`sloshsim.pendulum`, which does not import MuJoCo.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from .. import _passive
from .. import _validate as v
from .._integrate import Initial, check_run, check_t_eval, default_t_eval
from .._typing import ArrayLike, FloatArray
from ..assets import load_spec
from ..errors import SloshDivergence
from ..excitation import Excitation, Harmonic, Still, as_excitation
from ..pendulum import PendulumModel
from ..trajectory import Trajectory

__all__ = ["TANK_MASS_RATIO", "BOB_INERTIA_RATIO", "PENDULUM_XML", "pendulum_spec", "simulate"]

#: The MJCF file of the pendulum on its tank slide (see the comments in the file).
PENDULUM_XML = "pendulum.xml"
#: Effective mass of the tank slide joint relative to the bob (joint armature).
#: The bob's reaction changes the tank's acceleration by ~1/TANK_MASS_RATIO of
#: the prescribed one, far below the RK4 error.
TANK_MASS_RATIO = 1e10
#: Rotational inertia of the MuJoCo bob about its centre, relative to m_s L².
#: A body needs some inertia, and explicit RK4 on the ball joint's damping
#: about the rod axis needs it not tiny (step·damping/inertia must stay small).
#: The bob is then a rigid body of mass m_c = m_s/(1 − ε) with its centre at
#: L_c = (1 − ε) L: m_c L_c = m_s L (gravity and tank forcing) and
#: m_c L_c² + ε m_s L² = m_s L² (inertia), so the rod's motion is exactly the
#: point-mass pendulum's.  Its isotropic inertia and the absence of torque
#: about the rod keep the spin about the rod at zero.
BOB_INERTIA_RATIO = 0.1
#: Mass and inertia of the tank body relative to the bob's (the slide's armature carries it).
_TANK_BODY = 1e-6


def _check_model(model: object) -> PendulumModel:
    if not isinstance(model, PendulumModel):
        raise ValueError(f"model must be a PendulumModel (got {type(model).__name__})")
    return model


def _inertial(body: mujoco.MjsBody, mass: float, pos: list[float], diag: float) -> None:
    body.explicitinertial = True
    body.mass = mass
    body.ipos = pos
    body.inertia = [diag, diag, diag]


def pendulum_spec(model: PendulumModel, *, stiffness: float = 0.0) -> mujoco.MjSpec:
    """``mjcf/pendulum.xml`` set to ``model`` (MuJoCo axes: Z up, excitation along Y); not compiled.

    The paper's (x, y, z) map to MuJoCo's (−Z, Y, X): η is the bob's Y / a and
    ζ its X / a.  The tank is the slide joint ``tank`` along Y with armature
    TANK_MASS_RATIO · m_s and the given stiffness (N/m); the bob hangs from
    the ball joint ``swing`` at the tank's origin, a rigid body equivalent to the
    point mass L below (see BOB_INERTIA_RATIO).
    Ball-joint damping 2 m_s ω_s γ L² equals the force −2 m_s ω_s γ v_rel on
    the bob (v_rel = ω × p with no spin about the rod).  ``spec.to_xml()`` gives
    the file of this pendulum.
    """
    _check_model(model)
    m, L, g = model.mass, model.length, model.gravity
    eps = BOB_INERTIA_RATIO
    inertia = eps * m * L * L
    spec = load_spec(PENDULUM_XML)
    spec.option.gravity = [0.0, 0.0, -g]
    tank = spec.joint("tank")
    tank.armature = TANK_MASS_RATIO * m
    tank.stiffness = [float(stiffness), 0.0, 0.0]  # linear (MuJoCo 4: a, b, c)
    _inertial(spec.body("tank"), m * _TANK_BODY, [0.0, 0.0, 0.0], _TANK_BODY * inertia)
    spec.joint("swing").damping = [2.0 * m * model.omega * model.gamma * L * L, 0.0, 0.0]
    _inertial(spec.body("bob"), m / (1.0 - eps), [0.0, 0.0, -(1.0 - eps) * L], inertia)
    rod = spec.geom("rod")
    rod.fromto = [0.0, 0.0, 0.0, 0.0, 0.0, -L]
    rod.size = [0.01 * L, 0.0, 0.0]
    ball = spec.geom("bob")
    ball.pos = [0.0, 0.0, -L]
    ball.size = [0.05 * L, 0.0, 0.0]
    return spec


def _quat_from_to(d0: FloatArray, d1: FloatArray) -> FloatArray:
    """Unit quaternion (w, x, y, z) of the smallest rotation taking unit d0 to unit d1."""
    c = float(np.dot(d0, d1))
    axis = np.cross(d0, d1)
    sn = float(np.linalg.norm(axis))
    if sn < 1e-300:
        return np.array([1.0, 0.0, 0.0, 0.0])
    ang = math.atan2(sn, c)
    return np.concatenate([[math.cos(ang / 2)], math.sin(ang / 2) * axis / sn])


def _quat_to_mat(qt: FloatArray) -> FloatArray:
    w, x, y, z = qt
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _trajectory(
    model: PendulumModel,
    excitation: Excitation,
    t: FloatArray,
    states: FloatArray,
    vertical: FloatArray,
    meta: dict[str, Any] | None = None,
) -> Trajectory:
    got = model.fields(excitation, t, states, vertical=vertical)
    return Trajectory(**got, model=model, excitation=excitation, engine="pendulum-mujoco", meta=meta or {})


def simulate(
    model: PendulumModel,
    excitation: Harmonic | Still | None = None,
    duration: float | None = None,
    *,
    initial: Initial = None,
    t_eval: ArrayLike | None = None,
    steps_per_period: int = 400,
    timestep: float | None = None,
) -> Trajectory:
    """The pendulum in MuJoCo: a ball joint on a tank slide, RK4, no callback.

    How the tank motion reaches the bob at every RK4 stage: the tank is a
    slide joint whose motion is not driven but *is* the prescribed one.  For
    y_T = y0 cos Ωt it is a harmonic oscillator of stiffness k = M Ω² (M the
    total mass on the slide, dominated by an armature TANK_MASS_RATIO · m_s)
    started at y_T = y0, ẏ_T = 0, so MuJoCo integrates y_T(t) with the same RK4
    stages as the bob, and the bob's reaction perturbs it by a relative
    1/TANK_MASS_RATIO.  The error is then that of RK4 on the whole system,
    O(h⁴) (about 1e-7 relative after 20 periods at 400 steps per period),
    instead of the O(h) of a force held constant over each step.
    A mocap tank would transmit no acceleration, and a force set between
    steps is constant over the RK4 stages, so neither is used.

    Parameters
    ----------
    model : PendulumModel
    excitation : Harmonic, Still or None
        Other excitations are refused (ValueError): their acceleration cannot
        be generated by a passive element without a callback.
    duration : float
        s (> 0).
    initial : preset name or (η, ζ, η̇, ζ̇)
    t_eval : array, optional
        Output times in [0, duration] (default 50 per shortest period); the
        step is adjusted so that every output time is a step end.
    steps_per_period : int
        RK4 steps per shortest period (natural or forcing), >= 20.
    timestep : float, optional
        Longest step, s, instead of ``steps_per_period`` (the analog's option):
        converted to steps per shortest period (at least 20).

    Returns
    -------
    Trajectory (engine ``"pendulum-mujoco"``); ``vertical`` from MuJoCo's bob
    height, ``meta["tank_error"]`` the largest |y_T(MuJoCo) − y_T(exact)| / a.
    """
    model = _check_model(model)
    given = as_excitation(excitation)
    if not isinstance(given, (Harmonic, Still)):
        raise ValueError(
            f"excitation must be Harmonic, Still or None for the MuJoCo pendulum (got {type(given).__name__})"
        )
    excitation = given
    duration = check_run(duration, 1.0, 1.0)
    if timestep is not None:
        fastest = max(model.omega, float(getattr(excitation, "max_frequency", 0.0) or 0.0))
        steps_per_period = max(20, math.ceil(2.0 * math.pi / fastest / v.positive("timestep", timestep)))
    steps_per_period = v.integer_at_least("steps_per_period", steps_per_period, 20)
    s0 = model.initial_state(initial)
    t_eval = default_t_eval(model, excitation, duration) if t_eval is None else check_t_eval(t_eval, 0.0, duration)
    if isinstance(excitation, Harmonic) and excitation.amplitude > 0:
        Om, y0 = excitation.frequency, excitation.amplitude
    else:
        Om, y0 = 0.0, 0.0
    m_total = TANK_MASS_RATIO * model.mass + model.mass * _TANK_BODY + model.mass / (1.0 - BOB_INERTIA_RATIO)
    # Compiled through the callback owner: compiling raises while a Python
    # passive callback is installed (e.g. inside a Bauer analog run).
    mj = _passive.compile_spec(pendulum_spec(model, stiffness=m_total * Om * Om))
    d = mujoco.MjData(mj)
    jt = mj.joint("tank")
    js = mj.joint("swing")
    bob = mj.body("bob").id
    a, L = model.radius, model.length
    # Initial state: bob at p = (aζ, aη, −sqrt(L² − a²|q|²)) relative to the hinge.
    X, Y = a * s0[1], a * s0[0]
    Zp = -math.sqrt(L * L - X * X - Y * Y)
    p = np.array([X, Y, Zp])
    vel = np.array([a * s0[3], a * s0[2], -(X * a * s0[3] + Y * a * s0[2]) / Zp])
    quat = _quat_from_to(np.array([0.0, 0.0, -1.0]), p / L)
    omega_world = np.cross(p, vel) / (L * L)
    d.qpos[jt.qposadr[0]] = y0
    d.qvel[jt.dofadr[0]] = 0.0
    d.qpos[js.qposadr[0] : js.qposadr[0] + 4] = quat
    # Ball-joint velocity is the angular velocity in the bob's own frame.
    d.qvel[js.dofadr[0] : js.dofadr[0] + 3] = _quat_to_mat(quat).T @ omega_world
    mujoco.mj_forward(mj, d)
    fastest = max(model.omega, Om)
    h_max = 2.0 * math.pi / fastest / steps_per_period
    states = np.empty((len(t_eval), 4))
    vertical = np.empty(len(t_eval))
    tank_err = 0.0
    dof = js.dofadr[0]
    for i, te in enumerate(t_eval):
        gap = te - d.time
        if gap > 0:
            n = max(1, int(math.ceil(gap / h_max - 1e-9)))
            mj.opt.timestep = gap / n
            for _ in range(n):
                mujoco.mj_step(mj, d)
            mujoco.mj_forward(mj, d)
        # The rod's direction (not the MuJoCo centre of mass, at L_c) gives the bob.
        rel = d.xmat[bob].reshape(3, 3) @ np.array([0.0, 0.0, -L])
        w_world = d.xmat[bob].reshape(3, 3) @ d.qvel[dof : dof + 3]
        vrel = np.cross(w_world, rel)
        states[i] = (rel[1] / a, rel[0] / a, vrel[1] / a, vrel[0] / a)
        vertical[i] = rel[2] + L
        if not np.all(np.isfinite(states[i])) or math.hypot(states[i, 0], states[i, 1]) >= model.max_displacement:
            partial = _trajectory(model, excitation, t_eval[:i], states[:i], vertical[:i])
            raise SloshDivergence(
                "the bob reached the tank wall or the hinge's plane, or the state is non-finite", float(te), partial
            )
        tank_err = max(tank_err, abs(d.qpos[jt.qposadr[0]] - float(excitation.displacement(te))) / a)
    # d.time accumulates rounding; the output times are the requested ones.
    meta = {"tank_error": tank_err, "steps_per_period": steps_per_period}
    return _trajectory(model, excitation, t_eval, states, vertical, meta)
