"""Moves in the plane in both engines: the tank translates along y and across it.

The engines' models take a tank motion along the excitation axis (and pitch),
not a second translation, so a move in the plane runs here:

* reference: every mode's (2.12–2.13) with both forcing components,
  −(ÿ, ẍ)/a on (η, ζ) (the tank frame translates, so that is all a second axis
  adds), through the one reference driver (:func:`sloshsim._integrate.integrate`:
  DOP853 at rtol 1e-10, restarted at the paths' knots, the wall as its event and
  a divergence that keeps the run up to it);
* MuJoCo: the tank rides (``analog.build_many``, free mode) on a carriage with
  two slide joints whose mass is CARRIAGE_MASS times the liquid's; a feedforward
  force, (carriage + tank + liquid mass) times the path's acceleration at the
  middle of each step, drives it (the liquid's reaction moves it by 1e-6 of its
  own force), so the MuJoCo tank follows the path to second order in the step.
  The step is a quarter of the analog's default.

The types (:class:`~sloshsim.plan.PlanarMove`) live in ``_result``, which calls
:func:`simulate_planar`; this module imports it only for type checking.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .._integrate import disc_wall, integrate
from .._typing import ArrayLike, FloatArray
from ..dynamics import energy, tangent
from ..system import check_model
from ..trajectory import Trajectory, _moment_of
from ._path import _path_of
from ._shoot import ModeArrays, _forward_planar
from ._wave import Model, modes_of

if TYPE_CHECKING:
    import mujoco

    from ._result import Engine, PlanarMove

__all__ = ["simulate_planar", "CARRIAGE_MASS", "STEP_FRACTION"]

#: Carriage mass over the liquid's in the MuJoCo run.
CARRIAGE_MASS = 1e6
#: The MuJoCo step as a fraction of sloshsim.analog's default (the drive is held over a step).
STEP_FRACTION = 0.25


def _rigid(model: Model) -> tuple[float, float]:
    """(m0, H0) of the liquid that does not slosh (none for a lone BauerModel)."""
    return (float(getattr(model, "rigid_mass", 0.0)), float(getattr(model, "rigid_height", 0.0)))


def _reference(
    model: Model, move: PlanarMove, duration: float, t_eval: FloatArray, rtol: float = 1e-10, atol: float = 1e-12
) -> Trajectory:
    """The move from rest by the reference driver; a SloshDivergence at the wall carries the run before it."""
    modes = modes_of(model)
    ma = ModeArrays(modes)
    f = _forward_planar(ma)
    a = ma.a
    ay, ax = _path_of(move.lateral).yddot, _path_of(move.cross).yddot
    N = len(modes)

    def rhs(t: float, s: FloatArray) -> list[float]:
        states = [tuple(s[4 * n : 4 * n + 4]) for n in range(N)]
        out = f(states, (-ay(t) / a, -ax(t) / a))
        return [v for row in out for v in row]

    def build(t: FloatArray, states: FloatArray) -> Trajectory:
        return _assemble(model, move, t, states.reshape(len(t), N, 4), "reference")

    return integrate(
        rhs,
        np.zeros(4 * N),
        duration,
        t_eval,
        rtol=rtol,
        atol=atol,
        method="DOP853",
        event=disc_wall(1.0, N),
        assemble=build,
        wall=check_model(model).wall_message,
        breaks=(*move.lateral.breakpoints, *move.cross.breakpoints),
    )


def _assemble(
    model: Model,
    move: PlanarMove,
    t: FloatArray,
    states: FloatArray,
    engine: str,
    *,
    force: FloatArray | None = None,
    moment: FloatArray | None = None,
    rise: FloatArray | None = None,
) -> Trajectory:
    """A Trajectory of a planar move from every mode's (η, ζ, η̇, ζ̇) (n, N, 4)."""
    modes = modes_of(model)
    ma = ModeArrays(modes)
    a = ma.a
    lateral, cross = _path_of(move.lateral), _path_of(move.cross)
    ydd = np.asarray(lateral.acceleration(t), dtype=float)
    xdd = np.asarray(cross.acceleration(t), dtype=float)
    acc = tangent(ma, states, -ydd[:, None] / a, -xdd[:, None] / a)[0][..., 2:]  # (n, N, 2)
    if rise is None:
        rise = np.stack([0.5 * m.C * a * np.sum(states[:, n, :2] ** 2, axis=1) for n, m in enumerate(modes)], 1)
    if force is None or moment is None:
        F = np.zeros((len(t), 3))
        Mo = np.zeros((len(t), 3))
        for n, m in enumerate(modes):
            q, dq = states[:, n, :2], states[:, n, 2:]
            zdd = m.C * a * (np.sum(q * acc[:, n], axis=1) + np.sum(dq * dq, axis=1))
            Fn = np.column_stack(
                [-m.mass * (ydd + a * acc[:, n, 0]), -m.mass * (xdd + a * acc[:, n, 1]), -m.mass * (zdd + m.gravity)]
            )
            rho = np.column_stack([a * q[:, 1], a * q[:, 0], m.height + rise[:, n]])
            F += Fn
            Mo += _moment_of(rho, Fn)
        m0, H0 = _rigid(model)
        if m0 > 0:
            F0 = np.column_stack([-m0 * ydd, -m0 * xdd, -m0 * modes[0].gravity * np.ones_like(t)])
            F += F0
            Mo += _moment_of(np.column_stack([0 * t, 0 * t, H0 + 0 * t]), F0)
        force = F if force is None else force
        moment = Mo if moment is None else moment
    E = sum((m.mass * a * a * energy(m, states[:, n]) for n, m in enumerate(modes)), np.zeros(len(t)))
    return Trajectory(
        t=t,
        eta=states[:, 0, 0],
        zeta=states[:, 0, 1],
        eta_dot=states[:, 0, 2],
        zeta_dot=states[:, 0, 3],
        vertical=rise[:, 0],
        force=force,
        energy=E,
        tank=np.asarray(lateral.displacement(t), dtype=float),
        model=model,
        excitation=None,
        engine=engine,
        meta={"cross": np.asarray(cross.displacement(t), float).tolist()},
        moment=moment,
        modes=states,
        mode_vertical=rise,
    )


_CARRIAGE = """<mujoco model="sloshsim_carriage">
  <option gravity="0 0 {g!r}"/>
  <worldbody>
    <body name="carriage">
      <joint name="carriage_x" type="slide" axis="1 0 0"/>
      <joint name="carriage_y" type="slide" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="{mass!r}" diaginertia="{inertia!r} {inertia!r} {inertia!r}"/>
    </body>
  </worldbody>
</mujoco>"""


def _mujoco(
    model: Model, move: PlanarMove, duration: float, t_eval: FloatArray, timestep: float | None = None
) -> Trajectory:
    from .. import analog

    modes = modes_of(model)
    liquid_mass = float(getattr(model, "mass", modes[0].mass))
    a = modes[0].radius
    mass = CARRIAGE_MASS * liquid_mass
    xml = _CARRIAGE.format(g=-modes[0].gravity, mass=mass, inertia=mass * a * a)
    tank = getattr(model, "tank", None)
    mount = analog.Mount(model, "tank_", target="carriage", tank=tank)
    dt = STEP_FRACTION * analog.default_timestep(model) if timestep is None else timestep
    sim = analog.build_many([mount], vehicle=xml, timestep=dt)
    m = sim.model
    dof = [int(m.joint(n).dofadr[0]) for n in ("carriage_x", "carriage_y")]
    total = float(np.sum(m.body_subtreemass[m.body("carriage").id]))
    ax, ay = _path_of(move.cross).yddot, _path_of(move.lateral).yddot

    def control(model_: mujoco.MjModel, data: mujoco.MjData) -> None:
        tm = data.time + 0.5 * model_.opt.timestep
        data.qfrc_applied[dof[0]] = total * ax(tm)
        data.qfrc_applied[dof[1]] = total * ay(tm)

    out = sim.run_all(duration, t_eval=t_eval, initial="rest", controller=control)
    tr = out["tank_"]
    states = np.asarray(tr.modes)
    return _assemble(
        model,
        move,
        tr.t,
        states,
        "mujoco",
        force=np.asarray(tr.force),
        moment=np.asarray(tr.moment),
        rise=np.asarray(tr.mode_vertical),
    )


def simulate_planar(
    model: Model,
    move: PlanarMove,
    duration: float,
    *,
    engine: Engine = "reference",
    t_eval: ArrayLike | None = None,
    **options: Any,
) -> Trajectory:
    """A PlanarMove from rest in ``engine``; the Trajectory's ``modes`` hold both components.

    ``tank`` is the lateral displacement; ``meta["cross"]`` the one across.
    """
    if t_eval is None:
        fastest = max(m.omega for m in modes_of(model))
        t_eval = np.linspace(0.0, duration, int(math.ceil(duration * fastest / (2 * math.pi) * 60)) + 1)
    # Not engines.simulate: neither engine's models take a second translation axis (a TankMotion
    # has the lateral one and pitch), and MuJoCo's run needs the carriage and its feedforward
    # controller, which analog.simulate cannot be given.  Both runs are written here instead.
    if engine == "reference":
        return _reference(model, move, duration, np.asarray(t_eval, float), **options)
    return _mujoco(model, move, duration, np.asarray(t_eval, float), **options)
