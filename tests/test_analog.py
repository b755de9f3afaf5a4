"""The MuJoCo analog against the reference ODE.

Every accuracy test runs both engines on identical parameters (C = 1.8,
α = 2/3, h/a = 2, γ = 0.01, y0/a = 0.005) and the same output times: MuJoCo
steps exactly onto the reference's samples, so the comparison is a plain
subtraction.  The reference runs at rtol = 1e-12, far below the tolerances.
"""

from __future__ import annotations

import functools
import math

import mujoco
import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp

from sloshsim import (
    BauerModel,
    CylindricalTank,
    Excitation,
    Harmonic,
    LiquidModel,
    SloshDivergence,
    Still,
    _passive,
    analog,
    assets,
    dynamics,
    reference,
)

# Every test runs on the Python callback and on the compiled plugin (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("callback_mode")

TANK = CylindricalTank(radius=0.15, fill_height=0.3)
MODEL = BauerModel.from_tank(TANK, alpha=2.0 / 3.0, gamma=0.01, C=1.8)
FORCING = 0.005
RTOL = 1e-12
ATOL = 1e-14
ROTARY_NU = 1.005


@functools.cache
def _rotary_state():
    """A state on the stable rotary orbit at ν = ROTARY_NU, at a forcing phase of zero.

    The exact periodic orbit, shot from the harmonic-balance nonplanar solution (the
    only one there) and checked Floquet-stable; the tests check that the reference
    returns to it after 40 periods and that it swirls one way throughout.
    """
    from sloshsim import response
    from sloshsim.periodic import shoot, state_from_amplitudes
    from sloshsim.stability import floquet

    npr = response.nonplanar(MODEL, ROTARY_NU, FORCING)
    assert npr.count[0] == 1
    hb = npr.solution(0, 0)
    orbit = shoot(MODEL, ROTARY_NU, FORCING, state_from_amplitudes(MODEL, ROTARY_NU, hb), harmonic_balance=hb)
    assert orbit.residual < 1e-10 and floquet(MODEL, ROTARY_NU, FORCING, orbit).stable
    return [float(x) for x in orbit.state0]


def _reference(model, excitation, duration, initial, t_eval=None):
    return reference.simulate(model, excitation, duration, initial=initial, t_eval=t_eval, rtol=RTOL, atol=ATOL)


def _compare(mj, ref, *, rel=1e-8, rel_zeta=None, rel_force=None):
    """Largest |η|, |ζ| differences over max|η_ref|, and force difference over max lateral force.

    Each test holds them within 10x of what it measures (docs/analog.md §5): η to ``rel``
    (default 1e-8, where 1.6e-9 … 3.3e-9 are measured), ζ to ``rel_zeta`` (a planar run's ζ
    is the 1e-6 seed's: its error is ~2e-13), the force to ``rel_force`` (both default to
    ``rel``).
    """
    rel_zeta = rel if rel_zeta is None else rel_zeta
    rel_force = rel if rel_force is None else rel_force
    np.testing.assert_array_equal(mj.t, ref.t)
    scale = np.max(np.abs(ref.eta))
    err_eta = np.max(np.abs(mj.eta - ref.eta)) / scale
    err_zeta = np.max(np.abs(mj.zeta - ref.zeta)) / scale
    assert err_eta <= rel, f"eta differs by {err_eta:.3g} of max|eta|"
    assert err_zeta <= rel_zeta, f"zeta differs by {err_zeta:.3g} of max|eta|"
    f_scale = np.max(np.abs(ref.force[:, :2]))
    err_f = np.max(np.abs(mj.force - ref.force)) / f_scale
    assert err_f <= rel_force, f"force differs by {err_f:.3g} of the largest lateral force"
    return err_eta, err_zeta, err_f


# -- the MJCF file -------------------------------------------------------------------------------


def test_tank_xml_compiles_on_its_own_with_every_element_named():
    path = assets.mjcf_path("tank.xml")
    m = mujoco.MjModel.from_xml_path(str(path))
    for kind, count in (
        (mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        (mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
        (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
        (mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor),
    ):
        for i in range(1 if kind == mujoco.mjtObj.mjOBJ_BODY else 0, count):
            assert mujoco.mj_id2name(m, kind, i), f"unnamed {kind} {i}"
    for name in ("tank_slide", "slosh_x", "slosh_y", "slosh_z"):
        assert m.joint(name).type == mujoco.mjtJoint.mjJNT_SLIDE
    # Slosh joints along MuJoCo X (paper z), Y (paper y, the excitation axis), Z (the rise).
    np.testing.assert_array_equal(m.joint("slosh_x").axis, [1, 0, 0])
    np.testing.assert_array_equal(m.joint("slosh_y").axis, [0, 1, 0])
    np.testing.assert_array_equal(m.joint("tank_slide").axis, [0, 1, 0])
    assert not np.any(m.geom_contype) and not np.any(m.geom_conaffinity)
    assert m.geom("floor").bodyid[0] == 0 and m.light("key") is not None  # scenery, in the world
    # A translucent cylinder for the liquid; the rigid liquid welded to the tank, the slosh
    # body and the sphere its children; the vertex and spring-anchor sites on the tank axis;
    # the force sensor on the mass, force and torque sensors of the whole liquid at the pivot.
    assert m.geom("liquid").type == mujoco.mjtGeom.mjGEOM_CYLINDER and 0 < m.geom("liquid").rgba[3] < 1
    assert m.body("rigid").parentid[0] == m.body("tank").id and m.body("rigid").jntnum[0] == 0
    assert m.body("slosh").parentid[0] == m.body("rigid").id
    assert m.body("sphere").parentid[0] == m.body("rigid").id
    assert m.joint("sphere").type == mujoco.mjtJoint.mjJNT_BALL
    assert m.joint("tank_pitch").type == mujoco.mjtJoint.mjJNT_HINGE
    np.testing.assert_array_equal(m.joint("tank_pitch").axis, [-1, 0, 0])  # top tilts toward +Y
    assert m.geom("slosh_mass").bodyid[0] == m.body("slosh").id
    for name in ("vertex", "spring_anchor", "pivot"):
        assert m.site(name).bodyid[0] == m.body("rigid").id
        np.testing.assert_array_equal(m.site(name).pos[:2], [0, 0])
    assert m.sensor("slosh_force").type == mujoco.mjtSensor.mjSENS_FORCE
    assert m.sensor("slosh_force").objid[0] == m.site("slosh_site").id
    for name, kind in (
        ("liquid_force", mujoco.mjtSensor.mjSENS_FORCE),
        ("liquid_torque", mujoco.mjtSensor.mjSENS_TORQUE),
    ):
        assert m.sensor(name).type == kind and m.sensor(name).objid[0] == m.site("pivot").id
    # The file's numbers are the default tank's, with one mode (its comment says so).
    liquid = LiquidModel.from_tank(TANK, n_modes=1)
    assert m.body("slosh").mass[0] == pytest.approx(liquid.modes[0].mass, rel=1e-6)
    assert m.body("rigid").mass[0] == pytest.approx(liquid.rigid_mass, rel=1e-6)
    assert m.body("rigid").ipos[2] == pytest.approx(liquid.rigid_height, rel=1e-4)
    assert m.body("rigid").inertia[0] == pytest.approx(liquid.rigid_inertia, rel=1e-4)
    assert m.body("sphere").inertia[0] == pytest.approx(liquid.sphere_inertia, rel=1e-4)
    assert m.body("sphere").inertia[2] == pytest.approx(liquid.polar_inertia, rel=1e-4)
    assert m.site("vertex").pos[2] == pytest.approx(liquid.modes[0].height, rel=1e-4)
    assert m.body("rigid").pos[2] == pytest.approx(TANK.cg_height)
    assert m.geom("liquid").size[0] == TANK.radius and m.geom("liquid").size[1] == TANK.fill_height / 2
    assert m.body("tank").mass[0] == pytest.approx(liquid.mass, rel=1e-6)  # the prescribed default container
    d = mujoco.MjData(m)
    # Alone (no callback) the mass rests near the vertex on its vertical joint's limit.
    mujoco.mj_step(m, d, 2000)
    assert abs(d.qpos[m.joint("slosh_z").qposadr[0]]) < 1e-3
    # Held by a force instead, the sensor reads +m_s g: the force of the tank on the mass.
    m.jnt_limited[:] = 0
    mujoco.mj_resetData(m, d)
    mass = m.body("slosh").mass[0]
    d.qfrc_applied[m.joint("slosh_z").dofadr[0]] = mass * 9.81
    mujoco.mj_forward(m, d)
    assert abs(d.qacc[m.joint("slosh_z").dofadr[0]]) < 1e-12
    np.testing.assert_allclose(d.sensordata[:3], [0, 0, mass * 9.81], atol=1e-9)


def test_assets_reject_unknown_names():
    with pytest.raises(ValueError, match="name"):
        assets.mjcf_path("nope.xml")
    with pytest.raises(ValueError, match="name"):
        assets.mjcf_path("../pyproject.toml")
    assert "<mujoco" in assets.mjcf_text()


def test_built_model_takes_its_numbers_from_the_parameters():
    sim = analog.build(MODEL, tank=TANK, tank_mass=2.5)
    m = sim.model
    assert m.body("slosh").mass[0] == pytest.approx(MODEL.mass)
    # The container is tank_mass; the liquid's rigid part m0 rides welded to it at H0.
    assert m.body("tank").mass[0] == pytest.approx(2.5)
    assert m.body("rigid").mass[0] == pytest.approx(TANK.nonsloshing_mass(1))
    assert m.body("rigid").ipos[2] == pytest.approx(TANK.nonsloshing_height(1))
    assert m.geom("liquid").size[0] == pytest.approx(MODEL.radius)
    assert m.geom("liquid").size[1] == pytest.approx(TANK.fill_height / 2)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    assert d.site("vertex").xpos[2] == pytest.approx(TANK.fill_height / 2 + TANK.slosh_height(1))
    # A translating one-mass model has the tank slide and the mass's three joints only.
    assert [m.joint(i).name for i in range(m.njnt)] == ["tank_slide", "slosh_x", "slosh_y", "slosh_z"]
    with pytest.raises(ValueError, match=r"tank must have the model's radius 0.15 m \(got a tank of radius 1 m\)"):
        analog.build(MODEL, tank=CylindricalTank(1.0, 2.0))
    np.testing.assert_allclose(m.opt.gravity, [0, 0, -MODEL.gravity])
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert m.opt.timestep == pytest.approx(analog.default_timestep(MODEL))
    assert sim.timestep <= MODEL.natural_period / 400
    assert not np.any(m.jnt_limited) and not np.any(m.jnt_stiffness) and not np.any(m.dof_damping)


_KINDS = (
    mujoco.mjtObj.mjOBJ_BODY,
    mujoco.mjtObj.mjOBJ_JOINT,
    mujoco.mjtObj.mjOBJ_GEOM,
    mujoco.mjtObj.mjOBJ_SITE,
    mujoco.mjtObj.mjOBJ_SENSOR,
)


def _names(m):
    """(kind, name) of every body (but the world), joint, geom, site and sensor; None for unnamed ones."""
    counts = {
        mujoco.mjtObj.mjOBJ_BODY: m.nbody,
        mujoco.mjtObj.mjOBJ_JOINT: m.njnt,
        mujoco.mjtObj.mjOBJ_GEOM: m.ngeom,
        mujoco.mjtObj.mjOBJ_SITE: m.nsite,
        mujoco.mjtObj.mjOBJ_SENSOR: m.nsensor,
    }
    return [
        (int(kind), mujoco.mj_id2name(m, kind, i) or None)
        for kind in _KINDS
        for i in range(1 if kind == mujoco.mjtObj.mjOBJ_BODY else 0, counts[kind])
    ]


def test_every_element_of_built_models_is_named_with_its_prefix():
    in_file = _names(mujoco.MjModel.from_xml_path(str(assets.mjcf_path())))
    assert all(name for _, name in in_file)
    # build(): the file's elements, all named, unprefixed — but the pitch hinge and the sphere,
    # which a translating single slosh mass does not have.
    single = set(in_file) - {
        (int(mujoco.mjtObj.mjOBJ_JOINT), "tank_pitch"),
        (int(mujoco.mjtObj.mjOBJ_JOINT), "sphere"),
        (int(mujoco.mjtObj.mjOBJ_BODY), "sphere"),
        (int(mujoco.mjtObj.mjOBJ_GEOM), "sphere"),
    }
    assert set(_names(analog.build(MODEL, tank=TANK).model)) == single
    # build_many(): each tank's elements once under its prefix, nothing else
    # (the tank slide is deleted for a tank riding on a vehicle).
    sim = analog.build_many(
        [analog.Mount(MODEL, "p_", excitation=Harmonic(0.001, 10.0)), analog.Mount(MODEL, "q_", target="deck")],
        vehicle=VEHICLE,
    )
    names = _names(sim.model)
    got = [(kind, name) for kind, name in names if name is not None and name[:2] in ("p_", "q_")]
    # Only the tank's subtree is attached: the file's floor (scenery) is not.
    subtree = [(kind, name) for kind, name in single if name != "floor"]
    want = [(kind, "p_" + name) for kind, name in subtree]
    want += [(kind, "q_" + name) for kind, name in subtree if name != "tank_slide"]
    assert sorted(got) == sorted(want)
    # The only unnamed elements are the vehicle's own.
    assert sum(name is None for _, name in names) == sum(
        name is None for _, name in _names(mujoco.MjModel.from_xml_string(VEHICLE))
    )


def test_runs_are_deterministic():
    ex = Harmonic.from_ratio(MODEL, 0.95, FORCING)
    sim = analog.build(MODEL, ex)
    first = sim.run(1.0, initial="swirl+")
    second = sim.run(1.0, initial="swirl+")
    np.testing.assert_array_equal(first.state, second.state)
    np.testing.assert_array_equal(first.force, second.force)


# -- accuracy against the reference ---------------------------------------------------------------


def test_planar_regime_matches_reference():
    ex = Harmonic.from_ratio(MODEL, 0.85, FORCING)
    duration = 40 * ex.period
    ref = _reference(MODEL, ex, duration, "perturbed")
    sim = analog.build(MODEL, ex, tank=TANK)
    mj = sim.run(duration, t_eval=ref.t, initial="perturbed")
    assert mj.engine == "mujoco"
    _compare(mj, ref, rel_zeta=1e-12)  # measured 3.3e-9, ζ 2.2e-13, force 3.3e-9
    # The motion is planar and of a sensible size (so the bound above is not vacuous).
    assert 0.01 < np.max(np.abs(ref.eta)) < 0.1
    a = MODEL.radius
    assert np.max(np.abs(sim.record.constraint_residual)) <= 1e-12 * a  # measured 2.3e-13 a
    # MuJoCo's own vertical joint agrees with the constraint's rise.
    np.testing.assert_allclose(mj.vertical, ref.vertical, rtol=0, atol=1e-11 * a)  # measured 2.0e-12 a
    # Drive force: the container and the rigid liquid obey (m_c + m0) ÿ_T = F_drive + F_y (slosh mass on tank).
    m_tank = sim.model.body("tank").mass[0] + sim.model.body("rigid").mass[0]
    want = m_tank * ex.acceleration(ref.t) - ref.force[:, 0]
    np.testing.assert_allclose(sim.record.drive_force, want, rtol=0, atol=1e-8 * np.max(np.abs(want)))  # 2.1e-9
    # MuJoCo's tank joint followed y_T(t).
    assert sim.data.qpos[sim.model.joint("tank_slide").qposadr[0]] == pytest.approx(
        ex.displacement(duration), abs=4e-12 * a
    )  # measured 6.8e-13 a


def test_rotary_regime_matches_reference():
    ex = Harmonic.from_ratio(MODEL, ROTARY_NU, FORCING)
    duration = 40 * ex.period
    start = _rotary_state()
    ref = _reference(MODEL, ex, duration, start)
    # It is the rotary regime: a swirl of one sense throughout, ζ as large as η, and the
    # start is on its periodic orbit (the reference is back there after 40 periods).
    L = ref.angular_momentum
    assert np.all(np.sign(L) == np.sign(L[0])) and np.min(np.abs(L)) > 0.5 * np.max(np.abs(L))
    assert np.max(np.abs(ref.zeta)) > 0.7 * np.max(np.abs(ref.eta))
    assert ref.t[-1] == duration
    np.testing.assert_allclose(ref.state[-1], start, rtol=0, atol=1e-9 * np.max(np.abs(start)))
    sim = analog.build(MODEL, ex, tank=TANK)
    mj = sim.run(duration, t_eval=ref.t, initial=start)
    _compare(mj, ref, rel=4e-8)  # measured 1.25e-8, ζ 1.25e-8, force 1.3e-8
    assert np.max(np.abs(sim.record.constraint_residual)) <= 5e-11 * MODEL.radius  # measured 1.2e-11 a


def test_constraint_residual_holds_at_every_step():
    # The records sample the run; here the residual is read after every single step
    # of 40 forcing periods on the rotary orbit (the largest excursion of the tests).
    ex = Harmonic.from_ratio(MODEL, ROTARY_NU, FORCING)
    sim = analog.build(MODEL, ex, tank=TANK)
    m, d = sim.model, sim.data
    px, py, pz = (m.joint("slosh_" + c).qposadr[0] for c in "xyz")
    kap = MODEL.curvature
    sim.reset(_rotary_state())
    worst = 0.0
    with sim.installed():
        for _ in range(math.ceil(40 * ex.period / sim.timestep)):
            mujoco.mj_step(m, d)
            x, y, z = d.qpos[px], d.qpos[py], d.qpos[pz]
            worst = max(worst, abs(z - kap * (x * x + y * y)))
    assert d.time >= 40 * ex.period
    assert math.hypot(d.qpos[px], d.qpos[py]) > 0.1 * MODEL.radius  # still swirling
    assert worst <= 5e-11 * MODEL.radius  # measured 1.6e-11 a


def test_prescribed_motion_is_exact_at_every_rk4_stage():
    # y_T(t) is evaluated at each RK4 stage's own time, so the analog converges at
    # fourth order: halving the step divides the error by about 16.  A force held
    # over the step (a mocap body, a force set between steps) would make it first
    # order (a factor of 2).
    ex = Harmonic.from_ratio(MODEL, 0.85, FORCING)
    duration = 5 * ex.period
    t_eval = np.arange(51) * (ex.period / 10)
    ref = _reference(MODEL, ex, duration, "swirl+", t_eval=t_eval)
    scale = np.max(np.abs(ref.eta))
    errors = []
    for n in (40, 80, 160):
        mj = analog.simulate(MODEL, ex, duration, t_eval=t_eval, initial="swirl+", timestep=MODEL.natural_period / n)
        errors.append(np.max(np.abs(mj.state[:, :2] - ref.state[:, :2])) / scale)
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 10), f"errors {errors} fall by {ratios}, not at fourth order"


def test_growth_of_the_swirl_from_a_small_seed_matches_reference():
    # Just above resonance the planar response is unstable: a ζ seed of 0.01 a grows.
    # The growth amplifies any difference between engines, so this is a hard case.
    ex = Harmonic.from_ratio(MODEL, ROTARY_NU, FORCING)
    duration = 40 * ex.period
    ref = _reference(MODEL, ex, duration, [0.0, 0.01, 0.0, 0.0])
    mj = analog.simulate(MODEL, ex, duration, t_eval=ref.t, initial=[0.0, 0.01, 0.0, 0.0])
    _compare(mj, ref, rel=2e-8, rel_zeta=1e-8)  # measured 6.0e-9, ζ 1.6e-9, force 6.9e-9


def test_energy_is_conserved_without_damping_and_forcing():
    model = MODEL.replace(gamma=0.0)
    w = model.omega
    start = [0.3, 0.0, 0.0, 0.2 * w]  # nonplanar: an ellipse through r = 0.3 a
    duration = 100 * model.natural_period
    sim = analog.build(model, None)
    m, d = sim.model, sim.data
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY

    def mujoco_energy():
        # MuJoCo's own kinetic and gravitational energy (its z and ż, its mass matrix)
        # plus the callback's springs.
        x, y = (d.qpos[m.joint("slosh_" + c).qposadr[0]] for c in "xy")
        r2 = x * x + y * y
        spring = 0.5 * model.correction_stiffness * r2 + model.spring_constant * r2**model.order / (2 * model.order)
        return d.energy[0] + d.energy[1] + spring

    sim.reset("rest")
    mujoco.mj_forward(m, d)
    e_rest = mujoco_energy()
    sim.reset(start)
    mujoco.mj_forward(m, d)
    e_start = mujoco_energy()
    mj = sim.run(duration, initial=start)
    e = mj.energy
    drift = np.max(np.abs(e - e[0])) / e[0]
    assert drift <= 5e-9, f"relative energy drift {drift:.3g}"  # measured 2.0e-9
    # The same from MuJoCo's side, start to end (measured from rest at the vertex).
    # (the same number to the rounding of MuJoCo's energies, which include the weights)
    assert abs(e_start - e_rest - e[0]) <= 8 * np.finfo(float).eps * (abs(e_start) + abs(e_rest))
    assert abs(mujoco_energy() - e_start) <= 5e-9 * e[0]  # measured 2.2e-9
    assert np.max(np.abs(mj.zeta)) > 0.1  # it did move out of plane
    assert np.max(np.abs(sim.record.constraint_residual)) <= 1e-10 * model.radius  # measured 4.6e-11 a


def test_drag_alone_takes_the_energy_its_force_does():
    # With the drag alone (γ = 0, no forcing) the mass loses, per unit m_s a², δ w³ per second,
    # w = |v_rel|/a = (|q̇|² + C²(q·q̇)²)^½: the drag acts on the whole relative velocity,
    # the rise included (docs/analog.md §2).  Simpson's rule on every step gives the integral.
    model = MODEL.replace(gamma=0.0, drag=0.5)
    sim = analog.build(model, None)
    dt = sim.timestep
    t = np.arange(2 * math.ceil(5 * model.natural_period / (2 * dt)) + 1) * dt
    mj = sim.run(t[-1], t_eval=t, initial=[0.3, 0.0, 0.0, 0.2 * model.omega])
    e = mj.energy / (model.mass * model.radius**2)
    eta, zeta, de, dz = mj.state.T
    w = np.sqrt(de * de + dz * dz + model.C**2 * (eta * de + zeta * dz) ** 2)
    lost = model.drag * simpson(w**3, x=t)
    assert 0.5 * e[0] < e[0] - e[-1] < e[0]  # the drag matters, and it only takes energy
    assert np.all(np.diff(e) < 0.0)
    assert abs((e[0] - e[-1]) - lost) <= 1e-8 * e[0]  # measured 1.1e-9 (without the rise in w: 1.1e-2)
    assert np.max(np.abs(sim.record.constraint_residual)) <= 1e-10 * model.radius  # measured 5.0e-11 a


def test_drag_at_resonance_matches_reference():
    # δ = 0.5 at y0/a = 0.01 halves the resonant amplitude that γ = 0.01 alone would allow.
    model = MODEL.replace(drag=0.5)
    ex = Harmonic.from_ratio(model, 1.0, 0.01)
    duration = 20 * ex.period
    ref = _reference(model, ex, duration, "perturbed")
    mj = analog.simulate(model, ex, duration, t_eval=ref.t, initial="perturbed")
    free = _reference(MODEL, ex, duration, "perturbed")
    assert np.max(np.abs(ref.eta)) < 0.7 * np.max(np.abs(free.eta))  # 0.128 against 0.255
    _compare(mj, ref, rel_zeta=2e-11)  # measured 4.9e-9, ζ 2.0e-12, force 5.4e-9


def test_independent_C_with_correction_spring_matches_reference():
    model = MODEL.replace(C=2.0)
    assert abs(model.correction_stiffness) > 0.05 * model.mass * model.omega**2
    ex = Harmonic.from_ratio(model, 0.85, FORCING)
    duration = 40 * ex.period
    ref = _reference(model, ex, duration, "perturbed")
    mj = analog.simulate(model, ex, duration, t_eval=ref.t, initial="perturbed")
    _compare(mj, ref, rel_zeta=1e-12)  # measured 3.3e-9, ζ 2.2e-13


def test_output_falls_exactly_on_arbitrary_sample_times():
    ex = Harmonic.from_ratio(MODEL, 0.9, FORCING)
    rng = np.random.default_rng(3)
    t_eval = np.sort(rng.uniform(0.0, 3.0, 40))
    ref = _reference(MODEL, ex, 3.0, "swirl+", t_eval=t_eval)
    mj = analog.simulate(MODEL, ex, 3.0, t_eval=t_eval, initial="swirl+")
    np.testing.assert_array_equal(mj.t, t_eval)
    _compare(mj, ref, rel_zeta=5e-10)  # measured 2.8e-9, ζ 1.1e-10


def test_initial_presets_are_the_reference_ones():
    for preset in ("rest", "perturbed", "swirl+", "swirl-"):
        tr = analog.simulate(MODEL, None, 0.01, t_eval=[0.0, 0.01], initial=preset)
        np.testing.assert_allclose(tr.state[0], reference.initial_state(MODEL, preset), rtol=0, atol=1e-15)


@pytest.mark.parametrize("initial", ["swirl+", "swirl-"])
def test_swirl_sense_is_the_one_mujoco_sees(initial):
    # The sense of a swirl from MuJoCo's own state: the slosh body's angular momentum
    # about the upward tank axis, X v_Y − Y v_X (world frame, the tank at rest at the
    # origin), against Trajectory.angular_momentum and the words of the classifier.
    from sloshsim import regimes

    model = MODEL.replace(gamma=0.0)
    r = 0.2
    nu = math.sqrt(1 + model.alpha * r * r)  # the free circular orbit's own rate (rotary backbone)
    ex = Harmonic.from_ratio(model, nu, 1e-9)  # a Harmonic only to give classify its period
    sense = 1 if initial == "swirl+" else -1
    start = reference.initial_state(model, initial) * (r / reference.SWIRL_SEED) * [1, 1, 1, nu]
    sim = analog.build(model, ex)
    m, d = sim.model, sim.data
    assert m.opt.gravity[2] < 0  # Z is up: "seen from above" is seen from +Z
    mj = sim.run(22 * ex.period, initial=start)
    body = m.body("slosh").id
    rel = d.xpos[body] - d.xpos[m.body("tank").id]
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)  # world frame: (angular, linear)
    L_up = rel[0] * vel[4] - rel[1] * vel[3]
    assert L_up == pytest.approx(-(model.radius**2) * mj.angular_momentum[-1], rel=1e-13)  # equal to rounding
    assert np.sign(L_up) == -sense  # swirl+: clockwise seen from above
    c = regimes.classify(mj)
    assert c.motion == regimes.Motion.ROTARY and c.swirl == sense
    assert c.description == (
        "rotary, clockwise seen from above" if L_up < 0 else "rotary, counter-clockwise seen from above"
    )


# -- several tanks, several models, other models ----------------------------------------------------


def test_two_tanks_in_one_model_each_match_their_reference():
    # The second tank differs in size and C (and so in every constant of the callback),
    # and is in the other regime, so a mix-up between tanks cannot go unnoticed.
    big = CylindricalTank(radius=0.2, fill_height=0.4)
    other = BauerModel.from_tank(big, alpha=2.0 / 3.0, gamma=0.01, C=2.0)
    ex1 = Harmonic.from_ratio(MODEL, 0.85, FORCING)
    ex2 = Harmonic.from_ratio(other, ROTARY_NU, FORCING)
    mounts = [
        analog.Mount(MODEL, "front_", excitation=ex1, tank=TANK),
        analog.Mount(other, "rear_", excitation=ex2, tank=big, pos=(1.0, 0.0, 0.0)),
    ]
    sim = analog.build_many(mounts)
    duration = 40 * max(ex1.period, ex2.period)
    t_eval = reference.default_t_eval(MODEL, ex1, duration)
    out = sim.run_all(duration, t_eval=t_eval, initial={"front_": "perturbed", "rear_": "swirl+"})
    _compare(out["front_"], _reference(MODEL, ex1, duration, "perturbed", t_eval), rel_zeta=1e-12)  # 3.3e-9, 2.2e-13
    _compare(out["rear_"], _reference(other, ex2, duration, "swirl+", t_eval), rel_zeta=5e-10)  # 3.7e-9, 5.5e-11
    assert set(sim.records) == {"front_", "rear_"}
    for prefix, bm, bound in (("front_", MODEL, 1e-12), ("rear_", other, 5e-11)):  # measured 2.3e-13 a, 8.7e-12 a
        assert np.max(np.abs(sim.records[prefix].constraint_residual)) <= bound * bm.radius


def _plain_model():
    return mujoco.MjModel.from_xml_string(
        "<mujoco><option integrator='RK4'/><worldbody><body name='p'><joint name='h' type='hinge' axis='0 1 0'/>"
        "<geom type='capsule' fromto='0 0 0 0 0 -0.5' size='0.02' mass='1'/></body></worldbody></mujoco>"
    )


def _slosh_state(sim, prefix=""):
    """(η, ζ, η̇, ζ̇) of a tank, read through the joint names."""
    m, d = sim.model, sim.data
    a = next(mt.model.radius for mt in sim.mounts if mt.prefix == prefix)
    x, y = (m.joint(prefix + "slosh_" + c) for c in "xy")
    return np.array([d.qpos[y.qposadr[0]], d.qpos[x.qposadr[0]], d.qvel[y.dofadr[0]], d.qvel[x.dofadr[0]]]) / a


def test_two_models_in_one_process_and_a_plain_model_are_served_independently():
    # Two slosh models and a plain pendulum, stepped in turn under one installed
    # callback for 40 forcing periods: each slosh model matches its own reference,
    # and the pendulum is bit for bit what it is with no callback at all.
    ex_a = Harmonic.from_ratio(MODEL, 0.85, FORCING)
    model_b = MODEL.replace(C=2.0)
    ex_b = Harmonic.from_ratio(model_b, 1.1, FORCING)
    sim_a = analog.build(MODEL, ex_a)
    sim_b = analog.build(model_b, ex_b)
    assert sim_a.timestep == sim_b.timestep
    dt = sim_a.timestep
    plain = _plain_model()
    plain.opt.timestep = dt
    d_plain = mujoco.MjData(plain)
    d_alone = mujoco.MjData(plain)
    hinge = plain.joint("h").qposadr[0]
    d_plain.qpos[hinge] = d_alone.qpos[hinge] = 0.5
    sim_a.reset("perturbed")
    sim_b.reset("swirl-")
    per_sample = 8
    n_samples = math.ceil(40 * ex_a.period / (per_sample * dt))
    states = {"a": [_slosh_state(sim_a)], "b": [_slosh_state(sim_b)]}
    with _passive.installed():
        for _ in range(n_samples):
            mujoco.mj_step(sim_a.model, sim_a.data, per_sample)
            mujoco.mj_step(sim_b.model, sim_b.data, per_sample)
            mujoco.mj_step(plain, d_plain, per_sample)
            states["a"].append(_slosh_state(sim_a))
            states["b"].append(_slosh_state(sim_b))
    mujoco.mj_step(plain, d_alone, n_samples * per_sample)  # no callback at all
    np.testing.assert_array_equal(d_plain.qpos, d_alone.qpos)
    np.testing.assert_array_equal(d_plain.qvel, d_alone.qvel)
    t_eval = np.arange(n_samples + 1) * (per_sample * dt)
    for key, sim, model, ex, start in (("a", sim_a, MODEL, ex_a, "perturbed"), ("b", sim_b, model_b, ex_b, "swirl-")):
        assert sim.data.time == pytest.approx(t_eval[-1], rel=1e-12)
        ref = _reference(model, ex, t_eval[-1], start, t_eval=t_eval)
        got = np.array(states[key])
        scale = np.max(np.abs(ref.eta))
        assert np.max(np.abs(got[:, :2] - ref.state[:, :2])) <= 2e-8 * scale  # measured 4.2e-9, 5.0e-9


# -- riding on a vehicle ---------------------------------------------------------------------------

VEHICLE = """
<mujoco model="cart">
  <worldbody>
    <body name="base" pos="0 0 0.2">
      <geom type="box" size="0.4 0.3 0.05" mass="20" contype="0" conaffinity="0"/>
      <site name="deck" pos="0.2 0 0.05"/>
    </body>
    <body name="cart" pos="0 2 0.2">
      <joint name="cart_y" type="slide" axis="0 1 0"/>
      <geom type="box" size="0.4 0.3 0.05" mass="20" contype="0" conaffinity="0"/>
      <site name="cart_deck" pos="0 0 0.05"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_tank_on_a_static_vehicle_site_matches_the_still_reference():
    sim = analog.build_many(
        [
            analog.Mount(MODEL, "t1_", target="deck", tank=TANK),
            analog.Mount(MODEL, "t2_", target="base", pos=(-0.2, 0.0, 0.05)),
        ],
        vehicle=VEHICLE,
    )
    assert sim.model.joint("t1_slosh_x") is not None and sim.model.sensor("t2_slosh_force") is not None
    duration = 10 * MODEL.natural_period
    start = [0.2, 0.0, 0.0, 0.15 * MODEL.omega]
    t_eval = reference.default_t_eval(MODEL, Still(), duration)
    out = sim.run_all(duration, t_eval=t_eval, initial=start)
    ref = _reference(MODEL, None, duration, start, t_eval)
    for tr in out.values():
        _compare(tr, ref, rel=2e-8)  # measured 3.8e-9, ζ 4.8e-9, force 5.0e-9


def test_tanks_riding_a_free_cart_conserve_momentum_and_energy():
    model = MODEL.replace(gamma=0.0)
    sim = analog.build_many(
        [
            analog.Mount(model, "a_", target="cart_deck", pos=(0.2, 0.0, 0.0), tank=TANK),
            analog.Mount(model, "b_", target="cart_deck", pos=(-0.2, 0.0, 0.0), tank=TANK),
        ],
        vehicle=VEHICLE,
    )
    m, d = sim.model, sim.data
    sim.reset({"a_": [0.3, 0.0, 0.0, 0.0], "b_": [0.0, 0.2, 0.1 * model.omega, 0.0]})
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY

    def momentum_and_energy():
        mujoco.mj_forward(m, d)
        # Y momentum: cart + both tanks' rigid masses move with the cart; slosh masses add their own.
        p = 0.0
        for b in range(1, m.nbody):
            vel = np.zeros(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
            p += m.body_mass[b] * vel[4]  # linear velocity of the body frame; frames sit at the c.o.m.
        spring = 0.0
        for prefix in ("a_", "b_"):
            x = d.qpos[m.joint(prefix + "slosh_x").qposadr[0]]
            y = d.qpos[m.joint(prefix + "slosh_y").qposadr[0]]
            r2 = x * x + y * y
            spring += 0.5 * model.correction_stiffness * r2 + model.spring_constant * r2**model.order / (
                2 * model.order
            )
        return p, d.energy[0] + d.energy[1] + spring

    p0, e0 = momentum_and_energy()
    assert abs(p0) > 0.01 * model.mass * model.radius * model.omega  # the b_ mass starts moving along Y
    residual = 0.0
    with sim.installed():
        for _ in range(40):
            mujoco.mj_step(m, d, 50)
            for prefix in ("a_", "b_"):
                x = d.qpos[m.joint(prefix + "slosh_x").qposadr[0]]
                y = d.qpos[m.joint(prefix + "slosh_y").qposadr[0]]
                z = d.qpos[m.joint(prefix + "slosh_z").qposadr[0]]
                residual = max(residual, abs(z - model.curvature * (x * x + y * y)))
        p1, e1 = momentum_and_energy()
    cart_v = d.qvel[m.joint("cart_y").dofadr[0]]
    assert abs(cart_v) > 1e-3  # the sloshing really pushed the cart about
    assert abs(p1 - p0) <= 1e-14 * abs(p0)  # measured 1.4e-15
    assert abs(e1 - e0) <= 1e-11 * abs(e0)  # measured 2.3e-12
    assert residual <= 2e-10 * model.radius  # measured 5.6e-11 a


def test_tank_riding_a_free_cart_matches_the_coupled_equations():
    # Free mode against an independent ODE of the whole system: a cart of rigid mass
    # M_r (cart, tank body, nonsloshing mass) sliding freely along Y, carrying the
    # slosh mass.  The tank's acceleration is no longer given: the slosh force moves
    # the cart, (M_r + m_s) Ÿ + m_s a η̈ = 0, and the mass feels −Ÿ as in docs/model.md §4.
    # q̈ is affine in that forcing, so each right-hand side solves for Ÿ exactly.
    model = MODEL
    sim = analog.build_many([analog.Mount(model, "t_", target="cart_deck", tank=TANK)], vehicle=VEHICLE)
    m, d = sim.model, sim.data
    ms, a = model.mass, model.radius
    M_r = m.body_subtreemass[m.body("cart").id] - m.body("t_slosh").mass[0]
    assert M_r == pytest.approx(20.0 + TANK.nonsloshing_mass(1))
    np.testing.assert_allclose(m.opt.gravity, [0, 0, -model.gravity])

    def accelerations(s):
        q = s[2:6]
        free = dynamics.acceleration(model, q, 0.0)
        per_unit = dynamics.acceleration(model, q, 1.0) - free
        ydd = -ms * a * free[0] / (M_r + ms - ms * per_unit[0])
        return ydd, free - per_unit * ydd / a

    def rhs(t, s):
        ydd, qdd = accelerations(s)
        return [s[1], ydd, s[4], s[5], qdd[0], qdd[1]]

    start = [0.2, 0.0, 0.0, 0.15 * model.omega]
    duration = 20 * model.natural_period
    t_eval = reference.default_t_eval(model, None, duration)
    sol = solve_ivp(rhs, (0.0, duration), [0.0, 0.0, *start], method="DOP853", t_eval=t_eval, rtol=RTOL, atol=ATOL)
    want = sol.y.T
    tr = sim.run_all(duration, t_eval=t_eval, initial=start)["t_"]
    scale = np.max(np.abs(want[:, 2]))
    assert np.max(np.abs(tr.state[:, :2] - want[:, 2:4])) <= 3e-8 * scale  # measured 7.0e-9
    # The cart really moved, and to where the coupled equations put it.
    cart = m.joint("cart_y")
    assert np.max(np.abs(want[:, 0])) > 0.01 * a
    assert d.qpos[cart.qposadr[0]] == pytest.approx(want[-1, 0], abs=1e-8 * np.max(np.abs(want[:, 0])))  # 2.0e-9
    assert d.qvel[cart.dofadr[0]] == pytest.approx(want[-1, 1], abs=2e-8 * np.max(np.abs(want[:, 1])))  # 5.1e-9
    # The trajectory records the tank's own motion in free mode (the cart's), not zeros.
    np.testing.assert_allclose(tr.tank, want[:, 0], rtol=0, atol=1e-8 * np.max(np.abs(want[:, 0])))
    np.testing.assert_allclose(tr.pitch, 0.0, atol=1e-12)
    # MuJoCo's force of the mass on the tank (its sensor) is the coupled system's.
    acc = [accelerations(s) for s in want]
    ydd = np.array([x[0] for x in acc])
    qdd = np.array([x[1] for x in acc])
    q, dq = want[:, 2:4], want[:, 4:6]
    zdd = model.C * a * (np.sum(q * qdd, axis=1) + np.sum(dq * dq, axis=1))
    force = np.column_stack([-ms * (ydd + a * qdd[:, 0]), -ms * a * qdd[:, 1], -ms * (zdd + model.gravity)])
    assert np.max(np.abs(tr.force - force)) <= 3e-8 * np.max(np.abs(force[:, :2]))  # measured 7.5e-9
    assert np.max(np.abs(sim.records["t_"].constraint_residual)) <= 1e-10 * a  # measured 2.3e-11 a
    assert np.all(np.isnan(sim.records["t_"].drive_force))  # no drive in free mode


# -- bad input, divergence, hooks ----------------------------------------------------------------------


def test_too_coarse_timestep_is_refused():
    # The message names the parameter, the value given and the valid range.
    coarse = MODEL.natural_period / 19
    limit = MODEL.natural_period / 20
    with pytest.raises(
        ValueError,
        match=rf"timestep must be in \(0, {limit:.6g}\] s.*1/20 of the shortest natural "
        rf"period \(got {coarse!r} s\)",
    ):
        analog.build(MODEL, timestep=coarse)
    analog.build(MODEL, timestep=MODEL.natural_period / 21)
    with pytest.raises(ValueError, match=r"timestep must be a finite number > 0 \(got -1.0\)"):
        analog.build(MODEL, timestep=-1.0)
    # With several tanks the shortest natural period sets the limit.
    fast = MODEL.replace(omega=2 * MODEL.omega)
    with pytest.raises(ValueError, match=rf"timestep must be in \(0, {fast.natural_period / 20:.6g}\] s"):
        analog.build_many([analog.Mount(MODEL, "a_"), analog.Mount(fast, "b_")], timestep=limit)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"integrator": "RK5"}, "integrator"),
    ],
)
def test_bad_build_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        analog.build(MODEL, **kwargs)


def test_bad_models_and_durations():
    with pytest.raises(ValueError, match="model"):
        analog.build("tank")
    with pytest.raises(ValueError, match="duration"):
        analog.simulate(MODEL, None, -1.0)
    with pytest.raises(ValueError, match="motion must be a TankMotion, an Excitation"):
        analog.build(MODEL, 3.0)


def test_attach_errors_name_the_problem():
    # Parameter, value given, and what would be valid.
    with pytest.raises(
        ValueError,
        match=r"target must name a body or site of the vehicle \(got 'hull'; "
        r"bodies \['base', 'cart'\], sites \['deck', 'cart_deck'\]\)",
    ):
        analog.build_many([analog.Mount(MODEL, "a_", target="hull")], vehicle=VEHICLE)
    with pytest.raises(
        ValueError,
        match=r"prefix must be unique per tank.*\(got 'a_' for mounts \[0, 2\]; "
        r"prefixes \['a_', 'b_', 'a_'\]\)",
    ):
        analog.build_many(
            [
                analog.Mount(MODEL, "a_", target="deck"),
                analog.Mount(MODEL, "b_", target="deck"),
                analog.Mount(MODEL, "a_", target="base"),
            ],
            vehicle=VEHICLE,
        )
    with pytest.raises(ValueError, match="prefix"):
        analog.build_many([analog.Mount(MODEL, "", target="deck")], vehicle=VEHICLE)
    with pytest.raises(ValueError, match="vehicle"):
        analog.build_many([analog.Mount(MODEL, "a_", target="deck")])
    with pytest.raises(ValueError, match="prefix.*'x_tank'"):
        analog.build_many([analog.Mount(MODEL, "x_", target="deck")], vehicle=VEHICLE.replace('"cart"', '"x_tank"'))
    with pytest.raises(ValueError, match="excitation"):
        analog.Mount(MODEL, "a_", excitation=Harmonic(0.01, 5.0), target="deck")
    with pytest.raises(ValueError, match="vehicle"):
        analog.build_many([analog.Mount(MODEL, "a_", target="deck")], vehicle="/no/such/file.xml")


def test_divergence_raises_with_the_partial_trajectory():
    model = MODEL.replace(gamma=0.0, alpha=0.0)
    ex = Harmonic.from_ratio(model, 1.0, 0.05)  # undamped resonance: the mass reaches the wall
    with pytest.raises(SloshDivergence) as info:
        analog.simulate(model, ex, 30.0)
    err = info.value
    part = err.trajectory
    assert part is not None and 0 < len(part) and part.engine == "mujoco"
    assert np.all(part.r <= 1.0) and err.time > part.t[-1]
    assert err.time < 30.0
    assert mujoco.get_mjcb_passive() is None
    # As in the reference: it diverges there too, MuJoCo noticing at the first output
    # sample after the reference's wall event, with the same samples before it.
    with pytest.raises(SloshDivergence) as ref_info:
        _reference(model, ex, 30.0, None)
    ref_err = ref_info.value
    spacing = part.t[1] - part.t[0]
    assert ref_err.time <= err.time <= ref_err.time + spacing
    np.testing.assert_array_equal(part.t, ref_err.trajectory.t)
    np.testing.assert_allclose(part.eta, ref_err.trajectory.eta, rtol=0, atol=2e-7)  # measured 4.4e-8


def test_an_exception_in_the_callback_surfaces_from_run_and_the_user_callback_is_restored():
    # The excitation is evaluated inside the callback, at every RK4 stage: what it
    # raises must come out of mj_step (and run) as the very same object.
    from sloshsim import Prescribed

    boom = ArithmeticError("accelerometer failed")

    def accel(t):
        if t > 0.5:
            raise boom
        return 0.0

    seen = []

    def user_callback(m, d):
        seen.append(m.nv)

    sim = analog.build(MODEL, Prescribed(accel, max_frequency=MODEL.omega))
    plain = _plain_model()
    mujoco.set_mjcb_passive(user_callback)
    try:
        with pytest.raises(ArithmeticError) as info:
            sim.run(1.0, initial="swirl+")
        assert info.value is boom
        assert mujoco.get_mjcb_passive() is user_callback
        assert 0.5 < sim.data.time <= 0.5 + sim.timestep * 1.01
        # Inside sloshsim's block the user's callback still serves the user's models.
        with sim.installed():
            mujoco.mj_step(plain, mujoco.MjData(plain))
        assert seen and mujoco.get_mjcb_passive() is user_callback
    finally:
        mujoco.set_mjcb_passive(None)


def test_building_and_stepping_inside_an_installed_block():
    # MuJoCo refuses to compile while a Python callback is installed; building a
    # simulation (and any model through _passive.compile_spec) works inside the block.
    ex = Harmonic.from_ratio(MODEL, 0.85, FORCING)
    with _passive.installed():
        sim = analog.build(MODEL, ex)
        assert mujoco.get_mjcb_passive() is not None
        sim.reset("swirl+")
        sim.step(100)
        riding = analog.build_many([analog.Mount(MODEL, "a_", target="deck")], vehicle=VEHICLE)
        riding.reset("swirl+")
        riding.step(10)
        assert riding.data.time > 0
    got = _slosh_state(sim)
    ref = _reference(MODEL, ex, sim.data.time, "swirl+", t_eval=[sim.data.time])
    np.testing.assert_allclose(got[:2], ref.state[-1, :2], rtol=0, atol=1e-9 * np.max(np.abs(got[:2])))  # 1.7e-10
    assert mujoco.get_mjcb_passive() is None


def test_comparison_models_can_register_their_engine():
    calls = []

    class Fake:
        kind = "fake-for-test"

    def builder(model, excitation, *, timestep, integrator):
        calls.append((model, excitation, timestep, integrator))
        return "engine"

    analog.register_engine("fake-for-test", builder=builder)
    fake = Fake()
    assert analog.build(fake, None, timestep=0.001) == "engine"
    assert calls == [(fake, None, 0.001, "RK4")]
    with pytest.raises(ValueError, match="kind"):
        analog.register_engine("", builder=builder)
    with pytest.raises(ValueError, match="builder or simulator"):
        analog.register_engine("other")


def test_spherical_pendulum_is_simulated_by_its_own_engine():
    from sloshsim import pendulum

    pm = pendulum.PendulumModel.from_bauer(MODEL)
    ex = Harmonic.from_ratio(MODEL, 0.85, FORCING)
    t_eval = np.linspace(0.0, 2.0, 21)
    tr = analog.simulate(pm, ex, 2.0, t_eval=t_eval, initial="perturbed")
    ref = pendulum.simulate_reference(pm, ex, 2.0, t_eval=t_eval, initial="perturbed")
    assert tr.engine != "reference"
    np.testing.assert_allclose(tr.eta, ref.eta, rtol=0, atol=3e-8 * np.max(np.abs(ref.eta)))  # measured 6.8e-9
    with pytest.raises(ValueError, match="simulate"):
        analog.build(pm, ex)


def test_default_timestep_rule():
    ex = Harmonic.from_ratio(MODEL, 3.0, FORCING)  # forcing faster than the natural frequency
    assert analog.default_timestep(MODEL, ex) == pytest.approx(2 * math.pi / (analog.STEPS_PER_PERIOD * ex.frequency))
    slow = Harmonic.from_ratio(MODEL, 0.5, FORCING)
    assert analog.default_timestep(MODEL, slow) == pytest.approx(
        2 * math.pi / (analog.STEPS_PER_PERIOD * MODEL.omega * math.sqrt(1 + MODEL.alpha))
    )


PUSHED_CART = """
<mujoco model="pushed">
  <worldbody>
    <body name="cart" pos="0 0 0.2">
      <joint name="cart_y" type="slide" axis="0 1 0"/>
      <geom type="box" size="0.4 0.3 0.05" mass="5" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator><motor name="push" joint="cart_y" gear="1"/></actuator>
</mujoco>
"""


@pytest.mark.parametrize("how", ["actuator", "xfrc_applied", "qfrc_applied"])
def test_forces_on_the_vehicle_enter_the_multiplier(how):
    # Every way of pushing the vehicle must reach the paraboloid multiplier within the
    # same RK4 stage, so the mass stays on its paraboloid and momentum grows by F t.
    model = MODEL.replace(gamma=0.0)
    sim = analog.build_many([analog.Mount(model, "t_", target="cart", tank=TANK)], vehicle=PUSHED_CART)
    m, d = sim.model, sim.data
    sim.reset([0.2, 0.0, 0.0, 0.1 * model.omega])
    push = 3.0  # N along Y
    if how == "actuator":
        d.ctrl[0] = push
    elif how == "xfrc_applied":
        d.xfrc_applied[m.body("cart").id, 1] = push
    else:
        d.qfrc_applied[m.joint("cart_y").dofadr[0]] = push

    def momentum():
        mujoco.mj_forward(m, d)
        total = 0.0
        for b in range(1, m.nbody):
            vel = np.zeros(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
            total += m.body_mass[b] * vel[4]
        return total

    p0 = momentum()
    residual = 0.0
    steps = 400
    with sim.installed():
        for _ in range(steps // 20):
            mujoco.mj_step(m, d, 20)
            x, y, z = (d.qpos[m.joint("t_slosh_" + c).qposadr[0]] for c in "xyz")
            residual = max(residual, abs(z - model.curvature * (x * x + y * y)))
    t = steps * m.opt.timestep
    assert momentum() - p0 == pytest.approx(push * t, rel=5e-15)  # measured 6.7e-16
    assert residual <= 1e-10 * model.radius  # measured 3.4e-11 a


@pytest.mark.parametrize("how", ["qfrc_applied", "xfrc_applied", "xfrc_on_tank"])
def test_applied_forces_enter_the_multipliers_of_a_built_model(how):
    # A steady push F along Y on the slosh mass acts like a tank acceleration −F/m_s:
    # MuJoCo must match the reference forced by ÿ_T − F/m_s, the mass staying on its
    # paraboloid.  A push on the tank body is taken up by the drive: no change at all.
    from sloshsim import Prescribed

    ex = Harmonic.from_ratio(MODEL, 0.85, FORCING)
    push = 0.02 * MODEL.mass * MODEL.omega**2 * MODEL.radius
    sim = analog.build(MODEL, ex)
    m, d = sim.model, sim.data
    sim.reset("perturbed")
    if how == "qfrc_applied":
        d.qfrc_applied[m.joint("slosh_y").dofadr[0]] = push
    elif how == "xfrc_applied":
        d.xfrc_applied[m.body("slosh").id, 1] = push
    else:
        d.xfrc_applied[m.body("tank").id, 1] = push
    per_sample = 8
    n_samples = math.ceil(10 * ex.period / (per_sample * sim.timestep))
    px, py, pz = (m.joint("slosh_" + c).qposadr[0] for c in "xyz")
    states = [_slosh_state(sim)]
    residual = 0.0
    with sim.installed():
        for _ in range(n_samples):
            mujoco.mj_step(m, d, per_sample)
            states.append(_slosh_state(sim))
            residual = max(residual, abs(d.qpos[pz] - MODEL.curvature * (d.qpos[px] ** 2 + d.qpos[py] ** 2)))
    t_eval = np.arange(n_samples + 1) * (per_sample * sim.timestep)
    shift = 0.0 if how == "xfrc_on_tank" else push / MODEL.mass
    felt = Prescribed(lambda t: ex.acceleration(t) - shift, max_frequency=ex.frequency)
    ref = _reference(MODEL, felt, t_eval[-1], "perturbed", t_eval=t_eval)
    states = np.array(states)
    assert np.max(np.abs(states[:, :2] - ref.state[:, :2])) <= 2e-8 * np.max(np.abs(ref.eta))  # measured 4.1e-9
    assert residual <= 2e-12 * MODEL.radius  # measured 2.9e-13 a … 9.2e-13 a
    # The tank still follows y_T(t).
    assert d.qpos[m.joint("tank_slide").qposadr[0]] == pytest.approx(
        ex.displacement(d.time), abs=5e-12 * MODEL.radius
    )  # 8.5e-13 a


def test_assets_are_found_in_an_installed_layout(tmp_path):
    # pyproject installs mjcf/ as the package sloshsim.mjcf; mimic that layout.
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    src = Path(assets.__file__).resolve().parent
    shutil.copytree(src, tmp_path / "sloshsim", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(src.parent / "mjcf", tmp_path / "sloshsim" / "mjcf", ignore=shutil.ignore_patterns("__pycache__"))
    code = "from sloshsim import assets; print(assets.mjcf_path('tank.xml'))"
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env={"PYTHONPATH": str(tmp_path)},
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert Path(out) == tmp_path / "sloshsim" / "mjcf" / "tank.xml"


def test_fast_single_tank_callback_agrees_with_the_general_one(monkeypatch):
    # build() uses a specialised callback for its own 4-dof model; the general one
    # (several tanks, vehicles) must give the same run to rounding.
    ex = Harmonic.from_ratio(MODEL, 0.9, FORCING)
    fast = analog.build(MODEL, ex, callback="python")
    monkeypatch.setattr(analog._sim, "block_pattern", lambda mjm: False)
    general = analog.build(MODEL, ex, callback="python")
    assert fast._call.__qualname__ != general._call.__qualname__
    a = fast.run(3.0, initial="swirl+")
    b = general.run(3.0, initial="swirl+")
    scale = np.max(np.abs(a.eta))
    np.testing.assert_allclose(b.state[:, :2], a.state[:, :2], rtol=0, atol=5e-15 * scale)  # measured 9.6e-16
    np.testing.assert_allclose(general.record.drive_force, fast.record.drive_force, rtol=1e-12)  # 1.1e-13


@pytest.mark.parametrize("integrator", ["Euler", "implicitfast"])
def test_first_order_integrators_work_less_accurately(integrator):
    # The callback's forces are explicit in every integrator: a one-stage method is
    # first order, so at the same step it is far less accurate than RK4, but sane.
    ex = Harmonic.from_ratio(MODEL, 0.85, FORCING)
    duration = 5 * ex.period
    ref = _reference(MODEL, ex, duration, "swirl+")
    sim = analog.build(MODEL, ex, integrator=integrator)
    mj = sim.run(duration, t_eval=ref.t, initial="swirl+")
    err = np.max(np.abs(mj.eta - ref.eta)) / np.max(np.abs(ref.eta))
    assert 1e-3 < err < 2e-2  # measured 5.7e-3 (RK4 at the same step: 2.2e-9)
    assert np.max(np.abs(sim.record.constraint_residual)) < 5e-5 * MODEL.radius  # measured 7.0e-6 a


@pytest.mark.parametrize("order", [1, 3])
def test_other_spring_orders_match_reference(order):
    model = MODEL.replace(order=order, alpha=0.5)
    ex = Harmonic.from_ratio(model, 0.9, 0.02)
    duration = 5 * ex.period
    ref = _reference(model, ex, duration, "swirl+")
    mj = analog.simulate(model, ex, duration, t_eval=ref.t, initial="swirl+")
    # measured p = 1: 7.8e-9, ζ 2.6e-10; p = 3: 4.2e-9, ζ 3.0e-11
    _compare(mj, ref, **{1: dict(rel=2.5e-8, rel_zeta=1e-9), 3: dict(rel=1.2e-8, rel_zeta=1.5e-10)}[order])


def test_chirp_and_prescribed_excitations_match_reference():
    from sloshsim import Chirp, Prescribed

    w = MODEL.omega
    # A 4 s run of an 8 s sweep: the linear part only (the hold is the next test's).
    chirp = Chirp(amplitude=0.005 * MODEL.radius, start_frequency=0.8 * w, end_frequency=1.0 * w, sweep_time=8.0)
    y0, Om = 0.004 * MODEL.radius, 0.95 * w
    pre = Prescribed(
        lambda t: -y0 * Om * Om * math.cos(Om * t),
        max_frequency=Om,
        disp=lambda t: y0 * math.cos(Om * t),
        vel=lambda t: -y0 * Om * math.sin(Om * t),
    )
    for ex in (chirp, pre):
        ref = _reference(MODEL, ex, 4.0, "perturbed")
        sim = analog.build(MODEL, ex)
        mj = sim.run(4.0, t_eval=ref.t, initial="perturbed")
        _compare(mj, ref, rel_zeta=5e-13)  # measured chirp 1.9e-9, ζ 2.0e-13; prescribed 2.9e-9, ζ 7.4e-14
        # The tank joint followed the prescribed displacement.
        assert sim.data.qpos[sim.model.joint("tank_slide").qposadr[0]] == pytest.approx(
            ex.displacement(4.0), abs=5e-12 * MODEL.radius
        )  # 1.1e-13 a, 9.2e-13 a


def test_chirp_past_its_sweep_matches_reference():
    # A down-sweep run to three times its sweep time: through the rounded corner
    # into the held end frequency, where the old chirp reached negative frequencies.
    from sloshsim import Chirp

    w = MODEL.omega
    chirp = Chirp(amplitude=0.005 * MODEL.radius, start_frequency=1.1 * w, end_frequency=0.9 * w, sweep_time=1.5)
    ref = _reference(MODEL, chirp, 4.5, "perturbed")
    sim = analog.build(MODEL, chirp)
    mj = sim.run(4.5, t_eval=ref.t, initial="perturbed")
    _compare(mj, ref, rel_zeta=5e-13)  # measured (with Chirp.motion in the callback) 3.9e-9, ζ 8.2e-14
    assert sim.data.qpos[sim.model.joint("tank_slide").qposadr[0]] == pytest.approx(
        chirp.displacement(4.5), abs=5e-12 * MODEL.radius
    )  # 8.6e-13 a


def test_benchmark_script_measures_both_rates(capsys):
    # A smoke run of scripts/bench_analog.py (tiny step counts: the figures are not
    # judged here, only that it measures and prints what the README quotes).
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scripts" / "bench_analog.py"
    spec = importlib.util.spec_from_file_location("bench_analog", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    status = bench.main(["--steps", "200", "--repeats", "1", "--members", "4", "--periods", "1"])
    out = capsys.readouterr().out
    assert status in (0, 1) and mujoco.get_mjcb_passive() is None

    def number(label):
        return float(out.split(label)[1].split(":")[1].split()[0])

    # What it prints is self-consistent: the ratio is the quotient of the two rates
    # printed, and each rate is the inverse of its time per step (to print precision).
    slosh, bare = number("slosh analog (callback)"), number("bare mj_step (no callback)")
    compiled = number("slosh analog (compiled)")
    assert slosh > 0 and bare > 0 and compiled > 0
    assert number("ratio slosh / bare") == pytest.approx(slosh / bare, abs=1e-3)
    assert number("ratio compiled / bare") == pytest.approx(compiled / bare, abs=1e-3)
    assert "ratio batch 2 threads / 1" in out and out.count("reference ODE at rtol") == 2
    for label, rate in (
        ("slosh analog (callback)", slosh),
        ("bare mj_step (no callback)", bare),
        ("slosh analog (compiled)", compiled),
    ):
        us = float(out.split(label)[1].split("(")[1].split()[0])
        assert us == pytest.approx(1e6 / rate, abs=0.01)
    # The user's path, side by side: each ratio is the quotient of the rates printed beside it.
    row = {line.split(":")[0].strip(): line.split(":", 1)[1].split() for line in out.splitlines() if line[:2] == "  "}
    user = {k: float(v[0]) for k, v in row.items()}
    assert user["bare mj_step"] > 0 and all(x > 0 for x in user.values())
    for label in ("mj_step with the plugin", "sim.run(), default sampling", "planned move, sim.run()"):
        assert row[label][1] == "steps/s" and row[label][3:5] == ["x", "bare"]
        assert float(row[label][2]) == pytest.approx(user[label] / user["bare mj_step"], abs=2e-3)
    two = row["4 planned moves, 2 threads"]
    assert two[3:6] == ["x", "1", "thread"]
    assert float(two[2]) == pytest.approx(
        user["4 planned moves, 2 threads"] / user["4 planned moves, 1 thread"], abs=0.02
    )
    for label, target in (
        ("sim.run(), default sampling", 0.75),
        ("planned move, sim.run()", 0.6),
        ("4 planned moves, 2 threads", 1.6),
    ):
        met = float(row[label][2]) >= target
        assert f"target >= {target}: {'met' if met else 'NOT met'}" in " ".join(row[label])
    assert out.strip().splitlines()[-1] == f"targets: {'all met' if status == 0 else 'NOT all met'}"


class _TwoTones(Excitation):
    """A user's own excitation (the base-class contract): two harmonics."""

    def __init__(self, y1, w1, y2, w2):
        self.parts = ((y1, w1), (y2, w2))
        self.max_frequency = max(w1, w2)

    def displacement(self, t):
        return sum(y * np.cos(w * np.asarray(t, dtype=float)) for y, w in self.parts)

    def velocity(self, t):
        return sum(-y * w * np.sin(w * np.asarray(t, dtype=float)) for y, w in self.parts)

    def acceleration(self, t):
        return sum(-y * w * w * np.cos(w * np.asarray(t, dtype=float)) for y, w in self.parts)

    def to_dict(self):
        return {"type": "TwoTones"}


@pytest.mark.parametrize("kind", ["acceleration only", "own subclass"])
def test_any_excitation_object_drives_the_tank(kind):
    from sloshsim import Prescribed

    w, a = MODEL.omega, MODEL.radius
    if kind == "acceleration only":
        # No y_T, ẏ_T given: the drive follows ÿ_T alone (no Baumgarte on the tank).
        ex = Prescribed(lambda t: 0.004 * a * (0.9 * w) ** 2 * math.sin(0.9 * w * t), max_frequency=0.9 * w)
    else:
        ex = _TwoTones(0.003 * a, 0.85 * w, 0.002 * a, 1.3 * w)
    ref = _reference(MODEL, ex, 3.0, "perturbed")
    mj = analog.simulate(MODEL, ex, 3.0, t_eval=ref.t, initial="perturbed")
    _compare(mj, ref, rel_zeta=1e-12)  # measured 2.2e-9 and 1.6e-9, ζ 1.2e-13 and 2.9e-13


def test_the_plugin_configuration_records_mirror_the_c_structs():
    """Each record of _config.py is a struct of sloshsim_passive.c with the same fields in the same order."""
    import re

    from sloshsim.analog import _config, _native

    source = _native.SOURCE.read_text()
    structs = {
        name: re.findall(r"^\s*(?:int|double|MotionKind)\s+(\w+);", body, re.M)
        for body, name in re.findall(r"typedef struct \{(.*?)\} (\w+);", source, re.S)
    }
    counts = dict(re.findall(r"#define (\w+)_FIELDS (\d+)", source))
    for record, prefix in (
        (_config.MassConfig, "MASS"),
        (_config.DriveConfig, "DRIVE"),
        (_config.MotionConfig, "MOTION"),
    ):
        assert structs[record.__name__] == list(_config.plugin_fields(record))
        assert int(counts[prefix]) == len(_config.plugin_fields(record))
    assert _config.MotionConfig.SIZE == int(counts["MOTION"])
    enum = re.search(r"typedef enum \{(.*?)\} MotionKind;", source, re.S)
    assert enum is not None
    assert dict(re.findall(r"MOTION_(\w+) = (\d+)", enum.group(1))) == {
        k.name: str(k.value) for k in _config.MotionKind
    }
    # What a Simulation hands the plugin is those records, by name.
    sim = analog.build(MODEL, Harmonic.from_ratio(MODEL, 0.9, FORCING), callback="python")
    (mass,) = sim._config.masses
    x = sim.model.joint("slosh_x")
    assert (mass.qposadr, mass.dofadr) == (x.qposadr[0], x.dofadr[0])
    assert mass.curvature == MODEL.curvature and mass.exponent == MODEL.order - 1
    (drive,) = sim._config.drives
    assert drive.dofadr == sim.model.joint("tank_slide").dofadr[0] and drive.row == 1
    assert sim._config.attributes()["motions"].split()[0] == str(float(_config.MotionKind.HARMONIC))
