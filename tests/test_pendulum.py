"""The spherical-pendulum comparison model: equations, both engines, harmonic balance."""

import math

import numpy as np
import pytest
import sympy as sp

from sloshsim import BauerModel, Chirp, CylindricalTank, Harmonic, Trajectory, analog
from sloshsim import pendulum as P
from sloshsim import response as R

TANK = CylindricalTank(radius=0.5, fill_height=0.5)
BAUER = BauerModel.from_tank(TANK, gamma=0.01)
PEND = P.PendulumModel.from_bauer(BAUER)


def test_from_bauer():
    assert PEND.length == pytest.approx(BAUER.gravity / BAUER.omega**2, rel=1e-15)
    assert PEND.omega == pytest.approx(BAUER.omega, rel=1e-15)
    assert (PEND.radius, PEND.mass, PEND.gamma) == (BAUER.radius, BAUER.mass, BAUER.gamma)
    # L = g/ω² = a/C for the tank's default C: the pendulum's λ is the paraboloid's C
    assert PEND.ratio == pytest.approx(BAUER.C, rel=1e-13)
    hb = R.hb_equivalent(PEND)
    assert hb.C == pytest.approx(PEND.ratio) and hb.alpha == pytest.approx(0.5 * PEND.ratio**2) and hb.order == 2


def test_equations_are_lagrange_equations_of_the_bob():
    """Derive the equations from T, V, D of a bob on a sphere (sympy) and compare q̈ numerically."""
    t = sp.symbols("t")
    lam, w, F, g = sp.symbols("lambda omega F gamma", positive=True)
    e, z = sp.Function("e")(t), sp.Function("z")(t)
    rise = (1 - sp.sqrt(1 - lam**2 * (e**2 + z**2))) / lam  # h/a
    v2 = e.diff(t) ** 2 + z.diff(t) ** 2 + rise.diff(t) ** 2  # |v_rel|²/a²
    T = v2 / 2
    V = w**2 / lam * rise  # (g/a)(h/a), g/a = ω²/λ
    Dis = w * g * v2
    eqs = []
    for q, Q in ((e, F), (z, 0)):
        dq = q.diff(t)
        eqs.append(sp.diff(T.diff(dq), t) - T.diff(q) + V.diff(q) + Dis.diff(dq) - Q)
    dd = sp.symbols("edd zdd")
    d1 = sp.symbols("ed zd")
    q0 = sp.symbols("e0 z0")
    subs = {e.diff(t, 2): dd[0], z.diff(t, 2): dd[1]}
    sub1 = {e.diff(t): d1[0], z.diff(t): d1[1]}
    sub0 = {e: q0[0], z: q0[1]}
    lin = [ex.subs(subs).subs(sub1).subs(sub0) for ex in eqs]
    sol = sp.solve(lin, dd, dict=True)[0]
    fn = sp.lambdify((q0, d1, lam, w, g, F), [sol[dd[0]], sol[dd[1]]])
    rng = np.random.default_rng(4)
    model = PEND.replace(gamma=0.03)
    for _ in range(5):
        s = rng.uniform(-0.3, 0.3, 4)
        Fv = rng.uniform(-2, 2)
        want = fn(s[:2], s[2:], model.ratio, model.omega, model.gamma, Fv)
        got = P.acceleration(model, s, Fv)
        np.testing.assert_allclose(got, np.array(want, dtype=float), rtol=1e-12, atol=1e-12)


def test_jacobian_complex_step_against_finite_differences():
    s = np.array([0.12, -0.2, 0.5, 0.3])
    J = P.jacobian(PEND, s, 0.7)

    def rhs(x):
        return np.array(P.make_rhs(PEND, Harmonic(0.001, 3.0))(0.0, x))

    h = 1e-6
    for k in range(4):
        d = np.zeros(4)
        d[k] = h
        # the rhs at t = 0 has forcing Ω² y0 / a = 9·0.001/0.5
        fd = (rhs(s + d) - rhs(s - d)) / (2 * h)
        Jk = P.jacobian(PEND, s, 9 * 0.001 / 0.5)[:, k]
        np.testing.assert_allclose(Jk, fd, rtol=1e-7, atol=1e-8)
    assert J.shape == (4, 4)


def test_energy_conserved_then_dissipated():
    free = PEND.replace(gamma=0.0)
    s0 = [0.2, 0.0, 0.0, 1.5]
    tr = P.simulate_reference(free, None, 10 * free.natural_period, initial=s0, rtol=1e-12, atol=1e-14)
    assert np.max(np.abs(tr.energy / tr.energy[0] - 1)) < 1e-9
    tr = P.simulate_reference(PEND, None, 10 * PEND.natural_period, initial=s0)
    assert np.all(np.diff(tr.energy) <= 1e-12 * tr.energy[0])
    assert tr.energy[-1] < 0.5 * tr.energy[0]


def test_conical_pendulum_is_exact_rotary_backbone():
    free = PEND.replace(gamma=0.0)
    A = 0.3
    nu = R.backbone(free, A, "rotary", exact=True)
    tr = P.simulate_reference(
        free, None, 4 * free.natural_period, initial=[A, 0.0, 0.0, nu * free.omega * A], rtol=1e-12, atol=1e-14
    )
    assert np.max(np.abs(tr.r - A)) < 1e-9
    # the rise is L(1 − cos θ)
    assert tr.vertical[0] == pytest.approx(free.length - math.sqrt(free.length**2 - (A * free.radius) ** 2))


def test_small_oscillation_frequency_is_sqrt_g_over_l():
    free = PEND.replace(gamma=0.0)
    tr = P.simulate_reference(
        free,
        None,
        free.natural_period,
        initial=[1e-6, 0, 0, 0],
        rtol=1e-12,
        atol=1e-18,
        t_eval=np.array([0.0, free.natural_period]),
    )
    assert tr.eta[-1] == pytest.approx(1e-6, rel=1e-9)


@pytest.mark.parametrize("initial,gamma", [([0.05, 0.02, 0.0, 0.1], 0.01), ("swirl+", 0.0)])
def test_mujoco_engine_agrees_with_reference(initial, gamma):
    model = PEND.replace(gamma=gamma)
    exc = Harmonic.from_ratio(model, 0.97, 0.01)
    T = 15 * model.natural_period
    ref = P.simulate_reference(model, exc, T, initial=initial, rtol=1e-12, atol=1e-14)
    mj = analog.simulate(model, exc, T, initial=initial, steps_per_period=400)
    assert mj.engine == "pendulum-mujoco" and len(mj) == len(ref)
    scale = np.max(np.abs(ref.state), axis=0)
    assert np.max(np.abs(mj.state - ref.state) / scale) < 1e-6
    assert np.max(np.abs(mj.vertical - ref.vertical)) < 1e-6 * np.max(ref.vertical)
    np.testing.assert_allclose(mj.force, ref.force, rtol=0, atol=1e-6 * np.max(np.abs(ref.force)))
    assert mj.meta["tank_error"] < 1e-7
    assert np.max(np.abs(ref.zeta)) > 1e-3  # really three-dimensional


def test_mujoco_error_is_fourth_order_in_the_step():
    exc = Harmonic.from_ratio(PEND, 0.9, 0.01)
    T = 5 * PEND.natural_period
    ref = P.simulate_reference(PEND, exc, T, initial=[0.05, 0.02, 0.0, 0.1], rtol=1e-13, atol=1e-15)
    errs = []
    for n in (50, 100):
        mj = analog.simulate(PEND, exc, T, initial=[0.05, 0.02, 0.0, 0.1], steps_per_period=n)
        errs.append(np.max(np.abs(mj.state[:, :2] - ref.state[:, :2])))
    assert 10 < errs[0] / errs[1] < 24  # 2⁴ = 16


def test_still_tank_and_refusals():
    free = PEND.replace(gamma=0.0)
    mj = analog.simulate(free, None, 2 * free.natural_period, initial=[0.1, 0.0, 0.0, 0.0])
    ref = P.simulate_reference(
        free, None, 2 * free.natural_period, initial=[0.1, 0.0, 0.0, 0.0], rtol=1e-12, atol=1e-14
    )
    assert np.max(np.abs(mj.eta - ref.eta)) < 1e-7 and np.max(np.abs(mj.zeta)) < 1e-12
    with pytest.raises(ValueError, match="excitation"):
        analog.simulate(PEND, Chirp(0.01, 5.0, 7.0, 10.0), 1.0)
    with pytest.raises(ValueError, match="initial"):
        P.simulate_reference(PEND, None, 1.0, initial=[0.6, 0.0, 0.0, 0.0])  # beyond L/a = 0.57
    with pytest.raises(ValueError, match="duration"):
        P.simulate_reference(PEND, None, -1.0)
    with pytest.raises(ValueError, match="length"):
        P.PendulumModel(radius=0.5, length=0.0)
    with pytest.raises(ValueError, match="BauerModel"):
        P.PendulumModel.from_bauer(PEND)


def test_saved_trajectory_reloads_the_pendulum(tmp_path):
    tr = P.simulate_reference(PEND, Harmonic.from_ratio(PEND, 0.9, 0.01), 1.0)
    for name in ("run.npz", "run.csv"):
        back = Trajectory.load(tr.save(tmp_path / name))
        assert back.model == PEND and back.engine == "pendulum-reference"
        np.testing.assert_allclose(back.state, tr.state, rtol=1e-15)


def test_pendulum_periodic_orbit_by_shooting():
    o = R.periodic_orbit(PEND.replace(gamma=0.0), 0.85, 0.01)
    assert o.residual <= 1e-11 and o.hb_error < 0.01
    # the orbit is periodic in the pendulum's own reference engine
    tr = P.simulate_reference(
        PEND.replace(gamma=0.0),
        o.excitation,
        o.period,
        initial=o.state0,
        rtol=1e-12,
        atol=1e-14,
        t_eval=np.array([0.0, o.period]),
    )
    np.testing.assert_allclose(tr.state[-1, :2], o.state0[:2], atol=1e-9)


def test_mujoco_engine_inside_an_installed_passive_callback():
    """The pendulum needs no callback and runs (and compiles) while the Bauer analog's is installed."""
    from sloshsim import _passive

    exc = Harmonic.from_ratio(PEND, 0.9, 0.01)
    plain = analog.simulate(PEND, exc, PEND.natural_period, initial=[0.05, 0.0, 0.0, 0.1])
    with _passive.installed():
        inside = analog.simulate(PEND, exc, PEND.natural_period, initial=[0.05, 0.0, 0.0, 0.1])
    np.testing.assert_array_equal(inside.state, plain.state)


def test_third_order_expansion_is_bauers_model_with_c_lambda_alpha_half_lambda_squared():
    """The pendulum's equations and those of its harmonic-balance equivalent (C = λ, α = λ²/2, p = 2)
    differ only at fifth order: scaling the state by ε scales the difference of q̈ by ε⁵."""
    from sloshsim import dynamics

    model = PEND.replace(gamma=0.02)
    eq = R.hb_equivalent(model)
    rng = np.random.default_rng(7)
    for _ in range(4):
        s = rng.uniform(-1, 1, 4) * np.array([0.3, 0.3, 0.3 * model.omega, 0.3 * model.omega])
        F = rng.uniform(-1, 1) * 0.01
        diffs = []
        for eps in (0.1, 0.05):
            d = P.acceleration(model, eps * s, eps * F) - dynamics.acceleration(eq, eps * s, eps * F)
            diffs.append(np.max(np.abs(d)))
        # the cubic terms, which harmonic balance keeps, are there (and agree): the difference
        # from the linear oscillator is much larger
        cubic = P.acceleration(model, eps * s, eps * F) - dynamics.acceleration(
            eq.replace(C=0.0, alpha=0.0), eps * s, eps * F
        )
        assert np.max(np.abs(cubic)) > 10 * diffs[-1]
        assert diffs[0] / diffs[1] == pytest.approx(32.0, rel=0.1)


def test_pendulum_module_has_no_mujoco_and_its_file_is_set_by_name():
    """The model's module runs without MuJoCo; the engine sets mjcf/pendulum.xml element by element."""
    import subprocess
    import sys

    code = "import sys, sloshsim.pendulum; print('mujoco' in sys.modules)"
    assert (
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
        == "False"
    )
    from sloshsim.analog import _pendulum

    mj = _pendulum.pendulum_spec(PEND, stiffness=3.0).compile()
    eps = _pendulum.BOB_INERTIA_RATIO
    assert mj.jnt_stiffness[mj.joint("tank").id] == 3.0
    assert mj.dof_armature[mj.joint("tank").dofadr[0]] == _pendulum.TANK_MASS_RATIO * PEND.mass
    assert mj.body("bob").mass[0] == pytest.approx(PEND.mass / (1 - eps), rel=1e-15)
    assert mj.body("bob").ipos[2] == pytest.approx(-(1 - eps) * PEND.length, rel=1e-15)
    assert mj.opt.gravity[2] == -PEND.gravity
