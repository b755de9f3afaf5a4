"""Closed forms of the cylindrical tank (MODEL.md §6) and their identities."""

import math

import numpy as np
import pytest
from scipy import special

from sloshsim import CylindricalTank, bessel_roots

EPS_MODEL = [1.841184, 5.331443, 8.536316, 11.706005]


def test_roots_are_zeros_of_j1_prime():
    eps = bessel_roots(40)
    np.testing.assert_allclose(eps, special.jnp_zeros(1, 40), rtol=1e-14)
    np.testing.assert_allclose(eps[:4], EPS_MODEL, atol=1e-6)
    assert np.max(np.abs(special.jvp(1, eps))) < 1e-12
    assert np.all(np.diff(eps) > 0)


@pytest.mark.parametrize("depth_ratio", [0.5, 1.0, 2.0, 3.0])
def test_first_mode_against_model_formulas(depth_ratio):
    a, g = 0.2, 9.81
    tank = CylindricalTank(radius=a, fill_height=depth_ratio * a, gravity=g)
    e = EPS_MODEL[0]
    th = math.tanh(e * depth_ratio)
    # ε1 is given to 7 digits in MODEL.md; the derived values inherit ~1e-6.
    assert tank.omega(1) == pytest.approx(math.sqrt(g / a * e * th), rel=2e-6)
    assert tank.mass_ratio(1) == pytest.approx(2 * th / (e * depth_ratio * (e * e - 1)), rel=2e-6)
    h = depth_ratio * a
    assert tank.slosh_height(1) == pytest.approx(h / 2 - 2 * a / e * math.tanh(e * h / (2 * a)), rel=2e-6, abs=1e-6 * a)
    assert tank.pendulum_length(1) == pytest.approx(g / tank.omega(1) ** 2, rel=1e-14)
    assert tank.paraboloid_parameter == pytest.approx(e * th, rel=2e-6)
    # g C_s / a = ω1² is what lets the default analog need no correction spring.
    assert g * tank.paraboloid_parameter / a == pytest.approx(tank.omega(1) ** 2, rel=1e-13)


def test_known_values_half_full_deep_tank():
    # h/a = 2: m1/m ≈ 0.2270 and ω1² a/g ≈ 1.8389 (independent hand evaluation).
    tank = CylindricalTank(radius=1.0, fill_height=2.0, gravity=1.0)
    assert tank.mass_ratio(1) == pytest.approx(0.22697, abs=5e-5)
    assert tank.omega(1) ** 2 == pytest.approx(1.83888, abs=5e-5)


@pytest.mark.parametrize("depth_ratio", [0.3, 1.0, 2.5])
@pytest.mark.parametrize("n_modes", [1, 3, 10])
def test_mass_and_moment_balance(depth_ratio, n_modes):
    tank = CylindricalTank(radius=0.5, fill_height=0.5 * depth_ratio, density=800.0)
    n = np.arange(1, n_modes + 1)
    m0 = tank.nonsloshing_mass(n_modes)
    assert m0 + np.sum(tank.slosh_mass(n)) == pytest.approx(tank.liquid_mass, rel=1e-14)
    assert 0 < m0 < tank.liquid_mass
    balance = m0 * tank.nonsloshing_height(n_modes) + np.sum(tank.slosh_mass(n) * tank.slosh_height(n))
    assert abs(balance) < 1e-12 * tank.liquid_mass * tank.fill_height


def test_series_identity_quarter():
    # Σ 2/(ε²(ε²−1)) = 1/4; the tail after N terms is ≈ Σ 2/ε⁴ ≈ 2/(3 π⁴ N³).
    for n in (50, 400, 3000):
        eps = bessel_roots(n)
        s = np.sum(2.0 / (eps**2 * (eps**2 - 1.0)))
        tail = 2.0 / (3.0 * math.pi**4 * n**3)
        assert 0 < 0.25 - s < 2 * tail


def test_wall_series_identity():
    # r/a = 2 Σ J1(ε r/a) / ((ε² − 1) J1(ε)) at r = a gives Σ 2/(ε² − 1) = 1:
    # in a very shallow tank all the liquid sloshes (Σ m_n/m → 1).
    eps = bessel_roots(20000)
    s = np.sum(2.0 / (eps**2 - 1.0))
    assert 1.0 - s == pytest.approx(2.0 / (math.pi**2 * 20000), rel=0.05)


@pytest.mark.parametrize("depth_ratio", [0.5, 2.0])
def test_wave_conversion(depth_ratio):
    a = 0.3
    tank = CylindricalTank(radius=a, fill_height=depth_ratio * a)
    e = tank.epsilon(1)
    # eq. (2.7), first form: r_s = a x̄_w / (ε1² h_s) with h_s = h m_s/m.
    h_s = tank.fill_height * tank.mass_ratio(1)
    assert tank.wave_to_displacement(0.01) == pytest.approx(a * 0.01 / (e * e * h_s), rel=1e-13)
    xs = np.linspace(-0.02, 0.02, 7)
    np.testing.assert_allclose(tank.displacement_to_wave(tank.wave_to_displacement(xs)), xs, rtol=1e-14, atol=1e-18)


def test_wall_wave_amplitude_first_mode_and_sign():
    tank = CylindricalTank(radius=0.15, fill_height=0.3)
    w1 = tank.omega(1)
    y0 = 1e-3
    Om = 0.7 * w1
    e = tank.epsilon(1)
    one = 2 * Om**2 * y0 / ((tank.gravity / tank.radius) * (e * e - 1) * (1 - 0.49))
    assert tank.wall_wave_amplitude(y0, Om, n_modes=1) == pytest.approx(one, rel=1e-12)
    # Below resonance the surface is high on the side the tank has moved to.
    assert tank.wall_wave_amplitude(y0, Om, n_modes=5) > 0
    assert tank.wall_wave_amplitude(y0, 1.3 * w1, n_modes=5) < 0


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"radius": 0.0, "fill_height": 1.0}, "radius"),
        ({"radius": -1.0, "fill_height": 1.0}, "radius"),
        ({"radius": float("nan"), "fill_height": 1.0}, "radius"),
        ({"radius": 1.0, "fill_height": float("inf")}, "fill_height"),
        ({"radius": 1.0, "fill_height": 0.0}, "fill_height"),
        ({"radius": 1.0, "fill_height": 1.0, "density": -5}, "density"),
        ({"radius": 1.0, "fill_height": 1.0, "gravity": 0}, "gravity"),
        ({"radius": "wide", "fill_height": 1.0}, "radius"),
    ],
)
def test_bad_tank_input(kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name} must be .*\(got .*\)"):
        CylindricalTank(**kwargs)


def test_bad_mode_numbers():
    tank = CylindricalTank(1.0, 1.0)
    for bad in (0, -1, 1.5):
        with pytest.raises(ValueError, match="n must be"):
            tank.omega(bad)
    with pytest.raises(ValueError, match="n_modes"):
        tank.nonsloshing_mass(0)
    with pytest.raises(ValueError, match="frequency"):
        tank.wall_wave_amplitude(1e-3, -1.0)
