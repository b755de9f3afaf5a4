"""Many runs of one slosh model at once: the compiled physics on several threads.

:func:`simulate_batch` runs members — a list of excitations and/or of initial
states — of one model on several threads, each stepping its members with the
sampled loop in C (``sloshsim_run`` of the plugin library, which releases the
GIL).  Every member shares one compiled MuJoCo model (a copy per thread); its
own motion lives in the plugin's state (a
:class:`~sloshsim.analog._config.MotionConfig` a drive), its own start in
qpos/qvel, so the members need no model of their own.  The output is one
:class:`~sloshsim.Trajectory` per member, the same steps as running them one
by one (bit-identical; tests hold it to 1e-12).  With ``executor=``, the members are
split into chunks run by the executor's workers (processes, or a Dask cluster).
"""

from __future__ import annotations

import copy
import math
import os
import threading
import warnings
from collections.abc import Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from typing import TYPE_CHECKING, Any, TypeAlias, TypeGuard, cast

import mujoco
import numpy as np

from .. import _validate as v
from .._integrate import Initial, check_t_eval, default_t_eval
from .._motionfn import scalar_motion
from .._typing import ArrayLike, FloatArray
from ..excitation import Excitation, Harmonic
from ..liquid import LiquidModel
from ..model import BauerModel
from ..motion import PitchWarning, TankMotion
from ..rigid import RigidMotion, as_rigid
from ..trajectory import Trajectory
from . import _native, _rigid, _spec
from ._config import MotionConfig, piecewise_tables
from ._samples import trajectory_of
from ._sim import Simulation, default_timestep, fastest_frequency

if TYPE_CHECKING:
    from .._typing import Tank

__all__ = ["simulate_batch"]

#: One member's motion: an excitation (lateral only), a TankMotion, a RigidMotion, or None (still).
_Member: TypeAlias = Excitation | TankMotion | RigidMotion | None
#: The joint each drive of the shared model moves → the component of :data:`sloshsim.rigid.AXES` it follows.
_COMPONENT = {name: c for c, name, _kind, _axis in _rigid.RIGID_JOINTS}


def _is_member_list(x: object) -> TypeGuard[list[Initial] | tuple[Initial, ...]]:
    if not isinstance(x, (list, tuple)) or not x:
        return False
    first = x[0]
    return isinstance(first, (str, list, tuple, np.ndarray)) or first is None


def _members(
    excitations: _Member | Sequence[_Member], initial: Initial | Sequence[Initial]
) -> tuple[list[_rigid.Motion], list[Initial]]:
    exs: list[object] = list(excitations) if isinstance(excitations, (list, tuple)) else [excitations]
    # Told apart by content (a 4-sequence of numbers is one start), which the types cannot express.
    inits: list[Initial] = list(initial) if _is_member_list(initial) else [cast("Initial", initial)]
    n = max(len(exs), len(inits))
    if len(exs) not in (1, n) or len(inits) not in (1, n):
        raise ValueError(
            f"excitations and initial must have one entry or the same number of entries "
            f"(got {len(exs)} excitations and {len(inits)} initial states)"
        )
    exs = exs * n if len(exs) == 1 else exs
    inits = inits * n if len(inits) == 1 else inits
    motions: list[_rigid.Motion] = []
    for i, ex in enumerate(exs):
        if ex is not None and not isinstance(ex, (Excitation, TankMotion, RigidMotion)):
            raise ValueError(
                f"excitations[{i}] must be an Excitation, a TankMotion, a RigidMotion or None (got {type(ex).__name__})"
            )
        mo = _rigid.normalized(ex)
        parts = (
            [(c, mo.component(c)) for c in mo.moving]
            if isinstance(mo, RigidMotion)
            else [("lateral", mo.lateral), ("pitch", mo.pitch)]
        )
        for part, e in parts:
            if MotionConfig.of(e) is None:
                raise ValueError(
                    f"excitations[{i}] must be Harmonic, Chirp or Still to run in a batch, or a Prescribed "
                    f"of piecewise polynomials (its {part} motion is a {type(e).__name__} of Python "
                    f"functions); run it with analog.simulate"
                )
        motions.append(mo)
    pivots = {mo.pivot for mo in motions}
    if len(pivots) > 1:
        raise ValueError(f"excitations must share one pivot in a batch (got pivots {sorted(pivots)} m)")
    return motions, inits


def _template(motions: Sequence[_rigid.Motion]) -> _rigid.Motion:
    """The motion the shared model is built for: it has the drive joints of every member.

    TankMotion members only: the first, with a pitch hinge if any member pitches.  With a
    RigidMotion member: a RigidMotion moving every component that some member moves (each
    the first such member's excitation; TankMotion members as :func:`~sloshsim.rigid.as_rigid`).
    """
    first = motions[0]
    if not any(isinstance(mo, RigidMotion) for mo in motions):
        assert isinstance(first, TankMotion)
        if any(isinstance(mo, TankMotion) and mo.pitches for mo in motions) and not first.pitches:
            return TankMotion(lateral=first.lateral, pitch=Harmonic(0.0, 1.0), pivot=first.pivot)
        return first
    parts: dict[str, Excitation] = {}
    for mo in motions:
        rm = as_rigid(mo)
        for c in rm.moving:
            parts.setdefault(c, rm.component(c))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PitchWarning)  # each member warned of its own when it was made
        return RigidMotion(**parts, pivot=first.pivot)


def _own_drives(ix: _spec.TankIndex, motion: _rigid.Motion) -> dict[int, Excitation]:
    """Drive row → the excitation ``motion`` gives that row's joint (Still for a joint it does not move)."""
    rm = as_rigid(motion)
    return {row: rm.component(_COMPONENT[name]) for name, _joint, row in ix.drives}


def simulate_batch(
    model: BauerModel | LiquidModel,
    excitations: _Member | Sequence[_Member] = None,
    duration: float | None = None,
    *,
    initial: Initial | Sequence[Initial] = None,
    threads: int | None = None,
    t_eval: ArrayLike | None = None,
    tank: Tank | None = None,
    timestep: float | None = None,
    executor: Executor | None = None,
    chunks: int | None = None,
) -> list[Trajectory]:
    """Run many members of one model (a BauerModel or a LiquidModel) on MuJoCo's thread pool.

    Parameters
    ----------
    model : BauerModel or LiquidModel
    excitations : Excitation, TankMotion, RigidMotion, None, or a sequence of them
        One per member (Harmonic, Chirp, Still, or Prescribed of piecewise
        polynomials such as planned moves and :meth:`RigidMotion.from_poses
        <sloshsim.RigidMotion.from_poses>`' splines, in every moving component:
        the compiled physics runs them), or one for every member.  Members of
        different kinds mix (one model with every member's joints); they share
        one pivot.
    duration : float
        s (> 0), the same for every member.
    initial : preset, 4 numbers, (N, 4) array, or a sequence of them
        One start per member, or one for all (as :func:`sloshsim.analog.simulate`).
    threads : int, optional
        Threads of the batch (default: every CPU).
    t_eval : (n,) array, optional
        Output times in [0, duration], shared by the members; default 50 per
        shortest period of the fastest member.
    tank, timestep
        As :func:`sloshsim.analog.build` (default timestep: the shortest the
        members need).
    executor : concurrent.futures.Executor, optional
        Split the members into ``chunks`` (default: one per worker, else 4)
        run by ``executor.submit`` — a process pool, or a Dask cluster's
        ``Client.get_executor()``; each chunk is a batch of its own.

    Returns
    -------
    list of Trajectory
        One per member, engine "mujoco".  A member that leaves the model's domain
        (non-finite state, a mass beyond the wall) stops there: its trajectory
        ends at its last good sample and ``meta["diverged"]`` says when and why;
        the other members run on.
    """
    if duration is None:
        raise ValueError("duration must be given, a finite number > 0 (s)")
    duration = v.positive("duration", duration)
    motions, inits = _members(excitations, initial)
    if threads is not None:
        threads = v.integer_at_least("threads", threads, 1)
    if executor is not None:
        return _on_executor(
            model,
            motions,
            inits,
            duration,
            threads=threads,
            t_eval=t_eval,
            tank=tank,
            timestep=timestep,
            executor=executor,
            chunks=chunks,
        )
    return _chunk_run(model, motions, inits, duration, threads, t_eval, tank, timestep, _template(motions))


def _local(
    model: BauerModel | LiquidModel,
    motions: Sequence[_rigid.Motion],
    inits: Sequence[Initial],
    duration: float,
    threads: int | None,
    t_eval: ArrayLike | None,
    tank: Tank | None,
    timestep: float | None,
    template: _rigid.Motion,
) -> list[Trajectory]:
    """The batch on this machine's threads, on one model built for ``template`` (:func:`_template`)."""
    if timestep is None:
        timestep = min(default_timestep(model, mo) for mo in motions)
    sim = Simulation(model, template, timestep=timestep, tank=tank, callback="compiled")
    ix = sim.index[0]
    own = [_own_drives(ix, mo) for mo in motions]
    if any(piecewise_tables(e) is not None for rows in own for e in rows.values()):
        # Every member's piecewise tables in the one instance; each member's state picks its own.
        sim._carry([e for rows in own for e in rows.values()])
    if t_eval is None:
        fastest = max(range(len(motions)), key=lambda i: fastest_frequency(model, motions[i]))
        top = max(sim.liquids[0].modes, key=lambda m: m.omega)
        # default_t_eval reads the motion's max_frequency only, which a RigidMotion has too.
        t_eval = default_t_eval(top, cast("TankMotion", motions[fastest]), duration)
    else:
        t_eval = check_t_eval(t_eval, 0.0, duration)
    return _run(sim, motions, inits, t_eval, threads)


def _start_rows(
    sim: Simulation, motions: Sequence[_rigid.Motion], inits: Sequence[Initial]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """qpos, qvel and plugin-state rows of every member at t = 0.

    The slosh masses start as :meth:`Simulation.reset` puts them; every drive joint at its
    member's value and rate at t = 0 (0 where the member does not give them), as a
    member's own run starts.
    """
    d = sim.data
    ix = sim.index[0]
    qpos, qvel, pstate = [], [], []
    try:
        for mo, init in zip(motions, inits):
            sim.reset(init)
            own = _own_drives(ix, mo)
            for _name, joint, row in ix.drives:
                x0, v0, _ = scalar_motion(own[row])(0.0)
                d.qpos[joint.qposadr] = x0 if math.isfinite(x0) else 0.0
                d.qvel[joint.dofadr] = v0 if math.isfinite(v0) else 0.0
            rows = sim._config.state(own)
            state = d.plugin_state.copy()
            state[: len(rows)] = rows
            qpos.append(d.qpos.copy())
            qvel.append(d.qvel.copy())
            pstate.append(state)
    finally:
        sim.reset(None)
    return np.array(qpos), np.array(qvel), np.array(pstate)


def _run(
    sim: Simulation,
    motions: Sequence[_rigid.Motion],
    inits: Sequence[Initial],
    t_eval: FloatArray,
    threads: int | None,
) -> list[Trajectory]:
    m = sim.model
    n = len(motions)
    qpos0, qvel0, pstate0 = _start_rows(sim, motions, inits)
    ns = len(t_eval)
    raw = {
        "qpos": np.empty((n, ns, m.nq)),
        "qvel": np.empty((n, ns, m.nv)),
        "sens": np.empty((n, ns, m.nsensordata)),
        "lam": np.empty((n, ns, len(sim._lam))),
    }
    out = sim._config.output
    done = np.zeros(n, int)
    why: list[tuple[float, str] | None] = [None] * n
    ix = sim.index[0]
    liq = sim.liquids[0]
    walls = [(mode.qposadr, liq.radius**2) for mode in ix.modes]
    dt_max = sim.timestep
    reasons = {
        1: sim._BADQACC,
        2: "non-finite state",
        3: "a slosh mass passed the tank wall (|r| > a)",
    }
    # Each thread steps its members one after the other on its own copy of the model (a run
    # sets the model's timestep per interval) and its own data; the sampled loop runs in C
    # without the GIL (sloshsim_run), so the threads run in parallel.
    local = threading.local()

    def member(j: int) -> None:
        if not hasattr(local, "model"):
            local.model = copy.deepcopy(m)
            local.data = mujoco.MjData(local.model)
        mj, dj = local.model, local.data
        mujoco.mj_resetData(mj, dj)
        dj.qpos[:] = qpos0[j]
        dj.qvel[:] = qvel0[j]
        dj.plugin_state[:] = pstate0[j]
        dj.time = 0.0
        rows = {key: raw[key][j] for key in raw}
        got, code, _which = _native.sampled_run(mj, dj, t_eval, dt_max, 0, walls, out, rows)
        done[j] = got
        if code:
            why[j] = (float(t_eval[got]), reasons[code])

    nthread = max(1, min(n, threads if threads is not None else (os.cpu_count() or 1)))
    if nthread == 1:
        for j in range(n):
            member(j)
    else:
        with ThreadPoolExecutor(nthread) as pool:
            list(pool.map(member, range(n)))
    result = []
    meta: dict[str, Any] = {"timestep": dt_max, "integrator": sim.integrator, "batch": n, "callback": "compiled"}
    for j, mo in enumerate(motions):
        sl = slice(0, done[j])
        mj = dict(meta, member=j)
        stop = why[j]
        if stop is not None:
            mj["diverged"] = {"time": stop[0], "reason": stop[1]}
        tr, _record = trajectory_of(
            sim.mounts[0],
            ix,
            liq,
            mo,
            t_eval[sl],
            raw["qpos"][j, sl],
            raw["qvel"][j, sl],
            raw["sens"][j, sl],
            raw["lam"][j, sl],
            mj,
        )
        result.append(tr)
    return result


def _chunk_run(
    model: BauerModel | LiquidModel,
    motions: Sequence[_rigid.Motion],
    inits: Sequence[Initial],
    duration: float,
    threads: int | None,
    t_eval: ArrayLike | None,
    tank: Tank | None,
    timestep: float | None,
    template: _rigid.Motion,
) -> list[Trajectory]:
    """The batch here, or one executor chunk in its worker: the compiled physics checked where it runs."""
    if not _native.available():
        raise ValueError(
            f"simulate_batch needs the compiled passive physics, which is not available here: {_native.reason()}"
        )
    return _local(model, motions, inits, duration, threads, t_eval, tank, timestep, template)


def _on_executor(
    model: BauerModel | LiquidModel,
    motions: Sequence[_rigid.Motion],
    inits: Sequence[Initial],
    duration: float,
    *,
    threads: int | None,
    t_eval: ArrayLike | None,
    tank: Tank | None,
    timestep: float | None,
    executor: Executor,
    chunks: int | None,
) -> list[Trajectory]:
    n = len(motions)
    if chunks is None:
        chunks = getattr(executor, "_max_workers", None) or 4
    chunks = max(1, min(v.integer_at_least("chunks", chunks, 1), n))
    if timestep is None:
        timestep = min(default_timestep(model, mo) for mo in motions)
    if t_eval is None:
        fastest = max(range(n), key=lambda i: fastest_frequency(model, motions[i]))
        t_eval = default_t_eval(model, cast("TankMotion", motions[fastest]), duration)
    bounds = np.linspace(0, n, chunks + 1).round().astype(int)
    # Every chunk on the model of the whole batch, so that a member's run does not depend on its chunk.
    template = _template(motions)
    futures = [
        executor.submit(
            _chunk_run, model, motions[lo:hi], inits[lo:hi], duration, threads, t_eval, tank, timestep, template
        )
        for lo, hi in zip(bounds[:-1], bounds[1:])
        if hi > lo
    ]
    out = []
    for fut in futures:
        out.extend(fut.result())
    return out
