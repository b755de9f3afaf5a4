"""The analog's fast paths give what the slow ones give.

* A run with the compiled physics takes its samples in C (``sloshsim_run``); the
  same run sampled in Python (an ``observe`` hook forces the Python loop) must be
  the same to the bit, and so must a batch's members on threads.
* Piecewise-polynomial motions (planned moves, measured paths, several tanks of
  them) run in the compiled plugin; the Python callback is the reference.  Their
  tables evaluate, in Python, to the bit what the path's own functions give.
* The Python dispatcher is installed only for a model a Python handler serves.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sloshsim import BauerModel, Chirp, CylindricalTank, Harmonic, Prescribed, TankMotion, _passive, analog
from sloshsim._motionfn import scalar_motion
from sloshsim.analog import _config, _native
from sloshsim.calibrate import tank_acceleration
from sloshsim.errors import SloshDivergence
from sloshsim.plan import Move, min_jerk, shaper

TANK = CylindricalTank(radius=0.15, fill_height=0.3)
MODEL = BauerModel.from_tank(TANK, alpha=2.0 / 3.0, gamma=0.01, C=1.8)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def _move(distance=0.2, duration=1.2):
    return Move.from_path(min_jerk(distance, duration), method="min-jerk")


def test_samples_taken_in_c_are_the_python_loops_to_the_bit():
    ex = Harmonic.from_ratio(MODEL, 1.005, 0.005)
    sim = analog.build(MODEL, ex, tank=TANK, callback="compiled")
    fast = sim.run(6 * ex.period, initial="swirl+")
    rec = sim.record
    slow = sim.run_all(6 * ex.period, initial="swirl+", observe=lambda m, d: [d.time])[""]
    for name in ("state", "force", "vertical"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name))
    np.testing.assert_array_equal(rec.multiplier, sim.record.multiplier)
    np.testing.assert_array_equal(rec.drive_force, sim.record.drive_force)
    # Uneven output times, one of them closer than a step.
    t = np.array([0.0, 1e-4, 0.05, 0.31, 0.3101, 0.9])
    a = sim.run(0.9, t_eval=t, initial="perturbed")
    b = sim.run_all(0.9, t_eval=t, initial="perturbed", observe=lambda m, d: [0.0])[""]
    np.testing.assert_array_equal(a.state, b.state)


def test_the_wall_stops_a_run_sampled_in_c_where_python_stops_it():
    sim = analog.build(MODEL, Harmonic.from_ratio(MODEL, 1.0, 0.005), tank=TANK, callback="compiled")
    start = [0.0, 0.0, 4.0 * MODEL.omega, 0.0]  # hits the wall at once
    errs = []
    for observe in (None, lambda m, d: [0.0]):
        with pytest.raises(SloshDivergence) as info:
            sim.run_all(2.0, initial=start, observe=observe)
        errs.append(info.value)
    a, b = (e.trajectories[""] for e in errs)
    assert "passed the tank wall" in str(errs[0]) and str(errs[0]) == str(errs[1])
    assert len(a.t) == len(b.t) and 0 < len(a.t) and a.t[-1] < 1.0
    np.testing.assert_array_equal(a.state, b.state)


def test_the_dispatcher_is_installed_only_for_a_python_handler(monkeypatch):
    seen = []
    real = _passive.installed

    def spy():
        seen.append(True)
        return real()

    monkeypatch.setattr(_passive, "installed", spy)
    ex = Harmonic(0.001, 10.0)
    # The plugin serves everything: a harmonic, a planned move (auto), a tank on a vehicle, a
    # controller's loop and single steps: the dispatcher is never installed.
    analog.build(MODEL, ex, callback="compiled").run(0.2)
    moving = analog.build(MODEL, _move())
    assert moving.callback == "compiled"
    moving.run(0.2)
    moving.run_all(0.2, controller=lambda m, d: None)
    moving.step(3)
    cart = """<mujoco><worldbody><body name="cart"><joint name="cart_y" type="slide" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="30" diaginertia="1 1 1"/></body></worldbody></mujoco>"""
    analog.build_many([analog.Mount(MODEL, "t_", target="cart", tank=TANK)], vehicle=cart).run_all(0.2)
    assert not seen and mujoco.get_mjcb_passive() is None
    # A Python handler serves the model (asked for, or a user's own function under auto): it is.
    analog.build(MODEL, ex, callback="python").run(0.2)
    assert len(seen) == 1
    own = analog.build(MODEL, Prescribed(lambda t: 0.0, disp=lambda t: 0.0, vel=lambda t: 0.0))
    assert own.callback == "python"
    own.run(0.2)
    own.step()
    assert len(seen) == 3 and mujoco.get_mjcb_passive() is None


def test_piecewise_tables_evaluate_as_the_paths_own_functions():
    move = _move()
    tabs = _config.piecewise_tables(move)
    assert tabs is not None
    t = np.concatenate([np.linspace(-0.1, 1.3, 301), move.path.ppoly.x])  # the ends exactly too
    for tab, fn in zip(tabs, (move.disp, move.vel, move.accel)):
        assert [tab(float(s)) for s in t] == [fn(float(s)) for s in t]
    # A measured path (the calibration's quintic smoothing spline): 0 outside, closed ends.
    ts = np.linspace(0.0, 2.0, 201)
    measured = tank_acceleration(ts, 0.05 * np.sin(3.0 * ts) ** 2, noise=1e-5).excitation(20.0)
    tabs = _config.piecewise_tables(measured)
    assert tabs is not None and all(tb.closed for tb in tabs)
    t = np.concatenate([np.linspace(-0.1, 2.1, 301), tabs[0].breaks])
    for tab, fn in zip(tabs, (measured.disp, measured.vel, measured.accel)):
        assert [tab(float(s)) for s in t] == [fn(float(s)) for s in t]
    # A user's own function is not a table: it stays on the Python callback.
    assert _config.piecewise_tables(Prescribed(lambda s: 0.0, disp=lambda s: 0.0, vel=lambda s: 0.0)) is None
    assert analog.build(MODEL, Prescribed(math.sin)).callback == "python"


def test_a_planned_move_runs_compiled_as_on_the_python_callback():
    move = _move()
    runs = []
    for cb in ("python", "compiled"):
        sim = analog.build(MODEL, move, tank=TANK, callback=cb)
        assert sim.callback == cb
        runs.append((sim.run(2.5, initial="perturbed"), sim.record))
    (a, ra), (b, rb) = runs
    assert analog.build(MODEL, move).callback == "compiled"  # auto
    assert _rel(b.state, a.state) <= 5e-14
    assert _rel(b.force, a.force) <= 5e-14
    assert _rel(rb.drive_force, ra.drive_force) <= 5e-14
    # The tank followed the path (the drive row), past its end too.
    np.testing.assert_allclose(b.tank, move.path.displacement(b.t), atol=1e-9 * 0.2)


def test_a_measured_path_and_two_tanks_of_moves_run_compiled_as_on_python():
    ts = np.linspace(0.0, 1.5, 151)
    measured = tank_acceleration(ts, 0.02 * np.sin(4.0 * ts) ** 2, noise=1e-5).excitation(20.0)
    mounts = [
        analog.Mount(MODEL, "a_", excitation=_move(0.1, 1.0), tank=TANK),
        analog.Mount(MODEL, "b_", excitation=measured, tank=TANK, pos=(1.0, 0.0, 0.0)),
        analog.Mount(
            MODEL,
            "c_",
            excitation=TankMotion(lateral=_move(0.05, 0.8), pitch=Harmonic(0.01, 9.0)),
            tank=TANK,
            pos=(2.0, 0.0, 0.0),
        ),
    ]
    out = []
    for cb in ("python", "compiled"):
        sim = analog.build_many(mounts, callback=cb)
        assert sim.callback == cb
        out.append(sim.run_all(1.8, initial="perturbed"))
    for prefix in ("a_", "b_", "c_"):
        assert _rel(out[1][prefix].modes, out[0][prefix].modes) <= 5e-14
        assert _rel(out[1][prefix].force, out[0][prefix].force) <= 5e-14


def test_a_batch_of_planned_moves_is_its_members_run_one_by_one():
    moves = [_move(0.1 + 0.05 * i, 0.9 + 0.2 * i) for i in range(3)]
    mixed = [*moves, Harmonic.from_ratio(MODEL, 0.9, 0.005)]
    batch = analog.simulate_batch(MODEL, mixed, 2.0, threads=2, tank=TANK, initial="perturbed")
    for ex, tr in zip(mixed, batch):
        one = analog.simulate(MODEL, ex, 2.0, t_eval=tr.t, tank=TANK, timestep=tr.meta["timestep"], initial="perturbed")
        np.testing.assert_array_equal(tr.state, one.state)
        np.testing.assert_array_equal(tr.force, one.force)
    with pytest.raises(ValueError, match=r"excitations\[0\] must be Harmonic, Chirp or Still to run in a batch"):
        analog.simulate_batch(MODEL, [Prescribed(math.sin)], 1.0)


def _drive_motions(sim):
    """Per drive of a compiled model: (its row's excitation, the plugin's motion as a function of t)."""
    return [
        (dc.excitation, lambda t, j=j: _native.motion_at(sim.model, sim.data, j, t))
        for j, dc in enumerate(sim._config.drives)
    ]


def test_the_plugin_prescribes_each_motion_to_the_bit_as_the_python_callback():
    # What the compiled physics makes a drive follow (x, ẋ, ẍ at a stage time, from its state and
    # its tables parsed from the model's text) is scalar_motion's, the Python callback's, bit for
    # bit: at many times, at every break and just beside it, before the start and after the end.
    ts = np.linspace(0.0, 1.5, 151)
    measured = tank_acceleration(ts, 0.02 * np.sin(4.0 * ts) ** 2, noise=1e-5).excitation(20.0)
    shaped = shaper(MODEL, "zvd").apply(min_jerk(0.2, 1.0))  # five pieces
    chirp = Chirp(0.005 * MODEL.radius, 0.9 * MODEL.omega, 1.1 * MODEL.omega, 1.5)
    cases = [
        shaped,
        _move(),
        measured,
        Harmonic.from_ratio(MODEL, 0.9, 0.005),
        chirp,
        TankMotion(lateral=shaped, pitch=Harmonic(0.01, 9.0)),
        TankMotion(lateral=chirp, pitch=_move(0.02, 0.7)),
    ]
    for ex in cases:
        sim = analog.build(MODEL, ex, tank=TANK, callback="compiled")
        drives = _drive_motions(sim)
        assert len(drives) == (2 if isinstance(ex, TankMotion) else 1)
        for own, plugin in drives:
            breaks = [b for tab in (_config.piecewise_tables(own) or ()) for b in tab.breaks]
            t = [float(s) for s in np.linspace(-0.2, 3.0, 1601)]
            t += [b + d for b in breaks for d in (-1e-12, 0.0, 1e-12)]
            python = scalar_motion(own)
            assert [plugin(s) for s in t] == [python(s) for s in t], type(own).__name__


def test_each_member_of_a_batch_of_moves_follows_its_own_tables_to_the_bit():
    # A batch's one model carries every member's tables; a member's state picks its own.
    moves = [shaper(MODEL, "zvd").apply(min_jerk(0.1 + 0.05 * i, 0.8 + 0.3 * i)) for i in range(3)]
    sim = analog.build(MODEL, moves[0], tank=TANK, callback="compiled")
    sim._carry(moves)
    t = [float(s) for s in np.linspace(-0.1, 2.5, 521)]
    for mv in moves:
        sim.data.plugin_state[:] = sim._config.state({sim.index[0].slide_row: mv})
        assert [_native.motion_at(sim.model, sim.data, 0, s) for s in t] == [scalar_motion(mv)(s) for s in t]


def test_a_configurations_tables_are_built_once_and_rebuilt_in_a_copy():
    import copy
    import pickle

    moves = [_move(0.1, 0.9 + 0.1 * i) for i in range(3)]
    sim = analog.build(MODEL, moves[0], tank=TANK, callback="compiled")
    sim._carry(moves)
    cfg = sim._config
    assert cfg._tables is cfg._tables  # cached: a batch asks for every member's state
    for other in (pickle.loads(pickle.dumps(cfg)), copy.deepcopy(cfg)):
        # Its motions are new objects (new ids): the copy's tables are its own, the same numbers.
        assert "_tables" not in other.__dict__
        assert other.tables()[0] == cfg.tables()[0] and other.state() == cfg.state()
        assert other.attributes() == cfg.attributes()


_ROCKING_CART = """<mujoco><worldbody><body name="cart" pos="0 0 0.2">
  <joint name="cart_y" type="slide" axis="0 1 0"/><joint name="cart_roll" type="hinge" axis="1 0 0" stiffness="400"/>
  <inertial pos="0 0 -0.05" mass="30" diaginertia="1 1 1"/></body></worldbody></mujoco>"""


def test_a_tank_on_a_vehicle_is_sampled_in_c_as_in_python_to_the_bit():
    # A free tank's pose (the vehicle's displacement and tilt) comes from body poses C copies at
    # every sample; the Python loop (forced by an observe hook) reads them itself.
    big = BauerModel.from_tank(CylindricalTank(0.2, 0.3), C=2.0, gamma=0.01)
    mounts = [
        analog.Mount(MODEL, "a_", target="cart", tank=TANK, pos=(0.0, 0.1, 0.0)),
        analog.Mount(big, "b_", excitation=Harmonic.from_ratio(big, 0.9, 0.005), pos=(2.0, 0.0, 0.0)),
        analog.Mount(MODEL, "c_", target="cart", tank=TANK, pos=(0.0, -0.2, 0.0)),
    ]
    sim = analog.build_many(mounts, vehicle=_ROCKING_CART, callback="compiled")
    assert sim.callback == "compiled"

    def push(m, d):
        d.qvel[m.joint("cart_y").dofadr[0]] = 0.05
        d.qvel[m.joint("cart_roll").dofadr[0]] = 0.1

    start = {"a_": "perturbed", "b_": "perturbed", "c_": "swirl+"}
    fast = sim.run_all(2.0, initial=start, prepare=push)
    slow = sim.run_all(2.0, initial=start, prepare=push, observe=lambda m, d: [d.time])
    for prefix in ("a_", "b_", "c_"):
        for name in ("state", "force", "vertical", "tank", "pitch"):
            np.testing.assert_array_equal(getattr(fast[prefix], name), getattr(slow[prefix], name))
    assert np.ptp(fast["a_"].tank) > 1e-3 and np.ptp(fast["c_"].pitch) > 1e-2  # the vehicle moved and rocked
