"""The total liquid system (§2.1.4): parameters, identities, the reference engine, potential flow.

Independent checks: the rigid-lid inertia against a finite-difference solution
of its Laplace problem (tests/_laplace.py), the reference engine's
small-amplitude force and moment against the potential flow of the cylinder
computed from the velocity potential (sloshsim.potential, which does not use
the mechanical model's masses, heights or inertias), the static tilt against
hydrostatics, one mode without pitch against today's equations (sloshsim.dynamics).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _harmonics import forced_component
from _laplace import lid_inertia_extrapolated

import sloshsim
from sloshsim import (
    BauerModel,
    CylindricalTank,
    Harmonic,
    LiquidModel,
    PitchWarning,
    Prescribed,
    Still,
    TankMotion,
    dynamics,
    potential,
    reference,
    total,
)

TANK = CylindricalTank(radius=0.15, fill_height=0.3)


# -- parameters ------------------------------------------------------------------------------------


@pytest.mark.parametrize("depth_ratio", [0.25, 0.5, 1.0, 2.0, 4.0])
def test_lid_inertia_matches_a_finite_difference_solution_of_its_laplace_problem(depth_ratio):
    tank = CylindricalTank(radius=1.0, fill_height=depth_ratio, density=1.0)
    fd, fd_error = lid_inertia_extrapolated(1.0, depth_ratio, nr=40)
    rel = abs(tank.lid_inertia - fd) / fd
    # Measured 2e-9 … 6e-8; the FD's own Richardson estimate is ~2e-7 of the value.
    assert rel <= 3e-7, f"h/a = {depth_ratio}: series {tank.lid_inertia!r} vs FD {fd!r} ({rel:.2g})"
    assert abs(tank.lid_inertia - fd) <= fd_error


@pytest.mark.parametrize("depth_ratio", [0.1, 0.25, 1.0, 2.0, 4.0, 10.0])
def test_pitch_inertias_are_physical_and_split_the_frozen_inertia(depth_ratio):
    tank = CylindricalTank(radius=0.2, fill_height=0.2 * depth_ratio)
    # Kelvin: potential flow carries less than the frozen liquid; what it leaves is the sphere's.
    assert 0.0 < tank.lid_inertia < tank.frozen_inertia
    assert tank.sphere_inertia > 0.0
    for n_modes in (1, 3, 10):
        liquid = LiquidModel.from_tank(tank, n_modes=n_modes)
        assert liquid.rigid_inertia > 0.0
        # Locked by a large c_s, the sphere restores the frozen liquid's inertia about the c.g.
        assert liquid.locked_inertia == pytest.approx(tank.frozen_inertia, rel=1e-13)
        assert liquid.carried_inertia() == pytest.approx(tank.lid_inertia, rel=1e-13)


def test_masses_add_up_and_the_centre_of_mass_sits_at_the_cg():
    for n_modes in (1, 2, 5):
        liquid = LiquidModel.from_tank(TANK, n_modes=n_modes)
        assert liquid.n_modes == n_modes
        assert liquid.mass == pytest.approx(TANK.liquid_mass, rel=1e-14)
        assert abs(liquid.first_moment) <= 1e-14 * TANK.liquid_mass * TANK.fill_height
        assert [m.height for m in liquid.modes] == pytest.approx(TANK.slosh_height(np.arange(1, n_modes + 1)))


def test_static_tilt_shifts_the_cg_as_hydrostatics_says():
    # Σ_n m_n g/ω_n² = m a²/(4h): a tilt φ shifts the liquid's c.g. by a²φ/(4h) in the tank.
    n = np.arange(1, 2001)
    lhs = float(np.sum(TANK.slosh_mass(n) * TANK.gravity / TANK.omega(n) ** 2))
    m, a, h = TANK.liquid_mass, TANK.radius, TANK.fill_height
    # Terms are 2 m a² / (h ε_n² (ε_n² − 1)) < 2 m a² / (h π⁴ n⁴) (ε_n > π n): the tail after
    # 2000 terms is below 2 m a² / (3 h π⁴ 2000³).
    tail = 2 * m * a * a / (3 * h * math.pi**4 * 2000.0**3)
    assert abs(lhs - m * a * a / (4 * h)) <= max(tail, 1e-15 * lhs)
    # The potential flow's quasi-static pitch moment is that hydrostatic moment: m g a²/(4h) per rad.
    slow = potential.cylinder_response(TANK, 1e-3 * TANK.omega(1), motion="pitch")
    assert slow.moment[0].real == pytest.approx(m * TANK.gravity * a * a / (4 * h), rel=1e-5)


def test_per_mode_parameters_and_defaults():
    liquid = LiquidModel.from_tank(TANK, n_modes=3, alpha=[0.5, None, 0.6], gamma=0.02, C=[2.0, None, None])
    assert [m.alpha for m in liquid.modes] == [0.5, 2 / 3, 0.6]
    assert [m.gamma for m in liquid.modes] == [0.02] * 3
    assert liquid.modes[0].C == 2.0
    # Default C_n: gravity on the paraboloid alone gives ω_n² (g C_n / a = ω_n²).
    for n in (2, 3):
        mode = liquid.modes[n - 1]
        assert mode.gravity * mode.C / mode.radius == pytest.approx(TANK.omega(n) ** 2, rel=1e-13)
        assert mode.correction_stiffness == pytest.approx(0.0, abs=1e-12 * mode.mass * mode.omega**2)
    assert liquid.modes[0].correction_stiffness != 0.0
    assert liquid.frequencies == pytest.approx(TANK.omega(np.arange(1, 4)))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(n_modes=0), "n_modes must be an integer >= 1"),
        (dict(sphere_damping=-1.0), "sphere_damping must be a finite number >= 0"),
        (dict(alpha=[0.5, 0.6]), "alpha must be a number or a sequence of 3 values"),
        (dict(gamma=-0.1), "gamma must be a finite number >= 0"),
    ],
)
def test_bad_liquid_parameters_name_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LiquidModel.from_tank(TANK, **({"n_modes": 3} | kwargs))


def test_bad_liquid_fields_name_the_field():
    good = LiquidModel.from_tank(TANK, n_modes=2)
    for name in ("rigid_mass", "sphere_inertia", "polar_inertia", "sphere_damping"):
        with pytest.raises(ValueError, match=f"{name} must be a finite number >= 0"):
            good.replace(**{name: -1.0})
    with pytest.raises(ValueError, match="rigid_inertia must be a finite real number"):
        good.replace(rigid_inertia=float("inf"))
    with pytest.raises(ValueError, match="modes must hold at least one BauerModel"):
        good.replace(modes=())
    with pytest.raises(ValueError, match="modes must share one tank radius"):
        good.replace(modes=(good.modes[0], good.modes[1].replace(radius=0.2)))
    with pytest.raises(ValueError, match=r"^tank must be a Tank such as CylindricalTank or AxisymmetricTank"):
        LiquidModel.from_tank("a glass")


def test_pitch_motion_must_be_twice_differentiable_and_small():
    with pytest.raises(ValueError, match=r"pitch must give the angle.*needs displacement \(disp\) and velocity"):
        TankMotion(pitch=Prescribed(lambda t: 0.0))
    with pytest.raises(ValueError, match=r"^pivot must be a finite number in \[-10000, 10000\] \(got nan\)$"):
        TankMotion(pivot=float("nan"))
    with pytest.warns(PitchWarning, match="exceeds 0.1745 rad"):
        TankMotion(pitch=Harmonic(0.3, 2.0))
    with pytest.raises(ValueError, match="motion must be a TankMotion, an Excitation"):
        total.simulate(LiquidModel.from_tank(TANK, n_modes=1), "sway", 1.0)


# -- the reference engine -----------------------------------------------------------------------


def test_one_mode_without_pitch_is_todays_equations():
    bauer = BauerModel.from_tank(TANK, C=1.8, gamma=0.01, alpha=0.6)
    liquid = LiquidModel.from_bauer(bauer)
    ex = Harmonic.from_ratio(bauer, 0.95, 0.005)
    rhs_total = total.make_rhs(liquid, ex)
    rhs_bauer = dynamics.make_rhs(bauer, ex)
    rng = np.random.default_rng(7)
    for _ in range(20):
        s = rng.normal(scale=0.2, size=4)
        t = rng.uniform(0, 10)
        np.testing.assert_allclose(rhs_total(t, s), rhs_bauer(t, s), rtol=1e-13, atol=1e-13)
    a = reference.simulate(bauer, ex, 5.0, rtol=1e-12, atol=1e-14)
    b = total.simulate(liquid, ex, 5.0, t_eval=a.t, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(b.state, a.state, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.force, a.force, rtol=0, atol=1e-9 * np.max(np.abs(a.force[:, 0])))
    np.testing.assert_allclose(b.moment, a.moment, rtol=0, atol=1e-9 * np.max(np.abs(a.moment[:, 0])))


def test_rest_in_a_still_tank_stays_at_rest_with_the_weight_on_the_tank():
    liquid = LiquidModel.from_tank(TANK, n_modes=3, gamma=0.01)
    run = total.simulate(liquid, None, 2.0, initial="rest")
    assert np.all(run.modes == 0.0)
    np.testing.assert_allclose(
        run.force, np.tile([0, 0, -TANK.liquid_mass * TANK.gravity], (len(run), 1)), rtol=1e-14, atol=1e-12
    )
    np.testing.assert_allclose(run.moment, 0.0, atol=1e-12)


def test_energy_of_free_sloshing_is_conserved_and_damping_only_removes_it():
    liquid = LiquidModel.from_tank(TANK, n_modes=3)
    start = [[0.2, 0.05, 0.0, 1.0], [0.05, 0.0, 0.0, 0.0], [0.0, 0.02, 0.0, 0.0]]
    run = total.simulate(liquid, None, 10.0, initial=start, rtol=1e-12, atol=1e-14)
    assert np.ptp(run.energy) / run.energy[0] <= 1e-9
    damped = total.simulate(liquid.with_modes(gamma=0.02), None, 10.0, initial=start)
    assert np.all(np.diff(damped.energy) <= 1e-12 * damped.energy[0])
    assert damped.energy[-1] < 0.5 * damped.energy[0]


@pytest.mark.parametrize("motion, nus", [("lateral", (0.4, 1.3, 1.9, 2.35)), ("pitch", (0.4, 1.3, 1.9, 2.35))])
def test_small_amplitude_force_and_moment_are_the_potential_flows(motion, nus):
    """Across the first three resonances, both outputs, both motions (docs/total_system.md §5)."""
    N = 3
    liquid = LiquidModel.from_tank(TANK, n_modes=N)
    w = liquid.frequencies
    amp = 1e-5 * TANK.radius if motion == "lateral" else 1e-5
    m_n = TANK.slosh_mass(np.arange(1, 401))
    l_n = TANK.slosh_height(np.arange(1, 401))
    w_n = TANK.omega(np.arange(1, 401))
    g = TANK.gravity
    for nu in nus:
        Om = nu * w[0]
        ex = Harmonic(amp, Om)
        mo = TankMotion(lateral=ex) if motion == "lateral" else TankMotion(pitch=ex)
        duration = 40 * 2 * math.pi / w[0]
        t = np.linspace(0.0, duration, 4001)
        run = total.simulate(liquid, mo, duration, t_eval=t, initial="rest", rtol=1e-11, atol=1e-15)
        F = forced_component(t, run.force[:, 0], Om, w) / amp
        M = forced_component(t, run.moment[:, 0], Om, w) / amp
        same = potential.cylinder_response(TANK, Om, motion=motion, n_modes=N)
        conv = potential.cylinder_response(TANK, Om, motion=motion)
        # Against the series with the same modes (the rest locked to the tank).  Measured:
        # up to 2e-8 (force) and 3e-7 (moment) here; the issue asks 1e-4.
        assert abs(F - same.force[0]) <= 2e-6 * abs(same.force[0]), (nu, F, same.force[0])
        assert abs(M - same.moment[0]) <= 2e-6 * abs(same.moment[0]), (nu, M, same.moment[0])
        # Against the converged series: off by exactly what the modes left out would add,
        # a free mode n minus a locked one being −m_n û (Ω², ℓ_nΩ² + g) / (ω_n² − Ω²) with
        # û = −Ω² Y (lateral) or −(ℓ_n Ω² + g) Φ (pitch).
        rest = slice(N, None)
        u = -(Om**2) * np.ones(400 - N) if motion == "lateral" else -(l_n[rest] * Om**2 + g)
        dF = np.sum(-m_n[rest] * u * Om**2 / (w_n[rest] ** 2 - Om**2))
        dM = np.sum(-m_n[rest] * u * (l_n[rest] * Om**2 + g) / (w_n[rest] ** 2 - Om**2))
        assert abs(conv.force[0] - same.force[0] - dF) <= 1e-7 * abs(conv.force[0])
        assert abs(conv.moment[0] - same.moment[0] - dM) <= 1e-7 * abs(conv.moment[0])
        assert abs(F - conv.force[0]) <= abs(dF) + 2e-6 * abs(conv.force[0])
        assert abs(M - conv.moment[0]) <= abs(dM) + 2e-6 * abs(conv.moment[0])


def test_a_pivot_away_from_the_cg_moves_the_moment_as_statics_says():
    # Same pitch history about the tank bottom: the potential flow about that pivot, too.
    N = 2
    liquid = LiquidModel.from_tank(TANK, n_modes=N)
    zp = -TANK.fill_height / 2
    Om = 0.7 * liquid.omega
    amp = 1e-5
    mo = TankMotion(pitch=Harmonic(amp, Om), pivot=zp)
    duration = 40 * 2 * math.pi / liquid.omega
    t = np.linspace(0.0, duration, 4001)
    run = total.simulate(liquid, mo, duration, t_eval=t, initial="rest", rtol=1e-11, atol=1e-15)
    F = forced_component(t, run.force[:, 0], Om, liquid.frequencies) / amp
    M = forced_component(t, run.moment[:, 0], Om, liquid.frequencies) / amp
    pf = potential.cylinder_response(TANK, Om, motion="pitch", pivot=zp, n_modes=N)
    assert abs(F - pf.force[0]) <= 2e-6 * abs(pf.force[0])
    assert abs(M - pf.moment[0]) <= 2e-6 * abs(pf.moment[0])


def test_the_sphere_follows_the_tank_only_through_its_damper():
    liquid = LiquidModel.from_tank(TANK, n_modes=1, sphere_damping=0.0)
    mo = TankMotion(pitch=Harmonic(0.01, 3.0))
    run = total.simulate(liquid, mo, 3.0, initial="rest")
    # Undamped, the sphere stays at rest in inertial space: ψ̇ = −(φ̇ − φ̇(0)).
    np.testing.assert_allclose(run.sphere_rate, -(mo.angular_velocity(run.t) - mo.angular_velocity(0.0)), atol=1e-10)
    tau = 0.05
    locked = liquid.replace(sphere_damping=liquid.sphere_inertia / tau)
    run = total.simulate(locked, mo, 3.0, initial="rest", rtol=1e-12, atol=1e-14)
    # ψ̈ + ψ̇/τ = −φ̈ with φ = A cos Ωt: after the e^{−t/τ} transient (e^{−20} by t = 1 s),
    # ψ̇ = Re(X e^{iΩt}), X = Ω² A τ / (1 + iΩτ).
    A, Om = 0.01, 3.0
    X = Om**2 * A * tau / (1 + 1j * Om * tau)
    late = run.t > 1.0
    np.testing.assert_allclose(
        run.sphere_rate[late], (X * np.exp(1j * Om * run.t[late])).real, rtol=0, atol=1e-8 * abs(X)
    )
    # Its damper's moment on the tank is c_s ψ̇, in the pitch column.
    bare = total.simulate(
        locked.replace(sphere_inertia=0.0), mo, 3.0, t_eval=run.t, initial="rest", rtol=1e-12, atol=1e-14
    )
    np.testing.assert_allclose(
        run.moment[:, 0] - bare.moment[:, 0], locked.sphere_damping * run.sphere_rate, rtol=1e-9, atol=1e-12
    )


def test_a_bauer_model_in_a_pitching_tank_runs_the_one_mode_system():
    bauer = BauerModel.from_tank(TANK)
    mo = TankMotion(pitch=Harmonic(0.01, 0.9 * bauer.omega))
    a = reference.simulate(bauer, mo, 3.0)
    b = total.simulate(LiquidModel.from_bauer(bauer), mo, 3.0)
    np.testing.assert_array_equal(a.state, b.state)
    assert a.model.kind == "liquid" and np.max(np.abs(a.moment[:, 0])) > 0


def test_divergence_names_the_wall_and_keeps_the_run():
    liquid = LiquidModel.from_tank(TANK, n_modes=2)
    with pytest.raises(sloshsim.SloshDivergence, match="tank wall") as err:
        total.simulate(liquid, None, 5.0, initial=[0.0, 0.0, 3.0 * liquid.omega, 0.0])
    part = err.value.trajectory
    assert len(part) >= 2 and np.all(part.r < 1.0) and err.value.time >= part.t[-1]


def test_trajectories_of_the_total_system_round_trip_through_files(tmp_path):
    liquid = LiquidModel.from_tank(TANK, n_modes=3, sphere_damping=0.1)
    mo = TankMotion(lateral=Harmonic(0.002, 5.0), pitch=Harmonic(0.02, 4.0), pivot=0.05)
    run = total.simulate(liquid, mo, 2.0)
    for suffix in (".npz", ".csv"):
        back = sloshsim.Trajectory.load(run.save(tmp_path / f"run{suffix}"))
        for name in ("modes", "mode_vertical", "moment", "pitch", "sphere_rate", "force", "energy"):
            np.testing.assert_allclose(getattr(back, name), getattr(run, name), rtol=1e-15, atol=0)
        assert back.model == liquid
        assert back.excitation == mo
    still = total.simulate(liquid, Still(), 0.5)
    assert still.n_modes == 3


def test_the_docs_table_of_pitch_parameters_is_the_codes():
    # docs/total_system.md §4 prints these to the digits shown; they must stay the code's.
    table = {
        0.25: (0.925, 0.075, 0.157, 2.53, 0.161),
        1: (0.350, 0.651, 0.551, 0.222, 0.0529),
        2: (0.164, 0.836, 0.765, 0.0013, 0.0916),
        4: (0.538, 0.462, 0.882, -0.0315, 0.732),
    }
    for ratio, row in table.items():
        tank = CylindricalTank(radius=0.1, fill_height=0.1 * ratio)
        liquid = LiquidModel.from_tank(tank, n_modes=3)
        got = (
            tank.lid_inertia / tank.frozen_inertia,
            tank.sphere_inertia / tank.frozen_inertia,
            liquid.rigid_mass / liquid.mass,
            liquid.rigid_height / tank.fill_height,
            liquid.rigid_inertia / (liquid.mass * tank.radius**2),
        )
        for g, want in zip(got, row):
            digits = len(f"{want:.3g}".lstrip("-0.").replace(".", ""))
            assert g == pytest.approx(want, rel=0.6 * 10.0 ** (1 - digits)), (ratio, got, row)
