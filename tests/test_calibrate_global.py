"""The fits' global stage, their fast engine and honest intervals: the batch engine
against the reference, the compiled kernel against its numpy loop, the shipped
sample's suggested fit, bad starts, a delay one period off, and the coverage of
the intervals over many records with noise correlated in time."""

import math
from pathlib import Path

import numpy as np
import pytest

import sloshsim
from sloshsim import calibrate
from sloshsim.calibrate import _batch, _common, _compiled, _data
from sloshsim.calibrate import _record as R
from sloshsim.calibrate._lsq import bartlett_bandwidth, hac_covariance

TANK = sloshsim.CylindricalTank(0.15, 0.3)
SAMPLE = Path(__file__).resolve().parents[1] / "examples" / "record.csv"
#: The truth the sample's header states.
SAMPLE_TRUTH = {"alpha": 0.55, "C": 2.0, "gamma": 0.006, "omega": 10.966359}


def _inside(res, name, value):
    lo, hi = res.intervals[name]
    return lo <= value <= hi


@pytest.fixture(scope="module")
def sample_motion():
    rec = _data.read_record(SAMPLE)
    st = _common.start_from(TANK)
    motion = R.tank_acceleration(rec.t, rec.y, rest_before=3 * st.model.natural_period)
    t_rel = rec.t - rec.t[0]

    def acc(tt):
        return motion.acceleration(np.asarray(tt) + rec.t[0])

    return motion, acc, t_rel, st.model.replace(alpha=0.55, C=2.0, gamma=0.006)


def test_batch_engine_meets_the_reference(sample_motion):
    motion, acc, t_rel, m = sample_motion
    dur = float(t_rel[-1])
    ref = sloshsim.reference.simulate(
        m, motion.excitation(m.omega), dur, initial="rest", t_eval=t_rel, rtol=1e-12, atol=1e-14
    )
    b = _batch.PlanarBatch(acc, m.radius, dur, m.omega * 1.1, steps_per_period=32)
    runs = b.run(m.alpha, m.C, m.gamma, m.omega, m.order)
    eta, vel, ddot = b.sample(runs, t_rel)
    scale = np.abs(ref.eta).max()
    # The fixed step's truncation sets these (they fall as steps⁻⁴ with the spline's
    # knots in the forcing): measured 1.5e-8 (η), 1.5e-7 (η̇), 3.1e-8 (force).
    assert np.abs(eta[:, 0] - ref.eta).max() < 1e-7 * scale
    assert np.abs(vel[:, 0] - ref.eta_dot).max() < 1e-6 * np.abs(ref.eta_dot).max()
    force = -m.mass * (acc(t_rel) + m.radius * ddot[:, 0])
    assert np.abs(force - ref.force[:, 0]).max() < 2e-7 * np.abs(ref.force[:, 0]).max()
    # before the start the liquid is at rest
    e0, v0, a0 = b.sample(runs, np.array([-0.5, -1e-9]))
    assert np.all(e0 == 0) and np.all(v0 == 0) and np.all(a0 == 0)


@pytest.mark.skipif(_compiled.kernel() is None, reason=f"no compiled engine: {_compiled.reason()}")
@pytest.mark.parametrize("order", [1, 2, 3])
def test_compiled_kernel_is_the_numpy_loop(sample_motion, order):
    _, acc, t_rel, m = sample_motion
    b = _batch.PlanarBatch(acc, m.radius, float(t_rel[-1]), m.omega * 1.1, steps_per_period=16)
    al = np.array([0.55, 0.9, 0.0, 3.0]) * (0.1 if order == 3 else 1.0)
    gam = np.array([0.006, 0.02, 0.001, 0.006])
    a = b.run(al, m.C, gam, m.omega, order, compiled=False)
    c = b.run(al, m.C, gam, m.omega, order)
    np.testing.assert_array_equal(a.diverged, c.diverged)
    # the same arithmetic in another summation order: round-off grown over the run
    # (measured 1.7e-15 of the motion's scale)
    scale = np.nanmax(np.abs(a.eta))
    assert np.nanmax(np.abs(a.eta - c.eta)) < 1e-12 * scale
    assert np.nanmax(np.abs(a.eta_ddot - c.eta_ddot)) < 1e-12 * np.nanmax(np.abs(a.eta_ddot))


def test_a_run_that_reaches_the_wall_is_marked(sample_motion):
    m = sample_motion[3]
    shake = calibrate.ResonantMove(0.01, m.omega, cycles=12, start=0.2)
    b = _batch.PlanarBatch(shake.acceleration, m.radius, 8.0, m.omega * 1.1, steps_per_period=16)
    # no damping, no nonlinearity, driven at resonance: the linear mass reaches the wall
    for compiled in (True, False):
        runs = b.run([0.55, 0.0], [2.0, 0.0], [0.006, 0.0], m.omega, 2, compiled=compiled)
        assert runs.diverged.tolist() == [False, True]


def test_hac_is_the_classic_covariance_for_independent_noise_and_wider_for_correlated():
    rng = np.random.default_rng(0)
    n = 4000
    t = np.linspace(0, 1, n)
    J = np.column_stack([np.ones(n), np.sin(7 * t)])
    pinv = np.linalg.pinv(J)
    white = rng.standard_normal(n)
    classic = (white @ white / (n - 2)) * np.linalg.inv(J.T @ J)
    hac = hac_covariance(pinv, white, [slice(0, n)])
    np.testing.assert_allclose(np.diag(hac), np.diag(classic), rtol=0.1)  # sampling noise of the estimate
    # AR(1) with φ = 0.95: the variance of the mean is (1 + φ)/(1 − φ) = 39 times the white one
    phi = 0.95
    from scipy.signal import lfilter

    ar = lfilter([math.sqrt(1 - phi * phi)], [1, -phi], rng.standard_normal(n))
    v_mean = hac_covariance(pinv, ar, [slice(0, n)])[0, 0]
    exact = (1 + phi) / (1 - phi) / n
    assert 0.6 * exact < v_mean < 1.5 * exact
    assert bartlett_bandwidth(white) <= 3 and bartlett_bandwidth(ar) > 30


def test_sample_records_suggested_fit_brackets_its_truth():
    """The fit the sample's own header and the CLI's help suggest, from the default start."""
    res = calibrate.fit_record(SAMPLE, TANK, fit=("gamma", "omega", "alpha", "C"))
    for name, truth in SAMPLE_TRUTH.items():
        assert _inside(res, name, truth), (name, res.params[name], res.intervals[name])
    # and it is the optimum: the local optima the global stage also met are clearly worse
    assert all(not a.close and a.cost > 0.5 * float(res.residuals @ res.residuals) for a in res.alternatives)


@pytest.mark.slow
@pytest.mark.parametrize(
    "start",
    [
        {"gamma": 0.05},
        {"gamma": 0.001, "omega": 10.6},
        {"alpha": 0.0, "C": 1.2},
        {"alpha": 1.6, "C": 2.6, "omega": 11.4},
    ],
)
def test_bad_starts_reach_the_same_optimum(start):
    res = calibrate.fit_record(SAMPLE, TANK, fit=("gamma", "omega", "alpha", "C"), start=start)
    for name, truth in SAMPLE_TRUTH.items():
        assert _inside(res, name, truth), (start, name, res.params[name], res.intervals[name])
    # the optimum of the default start, to a thousandth of its half-width (measured alpha 0.550204)
    assert abs(res.params["alpha"] - 0.550204) < 1e-3 * res.half_width("alpha") + 1e-6


def test_a_delay_one_period_off_is_found():
    truth = sloshsim.BauerModel.from_tank(TANK, C=2.0, alpha=0.55, gamma=0.006)
    move = calibrate.ResonantMove(0.003, truth.omega * 0.97, cycles=5, start=0.5)
    rec = calibrate.synthetic_record(
        truth, move, 14.0, tank=TANK, rate=100.0, delay=0.04, force_offset=0.1, seed=3, engine="reference"
    )
    period = truth.natural_period
    start = {"delay": 0.04 + period}  # one slosh period late: a local optimum of the old fit
    res = calibrate.fit_record(rec, truth, tank=TANK, fit=("gamma", "delay"), start=start, window=(move.end, 14.0))
    assert _inside(res, "delay", 0.04) and _inside(res, "gamma", 0.006), res.summary()
    assert abs(res.params["delay"] - 0.04) < 0.05 * period
    # without the global stage the same start stays a period off
    local = calibrate.fit_record(
        rec, truth, tank=TANK, fit=("gamma", "delay"), start=start, window=(move.end, 14.0), search=False
    )
    assert abs(local.params["delay"] - 0.04) > 0.5 * period


@pytest.mark.slow
def test_record_intervals_cover_under_correlated_noise():
    """40 records with force and wave noise correlated over 0.1 s (20 samples): the
    truth inside the 95 % intervals of γ, ω and the two offsets in 90-100 % of them;
    the intervals that assume independent noise cover far less (the test could fail)."""
    truth = sloshsim.BauerModel.from_tank(TANK, C=2.0, alpha=0.55, gamma=0.006)
    move = calibrate.ResonantMove(0.003, truth.omega * 0.97, cycles=5, start=0.5)
    start = {"gamma": 0.008, "omega": truth.omega * 1.01}
    values = {"gamma": truth.gamma, "omega": truth.omega, "force_offset": 0.25, "wave_offset": 1.5e-3}
    hits = dict.fromkeys(values, 0)
    naive = dict.fromkeys(values, 0)
    trials = 40
    for seed in range(trials):
        rec = calibrate.synthetic_record(
            truth,
            move,
            14.0,
            tank=TANK,
            rate=200.0,
            displacement_noise=5e-6,
            force_noise=0.02,
            wave_noise=3e-4,
            force_offset=0.25,
            wave_offset=1.5e-3,
            noise_correlation=0.1,
            seed=seed,
            engine="reference",
        )
        kw = dict(tank=TANK, fit=("gamma", "omega"), start=start, window=(move.end, 14.0), search=False)
        res = calibrate.fit_record(rec, truth, **kw)
        white = calibrate.fit_record(rec, truth, correlated_noise=False, input_samples=0, **kw)
        for k, val in values.items():
            hits[k] += _inside(res, k, val)
            naive[k] += _inside(white, k, val)
    print(f"\ncoverage of 95 % intervals over {trials} records (correlated / independent-noise intervals):")
    for k in values:
        print(f"  {k:<13s} {hits[k]:2d} / {naive[k]:2d}")
    for k in values:
        assert hits[k] >= 0.9 * trials, (k, hits[k])
    assert sum(naive.values()) < 0.8 * len(values) * trials


@pytest.mark.parametrize("start", [{"C": 2.0, "alpha": 3.0, "omega": 10.0}, {"C": 2.0, "alpha": 0.0, "omega": 11.9}])
def test_backbone_fit_does_not_depend_on_its_start(start):
    """What is read off the decay (the window, the segments' first guesses) comes from
    the data and the nominal model, not from the start; the optimum is the same."""
    ref = calibrate.fit_backbone(SAMPLE, TANK, start={"C": 2.0})
    res = calibrate.fit_backbone(SAMPLE, TANK, start=start)
    np.testing.assert_array_equal(res.measured.omega, ref.measured.omega)
    for k in ("omega", "alpha"):
        assert res.params[k] == pytest.approx(ref.params[k], abs=1e-6 * ref.half_width(k))
    assert _inside(res, "alpha", 0.55) and _inside(res, "omega", SAMPLE_TRUTH["omega"])


@pytest.mark.slow
def test_response_fit_from_a_bad_start_finds_the_optimum():
    """From α 0, C 1.2, γ 0.05 one local fit ends at α 4.6, C 2.6 (cost 6.5); the global
    stage at the optimum (cost 0.017) that brackets the sample's truth."""
    start = {"alpha": 0.0, "C": 1.2, "gamma": 0.05}
    res = calibrate.fit_response(SAMPLE.with_name("points.csv"), TANK, start=start, check=False)
    for k in ("alpha", "C", "gamma"):
        assert _inside(res, k, SAMPLE_TRUTH[k]), (k, res.params[k], res.intervals[k])
    assert 0.5 * float(res.residuals @ res.residuals) < 0.02


def test_fast_residuals_are_the_reference_engines():
    """The fit's residuals from the batch engine against the reference engine's (rtol 1e-10)."""
    rec = _data.read_record(SAMPLE)
    st = _common.start_from(TANK, start={"alpha": 0.55, "C": 2.0, "gamma": 0.006})
    mask = rec.t > 2.0
    motion = R.tank_acceleration(rec.t, rec.y, rest_before=3 * st.model.natural_period)
    prob = R._Problem(rec, st, ("gamma", "omega", "delay"), mask, motion, 1e-10)
    fast = R._Fast(prob, omega_max=1.25 * st.model.omega)
    x = np.array([0.006, st.model.omega, 0.013, 0.25, 1.5e-3])
    ref, got = prob.fun(x), fast.fun(x)
    # the residuals are data-scaled (RMS 1 each stream); the engine's truncation at 24 steps
    # a period is 7.6e-8 of the motion (measured 2.0e-7 here, with the force's η̈)
    assert np.max(np.abs(got - ref)) < 2e-6


def test_spectral_peak_of_a_decay():
    from sloshsim.calibrate._backbone import _dominant_frequency

    t = np.arange(0.0, 30.0, 0.01)
    y = np.exp(-0.05 * t) * np.cos(9.0 * t + 0.3) + 0.01 * np.random.default_rng(1).standard_normal(t.size)
    # the peak of a Hann-windowed, 8x zero-padded spectrum, parabola-refined: within 0.2 % here
    assert _dominant_frequency(t, y, 11.0) == pytest.approx(9.0, rel=2e-3)
    assert _dominant_frequency(t[:10], y[:10], 11.0) == 11.0  # too short: the guess it was given


def test_backbone_window_ignores_the_splines_end():
    """A decay whose smoothing spline turns up at the record's last sample (seed 13: an
    acceleration of 5.7 % of the shake's there) had its free window start after the
    record's end, and fit_backbone failed with an IndexError."""
    from sloshsim.calibrate._backbone import _free_window
    from sloshsim.calibrate._record import tank_acceleration

    bb = sloshsim.BauerModel.from_tank(TANK, alpha=0.55, C=2.0, gamma=0.004)
    move = calibrate.ResonantMove(0.006, bb.omega * 0.96, cycles=6, start=0.5)
    dec = calibrate.synthetic_record(bb, move, 36.0, tank=TANK, rate=100.0, wave_offset=1e-3, force_offset=0.2, seed=13)
    rec = _data.read_record(dec)
    t0, t1 = _free_window(rec, tank_acceleration(rec.t, rec.y), bb)
    assert move.end < t0 < move.end + bb.natural_period and t1 == rec.t[-1]
    res = calibrate.fit_backbone(dec, TANK, signal="wave", start={"C": 2.0})
    assert _inside(res, "alpha", 0.55) and _inside(res, "omega", bb.omega)


def test_response_cost_is_continuous_as_a_fold_passes_a_point():
    """A planar point on the upper branch just above its fold (ν 0.9728 against 0.97245):
    raising ω moves the point's ν = Ω/ω past the fold, where the upper branch ends.  The
    point then belongs to the fold, at a cost growing with its ν-distance; without that it
    jumps to the lower branch (amplitude 0.075 against 0.187: a cost step of about 0.18)."""
    from sloshsim import response
    from sloshsim.calibrate import _response

    model = sloshsim.BauerModel.from_tank(TANK, alpha=0.55, C=2.0, gamma=0.01)
    f = 0.004
    tip = min(response.planar_folds(model, f), key=lambda fo: fo.nu)  # the upper branch's end
    nu_p = tip.nu + 3.5e-4
    pr = response.planar(model, np.array([nu_p]), f)
    amp = float(np.nanmax(np.hypot(pr.A[0], pr.B[0])))  # the upper, stable solution
    st = _common.start_from(model)
    data = _response._resolve({"forcing": [f], "nu": [nu_p], "mass_m": [amp * model.radius]}, st)
    prob = _response._Problem(data, st, ("omega",), 0.1, 0.02 * amp, [model.omega])
    scan = model.omega * (1.0 + np.linspace(0.0, 8e-4, 81))
    cost = np.array([0.5 * float(r @ r) for r in (prob.fun(np.array([w])) for w in scan)])
    # the far end of the scan is past the fold: only the lower branch is left at the point's ν
    nu_end = nu_p * model.omega / scan[-1]
    assert nu_end < tip.nu
    left = response.planar(model, np.array([nu_end]), f)
    assert np.nanmax(np.hypot(left.A[0], left.B[0])) < 0.6 * amp
    ev = prob.evaluate(prob.model(np.array([scan[-1]])))
    assert ev.defect[0] == pytest.approx(nu_end - tip.nu, rel=1e-9)  # matched with the fold
    assert cost[0] < 1e-10  # the point is on the branch at the start
    assert np.max(np.abs(np.diff(cost))) < 2e-3  # no step; a ν-step of 1e-5 past the fold costs 1e-3 at most
    assert cost[-1] > 10 * np.max(np.abs(np.diff(cost)))  # and it does cost


def test_a_rotary_point_without_solutions_is_not_offered_the_planar_folds():
    """A rotary point with no candidate at its ν gets the zero solution even where the group's
    planar folds exist (they are candidates of planar points only)."""
    from sloshsim.calibrate import _hb, _response

    model = sloshsim.BauerModel.from_tank(TANK, alpha=0.55, C=2.0, gamma=0.01)
    st = _common.start_from(model)
    data = _response._resolve({"forcing": [0.004], "nu": [0.98], "mass_m": [0.01], "mass_cross_m": [0.01]}, st)
    prob = _response._Problem(data, st, ("gamma",), 0.1, 1e-4, [0.01])
    empty = np.zeros((0, 4))
    none = np.zeros(0)
    sol = _hb.Solutions(np.array([0.98]), [empty], [none], [none], [empty], [none])
    tip = [(0.97, np.array([0.1, 0.02, 0.0, 0.0]))]
    X, defect = prob._choose(sol, 0, "rotary", 0.06, 0.06, tip)
    assert np.array_equal(X, np.zeros(4)) and defect == 0.0
    X, defect = prob._choose(sol, 0, "planar", 0.06, math.nan, tip)  # a planar point takes the fold
    assert np.array_equal(X, tip[0][1]) and defect == pytest.approx(0.01)
