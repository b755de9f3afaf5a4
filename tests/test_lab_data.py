"""Bauer's model on real laboratory data: the ZARM rectangular tank (Bäuerlein & Avila 2021).

The core of scripts/validate_lab.py on the measurements in ../shared/data/lab_rect_zarm/
(not part of the repository; skipped where absent).  The bounds are what the
validation (docs/validation.md) claims: the measured errors with a margin (6.5 % against 7 % for
the largest peak, the one closest to its bound).
"""

import importlib.util
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data" / "lab_rect_zarm"

pytestmark = pytest.mark.skipif(
    not (DATA / "frc_centre_of_mass.csv").is_file(),
    reason=f"the ZARM laboratory data are not at {DATA} (they are kept outside the repository)",
)


@pytest.fixture(scope="module")
def script() -> Iterator[ModuleType]:
    path = ROOT / "scripts" / "validate_lab.py"
    spec = importlib.util.spec_from_file_location("validate_lab", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["validate_lab"] = module
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop("validate_lab", None)


@pytest.fixture(scope="module")
def lab(script: ModuleType) -> Any:
    return script.load(DATA)


@pytest.fixture(scope="module")
def fits(script: ModuleType, lab: Any) -> dict[float, Any]:
    """Constant-damping fits to each pair of amplitudes, keyed by the amplitude held out."""
    return {held: script.fit(lab, tuple(x for x in script.LEVELS if x != held)) for held in script.LEVELS}


def test_points_convert_the_centre_of_mass_to_the_slosh_mass(script: ModuleType, lab: Any) -> None:
    pts = script.points(lab, (0.32,))
    assert len(pts["mass_m"]) == 33
    # X = (m1/m) x_s: the largest X, 5.30 % of L, is a slosh-mass amplitude of 0.0265/0.318 m
    assert pts["mass_m"].max() == pytest.approx(0.0530 * 0.5 / 0.31831, rel=1e-3)
    assert pts["y0_m"][0] == pytest.approx(1.6e-3)
    assert float(script.eta_to_com(script.com_to_eta(2.0))) == pytest.approx(2.0)


def test_fitted_frequency_is_linear_theorys(fits: dict[float, Any]) -> None:
    for res in fits.values():
        assert res.model.omega == pytest.approx(7.7996, rel=0.01)
        assert 0.004 < res.model.gamma < 0.016  # ζ ≈ 0.008 in the decays' tail (NOTES.md)


@pytest.mark.parametrize("held", [0.09, 0.17, 0.32])
def test_leave_one_out_predicts_the_peak(script: ModuleType, lab: Any, fits: dict[float, Any], held: float) -> None:
    # Measured: within 6.5 % in amplitude and 0.7 % in frequency (docs/validation.md).
    X_pred, nu_pred = script.predicted_peak(fits[held].model, held)
    X_meas, nu_meas = script.measured_peak(lab, held)
    assert X_pred == pytest.approx(X_meas, rel=0.07)
    assert nu_pred == pytest.approx(nu_meas, rel=0.01)


def test_held_out_largest_amplitude_curve(script: ModuleType, lab: Any, fits: dict[float, Any]) -> None:
    # The 0.32 % response predicted from 0.09 and 0.17 %: 1.1 % rms over its 33 points.
    assert script.curve_error(fits[0.32].model, lab, 0.32) < 0.05


def test_backbone_follows_the_free_decays(script: ModuleType, lab: Any, fits: dict[float, Any]) -> None:
    decays = script.decays(lab)
    assert len(decays) == 3
    com = np.concatenate([d.com for d in decays])
    om = np.concatenate([d.omega for d in decays])
    s = (com > 1.0) & (com < 5.0)
    assert np.count_nonzero(s) > 100
    model = script.backbone_omega(fits[0.32].model, com[s])
    assert np.max(np.abs(model / om[s] - 1)) < 0.01  # measured: mean errors 0.1 %
    # the softening itself: 4 % of L lowers the frequency by 4 %
    assert np.mean(om[(com > 4) & (com < 5)]) < 0.97 * np.mean(om[(com > 0.5) & (com < 1)])
    # the small-amplitude decay rate is the fitted damping γω (0.06 /s)
    rate = np.mean([d.rate for d in decays])
    assert rate == pytest.approx(fits[0.32].model.gamma * fits[0.32].model.omega, rel=0.15)


def test_drag_fit_is_at_least_as_good_as_constant_damping(script: ModuleType, lab: Any, fits: dict[float, Any]) -> None:
    # δ = 0 is inside the drag fit's parameter space: its optimum cannot cost more.
    if not script.HAS_DRAG:
        pytest.skip("sloshsim.calibrate.fit_response cannot fit 'drag' in this version")
    drag = script.fit(lab, (0.09, 0.17), drag=True)
    assert script.cost(drag) <= script.cost(fits[0.32]) * (1 + 1e-6)
