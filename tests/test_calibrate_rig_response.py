"""The response fit against response points as a laboratory would measure them.

``synthetic_points`` with a lab's imperfections: 3 % amplitude noise, the drive's
frequency known to 5e-4 (``frequency_jitter``), a drag δ_s in the truth, and both
branches where the response is bistable (``branches="all"``), dense around the fold
of the upper level.  The truth's rotary and erratic points are left out: the fit here
is of the planar points a rig measures (harmonic balance now carries the drag for rotary
points too, docs/harmonic_balance.md §4a, which this test does not use yet).
The fit starts from the tank's default model.
"""

from __future__ import annotations

import numpy as np
import pytest

import sloshsim
from sloshsim import calibrate

TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
TRUTH = sloshsim.BauerModel.from_tank(TANK, alpha=0.55, C=2.0, gamma=0.004, drag=0.1)
# y0/a = 0.003 has no fold; 0.008 is bistable over ν = 0.952-0.961 (harmonic balance), jumping
# between 0.957 and 0.958; its upper planar branch swirls (rotary, then erratic up to 0.98).
FORCING = [0.003, 0.008]
NU = [0.88, 0.92, 0.94, 0.95, 0.954, 0.958, 0.962, 0.966, 0.97, 0.98, 1.0, 1.04, 1.1]
FIT = ("alpha", "C", "gamma", "drag")


def test_lab_options_refuse_bad_values_by_name():
    with pytest.raises(ValueError, match="frequency_jitter must be"):
        calibrate.synthetic_points(TRUTH, [0.003], [0.9], tank=TANK, frequency_jitter=-1e-3)
    with pytest.raises(ValueError, match="branches"):
        calibrate.synthetic_points(TRUTH, [0.003], [0.9], tank=TANK, branches="upper")


def test_frequency_jitter_moves_the_recorded_frequency_only():
    kw = {"tank": TANK, "noise": 0.0, "seed": 5}
    exact = calibrate.synthetic_points(TRUTH, [0.003], [0.9], **kw)
    jittered = calibrate.synthetic_points(TRUTH, [0.003], [0.9], frequency_jitter=1e-3, **kw)
    np.testing.assert_array_equal(jittered["wave_m"], exact["wave_m"])
    ratio = jittered["frequency_hz"] / exact["frequency_hz"] - 1
    assert np.all(ratio != 0) and np.all(np.abs(ratio) < 5e-3)
    np.testing.assert_allclose(exact["frequency_hz"], 0.9 * TRUTH.omega / (2 * np.pi), rtol=1e-14)


@pytest.fixture(scope="module")
def lab_points():
    pts = calibrate.synthetic_points(
        TRUTH, FORCING, NU, tank=TANK, noise=0.03, frequency_jitter=5e-4, branches="all", seed=1
    )
    keep = np.asarray(pts["regime"]) == "planar"
    planar = {k: np.asarray(v)[keep] for k, v in pts.items() if k not in ("regime", "wave_cross_m")}
    return pts, planar


@pytest.mark.slow
def test_response_fit_on_lab_points_recovers_the_truth_from_the_default_start(lab_points):
    pts, planar = lab_points
    regimes = list(pts["regime"])
    # the truth has rotary and erratic points here, left out of the drag fit
    assert regimes.count("rotary") >= 2 and regimes.count("erratic") >= 2 and len(planar["y0_m"]) >= 20
    # both branches at ν = 0.958 of the upper level: a point below the jump and one above it
    nu = planar["frequency_hz"] * 2 * np.pi / TRUTH.omega
    both = (planar["y0_m"] > 0.005 * TRUTH.radius) & (np.abs(nu - 0.958) < 0.002)
    assert np.count_nonzero(both) == 2 and np.ptp(planar["wave_m"][both]) > 0.5 * np.max(planar["wave_m"][both])
    res = calibrate.fit_response(planar, TANK, fit=FIT, check=False)
    for name in FIT:
        lo, hi = res.intervals[name]
        assert lo <= getattr(TRUTH, name) <= hi, (name, res.params[name], res.intervals[name])
    # Measured (seed 1, 21 planar points): α_s 3.27 [−2.54, 9.09], C_s 2.95 [1.35, 4.56],
    # γ_s 0.0056 [0.0011, 0.0100], δ_s 0.085 [0.011, 0.160]; relative RMS 0.018.  Planar
    # points see α_s and C_s mostly through β = κα_s − ½C_s² (their intervals are wide);
    # rotary points would separate them (not measured with the drag yet).
    assert res.intervals["drag"][0] > 0.0  # the drag is seen
    assert res.relative_rms < 0.05  # 3 % noise
