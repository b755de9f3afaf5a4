"""The calibration fits the quadratic damping δ_s (``drag``): damping that grows with amplitude.

Synthetic points come from exact periodic orbits with a known drag
(:func:`sloshsim.calibrate.synthetic_points`, shooting), independent of the
harmonic balance that fits them.
"""

import math
from pathlib import Path

import numpy as np
import pytest

import sloshsim
from sloshsim import calibrate
from sloshsim.calibrate import _batch, _compiled, _data, _hb
from sloshsim.calibrate._record import tank_acceleration

TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
SAMPLE = Path(__file__).resolve().parents[1] / "examples" / "record.csv"
TRUTH = sloshsim.BauerModel.from_tank(TANK, alpha=0.55, C=2.0, gamma=0.004, drag=0.3)
NU = np.array([0.88, 0.93, 0.96, 0.98, 1.0, 1.02, 1.05, 1.12])
#: Three forcing levels: a damping that grows with amplitude is told from a constant one.
FORCING = [0.002, 0.004, 0.008]


def inside(res, name, value):
    lo, hi = res.intervals[name]
    return lo <= value <= hi


@pytest.fixture(scope="module")
def points():
    return calibrate.synthetic_points(TRUTH, FORCING, NU, tank=TANK, noise=0.03, seed=3)


@pytest.fixture(scope="module")
def planar(points):
    keep = np.array(points["regime"]) == "planar"
    return {k: np.asarray(val)[keep] for k, val in points.items() if k not in ("regime", "wave_cross_m")}


@pytest.fixture(scope="module")
def fits(planar):
    with_drag = calibrate.fit_response(planar, TANK, fit=("alpha", "C", "gamma", "drag"), check=False)
    without = calibrate.fit_response(planar, TANK, fit=("alpha", "C", "gamma"), check=False)
    return with_drag, without


def test_slow_flow_with_drag_decays_at_the_equivalent_damping():
    # Linear oscillator (C = α = 0), free planar motion of amplitude R at ν = 1: the slow flow's
    # amplitude rate is −(γ + (4/3π) δ R) R per unit θ (the first harmonic of |sin| sin).
    m = sloshsim.BauerModel(radius=0.15, omega=11.0, C=0.0, alpha=0.0, gamma=0.002, drag=0.5)
    R = 0.2
    X = np.array([R, 0.0, 0.0, 0.0])
    rate = _hb._averaged(m, 1.0, 0.0, X)[1]  # a′ = ⟨sin θ M⁻¹ρ⟩/ν²
    assert rate == pytest.approx(-(m.gamma + 4 / (3 * math.pi) * m.drag * R) * R, rel=1e-3)


@pytest.mark.slow
def test_response_fit_recovers_the_drag_and_gamma_within_intervals(planar, fits):
    res, _ = fits
    assert len(planar["y0_m"]) >= 20 and len(set(np.round(planar["y0_m"], 9))) == 3
    for name in ("gamma", "drag"):
        assert inside(res, name, getattr(TRUTH, name)), (name, res.params[name], res.intervals[name])
    # ... and the drag's interval means something: measured 0.289 ± 0.093 (γ 0.0050 ± 0.0032).
    assert res.half_width("drag") < 0.4 * TRUTH.drag
    assert res.intervals["drag"][0] > 0.0
    assert res.model.drag == res.params["drag"]
    # 3 % noise: the relative RMS is of that order (measured 0.017).
    assert res.relative_rms < 0.05


@pytest.mark.slow
def test_constant_damping_cannot_fit_what_the_drag_fits(fits):
    res, const = fits
    # Measured: relative RMS 0.017 with the drag, 0.108 without (cost 0.013 against 0.060);
    # the constant-damping fit runs off to α_s ≈ 9, C_s ≈ 4 trying to bend the peaks.
    assert const.relative_rms > 2.5 * res.relative_rms
    cost = 0.5 * float(res.residuals @ res.residuals)
    cost_const = 0.5 * float(const.residuals @ const.residuals)
    assert cost_const > 3 * cost


def test_rotary_solutions_with_the_drag_are_there_to_judge_regimes():
    # Harmonic balance carries the drag for rotary motion too (docs/harmonic_balance.md §4a):
    # at the synthetic points' rotary point (f = 0.008, ν = 1.0) the stable swirl is found
    # with the drag, and the regime margins see it.
    sol = _hb.solutions(TRUTH, 0.008, [0.98, 1.0, 1.02])
    assert [len(x) for x in sol.nonplanar] == [0, 1, 0]
    planar_margin, rotary_margin = _hb.margins(sol)
    assert rotary_margin[1] > 0 > planar_margin[1]  # measured 3.8e-3 and −1.3e-3: rotary there
    assert np.all(rotary_margin[[0, 2]] < 0) and np.all(planar_margin[[0, 2]] > 0)


@pytest.mark.slow
def test_drag_is_accepted_with_rotary_or_erratic_points():
    # ... so fit_response takes rotary and erratic regimes with a drag, where it refused them.
    pts = {
        "forcing": [0.004, 0.004, 0.004, 0.004, 0.004],
        "nu": [0.9, 0.95, 1.0, 1.05, 1.1],
        "mass_m": [1e-3, 2e-3, 5e-3, 2e-3, 1e-3],
        "regime": ["planar", "planar", "rotary", "planar", "planar"],
    }
    res = calibrate.fit_response(pts, TANK, fit=("gamma",), start={"drag": 0.2}, search=False, max_nfev=2)
    assert res.model.drag == 0.2
    assert np.all(np.isfinite(res.residuals))


def test_drag_search_range_is_linear_from_zero():
    from sloshsim.calibrate._search import Coordinates, search_box

    m = sloshsim.BauerModel.from_tank(TANK, gamma=0.01)
    lo, hi = search_box(("gamma", "drag"), m, Coordinates(("gamma", "drag"), m.kappa, m.order))
    assert lo[1] == 0.0 and hi[1] == 1.0  # linear from 0: "no drag" can be found


# -- records: the batch engine with the drag, and fit_record -------------------------------------

REC_TRUTH = TRUTH.replace(gamma=0.004, drag=0.3)
MOVE = calibrate.ResonantMove(0.003, REC_TRUTH.omega * 0.97, cycles=5, start=0.5)


@pytest.fixture(scope="module")
def drive():
    # The shipped sample's tank motion, as the drag-free batch-against-reference test drives it
    # (a ResonantMove's window ends limit the fixed step to ~4e-6 with or without the drag).
    rec = _data.read_record(SAMPLE)
    motion = tank_acceleration(rec.t, rec.y, rest_before=3 * REC_TRUTH.natural_period)
    t_rel = rec.t - rec.t[0]

    def acc(tt):
        return motion.acceleration(np.asarray(tt) + rec.t[0])

    return acc, float(t_rel[-1]), t_rel, motion


def test_batch_engine_with_drag_meets_the_reference(drive):
    acc, dur, t, motion = drive
    m = REC_TRUTH
    ref = sloshsim.reference.simulate(
        m, motion.excitation(m.omega), dur, initial="rest", t_eval=t, rtol=1e-12, atol=1e-14
    )
    scale = np.abs(ref.eta).max()
    errors = {}
    for steps in (32, 128):
        b = _batch.PlanarBatch(acc, m.radius, dur, m.omega * 1.1, steps_per_period=steps)
        eta, vel, ddot = b.sample(b.run(m.alpha, m.C, m.gamma, m.omega, m.order, drag=m.drag), t)
        force = -m.mass * (acc(t) + m.radius * ddot[:, 0])
        errors[steps] = (
            np.abs(eta[:, 0] - ref.eta).max() / scale,
            np.abs(vel[:, 0] - ref.eta_dot).max() / np.abs(ref.eta_dot).max(),
            np.abs(force - ref.force[:, 0]).max() / np.abs(ref.force[:, 0]).max(),
        )
    # |η̇| η̇ is only C¹ where η̇ = 0, so the fixed 8th-order step converges as ~h^2.4 there:
    # measured (η, η̇, force) 7.7e-7, 7.2e-7, 9.6e-7 at 32 steps per period (1.9e-8, 1.5e-7,
    # 3.4e-8 without the drag) and 2.6e-8, 2.7e-8, 3.2e-8 at 128: there the drag-free
    # test's tolerances hold.
    assert all(e < 2e-6 for e in errors[32])
    e_eta, e_vel, e_force = errors[128]
    assert e_eta < 1e-7 and e_vel < 1e-6 and e_force < 2e-7
    assert e_eta < errors[32][0] / 10  # converging to the reference: the same equation
    # and the drag matters here: without it the run is far off
    bare = b.sample(b.run(m.alpha, m.C, m.gamma, m.omega, m.order), t)[0]
    assert np.abs(bare[:, 0] - ref.eta).max() > 0.05 * scale


@pytest.mark.skipif(_compiled.kernel() is None, reason=f"no compiled engine: {_compiled.reason()}")
def test_compiled_kernel_with_drag_is_the_numpy_loop(drive):
    acc, dur, _, _ = drive
    m = REC_TRUTH
    b = _batch.PlanarBatch(acc, m.radius, dur, m.omega * 1.1, steps_per_period=16)
    drag = np.array([0.3, 0.0, 1.5, 0.05])
    a = b.run(m.alpha, m.C, m.gamma, m.omega, 2, drag=drag, compiled=False)
    c = b.run(m.alpha, m.C, m.gamma, m.omega, 2, drag=drag)
    np.testing.assert_array_equal(a.diverged, c.diverged)
    scale = np.nanmax(np.abs(a.eta))
    assert np.nanmax(np.abs(a.eta - c.eta)) < 1e-12 * scale
    assert np.nanmax(np.abs(a.eta_ddot - c.eta_ddot)) < 1e-12 * np.nanmax(np.abs(a.eta_ddot))
    # δ_s = 0 is the drag-free run to the bit, compiled and not ...
    gam = np.array([0.004, 0.02])
    for compiled in (True, False):
        free = b.run(m.alpha, m.C, gam, m.omega, 2, compiled=compiled)
        zero = b.run(m.alpha, m.C, gam, m.omega, 2, drag=np.zeros(2), compiled=compiled)
        np.testing.assert_array_equal(free.eta, zero.eta)
        np.testing.assert_array_equal(free.eta_ddot, zero.eta_ddot)
    # ... and so is a compiled run with δ_s = 0 beside runs with drag (the kernel goes run by run)
    free = b.run(m.alpha, m.C, m.gamma, m.omega, 2)
    np.testing.assert_array_equal(free.eta[:, 0], c.eta[:, 1])


@pytest.fixture(scope="module")
def drag_record():
    return calibrate.synthetic_record(
        REC_TRUTH, MOVE, 12.0, tank=TANK, rate=50.0, force_noise=0.02, wave_noise=3e-4, seed=4, engine="reference"
    )


def test_record_fit_recovers_gamma_and_drag_within_intervals(drag_record):
    start = REC_TRUTH.replace(drag=0.0, gamma=0.008)  # drag starts at 0.1, off its bound
    window = (MOVE.end, 12.0)  # the free decay after the move
    res = calibrate.fit_record(drag_record, start, tank=TANK, fit=("gamma", "drag"), window=window)
    for name in ("gamma", "drag"):
        assert inside(res, name, getattr(REC_TRUTH, name)), (name, res.params[name], res.intervals[name])
    # Measured: δ_s 0.307 ± 0.023, γ_s 0.0038 ± 0.0007 (correlation −0.997: one decay, two rates).
    assert res.half_width("drag") < 0.2 * REC_TRUTH.drag
    assert res.model.drag == res.params["drag"]
    # A constant damping cannot follow a decay whose rate falls with the amplitude:
    # measured relative RMS 0.076 against 0.018 (γ_s runs to 0.015).
    const = calibrate.fit_record(drag_record, start, tank=TANK, fit=("gamma",), window=window)
    assert const.relative_rms > 3 * res.relative_rms


# The ZARM tank's constant-damping fit to 0.09 and 0.17 % (scripts/validate_lab.py), at
# A/L = 0.17 % (y0/a = 0.0034): just above ν = 0.9759 the planar response has a small
# solution and, past the fold, a middle one and an upper one (R ≈ 0.20).
ZARM = sloshsim.BauerModel(
    radius=0.25, omega=7.803348002594258, C=1.7861539490512972, alpha=0.5064676294977217, gamma=0.007985231704040884
)
ZARM_F = 0.0034


@pytest.mark.parametrize("drag", [0.0, 1e-4])
def test_upper_planar_solution_past_its_fold_is_in_plane_stable(drag):
    # The slow flow of M⁻¹ρ is not at its fixed point at a harmonic-balance solution: there its
    # in-plane growth was +9.8e-9 (drag 0) and +2.1e-4 (drag 1e-4), and fit_response dropped the
    # upper solution a measured point lies on.  The flow of the Ritz conditions has it as a fixed point.
    m = ZARM.replace(drag=drag)
    nu = 0.9760011788366225
    sol = _hb.solutions(m, ZARM_F, [nu], nonplanar=False)
    R = np.hypot(sol.planar[0][:, 0], sol.planar[0][:, 1])
    g = sol.planar_in_plane[0]
    assert len(R) == 3
    small, middle, upper = np.argsort(R)
    assert R[upper] == pytest.approx(0.20, abs=0.002)
    assert g[small] == pytest.approx(-m.gamma / nu, rel=0.01)
    assert g[middle] > 1e-4
    assert g[upper] < -1e-3


def test_in_plane_flow_is_singular_at_the_harmonic_balance_folds():
    m = ZARM.replace(drag=1e-4)
    folds = sloshsim.response.planar_folds(m, ZARM_F)
    assert len(folds) == 2
    for fo in folds:
        X = np.array([fo.amplitude * math.cos(fo.phase), fo.amplitude * math.sin(fo.phase), 0.0, 0.0])
        J = _hb.planar_in_plane_matrix(m, fo.nu, ZARM_F, X)
        assert abs(np.linalg.det(J)) < 1e-4 * np.max(np.abs(J)) ** 2


@pytest.mark.parametrize("nu", [0.9765, 0.977, 0.978])
def test_in_plane_verdict_agrees_with_floquet_near_the_fold(nu):
    from sloshsim import periodic, stability

    m = ZARM.replace(drag=1e-4)
    pr = sloshsim.response.planar(m, nu, ZARM_F)
    sol = _hb.solutions(m, ZARM_F, [nu], nonplanar=False)
    for X, g in zip(sol.planar[0], sol.planar_in_plane[0]):
        hb = {"A": X[0], "B": X[1], "D": 0.0, "E": 0.0}
        orbit = periodic.shoot(m, nu, ZARM_F, periodic.state_from_amplitudes(m, nu, hb), planar=True)
        floquet = stability.floquet(m, nu, ZARM_F, orbit)
        exact = np.log(np.max(np.abs(floquet.in_plane))) / (2 * np.pi)
        assert (g <= _hb.STABLE_TOL) == (exact <= 0), (X, g, exact)
    assert pr.count[0] == 3
