"""The record fit against a simulated laboratory rig, and the liquid's centre-of-mass stream.

``calibrate.RIG`` puts every imperfection of a real rig into a synthetic record at
realistic sizes: 500 Hz encoder positions in 1 µm steps, a 40 ms sensor delay, a load
cell in 1/160 N steps with correlated noise, drifting offsets and a structural vibration,
and damping that grows with the amplitude (the model's drag).  The fit starts from the
tank's default model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sloshsim
from sloshsim import calibrate
from sloshsim.calibrate._data import write_csv
from sloshsim.calibrate._motion import _noise_estimate, tank_acceleration

TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
BASE = sloshsim.BauerModel.from_tank(TANK, gamma=0.01)
# The truth lies 1.5 % in frequency, a factor 2 in γ_s and δ_s = 0.2 away from the default start.
TRUTH = BASE.replace(gamma=0.005, drag=0.2, omega=BASE.omega * 1.015)
MOVE = calibrate.ResonantMove(0.003, TRUTH.omega * 0.97, cycles=5, start=0.5)
DURATION = 9.0
WINDOW = (MOVE.end, DURATION)  # the free decay after the move
FIT = ("gamma", "omega", "drag", "delay")


def inside(res, name, value):
    lo, hi = res.intervals[name]
    return lo <= value <= hi


def _truths(res):
    """The truth of every parameter of a fit; the offsets at the drift's origin (the window's mean time)."""
    t_c = float(np.mean(res.t[res.mask]))
    out = {"gamma": TRUTH.gamma, "omega": TRUTH.omega, "drag": TRUTH.drag, "delay": calibrate.RIG["delay"]}
    for s in res.streams:
        out[f"{s}_drift"] = calibrate.RIG[f"{s}_drift"]
        out[f"{s}_offset"] = calibrate.RIG[f"{s}_offset"] + calibrate.RIG[f"{s}_drift"] * t_c
    return out


# -- the rig's effects, each validated and each in the record ------------------------------------


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"force_step": -0.1}, "force_step must be"),
        ({"encoder_step": math.nan}, "encoder_step must be"),
        ({"force_drift": math.inf}, "force_drift must be a finite"),
        ({"cg_offset": math.nan}, "cg_offset must be a finite"),
        ({"cg_noise": -1.0}, "cg_noise must be"),
        ({"vibration_amplitude": -0.01}, "vibration_amplitude must be"),
        ({"vibration_amplitude": 0.01, "vibration_frequency": 60.0}, r"vibration_frequency .* \(0, 50\)"),
        ({"vibration_amplitude": 0.01, "vibration_frequency": 0.0}, "vibration_frequency"),
        ({"streams": ("cg", "pressure")}, "streams"),
        ({"streams": ()}, "streams must name at least one"),
    ],
)
def test_rig_options_refuse_bad_values_by_name(kw, match):
    with pytest.raises(ValueError, match=match):
        calibrate.synthetic_record(TRUTH, MOVE, 1.0, tank=TANK, rate=100.0, **kw)


#: synthetic_record's settings for a record without noise, sampled at 200 Hz.
QUIET = {"rate": 200.0, "displacement_noise": 0.0, "force_noise": 0.0, "wave_noise": 0.0, "cg_noise": 0.0}


def test_cg_needs_the_tank():
    with pytest.raises(ValueError, match="streams 'cg' needs the tank"):
        calibrate.synthetic_record(TRUTH, MOVE, 1.0, rate=100.0, streams=("cg",))


def test_each_rig_effect_is_what_it_says():
    quiet = {**QUIET, "streams": ("force", "wave", "cg"), "engine": "reference"}
    clean = calibrate.synthetic_record(TRUTH, MOVE, 3.0, tank=TANK, **quiet)
    t = clean["t_s"]
    # drift: the offset grows linearly
    drifted = calibrate.synthetic_record(
        TRUTH, MOVE, 3.0, tank=TANK, **quiet, force_offset=0.1, force_drift=0.01, cg_offset=1e-4, cg_drift=-2e-5
    )
    np.testing.assert_allclose(drifted["force_N"] - clean["force_N"], 0.1 + 0.01 * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(drifted["cg_m"] - clean["cg_m"], 1e-4 - 2e-5 * t, rtol=0, atol=1e-15)
    # vibration: one sinusoid of the given amplitude and frequency on the force alone
    shaken = calibrate.synthetic_record(
        TRUTH, MOVE, 3.0, tank=TANK, **quiet, vibration_amplitude=0.03, vibration_frequency=23.0
    )
    d = shaken["force_N"] - clean["force_N"]
    basis = np.column_stack([np.sin(2 * np.pi * 23.0 * t), np.cos(2 * np.pi * 23.0 * t)])
    coef, *_ = np.linalg.lstsq(basis, d, rcond=None)
    np.testing.assert_allclose(basis @ coef, d, rtol=0, atol=1e-12)
    assert math.hypot(*coef) == pytest.approx(0.03, rel=1e-12)
    np.testing.assert_array_equal(shaken["wave_m"], clean["wave_m"])
    # quantisation: the load cell's and the encoder's steps, at most half a step from the truth
    steps = calibrate.synthetic_record(TRUTH, MOVE, 3.0, tank=TANK, **quiet, force_step=1 / 160, encoder_step=1e-6)
    for col, q in (("force_N", 1 / 160), ("y_m", 1e-6)):
        k = steps[col] / q
        np.testing.assert_allclose(k, np.round(k), rtol=0, atol=1e-6)
        assert np.max(np.abs(steps[col] - clean[col])) <= 0.5 * q * (1 + 1e-9)
    # delay: the sensors see the motion's response later
    late = calibrate.synthetic_record(TRUTH, MOVE, 3.0, tank=TANK, **quiet, delay=0.04)
    lag = int(round(0.04 * 200))
    np.testing.assert_allclose(late["cg_m"][lag:], clean["cg_m"][:-lag], rtol=0, atol=1e-9 * np.ptp(clean["cg_m"]))


def test_encoder_steps_set_the_noise_the_spline_smooths_over():
    # Positions in 1 µm encoder steps: the tank stands still in most of the record, so the
    # 4th differences' median reads 0 and the spline used to follow every step (an
    # acceleration error of 0.23 m/s² RMS, twice the acceleration's).  The rounding noise is q/√12.
    t = np.arange(0.0, 6.0, 1 / 500)
    y = 1e-6 * np.round(MOVE.displacement(t) / 1e-6)
    assert _noise_estimate(y) == pytest.approx(1e-6 / math.sqrt(12), rel=1e-6)
    motion = tank_acceleration(t, y, rest_before=3 * TRUTH.natural_period)
    err = motion.acceleration(t) - MOVE.acceleration(t)
    # measured: 4.8e-4 m/s² RMS against 0.11 m/s² of acceleration
    assert np.sqrt(np.mean(err**2)) < 0.01 * np.sqrt(np.mean(MOVE.acceleration(t) ** 2))
    # white noise is not taken for steps
    noisy = MOVE.displacement(t) + 1e-6 * np.random.default_rng(0).standard_normal(t.size)
    assert _noise_estimate(noisy) == pytest.approx(1e-6, rel=0.1)


# -- the liquid's centre of mass -----------------------------------------------------------------


def test_cg_is_the_liquids_centre_of_mass_in_both_engines():
    quiet = {**QUIET, "streams": ("force", "cg")}
    ref = calibrate.synthetic_record(TRUTH, MOVE, 4.0, tank=TANK, engine="reference", **quiet)
    mj = calibrate.synthetic_record(TRUTH, MOVE, 4.0, tank=TANK, engine="mujoco", **quiet)
    # The two engines: measured 1.4e-8 of the largest displacement apart.
    assert np.max(np.abs(mj["cg_m"] - ref["cg_m"])) < 1e-6 * np.max(np.abs(ref["cg_m"]))
    # Newton for the whole liquid (m_s + m0) on the tank: F_y = −(m_s + m0)(ÿ_T + c̈g), the
    # force carrying m0 (rigid_mass defaults to the tank's), c̈g by central differences.
    M = TRUTH.mass + TANK.nonsloshing_mass(1)
    t, cg = ref["t_s"], ref["cg_m"]
    h = t[1] - t[0]
    cg_dd = (cg[2:] - 2 * cg[1:-1] + cg[:-2]) / h**2
    newton = -M * (MOVE.acceleration(t[1:-1]) + cg_dd)
    err = newton - ref["force_N"][1:-1]
    # central differences of a ~1.7 Hz motion at 200 Hz: (ωh)²/12 ≈ 3e-4 of the force
    assert np.max(np.abs(err)) < 2e-3 * np.max(np.abs(ref["force_N"]))


def test_records_read_cg_and_fits_refuse_it_without_a_tank(tmp_path):
    rec = calibrate.synthetic_record(TRUTH, MOVE, 2.0, tank=TANK, rate=50.0, streams=("cg",), engine="reference")
    path = write_csv(tmp_path / "cg.csv", rec, ["centre of mass only"])
    got = calibrate.read_record(path)
    assert got.streams == ("cg",)
    np.testing.assert_allclose(got.cg, rec["cg_m"], rtol=1e-8)
    with pytest.raises(ValueError, match=r"cg_m\) needs the tank's nonsloshing mass"):
        calibrate.fit_record(path, TRUTH, search=False)
    with pytest.raises(ValueError, match="drift must be True or False"):
        calibrate.fit_record(path, TANK, drift=1)


# -- the record fit on the rig ------------------------------------------------------------------


@pytest.fixture(scope="module")
def rig_record():
    # The MuJoCo analog, independent of the reference and batch engines the fit uses.
    return calibrate.synthetic_record(
        TRUTH, MOVE, DURATION, tank=TANK, seed=4, streams=("force", "wave", "cg"), **calibrate.RIG
    )


@pytest.mark.slow
def test_record_fit_on_the_rig_recovers_the_truth_from_the_default_start(rig_record):
    rec = {k: rig_record[k] for k in ("t_s", "y_m", "force_N", "wave_m")}
    res = calibrate.fit_record(rec, TANK, fit=FIT, window=WINDOW, drift=True)
    for name, truth in _truths(res).items():
        assert inside(res, name, truth), (name, res.params[name], res.intervals[name])
    # Measured (seeds 1, 2, 4, 5): 31 of the 32 intervals hold their truth (seed 5's wave
    # drift is 1.19 half-widths off); half-widths 9 % of γ_s, 5 % of δ_s, 7e-5 of ω_s,
    # 0.27–0.29 ms of the delay.
    assert res.half_width("gamma") < 0.1 * TRUTH.gamma and res.half_width("drag") < 0.1 * TRUTH.drag
    assert res.half_width("delay") < 1e-3


@pytest.mark.slow
def test_record_fit_on_the_centre_of_mass_alone_recovers_the_truth(rig_record):
    rec = {k: rig_record[k] for k in ("t_s", "y_m", "cg_m")}
    res = calibrate.fit_record(rec, TANK, fit=FIT, window=WINDOW, drift=True)
    assert res.streams == ("cg",)
    for name, truth in _truths(res).items():
        assert inside(res, name, truth), (name, res.params[name], res.intervals[name])
    # Measured (seeds 1, 2, 4, 5): every interval holds its truth (within 0.83 half-widths);
    # γ_s ± 10–12 % (the force and the wave together: ± 9 %), the delay ± 0.32–0.37 ms.
    assert res.half_width("gamma") < 0.15 * TRUTH.gamma and res.half_width("delay") < 1e-3


def test_a_centre_of_mass_record_fit_draws_its_stream():
    rec = calibrate.synthetic_record(TRUTH, MOVE, 4.0, tank=TANK, rate=50.0, streams=("cg",), engine="reference")
    res = calibrate.fit_record(rec, TANK, search=False)
    fig = res.plot()
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert "liquid c.g., mm" in labels
    ax = fig.axes[labels.index("liquid c.g., mm")]
    measured = next(line for line in ax.get_lines() if line.get_label() == "measured")
    np.testing.assert_allclose(measured.get_ydata(), 1e3 * rec["cg_m"], rtol=1e-12)


@pytest.fixture(scope="module")
def decay():
    # A 6 mm shake near resonance and 28 s of free decay; the truth's α_s 1.5 times the
    # tank's, ω_s 1 % above it.  C_s is the tank's (the backbone sees ¾α_s − ½C_s²).
    truth = BASE.replace(gamma=0.004, drag=0.1, alpha=1.5 * BASE.alpha, omega=1.01 * BASE.omega)
    move = calibrate.ResonantMove(0.006, 0.97 * truth.omega, cycles=6, start=0.5)
    return truth, move


@pytest.mark.slow
@pytest.mark.parametrize("signal", ["wave", "force"])
def test_backbone_fit_on_the_rig_recovers_the_truth_from_the_default_start(decay, signal):
    truth, move = decay
    rec = calibrate.synthetic_record(truth, move, 30.0, tank=TANK, seed=1, **calibrate.RIG)
    res = calibrate.fit_backbone(rec, TANK, signal=signal)
    # Measured (seeds 1, 2, 3), truth 1.0: from the wave α_s 0.991 [0.965, 1.016], 1.003
    # [0.974, 1.032], 0.982 [0.950, 1.014]; from the force 0.9989 [0.9911, 1.0067], 1.0012
    # [0.9933, 1.0090], 1.0061 [0.9989, 1.0133].  Before the fit took off what the segments read
    # of a damped decay (docs/calibration.md §4) the force's were 0.9917 [0.9838, 0.9997] (outside,
    # a strict xfail), 0.9940, 0.9990; before the segments followed the drag's curved envelope and
    # the force's phase drift: 0.968 [0.950, 0.986] and 0.962 [0.947, 0.977].
    assert res.half_width("alpha") < 0.05 * truth.alpha
    assert inside(res, "omega", truth.omega), (res.params, res.intervals)
    assert inside(res, "alpha", truth.alpha), (res.params, res.intervals)


def test_backbone_under_drag_is_unbiased_from_the_wave_and_the_force(decay):
    # Noise-free: what is left is the reading's bias.  Under drag σ falls with the amplitude
    # (the envelope curves, the frequency chirps within a segment, the force's phase lead
    # 2σ/ω drifts) and the decay runs at ω_d = √(ω² − σ²), not on the undamped backbone.
    truth, move = decay
    quiet = {**QUIET, "engine": "reference"}
    rec = calibrate.synthetic_record(truth, move, 30.0, tank=TANK, **quiet)
    for signal in ("wave", "force"):
        res = calibrate.fit_backbone(rec, TANK, signal=signal, fit=("omega", "alpha", "drag"))
        # Measured α_s/truth 1.0002 from both, and so without the drag (the reading's bias taken off
        # the frequencies, docs/calibration.md §4); 1.0006 (wave) and 0.9980 (force) before that,
        # 0.979 and 0.962 before the segments followed the drag.
        assert res.params["alpha"] == pytest.approx(truth.alpha, rel=1e-3), (signal, res.params)
        assert res.params["omega"] == pytest.approx(truth.omega, rel=2e-5), (signal, res.params)
        # The decay rates read γ_s and δ_s apart: measured δ_s 0.1006, 0.1009 and γ_s 0.00399 both.
        assert res.params["drag"] == pytest.approx(truth.drag, rel=0.02), (signal, res.params)
        assert res.params["gamma"] == pytest.approx(truth.gamma, rel=0.02), (signal, res.params)
        assert res.model.drag == res.params["drag"] and res.model.gamma == res.params["gamma"]
        assert res.constant_damping  # once the drag is in, what is left of γ_k is constant
    # δ_s needs a frequency parameter beside it
    with pytest.raises(ValueError, match="fit 'drag' needs one of omega, alpha, C"):
        calibrate.fit_backbone(rec, TANK, fit=("drag",))
