"""The Tank base class: its contract, a tank kind of the user's own, and the check of a tank argument."""

import dataclasses
import doctest

import numpy as np
import pytest

import sloshsim
from sloshsim import AxisymmetricTank, BauerModel, CylindricalTank, LiquidModel, Tank, plan
from sloshsim import tank as tank_module
from sloshsim.axisym import fill_sweep
from sloshsim.model import check_tank

N = 4  # modes the user's tank tabulates


@dataclasses.dataclass(frozen=True)
class TabulatedTank(Tank):
    """A user's tank kind: the whole-liquid numbers and N modes' numbers given as tuples."""

    radius: float
    fill_height: float
    mass: float
    cg: float
    inertias: tuple[float, float, float]  # frozen, polar, lid (kg m²)
    omegas: tuple[float, ...]
    masses: tuple[float, ...]
    heights: tuple[float, ...]
    paraboloid: tuple[float, ...]
    wave_factors: tuple[float, ...]
    gravity: float = 9.81

    @property
    def liquid_mass(self):
        return self.mass

    @property
    def cg_height(self):
        return self.cg

    @property
    def frozen_inertia(self):
        return self.inertias[0]

    @property
    def polar_inertia(self):
        return self.inertias[1]

    @property
    def lid_inertia(self):
        return self.inertias[2]

    @property
    def max_modes(self):
        return len(self.omegas)

    def _omega(self, n):
        return np.asarray(self.omegas)[n - 1]

    def _slosh_mass(self, n):
        return np.asarray(self.masses)[n - 1]

    def _slosh_height(self, n):
        return np.asarray(self.heights)[n - 1]

    def _paraboloid_parameter(self, n):
        return np.asarray(self.paraboloid)[n - 1]

    def _wave_factor(self, n):
        return np.asarray(self.wave_factors)[n - 1]


def _tabulated(tank):
    """The user's tank holding ``tank``'s numbers (its first N modes)."""
    n = np.arange(1, N + 1)
    return TabulatedTank(
        radius=tank.radius,
        fill_height=tank.fill_height,
        mass=tank.liquid_mass,
        cg=tank.cg_height,
        inertias=(tank.frozen_inertia, tank.polar_inertia, tank.lid_inertia),
        omegas=tuple(tank.omega(n)),
        masses=tuple(tank.slosh_mass(n)),
        heights=tuple(tank.slosh_height(n)),
        paraboloid=tuple(tank.mode_paraboloid_parameter(n)),
        wave_factors=tuple(tank.mode_wave_factor(n)),
        gravity=tank.gravity,
    )


CYLINDER = CylindricalTank(radius=0.15, fill_height=0.3, density=900.0)


def test_the_package_tanks_are_tanks():
    # (sloshsim._typing names Tank for the type checker only: the tank module imports it)
    assert sloshsim.Tank is tank_module.Tank is Tank
    assert isinstance(CYLINDER, Tank) and issubclass(AxisymmetricTank, Tank)
    with pytest.raises(TypeError, match="abstract"):
        Tank()


@pytest.mark.parametrize("kind", ["cylinder", "sphere"])
def test_a_users_tank_makes_the_models_of_the_tank_it_tabulates(kind):
    # The base derives m0, H0, I0, I_s and the wave conversions from the primitives alone:
    # the user's tank holding a tank's numbers gives that tank's models, number for number.
    source = CYLINDER if kind == "cylinder" else AxisymmetricTank.sphere(0.5, 0.6)
    user = _tabulated(source)
    for mode in (1, 2, N):
        assert BauerModel.from_tank(user, mode=mode) == BauerModel.from_tank(source, mode=mode)
    lu, ls = LiquidModel.from_tank(user, n_modes=3), LiquidModel.from_tank(source, n_modes=3)
    assert lu.tank is user and hash(lu) == hash(dataclasses.replace(lu))
    assert dataclasses.replace(lu, tank=None) == dataclasses.replace(ls, tank=None)
    for name in ("paraboloid_parameter", "wave_factor", "sphere_inertia", "depth_ratio"):
        assert getattr(user, name) == getattr(source, name), name
    n = np.arange(1, N + 1)
    for name in ("frequency_hz", "period", "pendulum_length", "mass_ratio"):
        np.testing.assert_allclose(getattr(user, name)(n), getattr(source, name)(n), rtol=1e-15, err_msg=name)
    om = np.array([0.5, 1.2]) * source.omega(1)
    np.testing.assert_array_equal(user.wall_wave_amplitude(0.01, om, N), source.wall_wave_amplitude(0.01, om, N))
    assert user.displacement_to_wave(user.wave_to_displacement(0.02)) == pytest.approx(0.02, rel=1e-15)


def test_the_base_identities_hold_for_either_kind():
    # I0 + m0 H0² + Σ m_n H_n² + I_s = I_frozen and m0 H0 + Σ m_n H_n = 0, for every n_modes.
    for tank in (CYLINDER, AxisymmetricTank.capsule(0.5, 0.3, 0.7, 0.6)):
        for k in (1, 3):
            n = np.arange(1, k + 1)
            m, h = tank.slosh_mass(n), tank.slosh_height(n)
            m0, h0 = tank.nonsloshing_mass(k), tank.nonsloshing_height(k)
            assert m0 + m.sum() == pytest.approx(tank.liquid_mass, rel=1e-14)
            assert m0 * h0 + np.sum(m * h) == pytest.approx(0.0, abs=1e-14 * tank.liquid_mass * tank.fill_height)
            total = tank.rigid_inertia(k) + m0 * h0**2 + np.sum(m * h**2) + tank.sphere_inertia
            assert total == pytest.approx(tank.frozen_inertia, rel=1e-13)


def test_a_users_tank_gives_only_its_modes():
    user = _tabulated(CYLINDER)
    assert user.omega(2) == CYLINDER.omega(2) and user.omega(np.array([[1], [N]])).shape == (2, 1)
    with pytest.raises(ValueError, match=rf"^n must be <= {N}, the modes this TabulatedTank gives \(got 5\)$"):
        user.slosh_mass(5)
    with pytest.raises(ValueError, match=rf"^n_modes must be an integer in \[1, {N}\] \(got 5\)$"):
        user.rigid_inertia(5)
    with pytest.raises(
        ValueError, match=rf"^n_modes must be an integer in \[1, {N}\], the modes this TabulatedTank gives \(got 5\)$"
    ):
        LiquidModel.from_tank(user, n_modes=5)
    with pytest.raises(ValueError, match=r"^n must be integers >= 1"):
        user.omega([0, 1])


def test_a_subclass_missing_a_primitive_cannot_be_made():
    @dataclasses.dataclass(frozen=True)
    class Incomplete(Tank):
        radius: float = 1.0
        fill_height: float = 1.0
        gravity: float = 9.81

    with pytest.raises(TypeError, match=r"abstract.*_omega.*liquid_mass"):
        Incomplete()


def test_a_field_over_a_property_of_the_base_is_refused_by_name():
    # A dataclass field named like one of the base's properties would take the property as its
    # default (and an abstract one would stay abstract): the class statement says what to do instead.
    with pytest.raises(TypeError, match=r"^Bad\.liquid_mass is a property of Tank.*another name"):

        @dataclasses.dataclass(frozen=True)
        class Bad(Tank):
            radius: float
            fill_height: float
            liquid_mass: float


@pytest.mark.parametrize("value", ["a glass", 0.15, None, {"radius": 0.15}])
def test_a_non_tank_is_refused_in_one_line_naming_tank(value):
    expected = rf"^tank must be a Tank such as CylindricalTank or AxisymmetricTank \(got {type(value).__name__}\)$"
    for make in (check_tank, BauerModel.from_tank, LiquidModel.from_tank):
        with pytest.raises(ValueError, match=expected):
            make(value)


def test_an_object_with_the_tank_attributes_but_not_a_tank_is_refused():
    # Duck typing is gone: a tank kind says it is one by subclassing Tank.
    class LooksLikeATank:
        def __getattr__(self, name):
            return getattr(CYLINDER, name)

    assert LooksLikeATank().omega(1) == CYLINDER.omega(1)
    with pytest.raises(ValueError, match=r"\(got LooksLikeATank\)$"):
        BauerModel.from_tank(LooksLikeATank())


def test_plan_wave_factors_are_the_tanks_own():
    # Every Tank gives K_n, so the wave heights of a plan use the tank's own (for a sphere they
    # are not the cylinder's (ε_n² − 1) g / (2 ω_n² a)); mode 1's is tank.wave_factor.
    sphere = AxisymmetricTank.sphere(1.0, 1.2)
    K = plan.wave_factors(LiquidModel.from_tank(sphere, n_modes=3))
    np.testing.assert_array_equal(K, sphere.mode_wave_factor([1, 2, 3]))
    assert K[0] == sphere.wave_factor


def test_the_docstring_example_runs():
    finder, runner = doctest.DocTestFinder(), doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in finder.find(Tank, "Tank", globs=vars(tank_module).copy()):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.attempted > 0 and result.failed == 0


def test_fill_sweep_takes_a_users_dataclass_tank_and_refuses_others():
    user = _tabulated(CYLINDER)
    sweep = fill_sweep(user, 3, n_modes=2)
    np.testing.assert_allclose(sweep.fill_height, [0.3, 0.2, 0.1])
    assert sweep.tank == user and sweep.omega.shape == (3, 2)
    for bad in ("a glass", LiquidModel.from_tank(CYLINDER)):
        with pytest.raises(ValueError, match=r"^tank must be a Tank that is a dataclass with a fill_height field"):
            fill_sweep(bad, 3)
