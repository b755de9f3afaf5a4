"""Bad input to the public API: one ValueError line naming the parameter, the value and the range.

Each case is a call users made that escaped as a raw exception, a misleading message,
a huge allocation or a silent acceptance; each is refused up front now.
"""

import warnings

import numpy as np
import pytest

import sloshsim
from sloshsim import AxisymmetricTank, BauerModel, CylindricalTank, Harmonic, LiquidModel, TankMotion, plan, sweep
from sloshsim import response as resp


@pytest.fixture(scope="module")
def model():
    return BauerModel.from_tank(CylindricalTank(0.15, 0.3))


def _nan_band(center, width):
    def radius(z):
        z = np.asarray(z, dtype=float)
        return np.where(np.abs(z - center) < width, np.nan, 0.15 + 0.1 * z)

    return radius


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda m: TankMotion(lateral=0.001), r"^lateral must be an Excitation .*got float"),
        (lambda m: TankMotion(pitch="harmonic"), r"^pitch must be an Excitation .*got str"),
        (
            lambda m: TankMotion(pitch=Harmonic(0.01, 10.0), pivot=1e300),
            r"^pivot must be .*in \[-10000, 10000\].*1e\+300",
        ),
        (
            lambda m: sloshsim.linearize(LiquidModel.from_tank(CylindricalTank(0.15, 0.3), n_modes=1), pivot=1e300),
            r"^pivot must be",
        ),
        (
            lambda m: LiquidModel.from_tank(AxisymmetricTank.sphere(1.0, 1.0), n_modes=11),
            r"^n_modes must be an integer in \[1, 10\].*got 11",
        ),
        (
            lambda m: AxisymmetricTank(_nan_band(0.01, 1e-4), 0.3).omega(1),
            r"^profile radius must be finite .*got nan at height 0\.0099",
        ),
        (
            lambda m: AxisymmetricTank(_nan_band(0.29, 1e-4), 0.3).omega(1),
            r"^profile radius must be finite .*got nan at height 0\.29",
        ),
        (
            lambda m: AxisymmetricTank.sphere(1.0, 1.0, resolution=100000),
            r"^resolution must be an integer in \[4, 256\] \(got 100000\)",
        ),
        (lambda m: plan.shaper(m).apply(plan.min_jerk(0.1, 1.0), duration=-1), r"^duration must be .*\(got -1\)"),
        (lambda m: sloshsim.frequency_response(m, omega="10"), r"^omega must be .*got '10'"),
        (lambda m: sweep.frequency_sweep(m, nu="0.9", forcing=0.01), r"^nu must be .*got '0\.9'"),
        (lambda m: resp.planar(m, nu="0.95", forcing=0.01), r"^nu must be .*got '0\.95'"),
        (lambda m: sloshsim.linearize(m, damping="no"), r"^damping must be True or False \(got 'no'\)"),
        (lambda m: sloshsim.frequency_response(m, 10.0, damping=0), r"^damping must be True or False"),
        (lambda m: sloshsim.linearize(m, inputs=None), r"^inputs must be one of lateral, pitch .*got None"),
        (lambda m: sweep.frequency_sweep(m, [0.9], 0.01, workers=0), r"^workers must be an integer >= 1 \(got 0\)"),
        (lambda m: sweep.frequency_sweep(m, [0.9], 0.01, engine="mujoco", workers=0), r"^workers must be an integer"),
    ],
    ids=[
        "lateral-number",
        "pitch-string",
        "pivot-huge",
        "linearize-pivot-huge",
        "n_modes-beyond-tank",
        "nan-band-low",
        "nan-band-high",
        "resolution-huge",
        "shaper-duration-negative",
        "frequency_response-string",
        "frequency_sweep-string",
        "planar-string",
        "linearize-damping-string",
        "frequency_response-damping-int",
        "linearize-inputs-none",
        "sweep-workers-0",
        "sweep-workers-0-mujoco",
    ],
)
def test_refused_in_one_line_naming_the_parameter(model, call, match):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ValueError, match=match) as info:
            call(model)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("value", [[0.9, "1.0"], np.array(["0.9"]), True, [True, False]])
def test_positive_array_takes_numbers_only(value):
    from sloshsim._validate import positive_array

    with pytest.raises(ValueError, match="^nu must be a finite number > 0"):
        positive_array("nu", value)


@pytest.mark.parametrize("value", [0.9, [0.9, 1], np.array([1, 2], dtype=np.int32), np.float32(0.5), [np.float64(1.0)]])
def test_positive_array_still_takes_numbers(value):
    from sloshsim._validate import positive_array

    assert positive_array("nu", value).dtype == float


def test_a_pivot_at_the_bound_runs_or_diverges_cleanly(model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        motion = TankMotion(pitch=Harmonic(0.01, model.omega), pivot=1e4)
        with pytest.raises(sloshsim.SloshDivergence):
            sloshsim.reference.simulate(model, motion, 0.5)


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_a_run_too_long_for_its_default_sampling_is_refused_before_it_allocates(model, engine):
    # 1e9 s at 50 samples per period would be some 1e11 samples: refused at once, naming the
    # duration and the longest that fits, in either engine.
    with pytest.raises(ValueError, match=r"^duration must be at most [0-9.e+]+ s at the default sampling") as err:
        sloshsim.engines.simulate(engine, model, Harmonic(0.001, 10.0), 1e9)
    assert "got 1e+09 s" in str(err.value) and "t_eval" in str(err.value)
    assert len(str(err.value).splitlines()) == 1
    # The longest duration it names still runs (its sampling only is checked here).
    longest = float(str(err.value).split()[5])
    t = model.default_t_eval(Harmonic(0.001, 10.0), longest)
    assert t.size * model.state_size <= sloshsim._integrate.MAX_DEFAULT_VALUES
