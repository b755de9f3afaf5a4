"""AxisymmetricTank: the finite-element parameters against closed forms, literature and limits."""

import dataclasses
import json
import math

import numpy as np
import pytest

import sloshsim
from sloshsim import AxisymmetricTank, BauerModel, CylindricalTank, LiquidModel
from sloshsim import _axisym_fem as fem
from sloshsim.axisym import MAX_MODES, fill_sweep
from sloshsim.model import check_tank

N3 = np.arange(1, 4)


def _cylinder(a, h, **kw):
    # A wall higher than the liquid: the profile's top is not the free surface.
    return AxisymmetricTank([(0.0, a), (3.0 * h, a)], h, **kw)


def _rel(x, y):
    return float(np.max(np.abs(np.asarray(x, dtype=float) / np.asarray(y, dtype=float) - 1.0)))


# -- the cylinder: closed forms -------------------------------------------------------


@pytest.mark.parametrize("depth_ratio", [0.2, 1.0, 3.0])
def test_cylinder_profile_reproduces_the_closed_forms(depth_ratio):
    a = 0.5
    h = depth_ratio * a
    c = CylindricalTank(a, h, density=800.0, gravity=9.81)
    t = _cylinder(a, h, density=800.0, gravity=9.81)
    # Measured at the default resolution: at most 3.3e-5 (m_3), 1.2e-5 (H_n), 5e-6 (I0).
    assert _rel(t.omega(N3), c.omega(N3)) < 1e-4
    assert _rel(t.slosh_mass(N3), c.slosh_mass(N3)) < 1e-4
    assert _rel(t.slosh_height(N3), c.slosh_height(N3)) < 1e-4
    for k in (1, 2, 3):
        assert _rel(t.rigid_inertia(k), c.rigid_inertia(k)) < 1e-4
        assert _rel(t.nonsloshing_height(k), c.nonsloshing_height(k)) < 1e-4
    assert _rel(t.lid_inertia, c.lid_inertia) < 1e-4
    assert _rel(t.sphere_inertia, c.sphere_inertia) < 1e-4
    assert _rel(t.mode_paraboloid_parameter(N3), c.mode_paraboloid_parameter(N3)) < 1e-4
    assert _rel(t.wave_factor, c.wave_factor) < 1e-4
    assert _rel(t.pendulum_length(N3), c.pendulum_length(N3)) < 1e-4
    assert _rel(t.period(N3), c.period(N3)) < 1e-4 and _rel(t.frequency_hz(N3), c.frequency_hz(N3)) < 1e-4
    assert _rel(t.mass_ratio(N3), c.mass_ratio(N3)) < 1e-4
    assert _rel(t.paraboloid_parameter, c.paraboloid_parameter) < 1e-4
    om = np.array([0.5, 0.9, 1.2, 3.0]) * c.omega(1)
    assert _rel(t.wall_wave_amplitude(0.01, om, 3), c.wall_wave_amplitude(0.01, om, 3)) < 1e-4
    # The frozen liquid: quadrature of the wall, exact for a cylinder.
    for name in ("liquid_mass", "cg_height", "frozen_inertia", "polar_inertia", "radius", "fill_height"):
        assert getattr(t, name) == pytest.approx(getattr(c, name), rel=1e-13), name
    assert t.contact_angle == pytest.approx(math.pi / 2, abs=1e-9)


def test_cylinder_converges_at_the_rate_of_quadratic_elements(capsys):
    # P2 elements: eigenvalues and the energy-like functionals converge as N^-4 on smooth modes.
    a, h = 1.0, 1.0
    c = CylindricalTank(a, h, gravity=1.0, density=1.0)
    ns = (8, 16, 32)
    errs = {"omega": [], "mass": [], "height": [], "lid": []}
    for n in ns:
        t = _cylinder(a, h, gravity=1.0, density=1.0, resolution=n)
        errs["omega"].append(np.abs(t.omega(N3) / c.omega(N3) - 1))
        errs["mass"].append(np.abs(t.slosh_mass(N3) / c.slosh_mass(N3) - 1))
        errs["height"].append(np.abs(t.slosh_height(N3) - c.slosh_height(N3)) / h)
        errs["lid"].append(np.abs([t.lid_inertia / c.lid_inertia - 1]))
    with capsys.disabled():
        print("\ncylinder h/a = 1, relative error at N = 8, 16, 32 elements across the radius; observed order")
        for key, e in errs.items():
            e = np.array(e)
            rate = np.log2(e[-2] / e[-1])
            print(f"  {key:7s}", " ".join(f"{x:9.2e}" for x in e[:, -1]), "  order", np.round(rate, 2))
            # Measured 3.9-4.0 (ω, m, H; all three modes) and 3.6 (I_lid: the pitch potential has a
            # weak r² log r corner singularity where the wall meets bottom and lid).
            assert np.all(rate > (3.3 if key == "lid" else 3.6)), (key, rate)
            assert np.all(rate < 4.5), (key, rate)


# -- an exact solution away from the cylinder ----------------------------------------------


def test_45_degree_cone_is_exact():
    # In a cone of half-angle 45°, apex down, F = r z cos θ (= x z) is harmonic, has no normal
    # derivative on the wall z = r and gives ∂F/∂z = F/h on the surface: κ1 = 1/h exactly, and
    # F1 ∝ r on the surface, so m1 = ρπa⁴/(4h) = ¾ m and every other mode has no mass.  F is
    # quadratic, so P2 elements on the straight wall reproduce it to round-off.
    t = AxisymmetricTank.cone(1.0, 45.0, 0.7, gravity=2.0)
    assert t.omega(1) ** 2 * t.fill_height / t.gravity == pytest.approx(1.0, rel=1e-10)
    assert t.mass_ratio(1) == pytest.approx(0.75, rel=1e-10)
    assert np.all(np.abs(t.mass_ratio([2, 3, 4])) < 1e-12)
    assert t.wave_factor == pytest.approx(1.0, rel=1e-10)  # 1/(κ1 b1), b1 = a = h
    assert t.paraboloid_parameter == pytest.approx(1.0, rel=1e-10)  # a κ1
    assert t.contact_angle == pytest.approx(math.pi / 4, abs=1e-6)
    assert t.liquid_mass == pytest.approx(1000.0 * math.pi * 0.7**3 / 3, rel=1e-13)


# -- the sphere: literature and limits --------------------------------------------------------


def test_half_full_sphere_against_the_published_frequency(capsys):
    # NASTRAN Demonstration Problem Manual, "Fluid in a half-filled rigid sphere": R = 10 ft,
    # g = 10 ft/s²; its finite elements give f1 = 0.1988 Hz, Budiansky (1960, J. Aero/Space
    # Sci. 27, "Sloshing of liquids in circular canals and spherical tanks") 0.1991 Hz.
    t = AxisymmetricTank.sphere(10.0, 10.0, gravity=10.0)
    f1 = t.frequency_hz(1)
    lam = t.omega(1) ** 2 * 10.0 / 10.0
    with capsys.disabled():
        print(f"\nhalf-full sphere: omega1^2 R/g = {lam:.6f}, f1 = {f1:.6f} Hz (NASTRAN 0.1988, Budiansky 0.1991)")
    assert abs(f1 - 0.1988) <= 0.5e-4  # the published FE value to its last digit (measured 5e-6)
    assert abs(f1 / 0.1991 - 1) < 2e-3  # Budiansky's approximate value (measured 1.5e-3)
    assert t.contact_angle == pytest.approx(math.pi / 2, abs=1e-3)


def test_sphere_near_empty_is_a_pendulum_hinged_at_the_centre():
    # A thin lens in a spherical bowl slides as a whole: a pendulum of length R hinged at the
    # centre, bob at the liquid's c.g. (ω1² = g/R, m1 = m, H1 = 0), up to O(h/R).
    for h in (0.002, 0.01):
        t = AxisymmetricTank.sphere(1.0, h, gravity=1.0)
        assert abs(t.omega(1) ** 2 - 1.0) < 0.5 * h  # measured 0.335 h
        assert abs(1.0 - t.mass_ratio(1)) < 0.5 * h  # measured 0.333 h
        assert abs(t.slosh_height(1)) < 0.5 * h  # measured 0.333 h
        assert t.contact_angle == pytest.approx(math.asin(t.radius), rel=1e-5)  # the wall's slope at a


def test_sphere_near_full_converges_to_a_small_opening():
    # As h → 2R the free surface shrinks to a small disk in a wall that turns flat round it
    # (contact angle → 180°): κ1 a tends to a constant, m1/m to zero.
    ka, ratio = [], []
    for gap in (0.1, 0.01, 0.001):
        t = AxisymmetricTank.sphere(1.0, 2.0 - gap, gravity=1.0)
        ka.append(t.omega(1) ** 2 * t.radius)
        ratio.append(t.mass_ratio(1))
        assert t.contact_angle == pytest.approx(math.pi - math.asin(t.radius), rel=1e-5)
    d = np.abs(np.diff(ka))
    assert d[1] < 0.35 * d[0]  # measured 0.25: a Cauchy sequence
    assert 2.6 < ka[-1] < 2.8  # measured 2.736
    assert ratio[0] > ratio[1] > ratio[2] > 0 and ratio[2] < 1e-4
    # The graded mesh holds the opening's mode: N = 16 and 32 agree to 1e-4 at gap 0.01.
    coarse = AxisymmetricTank.sphere(1.0, 1.99, gravity=1.0, resolution=16)
    fine = AxisymmetricTank.sphere(1.0, 1.99, gravity=1.0, resolution=32)
    assert _rel(coarse.omega(1), fine.omega(1)) < 1e-4


def test_graded_mesh_restores_the_rate_above_half_full(capsys):
    # Above half full the wall meets the surface at an obtuse angle θ (143° at h = 1.8 R) and the
    # modes behave like ρ^(π/θ) there: on a uniform mesh P2 eigenvalues converge only as
    # N^(-2π/θ) ≈ N^-2.5; graded toward the contact line, as N^-4 again.
    R, h = 1.0, 1.8
    wall = AxisymmetricTank.sphere(R, h)._wall
    theta = AxisymmetricTank.sphere(R, h).contact_angle
    ref = fem.solve(wall, h, 0.0, n=64, beta=fem.grading_exponent(theta)).kappa[0]
    out = {}
    for label, beta in (("uniform", 1.0), ("graded", fem.grading_exponent(theta))):
        e = [abs(fem.solve(wall, h, 0.0, n=n, beta=beta).kappa[0] / ref - 1) for n in (8, 16, 32)]
        out[label] = (e, np.log2(e[1] / e[2]))
    with capsys.disabled():
        print(f"\nsphere h = 1.8 R (contact angle {math.degrees(theta):.1f} deg): omega1^2 error at N = 8, 16, 32")
        for label, (e, rate) in out.items():
            print(f"  {label:8s}", " ".join(f"{x:9.2e}" for x in e), f"  order {rate:.2f}")
    assert out["uniform"][1] < 3.0  # measured 2.60 (theory 2π/θ = 2.51 asymptotically)
    assert out["graded"][1] > 3.5  # measured 3.87
    assert out["graded"][0][2] < 0.2 * out["uniform"][0][2]  # measured 0.10


# -- identities that hold for every shape ----------------------------------------------------------

SHAPES = [
    AxisymmetricTank.sphere(1.2, 0.5),
    AxisymmetricTank.sphere(1.2, 1.9),
    AxisymmetricTank.capsule(1.0, 2.0, 0.7, 2.6, density=1140.0),
    AxisymmetricTank.capsule(1.0, 0.0, 1.0, 0.8),
    AxisymmetricTank.cone(1.0, 30.0, 1.2),
    AxisymmetricTank.cone(1.0, 30.0, 1.2, apex="up"),
    AxisymmetricTank([(0.0, 0.3), (0.4, 0.5), (1.0, 0.5), (1.3, 0.2)], 1.1),
    AxisymmetricTank(lambda z: 0.4 + 0.1 * np.sin(3 * z), 0.9),
]


def _shape_id(tank: AxisymmetricTank) -> str:
    # A function's repr holds its address, which differs between processes (pytest-xdist's
    # workers must collect the same ids).
    return "profile-function" if callable(tank.profile) else repr(tank.profile)[:40]


@pytest.mark.parametrize("tank", SHAPES, ids=_shape_id)
def test_masses_and_moments_add_up(tank):
    rho = tank.density
    for k in (1, 3, MAX_MODES):
        n = np.arange(1, k + 1)
        m0 = tank.nonsloshing_mass(k)
        assert m0 + np.sum(tank.slosh_mass(n)) == pytest.approx(tank.liquid_mass, rel=1e-13)
        assert 0 < m0 < tank.liquid_mass
        balance = m0 * tank.nonsloshing_height(k) + np.sum(tank.slosh_mass(n) * tank.slosh_height(n))
        assert abs(balance) < 1e-12 * tank.liquid_mass * tank.fill_height
    # Kelvin: the liquid in potential flow is lighter in pitch than frozen.
    assert 0 < tank.lid_inertia < tank.frozen_inertia and tank.sphere_inertia > 0
    # A static tilt φ leaves the surface level, i.e. φ r cos θ relative to the tank, and every
    # mode's share of that shift sums to it: Σ_all m_n g/ω_n² = ρπ ∫_0^a r³ dr = ρπ a⁴/4.
    s = tank._solution
    total = rho * np.pi * np.sum(s.norm * s.moment**2)
    assert total == pytest.approx(rho * np.pi * tank.radius**4 / 4, rel=1e-9)
    assert np.all(np.diff(tank.omega(np.arange(1, MAX_MODES + 1))) > 0)
    # The default paraboloid carries the mode's potential energy: g C / a = ω1².
    assert tank.gravity * tank.paraboloid_parameter / tank.radius == pytest.approx(tank.omega(1) ** 2, rel=1e-13)
    x = np.array([0.0, 0.01, 0.02])
    np.testing.assert_allclose(tank.displacement_to_wave(tank.wave_to_displacement(x)), x, rtol=1e-14)
    assert tank.wave_factor > 0


@pytest.mark.parametrize("R, h", [(1.2, 0.5), (1.0, 1.0), (1.0, 1.8)])
def test_a_sphere_pitching_about_its_centre_moves_no_liquid(R, h):
    # The wall of a sphere turning about its centre O has no normal velocity, and with g = 0 the
    # free surface is a surface of zero potential: the liquid stays at rest, no moment about O.
    # In the analog the slosh masses then stay put too (their forcing cancels the hinge motion),
    # so the rigid part's inertia about O must vanish when all modes are in the model:
    # I0 + m0 (H0 − d)² → 0, d the height of O above the c.g.  (I0 itself goes negative.)
    t = AxisymmetricTank.sphere(R, h)
    d = R - t.cg_height
    s = t._solution
    mn, hn = t.density * np.pi * s.norm * s.kappa * s.moment**2, s.pitch / s.moment
    q = []
    for k in (1, 2, 3, 5, len(mn)):
        m0 = t.liquid_mass - mn[:k].sum()
        h0 = -(mn[:k] * hn[:k]).sum() / m0
        q.append((t.lid_inertia - m0 * h0 * h0 - (mn[:k] * hn[:k] ** 2).sum() + m0 * (h0 - d) ** 2) / t.lid_inertia)
    # Measured 4.0e-5, 4.9e-6, 3.7e-7 with all 64 discrete modes: the mesh's error (the first falls
    # as N^-1.7 with the mesh: 1.5e-4, 4.0e-5, 1.3e-5 at N = 16, 32, 64).
    assert abs(q[-1]) < 1e-4
    assert abs(q[0]) > abs(q[2]) and abs(q[0]) > 10 * abs(q[-1])  # truncation falls with the modes
    assert t.rigid_inertia(1) + t.nonsloshing_mass(1) * (t.nonsloshing_height(1) - d) ** 2 == pytest.approx(
        q[0] * t.lid_inertia, rel=1e-9
    )


def test_frozen_liquid_of_a_sphere_against_closed_forms():
    R, h, rho = 1.5, 1.1, 900.0
    t = AxisymmetricTank.sphere(R, h, density=rho)
    vol = math.pi * h * h * (3 * R - h) / 3
    zg = R - 3 * (2 * R - h) ** 2 / (4 * (3 * R - h))  # the cap's centroid, from the pole
    assert t.liquid_mass == pytest.approx(rho * vol, rel=1e-13)
    assert t.cg_height == pytest.approx(zg, rel=1e-13)
    assert t.radius == pytest.approx(math.sqrt(h * (2 * R - h)), rel=1e-14)
    # A full sphere's frozen inertia is 2/5 m R² about every axis (limit h → 2R of the quadrature).
    near = AxisymmetricTank.sphere(R, 2 * R - 1e-9, density=rho)
    assert near.frozen_inertia == pytest.approx(0.4 * near.liquid_mass * R * R, rel=1e-6)
    assert near.polar_inertia == pytest.approx(0.4 * near.liquid_mass * R * R, rel=1e-6)


def test_profile_forms_agree():
    # A frustum as pairs and as a callable: the same wall, the same answer.
    pairs = AxisymmetricTank([(0.0, 0.2), (1.0, 0.6)], 0.8)
    func = AxisymmetricTank(lambda z: 0.2 + 0.4 * z, 0.8)
    assert _rel(pairs.omega(N3), func.omega(N3)) < 1e-12
    assert _rel(pairs.slosh_height(N3), func.slosh_height(N3)) < 1e-12
    # A scalar-only callable is evaluated point by point.
    scalar = AxisymmetricTank(lambda z: 0.2 + 0.4 * float(z), 0.8)
    assert _rel(scalar.omega(1), func.omega(1)) < 1e-12
    # A sphere as an inscribed polygon (fill at a vertex) converges to the sphere as the squared
    # segment length; measured 7.3e-4, 1.8e-4: order 2.00.
    R = 1.0
    errs = []
    for k in (20, 40):
        z = R * (1 - np.cos(np.linspace(0, np.pi / 2, k + 1)))
        h = z[int(0.8 * k)]
        polygon = AxisymmetricTank(np.c_[z, np.sqrt(z * (2 * R - z))], h)
        errs.append(abs(polygon.omega(1) / AxisymmetricTank.sphere(R, h).omega(1) - 1))
    assert 1.8 < math.log2(errs[0] / errs[1]) < 2.2


def test_wall_midpoints_lie_on_the_wall():
    t = AxisymmetricTank.capsule(1.0, 1.0, 0.6, 1.9)
    mesh = fem._mesh(t._wall, t.fill_height, 12, 1.5, t._wall.breaks)
    nv = mesh.t.max() + 1
    f = mesh.facets[:, mesh.boundary_facets()]
    mids = mesh.doflocs[:, nv + mesh.boundary_facets()]
    ends = mesh.doflocs[:, f]
    wall = (ends[0] > 0).all(axis=0) & (np.abs(ends[1] - t.fill_height) > 1e-12).any(axis=0)
    np.testing.assert_allclose(mids[0, wall], t._wall(mids[1, wall]), rtol=0, atol=1e-12)
    assert wall.sum() >= 12


# -- the protocol: models from the tank ----------------------------------------------------------------


def test_models_from_an_axisymmetric_tank_match_the_cylinder():
    a, h = 0.15, 0.3
    c, t = CylindricalTank(a, h), _cylinder(a, h)
    assert check_tank(t) is t and isinstance(t, sloshsim.Tank)
    for mode in (1, 2):
        mc, mt = BauerModel.from_tank(c, mode=mode), BauerModel.from_tank(t, mode=mode)
        for name in ("omega", "C", "mass"):
            assert getattr(mt, name) == pytest.approx(getattr(mc, name), rel=1e-4), name
        assert mt.height == pytest.approx(mc.height, rel=1e-4, abs=1e-4 * h)
        assert mt.radius == mc.radius
    lc, lt = LiquidModel.from_tank(c, n_modes=3), LiquidModel.from_tank(t, n_modes=3)
    for name in ("rigid_mass", "rigid_inertia", "sphere_inertia", "polar_inertia"):
        assert getattr(lt, name) == pytest.approx(getattr(lc, name), rel=1e-4), name
    assert lt.rigid_height == pytest.approx(lc.rigid_height, rel=1e-4, abs=1e-4 * h)
    # Another shape plugs in the same way.
    sphere = LiquidModel.from_tank(AxisymmetricTank.sphere(1.0, 1.2), n_modes=2)
    assert len(sphere.modes) == 2


def test_the_solution_is_computed_once():
    t = AxisymmetricTank.sphere(1.0, 0.9)
    s = t._solution
    t.omega([1, 2]), t.slosh_mass(3), t.rigid_inertia(2), t.wave_factor
    assert t._solution is s
    again = dataclasses.replace(t, fill_height=0.9)
    assert again == t and hash(again) == hash(t)
    assert dataclasses.replace(t, fill_height=0.5).radius < t.radius


def test_fill_sweep_of_either_tank():
    a, h = 0.3, 0.6
    sc = fill_sweep(CylindricalTank(a, h), 5, n_modes=2)
    st = fill_sweep(_cylinder(a, h), 5, n_modes=2)
    np.testing.assert_allclose(sc.fill_height, np.linspace(h, h / 5, 5))
    assert _rel(st.omega, sc.omega) < 1e-4 and _rel(st.slosh_mass, sc.slosh_mass) < 1e-4
    assert _rel(st.rigid_inertia, sc.rigid_inertia) < 1e-4
    d = st.to_dict()
    assert len(d["levels"]) == 5 and d["n_modes"] == 2
    json.dumps(d, allow_nan=False)
    sphere = fill_sweep(AxisymmetricTank.sphere(1.0, 1.8), [1.8, 1.0, 0.2])
    assert np.all(np.diff(sphere.liquid_mass) < 0)
    assert sphere.omega.shape == (3, 3)


# -- bad input ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: AxisymmetricTank([(0, 1), (1, 1), (0.5, 1)], 0.8), r"profile is not a function of height.*pair 2"),
        (lambda: AxisymmetricTank([(0, 1), (1, 1), (1, 2)], 0.8), r"profile is not a function of height"),
        (lambda: AxisymmetricTank([(0, 1), (2, 1)], 3.0), r"fill_height must be in \(0, 2\] m"),
        (lambda: AxisymmetricTank([(0, 1), (1, 0), (2, 1)], 1.5), r"radius must be > 0 at every wetted height.*1 m"),
        (lambda: AxisymmetricTank([(0, 1), (1, -1)], 0.2), r"profile radius must be >= 0"),
        (lambda: AxisymmetricTank([(0.5, 1), (1, 1)], 0.7), r"profile must start at height 0"),
        (lambda: AxisymmetricTank([(0, 1)], 0.7), r"at least two"),
        (lambda: AxisymmetricTank("sphere", 0.7), r"profile must be"),
        (lambda: AxisymmetricTank([(0, 1), (1, np.nan)], 0.7), r"finite"),
        (lambda: AxisymmetricTank(lambda z: 1.0 - z, 1.5), r"radius must be > 0 at every wetted height"),
        (lambda: AxisymmetricTank(lambda z: np.sqrt(1.0 - z), 1.5), r"finite at every wetted height"),
        (lambda: AxisymmetricTank([(0, 1), (1, 1)], 0.0), r"fill_height must be a finite number > 0"),
        (lambda: AxisymmetricTank([(0, 1), (1, 1)], 0.5, resolution=2), r"resolution must be an integer in \[4, 256\]"),
        (lambda: AxisymmetricTank.sphere(1.0, 2.0), r"fill_height must be in \(0, 2\) m"),
        (lambda: AxisymmetricTank.sphere(-1.0, 1.0), r"radius must be a finite number > 0"),
        (lambda: AxisymmetricTank.capsule(1.0, 1.0, 0.0, 1.0), r"dome_ratio must be a finite number > 0"),
        (lambda: AxisymmetricTank.capsule(1.0, 1.0, 0.5, 2.5), r"fill_height must be in \(0, 2\) m"),
        (lambda: AxisymmetricTank.cone(1.0, 90.0, 0.5), r"half_angle_deg must be a finite number in \(0, 90\)"),
        (lambda: AxisymmetricTank.cone(1.0, 45.0, 1.0, apex="up"), r"fill_height must be in \(0, 1\) m"),
        (lambda: AxisymmetricTank.cone(1.0, 45.0, 0.5, apex="sideways"), r"apex must be one of"),
        (lambda: AxisymmetricTank.sphere(1.0, 1.0).omega(MAX_MODES + 1), rf"n must be <= {MAX_MODES}"),
        (lambda: AxisymmetricTank.sphere(1.0, 1.0).nonsloshing_mass(0), r"n_modes must be an integer >= 1"),
        (lambda: fill_sweep(AxisymmetricTank.sphere(1.0, 1.0), 1), r"levels must be an integer >= 2"),
        (lambda: fill_sweep(AxisymmetricTank.sphere(1.0, 1.0), [1.0, 2.5]), r"fill_height must be in \(0, 2\] m"),
    ],
)
def test_bad_input_is_one_line_naming_it(make, match):
    with pytest.raises(ValueError, match=match) as info:
        make()
    assert "\n" not in str(info.value)


def test_public_names_are_documented():
    mod = sloshsim.axisym
    for name in mod.__all__:
        obj = getattr(mod, name)
        if callable(obj):
            assert obj.__doc__ and obj.__doc__.strip(), name
    for name in dir(AxisymmetricTank):
        attr = getattr(AxisymmetricTank, name)
        if not name.startswith("_") and not isinstance(attr, (int, float)):
            assert attr.__doc__, name


# -- the command line -----------------------------------------------------------------------------------


def _cli(capsys, *argv):
    from sloshsim.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_params_of_a_sphere(capsys):
    code, out, err = _cli(
        capsys, "params", "--tank", "sphere", "--radius", "10", "--fill-height", "10", "--gravity", "10", "--json"
    )
    assert code == 0, err
    r = json.loads(out)
    t = AxisymmetricTank.sphere(10.0, 10.0, gravity=10.0)
    assert r["tank"]["shape"] == "sphere" and r["tank"]["radius_m"] == pytest.approx(10.0)
    assert r["modes"][0]["frequency_hz"] == pytest.approx(t.frequency_hz(1), rel=1e-12)
    assert r["modes"][0]["epsilon"] is None
    assert r["model"]["C"] == pytest.approx(t.paraboloid_parameter)
    assert r["tank"]["sphere_inertia_kg_m2"] == pytest.approx(t.sphere_inertia)
    code, out, err = _cli(
        capsys,
        "params",
        "--tank",
        "capsule",
        "--radius",
        "1",
        "--cylinder-length",
        "1",
        "--dome-ratio",
        "0.7",
        "--fill-height",
        "1.5",
    )
    assert code == 0 and "capsule(radius=1, cylinder_length=1, dome_ratio=0.7)" in out
    code, out, err = _cli(
        capsys, "params", "--tank", "cone", "--radius", "1", "--half-angle", "45", "--fill-height", "0.5", "--json"
    )
    r = json.loads(out)
    assert r["modes"][0]["omega_rad_s"] ** 2 * 0.5 / 9.81 == pytest.approx(1.0, rel=1e-9)  # the exact cone


def test_cli_fill_sweep_table_json_and_plot(capsys, tmp_path):
    png = tmp_path / "sweep.png"
    code, out, err = _cli(
        capsys,
        "params",
        "--tank",
        "sphere",
        "--radius",
        "1",
        "--fill-height",
        "1.8",
        "--sweep-fill",
        "--levels",
        "4",
        "--modes",
        "2",
        "--out",
        str(png),
        "--json",
    )
    assert code == 0, err
    r = json.loads(out)
    assert [lv["fill_height_m"] for lv in r["levels"]] == pytest.approx([1.8, 1.35, 0.9, 0.45])
    assert len(r["levels"][0]["omega_rad_s"]) == 2 and r["plot"] == str(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, out, err = _cli(capsys, "params", "--sweep-fill", "--levels", "3", "--out", str(tmp_path / "c.png"))
    assert code == 0 and len(out.strip().splitlines()) == 2 + 3  # the cylinder sweeps too


@pytest.mark.parametrize(
    "argv, words",
    [
        (["params", "--tank", "sphere", "--radius", "1", "--fill-height", "2"], ["fill_height", "(0, 2)"]),
        (["params", "--tank", "cone", "--half-angle", "95"], ["half_angle", "(0, 90)"]),
        (["params", "--tank", "box"], ["--tank", "invalid choice"]),
        (["params", "--sweep-fill", "--out", "x.svg"], ["--out", ".png"]),
    ],
)
def test_cli_bad_shape_input_is_one_line(capsys, argv, words):
    code, out, err = _cli(capsys, *argv)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert all(w in err for w in words), err


def test_other_commands_refuse_a_shape_from_the_config(capsys, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[tank]\nshape = "sphere"\nradius = 1.0\nfill_height = 1.0\n')
    code, out, err = _cli(capsys, "simulate", "--config", str(f), "--duration", "1")
    assert code == 2 and "'sphere' is for 'sloshsim params' only" in err
    code, out, err = _cli(capsys, "params", "--config", str(f), "--json")
    assert code == 0 and json.loads(out)["tank"]["shape"] == "sphere"


def test_fill_at_a_profile_corner():
    # A fill level on a corner (to round-off) makes no zero-height row and keeps the wall's
    # slope below it; the parameters are continuous through it.
    dome = 0.7 * 1.5
    near = [AxisymmetricTank.capsule(1.5, 3.0, 0.7, dome * (1 + e)).omega(1) for e in (-1e-12, 0.0, 1e-12)]
    assert max(near) - min(near) < 1e-9 * near[1]
    at = AxisymmetricTank.capsule(1.5, 3.0, 0.7, 1.05)  # 0.7 * 1.5 is not 1.05 in floating point
    assert at.omega(1) == pytest.approx(near[1], rel=1e-9)
    assert at.contact_angle == pytest.approx(math.pi / 2, abs=1e-5)
    corner = AxisymmetricTank([(0.0, 1.0), (1.0, 1.0), (2.0, 0.5)], 1.0)
    assert _rel(corner.omega(N3), CylindricalTank(1.0, 1.0).omega(N3)) < 1e-4
