"""Motion planning (sloshsim.plan): shapers against their closed forms, optimised moves against both engines."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

import sloshsim
from sloshsim import cli, plan

TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
MODEL = sloshsim.BauerModel.from_tank(TANK, gamma=0.01)
# Linear theory's slosh mass: the paraboloid and the cubic spring taken away.
LINEAR = MODEL.replace(C=0.0, alpha=0.0)


def _linear_residual(model, run, t_end):
    """Amplitude of a linear damped oscillator's free motion from its state at t_end (closed form)."""
    w, g = model.omega, model.gamma
    wd = w * math.sqrt(1.0 - g * g)
    i = int(np.searchsorted(run.t, t_end))
    assert run.t[i] == t_end
    x, xd = run.eta[i], run.eta_dot[i]
    return math.hypot(x, (xd + g * w * x) / wd)


def _run_to(model, move, extra=0.1, n=501):
    T = move.duration
    t = np.union1d(np.linspace(0.0, T + extra, n), [T])
    return sloshsim.reference.simulate(model, move, T + extra, initial="rest", t_eval=t)


# -- shapers on the linear model -------------------------------------------------------------------


def test_zv_shaped_move_leaves_a_millionth_of_the_unshaped_residual_on_the_linear_model():
    D, T = 0.05, 0.8
    unshaped = plan.min_jerk_move(D, T)
    shaped = plan.shaper(LINEAR, "zv").apply(plan.min_jerk(D, T))
    assert shaped.duration == pytest.approx(T + math.pi / (LINEAR.omega * math.sqrt(1 - LINEAR.gamma**2)), rel=1e-14)
    r_un = _linear_residual(LINEAR, _run_to(LINEAR, unshaped), T)
    r_sh = _linear_residual(LINEAR, _run_to(LINEAR, shaped), shaped.duration)
    # The unshaped residual in closed form (Duhamel's integral of −ÿ/a): the measurement is right.
    w, g = LINEAR.omega, LINEAR.gamma
    wd = w * math.sqrt(1 - g * g)
    path = unshaped.path

    def duhamel(kernel):
        return quad(lambda s: -path.yddot(s) / LINEAR.radius * kernel(T - s), 0, T, epsabs=1e-15, epsrel=1e-13)[0]

    x = duhamel(lambda u: math.exp(-g * w * u) * math.sin(wd * u) / wd)
    xd = duhamel(lambda u: math.exp(-g * w * u) * (wd * math.cos(wd * u) - g * w * math.sin(wd * u)) / wd)
    assert r_un == pytest.approx(math.hypot(x, (xd + g * w * x) / wd), rel=4e-10)  # measured 3.9e-11
    # Required: below 1e-6 of the unshaped residual; measured 3.1e-11 (the integrator's).
    assert r_sh < 3e-10 * r_un


def test_zvd_shaped_move_stays_within_its_theory_under_ten_percent_frequency_error():
    D, T = 0.05, 0.8
    zvd = plan.shaper(LINEAR, "zvd")  # designed for the nominal ω
    unshaped = plan.min_jerk_move(D, T)
    shaped = zvd.apply(plan.min_jerk(D, T))
    band = np.linspace(0.9, 1.1, 201) * LINEAR.omega
    bound = float(np.max(zvd.vibration(band, LINEAR.gamma)))  # theory's worst case over ±10 %
    assert bound == pytest.approx(0.023786, rel=1e-4)
    rtol, atol = 1e-10, 1e-12  # the reference engine's defaults, which _run_to uses
    for f in (0.9, 0.95, 1.05, 1.1):
        true = LINEAR.replace(omega=LINEAR.omega * f)
        run_sh, run_un = _run_to(true, shaped), _run_to(true, unshaped)
        r_sh = _linear_residual(true, run_sh, shaped.duration)
        r_un = _linear_residual(true, run_un, T)
        ratio, V = r_sh / r_un, zvd.vibration(true.omega, true.gamma)
        # Singer & Seering's V at the true frequency.  What limits the figure is the
        # integrator's error in the two residuals, which the engine keeps within its
        # tolerance by restarting at the moves' knots (measured 0.13 of it on either
        # residual over rtol 1e-9..1e-13, alike with numpy's and OpenBLAS's vector
        # kernels restricted; stepping over the knots it had reached 800 of it):
        # |δr| <= 2 (atol + rtol max|η|) on each, so |δ(ratio)| <= that (1 + V) / r_un.
        scale = max(np.abs(run_sh.eta).max(), np.abs(run_un.eta).max())
        assert abs(ratio - V) <= 2 * (atol + rtol * scale) * (1 + V) / r_un
        assert ratio <= bound * (1 + 1e-7)


def test_shapers_meet_their_closed_forms_and_defining_conditions():
    w = 2.0
    # Undamped insensitivity to 5 % vibration: ZV 1 ± (2/π) asin 0.05, ZVD 1 ± (2/π) asin √0.05, EI from
    # V(r) = |(1+V)/2 cos πr + (1−V)/2|: r_lo = acos((3V − 1)/(1 + V))/π.
    zv, zvd, ei = (plan.Shaper.design_for(k, w) for k in ("zv", "zvd", "ei"))
    assert zv.insensitivity(0.05) == pytest.approx(
        (1 - 2 / math.pi * math.asin(0.05), 1 + 2 / math.pi * math.asin(0.05))
    )
    half = 2 / math.pi * math.asin(math.sqrt(0.05))
    assert zvd.insensitivity(0.05) == pytest.approx((1 - half, 1 + half), rel=1e-12)
    r_lo = math.acos((3 * 0.05 - 1) / 1.05) / math.pi
    assert ei.insensitivity(0.05) == pytest.approx((r_lo, 2 - r_lo), rel=1e-12)
    np.testing.assert_allclose(ei.amplitudes, [1.05 / 4, 0.95 / 2, 1.05 / 4], rtol=1e-15)
    np.testing.assert_allclose(ei.times, [0.0, math.pi / w, 2 * math.pi / w], rtol=1e-15)
    # Damped EI: V = V_tol at the design frequency with zero slope, exact zeros either side.
    for gamma in (0.02, 0.1):
        s = plan.Shaper.design_for("ei", w, gamma, insensitivity=0.05)
        assert s.vibration(w, gamma) == pytest.approx(0.05, rel=1e-9)
        h = 1e-6 * w
        assert abs(s.vibration(w + h, gamma) - s.vibration(w - h, gamma)) / (2 * h) < 1e-6
        r = np.linspace(0.6, 1.4, 8001) * w
        V = s.vibration(r, gamma)
        assert V[r < w].min() < 1e-3 and V[r > w].min() < 1e-3
        assert np.all(s.amplitudes > 0) and s.amplitudes.sum() == pytest.approx(1.0, rel=1e-14)
    # Three modes: the convolution cancels each, and its delay is the sum.
    liquid = sloshsim.LiquidModel.from_tank(TANK, n_modes=3, gamma=0.01)
    s3 = plan.shaper(liquid, "zvd")
    assert len(s3.times) == 27 and s3.amplitudes.sum() == pytest.approx(1.0, rel=1e-14)
    assert s3.delay == pytest.approx(sum(2 * math.pi / (m.omega * math.sqrt(1 - m.gamma**2)) for m in liquid.modes))
    for m in liquid.modes:
        assert s3.vibration(m.omega, m.gamma) < 1e-14
    assert len(plan.shaper(liquid, "zv", modes=[1]).times) == 2


def test_shaping_samples_and_a_tank_motion_gives_the_exact_shape():
    D, T = 0.2, 1.0
    zvd = plan.shaper(MODEL, "zvd")
    exact = zvd.apply(plan.min_jerk(D, T))
    t = np.linspace(0.0, T, 401)
    sampled = zvd.apply((t, plan.min_jerk(D, T).displacement(t)))
    tt = np.linspace(0.0, exact.duration, 3001)
    # The quintic spline through 401 samples of a quintic: the same path to round-off.
    np.testing.assert_allclose(sampled.path.displacement(tt), exact.path.displacement(tt), atol=1e-12)
    np.testing.assert_allclose(sampled.path.acceleration(tt), exact.path.acceleration(tt), atol=1e-8)
    # The shaped path is Σ A_i y(t − t_i), rest to rest, bounds kept (positive impulses).
    direct = sum(a * plan.min_jerk(D, T).displacement(tt - ti) for a, ti in zip(zvd.amplitudes, zvd.times))
    np.testing.assert_allclose(exact.path.displacement(tt), direct, atol=1e-15)
    assert exact.path.peak_acceleration <= plan.min_jerk(D, T).peak_acceleration
    assert plan.min_jerk(D, T).peak_velocity == pytest.approx(1.875 * D / T, rel=1e-14)
    assert plan.min_jerk(D, T).peak_acceleration == pytest.approx(10 / math.sqrt(3) * D / T**2, rel=1e-14)
    motion = sloshsim.TankMotion(lateral=exact, pitch=plan.min_jerk_move(0.01, T), pivot=0.05)
    shaped = zvd.apply(motion)
    assert isinstance(shaped, sloshsim.TankMotion) and shaped.pivot == 0.05
    assert shaped.pitch.duration == pytest.approx(T + zvd.delay)
    # A RigidMotion: each moving component shaped (the shaper is linear), the still ones still.
    rigid = sloshsim.RigidMotion(
        x=plan.min_jerk_move(0.1, T), z=plan.min_jerk_move(0.05, T), roll=plan.min_jerk_move(0.5, T), pivot=0.05
    )
    shaped3 = zvd.apply(rigid)
    assert isinstance(shaped3, sloshsim.RigidMotion) and shaped3.pivot == 0.05
    assert shaped3.moving == ("x", "z", "roll")
    for c in shaped3.moving:
        alone = zvd.apply(rigid.component(c))
        np.testing.assert_array_equal(shaped3.component(c).displacement(tt), alone.displacement(tt))
        np.testing.assert_array_equal(shaped3.component(c).acceleration(tt), alone.acceleration(tt))
    with pytest.raises(ValueError, match="displacement"):
        zvd.apply(sloshsim.Prescribed(lambda t: 0.0), duration=1.0)
    # A motion that is not rest to rest is refused, not bent into one.
    with pytest.raises(ValueError, match="^the path must start and end at rest: its rate at t = 2 s"):
        zvd.apply(sloshsim.Harmonic(0.01, 3.0), duration=2.0)
    with pytest.raises(ValueError, match="insensitivity"):
        plan.shaper(MODEL, "zv", insensitivity=0.1)


# -- the optimised move on the nonlinear model ------------------------------------------------------


@pytest.mark.parametrize("drag", [0.0, 0.4])
@pytest.mark.parametrize(
    ("kind", "modes", "target"), [("lateral", 3, [0.3]), ("planar", 2, [0.3, -0.2]), ("tilt", 2, [0.3])]
)
def test_shooting_sensitivities_are_the_derivatives_of_its_solution(kind, modes, target, drag):
    from sloshsim.plan._optimize import Problem

    liquid = sloshsim.LiquidModel.from_tank(TANK, n_modes=modes, gamma=0.01)
    if drag:  # the quadratic damping on every mode: the forward pass and the Jacobians both carry it
        liquid = liquid.with_modes(drag=drag)
    prob = Problem(liquid, liquid.modes, kind, np.array(target), M=12, n=100, max_tilt=0.2)
    rng = np.random.default_rng(0)
    x = np.concatenate(prob.min_jerk_coefficients() + ([rng.normal(size=prob.Kt) * 0.02] if kind == "tilt" else []))
    x = np.append(x + 0.3 * rng.normal(size=x.size), 0.9)  # coefficients and the duration
    X, S = prob.evaluate(x, None)
    assert np.max(np.abs(X[..., 0])) > 0.2  # well into the nonlinear range (C²η² of mode 1 is 0.25)
    h = 1e-6
    worst = 0.0
    for p in range(len(x)):
        step = np.zeros_like(x)
        step[p] = h
        fd = (prob.evaluate(x + step, None)[0] - prob.evaluate(x - step, None)[0]) / (2 * h)
        worst = max(worst, float(np.max(np.abs(fd - S[..., p])) / np.max(np.abs(fd))))
    assert worst < 2e-7  # measured 1e-8 .. 4e-8: the central difference's own error


def test_shortest_move_at_large_amplitude_verified_in_both_engines():
    D, vmax, amax = 0.6, 1.2, 4.0
    move = plan.rest_to_rest(MODEL, D, max_velocity=vmax, max_acceleration=amax)
    T = move.duration
    path = move.path
    # End state exact; the bounds held on the whole path (exact extrema) and pressed against.
    assert path.y(T) == pytest.approx(D, abs=1e-15) and path.ydot(T) == 0.0 and path.yddot(T) == 0.0
    assert path.y(0.0) == 0.0 and path.ydot(0.0) == 0.0 and path.yddot(0.0) == 0.0
    dense = np.linspace(0.0, T, 100001)
    assert path.peak_velocity <= vmax and np.max(np.abs(path.velocity(dense))) <= vmax
    assert path.peak_acceleration <= amax and np.max(np.abs(path.acceleration(dense))) <= amax
    assert path.peak_acceleration == pytest.approx(amax, rel=1e-12)  # measured 7e-16 below
    assert plan.bound_limited_time(D, vmax, amax) < T < plan.shortest_min_jerk(D, vmax, amax)
    # The same move planned on linear theory's slosh mass, and a minimum-jerk move of the same duration.
    lin = plan.Move.from_path(
        plan.rest_to_rest(plan.linearized(MODEL), D, max_velocity=vmax, max_acceleration=amax).path
    )
    mj = plan.min_jerk_move(D, T)
    horizon = max(T, lin.duration) + 3 * MODEL.natural_period
    out = {}
    for engine in plan.ENGINES:
        for name, mv in (("optimized", move), ("linear", lin), ("min-jerk", mj)):
            run = plan.simulate(MODEL, mv, horizon, engine=engine)
            out[name, engine] = plan.measure(run, mv.duration, MODEL)
            if name == "min-jerk":
                # Large amplitude: r/a 0.6, where the planar frequency is down 8 % (docs/model.md §5).
                assert np.max(np.abs(run.eta)) > 0.55
    for engine, measured in (("reference", 7.8e-7), ("mujoco", 1.6e-6)):
        ratio = out["optimized", engine]["residual_wave_m"] / out["min-jerk", engine]["residual_wave_m"]
        # Required: at most 1 %; held at 10x what was measured.
        assert ratio < 10 * measured, (engine, ratio)
        # Linear theory's plan leaves 31 % of the minimum-jerk residual on the nonlinear model.
        assert out["linear", engine]["residual_wave_m"] > 0.2 * out["min-jerk", engine]["residual_wave_m"]
        assert out["optimized", engine]["peak_wave_m"] < out["min-jerk", engine]["peak_wave_m"]
    # The result's own prediction is the reference engine's run.
    assert move.predicted["engine"] == "reference"
    assert move.predicted["residual_wave_m"] == pytest.approx(
        out["optimized", "reference"]["residual_wave_m"], rel=1e-6
    )


def test_wave_and_residual_bounds_are_met_in_the_engines_run():
    # Predicted by MuJoCo this time.
    capped = plan.rest_to_rest(MODEL, 0.6, max_acceleration=4.0, max_wave=0.05, engine="mujoco")
    assert capped.predicted["engine"] == "mujoco" and capped.run.engine == "mujoco"
    # Peak at the bound (0.995 of it as measured: a margin for the wave between the shooting's nodes).
    assert 0.99 * 0.05 < capped.predicted["peak_wave_m"] <= 0.05
    still = plan.rest_to_rest(MODEL, 0.6, max_acceleration=4.0)
    loose = plan.rest_to_rest(MODEL, 0.6, max_acceleration=4.0, residual=0.002)
    assert 0.9 * 0.002 < loose.predicted["residual_wave_m"] <= 0.002
    assert loose.duration < still.duration < capped.duration


def test_three_modes_brought_to_rest():
    liquid = sloshsim.LiquidModel.from_tank(TANK, n_modes=3, gamma=0.01)
    move = plan.rest_to_rest(liquid, 0.3, max_velocity=1.2, max_acceleration=4.0)
    run = plan.simulate(liquid, move, engine="reference")
    mj = plan.simulate(liquid, plan.min_jerk_move(0.3, move.duration), engine="reference")
    after = run.t >= move.duration
    K = plan.wave_factors(liquid)
    for n in range(3):
        wave = TANK.radius * np.abs(run.modes[after, n, 0]) / K[n]
        wave_mj = TANK.radius * np.abs(mj.modes[after, n, 0]) / K[n]
        # Each mode at rest: measured 1.4e-7, 6.8e-7 and 4.1e-5 of the minimum-jerk move's residual (the
        # third mode's is 0.35 mm to begin with).
        assert wave.max() < 4e-4 * wave_mj.max(), n
    assert TANK.mode_wave_factor(2) == pytest.approx(K[1], rel=1e-14)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("radius", "depth", "modes", "distance", "bounds"),
    [
        (0.05, 0.1, 3, 0.1, dict(max_acceleration=5.0, max_wave=0.02)),  # a glass, three modes, a wave bound
        (0.15, 0.075, 3, 0.3, dict(max_acceleration=5.0, max_wave=0.02)),  # shallow
        (0.6, 1.2, 1, 4.0, dict(max_velocity=1.0, max_acceleration=3.0)),  # a long move in a big tank
    ],
)
def test_other_tanks_and_moves_are_planned(radius, depth, modes, distance, bounds):
    tank = sloshsim.CylindricalTank(radius, depth)
    model = sloshsim.LiquidModel.from_tank(tank, n_modes=modes, gamma=0.01)
    move = plan.rest_to_rest(model, distance, **bounds)
    p = move.predicted
    assert p["residual_wave_m"] <= 1e-5 * p["peak_wave_m"]
    assert p["peak_wave_m"] <= bounds.get("max_wave", np.inf)
    assert move.path.peak_acceleration <= bounds["max_acceleration"]
    assert move.path.peak_velocity <= bounds.get("max_velocity", np.inf)
    assert move.path.y(move.duration) == pytest.approx(distance, rel=1e-14)


def test_bad_input_is_a_one_line_error_naming_the_parameter():
    cases = [
        (dict(distance=-0.6, duration=1.0), r"^distance must be a finite number > 0 \(got -0\.6\)$"),
        (dict(distance=0.6, duration=-1.0), r"^duration must be a finite number > 0 \(got -1\.0\)$"),
        (dict(distance=0.6, duration=0.7, max_acceleration=4.0), r"^duration must be at least 0\.774597 s"),
        (dict(distance=0.6), r"^duration must be given"),
        (dict(distance=0.6, duration=1.0, engine="bullet"), r"^engine must be one of"),
        (dict(distance=(0.3, 0.2), duration=1.0, tilt=True), r"^tilt must be False"),
        # Above the bang-bang time, below what a path with continuous acceleration can do.
        (
            dict(distance=0.6, duration=0.776, max_acceleration=4.0),
            r"^duration must be at least 0\.77873\d* s .* family",
        ),
    ]
    for kw, pattern in cases:
        with pytest.raises(ValueError, match=pattern) as exc:
            plan.rest_to_rest(MODEL, **kw)
        assert "\n" not in str(exc.value)
    # A residual that cannot be met in the time the acceleration bound leaves: the best reachable named.
    with pytest.raises(ValueError, match=r"^residual must be reachable: .* smallest reachable residual is ") as exc:
        plan.rest_to_rest(MODEL, 0.6, duration=0.81, max_acceleration=4.0, residual=1e-6)
    assert "\n" not in str(exc.value)
    best = float(str(exc.value).rsplit(" ", 2)[-2])
    assert 0.12 < best < 0.14  # measured 0.1305 m
    # ... and it is reached.
    move = plan.rest_to_rest(MODEL, 0.6, duration=0.81, max_acceleration=4.0, residual=1.01 * best)
    assert move.predicted["residual_wave_m"] <= 1.01 * best


@pytest.mark.slow
def test_tilted_shortest_move_in_both_engines():
    liquid = sloshsim.LiquidModel.from_tank(TANK, n_modes=2, gamma=0.01)
    tilted = plan.rest_to_rest(liquid, 0.3, max_acceleration=4.0, tilt=True)
    upright = plan.rest_to_rest(liquid, 0.3, max_acceleration=4.0)
    assert isinstance(tilted, sloshsim.TankMotion)
    T = tilted.duration
    pitch = tilted.pitch.path
    dense = np.linspace(0.0, T, 20001)
    assert np.max(np.abs(pitch.displacement(dense))) <= math.radians(10.0)
    for fn in (pitch.y, pitch.ydot, pitch.yddot):
        assert abs(fn(0.0)) < 1e-15 and abs(fn(T)) < 1e-15
    # Tilting into the acceleration: shorter (measured 0.693 s against 0.777 s) and gentler.
    assert T < 0.95 * upright.duration
    assert tilted.predicted["peak_wave_m"] < upright.predicted["peak_wave_m"]
    mj = plan.min_jerk_move(0.3, T)
    for engine, measured in (("reference", 4.0e-6), ("mujoco", 3.4e-6)):
        got = plan.measure(plan.simulate(liquid, tilted, engine=engine), T, liquid)
        ref = plan.measure(plan.simulate(liquid, mj, engine=engine), T, liquid)
        assert got["residual_wave_m"] < 10 * measured * ref["residual_wave_m"], engine


def test_move_in_the_plane_in_both_engines():
    target = np.array([0.4, 0.3])
    move = plan.rest_to_rest(MODEL, target, max_velocity=1.2, max_acceleration=4.0)
    assert isinstance(move, plan.PlanarMove)
    T = move.duration
    for axis, d in zip((move.lateral, move.cross), target):
        assert axis.path.y(T) == pytest.approx(d, abs=1e-15) and axis.path.ydot(T) == 0.0
        assert axis.path.peak_acceleration <= 4.0 and axis.path.peak_velocity <= 1.2
    # Not a straight line: each axis has its own profile.
    t = np.linspace(0.0, T, 50)
    assert np.max(np.abs(move.lateral.path.displacement(t) / 0.4 - move.cross.path.displacement(t) / 0.3)) > 0.01
    ref = plan.simulate(MODEL, move, engine="reference")
    mj = plan.simulate(MODEL, move, engine="mujoco", t_eval=ref.t)
    # MuJoCo's tank on its carriage against the reference's two forcing components (measured 2.6e-6).
    assert np.max(np.abs(ref.modes[:, 0, :2] - mj.modes[:, 0, :2])) < 3e-5 * np.max(np.abs(ref.modes[:, 0, :2]))
    assert np.max(np.abs(ref.zeta)) > 0.2  # the cross axis sloshes too (measured 0.24)
    for run in (ref, mj):
        got = plan.measure(run, T, MODEL)
        assert got["residual_wave_m"] < 1e-5 * got["peak_wave_m"]  # measured 1.6e-6 and 4.0e-6


def test_a_move_in_the_plane_that_reaches_the_wall_keeps_the_run_before_it():
    fast = plan.PlanarMove(plan.Move.from_path(plan.min_jerk(0.6, 0.25)), plan.Move.from_path(plan.min_jerk(0.5, 0.25)))
    with pytest.raises(sloshsim.SloshDivergence, match="tank wall") as err:
        plan.simulate(MODEL, fast, engine="reference")
    run = err.value.trajectory
    assert run is not None and 0 < len(run.t) and run.t[-1] <= err.value.time < fast.duration
    assert np.all(np.hypot(run.eta, run.zeta) < 1.0) and run.modes.shape == (len(run.t), 1, 4)


def test_compare_moves_orders_the_four_ways(tmp_path):
    cmp = plan.compare_moves(MODEL, 0.3, max_velocity=1.0, max_acceleration=3.0, engines=("reference",))
    rows = {r["method"]: r for r in cmp.rows}
    assert list(rows) == ["min-jerk", "ZV-shaped", "ZVD-shaped", "optimized (linear model)", "optimized"]
    res = {k: r["reference_residual_wave_m"] for k, r in rows.items()}
    assert res["optimized"] < 1e-4 * res["min-jerk"]
    assert res["ZVD-shaped"] < res["ZV-shaped"] < res["min-jerk"]
    # Still liquid costs the optimised move 1.5 % over the shortest minimum-jerk move, the shapers 60 and 120 %.
    assert rows["min-jerk"]["duration_s"] < rows["optimized"]["duration_s"] < 1.1 * rows["min-jerk"]["duration_s"]
    assert rows["optimized"]["duration_s"] < rows["ZV-shaped"]["duration_s"] < rows["ZVD-shaped"]["duration_s"]
    text = cmp.table()
    assert text.splitlines()[0].split()[:3] == ["move", "duration", "s"] and "ZVD-shaped" in text
    json.dumps(cmp.to_dict())
    fig = cmp.plot(tmp_path / "cmp.png")
    assert (tmp_path / "cmp.png").stat().st_size > 10000
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_cli_plan_writes_the_path_and_its_prediction(tmp_path, capsys):
    out = tmp_path / "move.csv"
    code = cli.main(["plan", "--distance", "0.3", "--max-acceleration", "3", "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    result = json.loads(captured.out)
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert out.read_text().splitlines()[0] == "t_s,y_m,v_m_s,a_m_s2"
    assert data[-1, 0] == pytest.approx(result["duration_s"]) and data[-1, 1] == pytest.approx(0.3, abs=1e-15)
    assert np.max(np.abs(data[:, 3])) <= 3.0
    assert result["predicted"]["residual_wave_m"] < 1e-5 * result["predicted"]["peak_wave_m"]
    assert json.loads(out.with_suffix(".json").read_text())["method"] == "optimized"
    code = cli.main(["plan", "--distance", "0.3", "--duration", "0.8", "--shaper", "zvd", "--out", str(out)])
    assert code == 0 and "zvd-shaped" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        cli.main(["plan", "--distance", "-1", "--out", str(out)])
    assert exc.value.code == 2 and "--distance" in capsys.readouterr().err
    for argv, needle in (
        (["--distance", "0.3"], "duration must be given"),
        (["--distance", "0.3", "--duration", "0.2", "--max-acceleration", "3"], "at least"),
    ):
        assert cli.main(["plan", *argv, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert needle in err and err.count("\n") == 1


def test_readme_example_runs_as_printed(tmp_path, monkeypatch):
    import re
    from pathlib import Path

    monkeypatch.chdir(tmp_path)
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    api = next(b for b in blocks if 'run.save("run.npz")' in b)
    block = next(b for b in blocks if "plan.rest_to_rest(model, 0.6" in b)
    scope = {}
    exec(compile(api + block, "README.md", "exec"), scope)
    move = scope["move"]
    # Its comment: 0.874 s and 9e-8 m.
    assert move.duration == pytest.approx(0.874, abs=5e-4)
    assert 5e-8 < move.predicted["residual_wave_m"] < 2e-7
    assert np.max(np.abs(scope["mj"].eta[scope["mj"].t > move.duration])) < 1e-5
    assert scope["zvd"].duration == pytest.approx(1.51, abs=5e-3) and isinstance(scope["xy"], plan.PlanarMove)
