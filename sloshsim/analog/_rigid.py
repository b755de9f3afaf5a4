"""The prescribed tank's joints and drives under any rigid motion (docs/analog.md §9).

A tank whose motion is a :class:`~sloshsim.TankMotion` (or a
:class:`~sloshsim.RigidMotion` that moves only along Y and in pitch, which is
one) keeps the file's joints: the slide ``tank_slide`` along Y and, where it
pitches, the hinge ``tank_pitch`` about −X.  A RigidMotion that moves more gets
one joint per moving component, declared in this order on the body ``tank``:

* the slides ``tank_slide_x``, ``tank_slide`` (Y), ``tank_slide_z`` along the
  world's X, Y, Z (declared before any hinge, so that their axes are the
  world's);
* the hinges of the gimbal R = R_Z(roll) R_X(−pitch) R_Y(yaw), outermost first:
  ``tank_roll`` about +Z, ``tank_pitch`` about −X, ``tank_yaw`` about +Y, all
  through the pivot.

MuJoCo composes the joints of one body in their order, each about its axis in
the frame the earlier ones have turned, about its own anchor, so the tank's
orientation is R and, every hinge anchored at the pivot, the pivot sits at its
rest position plus (x, y, z) (tests/test_rigid_analog.py holds both to
round-off).  Each joint's coordinate is its component's excitation, followed
exactly by a drive row of the passive physics (one :class:`DriveConfig` each,
in the Python callback and the compiled plugin alike).
"""

from __future__ import annotations

from typing import Any, TypeAlias

import mujoco
import numpy as np

from .._typing import FloatArray
from ..excitation import Excitation
from ..motion import TankMotion
from ..rigid import RigidMotion

__all__ = ["RIGID_JOINTS", "Motion", "normalized", "drive_joints", "add_joints", "sphere_relative"]

#: What a prescribed tank may follow: a TankMotion, or a RigidMotion that is not one.
Motion: TypeAlias = TankMotion | RigidMotion

#: (component of :data:`sloshsim.rigid.AXES`, joint name, joint type, axis), in declaration order.
RIGID_JOINTS: tuple[tuple[str, str, mujoco.mjtJoint, tuple[float, float, float]], ...] = (
    ("x", "tank_slide_x", mujoco.mjtJoint.mjJNT_SLIDE, (1.0, 0.0, 0.0)),
    ("y", "tank_slide", mujoco.mjtJoint.mjJNT_SLIDE, (0.0, 1.0, 0.0)),
    ("z", "tank_slide_z", mujoco.mjtJoint.mjJNT_SLIDE, (0.0, 0.0, 1.0)),
    ("roll", "tank_roll", mujoco.mjtJoint.mjJNT_HINGE, (0.0, 0.0, 1.0)),
    ("pitch", "tank_pitch", mujoco.mjtJoint.mjJNT_HINGE, (-1.0, 0.0, 0.0)),
    ("yaw", "tank_yaw", mujoco.mjtJoint.mjJNT_HINGE, (0.0, 1.0, 0.0)),
)


def normalized(motion: Any) -> Motion:
    """``motion`` as the analog runs it: a RigidMotion of y and pitch only becomes its TankMotion."""
    from ..motion import as_motion

    if isinstance(motion, RigidMotion):
        tm = motion.as_tank_motion()
        return motion if tm is None else tm
    return as_motion(motion)


def drive_joints(motion: Motion, pitch: bool) -> tuple[tuple[str, Excitation], ...]:
    """(joint name, the excitation its drive follows) of a prescribed tank, in row order.

    A TankMotion: the slide, and the pitch hinge if ``pitch``; a RigidMotion: a
    joint per moving component (:data:`RIGID_JOINTS`).
    """
    if isinstance(motion, RigidMotion):
        moving = motion.moving
        return tuple((name, motion.component(c)) for c, name, _t, _a in RIGID_JOINTS if c in moving)
    out: tuple[tuple[str, Excitation], ...] = (("tank_slide", motion.lateral),)
    if pitch:
        out += (("tank_pitch", motion.pitch),)
    return out


def add_joints(spec: mujoco.MjSpec, motion: RigidMotion, anchor: float) -> None:
    """Replace the file's tank joints by those of ``motion``'s moving components (hinges at height ``anchor``)."""
    spec.delete(spec.joint("tank_slide"))
    spec.delete(spec.joint("tank_pitch"))
    body = spec.body("tank")
    moving = motion.moving
    for c, name, kind, axis in RIGID_JOINTS:
        if c in moving:
            pos = [0.0, 0.0, anchor] if kind == mujoco.mjtJoint.mjJNT_HINGE else [0.0, 0.0, 0.0]
            body.add_joint(name=name, type=kind, axis=list(axis), pos=pos)


def sphere_relative(qpos: FloatArray, qvel: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The sphere's angular velocity relative to the tank from its ball joint's qpos (n, 4) and
    qvel (n, 3), as (n, 3) twice: in the tank frame and in the sphere's own (its principal axes,
    where MuJoCo's ball joint gives it)."""
    w, x, y, z = (qpos[:, j] for j in range(4))
    rot = np.stack(
        [
            np.column_stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)]),
            np.column_stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)]),
            np.column_stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]),
        ],
        axis=1,
    )
    own = np.asarray(qvel, dtype=float)
    return np.einsum("nij,nj->ni", rot, own), own
