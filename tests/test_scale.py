"""Speed and scale: the compiled passive physics, batches on threads, sweeps on executors and on Dask.

The compiled plugin is a second implementation of the Python callback
(sloshsim/analog/_handler.py, the readable reference): they must give the same
trajectories to rounding.  A batch must give what the members give run one by
one; a sweep or a regime map on an executor (a process pool, a Dask cluster)
what it gives in this process.
"""

from __future__ import annotations

import math
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor

import mujoco
import numpy as np
import pytest

from sloshsim import (
    BauerModel,
    Chirp,
    CylindricalTank,
    Harmonic,
    LiquidModel,
    Prescribed,
    TankMotion,
    analog,
    regime_map,
    response,
    sweep,
)
from sloshsim.analog import _native
from sloshsim.periodic import shoot, state_from_amplitudes

TANK = CylindricalTank(radius=0.15, fill_height=0.3)
MODEL = BauerModel.from_tank(TANK, alpha=2.0 / 3.0, gamma=0.01, C=1.8)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def test_the_compiled_physics_is_built_and_loads_here():
    # The machines this project runs on have a C compiler: the plugin must be there.
    assert _native.available(), _native.reason()
    assert analog.build(MODEL, Harmonic(0.001, 10.0)).callback == "compiled"
    assert analog.build(MODEL, Harmonic(0.001, 10.0), callback="python").callback == "python"


def _rotary_start():
    hb = response.nonplanar(MODEL, 1.005, 0.005).solution(0, 0)
    return shoot(MODEL, 1.005, 0.005, state_from_amplitudes(MODEL, 1.005, hb), harmonic_balance=hb).state0


_LIQUID = LiquidModel.from_tank(TANK, n_modes=3, gamma=0.01, C=[1.8, None, None], sphere_damping=0.05)
_DRAG_LIQUID = LiquidModel.from_tank(
    TANK, n_modes=3, gamma=0.01, C=[1.8, None, None], drag=[0.5, 0.3, 0.2], sphere_damping=0.05
)
_MOTION = TankMotion(
    lateral=Harmonic(0.005 * TANK.radius, 0.92 * _LIQUID.omega), pitch=Harmonic(0.02, 0.92 * _LIQUID.omega), pivot=0.03
)

# (name, model, excitation, duration, initial, bound): the analog tests' accuracy cases.  Measured
# 2.5e-15 … 5.8e-15 over 40 periods, 1.5e-13 over the 100 undamped periods of the energy case.
CASES = [
    ("planar", MODEL, Harmonic.from_ratio(MODEL, 0.85, 0.005), 40, "perturbed", 5e-14),
    ("rotary", MODEL, Harmonic.from_ratio(MODEL, 1.005, 0.005), 40, "rotary", 5e-14),
    ("C = 2", MODEL.replace(C=2.0), Harmonic.from_ratio(MODEL, 0.85, 0.005), 40, "perturbed", 5e-14),
    ("energy", MODEL.replace(gamma=0.0), None, 100, [0.3, 0.0, 0.0, 0.2 * MODEL.omega], 1e-12),
    (
        "chirp past its sweep",
        MODEL,
        Chirp(0.005 * MODEL.radius, 1.1 * MODEL.omega, 0.9 * MODEL.omega, 1.5),
        8,
        "perturbed",
        5e-14,
    ),
    ("three modes, lateral and pitch", _LIQUID, _MOTION, 20, None, 5e-14),
    ("drag", MODEL.replace(drag=0.5), Harmonic.from_ratio(MODEL, 1.0, 0.01), 20, "perturbed", 5e-14),
    ("three modes with drags", _DRAG_LIQUID, _MOTION, 20, None, 5e-14),
]


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_compiled_and_python_physics_give_the_same_trajectories(case):
    name, model, ex, periods, initial, bound = case
    period = 2 * math.pi / (getattr(getattr(ex, "lateral", ex), "frequency", None) or model.omega)
    initial = _rotary_start() if initial == "rotary" else initial
    runs = []
    for cb in ("python", "compiled"):
        sim = analog.build(model, ex, tank=TANK, callback=cb)
        assert sim.callback == cb
        runs.append((sim.run(periods * period, initial=initial), sim.record))
    (a, ra), (b, rb) = runs
    assert _rel(b.modes, a.modes) <= bound
    assert _rel(b.force, a.force) <= bound
    assert _rel(b.moment, a.moment) <= bound
    assert _rel(rb.multiplier, ra.multiplier) <= bound
    if np.all(np.isfinite(ra.drive_force)):
        assert _rel(rb.drive_force, ra.drive_force) <= bound


def test_compiled_physics_on_a_vehicle_and_with_two_tanks_matches_python():
    vehicle = """<mujoco><worldbody><body name="cart"><joint name="cart_y" type="slide" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="30" diaginertia="1 1 1"/></body></worldbody></mujoco>"""
    big = BauerModel.from_tank(CylindricalTank(0.2, 0.3), C=2.0, gamma=0.01)
    mounts = [
        analog.Mount(_LIQUID, "a_", target="cart", tank=TANK),
        analog.Mount(big, "b_", excitation=Harmonic.from_ratio(big, 0.9, 0.005)),
    ]
    out = []
    for cb in ("python", "compiled"):
        sim = analog.build_many(mounts, vehicle=vehicle, callback=cb)
        assert sim.callback == cb
        out.append(sim.run_all(3.0, initial={"a_": "swirl+", "b_": "perturbed"}))
    for prefix in ("a_", "b_"):
        assert _rel(out[1][prefix].modes, out[0][prefix].modes) <= 5e-14
        assert _rel(out[1][prefix].force, out[0][prefix].force) <= 5e-14


def test_callback_choice_and_its_errors():
    pre = Prescribed(lambda t: 0.0, disp=lambda t: 0.0, vel=lambda t: 0.0)
    # auto runs what the plugin cannot (a Python function) on the Python callback.
    assert analog.build(MODEL, pre).callback == "python"
    with pytest.raises(
        ValueError,
        match=r"callback='compiled' runs Harmonic, Chirp and Still motions only "
        r"\(got the tank: lateral Prescribed\)",
    ):
        analog.build(MODEL, pre, callback="compiled")
    with pytest.raises(ValueError, match="callback must be one of 'auto', 'compiled', 'python'"):
        analog.build(MODEL, None, callback="fast")


def test_without_the_plugin_sloshsim_says_so_once_and_runs_on_python():
    code = """
import warnings, sloshsim
from sloshsim import analog, BauerModel, CylindricalTank, Harmonic
m = BauerModel.from_tank(CylindricalTank(0.15, 0.3))
with warnings.catch_warnings(record=True) as w:
    warnings.simplefilter("always")
    a = analog.build(m, Harmonic(0.001, 10.0)); b = analog.build(m, None)
print(a.callback, b.callback, len(w), str(w[0].message) if w else "")
try:
    analog.build(m, None, callback="compiled")
except ValueError as e:
    print("error:", e)
"""
    import os

    env = dict(os.environ, SLOSHSIM_NO_COMPILED="1")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout
    lines = out.strip().splitlines()
    assert lines[0].startswith(
        "python python 1 sloshsim: the compiled passive physics is not available "
        "(SLOSHSIM_NO_COMPILED is set); using the Python callback"
    )
    assert lines[1] == "error: callback='compiled' is not available here: SLOSHSIM_NO_COMPILED is set"


def test_a_tank_file_with_the_plugin_runs_in_plain_mujoco_once_the_library_is_loaded():
    # What MuJoCo's viewer does with a model: call mj_step, no Python callback installed.
    ex = Harmonic.from_ratio(MODEL, 0.9, 0.005)
    sim = analog.build(MODEL, ex, tank=TANK, callback="compiled")
    n = 2000
    run = sim.run(n * sim.timestep, t_eval=[0.0, n * sim.timestep], initial="swirl+")
    want = [run.zeta[-1], run.eta[-1], run.vertical[-1] / MODEL.radius]
    sim.reset("swirl+")
    assert mujoco.get_mjcb_passive() is None
    mujoco.mj_step(sim.model, sim.data, n)
    np.testing.assert_allclose(sim.data.qpos[1:4] / MODEL.radius, want, rtol=0, atol=1e-15)
    # The same model as an MJCF file: MuJoCo writes 6 significant digits, so the file's run
    # follows to about that precision (measured 1.6e-6 a after 2000 steps near resonance).
    xml = sim.to_xml()
    assert 'plugin="sloshsim.passive"' in xml
    plain = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(plain)
    sim.reset("swirl+")
    d.qpos[:] = sim.data.qpos
    d.qvel[:] = sim.data.qvel
    mujoco.mj_step(plain, d, n)
    np.testing.assert_allclose(d.qpos[1:4] / MODEL.radius, want, rtol=0, atol=1e-5)


def test_a_batch_gives_what_its_members_give_one_by_one():
    exs = [Harmonic.from_ratio(MODEL, nu, 0.005) for nu in np.linspace(0.85, 1.1, 6)]
    duration = 10 * exs[0].period
    batch = analog.simulate_batch(MODEL, exs, duration, threads=2, tank=TANK)
    assert len(batch) == 6
    for ex, tr in zip(exs, batch):
        one = analog.simulate(MODEL, ex, duration, t_eval=tr.t, tank=TANK, timestep=tr.meta["timestep"])
        assert _rel(tr.state, one.state) <= 1e-12  # measured: bit-identical
        assert _rel(tr.force, one.force) <= 1e-12
    # Members may also differ in their start, and be total systems that pitch.
    motions = [TankMotion(lateral=Harmonic(0.001, w), pitch=Harmonic(0.01, w)) for w in (8.0, 10.0)]
    motions.append(TankMotion(lateral=Harmonic(0.001, 9.0)))
    starts = ["swirl+", "rest", "perturbed"]
    batch = analog.simulate_batch(_LIQUID, motions, 2.0, initial=starts)
    for mo, start, tr in zip(motions, starts, batch):
        one = analog.simulate(_LIQUID, mo, 2.0, t_eval=tr.t, initial=start, timestep=tr.meta["timestep"])
        assert _rel(tr.modes, one.modes) <= 1e-12  # measured 2.6e-16
        assert _rel(tr.moment, one.moment) <= 1e-12
    # With the drag: each member its own amplitude, so its own drag force.
    model = MODEL.replace(drag=0.5)
    exs = [Harmonic.from_ratio(model, 1.0, x0) for x0 in (0.002, 0.01)]
    batch = analog.simulate_batch(model, exs, duration, initial="perturbed", threads=2)
    for ex, tr in zip(exs, batch):
        one = analog.simulate(model, ex, duration, t_eval=tr.t, initial="perturbed", timestep=tr.meta["timestep"])
        assert _rel(tr.state, one.state) <= 1e-12
        assert _rel(tr.force, one.force) <= 1e-12
    # ... and the drag is there: the larger forcing's amplitude grows less than fivefold.
    assert np.max(np.abs(batch[1].eta)) < 0.8 * 5 * np.max(np.abs(batch[0].eta))


def test_a_member_that_diverges_does_not_lose_the_others():
    exs = [Harmonic.from_ratio(MODEL, 0.9, 0.005), Harmonic.from_ratio(MODEL, 1.0, 0.005)]
    starts = ["perturbed", [0.0, 0.0, 4.0 * MODEL.omega, 0.0]]  # the second hits the wall at once
    a, b = analog.simulate_batch(MODEL, exs, 2.0, initial=starts)
    assert "diverged" not in a.meta and a.t[-1] == pytest.approx(2.0)
    assert b.meta["diverged"]["reason"].startswith("a slosh mass passed the tank wall") and b.t[-1] < 1.0


def test_batch_input_errors_name_the_problem():
    with pytest.raises(ValueError, match=r"excitations\[1\] must be Harmonic, Chirp or Still to run in a batch"):
        analog.simulate_batch(MODEL, [Harmonic(0.001, 10.0), Prescribed(lambda t: 0.0)], 1.0)
    with pytest.raises(ValueError, match="the same number of entries"):
        analog.simulate_batch(MODEL, [Harmonic(0.001, 10.0)] * 2, 1.0, initial=["rest"] * 3)
    with pytest.raises(ValueError, match="threads must be an integer >= 1"):
        analog.simulate_batch(MODEL, Harmonic(0.001, 10.0), 1.0, threads=0)
    with pytest.raises(ValueError, match="share one pivot"):
        analog.simulate_batch(MODEL, [TankMotion(pivot=0.0), TankMotion(pivot=0.1)], 1.0)


def test_a_batch_split_over_an_executor_is_the_same_batch():
    exs = [Harmonic.from_ratio(MODEL, nu, 0.005) for nu in (0.9, 0.95, 1.0)]
    here = analog.simulate_batch(MODEL, exs, 2.0)
    import multiprocessing

    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        there = analog.simulate_batch(MODEL, exs, 2.0, executor=pool, chunks=2)
    for a, b in zip(here, there):
        np.testing.assert_array_equal(a.state, b.state)


@pytest.mark.slow
def test_a_sweep_is_the_same_in_either_engine_and_on_a_process_pool():
    model = MODEL.replace(gamma=0.05)  # settled well within the runs
    nu = np.linspace(0.85, 1.15, 6)
    ref = sweep.frequency_sweep(model, nu, 0.005, engine="reference", duration_periods=80, workers=1)
    mj = sweep.frequency_sweep(model, nu, 0.005, engine="mujoco", duration_periods=80)
    assert list(ref.regime) == list(mj.regime) == ["planar"] * 6
    assert _rel(mj.eta, ref.eta) <= 1e-6
    import multiprocessing

    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        far = sweep.frequency_sweep(model, nu, 0.005, engine="reference", duration_periods=80, executor=pool)
    np.testing.assert_array_equal(far.eta, ref.eta)


@pytest.mark.slow
def test_a_regime_map_on_a_dask_cluster_is_the_local_map():
    import distributed  # the [cluster] extra, which [test] includes

    nu = np.linspace(0.95, 1.06, 23)
    local = regime_map(MODEL, [0.003, 0.006], nu, workers=1)
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        far = regime_map(MODEL, [0.003, 0.006], nu, executor=client.get_executor())
    assert far.labels.tolist() == local.labels.tolist()
    assert far.edges == local.edges
