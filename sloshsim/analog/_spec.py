"""Building the MuJoCo model of one or more tanks: ``mjcf/tank.xml`` set from the parameters.

One tank is the file's subtree ``tank``: the container (slide and pitch joints
in prescribed mode), the welded body ``rigid`` at the quiescent liquid's c.g.
(m0 with I0, the sites ``pivot``, ``vertex``, ``spring_anchor``), the ``sphere``
on its ball joint, and one slosh body per mode (``slosh`` for the first mode,
``slosh2``, ``slosh3``, … for the others, each on three slide joints
``<body>_x``, ``_y``, ``_z``).  Element names get the mount's prefix in a
combined model.  Everything is looked up by name.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from .. import _validate as v
from .._total_rigid import sphere_axial_inertia
from .._typing import FloatArray
from ..assets import load_spec
from ..excitation import Excitation
from ..liquid import LiquidModel
from ..model import BauerModel, check_tank
from ..motion import TankMotion
from ..rigid import RigidMotion
from ..tank import bessel_roots
from . import _rigid

if TYPE_CHECKING:
    from .._typing import Tank

__all__ = [
    "Mount",
    "TOKEN",
    "mode_name",
    "liquid_of",
    "tank_spec",
    "vehicle_spec",
    "copy_options",
    "names",
    "find_target",
    "JointIndex",
    "ModeIndex",
    "TankIndex",
    "index",
    "container_mass",
    "sphere_polar",
]

#: Token mass and inertia of bodies that MuJoCo needs to have some (the
#: container when no tank_mass is given, the sphere, the slosh masses' own
#: rotational inertia), relative to the liquid's mass (and m a²): their forces
#: are 1e-9 of the liquid's, far below every tolerance.
TOKEN = 1e-9


def mode_name(n: int) -> str:
    """Body name of mode n (1-based): ``slosh``, ``slosh2``, …"""
    return "slosh" if n == 1 else f"slosh{n}"


@dataclass(frozen=True)
class Mount:
    """One tank to place in a model (see :func:`sloshsim.analog.build_many`).

    Parameters
    ----------
    model : BauerModel or LiquidModel
        One slosh mass, or the total liquid system.  For a BauerModel the
        trajectory's ``force`` is that slosh mass's (as the reference's); for
        a LiquidModel it is the whole liquid's.
    prefix : str
        Prefix of every element name of this tank; unique in the model.
    excitation : Excitation, TankMotion, RigidMotion or None
        Prescribed motion of this tank (its own slide, and pitch hinge if the
        motion pitches, on the world; a RigidMotion that moves more: a joint
        per moving component, :mod:`sloshsim.analog._rigid`).  Must be None
        when ``target`` is given.
    target : str or None
        Name of a body or site of the vehicle the tank rides on (free mode:
        the tank is welded to it).  None: prescribed mode.
    pos : (3,) floats
        Offset of the tank's bottom centre from the target's (or the world's)
        origin, m, in that frame (MuJoCo axes).
    tank : tank or None
        The tank the parameters came from (CylindricalTank, AxisymmetricTank):
        sets the drawn liquid depth and, for a BauerModel, the nonsloshing mass
        m0 at H0 carried by the tank.  Its radius must be the model's.
    tank_mass : float or None
        The container's own mass, kg (> 0): the body ``tank``, besides the
        liquid.  Default: the liquid's mass for a prescribed tank (see
        :func:`container_mass`), a token 1e-9 of it on a vehicle.
    pivot : float or None
        Height above the quiescent c.g. of the point about which the liquid's
        moment is reported (and, prescribed, the tank pitches), m.  Default:
        the motion's ``pivot`` (0 for a plain excitation or a free tank).
    """

    model: BauerModel | LiquidModel
    prefix: str
    excitation: Excitation | TankMotion | RigidMotion | None = None
    target: str | None = None
    pos: Sequence[float] | FloatArray = (0.0, 0.0, 0.0)
    tank: Tank | None = None
    tank_mass: float | None = None
    pivot: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.model, (BauerModel, LiquidModel)):
            raise ValueError(f"model must be a BauerModel or a LiquidModel (got {type(self.model).__name__})")
        if not isinstance(self.prefix, str):
            raise ValueError(f"prefix must be a string (got {self.prefix!r})")
        if self.excitation is not None:
            _rigid.normalized(self.excitation)
        if self.target is not None:
            if not isinstance(self.target, str) or not self.target:
                raise ValueError(f"target must be a body or site name (got {self.target!r})")
            if self.excitation is not None:
                raise ValueError(
                    f"excitation must be None for a tank riding on target {self.target!r} (its motion is the vehicle's)"
                )
        pos = np.asarray(self.pos, dtype=float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"pos must be 3 finite numbers, m (got {self.pos!r})")
        object.__setattr__(self, "pos", tuple(float(p) for p in pos))
        if self.tank is not None:
            check_tank(self.tank)
            radius = self.model.radius
            if not math.isclose(self.tank.radius, radius, rel_tol=1e-12):
                raise ValueError(
                    f"tank must have the model's radius {radius:g} m (got a tank of radius "
                    f"{self.tank.radius:g} m): make the model from this tank"
                )
        if self.tank_mass is not None:
            object.__setattr__(self, "tank_mass", v.positive("tank_mass", self.tank_mass))
        if self.pivot is not None:
            object.__setattr__(self, "pivot", v.finite("pivot", self.pivot))

    @property
    def free(self) -> bool:
        return self.target is not None

    @property
    def motion(self) -> _rigid.Motion:
        """The prescribed motion (still for a free tank): a TankMotion, or a RigidMotion that is not one."""
        return _rigid.normalized(self.excitation)

    @property
    def moment_point(self) -> float:
        """Height of the pivot above the quiescent c.g., m."""
        if self.pivot is not None:
            return self.pivot
        return self.motion.pivot


def liquid_of(mount: Mount) -> LiquidModel:
    """The total system the mount's model stands for (a BauerModel: one mode, m0 from the tank)."""
    model = mount.model
    tank = mount.tank
    if not isinstance(model, BauerModel) or tank is None:
        return model.as_liquid()
    return LiquidModel.from_bauer(
        model, rigid_mass=tank.nonsloshing_mass(1), rigid_height=tank.nonsloshing_height(1), tank=tank
    )


def _geometry(liquid: LiquidModel, tank: Tank | None) -> tuple[float, float]:
    """(drawn depth h, height of the quiescent c.g. above the bottom), m."""
    tank = tank if tank is not None else liquid.tank
    if tank is not None:
        return float(tank.fill_height), float(tank.cg_height)
    # Depth that gives ω_1 in a cylinder of radius a (deep tank if none does).
    m1 = liquid.first
    a = m1.radius
    eps = float(bessel_roots(1)[0])
    x = m1.omega**2 * a / (m1.gravity * eps)
    h = a * math.atanh(x) / eps if x < 0.999 else 2.0 * a
    return h, h / 2.0


def container_mass(mount: Mount, liquid: LiquidModel) -> float:
    """The mass of the body ``tank`` (the container), kg.

    ``mount.tank_mass`` if given.  Otherwise, for a prescribed tank, the
    liquid's mass m0 + Σ m_n: the drives then move a body of the liquid's size,
    which keeps MuJoCo's mass matrix well conditioned (a container far lighter
    than the slosh masses makes it nearly singular and costs digits in every
    multiplier); it changes only the drive force and torque.  On a vehicle a
    token 1e-9 of the liquid's mass: the vehicle's own model carries the container.
    """
    if mount.tank_mass is not None:
        return mount.tank_mass
    return TOKEN * liquid.mass if mount.free else liquid.mass


def _inertial(body: mujoco.MjsBody, mass: float, pos: Sequence[float], diag: Sequence[float]) -> None:
    body.explicitinertial = True
    body.mass = float(mass)
    body.ipos = [float(x) for x in pos]
    body.inertia = [float(x) for x in diag]


def _add_mode(rigid: mujoco.MjsBody, template: mujoco.MjSpec, n: int, model: BauerModel, scale: float) -> None:
    """Body, joints, drawing and sensor site of mode ``n`` >= 2, as the template's first mode."""
    name = mode_name(n)
    body = rigid.add_body(name=name, pos=[0.0, 0.0, model.height])
    for axis, suffix in (([1, 0, 0], "x"), ([0, 1, 0], "y"), ([0, 0, 1], "z")):
        body.add_joint(name=f"{name}_{suffix}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    ball = template.geom("slosh_mass")
    body.add_geom(
        name=f"{name}_mass",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[scale, 0.0, 0.0],
        mass=0.0,
        contype=0,
        conaffinity=0,
        rgba=list(ball.rgba),
    )
    body.add_site(name=f"{name}_site", size=[0.002, 0.0, 0.0])
    rigid.add_site(name=f"vertex{n}", pos=[0.0, 0.0, model.height], size=list(template.site("vertex").size))
    rigid.add_site(
        name=f"spring_anchor{n}", pos=[0.0, 0.0, model.height], size=list(template.site("spring_anchor").size)
    )


def sphere_polar(liquid: LiquidModel) -> float:
    """The sphere body's inertia about the tank's axis, kg m²: the reference engine's
    (:func:`sloshsim._total_rigid.sphere_axial_inertia`).

    The liquid's polar inertia (inviscid liquid does not follow a turn about the axis;
    the sphere's damper would spin it up), but at most 2 I_s: one MuJoCo body's
    inertia must satisfy A + B >= C, and in shallow tanks and spheres the polar
    inertia exceeds twice I_s; and at least c_s / ω_max, so that the damper's axial
    rate stays within the timestep's.
    """
    return sphere_axial_inertia(liquid)


def tank_spec(mount: Mount, liquid: LiquidModel, *, pitch: bool) -> mujoco.MjSpec:
    """The tank MJCF set to ``mount``'s dimensions, masses and inertias.

    ``pitch``: keep the pitch hinge (prescribed tanks whose motion pitches).
    """
    rigid_inertia = liquid.rigid_inertia
    motion = mount.motion
    rigid_motion = motion if isinstance(motion, RigidMotion) and not mount.free else None
    if rigid_inertia < 0.0:
        if pitch or mount.free or (rigid_motion is not None and rigid_motion.rotates):
            raise ValueError(
                f"rigid_inertia must be >= 0 for a MuJoCo body that turns (got {rigid_inertia:.6g} kg m², "
                f"which linear theory gives a sphere and some other tanks with several modes); a tank that "
                f"pitches or rides a vehicle needs fewer modes here, or the reference engine"
            )
        # A prescribed tank that only translates never turns its rigid part, so I0 enters
        # neither the motion nor the force and moment: 0 stands in for it exactly.
        rigid_inertia = 0.0
    spec = load_spec()
    a = liquid.radius
    m = liquid.mass
    h, z_cg = _geometry(liquid, mount.tank)
    zp = mount.moment_point
    token = TOKEN * m
    liquid_geom = spec.geom("liquid")
    liquid_geom.size = [a, h / 2.0, 0.0]
    liquid_geom.pos = [0.0, 0.0, h / 2.0]
    tank_body = spec.body("tank")
    tank_body.pos = list(mount.pos)
    container = container_mass(mount, liquid)
    # A uniform shell of the liquid's extent: inertia of its size about the c.g.
    transverse = container * (a * a / 4.0 + h * h / 12.0)
    _inertial(tank_body, container, [0.0, 0.0, z_cg], [transverse, transverse, container * a * a / 2.0])
    rigid = spec.body("rigid")
    rigid.pos = [0.0, 0.0, z_cg]
    # MuJoCo's inertia of the welded body: I0 about the transverse axes, none about the axis
    # (inviscid liquid does not follow a roll; the sphere carries the polar inertia).
    _inertial(
        rigid,
        max(liquid.rigid_mass, token),
        [0.0, 0.0, liquid.rigid_height],
        [rigid_inertia, rigid_inertia, 0.0],
    )
    geom = spec.geom("rigid_mass")
    geom.pos = [0.0, 0.0, liquid.rigid_height]
    geom.size = [0.08 * a, 0.0, 0.0]
    spec.site("pivot").pos = [0.0, 0.0, zp]
    spec.site("pivot").size = [0.02 * a, 0.0, 0.0]
    first = liquid.first
    for name in ("vertex", "spring_anchor"):
        spec.site(name).pos = [0.0, 0.0, first.height]
    spec.site("vertex").size = [0.03 * a, 0.0, 0.0]
    spec.site("spring_anchor").size = [0.02 * a, 0.0, 0.0]
    slosh = spec.body("slosh")
    slosh.pos = [0.0, 0.0, first.height]
    _inertial(slosh, first.mass, [0, 0, 0], [TOKEN * first.mass * a * a] * 3)
    spec.geom("slosh_mass").size = [0.06 * a, 0.0, 0.0]
    # The file's lower limit on the rise only props the mass up when the file is viewed
    # alone; with the exact constraint it must not exist (it would add solver forces).
    spec.joint("slosh_z").limited = mujoco.mjtLimited.mjLIMITED_FALSE
    for n, mode in enumerate(liquid.modes[1:], start=2):
        _add_mode(rigid, spec, n, mode, 0.06 * a * (mode.mass / first.mass) ** (1 / 3))
        _inertial(spec.body(mode_name(n)), mode.mass, [0, 0, 0], [TOKEN * mode.mass * a * a] * 3)
        spec.add_sensor(
            name=f"{mode_name(n)}_force",
            type=mujoco.mjtSensor.mjSENS_FORCE,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"{mode_name(n)}_site",
        )
    if liquid.sphere_inertia > 0.0:
        sphere = spec.body("sphere")
        _inertial(
            sphere,
            token,
            [0, 0, 0],
            [liquid.sphere_inertia, liquid.sphere_inertia, sphere_polar(liquid)],
        )
        spec.joint("sphere").damping = [liquid.sphere_damping, 0.0, 0.0]  # linear (MuJoCo 4: a, b, c)
        spec.geom("sphere").size = [0.1 * a, 0.0, 0.0]
    else:
        spec.delete(spec.body("sphere"))
    if mount.free:
        spec.delete(spec.joint("tank_slide"))
        spec.delete(spec.joint("tank_pitch"))
    elif rigid_motion is not None:
        _rigid.add_joints(spec, rigid_motion, z_cg + zp)
    else:
        if pitch:
            spec.joint("tank_pitch").pos = [0.0, 0.0, z_cg + zp]
        else:
            spec.delete(spec.joint("tank_pitch"))
    return spec


def copy_options(src: mujoco.MjSpec, dst: mujoco.MjSpec) -> None:
    """The parent's <option> onto a child spec (attaching one that differs makes MuJoCo warn)."""
    for name in (
        "timestep",
        "integrator",
        "gravity",
        "wind",
        "magnetic",
        "density",
        "viscosity",
        "impratio",
        "tolerance",
        "ls_tolerance",
        "noslip_tolerance",
        "ccd_tolerance",
        "iterations",
        "ls_iterations",
        "noslip_iterations",
        "ccd_iterations",
        "cone",
        "jacobian",
        "solver",
        "disableflags",
        "enableflags",
        "disableactuator",
        "o_margin",
        "o_solref",
        "o_solimp",
        "o_friction",
        "sdf_iterations",
        "sdf_initpoints",
        "sleep_tolerance",
    ):
        with contextlib.suppress(AttributeError, TypeError):
            setattr(dst.option, name, getattr(src.option, name))


def vehicle_spec(vehicle: str | Path | mujoco.MjSpec | None) -> mujoco.MjSpec:
    """A spec of the user's vehicle: an MJCF file, an XML string or an MjSpec (copied)."""
    if vehicle is None:
        return mujoco.MjSpec()
    if isinstance(vehicle, mujoco.MjSpec):
        return vehicle.copy()
    if isinstance(vehicle, Path) or (isinstance(vehicle, str) and not vehicle.lstrip().startswith("<")):
        path = Path(vehicle)
        if not path.is_file():
            raise ValueError(f"vehicle must be an MJCF file, an XML string or a mujoco.MjSpec (no file {str(path)!r})")
        return mujoco.MjSpec.from_file(str(path))
    if isinstance(vehicle, str):
        return mujoco.MjSpec.from_string(vehicle)
    raise ValueError(f"vehicle must be an MJCF file, an XML string or a mujoco.MjSpec (got {type(vehicle).__name__})")


def names(spec: mujoco.MjSpec) -> set[str]:
    """Names of every body, joint, geom, site, sensor and actuator of ``spec``."""
    elements = (
        list(spec.bodies)
        + list(spec.joints)
        + list(spec.geoms)
        + list(spec.sites)
        + list(spec.sensors)
        + list(spec.actuators)
    )
    return {el.name for el in elements if el.name}


def find_target(spec: mujoco.MjSpec, name: str) -> mujoco.MjsFrame | mujoco.MjsSite:
    """A frame of the vehicle's body ``name``, or its site ``name``, to attach a tank to."""
    body = spec.body(name)
    if body is not None:
        return body.add_frame()
    site = spec.site(name)
    if site is not None:
        return site
    bodies = [b.name for b in spec.bodies if b.name and b.name != "world"]
    sites = [st.name for st in spec.sites if st.name]
    raise ValueError(f"target must name a body or site of the vehicle (got {name!r}; bodies {bodies}, sites {sites})")


@dataclass(frozen=True)
class JointIndex:
    """Where a joint's coordinates sit: ``qpos[qposadr:]`` and ``qvel[dofadr:]``."""

    qposadr: int
    dofadr: int

    @classmethod
    def named(cls, mjm: mujoco.MjModel, name: str) -> JointIndex:
        """The joint ``name`` of ``mjm``."""
        j = mjm.joint(name)
        return cls(int(j.qposadr[0]), int(j.dofadr[0]))


@dataclass(frozen=True)
class ModeIndex:
    """One slosh mass in the compiled model.

    ``qposadr``/``dofadr``: of its x joint (the y and z joints follow);
    ``force``: the sensordata address of its force sensor (3 numbers).
    """

    qposadr: int
    dofadr: int
    force: int


@dataclass(frozen=True)
class TankIndex:
    """Addresses of one tank's elements in the compiled model, looked up by name.

    ``modes``: one :class:`ModeIndex` per mode; ``slide``/``pitch``: the drive
    joints or None; ``sphere``: the ball joint or None; ``liquid_force``/
    ``liquid_torque``: sensordata addresses of the liquid's force and torque at
    the pivot; ``body_tank``/``body_rigid``: body ids; ``rows``: the paraboloid
    constraint row of each mode; ``slide_row``/``pitch_row``: drive rows or None;
    ``drives``: (joint name, joint, drive row) of every driven joint, in row order.
    """

    prefix: str
    modes: tuple[ModeIndex, ...]
    slide: JointIndex | None
    pitch: JointIndex | None
    sphere: JointIndex | None
    liquid_force: int
    liquid_torque: int
    body_tank: int
    body_rigid: int
    rows: tuple[int, ...]
    slide_row: int | None
    pitch_row: int | None
    drives: tuple[tuple[str, JointIndex, int], ...] = ()


def index(
    mjm: mujoco.MjModel,
    mount: Mount,
    liquid: LiquidModel,
    rows: Sequence[int],
    slide_row: int | None,
    pitch_row: int | None,
    drive_rows: Sequence[tuple[str, int]] = (),
) -> TankIndex:
    """Where the tank of ``mount`` sits in ``mjm`` (``drive_rows``: (joint name, row) of each driven joint)."""
    p = mount.prefix

    def joint(name: str) -> JointIndex:
        return JointIndex.named(mjm, p + name)

    def sensor(name: str) -> int:
        return int(mjm.sensor(p + name).adr[0])

    modes = []
    for n in range(1, liquid.n_modes + 1):
        name = mode_name(n)
        x, y, z = (joint(f"{name}_{axis}") for axis in "xyz")
        # The three slide joints of a mode are consecutive (declared so, x, y, z).
        consecutive = (y.qposadr, z.qposadr, y.dofadr, z.dofadr) == (
            x.qposadr + 1,
            x.qposadr + 2,
            x.dofadr + 1,
            x.dofadr + 2,
        )
        if not consecutive:
            raise ValueError(f"the joints {name}_x, _y, _z must be consecutive")
        modes.append(ModeIndex(x.qposadr, x.dofadr, sensor(f"{name}_force")))
    return TankIndex(
        prefix=p,
        modes=tuple(modes),
        slide=joint("tank_slide") if slide_row is not None else None,
        pitch=joint("tank_pitch") if pitch_row is not None else None,
        sphere=joint("sphere") if liquid.sphere_inertia > 0.0 else None,
        liquid_force=sensor("liquid_force"),
        liquid_torque=sensor("liquid_torque"),
        body_tank=int(mjm.body(p + "tank").id),
        body_rigid=int(mjm.body(p + "rigid").id),
        rows=tuple(rows),
        slide_row=slide_row,
        pitch_row=pitch_row,
        drives=tuple((name, joint(name), r) for name, r in drive_rows),
    )


def excitation_name(ex: object) -> str:
    return type(ex).__name__ if isinstance(ex, (Excitation, TankMotion, RigidMotion)) else repr(ex)
