"""The calibration fits the quadratic damping δ_s (``drag``): damping that grows with amplitude.

Synthetic points come from exact periodic orbits with a known drag
(:func:`sloshsim.calibrate.synthetic_points`, shooting), independent of the
harmonic balance that fits them.
"""

import math

import numpy as np
import pytest

import sloshsim
from sloshsim import calibrate
from sloshsim.calibrate import _hb

TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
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


def test_drag_is_refused_with_rotary_or_erratic_points():
    pts = {
        "forcing": [0.004, 0.004, 0.004, 0.004, 0.004],
        "nu": [0.9, 0.95, 1.0, 1.05, 1.1],
        "mass_m": [1e-3, 2e-3, 5e-3, 2e-3, 1e-3],
        "regime": ["planar", "planar", "rotary", "planar", "planar"],
    }
    with pytest.raises(ValueError, match=r"fit 'drag' needs planar points only .* row 3 is rotary"):
        calibrate.fit_response(pts, TANK, fit=("gamma", "drag"))
    pts["regime"][2] = "erratic"
    with pytest.raises(ValueError, match="row 3 is erratic"):
        calibrate.fit_response(pts, TANK, fit=("gamma", "drag"))
    with pytest.raises(ValueError, match="a start model with drag > 0 needs planar points only"):
        calibrate.fit_response(pts, TANK, fit=("gamma",), start={"drag": 0.2})


def test_drag_search_range_is_linear_from_zero():
    from sloshsim.calibrate._search import Coordinates, search_box

    m = sloshsim.BauerModel.from_tank(TANK, gamma=0.01)
    lo, hi = search_box(("gamma", "drag"), m, Coordinates(("gamma", "drag"), m.kappa, m.order))
    assert lo[1] == 0.0 and hi[1] == 1.0  # linear from 0: "no drag" can be found
