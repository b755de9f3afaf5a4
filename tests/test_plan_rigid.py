"""Planning under any rigid motion (sloshsim.plan, kind "rigid"): the drive map against the planar kind
and the gimbal, sensitivities against finite differences, the 3-D move with a turn in both engines, the lean."""

import math

import numpy as np
import pytest

import sloshsim
from sloshsim import plan
from sloshsim.plan._optimize import Problem
from sloshsim.plan._rest import AT_REST
from sloshsim.plan._rigid import drive, drive_jacobian, lean_angles
from sloshsim.rigid import body_kinematics_from_angles

TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
MODEL = sloshsim.BauerModel.from_tank(TANK, gamma=0.01)
G = MODEL.gravity


def _septic(D, T):
    """The rest-to-rest septic D (35u⁴ − 84u⁵ + 70u⁶ − 20u⁷), u = t/T: rate, acceleration and jerk zero at both ends."""
    from scipy.interpolate import PPoly

    c = np.array([-20.0, 70.0, -84.0, 35.0, 0.0, 0.0, 0.0, 0.0]) * D / T ** np.arange(7, -1, -1)
    return plan.Path(PPoly(c[:, None], [0.0, T]))


def _x(prob, rng, T=0.9, spread=0.3):
    x = np.concatenate(prob.min_jerk_coefficients())
    return np.append(x + spread * rng.normal(size=x.size), T)


def test_pure_translation_shoots_as_the_planar_kind_to_round_off():
    # The same parameters through both kinds: the rigid kind's drive f = (ẍ, ÿ, g), Ω = Ω̇ = 0 in the
    # generated equations against the planar kind's forcing −(ÿ, ẍ)/a: states and sensitivities agree.
    liquid = sloshsim.LiquidModel.from_tank(TANK, n_modes=2, gamma=0.01).with_modes(drag=0.4)
    target = np.array([0.3, -0.2])
    planar = Problem(liquid, liquid.modes, "planar", target, M=12, n=100)
    rigid = Problem(liquid, liquid.modes, "rigid", target, M=12, n=100)
    x = _x(planar, np.random.default_rng(1))
    Xp, Sp = planar.evaluate(x, None)
    Xr, Sr = rigid.evaluate(x, None)
    assert np.max(np.abs(Xp[..., 0])) > 0.2  # nonlinear range
    assert np.max(np.abs(Xr - Xp)) < 1e-13 * np.max(np.abs(Xp))  # measured 2e-15
    assert np.max(np.abs(Sr - Sp)) < 1e-12 * np.max(np.abs(Sp))  # measured 1e-14
    # The drive itself: f is the acceleration plus gravity, its Jacobian the identity on p̈.
    T, U, dU = rigid.inputs(x, None)
    _, Up, dUp = planar.inputs(x, None)
    a = liquid.radius
    assert np.array_equal(U[:, 3:], np.zeros_like(U[:, 3:])) and np.all(U[:, 2] == G)
    assert np.max(np.abs(-U[:, [1, 0]] / a - Up)) < 1e-14 * np.max(np.abs(Up))
    assert np.max(np.abs(-dU[:, [1, 0]] / a - dUp)) < 1e-14 * np.max(np.abs(dUp))


def test_drive_is_the_gimbals_kinematics_and_the_lean_cancels_the_lateral_force():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(20, 12))
    u = drive(q, G, True)
    phi, chi = lean_angles(q, G)
    angles = np.column_stack([q[:, 9], q[:, 10], q[:, 11], *phi, *chi])
    R, W, Wd = body_kinematics_from_angles(angles)
    assert np.max(np.abs(u[:, 3:6] - W)) < 1e-14 and np.max(np.abs(u[:, 6:] - Wd)) < 1e-13
    acc = q[:, :3] + [0.0, 0.0, G]
    assert np.max(np.abs(u[:, :3] - np.einsum("nji,nj->ni", R, acc))) < 1e-13
    # Leaning, the specific force is along the tank axis: (0, 0, |p̈ + g e_Z|).
    assert np.max(np.abs(u[:, :2])) < 1e-14 * G
    assert np.max(np.abs(u[:, 2] - np.linalg.norm(acc, axis=1))) < 1e-14 * G
    # Complex-step Jacobian against central differences.
    u0, du = drive_jacobian(q, G, True)
    h = 1e-6
    for j in range(12):
        e = np.zeros(12)
        e[j] = h
        fd = (drive(q + e, G, True) - drive(q - e, G, True)) / (2 * h)
        assert np.max(np.abs(fd - du[..., j])) < 1.5e-8 * max(1.0, np.max(np.abs(fd)))  # measured 1.5e-9


def test_lean_angle_rates_are_the_time_derivatives_of_the_angles():
    # A given path leaned: the RigidMove's pitch and yaw rates and accelerations (jets from jerk and
    # snap) against central differences of its angles.
    path_y, path_x = _septic(0.4, 1.0), _septic(-0.2, 1.0)
    move = plan.lean(x=path_x, y=path_y, turn=plan.min_jerk(1.0, 1.0), pivot=0.05)
    t = np.linspace(0.05, 0.95, 37)
    h = 1e-5
    for name in ("pitch", "yaw"):
        comp = move.component(name)
        a0, ap, am = (np.asarray(comp.displacement(s)) for s in (t, t + h, t - h))
        rate = (ap - am) / (2 * h)
        acc = (ap - 2 * a0 + am) / h**2
        assert np.max(np.abs(rate - comp.velocity(t))) < 3e-8 * np.max(np.abs(rate))  # measured 4e-9
        assert np.max(np.abs(acc - comp.acceleration(t))) < 6e-5 * np.max(np.abs(acc))  # measured 6e-6
    # The lean puts the axis along the apparent gravity at every sample.
    k = move.body_kinematics(t, gravity=G)
    f = k["specific_force"]
    assert np.max(np.abs(f[:, :2])) < 1e-13 * G


@pytest.mark.parametrize(("lean", "drag"), [(False, 0.0), (True, 0.4)])
def test_rigid_sensitivities_are_the_derivatives_of_its_solution(lean, drag):
    liquid = sloshsim.LiquidModel.from_tank(TANK, n_modes=2, gamma=0.01)
    if drag:
        liquid = liquid.with_modes(drag=drag)
    prob = Problem(
        liquid, liquid.modes, "rigid", np.array([0.3, -0.2, 0.1]), M=8, n=60, turn=1.2, lean=lean, pivot=0.04
    )
    x = _x(prob, np.random.default_rng(2), spread=0.2)
    X, S = prob.evaluate(x, None)
    assert np.max(np.abs(X[..., :2])) > 0.05  # measured 0.06 leaning (the lean cancels most forcing), 0.2 not
    h = 1e-6
    worst = 0.0
    for p in range(len(x)):
        step = np.zeros_like(x)
        step[p] = h
        fd = (prob.evaluate(x + step, None)[0] - prob.evaluate(x - step, None)[0]) / (2 * h)
        worst = max(worst, float(np.max(np.abs(fd - S[..., p])) / np.max(np.abs(fd))))
    assert worst < 2e-7  # the central difference's own error


def test_a_lift_and_no_turn_of_a_move_in_the_plane_is_the_planar_plan():
    # (dy, dx, 0) with turn 0 plans no vertical axis and no turn: the same problem as the planar kind's
    # through the rigid equations; SLSQP's iterates differ by round-off, its answers to its tolerance.
    target = [0.4, 0.3]
    pl = plan.rest_to_rest(MODEL, target, max_velocity=1.2, max_acceleration=4.0)
    rg = plan.rest_to_rest(MODEL, [*target, 0.0], max_velocity=1.2, max_acceleration=4.0, turn=0.0)
    assert isinstance(rg, plan.RigidMove) and rg.paths[2] is None and rg.paths[3] is None
    assert rg.duration == pytest.approx(pl.duration, rel=1e-12)  # measured 4e-14
    t = np.linspace(0.0, pl.duration, 101)
    for a, b in ((pl.lateral.path, rg.paths[1]), (pl.cross.path, rg.paths[0])):
        assert np.max(np.abs(a.acceleration(t) - b.acceleration(t))) < 1e-9 * 4.0  # measured 1e-11 m/s²
    assert rg.predicted["residual_wave_m"] == pytest.approx(pl.predicted["residual_wave_m"], rel=1e-6)


def test_3d_move_with_a_quarter_turn_and_a_lift_in_both_engines():
    # Two modes, a lift of 0.2 m (the effective gravity changes) and a 90° turn about the tank axis
    # (the modes' frame turns under them) in 1 s: the residual at rest in both engines.
    liquid = sloshsim.LiquidModel.from_tank(TANK, n_modes=2, gamma=0.01)
    target = np.array([0.4, 0.3, 0.2])
    move = plan.rest_to_rest(liquid, target, duration=1.0, max_velocity=1.2, max_acceleration=4.0, turn=math.pi / 2)
    T = move.duration
    assert T == pytest.approx(1.0, rel=1e-12)
    x, y, z, turn = move.paths
    for p, d in zip((y, x, z), target):
        assert p is not None and p.y(T) == pytest.approx(d, abs=1e-15) and p.ydot(T) == 0.0
        assert p.peak_acceleration <= 4.0 and p.peak_velocity <= 1.2
    assert turn is not None and turn.y(T) == pytest.approx(math.pi / 2, abs=1e-15)
    ref = plan.simulate(liquid, move, engine="reference")
    mj = plan.simulate(liquid, move, engine="mujoco", t_eval=ref.t)
    scale = np.max(np.abs(ref.modes[:, :, :2]))
    assert np.max(np.abs(ref.modes[:, :, :2] - mj.modes[:, :, :2])) < 2e-5 * scale  # measured 2.0e-6
    assert np.max(np.abs(ref.zeta)) > 0.1  # the turn and the cross axis slosh ζ too (measured 0.24)
    for run in (ref, mj):
        got = plan.measure(run, T, liquid)
        # measured 1.1e-7 and 1.7e-7 m of a 5.8e-2 m peak
        assert got["residual_wave_m"] < AT_REST * got["peak_wave_m"]


def test_bad_input_is_refused_naming_the_parameter():
    path = plan.min_jerk(1.0, 1.0)
    cases = [
        (dict(distance=[0.1, 0.2, 0.3, 0.4]), "distance"),
        (dict(distance=[0.1, 0.2, 0.3], turn=math.nan), "turn"),
        (dict(distance=[0.1, 0.2, 0.3], turn="90"), "turn"),
        (dict(distance=0.3, turn=1.0, tilt=True), "tilt must be False"),
        (dict(distance=0.3, lean=True, tilt=True), "tilt must be False"),
        (dict(distance=0.3, lean=True, max_tilt=0.0, duration=1.0), "max_tilt"),
        (dict(distance=0.3, lean=True, max_tilt=2.0, duration=1.0), "max_tilt"),
        (dict(distance=0.3, lean=True, max_tilt=1e-3, duration=1.0), "max_tilt"),
        (dict(distance=0.3, lean="yes", duration=1.0), "lean"),
        (dict(distance=0.3, turn=path, duration=2.0), "duration must be the turn Path's"),
        (dict(distance=[0.1, 0.2, 0.3], duration=1.0, pivot=math.inf), "pivot"),
        (dict(distance=[0.1, 0.2, 0.3], duration=1.0, pivot=2e4), "pivot"),
        (dict(distance=0.3, duration=1.0, max_tilt=0.1), "max_tilt"),
    ]
    for kw, match in cases:
        d = kw.pop("distance")
        with pytest.raises(ValueError, match=match) as err:
            plan.rest_to_rest(MODEL, d, **kw)
        assert "\n" not in str(err.value)
    with pytest.raises(ValueError, match="y must have zero jerk at both ends"):
        plan.lean(plan.min_jerk(0.4, 0.3))
    with pytest.raises(ValueError, match="max_tilt must be at least"):
        plan.lean(_septic(0.4, 0.6), max_tilt=0.01)
    with pytest.raises(ValueError, match="motion must give a translation"):
        plan.lean(turn=path)


def test_leaning_planned_move_in_both_engines():
    # A 3-D move with a quarter turn and a lift, leaned into the apparent gravity (pivot at the c.g.),
    # against the same paths not leaned: the lean is inside the shooting, so the residual stays zero.
    kw = dict(duration=1.8, max_acceleration=1.0, turn=math.pi / 2)
    move = plan.rest_to_rest(MODEL, [0.4, 0.3, 0.2], lean=True, **kw)
    assert move.leaning and move.info["peak_lean_rad"] <= sloshsim.motion.PITCH_WARNING  # measured 0.111
    assert plan.peak_lean(move) == pytest.approx(move.info["peak_lean_rad"])
    T = move.duration
    t = np.linspace(0.0, T, 301)
    f = move.body_kinematics(t, gravity=G)["specific_force"]
    assert np.max(np.abs(f[:, :2])) < 1e-12 * G  # the tank feels no lateral force
    # Starts and ends at rest, leaning upright: the path's jerk and snap vanish at the ends, so the
    # lean's rate and its angular acceleration are zero there.
    for name in ("pitch", "yaw"):
        comp = move.component(name)
        assert abs(comp.displacement(0.0)) < 1e-15 and abs(comp.velocity(T)) < 1e-12
        assert abs(comp.acceleration(1e-9)) < 1e-6 and abs(comp.acceleration(T - 1e-9)) < 1e-6
    upright = plan.RigidMove.from_paths(*move.paths).predict(MODEL)
    ref = move.predicted
    assert ref["residual_wave_m"] < AT_REST * ref["peak_wave_m"]  # measured 7.7e-10 m of 6.5e-4 m
    # The lean cuts the peak wave 36-fold (measured 6.48e-4 m against 2.34e-2 m) on the same path.
    assert ref["peak_wave_m"] < upright.predicted["peak_wave_m"] / 30
    assert upright.predicted["residual_wave_m"] > 1e-4  # 3.4e-4 m: the path was planned for the leaning tank
    mj = move.predict(MODEL, engine="mujoco")
    # MuJoCo's fixed step does not land on the knots, where the lean's angular acceleration has a kink
    # (the snap's): measured η 4.1e-7 from the reference's and a residual of 1.1e-7 m.  (With the snap
    # free at the ends Ω̇ stepped there — 44 rad/s² — and these were 3.3e-4 and 1.0e-4 m.)
    assert np.max(np.abs(mj.run.modes[:, :, :2] - move.run.modes[:, :, :2])) < 4e-6
    assert mj.predicted["residual_wave_m"] < 1e-6
    assert mj.predicted["peak_wave_m"] < upright.predicted["peak_wave_m"] / 30


def test_a_given_turn_path_fixes_the_duration():
    turn = plan.min_jerk(math.pi / 2, 1.5)
    move = plan.rest_to_rest(MODEL, [0.4, 0.3], turn=turn, max_acceleration=1.0)
    assert move.duration == 1.5 and move.paths[3] is turn
    t = np.linspace(0.0, 1.5, 31)
    assert np.max(np.abs(move.roll.displacement(t) - turn.displacement(t))) < 1e-14  # Horner against PPoly: 2e-15
    p = move.predicted
    assert p["residual_wave_m"] < AT_REST * p["peak_wave_m"]  # measured 2.8e-8 m of 2.9e-2 m


def test_cli_plan_with_a_lift_a_turn_and_the_lean(tmp_path, capsys):
    import json

    from sloshsim import cli

    out = tmp_path / "move.csv"
    argv = ["plan", "--distance", "0.3", "--lift", "0.1", "--turn", "1.5", "--lean", "--duration", "1.5"]
    code = cli.main([*argv, "--max-acceleration", "1", "--rate", "200", "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    result = json.loads(captured.out)
    header = out.read_text().splitlines()[0].split(",")
    assert header[:4] == ["t_s", "x_m", "vx_m_s", "ax_m_s2"] and header[-3] == "roll_rad" and len(header) == 19
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data[-1, 0] == pytest.approx(1.5) and data[-1, 4] == pytest.approx(0.3, abs=1e-15)
    assert data[-1, 7] == pytest.approx(0.1, abs=1e-15) and data[-1, 16] == pytest.approx(1.5, abs=1e-15)
    assert np.max(np.abs(data[:, 10])) > 0.01  # it leans
    assert result["method"] == "optimized+lean" and result["planner"]["kind"] == "rigid"
    assert result["predicted"]["residual_wave_m"] < AT_REST * result["predicted"]["peak_wave_m"]
    assert cli.main(["plan", "--distance", "0.3", "--lean", "--shaper", "zvd", "--out", str(out)]) == 2
    assert "--lean" in capsys.readouterr().err


def test_a_rigid_move_plots_and_writes_its_dict(tmp_path):
    import json

    move = plan.lean(x=_septic(-0.2, 1.0), y=_septic(0.3, 1.0), turn=plan.min_jerk(1.0, 1.0)).predict(MODEL)
    assert move.duration == 1.0 and np.allclose(move.distance, [0.3, -0.2, 0.0]) and move.turn == 1.0
    fig = move.plot(tmp_path / "m.png")
    assert (tmp_path / "m.png").stat().st_size > 0 and len(fig.axes) == 3
    d = json.loads(json.dumps(move.to_dict()))
    assert d["type"] == "RigidMove" and d["lean"] and d["predicted"]["engine"] == "reference"
    # The translations and the turn are tables; the lean's angles are functions of them.
    rebuilt = sloshsim.RigidMotion.from_dict({k: d[k] for k in ("x", "y", "z", "roll", "pivot")})
    assert rebuilt is not None and rebuilt.roll.displacement(1.0) == pytest.approx(1.0, abs=1e-15)


def test_leaning_about_the_masss_height_leaves_it_unforced():
    # With f along the axis, what forces a mode is (H − z_P) Ω̇ and (H − z_P) Ω Ω: a pivot at the
    # mode's height leaves η ≡ 0 an exact solution.  Its end-state rows are round-off, left out of
    # SLSQP's problem (kept, they cost 2 × 200 iterations).
    move = plan.rest_to_rest(
        MODEL, [0.4, 0.3, 0.2], duration=1.8, max_acceleration=1.0, turn=math.pi / 2, lean=True, pivot=MODEL.height
    )
    assert sum(move.info["iterations"]) < 30  # measured 3 (kept, SLSQP spent its 200 iterations twice)
    assert move.predicted["peak_wave_m"] < 1e-12  # measured 3.6e-17 m
    assert move.pivot == MODEL.height
