"""The reference ODE engine: linear limit, energy, symmetry, divergence, I/O."""

import dataclasses
import math
import threading

import numpy as np
import pytest

from sloshsim import (
    BauerModel,
    CylindricalTank,
    Harmonic,
    LiquidModel,
    Prescribed,
    SloshDivergence,
    TankMotion,
    Trajectory,
    dynamics,
    reference,
)
from sloshsim.pendulum import PendulumModel

TANK = CylindricalTank(radius=0.15, fill_height=0.3)


@pytest.fixture
def model():
    return BauerModel.from_tank(TANK, C=1.8, gamma=0.01)


def _linear_steady(m, ex, t):
    """η(t) of η̈ + 2ωγη̇ + ω²η = Ω² f cos Ωt in steady state, and η̇."""
    w, Om, f = m.omega, ex.frequency, ex.amplitude / m.radius
    H = Om**2 * f / (w**2 - Om**2 + 2j * m.gamma * w * Om)
    z = H * np.exp(1j * Om * t)
    return z.real, (1j * Om * z).real


@pytest.mark.parametrize("nu", [0.5, 1.5])
@pytest.mark.parametrize("gamma", [0.0, 0.02])
def test_linear_limit(nu, gamma):
    m = BauerModel.from_tank(TANK, C=1.8, gamma=gamma)
    ex = Harmonic.from_ratio(m, nu, 1e-5)
    eta0, deta0 = _linear_steady(m, ex, 0.0)
    tr = reference.simulate(m, ex, 10 * ex.period, initial=[eta0, 0.0, deta0, 0.0])
    eta_lin, _ = _linear_steady(m, ex, tr.t)
    err = np.max(np.abs(tr.eta - eta_lin)) / np.max(np.abs(eta_lin))
    assert err <= 1e-4
    assert np.max(np.abs(tr.zeta)) == 0.0  # a planar start stays planar


def test_energy_conserved_without_damping_or_forcing(model):
    m = model.replace(gamma=0.0)
    # Nonplanar start at 0.3 a.  rtol 1e-11: DOP853's drift is ~10 rtol per 100 periods.
    tr = reference.simulate(
        m, None, 100 * m.natural_period, initial=[0.3, 0.0, 0.0, 0.25 * m.omega], rtol=1e-11, atol=1e-14
    )
    assert np.min(tr.r) < 0.29  # really nonplanar: not a circular orbit
    drift = np.max(np.abs(tr.energy - tr.energy[0])) / tr.energy[0]
    assert drift <= 1e-9


def test_energy_never_increases_with_damping(model):
    tr = reference.simulate(model, None, 60 * model.natural_period, initial=[0.3, 0.0, 0.0, 0.25 * model.omega])
    # Allow the integrator's error (rtol 1e-10 of E) between consecutive samples.
    assert np.all(np.diff(tr.energy) <= 1e-9 * tr.energy[0])
    assert tr.energy[-1] < 0.01 * tr.energy[0]


def test_mirror_symmetry(model):
    ex = Harmonic.from_ratio(model, 0.98, 0.005)
    s0 = np.array([0.01, 0.02, -0.05, 0.1])
    a = reference.simulate(model, ex, 20 * ex.period, initial=s0)
    b = reference.simulate(model, ex, 20 * ex.period, initial=s0 * [1, -1, 1, -1])
    scale = np.max(np.abs(a.eta))
    np.testing.assert_allclose(b.eta, a.eta, atol=1e-8 * scale)
    np.testing.assert_allclose(b.zeta, -a.zeta, atol=1e-8 * scale)


def test_reversed_swirl_reverses(model):
    m = model.replace(gamma=0.0)
    plus = reference.simulate(m, None, 5 * m.natural_period, initial="swirl+")
    minus = reference.simulate(m, None, 5 * m.natural_period, initial="swirl-")
    assert np.all(plus.angular_momentum > 0) and np.all(minus.angular_momentum < 0)
    np.testing.assert_allclose(minus.angular_momentum, -plus.angular_momentum, rtol=1e-8)


def test_default_start_is_perturbed_and_presets(model):
    assert reference.initial_state(model).tolist() == [0.0, reference.PERTURBATION, 0.0, 0.0]
    assert reference.PERTURBATION == 1e-6
    assert not np.any(reference.initial_state(model, "rest"))


def test_force_on_tank_is_momentum_balance(model):
    ex = Harmonic.from_ratio(model, 0.9, 0.005)
    t = np.linspace(0, 5 * ex.period, 4001)
    tr = reference.simulate(model, ex, t[-1], t_eval=t, initial=[0.01, 0.02, 0.0, 0.1], rtol=1e-12, atol=1e-14)
    # Second differences of the mass's inertial position against the reported force.
    dt = t[1] - t[0]
    y_in = tr.tank + tr.y
    acc = np.column_stack([np.diff(y_in, 2), np.diff(tr.z, 2), np.diff(tr.vertical, 2)]) / dt**2
    expected = -model.mass * (acc + [0.0, 0.0, model.gravity])
    scale = np.max(np.abs(tr.force[:, :2]))
    np.testing.assert_allclose(tr.force[1:-1], expected, atol=1e-4 * scale)
    # At rest the mass only weighs on the tank.
    rest = reference.simulate(model, None, 1.0, initial="rest")
    np.testing.assert_allclose(rest.force, np.tile([0, 0, -model.mass * model.gravity], (len(rest), 1)))


def test_vertical_is_the_paraboloid(model):
    tr = reference.simulate(model, None, 2.0, initial=[0.2, -0.1, 0.0, 1.0])
    np.testing.assert_allclose(tr.vertical, model.C / (2 * model.radius) * (tr.y**2 + tr.z**2), rtol=1e-14)


def test_prescribed_equals_harmonic(model):
    ex = Harmonic.from_ratio(model, 1.02, 0.005)
    pr = Prescribed(ex.acceleration, max_frequency=ex.frequency, disp=ex.displacement)
    a = reference.simulate(model, ex, 10 * ex.period)
    b = reference.simulate(model, pr, 10 * ex.period)
    np.testing.assert_allclose(b.state, a.state, atol=1e-8 * np.max(np.abs(a.eta)))
    np.testing.assert_allclose(b.tank, a.tank)


def test_divergence_at_the_wall():
    # Undamped linear resonance (no paraboloid, no spring) grows without bound.
    m = BauerModel(radius=0.15, omega=10.0, C=0.0, alpha=0.0)
    ex = Harmonic.from_ratio(m, 1.0, 0.05)
    with pytest.raises(SloshDivergence, match="wall") as info:
        reference.simulate(m, ex, 200.0)
    err = info.value
    assert 0 < err.time < 200.0
    tr = err.trajectory
    assert isinstance(tr, Trajectory) and len(tr) > 10 and tr.t[-1] <= err.time
    assert np.max(tr.r) < 1.0 and np.max(tr.r) > 0.9


def test_divergence_on_non_finite_state(model):
    bad = Prescribed(lambda t: math.nan if t > 0.5 else 0.0)
    with pytest.raises(SloshDivergence, match="non-finite") as info:
        reference.simulate(model, bad, 2.0, initial=[0.1, 0.0, 0.0, 0.0])
    assert info.value.trajectory is not None
    assert np.all(np.isfinite(info.value.trajectory.eta))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"duration": 0.0}, "duration"),
        ({"duration": -1.0}, "duration"),
        ({"duration": math.inf}, "duration"),
        ({"duration": math.nan}, "duration"),
        ({"duration": 1.0, "t_eval": [0.0, 2.0]}, "t_eval"),
        ({"duration": 1.0, "t_eval": [-0.5, 0.5]}, "t_eval"),
        ({"duration": 1.0, "initial": [0.0, 0.0]}, "initial"),
        ({"duration": 1.0, "initial": "spin"}, "initial"),
        ({"duration": 1.0, "initial": [1.2, 0.0, 0.0, 0.0]}, "initial"),
        ({"duration": 1.0, "rtol": 0.0}, "rtol"),
    ],
)
def test_bad_simulate_input(model, kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name} "):
        reference.simulate(model, None, **kwargs)


def test_model_type_checked():
    with pytest.raises(ValueError, match="^model must be"):
        reference.simulate("tank", None, 1.0)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_save_and_load_round_trip(model, tmp_path, suffix):
    ex = Harmonic.from_ratio(model, 0.95, 0.005)
    tr = reference.simulate(model, ex, 3 * ex.period)
    path = tr.save(tmp_path / f"run{suffix}")
    back = Trajectory.load(path)
    assert back.model == model and back.excitation == ex and back.engine == "reference"
    for name in ("t", "eta", "zeta", "eta_dot", "zeta_dot", "vertical", "force", "energy", "tank"):
        np.testing.assert_array_equal(getattr(back, name), getattr(tr, name))
    np.testing.assert_array_equal(back.y, tr.y)


def test_failed_save_leaves_nothing(model, tmp_path, monkeypatch):
    tr = reference.simulate(model, None, 0.5, initial="swirl+")
    target = tmp_path / "run.npz"

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", boom)
    with pytest.raises(OSError):
        tr.save(target)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match="path must end"):
        tr.save(tmp_path / "run.txt")


def test_compare_and_plot(model, tmp_path):
    ex = Harmonic.from_ratio(model, 0.9, 0.005)
    a = reference.simulate(model, ex, 4 * ex.period)
    b = reference.simulate(model, ex, 4 * ex.period, rtol=1e-12, atol=1e-14)
    d = a.compare(b)
    assert 0 < d["relative"] < 1e-7 and d["force_relative"] < 1e-6
    shifted = reference.simulate(model, ex, 4 * ex.period, initial=[1e-3, 0, 0, 0])
    assert a.compare(shifted)["relative"] > 1e-2
    with pytest.raises(ValueError, match="same times"):
        a.compare(reference.simulate(model, ex, 2 * ex.period))
    # force_relative is over the largest lateral force ...
    lateral = np.max(np.abs(a.force[:, :2]))
    assert d["force_relative"] == pytest.approx(d["force"] / lateral, rel=1e-15)
    assert lateral < 0.1 * model.mass * model.gravity  # (so the weight would be another scale)
    # ... and, for a run without any, over its vertical force: the weight at rest.
    rest = reference.simulate(model, None, 1.0, initial="rest")
    assert np.max(np.abs(rest.force[:, :2])) == 0.0
    pushed = dataclasses.replace(rest, force=rest.force + [1e-3, 0.0, 0.0])
    assert rest.compare(pushed)["force_relative"] == pytest.approx(1e-3 / (model.mass * model.gravity), rel=1e-12)
    import matplotlib

    matplotlib.use("Agg")
    fig = a.plot()
    fig.savefig(tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_pendulum_model_runs_through_the_same_entry_point(model):
    from sloshsim.pendulum import PendulumModel, simulate_reference

    pend = PendulumModel.from_bauer(model)
    exc = Harmonic.from_ratio(pend, 0.95, 0.01)
    a = reference.simulate(pend, exc, 2.0, initial=[0.05, 0.01, 0.0, 0.0])
    b = simulate_reference(pend, exc, 2.0, initial=[0.05, 0.01, 0.0, 0.0])
    np.testing.assert_array_equal(a.state, b.state)
    assert a.engine == "pendulum-reference"
    with pytest.raises(ValueError, match="method"):
        reference.simulate(pend, exc, 1.0, method="RK45")
    with pytest.raises(ValueError, match="model must be a System: a BauerModel, a LiquidModel, a PendulumModel"):
        reference.simulate("tank", exc, 1.0)


def test_pendulum_divergence_at_its_domain_edge():
    # A pendulum shorter than the tank radius leaves its domain at |q| = L/a < 1.
    from sloshsim.pendulum import PendulumModel

    pend = PendulumModel(radius=0.15, length=0.1)
    with pytest.raises(SloshDivergence, match="bob reached") as info:
        reference.simulate(pend, None, 5.0, initial=[0.6, 0.0, 0.0, 20.0])
    err = info.value
    assert 0 < err.time < 5.0
    assert np.max(err.trajectory.r) < pend.max_displacement
    assert np.max(err.trajectory.r) > 0.9 * pend.max_displacement


def test_t_eval_a_rounding_error_past_the_end_is_the_end():
    from sloshsim.reference import check_t_eval

    t = np.arange(0, 25, 0.01)
    assert t[-1] > 24.99
    out = check_t_eval(t, 0.0, 24.99)
    assert out[-1] == 24.99 and out[0] == 0.0 and t[-1] > 24.99  # the caller's array untouched
    with pytest.raises(ValueError, match=r"t_eval must lie in \[0, 24.99\]"):
        check_t_eval(np.array([0.0, 24.99 + 1e-9]), 0.0, 24.99)


# -- non-finite excitations ---------------------------------------------------------


def _within(seconds, run):
    """``run()``'s result, or its exception re-raised here; the test fails if it takes longer.

    ``run`` goes in a daemon thread, so that a solver spinning for ever fails
    the test after ``seconds`` instead of stalling the suite.
    """
    out = {}

    def target():
        try:
            out["value"] = run()
        except BaseException as exc:  # handed to the test's thread
            out["error"] = exc

    worker = threading.Thread(target=target, daemon=True)
    worker.start()
    worker.join(seconds)
    if worker.is_alive():
        pytest.fail(f"still running after {seconds} s (solve_ivp stalled?)")
    if "error" in out:
        raise out["error"]
    return out["value"]


def _engine_case(kind, acceleration):
    """(model, motion) of a reference engine for the tank acceleration ``acceleration(t)``."""
    excitation = Prescribed(acceleration)
    if kind == "bauer":
        return BauerModel.from_tank(TANK, gamma=0.01), excitation
    if kind == "liquid":
        return LiquidModel.from_tank(TANK, n_modes=3), TankMotion(lateral=excitation)
    return PendulumModel.from_bauer(BauerModel.from_tank(TANK, gamma=0.01)), excitation


ENGINE_KINDS = ["bauer", "liquid", "pendulum"]


# inf and -inf make the rates' arithmetic warn (inf - inf); that is not what is tested.
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("kind", ENGINE_KINDS)
def test_non_finite_excitation_from_the_start_diverges_at_once(kind, value):
    # solve_ivp's first step from NaN rates is NaN: it used to reject it for ever.
    model, motion = _engine_case(kind, lambda t: value)
    with pytest.raises(SloshDivergence, match=r"rates are non-finite at t = 0 s") as info:
        _within(10.0, lambda: reference.simulate(model, motion, 1.0))
    err = info.value
    assert err.time == 0.0
    tr = err.trajectory
    assert isinstance(tr, Trajectory)
    assert len(tr) == 1 and tr.t[0] == 0.0  # the start, the only state known
    np.testing.assert_array_equal(tr.state[0], reference.initial_state(BauerModel.from_tank(TANK)))


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.parametrize("method", ["RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA"])
def test_non_finite_excitation_from_the_start_every_method(method):
    model, motion = _engine_case("bauer", lambda t: math.nan)
    with pytest.raises(SloshDivergence, match="rates are non-finite") as info:
        _within(10.0, lambda: reference.simulate(model, motion, 1.0, method=method))
    assert info.value.time == 0.0
    assert len(info.value.trajectory) == 1


@pytest.mark.parametrize("kind", ENGINE_KINDS)
def test_non_finite_excitation_later_keeps_the_run_up_to_then(kind):
    model, motion = _engine_case(kind, lambda t: math.nan if t > 0.5 else 0.0)
    with pytest.raises(SloshDivergence, match=r"non-finite") as info:
        _within(10.0, lambda: reference.simulate(model, motion, 2.0))
    err = info.value
    tr = err.trajectory
    # solve_ivp shortens its steps at the first NaN past 0.5 s until it fails; the samples
    # are those before it.
    assert 0.3 < err.time < 0.52
    assert len(tr) > 10 and 0.3 < tr.t[-1] <= 0.5
    assert np.all(np.isfinite(tr.state))
    # Up to there the run is the one of the still tank, sample for sample.
    still_model, still = _engine_case(kind, lambda t: 0.0)
    clean = reference.simulate(still_model, still, 2.0)
    np.testing.assert_array_equal(tr.t, clean.t[: len(tr)])
    # The solver's last steps before it failed were shortened, so the last samples differ at
    # the integration tolerance (measured 1e-7 to 3.9e-7 of the state's largest value).
    scale = np.max(np.abs(clean.state[: len(tr)]))
    np.testing.assert_allclose(tr.state, clean.state[: len(tr)], rtol=0, atol=1e-6 * scale)


def test_non_finite_excitation_inside_one_step():
    # A short NaN window, which a step's stages may miss and its dense output hit: the run
    # ends (finite, or a divergence whose samples are all finite and end at the window).
    model = BauerModel.from_tank(TANK, gamma=0.01)
    drive = Harmonic.from_ratio(model, 0.9, 0.002)
    w = 2e-3
    diverged = 0
    for c in np.linspace(0.3, 0.4, 11):

        def acc(t, c=c):
            return math.nan if c < t < c + w else float(drive.acceleration(t))

        bad = Prescribed(acc, max_frequency=drive.frequency)
        try:
            _within(10.0, lambda bad=bad: reference.simulate(model, bad, 1.0))
        except SloshDivergence as err:
            diverged += 1
            assert "non-finite" in err.reason
            assert np.all(np.isfinite(err.trajectory.state)) and err.trajectory.t[-1] <= c + w
        # else: every evaluation missed the window, a finite run
    assert diverged


def test_pendulum_nan_beyond_its_hinge_plane_is_still_a_wall():
    # The pendulum's rates are NaN on purpose past the hinge's plane (the solver shortens
    # the step): a coarse tolerance takes such trial steps, and the run still ends at the wall.
    pend = PendulumModel(radius=0.15, length=0.1)
    with pytest.raises(SloshDivergence, match="bob reached") as info:
        reference.simulate(pend, None, 5.0, initial=[0.6, 0.0, 0.0, 20.0], rtol=1e-3, atol=1e-8)
    assert 0.06 < info.value.time < 0.07


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.parametrize("flow", ["flow", "flow_with_monodromy", "pendulum"])
def test_flows_refuse_non_finite_rates_at_the_start(flow):
    from sloshsim import pendulum

    model = BauerModel.from_tank(TANK, gamma=0.01)
    bad = Prescribed(lambda t: math.nan)
    run = {
        "flow": lambda: dynamics.flow(model, bad, [0.1, 0.0, 0.0, 0.0], 0.0, 1.0),
        "flow_with_monodromy": lambda: dynamics.flow_with_monodromy(model, bad, [0.1, 0.0, 0.0, 0.0], 0.0, 1.0),
        "pendulum": lambda: pendulum.flow_with_monodromy(
            PendulumModel.from_bauer(model), bad, [0.1, 0.0, 0.0, 0.0], 0.0, 1.0
        ),
    }[flow]
    with pytest.raises(RuntimeError, match="rates are non-finite at the start"):
        _within(10.0, run)


# -- restarts at an excitation's breakpoints -----------------------------------------------


def test_breakpoints_of_the_excitations():
    from sloshsim import Chirp, Still, plan

    move = plan.min_jerk_move(0.05, 0.8)
    assert move.breakpoints == (0.0, 0.8)
    ch = Chirp(0.001, 5.0, 12.0, 10.0)
    tau = 2 * math.pi / 12.0
    assert ch.breakpoints == pytest.approx((10.0 - tau / 2, 10.0 + tau / 2), rel=1e-15)
    tm = TankMotion(lateral=move, pitch=Still())
    assert tm.breakpoints == (0.0, 0.8)
    assert Harmonic(0.001, 10.0).breakpoints == ()
    pr = Prescribed(lambda t: 0.0, breakpoints=[2.0, 1.0, 2.0])
    assert pr.breakpoints == (1.0, 2.0)  # sorted, once each
    with pytest.raises(ValueError, match="breakpoints must be finite"):
        Prescribed(lambda t: 0.0, breakpoints=[1.0, math.nan])
    with pytest.raises(ValueError, match="breakpoints must be a sequence"):
        Prescribed(lambda t: 0.0, breakpoints=[1.0, "x"])


def _kinked(model):
    """ÿ_T with a jump in its slope at t = 1 (a ramp that stops): a corner for the integrator."""
    k = 0.2

    def acc(t):
        return k * min(t, 1.0)

    return acc


def test_restart_at_a_corner_keeps_the_error_within_the_tolerance(model):
    """Across a corner of the forcing the restarted run meets the exact (tight-tolerance)
    solution to a small multiple of its tolerance; the samples are the requested ones."""
    lin = model.replace(C=0.0, alpha=0.0)
    acc = _kinked(lin)
    t = np.linspace(0.0, 3.0, 301)
    exact = reference.simulate(
        lin, Prescribed(acc, breakpoints=(1.0,)), 3.0, initial="rest", t_eval=t, rtol=1e-13, atol=1e-16
    )
    # the linear oscillator's closed form under the ramp then a constant: Duhamel's integral
    w, g = lin.omega, lin.gamma
    wd = w * math.sqrt(1 - g * g)

    def closed(tt):
        from scipy.integrate import quad

        f = lambda s: -acc(s) / lin.radius * math.exp(-g * w * (tt - s)) * math.sin(wd * (tt - s)) / wd  # noqa: E731
        return quad(f, 0.0, tt, points=[1.0] if tt > 1.0 else None, epsabs=0.0, epsrel=1e-11, limit=200)[0]

    for i in (100, 150, 300):
        assert exact.eta[i] == pytest.approx(closed(t[i]), rel=1e-9)  # the reference is the exact solution
    rtol, atol = 1e-8, 1e-10
    run = reference.simulate(
        lin, Prescribed(acc, breakpoints=(1.0,)), 3.0, initial="rest", t_eval=t, rtol=rtol, atol=atol
    )
    np.testing.assert_array_equal(run.t, t)
    scale = np.abs(exact.eta).max()
    # within 2x the tolerance on the scale of the motion (the test of the shaped move measured 0.13x)
    assert np.max(np.abs(run.eta - exact.eta)) <= 2 * (atol + rtol * scale)


def test_restarted_run_that_diverges_keeps_the_run_up_to_the_wall():
    m = BauerModel(radius=0.15, omega=10.0, C=0.0, alpha=0.0)
    ex = Harmonic.from_ratio(m, 1.0, 0.05)
    pr = Prescribed(ex.acceleration, max_frequency=ex.frequency, breakpoints=(1.0, 2.0, 3.0))
    with pytest.raises(SloshDivergence, match="wall") as info:
        reference.simulate(m, pr, 200.0)
    err = info.value
    assert 3.0 < err.time < 200.0
    tr = err.trajectory
    assert tr.t[-1] <= err.time and np.all(np.diff(tr.t) > 0)
    assert np.max(tr.r) < 1.0 and np.max(tr.r) > 0.9
