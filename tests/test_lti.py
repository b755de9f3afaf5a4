"""Linear models for control design: against the nonlinear engine, the potential flow, closed-form poles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _harmonics import forced_component

from sloshsim import (
    BauerModel,
    CylindricalTank,
    Harmonic,
    LiquidModel,
    TankMotion,
    cli,
    frequency_response,
    linearize,
    potential,
    total,
)

TANK = CylindricalTank(radius=0.15, fill_height=0.3)
N = 3
LIQUID = LiquidModel.from_tank(TANK, n_modes=N)
#: Between and beyond the first three resonances (ω2/ω1 = 1.70, ω3/ω1 = 2.15, ω4/ω1 = 2.52).
NUS = (0.4, 1.3, 1.9, 2.35, 3.0)


@pytest.mark.parametrize("pivot", [0.0, -0.15])
@pytest.mark.parametrize("motion", ["lateral", "pitch"])
def test_linear_model_is_the_potential_flow_with_the_same_modes(motion, pivot):
    Om = np.array(NUS) * LIQUID.omega
    pf = potential.cylinder_response(TANK, Om, motion=motion, n_modes=N, pivot=pivot)
    for output, want in (("force", pf.force), ("moment", pf.moment)):
        got = frequency_response(LIQUID, Om, motion=motion, output=output, pivot=pivot)
        # Measured 1.5e-15 … 7.7e-11 (the potential flow's quadrature); the issue asks 1e-6.
        assert np.max(np.abs(got - want) / np.abs(want)) <= 5e-10


@pytest.mark.slow
@pytest.mark.parametrize("motion", ["lateral", "pitch"])
def test_linear_model_is_the_small_amplitude_response_of_the_nonlinear_engine(motion):
    # Undamped: the run from rest is the forced response plus free oscillations at ω_n,
    # which a least-squares fit separates exactly.
    amp = 2e-6 * TANK.radius if motion == "lateral" else 2e-6
    w = LIQUID.frequencies
    for nu in NUS:
        Om = nu * w[0]
        ex = Harmonic(amp, Om)
        mo = TankMotion(lateral=ex) if motion == "lateral" else TankMotion(pitch=ex)
        duration = 40 * 2 * math.pi / w[0]
        t = np.linspace(0.0, duration, 4001)
        run = total.simulate(LIQUID, mo, duration, t_eval=t, initial="rest", rtol=1e-11, atol=1e-15)
        for col, output in ((0, "force"), (0, "moment")):
            signal = run.force[:, col] if output == "force" else run.moment[:, col]
            got = forced_component(t, signal, Om, w) / amp
            want = frequency_response(LIQUID, Om, motion=motion, output=output)
            # Measured up to 4e-8 (nonlinear terms of order C² η² at η ~ 2e-6, and the fit).
            assert abs(got - want) <= 1e-6 * abs(want), (motion, nu, output, got, want)


@pytest.mark.slow
def test_damping_and_the_sphere_in_the_linear_model_are_the_engines():
    # Damped modes and a damped sphere: the transients die out (γω t ≫ 1), the steady
    # pitch response is the linear model's, its sphere term c_s ψ̇ included.
    liquid = LiquidModel.from_tank(TANK, n_modes=2, gamma=0.05, sphere_damping=0.05)
    amp, Om = 1e-5, 1.3 * liquid.omega
    mo = TankMotion(pitch=Harmonic(amp, Om))
    duration = 150 * 2 * math.pi / liquid.omega
    t = np.linspace(duration - 20 * 2 * math.pi / Om, duration, 2001)
    run = total.simulate(liquid, mo, duration, t_eval=t, initial="rest", rtol=1e-11, atol=1e-15)
    for output, signal in (("force", run.force[:, 0]), ("moment", run.moment[:, 0])):
        got = forced_component(t, signal, Om, []) / amp
        want = frequency_response(liquid, Om, motion="pitch", output=output)
        assert abs(got - want) <= 1e-6 * abs(want), (output, got, want)
    # The sphere matters here: without its damper the moment is another.
    bare = frequency_response(liquid.replace(sphere_damping=0.0), Om, motion="pitch", output="moment")
    assert abs(bare - frequency_response(liquid, Om, motion="pitch", output="moment")) > 1e-3 * abs(bare)


def test_poles_are_the_modes():
    undamped = linearize(LIQUID, damping=False, format="matrices")
    modes = undamped.poles()
    slosh = modes[np.abs(modes) > 1e-9]
    np.testing.assert_allclose(np.sort(slosh.imag[slosh.imag > 0]), LIQUID.frequencies, rtol=1e-13)
    assert np.max(np.abs(slosh.real)) <= 1e-12 * LIQUID.frequencies[-1]
    assert np.sum(np.abs(modes) <= 1e-9) == 2  # the pitch angle's double integrator
    damped = LiquidModel.from_tank(TANK, n_modes=N, gamma=[0.01, 0.02, 0.05], sphere_damping=0.1)
    p = linearize(damped, format="matrices").poles()
    for n, mode in enumerate(damped.modes):
        z, w = mode.gamma, mode.omega
        want = complex(-z * w, w * math.sqrt(1 - z * z))
        assert np.min(np.abs(p - want)) <= 1e-12 * w, (n, want)
    assert np.min(np.abs(p + damped.sphere_damping / damped.sphere_inertia)) <= 1e-12 * LIQUID.frequencies[-1]
    lateral = linearize(LIQUID, inputs="lateral", format="matrices")
    assert lateral.states == tuple(f"{q}{n}" for n in (1, 2, 3) for q in ("x", "xdot"))
    assert lateral.inputs == ("ydd",) and lateral.outputs == ("F_y", "M_z")


def test_the_static_and_the_high_frequency_limits():
    # Pitch held still: the moment is the hydrostatic one of the N modes' shifted masses.
    slow = frequency_response(LIQUID, 1e-4 * LIQUID.omega, motion="pitch", output="moment")
    n = np.arange(1, N + 1)
    g = TANK.gravity
    assert slow.real == pytest.approx(g * np.sum(TANK.slosh_mass(n) * g / TANK.omega(n) ** 2), rel=1e-7)
    # Shaken fast, the slosh masses stay put: F_y = m0 Ω² Y (the added mass of the rigid part).
    fast = frequency_response(LIQUID, 1e4 * LIQUID.omega, motion="lateral", output="force")
    assert fast.real / (1e4 * LIQUID.omega) ** 2 == pytest.approx(LIQUID.rigid_mass, rel=1e-6)


def test_python_control_accepts_the_model():
    control = pytest.importorskip("control", reason="python-control is optional (pip install control)")
    sys = linearize(LIQUID, format="control")
    assert sys.ninputs == 2 and sys.noutputs == 2
    assert list(sys.input_labels) == ["ydd", "phidd"] and list(sys.output_labels) == ["F_y", "M_z"]
    Om = np.array([0.5, 1.5]) * LIQUID.omega
    resp = control.frequency_response(sys, Om)
    H = np.asarray(resp.complex)[0, 0] * (1j * Om) ** 2  # F_y per unit lateral displacement
    np.testing.assert_allclose(H, frequency_response(LIQUID, Om), rtol=1e-12)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    control.bode(sys[0, 0], omega=Om)
    plt.close("all")


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="input must be one of 'lateral', 'pitch'"):
        linearize(LIQUID, inputs=("yaw",))
    with pytest.raises(ValueError, match="outputs must name at least one"):
        linearize(LIQUID, outputs=())
    with pytest.raises(ValueError, match="format must be one of"):
        linearize(LIQUID, format="matlab")
    with pytest.raises(ValueError, match="omega must be a finite number > 0"):
        frequency_response(LIQUID, [10.0, -1.0])
    with pytest.raises(ValueError, match="liquid_model must be a LiquidModel or a BauerModel"):
        linearize("a tank")


def test_bode_command_writes_plot_csv_and_json(tmp_path, capsys):
    out = tmp_path / "bode.png"
    assert (
        cli.main(
            [
                "bode",
                "--radius",
                "0.15",
                "--fill-height",
                "0.3",
                "--modes",
                "2",
                "--motion",
                "pitch",
                "--points",
                "50",
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    import json

    data = json.loads(capsys.readouterr().out)
    assert out.stat().st_size > 0 and out.with_suffix(".csv").stat().st_size > 0
    assert len(data["frequency_hz"]) == 50 and len(data["modes_hz"]) == 2
    csv = np.loadtxt(out.with_suffix(".csv"), delimiter=",", skiprows=1)
    liquid = LiquidModel.from_tank(TANK, n_modes=2, gamma=0.01)
    H = frequency_response(liquid, 2 * np.pi * csv[:, 0], motion="pitch", output="moment")
    np.testing.assert_allclose(csv[:, 7] + 1j * csv[:, 8], H, rtol=1e-9)
    assert cli.main(["bode", "--out", str(tmp_path / "b.txt")]) == 2
    assert "--out must end in .png" in capsys.readouterr().err


# -- an undamped mode driven exactly at its natural frequency: an infinite response ----------------

#: The undamped models (from_tank's default γ = 0) whose first mode is at TANK.omega(1) exactly.
UNDAMPED = {
    "1 mode": LiquidModel.from_tank(TANK, n_modes=1),
    "3 modes": LIQUID,
    "BauerModel": BauerModel.from_tank(TANK),
}


def _first_mode(model):
    return (model.mass, model.omega) if isinstance(model, BauerModel) else (model.slosh_masses[0], model.omega)


@pytest.mark.parametrize("output", ["force", "moment"])
@pytest.mark.parametrize("motion", ["lateral", "pitch"])
@pytest.mark.parametrize("name", list(UNDAMPED))
def test_an_undamped_mode_at_its_natural_frequency_is_an_infinite_response(name, motion, output):
    model = UNDAMPED[name]
    w1 = TANK.omega(1)
    assert _first_mode(model)[1] == w1
    kw = {"motion": motion, "output": output}
    # One sweep through the pole: no exception, the pole infinite with an undefined phase, the rest finite.
    Om = np.array([0.5, 1.0, 1.3, 3.0]) * w1
    assert Om[1] == w1
    H = frequency_response(model, Om, **kw)
    assert np.isinf(H[1]) and np.abs(H[1]) == np.inf and np.isnan(np.angle(H[1]))
    assert np.all(np.isfinite(H[[0, 2, 3]]))
    # The other points are what they are without the pole in the sweep.
    np.testing.assert_array_equal(H[[0, 2, 3]], frequency_response(model, Om[[0, 2, 3]], **kw))
    scalar = frequency_response(model, w1, **kw)
    assert isinstance(scalar, complex) and math.isinf(abs(scalar)) and math.isnan(scalar.imag)
    # A hair away (1e-9 relative) the usual finite response, growing as 1/|Ω − ω1| with the
    # sign flipping across the pole: (Ω − ω1) H tends to the residue from both sides.
    eps = np.array([-1e-9, 1e-9, -1e-7, 1e-7])
    near = w1 * (1.0 + eps)
    Hn = frequency_response(model, near, **kw)
    assert np.all(np.isfinite(Hn))
    residue = (near - w1) * Hn
    # Measured: within 5.5e-8 at ±1e-9 (the rounding of ω1² − Ω²), 8.5e-7 at ±1e-7 (the regular part).
    np.testing.assert_allclose(residue[:2], residue[1], rtol=5.5e-7)
    np.testing.assert_allclose(residue[2:], residue[1], rtol=8.5e-6)
    if (motion, output) == ("lateral", "force"):
        # F/Y = m Ω² + Σ m_n Ω⁴ / (ω_n² − Ω²): the residue at ω1 is −m_1 ω1³ / 2.
        m1, _ = _first_mode(model)
        # Measured 5.0e-8 (the rounding at ±1e-9).
        assert residue[1].real == pytest.approx(-m1 * w1**3 / 2, rel=5e-7)


@pytest.mark.parametrize("n", [2, 3])
def test_every_undamped_mode_is_a_pole_and_damping_makes_it_finite(n):
    # Each ω_n exactly, with the damping switched off, is infinite; with γ > 0 the peak is finite.
    damped = LIQUID.with_modes(gamma=0.01)
    w = LIQUID.frequencies[:n]
    Om = np.concatenate([w, [0.7 * w[0]]])
    for motion in ("lateral", "pitch"):
        H = frequency_response(damped, Om, motion=motion, output="moment", damping=False)
        assert np.all(np.isinf(H[:n])) and np.isfinite(H[n])
        assert np.all(np.isfinite(frequency_response(damped, Om, motion=motion, output="moment")))
    lin = linearize(LIQUID, damping=False, format="matrices")
    G = lin.evaluate(1j * w)
    assert G.shape == (n, 2, 2) and np.all(np.isinf(G))


def test_a_pole_the_response_does_not_see_stays_finite():
    # Pitching about the pendulum's hinge (ℓ = −g/ω², exact in floating point here) neither drives
    # the mode nor lets it add to the moment: at ω exactly the response is the finite limit.
    bauer = BauerModel(radius=0.1, omega=2.0, C=0.5, gravity=8.0, height=0.0, mass=1.5)
    Om = 2.0 * np.array([1.0, 1 - 1e-7, 1 + 1e-7, 0.5])
    force = frequency_response(bauer, Om, motion="pitch", output="force", pivot=2.0)
    assert np.all(np.isfinite(force))
    np.testing.assert_allclose(force[:3], force[1], rtol=4.8e-9)  # measured 4.75e-10
    assert np.all(frequency_response(bauer, Om, motion="lateral", output="moment", pivot=2.0) == 0)
    # About another point it is a pole of both.
    assert np.isinf(frequency_response(bauer, 2.0, motion="pitch", output="force", pivot=0.5))


def test_a_bode_sweep_through_a_pole_keeps_its_other_points(tmp_path, capsys):
    import json

    from sloshsim import config
    from sloshsim.lti import bode_data, bode_figure

    liquid = UNDAMPED["1 mode"]
    f1 = TANK.omega(1) / (2 * math.pi)
    assert 2 * math.pi * f1 == TANK.omega(1)  # the CLI's frequency is ω1 exactly
    f = np.array([0.5 * f1, f1, 1.5 * f1])
    data = bode_data(liquid, f)
    for output in ("force", "moment"):
        d = data[output]
        assert d["magnitude"][1] == math.inf
        assert all(math.isnan(d[k][1]) for k in ("phase_deg", "real", "imag"))
        H = frequency_response(liquid, 2 * math.pi * f[[0, 2]], output=output)
        np.testing.assert_allclose(np.array(d["magnitude"])[[0, 2]], np.abs(H), rtol=1e-15)
        np.testing.assert_allclose(np.array(d["real"])[[0, 2]] + 1j * np.array(d["imag"])[[0, 2]], H, rtol=1e-15)
    # Strict JSON has no inf or nan: jsonable (the CLI's) makes them null.
    text = json.dumps(config.jsonable(data), allow_nan=False)
    assert json.loads(text)["force"]["magnitude"][1] is None
    import matplotlib.pyplot as plt

    plt.close(bode_figure(data))  # the pole is a gap in the curves (and no warning)
    # The command of the issue: exit 0, the pole null in the JSON, inf/nan in the CSV.
    out = tmp_path / "bode.png"
    argv = ["bode", "--gamma", "0", "--modes", "1", "--f-min", repr(f1), "--points", "3", "--out", str(out)]
    assert cli.main([*argv, "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["frequency_hz"][0] == f1
    assert printed["force"]["magnitude"][0] is None and printed["force"]["magnitude"][1] > 0
    csv = np.genfromtxt(out.with_suffix(".csv"), delimiter=",", skip_header=1)
    assert csv[0, 1] == np.inf and np.all(np.isnan(csv[0, [2, 3, 4, 6, 7, 8]])) and csv[0, 5] == np.inf
    assert np.all(np.isfinite(csv[1:]))
