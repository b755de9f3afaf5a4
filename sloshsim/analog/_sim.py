"""Compiled MuJoCo models of slosh tanks, stepped with the passive callback, sampled into Trajectories."""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable, Iterable, Sequence
from contextlib import AbstractContextManager
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, cast, get_args

import mujoco
import numpy as np

from .. import _passive
from .. import _validate as v
from .._integrate import Initial, check_t_eval, default_t_eval
from .._motionfn import scalar_motion
from .._passive import PassiveCallback
from .._typing import ArrayLike, FloatArray
from ..errors import SloshDivergence
from ..excitation import Excitation
from ..liquid import LiquidModel
from ..model import BauerModel
from ..motion import TankMotion
from ..rigid import RigidMotion
from ..system import check_model
from ..trajectory import Trajectory
from . import _native, _rigid, _spec
from ._config import DriveConfig, MassConfig, MotionConfig, PassiveConfig, UserdataView
from ._handler import Handler, block_pattern, single_tank_handler
from ._samples import RunRecord, trajectory_of

if TYPE_CHECKING:
    from .._typing import Tank

__all__ = [
    "STEPS_PER_PERIOD",
    "MAX_PERIOD_FRACTION",
    "BAUMGARTE",
    "INTEGRATORS",
    "CALLBACKS",
    "default_timestep",
    "MultiSimulation",
    "Simulation",
    "fastest_frequency",
]

#: Default-timestep rule: RK4 steps per period of the fastest motion in the run
#: (see :func:`default_timestep`).  400 keeps the RK4 phase error over 40
#: forcing periods near 1e-8 of the amplitude (docs/analog.md).
STEPS_PER_PERIOD = 400
#: A timestep longer than this fraction of the natural period is refused.
MAX_PERIOD_FRACTION = 1.0 / 20.0
#: Baumgarte rate over the fastest frequency of the run, β/ω_max: the paraboloid's
#: drift decays as (1 + βt) e^(−βt).  Gentle on purpose: RK4's intermediate stages
#: leave the manifold slightly, and a stiff β amplifies that (docs/analog.md).
#: At the default step β·Δt ≈ 0.01, where the residual is smallest.
BAUMGARTE = 0.6
#: What ``callback=None`` means (the argument's default): "auto", or the
#: environment's SLOSHSIM_CALLBACK (e.g. to run a program on the Python callback).
DEFAULT_CALLBACK = os.environ.get("SLOSHSIM_CALLBACK", "auto")

#: A MuJoCo integrator of :data:`INTEGRATORS`.
Integrator: TypeAlias = Literal["RK4", "Euler", "implicit", "implicitfast"]
#: Integrators accepted by :func:`build` (the callback's forces are explicit in all).
INTEGRATORS: tuple[Integrator, ...] = get_args(Integrator)
#: A choice of :data:`CALLBACKS`.
Callback: TypeAlias = Literal["auto", "compiled", "python"]
#: Where the passive physics runs: "compiled" (the engine plugin of
#: sloshsim/analog/sloshsim_passive.c), "python" (the readable callback of
#: sloshsim.analog._handler), or "auto" (compiled where it can be: the plugin
#: loads and every prescribed motion is Harmonic, Chirp, Still or a Prescribed of
#: piecewise polynomials, as planned moves and measured paths are).
CALLBACKS: tuple[Callback, ...] = get_args(Callback)
#: The start of a run: as :func:`sloshsim.total.initial_state` for every tank, or per tank prefix.
RunInitial: TypeAlias = Initial | dict[str, Initial]
#: ``f(model, data)``: a user's hook into a run (controller, prepare).
ModelDataFn: TypeAlias = Callable[[mujoco.MjModel, mujoco.MjData], object]


_INTEGRATOR_ENUM = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}


def _as_liquid(model: BauerModel | LiquidModel) -> LiquidModel:
    return check_model(model).as_liquid()


def fastest_frequency(
    model: BauerModel | LiquidModel, excitation: Excitation | TankMotion | RigidMotion | None = None
) -> float:
    """ω_max of the timestep rule, rad/s (see :func:`default_timestep`)."""
    liquid = _as_liquid(model)
    # The hardening spring raises the frequency of large motions: at r = a the rotary
    # backbone gives ν² = 1 + α (docs/model.md §5), so that is the bound used per mode.
    w = max(m.omega * math.sqrt(1.0 + m.alpha) for m in liquid.modes)
    if liquid.sphere_inertia > 0.0:
        # The sphere's relative rotation decays at c_s/I_s (and c_s/J about the axis).
        w = max(w, liquid.sphere_damping / liquid.sphere_inertia)
        # About the axis at c_s / J, within the above by J's floor (_spec.sphere_polar).
        w = max(w, liquid.sphere_damping / _spec.sphere_polar(liquid))
    return max(w, float(_rigid.normalized(excitation).max_frequency))


def default_timestep(
    model: BauerModel | LiquidModel, excitation: Excitation | TankMotion | RigidMotion | None = None
) -> float:
    """Default RK4 step, s: 2π / (STEPS_PER_PERIOD · ω_max).

    ω_max is the largest of ω_n √(1 + α_n) over the modes (the natural frequency
    raised to the hardening spring's bound at r = a), the sphere's decay rate
    c_s/I_s, and the motion's highest frequency.  The actual steps are this or
    shorter, so that every output sample falls on a step (see
    :meth:`MultiSimulation.run_all`).
    """
    return 2.0 * math.pi / (STEPS_PER_PERIOD * fastest_frequency(model, excitation))


def _check_timestep(mounts: Sequence[_spec.Mount], timestep: float | None) -> float:
    if timestep is None:
        return min(default_timestep(mt.model, mt.excitation) for mt in mounts)
    timestep = v.positive("timestep", timestep)
    limit = min(min(m.natural_period for m in _as_liquid(mt.model).modes) for mt in mounts) * MAX_PERIOD_FRACTION
    if timestep > limit:
        raise ValueError(
            f"timestep must be in (0, {limit:.6g}] s, at most 1/20 of the shortest natural period (got {timestep!r} s)"
        )
    return timestep


class MultiSimulation:
    """A compiled MuJoCo model with one or more slosh tanks (see :func:`~sloshsim.analog.build_many`).

    Attributes
    ----------
    model : mujoco.MjModel
    data : mujoco.MjData
    mounts : tuple of Mount
    timestep : float
        Longest step, s; runs shorten it so output samples fall on steps.
    records : dict
        After :meth:`run_all`: prefix → :class:`RunRecord`.
    observed : (n, k) array or None
        After :meth:`run_all` with ``observe``: its values at the samples.
    """

    def __init__(
        self,
        mounts: Iterable[_spec.Mount],
        *,
        vehicle: str | Path | mujoco.MjSpec | None = None,
        timestep: float | None = None,
        integrator: Integrator = "RK4",
        callback: Callback | None = None,
    ) -> None:
        mounts = tuple(mounts)
        if not mounts:
            raise ValueError("mounts must hold at least one Mount (got none)")
        for mt in mounts:
            if not isinstance(mt, _spec.Mount):
                raise ValueError(f"mounts must be Mount objects (got {type(mt).__name__})")
        prefixes = [mt.prefix for mt in mounts]
        dup = sorted({p for p in prefixes if prefixes.count(p) > 1})
        if dup:
            where = [n for n, p in enumerate(prefixes) if p == dup[0]]
            raise ValueError(
                f"prefix must be unique per tank, each used by one mount only (got {dup[0]!r} "
                f"for mounts {where}; prefixes {prefixes})"
            )
        if vehicle is None and any(mt.free for mt in mounts):
            raise ValueError("vehicle must be given for a Mount with a target (got vehicle=None)")
        v.choice("integrator", integrator, INTEGRATORS)
        chosen = v.choice("callback", DEFAULT_CALLBACK if callback is None else callback, CALLBACKS)
        self.mounts = mounts
        self.motions = tuple(mt.motion for mt in mounts)
        self.liquids = tuple(_spec.liquid_of(mt) for mt in mounts)
        self.timestep = _check_timestep(mounts, timestep)
        self.integrator = integrator

        single = vehicle is None and len(mounts) == 1 and mounts[0].prefix == ""
        if not single:
            empty = [n for n, mt in enumerate(mounts) if not mt.prefix]
            if empty:
                raise ValueError(f"prefix must be non-empty for a tank in a combined model (mount {empty[0]} has '')")
        pitches = [(not mt.free) and isinstance(mo, TankMotion) and mo.pitches for mt, mo in zip(mounts, self.motions)]
        specs = [_spec.tank_spec(mt, liq, pitch=p) for mt, liq, p in zip(mounts, self.liquids, pitches)]
        parent = specs[0] if single else _spec.vehicle_spec(vehicle)
        if vehicle is None:
            g = {liq.gravity for liq in self.liquids}
            if len(g) > 1:
                raise ValueError(f"gravity must be the same for every tank of one model (got {sorted(g)})")
            parent.option.gravity = [0.0, 0.0, -g.pop()]
        parent.option.timestep = self.timestep
        parent.option.integrator = _INTEGRATOR_ENUM[integrator]
        existing = _spec.names(parent)
        for mt, child in zip(() if single else mounts, specs):
            clash = sorted(existing & {mt.prefix + name for name in _spec.names(child)})
            if clash:
                raise ValueError(
                    f"prefix must make the tank's names unique: {mt.prefix!r} gives {clash[0]!r}, "
                    f"which the vehicle already has"
                )
            _spec.copy_options(parent, child)
            holder = parent.worldbody.add_frame() if mt.target is None else _spec.find_target(parent, mt.target)
            holder.attach_body(child.body("tank"), mt.prefix, "")
        self.model = _passive.compile_spec(parent)
        self.data = mujoco.MjData(self.model)
        self._spec = parent
        self.callback = self._choose_callback(chosen)
        self._call: PassiveCallback | None
        self._lam: list[float] | UserdataView
        config = self._plan(pitches)
        if self.callback == "compiled":
            # The addresses are known once compiled; the plugin adds no dofs, so a second
            # compile with its instance keeps them.
            config = replace(config, output=self.model.nuserdata)
            config.add_to(parent)
            self.model = _passive.compile_spec(parent)
            self.data = mujoco.MjData(self.model)
            self._plan(pitches)  # self.index of the model that runs
            self._call = None
            self._lam = UserdataView(self.data, config.output, config.rows)
        else:
            self._python_handler(config)
        #: The rows the passive physics runs on (what the plugin instance was given).
        self._config = config
        self.records: dict[str, RunRecord] = {}
        self.observed: FloatArray | None = None

    def _choose_callback(self, callback: str) -> Literal["python", "compiled"]:
        """ "python" or "compiled" for ``callback`` ("auto": compiled when it can be)."""
        if callback == "python":
            return "python"
        unsupported = [
            f"{mt.prefix or 'the tank'}: {name} {type(ex).__name__}"
            for mt, mo in zip(self.mounts, self.motions)
            if not mt.free
            for name, ex in self._parts(mo)
            if MotionConfig.of(ex) is None
        ]
        if unsupported:
            if callback == "compiled":
                raise ValueError(
                    f"callback='compiled' runs Harmonic, Chirp and Still motions only (got "
                    f"{'; '.join(unsupported)}), besides a Prescribed of piecewise polynomials (a planned "
                    f"move, a measured path) and not one of Python functions; use callback='python' or 'auto'"
                )
            return "python"
        if _native.available():
            return "compiled"
        if callback == "compiled":
            raise ValueError(f"callback='compiled' is not available here: {_native.reason()}")
        _native.warn_once()
        return "python"

    @staticmethod
    def _parts(motion: _rigid.Motion) -> tuple[tuple[str, Excitation], ...]:
        """(name, excitation) of every part of a prescribed motion (as the error messages name them)."""
        if isinstance(motion, RigidMotion):
            return tuple((name, motion.component(name)) for name in motion.moving)
        return (("lateral", motion.lateral), ("pitch", motion.pitch))

    # -- set-up ---------------------------------------------------------------------------------
    def _plan(self, pitches: Sequence[bool]) -> PassiveConfig:
        """The constraint rows of the compiled model, and self.index (both by element name)."""
        mjm = self.model
        n_rows = sum(liq.n_modes for liq in self.liquids)
        masses: list[MassConfig] = []
        drives: list[DriveConfig] = []
        index: list[_spec.TankIndex] = []
        row = 0
        drive_row = n_rows
        for mt, liq, mo, pitch in zip(self.mounts, self.liquids, self.motions, pitches):
            rows = list(range(row, row + liq.n_modes))
            row += liq.n_modes
            # One drive row per driven joint (the slide, the hinge where it pitches; under a
            # RigidMotion a joint per moving component: analog/_rigid.py), in that order.
            joints = () if mt.free else _rigid.drive_joints(mo, pitch)
            drive_rows = [(name, drive_row + j) for j, (name, _ex) in enumerate(joints)]
            drive_row += len(joints)
            by_name = dict(drive_rows)
            slide_row, pitch_row = by_name.get("tank_slide"), by_name.get("tank_pitch")
            ix = _spec.index(mjm, mt, liq, rows, slide_row, pitch_row, drive_rows)
            index.append(ix)
            for mode, r, bm in zip(ix.modes, rows, liq.modes):
                masses.append(
                    MassConfig(
                        qposadr=mode.qposadr,
                        dofadr=mode.dofadr,
                        row=r,
                        curvature=bm.curvature,
                        spring=bm.spring_constant,
                        exponent=bm.order - 1,
                        correction=bm.correction_stiffness,
                        damping=bm.damping_coefficient,
                        drag=bm.mass * bm.drag / bm.radius,
                    )
                )
            for (_name, joint, drive), (_n, ex) in zip(ix.drives, joints):
                drives.append(DriveConfig(qposadr=joint.qposadr, dofadr=joint.dofadr, row=drive, excitation=ex))
        self.index = tuple(index)
        beta = BAUMGARTE * max(fastest_frequency(mt.model, mt.excitation) for mt in self.mounts)
        # Constraint rows grouped by kinematic tree: rows in different trees are
        # decoupled in G M⁻¹ Gᵀ (the mass matrix is block diagonal by tree).
        row_tree: dict[int, int] = {}
        for mc in masses:
            row_tree[mc.row] = int(mjm.body_rootid[mjm.dof_bodyid[mc.dofadr]])
        for dc in drives:
            row_tree[dc.row] = int(mjm.body_rootid[mjm.dof_bodyid[dc.dofadr]])
        blocks: dict[int, list[int]] = {}
        for r in sorted(row_tree):
            blocks.setdefault(row_tree[r], []).append(r)
        return PassiveConfig(tuple(masses), tuple(drives), tuple(tuple(b) for b in blocks.values()), beta)

    def _python_handler(self, config: PassiveConfig) -> None:
        """The readable reference: the passive physics as a Python mjcb_passive (sloshsim._passive)."""
        mjm = self.model
        generic = Handler(mjm.nv, mjm.nu, config)
        call, lam = generic.call, generic.lam
        masses, drives = config.masses, config.drives
        if (
            len(masses) == 1
            and len(drives) == 1
            and mjm.nv == 4
            and mjm.nq == 4
            and mjm.nu == 0
            and (masses[0].qposadr, masses[0].dofadr) == (1, 1)
            and (drives[0].qposadr, drives[0].dofadr) == (0, 0)
            and block_pattern(mjm)
        ):
            call, lam = single_tank_handler(config, generic)
        self._call = call
        self._lam = lam
        _passive.register(mjm, call)

    def _carry(self, extra: Sequence[Excitation]) -> None:
        """Recompile with the piecewise tables of ``extra`` in the plugin instance too (a batch's members)."""
        if self.callback != "compiled":
            raise ValueError("only a model with the compiled physics carries tables")
        config = replace(self._config, extra=tuple(extra))
        (plugin,) = [p for p in self._spec.plugins if p.name == "sloshsim_passive"]
        plugin.config = config.attributes()
        self.model = _passive.compile_spec(self._spec)
        self.data = mujoco.MjData(self.model)
        self._lam = UserdataView(self.data, config.output, config.rows)
        self._config = config

    def to_xml(self) -> str:
        """The compiled model as MJCF text.

        With the compiled physics it carries the plugin instance and its
        configuration, so that the file simulates the slosh model in any MuJoCo
        program (``python -m mujoco.viewer``) once the library is loaded
        (``sloshsim.analog.load_plugin()`` gives its path).  With the Python
        callback the file has the bodies but not the physics.
        """
        return self._spec.to_xml()

    def installed(self) -> AbstractContextManager[None]:
        """Install the passive callback for manual stepping (``mujoco.mj_step`` inside the block).

        (With the compiled physics the plugin runs without it; the block is harmless.)

        Do not compile models inside the block except through
        ``sloshsim._passive.compile_spec``: MuJoCo refuses to compile while a
        Python callback is installed.
        """
        return _passive.installed()

    def step(self, nstep: int = 1) -> None:
        """Advance ``nstep`` steps of the current timestep with the callback installed."""
        nstep = v.integer_at_least("nstep", nstep, 1)
        with _passive.installed() if self._call is not None else contextlib.nullcontext():
            mujoco.mj_step(self.model, self.data, nstep)

    # -- state ----------------------------------------------------------------------------------
    def reset(self, initial: RunInitial = None) -> None:
        """Reset MuJoCo's data and put every slosh mass at ``initial`` (one spec or a dict by prefix).

        ``initial`` takes the presets and 4-vectors of
        :func:`sloshsim.reference.initial_state` (the first mode; the others at
        rest) or an (N, 4) array for every mode.  A prescribed tank starts at
        y(0), ẏ(0), φ(0), φ̇(0) (under a RigidMotion every driven joint at its
        component's value and rate; 0 where the motion does not give them); the
        sphere at rest relative to the tank.
        """
        m, d = self.model, self.data
        if isinstance(initial, dict):
            unknown = sorted(set(initial) - {mt.prefix for mt in self.mounts})
            if unknown:
                raise ValueError(
                    f"initial must be keyed by tank prefixes {[mt.prefix for mt in self.mounts]} "
                    f"(got unknown {unknown})"
                )
        mujoco.mj_resetData(m, d)
        m.opt.timestep = self.timestep
        for mt, ix, liq, mo in zip(self.mounts, self.index, self.liquids, self.motions):
            spec = initial.get(mt.prefix) if isinstance(initial, dict) else initial
            s = liq.initial_state(spec)
            a = liq.radius
            for n, (mode, bm) in enumerate(zip(ix.modes, liq.modes)):
                qx, dx = mode.qposadr, mode.dofadr
                eta, zeta, de, dz = (float(x) for x in s[4 * n : 4 * n + 4])
                d.qpos[qx : qx + 3] = (a * zeta, a * eta, 0.5 * bm.C * a * (eta * eta + zeta * zeta))
                d.qvel[dx : dx + 3] = (a * dz, a * de, bm.C * a * (eta * de + zeta * dz))
            for (_name, joint, _row), (_n, ex) in zip(ix.drives, _rigid.drive_joints(mo, ix.pitch is not None)):
                x0, v0, _ = scalar_motion(ex)(0.0)
                d.qpos[joint.qposadr] = x0 if math.isfinite(x0) else 0.0
                d.qvel[joint.dofadr] = v0 if math.isfinite(v0) else 0.0
        self._start = {ix.prefix: self._pose(ix) for ix in self.index}

    def _pose(self, ix: _spec.TankIndex) -> tuple[float, float]:
        """(world Y of the pivot, tilt of the tank axis toward world +Y) of a tank now."""
        mujoco.mj_kinematics(self.model, self.data)
        return self._pose_of(ix, self.data.xpos[ix.body_rigid], self.data.xmat[ix.body_tank])

    def _pose_of(self, ix: _spec.TankIndex, xpos_rigid: FloatArray, xmat_tank: FloatArray) -> tuple[float, float]:
        """:meth:`_pose` from the rigid body's position and the tank body's orientation (9 numbers)."""
        R = np.asarray(xmat_tank).reshape(3, 3)
        z_axis = R[:, 2]
        pivot = xpos_rigid + R @ np.array([0.0, 0.0, self._pivot(ix)])
        return float(pivot[1]), math.atan2(z_axis[1], z_axis[2])

    def _pivot(self, ix: _spec.TankIndex) -> float:
        return self.mounts[self.index.index(ix)].moment_point

    def _sample(self, raw: dict[str, FloatArray], i: int) -> None:
        """Record the raw state at sample i (what :func:`~sloshsim.analog._samples.derive` turns into trajectories)."""
        d = self.data
        raw["qpos"][i] = d.qpos
        raw["qvel"][i] = d.qvel
        raw["sens"][i] = d.sensordata
        lam = self._lam
        raw["lam"][i] = [lam[j] for j in range(len(lam))]
        for n, (mt, ix) in enumerate(zip(self.mounts, self.index)):
            if mt.free:
                y0, p0 = self._start[ix.prefix]
                y1, p1 = self._pose(ix)
                raw["pose"][i, n] = (y1 - y0, p1 - p0)

    def _raw_buffers(self, n: int) -> dict[str, FloatArray]:
        m = self.model
        return {
            "qpos": np.empty((n, m.nq)),
            "qvel": np.empty((n, m.nv)),
            "sens": np.empty((n, m.nsensordata)),
            "lam": np.empty((n, len(self._lam))),
            "pose": np.zeros((n, len(self.mounts), 2)),
        }

    def _trajectories(
        self, t: FloatArray, raw: dict[str, FloatArray], n_done: int, meta: dict[str, Any]
    ) -> dict[str, Trajectory]:
        out = {}
        sl = slice(0, n_done)
        tt = t[sl]
        for n, (mt, ix, liq, mo) in enumerate(zip(self.mounts, self.index, self.liquids, self.motions)):
            tr, record = trajectory_of(
                mt,
                ix,
                liq,
                mo,
                tt,
                raw["qpos"][sl],
                raw["qvel"][sl],
                raw["sens"][sl],
                raw["lam"][sl],
                dict(meta, prefix=mt.prefix),
            )
            if mt.free:
                tr = replace(tr, tank=raw["pose"][sl, n, 0], pitch=raw["pose"][sl, n, 1])
            out[mt.prefix] = tr
            self.records[mt.prefix] = record
        return out

    def _walls(self) -> list[tuple[_spec.Mount, int, LiquidModel, int]]:
        """(mount, mode index, liquid, qpos address of the mass's x joint) of every slosh mass, in order."""
        return [
            (mt, k, liq, mode.qposadr)
            for mt, ix, liq in zip(self.mounts, self.index, self.liquids)
            for k, mode in enumerate(ix.modes)
        ]

    @staticmethod
    def _wall_text(mt: _spec.Mount, k: int, liq: LiquidModel) -> str:
        which = "slosh mass" if liq.n_modes == 1 else f"slosh mass of mode {k + 1}"
        return f"the {which} of tank {mt.prefix!r} passed the tank wall (|r| > a)"

    _BADQACC = "MuJoCo reported a non-finite or huge position, velocity or acceleration (it resets the state then)"

    @staticmethod
    def _bad_states(d: mujoco.MjData) -> int:
        """MuJoCo's count of the resets it made for a bad position, velocity or acceleration."""
        w = mujoco.mjtWarning
        return int(sum(d.warning[k].number for k in (w.mjWARN_BADQACC, w.mjWARN_BADQVEL, w.mjWARN_BADQPOS)))

    def _divergence(self, i: int) -> str | None:
        """Reason the state at sample i is outside the model's domain, or None."""
        d = self.data
        if self._bad_states(d) > self._badqacc:
            return self._BADQACC
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return "non-finite state"
        for mt, k, liq, adr in self._walls():
            x, y = d.qpos[adr], d.qpos[adr + 1]
            if x * x + y * y > liq.radius**2:
                return self._wall_text(mt, k, liq)
        return None

    def _compiled_samples(self, t_eval: FloatArray, buf: dict[str, FloatArray]) -> tuple[int, str | None]:
        """The samples of a run whose physics is all the plugin's, taken in C (sloshsim_run): (done, reason).

        A tank on a vehicle: C copies its rigid body's position and its tank body's
        orientation at every sample, and its pose is worked out from them as
        :meth:`_sample` does.
        """
        walls = self._walls()
        free = [(n, ix) for n, (mt, ix) in enumerate(zip(self.mounts, self.index)) if mt.free]
        bodies = [b for _n, ix in free for b in (ix.body_rigid, ix.body_tank)]
        if bodies:
            buf["xpos"] = np.empty((len(t_eval), len(bodies), 3))
            buf["xmat"] = np.empty((len(t_eval), len(bodies), 9))
        done, why, which = _native.sampled_run(
            self.model,
            self.data,
            t_eval,
            self.timestep,
            self._badqacc,
            [(adr, liq.radius**2) for _mt, _k, liq, adr in walls],
            self._config.output,
            buf,
            bodies,
        )
        for k, (n, ix) in enumerate(free):
            y0, p0 = self._start[ix.prefix]
            for i in range(done):
                y1, p1 = self._pose_of(ix, buf["xpos"][i, 2 * k], buf["xmat"][i, 2 * k + 1])
                buf["pose"][i, n] = (y1 - y0, p1 - p0)
        if why == 0:
            return done, None
        if why == 1:
            return done, self._BADQACC
        if why == 2:
            return done, "non-finite state"
        mt, k, liq, _adr = walls[which]
        return done, self._wall_text(mt, k, liq)

    def run_all(
        self,
        duration: float,
        *,
        t_eval: ArrayLike | None = None,
        initial: RunInitial = None,
        controller: ModelDataFn | None = None,
        observe: Callable[[mujoco.MjModel, mujoco.MjData], ArrayLike] | None = None,
        prepare: ModelDataFn | None = None,
    ) -> dict[str, Trajectory]:
        """Run from t = 0 to ``duration``; returns prefix → :class:`~sloshsim.Trajectory`.

        Parameters
        ----------
        duration : float
            s (> 0).
        t_eval : (n,) array, optional
            Output times in [0, duration], strictly increasing; default 50 per
            shortest period (as the reference).  MuJoCo steps exactly onto each
            sample: an interval Δ between samples is covered by ⌈Δ/timestep⌉
            equal steps, so no output is interpolated.
        initial : str, 4 floats, (N, 4) array or dict, optional
            Start of every tank's slosh masses (or a dict prefix → start), as
            :meth:`reset`.
        controller : callable, optional
            ``controller(model, data)`` called before every step (steps are then
            taken one at a time): a closed loop setting ``data.ctrl`` (a robot's
            controller, say).  It may call ``mujoco.mj_forward``.
        prepare : callable, optional
            ``prepare(model, data)`` called after the reset, before the first
            step: to put the vehicle in its starting state (an arm's joints).
        observe : callable, optional
            ``observe(model, data)`` returning a 1-D array at every output sample
            (after ``mj_forward``): whatever else to record (the vehicle's own
            sensors, say); the rows are in :attr:`observed`, (n, k).

        Raises
        ------
        SloshDivergence
            Non-finite state or a mass beyond the wall; the trajectory up to the
            last good sample (of the first tank) is attached, and
            :attr:`records` and the exception's ``trajectories`` hold all tanks.
        """
        duration = v.positive("duration", duration)
        if t_eval is None:
            fastest = max(
                range(len(self.mounts)),
                key=lambda n: fastest_frequency(self.mounts[n].model, self.mounts[n].excitation),
            )
            top = max(self.liquids[fastest].modes, key=lambda m: m.omega)
            # default_t_eval reads the motion's max_frequency only, which a RigidMotion has too.
            t_eval = default_t_eval(top, cast("TankMotion", self.motions[fastest]), duration)
        else:
            t_eval = check_t_eval(t_eval, 0.0, duration)
        self.reset(initial)
        m, d = self.model, self.data
        if prepare is not None:
            if not callable(prepare):
                raise ValueError(f"prepare must be callable(model, data) (got {prepare!r})")
            prepare(m, d)
            self._start = {ix.prefix: self._pose(ix) for ix in self.index}
        n = len(t_eval)
        buf = self._raw_buffers(n)
        self._badqacc = self._bad_states(d)
        if controller is not None and not callable(controller):
            raise ValueError(f"controller must be callable(model, data) (got {controller!r})")
        if observe is not None and not callable(observe):
            raise ValueError(f"observe must be callable(model, data) (got {observe!r})")
        observed = []
        dt_max = self.timestep
        meta = {"timestep": dt_max, "integrator": self.integrator}
        t_prev = 0.0
        done = 0
        reason = None
        # The Python dispatcher only where a Python handler serves this model; with the plugin
        # and nothing to call between the steps, the samples are taken in C.
        python = self._call is not None
        in_c = not python and controller is None and observe is None
        try:
            if in_c:
                done, reason = self._compiled_samples(t_eval, buf)
            with _passive.installed() if python else contextlib.nullcontext():
                for i, ti in enumerate([] if in_c else t_eval):
                    gap = ti - t_prev
                    if gap > 0.0:
                        nstep = max(1, math.ceil(gap / dt_max * (1.0 - 1e-12)))
                        m.opt.timestep = gap / nstep
                        if controller is None:
                            mujoco.mj_step(m, d, nstep)
                        else:
                            for _ in range(nstep):
                                controller(m, d)
                                mujoco.mj_step(m, d)
                        # Land exactly on the sample (the sum of nstep steps rounds).
                        d.time = float(ti)
                    t_prev = float(ti)
                    # Sensors and multipliers of the sampled state itself.
                    mujoco.mj_forward(m, d)
                    reason = self._divergence(i)
                    if reason is not None:
                        break
                    self._sample(buf, i)
                    if observe is not None:
                        observed.append(np.asarray(observe(m, d), dtype=float).ravel().copy())
                    done = i + 1
        finally:
            m.opt.timestep = dt_max
        self.observed = np.array(observed) if observe is not None else None
        trajectories = self._trajectories(t_eval, buf, done, meta)
        if reason is not None:
            first = trajectories[self.mounts[0].prefix]
            err = SloshDivergence(reason, float(t_eval[done] if done < n else t_eval[-1]), first)
            err.trajectories = trajectories
            raise err
        return trajectories


class Simulation(MultiSimulation):
    """One tank with prescribed motion: :func:`~sloshsim.analog.build`'s result.

    Attributes
    ----------
    model : mujoco.MjModel
        Compiled model; elements named as in ``mjcf/tank.xml`` (no prefix).
    data : mujoco.MjData
    bauer : BauerModel or LiquidModel
        The model simulated (the name is historical).
    excitation : Excitation, TankMotion or RigidMotion
    timestep : float
        Longest RK4 step, s.
    record : RunRecord or None
        After :meth:`run`: drive force and torque, constraint residuals, multiplier.

    Notes
    -----
    The multipliers take in ``qfrc_applied`` and ``xfrc_applied`` (such as the
    viewer's mouse perturbations): while a Cartesian force is set, the
    specialised callback of a one-mass translating model hands the stage to
    the general one.  Divergence (non-finite state, a mass beyond the wall) is
    detected at the output samples.
    """

    def __init__(
        self,
        model: BauerModel | LiquidModel,
        excitation: Excitation | TankMotion | RigidMotion | None = None,
        *,
        timestep: float | None = None,
        integrator: Integrator = "RK4",
        tank: Tank | None = None,
        tank_mass: float | None = None,
        callback: Callback | None = None,
    ) -> None:
        _as_liquid(model)
        mount = _spec.Mount(model, "", excitation=excitation, tank=tank, tank_mass=tank_mass)
        super().__init__([mount], timestep=timestep, integrator=integrator, callback=callback)
        self.bauer = model
        motion = mount.motion
        self.excitation = excitation if excitation is not None or isinstance(motion, RigidMotion) else motion.lateral

    @property
    def record(self) -> RunRecord | None:
        return self.records.get("")

    def run(self, duration: float, *, t_eval: ArrayLike | None = None, initial: RunInitial = None) -> Trajectory:
        """Run from t = 0 to ``duration`` (s); returns a :class:`~sloshsim.Trajectory` (engine "mujoco").

        Same arguments and output times as :func:`sloshsim.reference.simulate`
        (see :meth:`MultiSimulation.run_all`).  ``vertical`` is MuJoCo's rise
        joint, ``force`` its force sensors (negated: the liquid on the tank):
        the slosh mass's for a BauerModel, the whole liquid's (and ``moment``,
        from its torque sensor at the pivot) for a LiquidModel.
        """
        return self.run_all(duration, t_eval=t_eval, initial=initial)[""]
