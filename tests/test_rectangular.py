"""RectangularTank: the two-dimensional linear slosh theory of a box forced along its length."""

import dataclasses
import doctest
from typing import Any

import numpy as np
import pytest
from scipy import integrate

import sloshsim
from sloshsim import BauerModel, LiquidModel, RectangularTank, Tank
from sloshsim import rectangular as rect_module

# The ZARM tank (Bäuerlein & Avila 2021): L = 0.5 m, h = 0.4 m; NOTES.md gives ω1 = 7.7996 rad/s.
ZARM = RectangularTank(0.5, 0.4)


def test_is_a_tank_and_exported() -> None:
    assert sloshsim.RectangularTank is RectangularTank
    assert isinstance(ZARM, Tank)
    assert hash(ZARM) == hash(RectangularTank(0.5, 0.4))
    with pytest.raises(dataclasses.FrozenInstanceError):
        ZARM.length = 1.0  # type: ignore[misc]


def test_doctests() -> None:
    assert doctest.testmod(rect_module).failed == 0


@pytest.mark.parametrize("field", ["length", "fill_height", "breadth", "density", "gravity"])
def test_rejects_nonpositive(field: str) -> None:
    kwargs = {"length": 0.5, "fill_height": 0.4, field: 0.0}
    with pytest.raises(ValueError, match=field):
        RectangularTank(**kwargs)


def test_frequency_and_mass_ratio_of_the_lab_tank() -> None:
    assert ZARM.omega() == pytest.approx(7.7996, abs=1e-4)
    assert round(ZARM.mass_ratio(), 3) == 0.318
    assert ZARM.mass_ratio() == pytest.approx(8 * np.tanh(np.pi * 0.8) / (np.pi**3 * 0.8), rel=1e-14)
    assert ZARM.radius == 0.25 and ZARM.depth_ratio == pytest.approx(1.6)
    # mode n: k_n = (2n−1)π/L
    assert ZARM.omega(2) ** 2 == pytest.approx(9.81 * 3 * np.pi / 0.5 * np.tanh(3 * np.pi * 0.8), rel=1e-13)
    assert ZARM.wavenumber(3) == pytest.approx(5 * np.pi / 0.5)
    with pytest.raises(ValueError):
        ZARM.omega(0)


def test_masses_add_to_the_liquid() -> None:
    tank = RectangularTank(0.5, 0.4, breadth=0.2)
    assert tank.liquid_mass == pytest.approx(1000 * 0.5 * 0.4 * 0.2)
    for n_modes in (1, 3):
        total = tank.nonsloshing_mass(n_modes) + float(np.sum(tank.slosh_mass(np.arange(1, n_modes + 1))))
        assert total == pytest.approx(tank.liquid_mass, rel=1e-14)
    # all modes: shallow liquid sloshes whole (Σ 8/((2n−1)²π²) = 1), deep liquid mostly rigid
    n = np.arange(1, 20001)
    assert np.sum(RectangularTank(1.0, 0.001).mass_ratio(n)) == pytest.approx(1.0, abs=2e-3)
    assert np.sum(RectangularTank(1.0, 2.0).mass_ratio(n)) < 0.15
    assert 0 < ZARM.nonsloshing_mass(5) < ZARM.liquid_mass


def test_static_tilt_moves_the_centre_of_mass_as_the_tilted_surface() -> None:
    # A steady lateral acceleration a tilts the surface to slope a/g: the liquid's c.o.m. moves
    # a L²/(12 g h). The model moves each slosh mass a/ω_n², the c.o.m. Σ (m_n/m) a/ω_n².
    tank = RectangularTank(0.7, 0.25)
    n = np.arange(1, 3001)
    model = np.sum(tank.mass_ratio(n) * tank.gravity / tank.omega(n) ** 2)
    assert model == pytest.approx(0.7**2 / (12 * 0.25), rel=1e-9)


def test_centre_of_mass_at_rest_is_the_cg() -> None:
    for n_modes in (1, 4):
        m = ZARM.slosh_mass(np.arange(1, n_modes + 1))
        heights = ZARM.slosh_height(np.arange(1, n_modes + 1))
        moment = ZARM.nonsloshing_mass(n_modes) * ZARM.nonsloshing_height(n_modes) + np.sum(m * heights)
        assert abs(moment) < 1e-12 * ZARM.liquid_mass * ZARM.fill_height
        assert np.all(m > 0)
    # the slosh mass sits below the surface and above the bottom (about the c.g. at h/2)
    assert -0.2 < ZARM.slosh_height() < 0.2


@pytest.mark.parametrize("n", [1, 2])
@pytest.mark.parametrize("h", [0.1, 0.4, 1.2])
def test_slosh_height_from_the_mode_pressures(n: int, h: float) -> None:
    # Mode n's pressure ∝ cosh k(z+h) sin kx on walls and bottom: force F and moment M about
    # the bottom's centre by quadrature; the mechanical model's moment is the spring force at
    # h_n plus the weight m_n g x_n, so h_n = M/F − g/ω_n² above the bottom.
    L = 0.5
    tank = RectangularTank(L, h)
    k = tank.wavenumber(n)
    s = np.sin(k * L / 2)
    wall = lambda z: np.cosh(k * (z + h))  # noqa: E731
    F = 2 * s * integrate.quad(wall, -h, 0)[0]
    M_wall = 2 * s * integrate.quad(lambda z: (z + h) * wall(z), -h, 0)[0]
    M_bottom = integrate.quad(lambda x: x * np.sin(k * x), -L / 2, L / 2)[0]
    h_n = (M_wall + M_bottom) / F - tank.gravity / tank.omega(n) ** 2
    assert tank.slosh_height(n) + h / 2 == pytest.approx(h_n, rel=1e-9)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_wave_factor_from_the_modal_surface(n: int) -> None:
    # Surface ζ_w cos k x' from the wall x' = 0: the liquid's c.o.m. moves ρB∫(x' − L/2)ζ dx'/m,
    # which in the model is m_n x_n / m.
    tank = RectangularTank(0.5, 0.4, breadth=0.3)
    k, L, zeta = tank.wavenumber(n), tank.length, 0.01
    com = -tank.density * tank.breadth * integrate.quad(lambda x: (x - L / 2) * zeta * np.cos(k * x), 0, L)[0]
    com /= tank.liquid_mass
    x_n = tank.mode_wave_factor(n) * zeta
    assert tank.mass_ratio(n) * x_n == pytest.approx(com, rel=1e-9)
    if n == 1:  # the closed forms quoted in the docstring
        assert tank.wave_factor == pytest.approx(np.pi / (4 * np.tanh(np.pi * 0.8)))
        assert tank.mass_ratio() * tank.wave_factor == pytest.approx(2 * L / (np.pi**2 * 0.4))
    assert tank.displacement_to_wave(tank.wave_to_displacement(0.02)) == pytest.approx(0.02)


def test_paraboloid_parameter_gives_the_frequency() -> None:
    for n in (1, 2):
        C = ZARM.mode_paraboloid_parameter(n)
        assert ZARM.gravity * C / ZARM.radius == pytest.approx(ZARM.omega(n) ** 2, rel=1e-13)


def _torsion_fd(width: float, height: float, cells: int) -> float:
    """2∫χ of ∇²χ = −2, χ = 0 on the edge, by the 5-point stencil (second order)."""
    from scipy.sparse import diags, identity, kron
    from scipy.sparse.linalg import spsolve

    nx, ny = cells, max(2, round(cells * height / width))
    hx, hy = width / nx, height / ny

    def lap(m: int, d: float) -> Any:
        return diags([1.0, -2.0, 1.0], [-1, 0, 1], shape=(m - 1, m - 1), dtype=float) / d**2

    A = kron(identity(ny - 1), lap(nx, hx)) + kron(lap(ny, hy), identity(nx - 1))
    chi = spsolve(A.tocsc(), -2 * np.ones((nx - 1) * (ny - 1)))
    return float(2 * chi.sum() * hx * hy)


@pytest.mark.parametrize("size", [(0.5, 0.4), (0.5, 0.1), (0.2, 0.6)])
def test_torsion_constant_against_finite_differences(size: tuple[float, float]) -> None:
    coarse, fine = _torsion_fd(*size, 80), _torsion_fd(*size, 160)
    extrapolated = fine + (fine - coarse) / 3  # second-order stencil
    assert rect_module.torsion_constant(*size) == pytest.approx(extrapolated, rel=2e-4)


def test_pitch_inertias() -> None:
    t = RectangularTank(0.5, 0.4, breadth=0.3)
    assert t.frozen_inertia == pytest.approx(t.liquid_mass * (0.25 + 0.16) / 12)
    assert t.polar_inertia == pytest.approx(t.liquid_mass * (0.25 + 0.09) / 12)
    # Kelvin: the rigid-lid inertia is below the frozen liquid's; the split leaves I0 > 0
    assert 0 < t.lid_inertia < t.frozen_inertia
    assert t.sphere_inertia > 0
    for n_modes in (1, 3):
        assert t.rigid_inertia(n_modes) > 0


def test_models_from_the_tank() -> None:
    model = BauerModel.from_tank(ZARM)
    assert model.radius == 0.25 and model.omega == pytest.approx(7.7996, abs=1e-4)
    assert model.mass == pytest.approx(ZARM.slosh_mass())
    liquid = LiquidModel.from_tank(ZARM, n_modes=3)
    assert liquid.rigid_mass == pytest.approx(ZARM.nonsloshing_mass(3))
    assert liquid.modes[2].omega == pytest.approx(ZARM.omega(3))
