"""Closed forms of the cylindrical tank (docs/model.md §6) and their identities."""

import math

import numpy as np
import pytest
from scipy import integrate, special

from sloshsim import CylindricalTank, bessel_roots

EPS_MODEL = [1.841184, 5.331443, 8.536316, 11.706005]


def test_roots_are_zeros_of_j1_prime():
    eps = bessel_roots(40)
    np.testing.assert_allclose(eps, special.jnp_zeros(1, 40), rtol=1e-14)
    np.testing.assert_allclose(eps[:4], EPS_MODEL, atol=1e-6)
    assert np.max(np.abs(special.jvp(1, eps))) < 1e-12
    assert np.all(np.diff(eps) > 0)


def _modal_integrals(tank, n):
    """Quadratures (scipy.integrate.quad) of mode n's potential Φ = J1(k r) cos θ cosh(k z)/cosh(k h),
    k = ε_n/a: the projection ∬ x Φ dA and the norm ∬ Φ² dA over the surface, and the wall and
    bottom pressure ∝ Φ's lateral force and its moment about the quiescent c.g. (h/2 on the axis)."""
    a, h = tank.radius, tank.fill_height
    k = tank.epsilon(n) / a
    depth = lambda z: math.cosh(k * z) / math.cosh(k * h)  # noqa: E731
    projection = math.pi * integrate.quad(lambda r: r * r * special.j1(k * r), 0, a)[0]
    norm = math.pi * integrate.quad(lambda r: r * special.j1(k * r) ** 2, 0, a)[0]
    force = math.pi * a * special.j1(k * a) * integrate.quad(depth, 0, h)[0]
    moment = math.pi * a * special.j1(k * a) * integrate.quad(lambda z: (z - h / 2) * depth(z), 0, h)[
        0
    ] + projection * depth(0.0)  # the bottom's pressure, x Φ, at z = 0
    return k, projection, norm, force, moment


@pytest.mark.parametrize("depth_ratio", [0.3, 1.0, 2.0, 3.0])
def test_modes_against_quadratures_of_their_potential(depth_ratio):
    """Mass and height of each mode from its own potential flow, by numerical quadrature.

    * m_n = ρ k tanh(kh) (∬ x Φ dA)² / ∬ Φ² dA, the modal participation of lateral motion
      (Green's identity with the harmonic x turns it into the wall-force form);
    * the modal pressure on wall and bottom acts at H_n + g/ω_n² above the c.g.: the
      analog's force at H_n plus the moment of the displaced slosh mass's weight;
    * ω_n² = g k tanh(kh): its shallow-water limit g h k² (1 − (kh)²/3) below.
    """
    tank = CylindricalTank(radius=0.2, fill_height=0.2 * depth_ratio, density=900.0)
    for n in (1, 2, 3):
        k, projection, norm, force, moment = _modal_integrals(tank, n)
        mass = tank.density * k * math.tanh(k * tank.fill_height) * projection**2 / norm
        assert tank.slosh_mass(n) == pytest.approx(mass, rel=4e-14)  # measured 5.9e-15
        lever = tank.slosh_height(n) + tank.gravity / tank.omega(n) ** 2
        assert moment / force == pytest.approx(lever, rel=0, abs=2e-15 * tank.radius)  # measured 2.8e-16 a
    # g C_s / a = ω1² is what lets the default analog need no correction spring.
    assert tank.gravity * tank.paraboloid_parameter / tank.radius == pytest.approx(tank.omega(1) ** 2, rel=1e-13)


def test_shallow_and_deep_liquid_limits():
    # Shallow water (long waves, c = sqrt(g h)): ω² = g h k² (1 − (kh)²/3 + 2(kh)⁴/15 …), k = ε_n/a;
    # all the liquid sloshes, Σ m_n → m.  Deep liquid: ω² = g k, the masses near the surface.
    shallow = CylindricalTank(radius=1.0, fill_height=1e-3)
    for n in (1, 2):
        kh = shallow.epsilon(n) * 1e-3
        ratio = shallow.omega(n) ** 2 / (shallow.gravity * 1e-3 * shallow.epsilon(n) ** 2)
        assert ratio == pytest.approx(1 - kh**2 / 3 + 2 * kh**4 / 15, rel=1e-13)
    assert shallow.nonsloshing_mass(20000) / shallow.liquid_mass < 1e-3  # measured 5.4e-4: it vanishes like h/a
    deep = CylindricalTank(radius=1.0, fill_height=20.0)
    assert deep.omega(1) ** 2 == pytest.approx(deep.gravity * deep.epsilon(1), rel=1e-14)
    assert deep.slosh_height(1) == pytest.approx(deep.fill_height / 2 - 2 / deep.epsilon(1), rel=1e-14)


def test_known_values_half_full_deep_tank():
    # h/a = 2: m1/m ≈ 0.2270 and ω1² a/g ≈ 1.8389 (independent hand evaluation).
    tank = CylindricalTank(radius=1.0, fill_height=2.0, gravity=1.0)
    assert tank.mass_ratio(1) == pytest.approx(0.22697, abs=5e-5)
    assert tank.omega(1) ** 2 == pytest.approx(1.83888, abs=5e-5)


def _rigid_lid_mass_and_moment(tank, terms):
    """m0 and m0 H0 of all modes from the liquid's potential flow with the free surface held
    at Φ = 0 (the limit of high excitation frequency, where no slosh mass follows the tank).

    Independent of the modal series: Φ = U cos θ Σ_k A_k I1(λ_k r) cos(λ_k z), λ_k = (2k−1)π/2h,
    vanishes on the surface and has no flux through the bottom; the wall's ∂Φ/∂r = U cos θ
    fixes A_k from the cosine series of 1.  Then m0 U̇ is the wall's pressure force and m0 H0 U̇
    the moment of wall and bottom pressure about the c.g.  (Exponentially scaled Bessel
    functions: the ratios I_ν(λa)/I1'(λa) do not overflow.)
    """
    a, h, rho = tank.radius, tank.fill_height, tank.density
    k = np.arange(1, terms + 1)
    lam = (2 * k - 1) * np.pi / (2 * h)
    sign = (-1.0) ** (k + 1)  # sin(λ_k h)
    coef = 4 * sign / ((2 * k - 1) * np.pi)
    x = lam * a
    i0, i1, i2 = special.ive(0, x), special.ive(1, x), special.ive(2, x)
    amp = coef / (lam * (i0 - i1 / x))  # A_k, up to the common factor e^(λa)
    m0 = rho * np.pi * a * np.sum(amp * i1 * sign / lam)
    moment = rho * np.pi * np.sum(amp * (a * i1 * (0.5 * h * sign / lam - 1 / lam**2) + a * a * i2 / lam))
    return m0, moment


@pytest.mark.parametrize("depth_ratio", [0.3, 1.0, 2.5])
def test_nonsloshing_mass_and_height_are_the_rigid_lid_flow(depth_ratio):
    # m0 = m − Σ m_n and m0 H0 = −Σ m_n H_n over all modes must be what potential flow
    # gives when the surface cannot move: both series converge like 1/N², so 10 000
    # modes and 100 000 terms agree to ~1e-9 (measured at most 1.1e-9 m, 5.4e-10 m h).
    tank = CylindricalTank(radius=0.5, fill_height=0.5 * depth_ratio, density=800.0)
    m0, moment = _rigid_lid_mass_and_moment(tank, 100_000)
    n = 10_000
    assert 0 < tank.nonsloshing_mass(n) < tank.liquid_mass
    assert tank.nonsloshing_mass(n) == pytest.approx(m0, rel=0, abs=5e-9 * tank.liquid_mass)
    assert tank.nonsloshing_mass(n) * tank.nonsloshing_height(n) == pytest.approx(
        moment, rel=0, abs=3e-9 * tank.liquid_mass * tank.fill_height
    )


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
