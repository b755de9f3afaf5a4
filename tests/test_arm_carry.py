"""scripts/arm_carry.py carrying the glass along a 3-D path: out, round the vertical and up.

One short run of the script's main path (``--turn 60 --lift 0.1``, two modes, 0.3 s of
settling) and its outputs: the JSON summary and the arm's log (``arm_log.npz``).  Measured
on it: the glass tilts by at most 2.0 mrad, the base ends 0.008° short of 60°, the glass
0.1 mm above the asked lift; the wrist sensor equals the payload's weight plus the rate of
its linear momentum (flange, glass and liquid: the sensor's subtree, its momentum
differenced at the run's 206 Hz with a fourth-order stencil) to 0.012 N of a peak 7.5 N
away from the minimum-jerk move's two jerk corners (0.025 N at them, where the momentum's
derivative has a kink that the stencil straddles).  That residual is neither the stencil's nor
the analog's: at a sample the sensor equals the sum of m (a − g) of MuJoCo's own forward pass to
1e-14, and the momentum's rate differs from it (holding the glass still with the liquid sloshing:
0.55 % of the dynamic force at the default 0.38 ms step, 1.43 % at 1 ms, first order in the step)
because the controller holds the motors' torques over each step: the payload's acceleration
jumps at every step, the sensor at a sample reads the side of the step just taken, and the
momentum's differenced rate is the mean of both sides (with the next step's torques the sensor
is off the other way, and the mean of the two readings is the rate to 2.4e-4 N: the last test).
The reference engine, under the arm's joint log (``RigidMotion.from_joint_log``), agrees with
the ride to the spline of the log.
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "arm_carry.py"
TURN, LIFT, DISTANCE, WAIT, MOVE = 60.0, 0.1, 0.5, 0.2, 0.8


def _script():
    spec = importlib.util.spec_from_file_location("arm_carry", SCRIPT)
    assert spec is not None and spec.loader is not None
    arm = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(arm)
    return arm


@pytest.fixture(scope="module")
def carried(tmp_path_factory):
    out = tmp_path_factory.mktemp("arm_carry")
    arm = _script()
    argv = ["--turn", str(TURN), "--lift", str(LIFT), "--settle", "0.3", "--modes", "2", "--out", str(out)]
    assert arm.main(argv) == 0
    summary = json.loads((out / "arm_carry.json").read_text())
    log = dict(np.load(out / "arm_log.npz"))
    return arm, out, summary, log


def test_the_glass_is_carried_out_round_and_up_and_stays_upright(carried):
    _, out, summary, log = carried
    move = summary["move"]
    # the base turned by the asked angle, the glass rose by the lift and went out by the distance
    assert move["turned_deg"] == pytest.approx(TURN, abs=0.05)
    assert move["lifted_m"] == pytest.approx(LIFT, abs=1e-3)
    assert move["travelled_m"] == pytest.approx(DISTANCE, abs=2e-3)
    # the glass turned with the base: it ends on the turret's line at the asked heading
    x, y, _ = log["glass_position"][-1]
    assert math.degrees(math.atan2(-x, y)) == pytest.approx(TURN, abs=0.05)
    assert log["q"][-1, 0] == pytest.approx(math.radians(TURN), abs=1e-3)
    # upright throughout: the tank axis within 5 mrad of the vertical (measured 2.0)
    tilt = np.arccos(np.clip(log["glass_axis"][:, 2], -1.0, 1.0))
    assert tilt.max() < 5e-3
    assert move["max_tilt_mrad"] == pytest.approx(tilt.max() * 1000.0, rel=1e-12)
    # the liquid sloshes in both horizontal axes of the glass: the turn drives its x too
    fy, fx, _ = summary["during_move"]["peak_liquid_force_yxup_N"]
    assert fy > 1.0 and fx > 1.0
    for name in ("arm_carry.png", "glass.npz", "arm_log.npz"):
        assert (out / name).stat().st_size > 0


def test_the_wrist_sensor_reads_the_weight_plus_m_a_of_what_it_carries(carried):
    _, _, _, log = carried
    t, p, mass = log["t"], log["payload_momentum"], float(log["payload_mass"])
    h = t[1] - t[0]
    assert np.allclose(np.diff(t), h, rtol=1e-9)
    dp = (-p[4:] + 8 * p[3:-1] - 8 * p[1:-3] + p[:-4]) / (12 * h)  # fourth order
    tt = t[2:-2]
    # the payload pushes on the hand with its weight and −m a (world axes, Z up)
    want = -(dp + np.array([0.0, 0.0, mass * 9.81]))
    err = np.abs(log["wrist_force"][2:-2] - want)
    peak = np.abs(dp).max()
    assert peak > 5.0  # a real move: the payload's m a peaks at 7.5 N
    corners = (np.abs(tt - WAIT) < 3.5 * h) | (np.abs(tt - WAIT - MOVE) < 3.5 * h)
    assert err[~corners].max() < 0.03, err[~corners].max(axis=0)  # measured 0.012 N: the torques' hold
    assert err.max() < 0.06, err.max(axis=0)  # measured 0.025 N, at the corners
    # at rest before the move it is the weight alone
    still = tt < WAIT - 3.5 * h
    np.testing.assert_allclose(
        log["wrist_force"][2:-2][still], np.tile([0.0, 0.0, -mass * 9.81], (still.sum(), 1)), atol=1e-6
    )


def test_the_reference_engine_under_the_joint_log_agrees_with_the_ride(carried):
    # The ride is the truth of what the arm did; the reference follows it through the spline of
    # the logged joints (206 Hz), so the slosh of both engines agrees to that spline's error:
    # measured 1.2e-5 of the peak slosh (0.43 µm of a 45 mm wave), the liquid's force to 0.024 N
    # of 5.7 N and its moment about the c.g. to 3.3e-5 N m of 0.055 (the force and moment follow
    # the spline's acceleration at once).  Along the planned path instead of the log the slosh
    # is 4.0e-2 off (1.5 mm of wave): the controller's tracking, which the log carries.
    import sloshsim

    _, _, summary, _ = carried
    check = summary["reference_under_the_joint_log"]
    liquid = sloshsim.LiquidModel.from_tank(sloshsim.CylindricalTank(radius=0.05, fill_height=0.1), n_modes=2)
    try:
        liquid.prepare(sloshsim.RigidMotion(roll=sloshsim.Harmonic(0.1, 1.0)))
    except ValueError as exc:  # a sloshsim whose reference engine predates RigidMotion: said so
        assert "RigidMotion" in str(exc)
        assert check == {"not_run": "the reference engine does not take RigidMotion yet"}
        pytest.fail("the reference engine does not take RigidMotion: no comparison of the ride")
    assert "not_run" not in check, check
    assert check["relative"] < 6e-5, check
    assert check["max_wave_difference_m"] < 2e-6, check
    assert check["max_force_difference_N"] < 0.1, check
    assert check["max_moment_difference_Nm"] < 1.5e-4, check
    assert check["planned_path_relative"] > 1e-2 > 100 * check["relative"], check


def test_plan_refuses_a_turn_or_a_lift_and_the_reach_is_checked_along_the_path(tmp_path, capsys):
    arm = _script()
    assert arm.main(["--plan", "--turn", "30", "--out", str(tmp_path)]) == 2
    assert "--plan plans the move along the reach only" in capsys.readouterr().err
    # 0.5 m out and 0.55 m up: the end lies 0.78 m from the shoulder, beyond its 0.75 m
    assert arm.main(["--lift", "0.55", "--out", str(tmp_path)]) == 2
    assert "within the arm's reach" in capsys.readouterr().err


def test_the_inverse_kinematics_puts_the_mount_where_asked_turned_and_level():
    import mujoco

    from sloshsim.assets import mjcf_path

    arm = _script()
    model = mujoco.MjModel.from_xml_path(str(mjcf_path("arm.xml")))
    data = mujoco.MjData(model)
    mount = model.site("mount").id
    for turn, (r, z) in ((0.0, (0.22, 0.45)), (1.0, (0.72, 0.55)), (-2.5, (0.4, 0.3))):
        data.qpos[:] = arm.ik((r, z), turn)
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(data.site_xpos[mount], [-r * math.sin(turn), r * math.cos(turn), z], atol=1e-12)
        c, s = math.cos(turn), math.sin(turn)
        np.testing.assert_allclose(data.site_xmat[mount].reshape(3, 3), [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-12)


def test_the_wrist_residual_is_the_controllers_hold_over_a_step():
    # Why the sensor and the payload's momentum rate differ by 1-2 % of the dynamic force (the
    # residual above): the controller sets the motors' torques once per step, before it, and
    # holds them over it (as a digital controller does), so the arm's acceleration, and the
    # payload's with it, jumps at every step by the change of the torques.  The momentum is
    # continuous; its rate, differenced over many steps, is the mean of the two sides of the
    # jumps.  The sensor at a sample reads one side: the torques of the step just taken (the
    # forward pass of the sampled state).  With the torques the next step applies it reads the
    # other side, off by as much the other way, and the mean of the two is the momentum's rate.
    # Measured at a 1 ms step while the glass is held and the liquid sloshes: either side
    # 1.43 % of the dynamic force (0.018 N of 1.26 N; 0.55 % at the default 0.38 ms step, 0.36 %
    # at 0.25 ms: first order in the step), the mean 2.4e-4 N, there and during the move away
    # from its two jerk corners (which the stencil straddles).
    import argparse

    import mujoco

    import sloshsim
    from sloshsim import analog, assets

    arm = _script()
    args = argparse.Namespace(
        radius=0.05, fill_height=0.1, modes=2, gamma=0.01, sphere_damping=0.0, glass_mass=0.15, distance=DISTANCE,
        turn=TURN, lift=LIFT, move_time=MOVE, wait=WAIT, settle=0.3, bandwidth=60.0, path=None,
    )  # fmt: skip
    tank = sloshsim.CylindricalTank(radius=args.radius, fill_height=args.fill_height)
    liquid = sloshsim.LiquidModel.from_tank(tank, n_modes=args.modes, gamma=args.gamma)
    mount = analog.Mount(liquid, "glass_", target="mount", tank=tank, tank_mass=args.glass_mass)
    sim = analog.build_many([mount], vehicle=assets.mjcf_path("arm.xml"), timestep=1e-3)
    control, start = arm.controller_for(sim, args)
    fs = sim.model.sensor("wrist_force").adr[0]
    tool = sim.model.body("tool").id
    mass = float(sim.model.body_subtreemass[tool])

    def observe(m, d):
        R = d.xmat[tool].reshape(3, 3)
        held = R @ -d.sensordata[fs : fs + 3]  # the payload on the hand, world axes
        mujoco.mj_subtreeVel(m, d)
        p = mass * d.subtree_linvel[tool]
        ctrl = d.ctrl.copy()
        control(m, d)  # the torques of the next step, from this state
        mujoco.mj_forward(m, d)
        ahead = R @ -d.sensordata[fs : fs + 3]
        d.ctrl[:] = ctrl
        mujoco.mj_forward(m, d)
        return np.concatenate([held, ahead, p])

    duration = WAIT + MOVE + args.settle
    t = np.linspace(0.0, duration, int(math.ceil(duration / 0.005)) + 1)
    sim.run_all(duration, t_eval=t, initial="rest", controller=control, observe=observe, prepare=start)
    ob = sim.observed
    held, ahead, p = ob[2:-2, 0:3], ob[2:-2, 3:6], ob[:, 6:9]
    h = t[1] - t[0]
    dp = (-p[4:] + 8 * p[3:-1] - 8 * p[1:-3] + p[:-4]) / (12 * h)
    tt = t[2:-2]
    want = -(dp + np.array([0.0, 0.0, mass * 9.81]))
    hold = tt > WAIT + MOVE + 0.05
    corners = (np.abs(tt - WAIT) < 3.5 * h) | (np.abs(tt - WAIT - MOVE) < 3.5 * h)
    dynamic = np.abs(dp[hold]).max()
    assert dynamic > 0.5  # the liquid sloshes: 1.26 N
    for side in (held, ahead):
        err = np.abs(side - want)[hold].max()
        assert 0.007 < err / dynamic < 0.03, err / dynamic  # measured 1.43 % and 1.42 %
    # ... opposite: their mean is the momentum's rate.
    mean = np.abs(0.5 * (held + ahead) - want)
    assert mean[~corners].max() < 1e-3, mean[~corners].max()  # measured 2.4e-4 N
