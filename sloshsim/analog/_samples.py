"""A run's raw MuJoCo samples turned into what it reports: one Trajectory and RunRecord per tank.

:meth:`MultiSimulation.run_all <sloshsim.analog.MultiSimulation.run_all>` and a
batch (:mod:`sloshsim.analog._batch`) record qpos, qvel, the sensors and the
constraint multipliers at the output samples; :func:`derive` reads one tank's
states, rises, forces and moments out of them through its
:class:`~sloshsim.analog._spec.TankIndex`, and :func:`trajectory_of` hands them to
the mount's model (rule 8 of :class:`~sloshsim.system.System`).
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._typing import FloatArray
from ..liquid import LiquidModel
from ..motion import PitchWarning, TankMotion
from ..rigid import RigidMotion
from ..system import System
from ..trajectory import Trajectory
from . import _rigid, _spec

__all__ = ["RunRecord", "derive", "trajectory_of"]


@dataclass(frozen=True)
class RunRecord:
    """What MuJoCo reports about one tank beyond the Trajectory, at the same times.

    Attributes
    ----------
    t : (n,) s.
    drive_force : (n,) force the drive applies to the tank's slide to make it
        follow y(t), N: the slide's constraint multiplier.  It moves the
        container (``tank_mass``) and the liquid: m_c ÿ minus the liquid's
        lateral force on the tank (world frame).  NaN for a tank on a vehicle.
    drive_torque : (n,) torque of the pitch drive, N m (NaN without one).
    constraint_residual : (n,) z − (C/2a)(x² + y²) of the first mode, m (MuJoCo's joints).
    multiplier : (n,) the first paraboloid's multiplier, N (the force along its
        gradient (−2κx, −2κy, 1)).
    residuals : (n, N) every mode's residual, m.
    """

    t: FloatArray
    drive_force: FloatArray
    drive_torque: FloatArray
    constraint_residual: FloatArray
    multiplier: FloatArray
    residuals: FloatArray


def derive(
    ix: _spec.TankIndex,
    liq: LiquidModel,
    qpos: FloatArray,
    qvel: FloatArray,
    sens: FloatArray,
    lam: FloatArray,
) -> dict[str, FloatArray]:
    """One tank's samples from raw MuJoCo arrays (a leading sample axis): states, rises, forces.

    ``qpos`` (n, nq), ``qvel`` (n, nv), ``sens`` (n, nsensordata), ``lam`` (n, k): what
    :meth:`MultiSimulation.run_all` (or a batch) recorded at the output samples.
    """
    a = liq.radius
    n = len(qpos)
    state = np.empty((n, liq.state_size))
    rise = np.empty((n, liq.n_modes))
    residuals = np.empty((n, liq.n_modes))
    for k, (mode, bm) in enumerate(zip(ix.modes, liq.modes)):
        qx, dx = mode.qposadr, mode.dofadr
        x, y, z = qpos[:, qx], qpos[:, qx + 1], qpos[:, qx + 2]
        state[:, 4 * k : 4 * k + 4] = np.column_stack([y / a, x / a, qvel[:, dx + 1] / a, qvel[:, dx] / a])
        rise[:, k] = z
        residuals[:, k] = z - bm.curvature * (x * x + y * y)
    fs = sens[:, ix.modes[0].force : ix.modes[0].force + 3]
    # The sensors give the force of the tank on the mass (the liquid); the Trajectory wants
    # the force on the tank, columns (paper y, paper z, up).
    slosh_force = np.column_stack([-fs[:, 1], -fs[:, 0], -fs[:, 2]])
    if ix.sphere is not None:
        # Ball-joint velocity: the relative angular velocity in the sphere's frame; its pitch
        # component in the tank frame, about −X, is −(R(q) ω)_X.
        qa, da = ix.sphere.qposadr, ix.sphere.dofadr
        w, x, y, z = (qpos[:, qa + j] for j in range(4))
        om = qvel[:, da : da + 3]
        row0 = np.column_stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)])
        state[:, -1] = -np.sum(row0 * om, axis=1)
    fa, ta = ix.liquid_force, ix.liquid_torque
    f = sens[:, fa : fa + 3]
    tq = sens[:, ta : ta + 3]
    force = np.column_stack([-f[:, 1], -f[:, 0], -f[:, 2]])
    # Liquid on tank = −(tank on liquid); pitch is about −X', yaw about +Y', roll about +Z'.
    moment = np.column_stack([tq[:, 0], -tq[:, 1], -tq[:, 2]])
    nan = np.full(n, np.nan)
    return {
        "state": state,
        "rise": rise,
        "residuals": residuals,
        "slosh_force": slosh_force,
        "force": force,
        "moment": moment,
        "multiplier": lam[:, ix.rows[0]].copy(),
        "drive": lam[:, ix.slide_row].copy() if ix.slide_row is not None else nan,
        "torque": lam[:, ix.pitch_row].copy() if ix.pitch_row is not None else nan.copy(),
    }


def trajectory_of(
    mount: _spec.Mount,
    ix: _spec.TankIndex,
    liq: LiquidModel,
    motion: TankMotion | RigidMotion,
    t: FloatArray,
    qpos: FloatArray,
    qvel: FloatArray,
    sens: FloatArray,
    lam: FloatArray,
    meta: dict[str, Any],
) -> tuple[Trajectory, RunRecord]:
    """(Trajectory, RunRecord) of one tank from raw samples (see :func:`derive`).

    Under a RigidMotion every reported quantity comes from MuJoCo (the states, the
    rises, the sensors' force and moment); the model's fields are asked of the
    motion's Y and pitch only for the ``tank`` and ``pitch`` columns, the energy's
    sphere term is its whole relative kinetic energy ½ ω_relᵀ J ω_rel, and the
    Trajectory's excitation is the RigidMotion.
    """
    b = derive(ix, liq, qpos, qvel, sens, lam)
    rigid = motion if isinstance(motion, RigidMotion) else None
    if rigid is not None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PitchWarning)
            motion = TankMotion(rigid.y, rigid.pitch, rigid.pivot)
    assert isinstance(motion, TankMotion)
    # What the sensors report, in the fields of the mount's own model (rule 8 of System).
    system: System
    run_motion: Any
    if mount.model.kind == "bauer":
        system, run_motion, states = mount.model, motion.lateral, b["state"][:, :4]
        reported = {"vertical": b["rise"][:, 0], "force": b["slosh_force"]}
    else:
        system, run_motion, states = liq, motion, b["state"]
        reported = {"force": b["force"], "moment": b["moment"], "mode_vertical": b["rise"]}
    got = system.fields(run_motion, np.asarray(t, dtype=float), states, **reported)
    if rigid is not None:
        run_motion = rigid
        known = {f.name for f in dataclasses.fields(Trajectory)}
        if "pose" in known:  # a Trajectory with the six components (the RigidMotion reference's)
            got["pose"] = rigid.sample(np.asarray(t, dtype=float))[:, [0, 3, 6, 9, 12, 15]]
        if mount.model.kind != "bauer" and ix.sphere is not None:
            qa, da = ix.sphere.qposadr, ix.sphere.dofadr
            in_tank, own = _rigid.sphere_relative(qpos[:, qa : qa + 4], qvel[:, da : da + 3])
            inertia = np.array([liq.sphere_inertia, liq.sphere_inertia, _spec.sphere_polar(liq)])
            rate = states[:, -1]
            kinetic = 0.5 * np.sum(inertia * own * own, axis=1)
            got["energy"] = np.asarray(got["energy"]) - 0.5 * liq.sphere_inertia * rate * rate + kinetic
            if "sphere_rates" in known:  # tank frame, in the moment's columns (pitch, yaw, roll)
                got["sphere_rates"] = np.column_stack([-in_tank[:, 0], in_tank[:, 1], in_tank[:, 2]])
    tr = Trajectory(**got, model=system, excitation=run_motion, engine="mujoco", meta=meta)
    record = RunRecord(
        t=np.array(t, dtype=float),
        drive_force=b["drive"],
        drive_torque=b["torque"],
        constraint_residual=b["residuals"][:, 0].copy(),
        multiplier=b["multiplier"],
        residuals=b["residuals"],
    )
    return tr, record
