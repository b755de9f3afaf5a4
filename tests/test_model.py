"""Parameter objects: derived quantities and validation."""

import math

import numpy as np
import pytest

from sloshsim import BauerModel, Chirp, CylindricalTank, Harmonic, Prescribed, kappa
from sloshsim.excitation import as_excitation


@pytest.fixture
def tank():
    return CylindricalTank(radius=0.15, fill_height=0.3)


def test_from_tank_defaults(tank):
    m = BauerModel.from_tank(tank)
    assert m.radius == tank.radius and m.omega == tank.omega(1) and m.mass == tank.slosh_mass(1)
    assert m.C == pytest.approx(tank.paraboloid_parameter)
    assert m.alpha == pytest.approx(2 / 3) and m.gamma == 0.0 and m.order == 2
    # Default C: gravity on the paraboloid is the whole linear stiffness.
    assert abs(m.correction_stiffness) < 1e-12 * m.mass * m.omega**2


def test_derived_quantities(tank):
    m = BauerModel.from_tank(tank, C=1.8, alpha=0.5, gamma=0.02, order=3)
    a = tank.radius
    assert m.spring_constant * a**4 / (m.mass * m.omega**2) == pytest.approx(0.5, rel=1e-14)
    assert m.damping_coefficient == pytest.approx(2 * m.mass * m.omega * 0.02)
    assert m.correction_stiffness == pytest.approx(m.mass * (m.omega**2 - m.gravity * 1.8 / a))
    assert m.curvature == pytest.approx(1.8 / (2 * a))
    assert m.natural_period == pytest.approx(2 * math.pi / m.omega)
    assert m.replace(gamma=0.0).gamma == 0.0


@pytest.mark.parametrize("p, expected", [(1, 1.0), (2, 0.75), (3, 0.625), (4, 35 / 64)])
def test_kappa_is_twice_mean_of_cos_power(p, expected):
    tau = np.linspace(0, 2 * np.pi, 4001)[:-1]
    assert kappa(p) == pytest.approx(expected, rel=1e-14)
    assert kappa(p) == pytest.approx(2 * np.mean(np.cos(tau) ** (2 * p)), rel=1e-12)


BASE = dict(radius=0.1, omega=10.0, C=1.8)


@pytest.mark.parametrize(
    "change, name",
    [
        ({"radius": 0.0}, "radius"),
        ({"radius": float("nan")}, "radius"),
        ({"omega": -1.0}, "omega"),
        ({"omega": float("inf")}, "omega"),
        ({"C": -0.1}, "C"),
        ({"alpha": -1e-3}, "alpha"),
        ({"gamma": -0.01}, "gamma"),
        ({"order": 0}, "order"),
        ({"order": 2.5}, "order"),
        ({"order": "two"}, "order"),
        ({"mass": 0.0}, "mass"),
        ({"gravity": float("nan")}, "gravity"),
    ],
)
def test_bad_model_input(change, name):
    with pytest.raises(ValueError, match=rf"^{name} must be .*\(got .*\)"):
        BauerModel(**{**BASE, **change})


def test_from_tank_rejects_non_tank():
    with pytest.raises(ValueError, match="tank must be"):
        BauerModel.from_tank(0.3)


def test_harmonic_derivatives():
    ex = Harmonic(0.01, 7.0)
    t = np.linspace(0, 3, 301)
    np.testing.assert_allclose(ex.velocity(t), -0.07 * np.sin(7 * t), rtol=1e-14, atol=1e-17)
    np.testing.assert_allclose(ex.acceleration(t), -0.49 * np.cos(7 * t), rtol=1e-14, atol=1e-17)
    assert isinstance(ex.acceleration(0.5), float)
    assert Harmonic.from_hz(0.01, 1.0).frequency == pytest.approx(2 * math.pi)
    m = BauerModel(**BASE)
    h = Harmonic.from_ratio(m, 0.9, 0.005)
    assert h.frequency == pytest.approx(9.0) and h.amplitude == pytest.approx(0.0005)


def test_chirp_derivatives_by_finite_differences():
    ex = Chirp(0.02, start_frequency=5.0, end_frequency=9.0, sweep_time=10.0)
    t = np.linspace(0.5, 9.5, 50)
    h = 1e-5
    vel_fd = (ex.displacement(t + h) - ex.displacement(t - h)) / (2 * h)
    acc_fd = (ex.velocity(t + h) - ex.velocity(t - h)) / (2 * h)
    np.testing.assert_allclose(ex.velocity(t), vel_fd, atol=1e-8)
    np.testing.assert_allclose(ex.acceleration(t), acc_fd, atol=1e-7)
    assert ex.instantaneous_frequency(10.0) == pytest.approx(9.0)


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: Harmonic(-0.01, 5.0), "amplitude"),
        (lambda: Harmonic(0.01, 0.0), "frequency"),
        (lambda: Harmonic(0.01, float("nan")), "frequency"),
        (lambda: Chirp(0.01, 1.0, 2.0, 0.0), "sweep_time"),
        (lambda: Chirp(0.01, -1.0, 2.0, 1.0), "start_frequency"),
        (lambda: Prescribed(3.0), "acceleration"),
        (lambda: as_excitation("harmonic"), "excitation"),
    ],
)
def test_bad_excitation_input(make, name):
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        make()
