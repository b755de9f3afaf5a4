"""The equations of motion in sloshsim.dynamics against docs/model.md §4 written out."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sloshsim import BauerModel, dynamics

coord = st.floats(-0.7, 0.7)
rate = st.floats(-20.0, 20.0)


def model(C=1.8, alpha=2 / 3, gamma=0.01, order=2):
    return BauerModel(radius=0.15, omega=11.0, C=C, alpha=alpha, gamma=gamma, order=order, mass=2.0)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 3.0), coord, coord)
def test_sherman_morrison_inverse(C, eta, zeta):
    q = np.array([eta, zeta])
    M = dynamics.mass_matrix(C, q)
    Minv = dynamics.mass_matrix_inverse(C, q)
    b = np.array([0.3, -1.7])
    np.testing.assert_allclose(Minv @ b, np.linalg.solve(M, b), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(Minv @ M, np.eye(2), atol=1e-12)


@settings(max_examples=150, deadline=None)
@given(coord, coord, rate, rate, st.floats(-50, 50), st.sampled_from([1, 2, 3]), st.floats(0, 0.2))
def test_acceleration_solves_written_out_equations(eta, zeta, de, dz, F, order, gamma):
    # docs/model.md §4, eqs. (2.12)-(2.13) term by term, with q̈ from dynamics.acceleration.
    m = model(order=order, gamma=gamma)
    C2, w, a, p = m.C**2, m.omega, m.alpha, order
    ee, zz = dynamics.acceleration(m, [eta, zeta, de, dz], F)
    sig = 1 + a * (eta**2 + zeta**2) ** (p - 1)
    r1 = (
        ee
        + 2 * w * gamma * (de + C2 * (eta**2 * de + eta * zeta * dz))
        + C2 * (eta**2 * ee + eta * de**2 + eta * zeta * zz + eta * dz**2)
        + w**2 * sig * eta
        - F
    )
    r2 = (
        zz
        + 2 * w * gamma * (dz + C2 * (zeta**2 * dz + eta * de * zeta))
        + C2 * (zeta**2 * zz + zeta * dz**2 + eta * ee * zeta + de**2 * zeta)
        + w**2 * sig * zeta
    )
    scale = 1 + abs(F) + w**2 + C2 * (de**2 + dz**2) + 2 * w * gamma * abs(de) + abs(ee)
    assert abs(r1) < 1e-12 * scale and abs(r2) < 1e-12 * scale


@settings(max_examples=150, deadline=None)
@given(coord, coord, rate, rate, st.floats(-50, 50))
def test_make_rhs_matches_acceleration(eta, zeta, de, dz, F):
    from sloshsim import Prescribed

    m = model()
    rhs = dynamics.make_rhs(m, Prescribed(lambda t: -F * m.radius))
    out = rhs(0.0, np.array([eta, zeta, de, dz]))
    np.testing.assert_allclose(out[:2], [de, dz])
    np.testing.assert_allclose(out[2:], dynamics.acceleration(m, [eta, zeta, de, dz], F), rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("gamma", [0.0, 0.05])
def test_jacobian_against_central_differences(order, gamma):
    rng = np.random.default_rng(order + int(100 * gamma))
    m = model(order=order, gamma=gamma)
    for _ in range(10):
        s = np.concatenate([rng.uniform(-0.6, 0.6, 2), rng.uniform(-15, 15, 2)])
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


def test_monodromy_against_perturbed_flows():
    from sloshsim import Harmonic

    m = model()
    ex = Harmonic.from_ratio(m, 0.9, 0.01)
    s0 = np.array([0.05, 0.02, 0.1, -0.3])
    T = ex.period
    s1, Phi = dynamics.flow_with_monodromy(m, ex, s0, 0.0, T)
    np.testing.assert_allclose(s1, dynamics.flow(m, ex, s0, 0.0, T), rtol=1e-9, atol=1e-11)
    for k in range(4):
        h = 1e-6
        e = np.zeros(4)
        e[k] = h
        col = (dynamics.flow(m, ex, s0 + e, 0, T) - dynamics.flow(m, ex, s0 - e, 0, T)) / (2 * h)
        np.testing.assert_allclose(Phi[:, k], col, rtol=1e-5, atol=1e-6 * np.max(np.abs(Phi)))

    # Liouville: det Φ = exp(∫ tr J dt), and tr J = −4ωγ − 2C² (q·q̇)/(1 + C²|q|²)
    # = −4ωγ − d/dt ln det M(q), so det Φ = e^(−4ωγT) det M(q0) / det M(q1) exactly.
    def detM(q):
        return 1 + m.C**2 * (q @ q)

    expected = np.exp(-4 * m.omega * m.gamma * T) * detM(s0[:2]) / detM(s1[:2])
    assert np.linalg.det(Phi) == pytest.approx(expected, rel=1e-8)


def test_energy_is_the_first_integral():
    # dE/dt = −2ωγ q̇ᵀ M q̇ + F η̇ along the equations (finite check at random states).
    rng = np.random.default_rng(3)
    m = model(gamma=0.03)
    for _ in range(20):
        s = np.concatenate([rng.uniform(-0.5, 0.5, 2), rng.uniform(-5, 5, 2)])
        F = rng.uniform(-10, 10)
        qdd = dynamics.acceleration(m, s, F)
        sdot = np.concatenate([s[2:], qdd])
        h = 1e-7
        dE = (dynamics.energy(m, s + h * sdot) - dynamics.energy(m, s - h * sdot)) / (2 * h)
        M = dynamics.mass_matrix(m.C, s[:2])
        expected = -2 * m.omega * m.gamma * s[2:] @ M @ s[2:] + F * s[2]
        assert dE == pytest.approx(expected, rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_variational_rhs_is_jacobian_times_phi(order):
    from sloshsim import Harmonic

    rng = np.random.default_rng(7 + order)
    m = model(order=order, gamma=0.02)
    ex = Harmonic.from_ratio(m, 0.9, 0.01)
    f = dynamics.make_variational_rhs(m, ex)
    for _ in range(10):
        s = np.concatenate([rng.uniform(-0.6, 0.6, 2), rng.uniform(-15, 15, 2)])
        Phi = rng.normal(size=(4, 4))
        t = rng.uniform(0, 1)
        out = f(t, np.concatenate([s, Phi.ravel()]))
        F = -ex.acceleration(t) / m.radius
        np.testing.assert_allclose(
            out[:4], np.concatenate([s[2:], dynamics.acceleration(m, s, F)]), rtol=1e-13, atol=1e-12
        )
        np.testing.assert_allclose(out[4:].reshape(4, 4), dynamics.jacobian(m, s, F) @ Phi, rtol=1e-12, atol=1e-10)
