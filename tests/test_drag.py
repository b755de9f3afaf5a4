"""The quadratic damping δ (``drag``) in the reference equations (docs/model.md §4).

Independent checks: the energy balance dE/dt = −(2ωγ W² + δ W³) integrated along
a free decay, the analytic Jacobian against central differences, the linear
oscillator's decay envelope from first-order averaging, and the total liquid
system (one mode, no pitch) against the one-mass equations.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sloshsim import BauerModel, CylindricalTank, Harmonic, LiquidModel, Prescribed, Still, dynamics, reference, total


def model(C: float = 1.8, alpha: float = 2 / 3, gamma: float = 0.01, order: int = 2, drag: float = 0.3) -> BauerModel:
    return BauerModel(radius=0.15, omega=11.0, C=C, alpha=alpha, gamma=gamma, order=order, mass=2.0, drag=drag)


def speed(m: BauerModel, s: np.ndarray) -> np.ndarray:
    """W = |v|/a = sqrt(q̇ᵀ M q̇)."""
    qv = s[..., 0] * s[..., 2] + s[..., 1] * s[..., 3]
    return np.sqrt(s[..., 2] ** 2 + s[..., 3] ** 2 + m.C**2 * qv**2)


def test_acceleration_and_rhs_add_exactly_the_drag():
    rng = np.random.default_rng(1)
    m = model()
    bare = m.replace(drag=0.0)
    rhs = dynamics.make_rhs(m, Prescribed(lambda t: -7.0 * m.radius))
    for _ in range(20):
        s = np.concatenate([rng.uniform(-0.6, 0.6, 2), rng.uniform(-15, 15, 2)])
        expected = dynamics.acceleration(bare, s, 7.0) - m.drag * speed(m, s) * s[2:]
        np.testing.assert_allclose(dynamics.acceleration(m, s, 7.0), expected, rtol=1e-13, atol=1e-11)
        np.testing.assert_allclose(rhs(0.0, s)[2:], expected, rtol=1e-13, atol=1e-11)
        np.testing.assert_allclose(dynamics.tangent(m, s, 7.0)[0][2:], expected, rtol=1e-13, atol=1e-11)


@pytest.mark.parametrize("gamma", [0.0, 0.02])
def test_free_decay_loses_energy_at_the_drags_rate(gamma):
    # E(t) + ∫ (2ωγ W² + δ W³) dt = E(0) along a nonplanar free decay of the full equations.
    m = model(gamma=gamma, drag=0.4)
    rhs = dynamics.make_rhs(m, Still())
    d = 2 * m.omega * m.gamma

    def augmented(t, y):
        W = float(speed(m, y[:4]))
        return [*rhs(t, y[:4]), d * W**2 + m.drag * W**3]

    s0 = [0.45, 0.1, 0.0, 3.0]
    sol = solve_ivp(augmented, (0, 6.0), [*s0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    t = np.linspace(0, 6.0, 400)
    y = sol.sol(t)
    E = dynamics.energy(m, y[:4].T)
    assert E[-1] < 0.2 * E[0]  # the drag removed most of it
    np.testing.assert_allclose(E + y[4], E[0], rtol=1e-9)


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("gamma", [0.0, 0.05])
def test_jacobian_with_drag_against_central_differences(order, gamma):
    rng = np.random.default_rng(order + int(100 * gamma))
    m = model(order=order, gamma=gamma, drag=0.7)
    states = [np.concatenate([rng.uniform(-0.6, 0.6, 2), rng.uniform(-15, 15, 2)]) for _ in range(10)]
    states.append(np.array([0.3, -0.2, 0.0, 0.0]))  # q̇ = 0: the drag's derivative is 0 there
    for s in states:
        F = rng.uniform(-30, 30)
        J = dynamics.jacobian(m, s, F)
        fd = np.empty((4, 4))
        for k in range(4):
            h = 1e-6 * (1 + abs(s[k]))
            sp, sm = s.copy(), s.copy()
            sp[k] += h
            sm[k] -= h
            fp = np.concatenate([sp[2:], dynamics.acceleration(m, sp, F)])
            fm = np.concatenate([sm[2:], dynamics.acceleration(m, sm, F)])
            fd[:, k] = (fp - fm) / (2 * h)
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(fd)))
    # At q̇ = 0 the drag adds exactly nothing to the Jacobian.
    np.testing.assert_array_equal(
        dynamics.jacobian(m, states[-1], 3.0), dynamics.jacobian(m.replace(drag=0.0), states[-1], 3.0)
    )


def test_batched_tangent_and_variational_rhs_carry_the_drag():
    rng = np.random.default_rng(5)
    m = model(drag=0.5)
    S = np.concatenate([rng.uniform(-0.6, 0.6, (8, 2)), rng.uniform(-15, 15, (8, 2))], axis=1)
    S[0, 2:] = 0.0
    J = dynamics.jacobian(m, S, 2.0)
    for s, Js in zip(S, J, strict=True):
        np.testing.assert_allclose(Js, dynamics.jacobian(m, s, 2.0), rtol=1e-14, atol=1e-12)
    ex = Harmonic.from_ratio(m, 0.9, 0.01)
    f = dynamics.make_variational_rhs(m, ex)
    for s in S:
        Phi = rng.normal(size=(4, 4))
        t = rng.uniform(0, 1)
        out = f(t, np.concatenate([s, Phi.ravel()]))
        F = -ex.acceleration(t) / m.radius
        np.testing.assert_allclose(out[2:4], dynamics.acceleration(m, s, F), rtol=1e-13, atol=1e-11)
        np.testing.assert_allclose(out[4:].reshape(4, 4), dynamics.jacobian(m, s, F) @ Phi, rtol=1e-12, atol=1e-10)


def test_monodromy_with_drag_against_perturbed_flows():
    m = model(drag=0.5)
    ex = Harmonic.from_ratio(m, 0.9, 0.01)
    s0 = np.array([0.05, 0.02, 0.1, -0.3])
    T = ex.period
    _, Phi = dynamics.flow_with_monodromy(m, ex, s0, 0.0, T)
    for k in range(4):
        e = np.zeros(4)
        e[k] = 1e-6
        col = (dynamics.flow(m, ex, s0 + e, 0, T) - dynamics.flow(m, ex, s0 - e, 0, T)) / 2e-6
        np.testing.assert_allclose(Phi[:, k], col, rtol=1e-5, atol=1e-6 * np.max(np.abs(Phi)))


def _envelope_error(drag: float, A0: float) -> float:
    """Largest relative gap of a linear free decay's amplitude to A0 / (1 + (4/3π) δ ω A0 t)."""
    m = BauerModel(radius=0.15, omega=11.0, C=0.0, alpha=0.0, gamma=0.0, drag=drag)
    w = m.omega
    T = 3.0 / ((4 / (3 * math.pi)) * drag * w * A0)  # the amplitude falls to a quarter
    sol = solve_ivp(
        dynamics.make_rhs(m, Still()), (0, T), [A0, 0, 0, 0], method="DOP853", rtol=1e-11, atol=1e-14, dense_output=True
    )
    t = np.linspace(0, T, 20000)
    eta, de = sol.sol(t)[[0, 2]]
    amp = np.sqrt(eta**2 + (de / w) ** 2)  # the oscillator's amplitude, whose average the envelope is
    closed = A0 / (1 + (4 / (3 * math.pi)) * drag * w * A0 * t)
    return float(np.max(np.abs(amp / closed - 1)))


def test_linear_free_decay_follows_the_averaged_envelope():
    # q̈ + δ|q̇|q̇ + ω²q = 0: averaging gives dA/dt = −(4/3π) δ ω A², error O(δ A0).
    e1 = _envelope_error(0.2, 0.1)
    e2 = _envelope_error(0.1, 0.1)
    assert e1 < 0.3 * 0.2 * 0.1 and e2 < 0.3 * 0.1 * 0.1  # measured: 0.26 δ A0
    assert 1.9 < e1 / e2 < 2.1  # first order in δ A0, as averaging promises


def test_one_mode_without_pitch_with_drag_is_the_one_mass_equations():
    tank = CylindricalTank(radius=0.15, fill_height=0.3)
    bauer = BauerModel.from_tank(tank, C=1.8, gamma=0.01, alpha=0.6, drag=0.4)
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
    assert np.max(np.abs(a.state)) > 0.05
    np.testing.assert_allclose(b.state, a.state, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.force, a.force, rtol=0, atol=1e-9 * np.max(np.abs(a.force[:, 0])))
    np.testing.assert_allclose(b.moment, a.moment, rtol=0, atol=1e-9 * np.max(np.abs(a.moment[:, 0])))
    # and the drag matters: without it the run differs by far more than that
    c = reference.simulate(bauer.replace(drag=0.0), ex, 5.0, t_eval=a.t)
    assert np.max(np.abs(c.state - a.state)) > 1e-3


# -- harmonic balance with the equivalent damping (docs/model.md §5) ------------------------------


def hb_model(drag: float) -> BauerModel:
    return BauerModel(radius=0.15, omega=11.0, C=1.8, alpha=2 / 3, gamma=0.005, drag=drag)


@pytest.mark.parametrize("nu", [0.97, 1.0, 1.03])
def test_planar_harmonic_balance_with_drag_against_the_exact_orbit(nu):
    from sloshsim.response import periodic_orbit, planar

    f = 0.001
    # Measured: without drag hb_error = 1e-5 … 1.6e-3 here (largest at ν = 1); with δ = 0.5,
    # 3e-5 … 4.4e-4; the drag halves the resonant amplitude.
    free = periodic_orbit(hb_model(0.0), nu, f)
    orbit = periodic_orbit(hb_model(0.5), nu, f)
    assert free.hb_error < 2e-3
    assert orbit.hb_error < 1e-3
    R = float(np.nanmax(np.abs(planar(hb_model(0.5), nu, f).amplitude)))
    assert R == pytest.approx(math.hypot(orbit.amplitudes["A"], orbit.amplitudes["B"]), rel=1e-3)
    if nu == 1.0:
        assert orbit.amplitudes["max_r"] < 0.6 * free.amplitudes["max_r"]


def test_planar_curve_and_folds_with_drag_are_the_planar_solutions():
    from sloshsim.response import planar, planar_curve, planar_folds

    m = hb_model(0.1)
    f = 0.02
    R = np.linspace(0.02, 0.5, 60)
    curve = planar_curve(m, f, R)
    for j in (0, 1):
        for r, nu, ps in zip(R, curve.nu[:, j], curve.phase[:, j], strict=True):
            if np.isfinite(nu):
                pr = planar(m, nu, f)
                k = np.nanargmin(np.abs(pr.phase[0] - ps) + np.abs(np.abs(pr.amplitude[0]) - r))
                assert abs(pr.amplitude[0, k]) == pytest.approx(r, rel=1e-9)
                assert pr.phase[0, k] == pytest.approx(ps, abs=1e-9)
    folds = planar_folds(m, f)
    assert len(folds) == 2  # this forcing still jumps with the drag (δ = 0.3 would remove both folds)
    dense = planar_curve(m, f, np.linspace(0.01, 0.99, 20001))
    for fo in folds:
        col = np.where(np.abs(dense.amplitude - fo.amplitude) < 0.05, dense.nu[:, fo.branch], np.nan)
        i = np.nanargmax(col) if fo.kind == "max" else np.nanargmin(col)  # the local extremum
        assert fo.nu == pytest.approx(col[i], abs=1e-7)
        assert fo.amplitude == pytest.approx(dense.amplitude[i], abs=2e-3)


def test_only_the_undamped_nonplanar_curve_refuses_a_drag_by_name():
    # Nonplanar harmonic balance carries the drag through its equivalent damping
    # (tests/test_hb_drag_nonplanar.py); the undamped curve ν(A), E(A) has no damping
    # at all, and a drag given to it would be silently dropped.
    from sloshsim import response

    m = BauerModel(radius=0.1, omega=10.0, C=1.0, gamma=0.01, drag=0.3)
    with pytest.raises(ValueError, match="drag must be 0 for .* \\(got 0.3\\)"):
        response.nonplanar_curve(m, 0.01, [0.2])
    X = np.array([0.1, 0.0, 0.0, 0.1])
    with_drag = response.ritz_residual(m, 1.0, 0.01, X)
    without = response.ritz_residual(m.replace(drag=0.0), 1.0, 0.01, X)
    # the circle gets the exact drag ν² δ R q′: (0, −ν²δR², ν²δR², 0) more
    np.testing.assert_allclose(with_drag - without, [0.0, -0.3 * 0.01, 0.3 * 0.01, 0.0], rtol=0, atol=1e-16)


def test_the_planner_brings_a_model_with_drag_to_rest():
    """Planned with the drag, the move leaves the reference engine's drag model (independent of the
    planner's shooting) at rest; planned without it, the same model is left swinging."""
    from sloshsim import plan

    m = BauerModel(radius=0.1, omega=10.0, C=1.0, gamma=0.01, drag=0.3)
    with_drag = plan.rest_to_rest(m, 0.2, duration=1.0)
    without = plan.rest_to_rest(m.replace(drag=0.0), 0.2, duration=1.0)
    horizon = 1.0 + 3 * m.natural_period
    res = {}
    for name, mv in (("drag", with_drag), ("no drag", without), ("min-jerk", plan.min_jerk_move(0.2, 1.0))):
        res[name] = plan.measure(plan.simulate(m, mv, horizon, engine="reference"), mv.duration, m)["residual_wave_m"]
    assert res["drag"] < 1e-4 * res["min-jerk"]
    assert res["no drag"] > 100 * res["drag"]
