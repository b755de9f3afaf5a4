"""The measured-motion spline with the estimated noise σ̂ against the true σ.

``tank_acceleration`` smooths at s = σ̂² (n + n_rest), σ̂ from the 4th differences, which
scatters by ~1.6/√n; FITPACK's spline follows the noise when s falls below the noise's sum
of squares, as it does for some seeds without rest (the second test, a known limit).
The record fit (``fit_record``) pads the record with three natural periods of rest,
noiseless samples that s counts too, so s exceeds the record's noise by 18–33 % (500 Hz ×
9 s: 825 of 4500 samples; 100 Hz: 165 of 900) and the spline does not follow it.
Measured over seeds 0–39 (relative RMS acceleration error over the move; knots):

record (3 mm resonant move)          s = n σ̂²             s = n σ² (true σ)    σ̂ (1 + 6.5/√n)
100 Hz × 9 s, 20 µm white (n = 900)  4.3 / 4.9 / 6.6 %    4.1 / 4.9 / 5.8 %    6.2 / 8.7 / 9.7 %
                                     ≤ 51 knots           ≤ 44 knots           ≤ 35 knots
500 Hz × 9 s, 1 µm encoder + 2 µm    0.72 / 0.85 / 0.88 % 0.71 / 0.75 / 0.76 % 0.88 / 1.08 / 1.10 %
                                     ≤ 59 knots           ≤ 59 knots           ≤ 45 knots
500 Hz × 12 s, 20 µm white           3.2 / 5.5 / 6.0 %    3.0 / 3.2 / 4.6 %    5.5 / 5.6 / 5.7 %
                                     ≤ 56 knots           ≤ 56 knots           ≤ 41 knots
100 Hz × 5 s, 20 µm white (n = 500)  3.9 / 4.5 / 4.8 %    3.8 / 4.1 / 4.4 %    8.5 / 9.2 / 10.1 %
                                     ≤ 33 knots           ≤ 30 knots           ≤ 26 knots
1 µm encoder alone, 500 Hz × 9 s     0.36 % (σ̂ = q/√12 exactly), 41 knots, any rule

(median / 90th percentile / worst; the encoder rows with the encoder's zero at a random
place within a step).  The margin ``RigidMotion.from_poses`` uses (no rest
before its samples) would double the record fit's error: more smoothing costs FITPACK
knots, and the quintic's acceleration coarsens faster than the noise recedes.  Without
the padding (``tank_acceleration(t, y)``, as the backbone fit calls it to find the end of
the motion) s = n σ̂² follows the noise for some seeds: at 500 Hz × 12 s with 20 µm,
median 1.8 %, worst 23 % with 535 knots, against 1.6 % / 4.2 % / 229 knots with the true σ,
5.0 % / 6.4 % / 63 knots with the margin and 4.0 % / 5.9 % / 143 knots with a slack
s = σ̂² (n + 5√n) (seeds 0–19; 100 Hz × 9 s: 2.4 / 13.2 % with s = n σ̂², 2.7 / 5.6 % with
the slack).  That slack moved the backbone fit's window on tests/test_calibrate.py's decay
enough to put ω_s 1.03 half-widths off its truth (force), so it is not applied yet.

The displacements are made as ``synthetic_record`` makes ``y_m`` (the motion plus
``displacement_noise`` · N(0, 1) from ``default_rng(seed)``, then rounded to the encoder's
step), without simulating the liquid the column does not depend on.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sloshsim
from sloshsim import calibrate
from sloshsim._measured import _noise_estimate, tank_acceleration

TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
BASE = sloshsim.BauerModel.from_tank(TANK, gamma=0.01)
TRUTH = BASE.replace(gamma=0.005, drag=0.2, omega=BASE.omega * 1.015)  # tests/test_calibrate_rig.py's
MOVE = calibrate.ResonantMove(0.003, TRUTH.omega * 0.97, cycles=5, start=0.5)
PAD = 3 * TRUTH.natural_period  # the record fit's rest before the record
SEEDS = range(12)


def _record(rate: float, duration: float, white: float, step: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(0.0, duration, 1.0 / rate)
    y = MOVE.displacement(t) + white * np.random.default_rng(seed).standard_normal(t.size)
    return t, (step * np.round(y / step) if step > 0 else y)


def _error(t: np.ndarray, motion) -> float:
    """Relative RMS of the spline's acceleration error over the move."""
    inside = (t >= MOVE.start) & (t <= MOVE.end)
    truth = MOVE.acceleration(t)[inside]
    return float(np.sqrt(np.mean((motion.acceleration(t)[inside] - truth) ** 2) / np.mean(truth**2)))


@pytest.mark.parametrize(
    "rate, duration, white, step, worst",
    [
        (100.0, 9.0, 2e-5, 0.0, 0.08),  # synthetic_record's defaults
        (500.0, 9.0, 2e-6, 1e-6, 0.012),  # calibrate.RIG's encoder plus 2 µm of white noise
    ],
)
def test_the_record_fits_spline_with_the_estimated_noise_does_as_well_as_with_the_true_one(
    rate, duration, white, step, worst
):
    sigma = math.sqrt(white**2 + step**2 / 12)
    errors, knots, margins = [], [], []
    for seed in SEEDS:
        t, y = _record(rate, duration, white, step, seed)
        estimated = tank_acceleration(t, y, rest_before=PAD)
        true = tank_acceleration(t, y, noise=sigma, rest_before=PAD)
        e, e_true = _error(t, estimated), _error(t, true)
        # measured (seeds 0-19): at most 1.26 (100 Hz) and 1.14 (500 Hz) times the true σ's error
        assert e < 1.35 * e_true and e < worst, (seed, e, e_true)
        # it does not follow the noise: knots within 18 of the true σ's (a spline that does: hundreds)
        assert estimated.knots <= true.knots + 20, (seed, estimated.knots, true.knots)
        errors.append(e)
        knots.append(estimated.knots)
        m = tank_acceleration(t, y, noise=_noise_estimate(y) * (1 + 6.5 / math.sqrt(t.size)), rest_before=PAD)
        margins.append(_error(t, m))
    # A margin on σ̂ smooths more and is worse here (measured: 1.47 and 1.21 times the median error).
    assert np.median(margins) > 1.15 * np.median(errors)


@pytest.mark.xfail(
    strict=True,
    reason="known limit: without rest, s = n σ̂² follows the noise where σ̂ comes out low (seed 13)",
)
@pytest.mark.parametrize("rate, duration", [(500.0, 12.0), (100.0, 9.0)])
def test_without_rest_the_estimated_noise_does_not_let_the_spline_follow_the_noise(rate, duration):
    # tank_acceleration(t, y) as the backbone fit calls it to find the end of the tank's motion.
    # With s = n σ̂², seed 13 gave 535 knots, 23 % error and a free decay from 11.7 s of 12 s
    # (500 Hz), and 13 % with the decay from 3.20 s, before the move ends (100 Hz).  Measured with
    # s = σ̂² (n + 5√n): worst 5.9 % and 5.6 %, at most 1.5 times the true σ's knots, decay from
    # 3.47-3.51 s; it passes then.
    from sloshsim.calibrate._backbone import _free_window

    class Rec:
        pass

    for seed in range(20):
        t, y = _record(rate, duration, 2e-5, 0.0, seed)
        motion = tank_acceleration(t, y)
        true = tank_acceleration(t, y, noise=2e-5)
        assert _error(t, motion) < 0.08, (seed, _error(t, motion), motion.knots)
        assert motion.knots <= 2 * true.knots, (seed, motion.knots, true.knots)
        rec = Rec()
        rec.t = t  # type: ignore[attr-defined]
        start = _free_window(rec, motion, TRUTH)[0]  # type: ignore[arg-type]
        assert MOVE.end <= start <= MOVE.end + 0.5, (seed, start)
