"""Records the calibration cannot use: each refused in one line naming what is wrong.

A constant record, one whose tank never moves (noise only), a dead sensor stream, a
window too short or outside the record — each used to end in a ZeroDivisionError, an
IndexError, scipy's "Residuals are not finite in the initial point", a γ_s fitted to
noise, or (on the command line) a message blaming the tank's sizes.
"""

from __future__ import annotations

import numpy as np
import pytest

import sloshsim
from sloshsim import calibrate, cli
from sloshsim.calibrate._data import write_csv

TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)
TRUTH = sloshsim.BauerModel.from_tank(TANK, gamma=0.01)
MOVE = calibrate.ResonantMove(0.003, TRUTH.omega * 0.97, cycles=5, start=0.5)
T = np.arange(0.0, 10.0, 0.01)
T40 = np.arange(0.0, 40.0, 0.01)


def _const(t=T, **cols):
    return {"t_s": t, **{k: np.full(t.size, v) for k, v in cols.items()}}


@pytest.fixture(scope="module")
def moving():
    """8 s at 100 Hz, the force and the wave, the reference engine (a moving tank, live sensors)."""
    return calibrate.synthetic_record(TRUTH, MOVE, 8.0, tank=TANK, rate=100.0, engine="reference")


# -- fit_record ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "rec",
    [_const(y_m=0.0, force_N=0.0, wave_m=0.0), _const(y_m=0.01, force_N=0.3)],
    ids=["zeros", "constant"],
)
def test_record_fit_refuses_a_constant_record(rec):
    # All zeros used to end in a ZeroDivisionError; a nonzero constant returned the start's γ_s.
    with pytest.raises(ValueError, match=r"does not excite the liquid: the tank's displacement y_m spans \S+ m"):
        calibrate.fit_record(rec, TANK)


def test_record_fit_refuses_a_record_without_motion():
    # Encoder and load-cell noise alone used to give a γ_s with an interval.
    rng = np.random.default_rng(0)
    rec = {"t_s": T, "y_m": 1e-6 * rng.standard_normal(T.size), "force_N": 0.02 * rng.standard_normal(T.size)}
    with pytest.raises(
        ValueError, match=r"does not excite the liquid: .* less than 5 times its noise σ \([\d.]+e-0[67] m\)"
    ):
        calibrate.fit_record(rec, TANK)


def test_record_fit_refuses_a_dead_stream(moving):
    rec = {**moving, "force_N": np.zeros_like(moving["force_N"])}
    with pytest.raises(ValueError, match=r"force_N is constant \(0\) in the window \(2, 6\) s"):
        calibrate.fit_record(rec, TANK, window=(2.0, 6.0))


def test_record_fit_names_a_window_too_short_for_its_parameters(moving):
    # One sample of two streams: 2 residuals for γ_s and two offsets.
    with pytest.raises(
        ValueError, match=r"^window \(1, 1\.005\) s holds 1 sample\(s\) of 2 stream\(s\), too few for 3 parameters"
    ):
        calibrate.fit_record(moving, TANK, window=(1.0, 1.005))
    # γ_s, ω_s, δ_s, delay and an offset and a drift per stream: 8 parameters, 4 samples.
    with pytest.raises(ValueError, match=r"window \(1, 1\.03\) s holds 4 sample\(s\) .* too few for 8 .* at least 5"):
        calibrate.fit_record(moving, TANK, fit=("gamma", "omega", "drag", "delay"), window=(1.0, 1.03), drift=True)


# -- fit_backbone -------------------------------------------------------------------------------


@pytest.mark.parametrize("window", [(100.0, 200.0), (-5.0, -1.0)])
def test_backbone_fit_names_a_window_outside_the_record(moving, window):
    with pytest.raises(ValueError, match=r"^window \(\S+, \S+\) s holds no sample of the record \(0 … 7\.99 s\)"):
        calibrate.fit_backbone(moving, TANK, window=window)


def test_backbone_fit_names_a_window_of_too_few_samples(moving):
    with pytest.raises(ValueError, match=r"window \(7\.9, 100\) s holds 10 sample\(s\) .* needs at least 16"):
        calibrate.fit_backbone(moving, TANK, window=(7.9, 100.0))
    with pytest.raises(ValueError, match=r"window must be \(t0, t1\) with t0 < t1, finite"):
        calibrate.fit_backbone(moving, TANK, window=(3.0, float("nan")))


@pytest.mark.parametrize(
    "rec, column",
    [(_const(T40, y_m=0.01, wave_m=1e-3), "wave_m"), (_const(T40, y_m=0.01, force_N=0.3), "force_N")],
    ids=["wave", "force"],
)
@pytest.mark.parametrize("fit", [("omega",), ("omega", "alpha")])
def test_backbone_fit_refuses_a_constant_record(rec, column, fit):
    # The segment fits used to take a constant for decays with no error (their residuals
    # exactly 0), and the backbone then failed in scipy: "Residuals are not finite".
    with pytest.raises(ValueError, match=rf"{column} is constant \(\S+\) in the window \(0, 39\.99\) s"):
        calibrate.fit_backbone(rec, TANK, fit=fit)


# -- the command line ---------------------------------------------------------------------------


def test_cli_backbone_window_outside_the_record_is_one_line(moving, tmp_path, capsys):
    path = write_csv(tmp_path / "rec.csv", moving, ["a moving tank"])
    argv = ["calibrate", "--record", str(path), "--backbone", "--window", "100", "200", "--out", str(tmp_path / "o")]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err == "sloshsim calibrate: error: window (100, 200) s holds no sample of the record (0 … 7.99 s)\n"


def test_cli_constant_record_says_it_does_not_excite_the_liquid(tmp_path, capsys):
    # It used to blame "tank sizes, amplitudes" (a ZeroDivisionError caught as out of range).
    path = write_csv(tmp_path / "still.csv", _const(y_m=0.0, force_N=0.0), ["the tank at rest"])
    assert cli.main(["calibrate", "--record", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "does not excite the liquid" in err and "tank sizes" not in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()
