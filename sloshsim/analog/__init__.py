"""Bauer's slosh analog as a MuJoCo model (docs/model.md §2–§4, §8; derivation in docs/analog.md).

The tank of ``mjcf/tank.xml`` carries the liquid's mechanical model: the
nonsloshing mass m0 with its inertia I0 (body ``rigid``, welded to the tank),
the sphere (ball joint with damping c_s), and one slosh mass per mode on three
slide joints (tank frame: X = paper z, Y = paper y, Z = the rise).  What MJCF
cannot say is added in MuJoCo's passive stage by a callback (served through
:mod:`sloshsim._passive`, written in :mod:`sloshsim.analog._handler`), at every
RK4 stage:

* each paraboloid z = (C/2a)(x² + y²) as an exact bilateral constraint: its
  Lagrange multiplier is solved from MuJoCo's own mass matrix (``mj_solveM``),
  bias forces (``mj_rne``, recomputed because ``qfrc_bias`` is stale in the
  passive stage) and all applied forces, with Baumgarte stabilization;
* the radial springs k r^(2p−1) toward the axis, plus the linear correction
  spring m(ω² − gC/a) of docs/model.md §3 where C ≠ aω²/g;
* damping −c̄ v_rel on all three components of each mass's velocity relative
  to its paraboloid (the joint velocities);
* in the prescribed mode, the tank's slide made to follow y(t) and its pitch
  hinge φ(t) by further exact constraints evaluated at the stage time
  ``d.time``; their multipliers are the force and torque that drive the tank.

The liquid's force and moment on the tank come from MuJoCo's own state: the
force and torque sensors ``liquid_force`` / ``liquid_torque`` at the pivot
(site ``pivot`` of body ``rigid``), which see the whole liquid subtree.

Public entry points: :func:`build` / :func:`simulate` (one tank, prescribed
motion; a BauerModel or a LiquidModel; returns a :class:`~sloshsim.Trajectory`
like ``sloshsim.reference``), and :func:`build_many` (several tanks in one
model, each prescribed or riding on a user's vehicle MJCF at a named body or
site).  :func:`simulate` is the ``"mujoco"`` engine of :mod:`sloshsim.engines`: it
hands each model kind to its builder (:data:`_SIMULATORS`: the slosh analog for
``bauer`` and ``liquid``, the ball-joint pendulum for ``pendulum``, and any kind a
user adds with :func:`register_engine`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias, TypedDict, Unpack, overload

import mujoco

from .. import _validate as v
from .._typing import ArrayLike
from ..excitation import Excitation
from ..model import BauerModel, LiquidModel
from ..motion import TankMotion
from ..rigid import RigidMotion
from ..system import System
from ..trajectory import Trajectory
from . import _native
from ._batch import simulate_batch
from ._samples import RunRecord
from ._sim import (
    BAUMGARTE,
    CALLBACKS,
    INTEGRATORS,
    MAX_PERIOD_FRACTION,
    STEPS_PER_PERIOD,
    Callback,
    Integrator,
    MultiSimulation,
    RunInitial,
    Simulation,
    default_timestep,
)
from ._spec import Mount

if TYPE_CHECKING:
    from .._typing import Tank

__all__ = [
    "STEPS_PER_PERIOD",
    "MAX_PERIOD_FRACTION",
    "BAUMGARTE",
    "INTEGRATORS",
    "CALLBACKS",
    "default_timestep",
    "Mount",
    "RunRecord",
    "Simulation",
    "MultiSimulation",
    "build",
    "build_many",
    "simulate",
    "simulate_batch",
    "load_plugin",
    "register_engine",
]

#: A comparison model's builder: ``builder(model, excitation, timestep=..., integrator=...)`` returns an
#: object with ``model``, ``data`` and ``run(duration, *, t_eval=None, initial=None)`` like :class:`Simulation`.
Builder: TypeAlias = Callable[..., Any]
#: A comparison model's one-call engine: ``simulator(model, excitation, duration, t_eval=..., initial=...,
#: timestep=...)`` returns a :class:`~sloshsim.Trajectory`.
Simulator: TypeAlias = Callable[..., Trajectory]

#: The builders of the model kinds a user added (:func:`register_engine`).
_BUILDERS: dict[str, Builder | None] = {}
#: Model kind → its one-call MuJoCo engine (``"module:function"`` until first use).
_SIMULATORS: dict[str, Simulator | str] = {
    "bauer": "sloshsim.analog:_simulate_slosh",
    "liquid": "sloshsim.analog:_simulate_slosh",
    "pendulum": "sloshsim.analog._pendulum:simulate",
}


def _simulator(model: object) -> Simulator:
    """The MuJoCo engine of ``model``'s kind; a ValueError naming the kinds that have one."""
    # A comparison model need not be a System: a ``kind`` with a registered builder is enough.
    kind = getattr(model, "kind", None)
    fn = _SIMULATORS.get(kind) if isinstance(kind, str) and kind else None
    if fn is None:
        kinds = ", ".join(sorted(_SIMULATORS))
        got = f"{type(model).__name__}" + (f" of kind {kind!r}" if kind else "")
        raise ValueError(f"model must be one with a MuJoCo engine, of kind {kinds} (got {got})")
    if isinstance(fn, str):
        module, name = fn.split(":")
        fn = getattr(importlib.import_module(module), name)
        assert callable(fn)
        _SIMULATORS[str(kind)] = fn
    return fn


def load_plugin() -> str:
    """Load the compiled passive physics into MuJoCo (once) and return the library's path.

    For running a tank file written by :meth:`MultiSimulation.to_xml` in another
    MuJoCo program of this process, e.g. ``analog.load_plugin();
    mujoco.viewer.launch_from_path("tank.xml")``; outside Python, give the path to
    ``mj_loadPluginLibrary``.  ValueError if it cannot be built or loaded here.
    """
    if not _native.available():
        raise ValueError(f"the compiled passive physics is not available here: {_native.reason()}")
    return str(_native.find(build_if_missing=False))


def register_engine(kind: str, *, builder: Builder | None = None, simulator: Simulator | None = None) -> None:
    """Let a comparison model (``model.kind == kind``) supply its own MuJoCo engine.

    :func:`build` hands a model of that kind to ``builder(model, excitation,
    timestep=..., integrator=...)``, which must return an object with
    ``model``, ``data`` and ``run(duration, *, t_eval=None, initial=None)``
    like :class:`Simulation`; :func:`simulate` uses ``simulator(model,
    excitation, duration, t_eval=..., initial=..., timestep=...)`` if given,
    else the builder.  The spherical pendulum
    (kind ``"pendulum"``) has its ball-joint engine built in.
    """
    if not isinstance(kind, str) or not kind or kind in ("bauer", "liquid"):
        raise ValueError(f"kind must be a non-empty string other than 'bauer' and 'liquid' (got {kind!r})")
    if builder is None and simulator is None:
        raise ValueError("builder or simulator must be given (got neither)")
    for name, fn in (("builder", builder), ("simulator", simulator)):
        if fn is not None and not callable(fn):
            raise ValueError(f"{name} must be callable (got {fn!r})")
    _BUILDERS[kind] = builder
    if simulator is None:
        assert builder is not None  # checked above: one of them is given
        build_with = builder

        def simulator(
            model: Any,
            excitation: Excitation | TankMotion | None,
            duration: float,
            *,
            t_eval: ArrayLike | None = None,
            initial: Any = None,
            timestep: float | None = None,
            integrator: str = "RK4",
        ) -> Trajectory:
            return build_with(model, excitation, timestep=timestep, integrator=integrator).run(
                duration, t_eval=t_eval, initial=initial
            )

    _SIMULATORS[kind] = simulator


@overload
def build(
    model: BauerModel | LiquidModel,
    excitation: Excitation | TankMotion | RigidMotion | None = None,
    *,
    timestep: float | None = None,
    integrator: Integrator = "RK4",
    tank: Tank | None = None,
    tank_mass: float | None = None,
    callback: Callback | None = None,
) -> Simulation: ...
@overload
def build(
    model: System,
    excitation: Excitation | TankMotion | RigidMotion | None = None,
    *,
    timestep: float | None = None,
    integrator: Integrator = "RK4",
    tank: Tank | None = None,
    tank_mass: float | None = None,
    callback: Callback | None = None,
) -> Any: ...
def build(
    model: BauerModel | LiquidModel | System,
    excitation: Excitation | TankMotion | RigidMotion | None = None,
    *,
    timestep: float | None = None,
    integrator: Integrator = "RK4",
    tank: Tank | None = None,
    tank_mass: float | None = None,
    callback: Callback | None = None,
) -> Any:
    """Compile the MuJoCo analog of one tank moving by ``excitation``.

    Parameters
    ----------
    model : BauerModel or LiquidModel
        One slosh mass or the total liquid system.  (A comparison model with a
        registered builder is handed to it; see :func:`register_engine`.)
    excitation : Excitation, TankMotion, RigidMotion or None
        Prescribed tank motion: lateral y(t) along MuJoCo Y and, for a
        TankMotion, pitch φ(t) about its pivot (None: standing still); a
        RigidMotion moves the pivot along X, Y, Z and turns the tank by its
        gimbal, each moving component on a joint of its own, driven exactly
        (docs/analog.md §9).
    timestep : float, optional
        Longest step, s; default :func:`default_timestep`, 2π / (400 ω_max).
        Over 1/20 of the shortest natural period: ValueError.
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}
        MuJoCo integrator; the accuracy figures hold for RK4.
    tank : tank, optional
        Draws the liquid depth; for a BauerModel it also puts the nonsloshing
        mass m0 at H0 on the tank.  Its radius must be the model's.
    tank_mass : float, optional
        The container's own mass, kg (it changes the drive force only).
    callback : {"auto", "compiled", "python"} or None
        Where the passive physics runs (:data:`CALLBACKS`): the compiled engine
        plugin, the Python callback, or the plugin where it can be (it loads and
        every prescribed motion is Harmonic, Chirp or Still).  Both solve the same
        equations (tested equal to 1e-12).  None: ``DEFAULT_CALLBACK`` ("auto",
        or the environment's ``SLOSHSIM_CALLBACK``).

    Returns
    -------
    Simulation
    """
    if not isinstance(model, (BauerModel, LiquidModel)):
        _simulator(model)  # the error naming the kinds that have an engine
        kind = getattr(model, "kind", "")
        builder = _BUILDERS.get(kind)
        if builder is None:
            raise ValueError(f"model of kind {kind!r} has a one-call MuJoCo engine only: use sloshsim.analog.simulate")
        return builder(model, excitation, timestep=timestep, integrator=integrator)
    return Simulation(
        model, excitation, timestep=timestep, integrator=integrator, tank=tank, tank_mass=tank_mass, callback=callback
    )


def build_many(
    mounts: Iterable[Mount],
    *,
    vehicle: str | Path | mujoco.MjSpec | None = None,
    timestep: float | None = None,
    integrator: Integrator = "RK4",
    callback: Callback | None = None,
) -> MultiSimulation:
    """Several tanks in one MuJoCo model, prescribed or riding on a vehicle.

    Parameters
    ----------
    mounts : sequence of Mount
        One per tank (BauerModel or LiquidModel); prefixes must be unique.
    vehicle : str, pathlib.Path or mujoco.MjSpec, optional
        The user's model (an MJCF file, an XML string, or a spec, which is
        copied); mounts with a ``target`` are attached to its body or site of
        that name, carrying the whole liquid (m0 with I0, the sphere, every
        mode), so a rotating vehicle feels the liquid's inertia.  Its options
        (gravity, …) are kept, except the timestep and integrator, which are
        set as in :func:`build`.
    timestep, integrator, callback
        As :func:`build`; the default timestep is the shortest over the tanks.

    Returns
    -------
    MultiSimulation
        ``run_all`` gives prefix → Trajectory.

    Notes
    -----
    The paraboloid multipliers account for passive, applied (``qfrc_applied``,
    ``xfrc_applied``) and actuator forces and for the vehicle's own dynamics
    through MuJoCo's mass matrix.  Forces of MuJoCo's constraint solver
    (contacts, equalities, limits of the vehicle) are computed after the
    passive stage, so the multiplier cannot see them: while they act, the
    constraint is held by the Baumgarte terms alone.
    """
    return MultiSimulation(mounts, vehicle=vehicle, timestep=timestep, integrator=integrator, callback=callback)


def _simulate_slosh(
    model: BauerModel | LiquidModel,
    excitation: Excitation | TankMotion | RigidMotion | None = None,
    duration: float | None = None,
    *,
    t_eval: ArrayLike | None = None,
    initial: RunInitial = None,
    timestep: float | None = None,
    integrator: Integrator = "RK4",
    tank: Tank | None = None,
    callback: Callback | None = None,
) -> Trajectory:
    if duration is None:
        raise ValueError("duration must be given, a finite number > 0 (s)")
    duration = v.positive("duration", duration)
    sim = Simulation(model, excitation, timestep=timestep, integrator=integrator, tank=tank, callback=callback)
    return sim.run(duration, t_eval=t_eval, initial=initial)


class AnalogOptions(TypedDict, total=False):
    """The keywords :func:`simulate` passes on to the built-in MuJoCo engines (:func:`build`
    and :meth:`Simulation.run`; ``steps_per_period`` is the pendulum's)."""

    t_eval: ArrayLike | None
    initial: RunInitial
    timestep: float | None
    integrator: Integrator
    tank: Tank | None
    callback: Callback | None
    steps_per_period: int


def simulate(
    model: System,
    excitation: Excitation | TankMotion | RigidMotion | None = None,
    duration: float | None = None,
    **options: Unpack[AnalogOptions],
) -> Trajectory:
    """One-call form: ``build(model, excitation, ...).run(duration, ...)`` for any model with a MuJoCo engine.

    ``options``: t_eval, initial, timestep, integrator, tank, callback (as
    :func:`build` and :meth:`Simulation.run`).

    Returns
    -------
    Trajectory
        engine ``"mujoco"``; comparable sample by sample with
        :func:`sloshsim.reference.simulate` for the same ``t_eval``.
    """
    if duration is None:
        raise ValueError("duration must be given, a finite number > 0 (s)")
    return _simulator(model)(model, excitation, v.positive("duration", duration), **options)
