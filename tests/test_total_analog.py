"""The total liquid system in MuJoCo: against the reference engine, the potential flow, conservation laws.

The MuJoCo trajectories' force and moment come from MuJoCo's own force and
torque sensors at the pivot (the whole liquid subtree), not from the
reference's formulas.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from _harmonics import forced_component

from sloshsim import CylindricalTank, Harmonic, LiquidModel, TankMotion, analog, potential, total

# Every test runs on the Python callback and on the compiled plugin (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("callback_mode")

TANK = CylindricalTank(radius=0.15, fill_height=0.3)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


@pytest.mark.slow
def test_three_modes_lateral_and_pitch_near_resonance_match_the_reference():
    liquid = LiquidModel.from_tank(TANK, n_modes=3, gamma=0.01, C=[1.8, None, None], sphere_damping=0.05)
    nu = 0.92
    Om = nu * liquid.omega
    mo = TankMotion(lateral=Harmonic(0.005 * TANK.radius, Om), pitch=Harmonic(0.02, Om), pivot=0.03)
    duration = 20 * 2 * math.pi / Om
    ref = total.simulate(liquid, mo, duration, rtol=1e-12, atol=1e-14)
    sim = analog.build(liquid, mo, tank=TANK)
    mj = sim.run(duration, t_eval=ref.t)
    assert mj.engine == "mujoco" and mj.n_modes == 3
    # Nonlinear: the first mode reaches an eighth of the radius (C² η² ≈ 5 %).
    assert np.max(np.abs(ref.eta)) > 0.1
    # Measured: modes 2.7e-10, lateral force 4.7e-10, pitch moment 3.7e-10, sphere 9e-11
    # (the issue asks 1e-6 in force and moment).
    assert _rel(mj.modes[:, :, :2], ref.modes[:, :, :2]) <= 3e-9
    assert _rel(mj.force[:, 0], ref.force[:, 0]) <= 5e-9
    assert _rel(mj.moment[:, 0], ref.moment[:, 0]) <= 4e-9
    assert _rel(mj.sphere_rate, ref.sphere_rate) <= 1e-9
    # Every component, over the largest lateral force / pitch moment (the weight is in F_up).
    assert np.max(np.abs(mj.force - ref.force)) <= 1.5e-7 * np.max(np.abs(ref.force[:, 0]))
    assert np.max(np.abs(mj.moment - ref.moment)) <= 4e-9 * np.max(np.abs(ref.moment[:, 0]))
    # The drives followed y(t) and φ(t) exactly, and every paraboloid held.
    assert np.max(np.abs(mj.pitch - mo.angle(mj.t))) == 0.0
    d = sim.data
    assert d.qpos[sim.model.joint("tank_pitch").qposadr[0]] == pytest.approx(mo.angle(duration), abs=1e-12)
    assert d.qpos[sim.model.joint("tank_slide").qposadr[0]] == pytest.approx(mo.displacement(duration), abs=1e-12)
    assert np.max(np.abs(sim.record.residuals)) <= 1e-10 * TANK.radius


@pytest.mark.slow
def test_three_modes_with_their_own_drags_match_the_reference():
    # The case above with δ_n = 0.5, 0.3, 0.2: each mode's drag on its own velocity
    # relative to its paraboloid, to the same tolerances.
    liquid = LiquidModel.from_tank(
        TANK, n_modes=3, gamma=0.01, C=[1.8, None, None], drag=[0.5, 0.3, 0.2], sphere_damping=0.05
    )
    assert [m.drag for m in liquid.modes] == [0.5, 0.3, 0.2]
    Om = 0.92 * liquid.omega
    mo = TankMotion(lateral=Harmonic(0.005 * TANK.radius, Om), pitch=Harmonic(0.02, Om), pivot=0.03)
    duration = 20 * 2 * math.pi / Om
    ref = total.simulate(liquid, mo, duration, rtol=1e-12, atol=1e-14)
    free = total.simulate(liquid.with_modes(drag=0.0), mo, duration, rtol=1e-12, atol=1e-14)
    # The drag matters: the first mode reaches 0.096 a, 0.126 a without it.
    assert np.max(np.abs(ref.modes[:, 0, :2])) < 0.85 * np.max(np.abs(free.modes[:, 0, :2]))
    sim = analog.build(liquid, mo, tank=TANK)
    mj = sim.run(duration, t_eval=ref.t)
    # Measured: modes 3.4e-10, lateral force 4.9e-10, pitch moment 3.7e-10, sphere 9e-11.
    assert _rel(mj.modes[:, :, :2], ref.modes[:, :, :2]) <= 3e-9
    assert _rel(mj.force[:, 0], ref.force[:, 0]) <= 5e-9
    assert _rel(mj.moment[:, 0], ref.moment[:, 0]) <= 4e-9
    assert _rel(mj.sphere_rate, ref.sphere_rate) <= 1e-9
    assert np.max(np.abs(mj.force - ref.force)) <= 1.5e-7 * np.max(np.abs(ref.force[:, 0]))  # 1.8e-8
    assert np.max(np.abs(mj.moment - ref.moment)) <= 4e-9 * np.max(np.abs(ref.moment[:, 0]))
    assert np.max(np.abs(sim.record.residuals)) <= 1e-10 * TANK.radius


_VEHICLE = """<mujoco><option gravity="0 0 0"/><worldbody>
<body name="hull" pos="0.3 -0.2 0.5" euler="0.2 0.1 0"><freejoint name="float"/>
<inertial pos="0.05 0 0" mass="40" diaginertia="2 3 4"/></body></worldbody></mujoco>"""


def _floating(gamma, sphere_damping, duration=6.0):
    """A three-mode tank on a free-floating hull, no gravity, no external force: P, L, E over time."""
    liquid = LiquidModel.from_tank(TANK, n_modes=3, gamma=gamma, C=[1.0, 2.0, 3.0], sphere_damping=sphere_damping)
    sim = analog.build_many([analog.Mount(liquid, "t_", target="hull", pos=(0.1, 0.2, -0.1))], vehicle=_VEHICLE)
    m, d = sim.model, sim.data
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    start = np.array([[0.2, 0.0, 0.0, 0.3 * liquid.omega], [0.03, 0.01, 0.0, 0.0], [0.0, 0.01, 0.2, 0.0]])
    sim.reset({"t_": start})
    d.qvel[:6] = [0.1, -0.05, 0.02, 0.3, -0.2, 0.4]  # the hull drifts and tumbles
    # With no gravity the paraboloids only guide the masses; the springs (k_c > 0 for these C) hold them.
    assert all(mode.correction_stiffness > 0 for mode in liquid.modes)
    t = np.linspace(0.0, duration, 301)
    P, L, E = [], [], []

    def measure():
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        P.append(d.subtree_linvel[0] * m.body_subtreemass[0])
        L.append(d.subtree_angmom[0].copy())
        e = d.energy[1]
        for ix, mode in zip(sim.index[0].modes, liquid.modes):
            r2 = d.qpos[ix.qposadr] ** 2 + d.qpos[ix.qposadr + 1] ** 2
            e += 0.5 * mode.correction_stiffness * r2 + mode.spring_constant * r2**mode.order / (2 * mode.order)
        E.append(e)

    measure()
    with sim.installed():
        for t0, t1 in zip(t[:-1], t[1:]):
            n = math.ceil((t1 - t0) / sim.timestep)
            m.opt.timestep = (t1 - t0) / n
            mujoco.mj_step(m, d, n)
            measure()
    return np.array(P), np.array(L), np.array(E)


@pytest.mark.slow
def test_a_free_tank_on_a_floating_body_conserves_momentum_and_energy():
    P, L, E = _floating(0.0, 0.0)
    # Measured 3.8e-13 (P), 1.0e-12 (L), 2.3e-12 (E); the issue asks 1e-9.
    assert np.max(np.linalg.norm(P - P[0], axis=1)) <= 4e-12 * np.linalg.norm(P[0])
    assert np.max(np.linalg.norm(L - L[0], axis=1)) <= 1e-11 * np.linalg.norm(L[0])
    assert np.max(np.abs(E - E[0])) <= 2e-11 * E[0]


@pytest.mark.slow
def test_damping_on_a_floating_body_never_adds_energy():
    P, L, E = _floating(0.02, 0.5)
    assert np.max(np.linalg.norm(P - P[0], axis=1)) <= 4e-12 * np.linalg.norm(P[0])
    assert np.max(np.linalg.norm(L - L[0], axis=1)) <= 1e-11 * np.linalg.norm(L[0])
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    assert E[-1] < 0.7 * E[0]


def test_the_sphere_locked_to_the_tank_restores_the_frozen_liquids_inertia():
    # MuJoCo's own mass matrix of a pitching tank (pivot at the c.g., at rest): with every
    # joint locked the hinge carries the container and the frozen liquid, m(a²/4 + h²/12);
    # with the sphere's ball joint free (c_s = 0) it carries the rigid-lid inertia.
    liquid = LiquidModel.from_tank(TANK, n_modes=3)
    sim = analog.build(liquid, TankMotion(pitch=Harmonic(0.01, 5.0)), tank=TANK, tank_mass=1.0)
    m, d = sim.model, sim.data
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    h = m.joint("tank_pitch").dofadr[0]
    container = m.body("tank").inertia[0]  # about the c.g. axis, where the pivot is
    token = 5e-9 * liquid.mass * TANK.radius**2
    assert M[h, h] - container == pytest.approx(TANK.frozen_inertia, abs=token)
    ball = list(range(m.joint("sphere").dofadr[0], m.joint("sphere").dofadr[0] + 3))
    schur = M[h, h] - M[h, ball] @ np.linalg.solve(M[np.ix_(ball, ball)], M[ball, h])
    assert schur - container == pytest.approx(TANK.lid_inertia, abs=token)
    # Freeing the slosh masses too leaves I0 + m0 H0² (their H_n² share goes with them).
    free = ball + [sim.index[0].modes[k].dofadr + j for k in range(3) for j in range(3)]
    schur = M[h, h] - M[h, free] @ np.linalg.solve(M[np.ix_(free, free)], M[free, h])
    assert schur - container == pytest.approx(
        liquid.rigid_inertia + liquid.rigid_mass * liquid.rigid_height**2, abs=token
    )


@pytest.mark.slow
def test_small_amplitude_pitch_in_mujoco_is_the_potential_flow():
    N = 2
    liquid = LiquidModel.from_tank(TANK, n_modes=N)
    Om = 1.3 * liquid.omega
    amp = 1e-5
    mo = TankMotion(pitch=Harmonic(amp, Om))
    duration = 30 * 2 * math.pi / liquid.omega
    t = np.linspace(0.0, duration, 3001)
    mj = analog.simulate(liquid, mo, duration, t_eval=t, initial="rest", tank=TANK)
    F = forced_component(t, mj.force[:, 0], Om, liquid.frequencies) / amp
    M = forced_component(t, mj.moment[:, 0], Om, liquid.frequencies) / amp
    pf = potential.cylinder_response(TANK, Om, motion="pitch", n_modes=N)
    # Measured 5.2e-9 (force) and 1.0e-8 (moment).
    assert abs(F - pf.force[0]) <= 1e-7 * abs(pf.force[0]), (F, pf.force[0])
    assert abs(M - pf.moment[0]) <= 1e-7 * abs(pf.moment[0]), (M, pf.moment[0])


def test_a_bauer_model_and_its_one_mode_liquid_give_the_same_motion():
    # The single slosh mass is the total system's one-mode case: the same joints, the
    # same callback rows; the liquid's force adds m0's inertia to the slosh mass's.
    liquid = LiquidModel.from_tank(TANK, n_modes=1)
    bauer = liquid.first
    ex = Harmonic.from_ratio(bauer, 0.9, 0.005)
    a = analog.simulate(bauer, ex, 2.0, tank=TANK)
    b = analog.simulate(liquid, ex, 2.0, t_eval=a.t, tank=TANK)
    np.testing.assert_allclose(b.state, a.state, rtol=0, atol=1e-12)
    want = a.force[:, 0] - liquid.rigid_mass * ex.acceleration(a.t)
    np.testing.assert_allclose(b.force[:, 0], want, rtol=0, atol=1e-9 * np.max(np.abs(want)))


@pytest.mark.slow
def test_the_arm_example_carries_the_glass_and_reports_its_sloshing(tmp_path):
    import importlib.util
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scripts" / "arm_carry.py"
    spec = importlib.util.spec_from_file_location("arm_carry", path)
    arm = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(arm)
    assert arm.main(["--settle", "0.6", "--modes", "2", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "arm_carry.json").read_text())
    # The controller put the glass where the plan says (0.5 m), and the liquid sloshes on after it.
    assert summary["move"]["travelled_m"] == pytest.approx(0.5, abs=2e-3)
    assert summary["after_move"]["residual_wave_height_m"] > 0.005
    # While the glass accelerates the liquid pushes back, but less than if it were frozen.
    during = summary["during_move"]
    assert (
        0.5 * during["peak_rigid_payload_force_N"]
        < during["peak_liquid_force_N"]
        < during["peak_rigid_payload_force_N"]
    )
    for name in ("arm_carry.png", "glass.npz"):
        assert (tmp_path / name).stat().st_size > 0
    assert arm.main(["--distance", "2.0", "--out", str(tmp_path)]) == 2  # beyond the arm's reach


def _near_resonance(liquid, tank, motion, periods=20):
    """The reference (tight) and MuJoCo runs of ``motion`` for ``periods`` forcing periods."""
    Om = motion.lateral.frequency
    duration = periods * 2 * math.pi / Om
    ref = total.simulate(liquid, motion, duration, rtol=1e-12, atol=1e-14)
    mj = analog.build(liquid, motion, tank=tank).run(duration, t_eval=ref.t)
    return ref, mj


@pytest.mark.slow
@pytest.mark.parametrize("shape", ["shallow cylinder", "half-full sphere"])
def test_tanks_whose_liquid_has_a_large_polar_inertia_pitch_in_mujoco_as_in_the_reference(shape):
    # A shallow cylinder (h/a = 0.2) and a half-full sphere: the liquid's polar inertia is
    # more than twice I_s, which one MuJoCo body cannot carry (A + B >= C); the sphere's
    # axial inertia is capped, which neither pitch nor lateral motion can feel.
    from sloshsim import AxisymmetricTank

    tank = (
        CylindricalTank(radius=0.5, fill_height=0.1)
        if shape == "shallow cylinder"
        else AxisymmetricTank.sphere(0.5, 0.5)
    )
    liquid = LiquidModel.from_tank(tank, n_modes=2, gamma=0.01, sphere_damping=0.05)
    assert liquid.polar_inertia > 2 * liquid.sphere_inertia  # what MuJoCo refused before the cap
    Om = 0.95 * liquid.omega
    ref, mj = _near_resonance(
        liquid, tank, TankMotion(lateral=Harmonic(0.002, Om), pitch=Harmonic(0.01, Om), pivot=0.05)
    )
    assert np.max(np.abs(ref.eta)) > 0.1
    # Bounds 10x what was measured (both callbacks alike): modes, lateral force, pitch moment,
    # sphere rate over their largest values; every force / moment component over the largest
    # lateral force / pitch moment (the weight is in F_up).
    bound = {
        # measured 9.7e-11, 2.0e-10, 1.15e-10, 7.4e-11, 7.5e-9, 1.15e-10
        "shallow cylinder": (1e-9, 2e-9, 1.2e-9, 7.4e-10, 7.5e-8, 1.2e-9),
        # measured 5.1e-10, 6.0e-10, 7.0e-10, 1.1e-10, 9.8e-9, 7.0e-10
        "half-full sphere": (5.1e-9, 6.1e-9, 7.1e-9, 1.2e-9, 1e-7, 7.1e-9),
    }[shape]
    assert _rel(mj.modes[:, :, :2], ref.modes[:, :, :2]) <= bound[0]
    assert _rel(mj.force[:, 0], ref.force[:, 0]) <= bound[1]
    assert _rel(mj.moment[:, 0], ref.moment[:, 0]) <= bound[2]
    assert _rel(mj.sphere_rate, ref.sphere_rate) <= bound[3]
    assert np.max(np.abs(mj.force - ref.force)) <= bound[4] * np.max(np.abs(ref.force[:, 0]))
    assert np.max(np.abs(mj.moment - ref.moment)) <= bound[5] * np.max(np.abs(ref.moment[:, 0]))


@pytest.mark.slow
def test_a_negative_rigid_inertia_runs_in_mujoco_while_the_tank_only_translates():
    # A sphere with three modes: linear theory gives I0 below zero (physics, not error:
    # docs/axisymmetric.md).  No MuJoCo body can carry it, but a tank that only translates
    # never turns its rigid part, so I0 enters nothing there and the analog runs it exactly.
    from sloshsim import AxisymmetricTank, reference

    sphere = AxisymmetricTank.sphere(1.2, 0.5)
    liquid = LiquidModel.from_tank(sphere, n_modes=3, gamma=0.01, sphere_damping=0.05)
    assert liquid.rigid_inertia < 0
    Om = 0.95 * liquid.omega
    ref, mj = _near_resonance(liquid, sphere, TankMotion(lateral=Harmonic(0.005, Om), pivot=0.1))
    assert np.max(np.abs(ref.eta)) > 0.05
    # Measured (both callbacks): modes 7.5e-11, force 1.5e-10, moment 6.4e-11; every
    # force component 1.8e-8 of the largest lateral force (the weight is in F_up).
    assert _rel(mj.modes[:, :, :2], ref.modes[:, :, :2]) <= 7.5e-10
    assert _rel(mj.force[:, 0], ref.force[:, 0]) <= 1.5e-9
    assert _rel(mj.moment[:, 0], ref.moment[:, 0]) <= 6.4e-10
    assert np.max(np.abs(mj.force - ref.force)) <= 1.8e-7 * np.max(np.abs(ref.force[:, 0]))
    # A tank that pitches would turn it: the reference runs that, MuJoCo refuses by name.
    pitching = TankMotion(pitch=Harmonic(0.01, liquid.omega))
    run = reference.simulate(liquid, pitching, 2.0)
    assert np.all(np.isfinite(run.moment))
    with pytest.raises(ValueError, match=r"rigid_inertia must be >= 0 for a MuJoCo body that turns \(got -"):
        analog.build(liquid, pitching)
