"""Calibration: synthetic measurements from known parameters, fitted back; file formats and their errors.

The measurements are made independently of the fits that read them: response
points from exact periodic orbits (shooting, Floquet stability), records from
the MuJoCo analog, and one signal written down by hand.  A fit "recovers" a
parameter when the truth lies inside its reported 95 % interval *and* the
interval is narrow enough to mean something.
"""

import inspect
import json
import math
from pathlib import Path

import numpy as np
import pytest

import sloshsim
from sloshsim import calibrate, cli, response, stability
from sloshsim.calibrate import _hb
from sloshsim.calibrate._data import write_csv
from sloshsim.response import FreeOrbits

ROOT = Path(__file__).resolve().parents[1]
TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
TRUTH = sloshsim.BauerModel.from_tank(TANK, alpha=0.55, C=2.0, gamma=0.008)


def inside(res, name, value):
    lo, hi = res.intervals[name]
    return lo <= value <= hi


# -- file formats and their errors -------------------------------------------------------


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


POINTS_OK = "# a comment\ny0_m,frequency_hz,wave_m,regime\n0.0006,1.5,0.002,planar\n0.0006,1.7,,erratic\n"


def test_points_csv_and_mapping_read_alike(tmp_path):
    pts = calibrate.read_points(_write(tmp_path, "p.csv", POINTS_OK))
    assert pts.excitation_kind == "y0_m" and pts.frequency_kind == "frequency_hz" and pts.amplitude_kind == "wave_m"
    np.testing.assert_array_equal(pts.frequency, [1.5, 1.7])
    assert math.isnan(pts.amplitude[1]) and list(pts.regime) == ["planar", "erratic"]
    same = calibrate.read_points(
        {"y0_m": [0.0006, 0.0006], "frequency_hz": [1.5, 1.7], "wave_m": [0.002, None], "regime": ["planar", "erratic"]}
    )
    np.testing.assert_array_equal(same.frequency, pts.frequency)
    np.testing.assert_array_equal(same.amplitude, pts.amplitude)
    assert list(same.regime) == list(pts.regime)


@pytest.mark.parametrize(
    "text, where, what",
    [
        # missing column
        ("# rig 3\ny0_m,wave_m\n0.0006,0.002\n", "header (line 2)", "missing column 'frequency_hz' or 'nu'"),
        # non-numeric cell
        (
            "y0_m,nu,wave_m\n0.0006,0.9,0.002\n0.0006,abc,0.002\n",
            "row 2 (line 3), column 'nu'",
            "'abc' is not a number",
        ),
        # negative amplitude
        ("forcing,nu,mass_m\n0.004,0.9,-0.001\n", "row 1 (line 2), column 'mass_m'", "must be >= 0"),
        # unknown regime
        ("forcing,nu,mass_m,regime\n0.004,0.9,0.001,swirl\n", "row 1 (line 2), column 'regime'", "not a regime"),
        # neither amplitude nor regime
        ("forcing,nu,mass_m\n0.004,0.9,\n", "row 1 (line 2), column 'mass_m'", "empty cell"),
    ],
)
def test_malformed_points_name_row_and_column_in_one_line(tmp_path, text, where, what):
    with pytest.raises(ValueError) as exc:
        calibrate.read_points(_write(tmp_path, "bad.csv", text))
    msg = str(exc.value)
    assert where in msg and what in msg and "\n" not in msg, msg


@pytest.mark.parametrize(
    "text, where, what",
    [
        ("t_s,force_N\n0,0\n", "header (line 1)", "missing column 'y_m'"),
        ("t_s,y_m\n" + "".join(f"{i * 0.01},0\n" for i in range(12)), "header (line 1)", "'force_N' or 'wave_m'"),
        (
            "t_s,y_m,force_N\n0,0,0\n0.01,0,0\n0.01,0,0\n" + "".join(f"{0.02 + i * 0.01},0,0\n" for i in range(10)),
            "row 3 (line 4), column 't_s'",
            "not after the previous row's",
        ),
        ("t_s,y_m,force_N\n0,0,0\n0.01,zero,0\n", "row 2 (line 3), column 'y_m'", "'zero' is not a number"),
    ],
)
def test_malformed_records_name_row_and_column_in_one_line(tmp_path, text, where, what):
    with pytest.raises(ValueError) as exc:
        calibrate.read_record(_write(tmp_path, "bad.csv", text))
    msg = str(exc.value)
    assert where in msg and what in msg and "\n" not in msg, msg


def test_sample_files_are_readable_and_say_they_are_synthetic():
    for name, reader in (("points.csv", calibrate.read_points), ("record.csv", calibrate.read_record)):
        path = ROOT / "examples" / name
        head = path.read_text().splitlines()[0]
        assert head.startswith("# sloshsim sample") and "SYNTHETIC" in head and "made by sloshsim" in head
        assert len(reader(path)) > 10


# -- the tank's path from its measured displacement --------------------------------------------


def test_tank_acceleration_from_noisy_displacement():
    move = calibrate.ResonantMove(0.004, TRUTH.omega * 0.97, cycles=6, start=0.5)
    t = np.arange(0.0, 12.0, 0.01)
    sigma = 5e-6
    y = move.displacement(t) + sigma * np.random.default_rng(3).standard_normal(t.size)
    m = calibrate.tank_acceleration(t, y, rest_before=1.5)
    # The noise estimate from 4th differences: measured 5.01e-6 for 5e-6 (5.06–5.30e-6 over seeds 0–4).
    assert m.noise == pytest.approx(sigma, rel=0.1)
    err = m.acceleration(t) - move.acceleration(t)
    peak = np.max(np.abs(move.acceleration(t)))
    # Measured: RMS error 0.49 % of the peak up to the move's end, 4.2e-4 of it while the tank
    # stands still after it (the record's last period left out: the spline's free end).
    assert np.sqrt(np.mean(err[t < move.end] ** 2)) < 0.01 * peak
    still = (t > move.end) & (t < t[-1] - TRUTH.natural_period)
    assert np.sqrt(np.mean(err[still] ** 2)) < 1e-3 * peak
    # The engine's excitation is the same path.
    ex = m.excitation(20.0)
    assert ex.accel(3.0) == pytest.approx(float(m.acceleration(3.0)), rel=1e-9, abs=1e-12)


# -- harmonic balance and its slow-flow stability against exact answers ----------------------


def test_slow_flow_of_the_linear_oscillator_decays_at_gamma_over_nu():
    lin = TRUTH.replace(alpha=0.0, C=0.0, gamma=0.01)
    nu, f = 0.9, 0.005
    A = nu * nu * f / (1 - nu * nu)  # the undamped linear amplitude is close; growth does not depend on it
    X = np.array([[A, 0.0, 0.0, 0.0], [A, 0.0, 0.001, 0.002]])
    # a' = (1 − ν²) b / (2ν²) − γ a / ν and the same for every component: Re λ = −γ/ν.
    np.testing.assert_allclose(_hb.slow_flow_growth(lin, nu, f, X), -0.01 / nu, rtol=1e-6)


def test_slow_flow_regime_edges_match_the_exact_regime_map():
    m = sloshsim.BauerModel.from_tank(TANK, alpha=2 / 3, gamma=0.005, C=1.8)
    f = 0.005
    rm = stability.regime_map(m, [f], np.linspace(0.95, 1.04, 10))
    exact = [(e.nu, e.below, e.above) for e in rm.edges[0]]
    nus = np.arange(0.955, 1.035, 0.0002)
    pm, rm_ = _hb.margins(_hb.solutions(m, f, nus))
    labels = [_hb.label(a, b) for a, b in zip(pm, rm_)]
    hb = [
        (0.5 * (nus[i - 1] + nus[i]), labels[i - 1], labels[i])
        for i in range(1, len(nus))
        if labels[i] != labels[i - 1]
    ]
    assert [(b, a) for _, b, a in hb] == [(b, a) for _, b, a in exact], (hb, exact)
    # Measured (scripts/bench_calibrate.py): the four edges within 1.4e-4 in ν of Floquet's.
    for (nh, _, _), (ne, _, _) in zip(hb, exact):
        assert abs(nh - ne) < 1e-3, (nh, ne)


def test_free_orbit_family_against_a_free_run():
    fam = FreeOrbits(TRUTH, 0.3)
    lin = FreeOrbits(TRUTH.replace(alpha=0.0, C=0.0), 0.3)
    np.testing.assert_allclose(lin.ratio([0.05, 0.2]), 1.0, rtol=1e-9)
    np.testing.assert_allclose(lin.damping_factor([0.05, 0.2]), 1.0, rtol=1e-6)
    # The period of a long undamped reference run from a turning point, by its zero crossings.
    eta0 = 0.25
    free = TRUTH.replace(gamma=0.0)
    run = sloshsim.reference.simulate(
        free, None, 20.0, initial=[eta0, 0.0, 0.0, 0.0], t_eval=np.linspace(0, 20.0, 20001)
    )
    s = run.eta
    k = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
    tz = run.t[k] - s[k] * (run.t[k + 1] - run.t[k]) / (s[k + 1] - s[k])
    period = (tz[-1] - tz[0]) / (len(tz) - 1)
    # Its first harmonic over one period from the turning point, 512 samples.
    one = sloshsim.reference.simulate(
        free, None, period, initial=[eta0, 0.0, 0.0, 0.0], t_eval=np.arange(512) * period / 512
    )
    A1 = 2 * np.mean(one.eta * np.cos(2 * np.pi * np.arange(512) / 512))
    ratio = 2 * np.pi / period / TRUTH.omega
    # Measured: agreement to 2e-10.
    assert fam.ratio(A1) == pytest.approx(ratio, rel=2e-9)
    # Harmonic balance is 2e-3 off here: the family is not harmonic balance.
    assert abs(fam.ratio(A1) - response.backbone(TRUTH, A1)) > 1e-3


# -- response points --------------------------------------------------------------------------

NU = np.round(np.concatenate([np.linspace(0.86, 0.95, 4), np.arange(0.965, 1.03, 0.007), np.linspace(1.05, 1.2, 4)]), 4)


@pytest.fixture(scope="module")
def points():
    return calibrate.synthetic_points(TRUTH, [0.004, 0.008], NU, tank=TANK, noise=0.03, seed=6)


@pytest.fixture(scope="module")
def response_fit(points):
    # One local fit from the tank's defaults (it reaches the optimum here); the global
    # stage, which costs a minute more, is test_calibrate_global's, from a bad start.
    return calibrate.fit_response(points, TANK, search=False)


@pytest.mark.slow
def test_response_fit_recovers_alpha_c_gamma_within_intervals(points, response_fit):
    res = response_fit
    kinds = set(points["regime"])
    assert kinds == {"planar", "rotary", "erratic"}, kinds
    for name in ("alpha", "C", "gamma"):
        assert inside(res, name, getattr(TRUTH, name)), (name, res.params[name], res.intervals[name])
        # ... and the interval means something: measured half-widths 6 %, 3 %, 4 %.
        assert res.half_width(name) < 0.15 * getattr(TRUTH, name), (name, res.intervals[name])
    # 3 % noise: the relative RMS is of that order (measured 0.019).
    assert 0.01 < res.relative_rms < 0.05
    assert np.all(res.regime_distance[res.regime != ""] == 0.0)


@pytest.mark.slow
def test_response_fit_is_checked_by_exact_orbits(response_fit):
    e = response_fit.exact
    assert e is not None and np.all(np.isfinite(e.amplitude_exact))
    # Harmonic balance against the exact first harmonics: measured up to 1.2 % here.
    assert np.nanmax(e.hb_error) < 0.03
    assert abs(e.relative_rms - response_fit.relative_rms) < 0.01
    # Regimes: every observation consistent with the exact (Floquet) regime map of the fit (measured 28 of 28).
    assert np.mean(e.regime_agrees) >= 0.9
    d = response_fit.to_dict()
    json.dumps(sloshsim.config.jsonable(d), allow_nan=False)
    assert set(d["params"]) == {"alpha", "C", "gamma"}


@pytest.mark.slow
def test_planar_points_only_leave_alpha_and_c_poorly_separated(points):
    keep = np.array(points["regime"]) == "planar"
    planar = {k: np.asarray(val)[keep] for k, val in points.items() if k not in ("regime", "wave_cross_m")}
    res = calibrate.fit_response(planar, TANK, check=False)
    # Not a confident wrong value: the truth is inside, and α, C are nearly one direction
    # (measured corr 0.9998, α's interval ±8).
    assert inside(res, "alpha", TRUTH.alpha) and inside(res, "C", TRUTH.C)
    assert abs(res.corr("alpha", "C")) > 0.95 or res.half_width("alpha") > 0.5
    assert inside(res, "gamma", TRUTH.gamma)


def test_response_fit_refuses_bad_options():
    pts = {"forcing": [0.004, 0.004, 0.004, 0.004], "nu": [0.9, 0.95, 1.05, 1.1], "mass_m": [1e-3, 2e-3, 2e-3, 1e-3]}
    with pytest.raises(ValueError, match="fit must be one of 'alpha', 'C', 'gamma', 'omega'"):
        calibrate.fit_response(pts, TANK, fit=("beta",))
    with pytest.raises(ValueError, match="regime_scale must be a finite number > 0"):
        calibrate.fit_response(pts, TANK, regime_scale=-1)
    with pytest.raises(ValueError, match="4 residuals for 4 parameters"):
        calibrate.fit_response(pts, TANK, fit=("alpha", "C", "gamma", "omega"), check=False)
    still = {**pts, "mass_m": [0.0, 0.0, 0.0, 0.0], "nu": [0.9, 0.95, 1.05, 1.1]}
    with pytest.raises(ValueError, match=r"every in-plane amplitude \(mass_m\) is 0"):
        calibrate.fit_response(still, TANK, fit=("gamma",), check=False)


# -- records ------------------------------------------------------------------------------------

REC_TRUTH = TRUTH.replace(gamma=0.006)
MOVE = calibrate.ResonantMove(0.003, REC_TRUTH.omega * 0.97, cycles=5, start=0.5)
SPLIT = 11.0


@pytest.fixture(scope="module")
def record():
    # The MuJoCo analog: independent of the reference engine that fits it.
    return calibrate.synthetic_record(
        REC_TRUTH,
        MOVE,
        20.0,
        tank=TANK,
        rate=50.0,
        displacement_noise=5e-6,
        force_noise=0.02,
        wave_noise=3e-4,
        force_offset=0.25,
        wave_offset=1.5e-3,
        seed=2,
    )


@pytest.fixture(scope="module")
def record_fit(record):
    # Start 30 % off in damping and 1 % in frequency; α, C known (a backbone would give them).
    start = {"gamma": 0.008, "omega": REC_TRUTH.omega * 1.01}
    return calibrate.fit_record(
        record, REC_TRUTH, tank=TANK, fit=("gamma", "omega"), start=start, window=(MOVE.end, SPLIT)
    )


@pytest.mark.slow
def test_record_fit_recovers_gamma_and_omega_within_intervals(record_fit):
    res = record_fit
    for name in ("gamma", "omega"):
        assert inside(res, name, getattr(REC_TRUTH, name)), (name, res.params[name], res.intervals[name])
    # Measured half-widths: 0.5 % of γ, 1e-4 of ω.
    assert res.half_width("gamma") < 0.05 * REC_TRUTH.gamma
    assert res.half_width("omega") < 1e-3 * REC_TRUTH.omega
    # The offsets on this one record: the force's lies 1.14 half-widths out (the noise's
    # mean over the window is 2.2 of its standard errors here; the old pooled s²(JᵀJ)⁻¹
    # gave the force stream the wave's larger relative noise and a 4x wider interval).
    # Their coverage over 40 records is test_calibrate_global's; here, within 1.5.
    for name, truth in (("force_offset", 0.25), ("wave_offset", 1.5e-3)):
        assert abs(res.params[name] - truth) < 1.5 * res.half_width(name), (name, res.params[name], res.intervals[name])


@pytest.mark.slow
def test_record_fit_on_one_part_predicts_the_rest(record, record_fit):
    res = record_fit
    rest = res.evaluate((SPLIT, 20.0))
    # What noise alone leaves in the rest of the record: the noise over the signal there.
    t = record["t_s"]
    sel = t >= SPLIT
    for stream, sigma in (("force", 0.02), ("wave", 3e-4)):
        signal = res.prediction[stream][sel] - res.params[f"{stream}_offset"]
        floor = sigma / np.sqrt(np.mean(signal**2))
        # Measured: 0.98 × (force) and 1.01 × (wave) the noise floor.
        assert rest[stream] < 1.3 * floor, (stream, rest[stream], floor)
    # The start model does not: its prediction of the rest is several times worse.
    start = REC_TRUTH.replace(gamma=0.008, omega=REC_TRUTH.omega * 1.01)
    run = sloshsim.reference.simulate(
        start, res.trajectory.excitation, float(t[-1] - t[0]), initial="rest", t_eval=t - t[0]
    )
    wave0 = TANK.radius * run.eta / TANK.wave_factor + res.params["wave_offset"]
    bad = np.sqrt(np.mean((wave0[sel] - record["wave_m"][sel]) ** 2)) / np.sqrt(
        np.mean((record["wave_m"][sel] - res.params["wave_offset"]) ** 2)
    )
    assert bad > 5 * rest["wave"]


@pytest.mark.slow
def test_record_fit_finds_a_sensor_delay_and_the_mass_the_sensor_carries():
    # The sensor lags the motion by 12 ms and carries 2 kg of tank structure besides m0.
    m_rigid = TANK.nonsloshing_mass(1) + 2.0
    rec = calibrate.synthetic_record(
        REC_TRUTH,
        MOVE,
        12.0,
        tank=TANK,
        rate=100.0,
        displacement_noise=5e-6,
        force_noise=0.02,
        force_offset=0.25,
        delay=0.012,
        rigid_mass=m_rigid,
        seed=9,
        streams=("force",),
    )
    res = calibrate.fit_record(rec, REC_TRUTH, tank=TANK, fit=("gamma", "delay", "rigid_mass"), start={"gamma": 0.008})
    for name, truth in (("gamma", REC_TRUTH.gamma), ("delay", 0.012), ("rigid_mass", m_rigid)):
        assert inside(res, name, truth), (name, res.params[name], res.intervals[name])
    # Measured half-widths: 70 µs of delay, 0.04 kg.
    assert res.half_width("delay") < 1e-3 and res.half_width("rigid_mass") < 0.4


# -- backbones ------------------------------------------------------------------------------------

BB_TRUTH = TRUTH.replace(gamma=0.004)


@pytest.fixture(scope="module")
def decay():
    move = calibrate.ResonantMove(0.006, BB_TRUTH.omega * 0.96, cycles=6, start=0.5)
    return calibrate.synthetic_record(
        BB_TRUTH, move, 36.0, tank=TANK, rate=100.0, wave_offset=1e-3, force_offset=0.2, seed=3
    )


@pytest.fixture(scope="module")
def force_backbone(decay):
    return calibrate.fit_backbone(decay, TANK, signal="force", start={"C": BB_TRUTH.C})


@pytest.mark.slow
@pytest.mark.parametrize("signal", ("wave", "force"))
def test_backbone_of_a_free_decay_gives_alpha_back(decay, force_backbone, signal):
    res = (
        force_backbone
        if signal == "force"
        else calibrate.fit_backbone(decay, TANK, signal=signal, start={"C": BB_TRUTH.C})
    )
    # The force's α: test_backbone_alpha_from_the_force_holds_its_truth.
    for name in ("omega", "alpha", "gamma") if signal == "wave" else ("omega", "gamma"):
        assert inside(res, name, getattr(BB_TRUTH, name)), (name, res.params[name], res.intervals[name])
    # Measured half-widths of α: 0.01 (wave), 0.0008 (force).
    assert res.half_width("alpha") < 0.05
    if signal == "wave":
        assert res.constant_damping


@pytest.mark.slow
def test_backbone_alpha_from_the_force_holds_its_truth(force_backbone):
    # Measured 0.54968 [0.54885, 0.55050].  Before the fit took off what the segments read of a
    # damped decay beyond √(ω² − σ²) (about −1.06 γ_s² ω_s at A = 0.35, docs/calibration.md §4) the
    # force's α was 0.0008 low noise-free and, its interval narrow, outside here (a strict xfail).
    assert inside(force_backbone, "alpha", BB_TRUTH.alpha), (force_backbone.params["alpha"], force_backbone.intervals)


@pytest.mark.slow
def test_backbone_from_the_force_reads_a_constant_damping_as_constant(force_backbone):
    # Over seeds 0-9 of this decay γ₂ averages +0.04 of its 95 % half-width (RMS 0.54), one of the ten
    # outside; with the harmonics' decay rates tied to k σ it averaged +0.66 and four were outside.
    res = force_backbone
    assert res.constant_damping
    # Harmonic balance alone would be biased: its backbone is 0.4 % off the exact one at A ≈ 0.3,
    # and its α lies outside the exact fit's interval.
    assert 1e-3 < res.hb_error < 1e-2
    assert not inside(res, "alpha", res.hb_params["alpha"])
    assert res.measured.amplitude.max() > 0.25


@pytest.mark.slow
def test_backbone_damping_of_each_segment_is_exact_on_a_noise_free_decay():
    """Constant damping read segment by segment from the force and the wave, noise-free (reference engine).

    Measured: |γ_k/γ_s − 1| at most 2.3e-4 (force) and 1.8e-4 (wave) over 18 segments from A = 0.32
    down to 0.09.  With each harmonic's decay rate tied to k σ the force read 1.8 % high at the
    largest amplitude and 0.7 % at A = 0.26, the wave 1.9e-3 low at the largest.
    """
    move = calibrate.ResonantMove(0.006, BB_TRUTH.omega * 0.96, cycles=6, start=0.5)
    rec = calibrate.synthetic_record(
        BB_TRUTH,
        move,
        36.0,
        tank=TANK,
        rate=100.0,
        displacement_noise=0.0,
        force_noise=0.0,
        wave_noise=0.0,
        engine="reference",
    )
    for signal, bound in (("force", 5e-4), ("wave", 5e-4)):
        res = calibrate.fit_backbone(rec, TANK, signal=signal, start={"C": BB_TRUTH.C}, search=False)
        err = res.damping / BB_TRUTH.gamma - 1
        assert res.measured.amplitude.max() > 0.3 and len(err) >= 15, (signal, res.measured.amplitude)
        assert np.max(np.abs(err)) < bound, (signal, err)
        # The backbone too: measured α_s 0.55000 from either signal (0.5492 before the fit took off
        # what the segments read of a damped decay beyond √(ω² − σ²), docs/calibration.md §4).
        assert abs(res.params["alpha"] - BB_TRUTH.alpha) < 1e-4, (signal, res.params)
        assert abs(res.params["omega"] / BB_TRUTH.omega - 1) < 1e-6, (signal, res.params)


def test_backbone_shows_amplitude_dependent_damping():
    # A free decay written down by hand: constant frequency, damping ratio γ0 + γ2 A².
    model = TRUTH.replace(alpha=0.0, C=0.0)
    w, g0, g2 = model.omega, 0.004, 0.05
    t = np.arange(0.0, 40.0, 0.01)
    # dA/dt = −(γ0 + γ2 A²) ω A has the closed form A² = γ0 c e^(−2γ0ωt) / (1 − γ2 c e^(−2γ0ωt)).
    A0 = 0.3
    c = A0**2 / (g0 + g2 * A0**2)
    e = np.exp(-2 * g0 * w * t)
    A = np.sqrt(g0 * c * e / (1 - g2 * c * e))
    eta = A * np.cos(w * t)
    rec = {
        "t_s": t,
        "y_m": np.zeros_like(t),
        "wave_m": TANK.radius * eta / TANK.wave_factor + 1e-4 * np.random.default_rng(0).standard_normal(t.size),
    }
    res = calibrate.fit_backbone(rec, model, tank=TANK, fit=("omega",))
    assert not res.constant_damping
    lo, hi = res.damping_slope_interval
    assert lo <= g2 <= hi, (g2, lo, hi)
    assert inside(res, "omega", w)


# -- the command line and the package -------------------------------------------------------------


def test_cli_calibrate_writes_json_and_png(tmp_path, capsys):
    pts = {"forcing": [0.004] * 6, "nu": [0.86, 0.9, 0.94, 1.06, 1.1, 1.14]}
    lin = response.planar(TRUTH, pts["nu"], 0.004)
    pts["mass_m"] = np.abs(lin.select("in-phase"))
    pts["mass_m"] = np.where(np.isnan(pts["mass_m"]), np.abs(lin.select("out-of-phase")), pts["mass_m"]) * 0.15
    path = write_csv(tmp_path / "pts.csv", pts, ["test points"])
    code = cli.main(["calibrate", str(path), "--fit", "gamma", "--no-check", "--out", str(tmp_path / "out"), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert set(d["params"]) == {"gamma"} and d["kind"] == "response"
    assert (tmp_path / "out" / "calibration.json").exists() and (tmp_path / "out" / "calibration.png").exists()
    assert json.loads((tmp_path / "out" / "calibration.json").read_text())["params"] == d["params"]


@pytest.mark.parametrize(
    "argv, what",
    [
        (["calibrate"], "give a points file"),
        (["calibrate", "--backbone", "x.csv"], "--backbone reads a free decay"),
    ],
)
def test_cli_calibrate_refuses_in_one_line(argv, what, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert what in err and err.count("\n") == 1


def test_cli_calibrate_malformed_file_exit_2_names_row_and_column(tmp_path, capsys):
    path = _write(tmp_path, "bad.csv", "t_s,y_m,force_N\n0,0,0\n0.01,0,0\n0.005,0,0\n")
    assert cli.main(["calibrate", "--record", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "row 3 (line 4), column 't_s'" in err and err.count("\n") == 1


def test_calibrate_is_documented_and_lazy():
    assert "calibrate" in sloshsim.__all__ and sloshsim.calibrate is calibrate
    missing = [
        name
        for name in calibrate.__all__
        if (inspect.isfunction(getattr(calibrate, name)) or inspect.isclass(getattr(calibrate, name)))
        and not (getattr(calibrate, name).__doc__ or "").strip()
    ]
    assert not missing


def test_centre_of_mass_points_fit_as_the_slosh_mass_they_are():
    """cg_m = m_s/(m_s + m0) × mass_m: the same points given as the liquid's centre of mass
    fit to the same parameters (to round-off), and without a tank they are refused."""
    truth = TRUTH
    pts = calibrate.synthetic_points(
        truth, [0.004], np.array([0.9, 0.95, 0.98, 1.02, 1.05, 1.1]), tank=TANK, wave=False
    )
    keep = np.asarray(pts["regime"]) == "planar"
    assert np.count_nonzero(keep) >= 4
    planar = {k: np.asarray(pts[k])[keep] for k in ("y0_m", "frequency_hz", "mass_m")}
    factor = truth.mass / (truth.mass + TANK.nonsloshing_mass(1))
    assert 0.0 < factor < 1.0
    cg = {"y0_m": planar["y0_m"], "frequency_hz": planar["frequency_hz"], "cg_m": factor * planar["mass_m"]}
    from sloshsim.calibrate import _common, _response

    st = _common.start_from(TANK)
    # read as the same slosh-mass amplitudes, to round-off
    np.testing.assert_allclose(_response._resolve(cg, st).amp, _response._resolve(planar, st).amp, rtol=1e-14)
    a = calibrate.fit_response(planar, TANK, fit=("alpha", "gamma"), check=False, search=False)
    b = calibrate.fit_response(cg, TANK, fit=("alpha", "gamma"), check=False, search=False)
    for k in ("alpha", "gamma"):  # the same optimum: round-off in the data moves it by 2e-9 relative
        assert b.params[k] == pytest.approx(a.params[k], abs=1e-6 * a.half_width(k))
        assert b.half_width(k) == pytest.approx(a.half_width(k), rel=1e-6)
    assert b.amplitude_kind == "cg_m"
    np.testing.assert_allclose(b.amplitude, cg["cg_m"], rtol=1e-12)
    with pytest.raises(ValueError, match=r"centre-of-mass amplitudes \(cg_m\) need the tank's nonsloshing mass"):
        calibrate.fit_response(cg, truth, fit=("gamma",), check=False)
    with pytest.raises(ValueError, match="has both 'mass_m' and 'cg_m'"):
        calibrate.fit_response({**planar, "cg_m": cg["cg_m"]}, TANK, check=False)


def test_a_rectangular_tank_is_calibrated_from_its_wall_waves():
    """The fits take any tank: a box's linear theory starts the fit, its wave factor K1 converts
    the wall waves, its m0 the centre of mass; the truth is recovered within the intervals."""
    box = sloshsim.RectangularTank(length=0.5, breadth=0.2, fill_height=0.4)
    truth = sloshsim.BauerModel.from_tank(box, alpha=0.3, gamma=0.008)
    nu = np.array([0.9, 0.93, 0.96, 1.03, 1.06, 1.1])
    pts = calibrate.synthetic_points(truth, [0.002, 0.004], nu, tank=box, noise=0.0)
    keep = np.asarray(pts["regime"]) == "planar"
    assert np.count_nonzero(keep) >= 10
    planar = {k: np.asarray(pts[k])[keep] for k in ("y0_m", "frequency_hz", "wave_m")}
    rng = np.random.default_rng(4)
    planar["wave_m"] = planar["wave_m"] * (1 + 0.01 * rng.standard_normal(len(planar["wave_m"])))
    res = calibrate.fit_response(planar, box, fit=("alpha", "gamma"), check=False)
    assert res.model.omega == truth.omega and res.model.C == pytest.approx(box.mode_paraboloid_parameter(1))
    for k in ("alpha", "gamma"):
        lo, hi = res.intervals[k]
        assert lo <= getattr(truth, k) <= hi, (k, res.params[k], res.intervals[k])
    with pytest.raises(ValueError, match="tank must be a tank"):
        calibrate.fit_response(planar, truth, tank="box", check=False)  # type: ignore[arg-type]
