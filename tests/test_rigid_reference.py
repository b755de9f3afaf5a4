"""The reference engine under any rigid motion (docs/rigid_motion.md).

* the general equations (``_rigid_eqs``) at a y + pitch drive are today's (``_total_eqs``) to
  round-off, and a whole run forced through the general path is today's run;
* the scalar drive of the engine is :meth:`RigidMotion.body_kinematics`;
* roll about the tank's own axis leaves every slosh mass at rest, with no moment about the axis
  when the sphere is undamped; roll about an offset axis is, to second order, the lateral motion
  of the tank's centre;
* vertical excitation: the linearised equation is a damped Mathieu equation, and the nonlinear
  run grows inside its first tongue and decays outside, the boundary where a Floquet computation
  of that Mathieu equation puts it;
* undamped, in a tank turning at a constant rate, the Jacobi integral is conserved;
* a RigidMotion given to a function that cannot take it says so in one line.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp  # a test dependency (the [test] extra), not the package's
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import sloshsim
from sloshsim import _derivation_rigid, _rigid_eqs, _total_eqs, _total_rigid, dynamics, reference, total
from sloshsim.excitation import Harmonic, Prescribed
from sloshsim.rigid import RigidMotion

TANK = sloshsim.CylindricalTank(radius=0.15, fill_height=0.3)


def _rel(x, y):
    return float(np.max(np.abs(np.asarray(x) - np.asarray(y))) / np.max(np.abs(np.asarray(y))))


# -- the equations --------------------------------------------------------------------------------
def test_general_equations_at_a_y_and_pitch_drive_are_todays():
    rng = np.random.default_rng(1)
    n = 2000
    par = (0.15, 1.8, -0.02, 0.05, 10.0, 2 / 3, 0.01, 2, 9.81)
    g = par[-1]
    eta, zeta = rng.uniform(-0.6, 0.6, (2, n))
    etad, zetad = rng.normal(0.0, 5.0, (2, n))
    ydd, phid, phidd = rng.normal(0.0, 3.0, n), rng.normal(0.0, 2.0, n), rng.normal(0.0, 20.0, n)
    phi = rng.uniform(-0.3, 0.3, n)
    c, s = np.cos(phi), np.sin(phi)
    # R = R_X(−φ): f = Rᵀ(ÿ e_Y + g e_Z), Ω = −φ̇ e_X.
    zero = np.zeros(n)
    drive = (zero, c * ydd - s * g, s * ydd + c * g, -phid, zero, zero, -phidd, zero, zero)
    state = (eta, zeta, etad, zetad)
    for old, new in zip(
        _total_eqs.slosh_rhs(*par, *state, ydd, c, s, phid, phidd), _rigid_eqs.slosh_rhs(*par, *state, *drive)
    ):
        assert _rel(new, old) <= 1e-13
    qdd = rng.normal(0.0, 50.0, (2, n))
    for old, new in zip(
        _total_eqs.reactions(*par, *state, ydd, c, s, phid, phidd, *qdd),
        _rigid_eqs.reactions(*par, *state, *drive, *qdd),
    ):
        if np.any(old):
            assert _rel(new, old) <= 1e-13
        else:
            assert not np.any(new)


def test_mass_matrix_is_the_translating_tanks():
    eq, par, sym = _derivation_rigid.equations()
    C, eta, zeta = par["C"], sym["eta"], sym["zeta"]
    assert eq["M"] == sp.Matrix([[1 + C**2 * eta**2, C**2 * eta * zeta], [C**2 * eta * zeta, 1 + C**2 * zeta**2]])


def test_linearised_vertical_excitation_is_a_damped_mathieu_equation():
    """f = (0, 0, g + z̈), Ω = 0: η̈ + 2γω η̇ + (ω² + (C/a) z̈) η = 0 to first order in q."""
    eq, par, sym = _derivation_rigid.equations()
    eps, zdd = sp.symbols("eps zdd")
    sub = {k: 0 for k in ("fx", "fy", "wx", "wy", "wz", "wdx", "wdy", "wdz")}
    drive = {sym[k]: v for k, v in sub.items()}
    drive[sym["fz"]] = par["g"] + zdd
    small = {sym[k]: eps * sym[k] for k in ("eta", "zeta", "etad", "zetad")}
    a, C, w, ga = par["a"], par["C"], par["w"], par["ga"]
    for G, q, qd in zip(eq["G"], ("eta", "zeta"), ("etad", "zetad")):
        lin = sp.series(G.subs(drive).subs(small).subs(par["p"], 2), eps, 0, 2).removeO().coeff(eps)
        want = -(w**2 + C / a * zdd) * sym[q] - 2 * ga * w * sym[qd]
        assert sp.simplify(lin - want) == 0


def test_the_engines_drive_is_the_body_kinematics():
    motion = RigidMotion(
        x=Harmonic(0.01, 3.0),
        y=Harmonic(0.02, 4.0),
        z=Harmonic(0.005, 7.0),
        pitch=Harmonic(0.1, 2.0),
        yaw=Harmonic(0.08, 2.5),
        roll=Harmonic(0.5, 1.5),
        pivot=0.1,
    )
    t = np.linspace(0.0, 3.0, 41)
    k = motion.body_kinematics(t, gravity=9.81)
    at = _total_rigid.drive(motion, 9.81)
    got = np.array([at(float(ti)) for ti in t])
    want = np.column_stack([k["specific_force"], k["omega"], k["omega_dot"]])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * np.max(np.abs(want)))


# -- whole runs -----------------------------------------------------------------------------------
def _liquid(**kw):
    return sloshsim.LiquidModel.from_tank(TANK, n_modes=3, **kw)


def test_a_y_and_pitch_run_through_the_general_path_is_todays():
    liquid = _liquid(gamma=0.01, sphere_damping=0.05)
    w = liquid.omega
    tm = sloshsim.TankMotion(lateral=Harmonic(0.002, 0.95 * w), pitch=Harmonic(0.02, 0.95 * w), pivot=0.05)
    rm = RigidMotion(y=tm.lateral, pitch=tm.pitch, pivot=0.05)
    T = 10 * liquid.natural_period
    opts = {"rtol": 1e-12, "atol": 1e-14}
    old = reference.simulate(liquid, tm, T, **opts)
    new = reference.simulate(liquid.replace(general_motion=True), rm, T, t_eval=old.t, **opts)
    assert new.model.general_motion and new.model.state_size == 4 * 3 + 7
    assert _rel(new.modes, old.modes) <= 1e-10
    assert _rel(new.force, old.force) <= 1e-10
    assert _rel(new.moment, old.moment) <= 1e-10
    assert _rel(new.sphere_rate, old.sphere_rate) <= 1e-10
    assert not np.any(new.sphere_rates[:, 1:])
    np.testing.assert_array_equal(new.pose, old.pose)
    # Without general_motion the RigidMotion keeps today's fast path.
    fast = reference.simulate(liquid, rm, T, t_eval=old.t, **opts)
    assert not fast.model.general_motion
    np.testing.assert_array_equal(fast.modes, old.modes)


def test_x_and_yaw_are_the_mirror_image_of_y_and_pitch():
    """The mirror X ↔ Y takes pitch φ (R_X(−φ)) to yaw χ = φ (R_Y(φ)): η ↔ ζ, the force's first two
    columns swap, and the moment (a pseudovector) swaps pitch and yaw and turns roll over."""
    liquid = _liquid(gamma=0.01, sphere_damping=0.05).replace(general_motion=True)
    w = liquid.omega
    lat, tilt = Harmonic(0.002, 0.9 * w), Harmonic(0.03, 0.9 * w)
    T = 6 * liquid.natural_period
    opts = {"rtol": 1e-12, "atol": 1e-14, "initial": "rest"}
    a = reference.simulate(liquid, RigidMotion(y=lat, pitch=tilt, pivot=0.08), T, **opts)
    b = reference.simulate(liquid, RigidMotion(x=lat, yaw=tilt, pivot=0.08), T, t_eval=a.t, **opts)
    assert _rel(b.modes[:, :, [1, 0, 3, 2]], a.modes) <= 1e-12
    assert _rel(b.force[:, [1, 0, 2]], a.force) <= 1e-12
    mirrored = np.column_stack([b.moment[:, 1], b.moment[:, 0], -b.moment[:, 2]])
    assert _rel(mirrored, a.moment) <= 1e-12
    assert _rel(b.sphere_rates[:, 1], a.sphere_rates[:, 0]) <= 1e-12


def test_roll_about_the_tank_axis_leaves_the_liquid_at_rest():
    liquid = _liquid(gamma=0.01)  # inviscid sphere: c_s = 0
    roll = RigidMotion(roll=Harmonic(0.8, 6.0))
    run = reference.simulate(liquid, roll, 3.0, initial="rest")
    assert run.model.general_motion
    assert not np.any(run.modes)
    assert not np.any(run.moment[:, 2])
    assert not np.any(run.force[:, :2])
    # The undamped sphere stays at rest in space: its rate relative to the tank is −ρ̇.
    np.testing.assert_allclose(run.sphere_rates[:, 2], -roll.roll.velocity(run.t), rtol=0, atol=1e-9)
    # A damped sphere is dragged along, and its damper turns the tank back (the test can fail).
    damped = reference.simulate(liquid.replace(sphere_damping=0.05), roll, 3.0, initial="rest")
    assert not np.any(damped.modes)
    np.testing.assert_allclose(damped.moment[:, 2], 0.05 * damped.sphere_rates[:, 2], rtol=1e-12, atol=0)
    assert np.max(np.abs(damped.moment[:, 2])) > 1e-3


def _offset_roll(d, theta0, Om):
    """Roll θ = θ0 cos Ωt about a vertical axis a distance d from the tank axis (at (−d, 0) at rest):
    the pivot runs on the circle (d (cos θ − 1), d sin θ)."""

    def th(t):
        return theta0 * math.cos(Om * t), -theta0 * Om * math.sin(Om * t), -theta0 * Om * Om * math.cos(Om * t)

    def x(t):
        a, ad, add = th(t)
        return d * (math.cos(a) - 1), -d * math.sin(a) * ad, -d * (math.cos(a) * ad * ad + math.sin(a) * add)

    def y(t):
        a, ad, add = th(t)
        return d * math.sin(a), d * math.cos(a) * ad, d * (-math.sin(a) * ad * ad + math.cos(a) * add)

    def pres(fn):
        return Prescribed(lambda t: fn(t)[2], max_frequency=Om, disp=lambda t: fn(t)[0], vel=lambda t: fn(t)[1])

    return RigidMotion(x=pres(x), y=pres(y), roll=Harmonic(theta0, Om))


@pytest.mark.slow
def test_roll_about_an_offset_axis_is_the_lateral_motion_of_the_centre_to_second_order():
    liquid = _liquid(gamma=0.02, sphere_damping=0.05)
    Om, d = 0.8 * liquid.omega, 0.2
    T = 8 * liquid.natural_period
    diffs = []
    for theta0 in (1e-2, 1e-3):
        run = reference.simulate(liquid, _offset_roll(d, theta0, Om), T, initial="rest")
        lat = reference.simulate(liquid, Harmonic(d * theta0, Om), T, initial="rest", t_eval=run.t)
        diffs.append(_rel(run.modes, lat.modes))
    # The difference is second order (Coriolis, centripetal and the pivot's −dθ̇² along X):
    # O(θ0) relative, and it falls tenfold with θ0.
    assert diffs[1] <= 2e-3 * 1.0
    assert 0.07 <= diffs[1] / diffs[0] <= 0.13


# -- parametric sloshing --------------------------------------------------------------------------
_Z0 = 0.004


def _mode():
    return sloshsim.BauerModel.from_tank(TANK, gamma=0.01)


def _floquet_rate(m, Om):
    """ln max|μ| / T of η̈ + 2γω η̇ + (ω² + (C/a) z̈) η = 0, z = Z0 cos Ωt (independent of the engine)."""
    w, k, ga = m.omega, m.C / m.radius, m.gamma
    T = 2 * math.pi / Om

    def f(t, s):
        stiff = w * w - k * _Z0 * Om * Om * math.cos(Om * t)
        return [s[1], -2 * w * ga * s[1] - stiff * s[0], s[3], -2 * w * ga * s[3] - stiff * s[2]]

    r = solve_ivp(f, (0.0, T), [1.0, 0.0, 0.0, 1.0], rtol=1e-12, atol=1e-14, method="DOP853")
    M = np.array([[r.y[0, -1], r.y[2, -1]], [r.y[1, -1], r.y[3, -1]]])
    return math.log(max(abs(np.linalg.eigvals(M)))) / T


def _simulated_rate(m, Om, periods=60):
    """Growth rate of the nonlinear reference run from ζ = 1e-6, and its sizes |(q, q̇/ω)| once per
    period of the drive.

    While the amplitude is small (below 1e-3 here) ζ at the stroboscopic times t_k = kT obeys
    the linear recurrence ζ_(k+2) = c1 ζ_(k+1) + c2 ζ_k of the two Floquet multipliers (Prony):
    its least-squares c1, c2 give them, so the rate is ln max|μ| / T without waiting for the
    subdominant one to die out."""
    T = 2 * math.pi / Om
    t = np.arange(periods + 1) * T
    run = reference.simulate(m, RigidMotion(z=Harmonic(_Z0, Om)), t[-1], t_eval=t)
    assert not np.any(run.eta)  # the seed's plane: η stays 0
    z = run.zeta
    (c1, c2), *_ = np.linalg.lstsq(np.column_stack([z[1:-1], z[:-2]]), z[2:], rcond=None)
    rate = math.log(max(abs(np.roots([1.0, -c1, -c2])))) / T
    size = np.sqrt(run.eta**2 + run.zeta**2 + (run.eta_dot**2 + run.zeta_dot**2) / m.omega**2)
    assert np.max(size) < 1e-3
    return rate, size


@pytest.mark.slow
def test_vertical_excitation_grows_inside_the_first_mathieu_tongue_and_decays_outside():
    m = _mode()
    w = m.omega
    lo = brentq(lambda x: _floquet_rate(m, x), 1.8 * w, 2 * w, xtol=1e-12)
    hi = brentq(lambda x: _floquet_rate(m, x), 2 * w, 2.2 * w, xtol=1e-12)
    for edge, inward in ((lo, 1), (hi, -1)):
        for frac in (0.01, 0.02):
            inside = edge * (1 + inward * frac)
            outside = edge * (1 - inward * frac)
            rate_in, size_in = _simulated_rate(m, inside)
            rate_out, size_out = _simulated_rate(m, outside)
            assert size_in[-1] > 10 * size_in[0] and size_out[-1] < 0.5 * size_out[0]
            assert rate_in > 0 > rate_out
            for Om, rate in ((inside, rate_in), (outside, rate_out)):
                assert abs(rate - _floquet_rate(m, Om)) <= 1e-6 * m.omega
        # The edge from the simulations' growth rate alone (xtol 1e-6 of it).
        found = brentq(lambda x: _simulated_rate(m, x)[0], edge * 0.98, edge * 1.02, xtol=1e-6 * edge)
        assert abs(found / edge - 1) <= 1e-5


# -- conservation ---------------------------------------------------------------------------------
def test_undamped_run_in_a_tank_turning_at_a_constant_rate_keeps_its_jacobi_integral():
    """T_rel + V − ½|Ω × ρ̃|² is conserved in a tank turning steadily about its axis (Ω = ρ̇ e_Z)."""
    liquid = sloshsim.LiquidModel.from_bauer(sloshsim.BauerModel.from_tank(TANK, gamma=0.0))
    rate = 3.0
    spin = Prescribed(lambda t: 0.0, max_frequency=rate, disp=lambda t: rate * t, vel=lambda t: rate)
    motion = RigidMotion(roll=spin, pivot=0.05)
    run = reference.simulate(liquid, motion, 5.0, initial=[0.3, 0.0, 0.0, 4.0], rtol=1e-12, atol=1e-14)
    m = liquid.first
    a, C, H = m.radius, m.C, m.height - 0.05
    eta, zeta, ed, zd = (run.modes[:, 0, k] for k in range(4))
    rho = np.column_stack([a * zeta, a * eta, H + C * a / 2 * (eta**2 + zeta**2)])
    vrel = np.column_stack([a * zd, a * ed, C * a * (eta * ed + zeta * zd)])
    r2 = eta**2 + zeta**2
    V = (
        m.gravity * rho[:, 2]
        + (m.omega**2 - m.gravity * C / a) * a**2 * r2 / 2
        + m.alpha * m.omega**2 * a**2 * r2**2 / 4
    )
    jacobi = 0.5 * np.sum(vrel**2, axis=1) + V - 0.5 * rate**2 * (rho[:, 0] ** 2 + rho[:, 1] ** 2)
    assert np.max(np.abs(run.modes[:, 0, :2])) > 0.2  # it moves
    assert np.max(np.abs(jacobi - jacobi[0])) <= 1e-9 * np.max(np.abs(V - V[0]))


def test_undamped_mass_in_a_rolling_tank_moves_in_space_as_in_a_still_one():
    """The paraboloid and the springs are surfaces of revolution: an undamped mass does not feel
    the tank turning about its axis.  Seen from the tank it moves by the still tank's motion turned
    back by the roll angle (Euler, Coriolis and centripetal terms all enter)."""
    m = sloshsim.BauerModel.from_tank(TANK, gamma=0.0)
    liquid = sloshsim.LiquidModel.from_bauer(m)
    roll = Harmonic(0.8, 6.0)  # ρ̇(0) = 0: the same relative and inertial start, turned by ρ(0)
    start = [0.3, 0.0, 0.0, 4.0]
    opts = {"rtol": 1e-12, "atol": 1e-14}
    spun = reference.simulate(liquid, RigidMotion(roll=roll), 3.0, initial=start, **opts)
    still = reference.simulate(liquid, None, 3.0, initial=start, t_eval=spun.t, **opts)
    turn = roll.displacement(spun.t) - roll.displacement(0.0)
    c, s = np.cos(turn), np.sin(turn)
    X = c * spun.zeta - s * spun.eta  # the tank-frame (ζ, η) turned by ρ(t) − ρ(0) about Z
    Y = s * spun.zeta + c * spun.eta
    assert np.max(np.abs(spun.eta - still.eta)) > 0.1  # seen from the tank it moves differently
    # Measured 2.8e-12.
    assert max(_rel(X, still.zeta), _rel(Y, still.eta)) <= 1e-10
    np.testing.assert_allclose(spun.force[:, 2], still.force[:, 2], rtol=1e-10)


def test_an_undamped_sphere_is_a_free_rigid_body_whatever_the_tank_does():
    """c_s = 0: the sphere's angular momentum in the world, R Q J_s w, and its energy ½ wᵀ J_s w
    stay constant while the tank pitches, yaws and rolls (Q̇ = Q[ω_r]×, ω̇_r in full 3-D)."""
    shallow = sloshsim.CylindricalTank(radius=0.15, fill_height=0.1)  # J_z = 2 I_s (the cap)
    liquid = sloshsim.LiquidModel.from_tank(shallow, n_modes=2)  # c_s = 0
    J = np.array([liquid.sphere_inertia, liquid.sphere_inertia, _total_rigid.sphere_axial_inertia(liquid)])
    assert abs(J[2] / J[0] - 1) > 0.1  # an asymmetric top
    motion = RigidMotion(pitch=Harmonic(0.1, 3.0), yaw=Harmonic(0.15, 2.2), roll=Harmonic(0.6, 1.7), pivot=0.05)
    s0 = liquid.replace(general_motion=True).initial_state("rest")
    s0[-3:] = (1.0, -2.0, 3.0)  # the sphere's rate relative to the tank at t = 0
    t = np.linspace(0.0, 4.0, 81)
    sol = solve_ivp(
        _total_rigid.make_rhs(liquid, motion), (0.0, 4.0), s0, t_eval=t, rtol=1e-12, atol=1e-14, method="DOP853"
    )
    quat, wr = sol.y[-7:-3].T, sol.y[-3:].T
    Q = np.array([_total_rigid._quat_matrix(q) for q in quat])
    W = motion.body_kinematics(t)["omega"]
    w = np.einsum("nji,nj->ni", Q, W) + wr  # Qᵀ Ω + ω_r
    L = np.einsum("nij,njk,nk->ni", motion.rotation(t), Q, J * w)
    E = 0.5 * np.sum(J * w * w, axis=1)
    assert np.max(np.abs(np.einsum("nij,nj->ni", Q, wr))) > 1.0
    assert np.max(np.abs(L - L[0])) <= 1e-12 * np.max(np.abs(L[0]))
    assert np.max(np.abs(E - E[0])) <= 1e-12 * E[0]
    assert np.max(np.abs(np.sum(quat**2, axis=1) - 1)) <= 1e-12


# -- bad input ------------------------------------------------------------------------------------
def test_a_rigid_motion_where_it_cannot_go_is_refused_in_one_line():
    liquid = _liquid()
    motion = RigidMotion(z=Harmonic(0.001, 20.0))
    t = np.zeros(1)
    with pytest.raises(ValueError, match=r"motion must move only y and pitch .* \(got a RigidMotion moving z\)") as e:
        total.reactions(liquid, motion, t, np.zeros((1, liquid.state_size)))
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match=r"excitation must be an Excitation .*got RigidMotion") as e:
        dynamics.make_rhs(_mode(), motion)
    assert "\n" not in str(e.value)


def test_bauer_model_under_a_rigid_motion_runs_its_one_mode_total_system():
    m = _mode()
    lateral = reference.simulate(m, RigidMotion(y=Harmonic(0.001, 10.0)), 1.0)
    assert lateral.model is m  # y alone: the one mass's own equations
    vertical = reference.simulate(m, RigidMotion(z=Harmonic(0.001, 10.0)), 1.0)
    assert vertical.model.kind == "liquid" and vertical.model.general_motion


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_a_rigid_runs_trajectory_keeps_its_pose_and_sphere_rates(tmp_path, suffix):
    liquid = sloshsim.LiquidModel.from_tank(TANK, n_modes=1, sphere_damping=0.05)
    motion = RigidMotion(z=Harmonic(0.001, 18.0), roll=Harmonic(0.3, 4.0), yaw=Harmonic(0.01, 9.0))
    run = reference.simulate(liquid, motion, 0.5)
    np.testing.assert_array_equal(run.pose, motion.sample(run.t)[:, 0::3])
    assert np.max(np.abs(run.sphere_rates[:, 2])) > 0.1  # the sphere lags the roll
    back = sloshsim.Trajectory.load(run.save(tmp_path / f"run{suffix}"))
    assert isinstance(back.excitation, RigidMotion) and back.excitation == motion
    # A CSV has the pose and the sphere's rates as columns (rebuilt from the y, pitch and
    # pitch-rate columns they would be wrong: the roll lost, the sphere's lag with it).
    np.testing.assert_array_equal(back.pose, run.pose)
    np.testing.assert_array_equal(back.sphere_rates, run.sphere_rates)
    if suffix == ".csv":
        header = (tmp_path / "run.csv").read_text().splitlines()[0].split(",")
        assert "pose_roll_rad" in header and "sphere_rate_roll_per_s" in header


def test_a_run_in_y_and_pitch_writes_no_pose_columns(tmp_path):
    liquid = sloshsim.LiquidModel.from_tank(TANK, n_modes=1, sphere_damping=0.05)
    run = reference.simulate(liquid, sloshsim.TankMotion(Harmonic(0.001, 10.0), Harmonic(0.01, 10.0)), 0.3)
    path = run.save(tmp_path / "run.csv")
    assert not any(c.startswith("pose_") for c in path.read_text().splitlines()[0].split(","))
    back = sloshsim.Trajectory.load(path)
    np.testing.assert_array_equal(back.pose, run.pose)
    np.testing.assert_array_equal(back.sphere_rates, run.sphere_rates)
