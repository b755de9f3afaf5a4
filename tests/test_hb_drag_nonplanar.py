"""Harmonic balance of nonplanar (rotary) motion with the quadratic damping (drag).

The drag −δ w M(q) q̇ enters the Ritz conditions through its equivalent damping
ν² δ M(q) K q′, K q′ the first harmonic of |q′| q′ (:func:`sloshsim.response.drag_matrix`,
docs/harmonic_balance.md §4a).  Checked here: K against quadrature, the planar limit
against the planar closed forms, the circle against the exact drag, δ = 0 against
the drag-free code, and the rotary solutions against exact periodic orbits.
"""

import math

import numpy as np
import pytest

from sloshsim import BauerModel, response
from sloshsim.periodic import shoot, state_from_amplitudes
from sloshsim.response import _ritz
from sloshsim.response._planar import PLANAR_DRAG


def model(gamma=0.005, drag=0.0):
    return BauerModel(radius=0.15, omega=11.0, C=1.8, alpha=2 / 3, gamma=gamma, drag=drag)


def first_harmonic_of_speed_times_velocity(X, n=200_000):
    """(2⟨|q′| q′ cos τ⟩, 2⟨|q′| q′ sin τ⟩) by the midpoint rule (independent of the elliptic integrals)."""
    t = 2 * np.pi * (np.arange(n) + 0.5) / n
    Xc, Xs = np.array([X[0], X[2]]), np.array([X[1], X[3]])
    dq = -np.outer(np.sin(t), Xc) + np.outer(np.cos(t), Xs)
    F = np.linalg.norm(dq, axis=1)[:, None] * dq
    return 2 * np.mean(F * np.cos(t)[:, None], 0), 2 * np.mean(F * np.sin(t)[:, None], 0)


# -- the equivalent damping matrix -------------------------------------------------------------


def test_drag_matrix_is_the_first_harmonic_of_the_drag_on_any_ellipse():
    rng = np.random.default_rng(7)
    # random ellipses, a near-circle (m = 1e-8: the closed form has no cancellation there)
    # and a near-line (b/a = 1e-3)
    cases = [rng.normal(size=4) for _ in range(6)] + [np.array([0.3, 0.0, 0.0, 0.3 * (1 - 5e-9)])]
    cases.append(np.array([0.3, 0.1, 3e-4, 1e-4]))
    for X in cases:
        K = response.drag_matrix(X)
        Fc, Fs = first_harmonic_of_speed_times_velocity(X)
        Xc, Xs = np.array([X[0], X[2]]), np.array([X[1], X[3]])
        # K q′ = K (−Xc sin τ + Xs cos τ): cos part K Xs, sin part −K Xc.  Measured ≤ 1.6e-14
        # of |X|² (the sum's round-off), the near-line case included.
        err = np.max(np.abs(np.concatenate([Fc - K @ Xs, Fs + K @ Xc]))) / np.sum(X * X)
        assert err < 1e-13, (X, err)
        assert np.allclose(K, K.T, rtol=0, atol=1e-15)


def test_drag_matrix_circle_line_and_rest():
    R = 0.3
    assert np.array_equal(response.drag_matrix([0.0, 0.0, 0.0, 0.0]), np.zeros((2, 2)))
    np.testing.assert_allclose(response.drag_matrix([R, 0.0, 0.0, R]), R * np.eye(2), rtol=0, atol=1e-16)
    # the swirl either way, and any phase of it: K = R I
    ph = 0.7
    X = [R * math.cos(ph), R * math.sin(ph), -R * math.sin(ph), R * math.cos(ph)]
    np.testing.assert_allclose(response.drag_matrix(X), R * np.eye(2), rtol=0, atol=1e-15)
    # planar along η with a phase: K e_η = (8/3π) R e_η = 2 PLANAR_DRAG R e_η
    K = response.drag_matrix([R * math.cos(ph), R * math.sin(ph), 0.0, 0.0])
    assert K[0, 0] == pytest.approx(2 * PLANAR_DRAG * R, rel=1e-15)
    assert K[1, 0] == 0.0
    # the orbit's scale: K is homogeneous of degree 1; batched like X
    Xs = np.array([[0.1, 0.02, -0.03, 0.2], [0.2, 0.04, -0.06, 0.4]])
    Ks = response.drag_matrix(Xs)
    np.testing.assert_allclose(Ks[1], 2 * Ks[0], rtol=1e-14)


@pytest.mark.parametrize("bad", [[0.1, 0.2, 0.3], [0.1, math.nan, 0.0, 0.1], 1.0])
def test_drag_matrix_bad_input(bad):
    with pytest.raises(ValueError, match=r"X must be finite \(A, B, D, E\), shape \(\.\.\., 4\)"):
        response.drag_matrix(bad)


# -- the Ritz conditions with the drag -------------------------------------------------------


@pytest.mark.parametrize(("drag", "f"), [(0.3, 0.01), (0.1, 0.02)])
def test_planar_limit_is_the_planar_closed_form_to_round_off(drag, f):
    m = model(drag=drag)
    pr = response.planar(m, [0.9, 0.93, 0.95, 0.97, 1.0, 1.03, 1.1], f)
    for i, nu in enumerate(pr.nu):
        for A, B in zip(pr.A[i], pr.B[i]):
            if not np.isfinite(A):
                continue
            X = np.array([A, B, 0.0, 0.0])
            R = response.ritz_residual(m, nu, f, X)
            # the closed form's solution satisfies the general conditions to round-off
            assert np.max(np.abs(R[:2])) < 1e-16 * max(1.0, nu * nu) + 1e-15 * abs(A), (nu, R)
            assert np.array_equal(R[2:], [0.0, 0.0])
            # and Newton on the four conditions stays there
            Y = response._newton_fixed(m, nu, f, X)
            assert Y is not None and np.max(np.abs(Y - X)) < 1e-14
    assert np.sum(pr.count) >= 6
    if drag == 0.1:
        assert np.max(pr.count) == 3  # the middle branch between the folds, too


def test_circular_orbit_gets_the_exact_drag():
    # A circle has |q| constant and q·q′ = 0: w = R and M q′ = q′, so ν² δ w M q′ = ν² δ R q′
    # exactly and the equivalent damping is the drag itself (γ_eq = γ + ½ δ ν R).
    R, nu, f, d = 0.25, 1.04, 0.0, 0.2
    X = np.array([R, 0.0, 0.0, R])
    with_drag = response.ritz_residual(model(drag=d), nu, f, X)
    without = response.ritz_residual(model(drag=0.0), nu, f, X)
    # 2⟨ν² δ R q′ · basis⟩: q′ = (−R sin τ, R cos τ) → (0, −ν²δR², ν²δR², 0)
    exact = nu * nu * d * R * R * np.array([0.0, -1.0, 1.0, 0.0])
    np.testing.assert_allclose(with_drag - without, exact, rtol=0, atol=1e-16)
    # ... which is a viscous γ_eq = ½ δ ν R on top of γ
    geq = model(gamma=0.005 + 0.5 * d * nu * R)
    np.testing.assert_allclose(with_drag, response.ritz_residual(geq, nu, f, X), rtol=0, atol=1e-16)


def test_jacobian_with_drag_against_central_differences():
    m = model(drag=0.3)
    rng = np.random.default_rng(3)
    for X in [rng.normal(scale=0.2, size=4), np.array([0.2, 0.05, 0.0, 0.0]), np.array([0.2, 0.0, 0.0, 0.2])]:
        nu, f, h = 1.03, 0.01, 1e-6
        _, J, Jn = response.ritz_residual(m, nu, f, X, jacobian=True)
        Jf = np.column_stack(
            [
                (response.ritz_residual(m, nu, f, X + h * e) - response.ritz_residual(m, nu, f, X - h * e)) / (2 * h)
                for e in np.eye(4)
            ]
        )
        Jnf = (response.ritz_residual(m, nu + h, f, X) - response.ritz_residual(m, nu - h, f, X)) / (2 * h)
        # measured 1.5e-11 and 2.2e-11 (the differences' own error)
        assert np.max(np.abs(J - Jf)) < 1e-9
        assert np.max(np.abs(Jn - Jnf)) < 1e-9
    # batched like X and ν
    Xb = rng.normal(scale=0.2, size=(3, 4))
    Rb, Jb, Jnb = response.ritz_residual(m, [0.9, 1.0, 1.1], 0.01, Xb, jacobian=True)
    for k in range(3):
        R1, J1, Jn1 = response.ritz_residual(m, [0.9, 1.0, 1.1][k], 0.01, Xb[k], jacobian=True)
        np.testing.assert_allclose(Rb[k], R1, rtol=1e-14, atol=1e-16)
        np.testing.assert_allclose(Jb[k], J1, rtol=1e-9, atol=1e-12)


def test_without_drag_no_drag_code_runs(monkeypatch):
    # δ = 0 skips every drag term (the same floating-point operations as before the drag):
    # the equivalent damping is never evaluated.
    def boom(X):
        raise AssertionError("drag code ran at δ = 0")

    monkeypatch.setattr(_ritz, "_drag_matrix", boom)
    monkeypatch.setattr(_ritz, "_drag_matrix_jacobian", boom)
    m = model()
    response.ritz_residual(m, 1.0, 0.01, np.array([0.1, 0.02, -0.03, 0.2]), jacobian=True)
    r = response.nonplanar(m, [1.0, 1.02], 0.005)
    assert np.all(r.count >= 1)


def test_nonplanar_solutions_with_drag_solve_the_conditions_and_the_drag_only_without_gamma():
    f = 0.005
    for m in (model(gamma=0.001, drag=0.01), model(gamma=0.0, drag=0.02)):
        r = response.nonplanar(m, [1.0, 1.02], f)
        assert np.all(r.count >= 1), m
        for i, nu in enumerate(r.nu):
            for j in range(int(r.count[i])):
                X = np.array([r.A[i, j], r.B[i, j], r.D[i, j], r.E[i, j]])
                assert np.max(np.abs(response.ritz_residual(m, nu, f, X))) < 1e-10
                assert X[3] > 0 and np.hypot(X[2], X[3]) > 1e-3


def test_the_undamped_curve_still_refuses_a_drag_by_name():
    # nonplanar_curve is the undamped ν(A), E(A) (B = D = 0): no drag there.
    with pytest.raises(ValueError, match=r"drag must be 0 for nonplanar harmonic balance \(got 0.3\)"):
        response.nonplanar_curve(model(drag=0.3), 0.01, [0.2])


# -- against exact periodic orbits -----------------------------------------------------------


def _errors(m, nu, f):
    """hb_error of every nonplanar HB solution at ν, and the exact orbits' first harmonics."""
    r = response.nonplanar(m, [nu], f)
    out = []
    for j in range(int(r.count[0])):
        X = r.solution(0, j)
        orb = shoot(m, nu, f, state_from_amplitudes(m, nu, X), planar=False, harmonic_balance=X)
        assert orb.kind == "nonplanar"
        out.append((orb.hb_error, np.array([orb.amplitudes[k] for k in "ABDE"])))
    return out


@pytest.mark.slow
@pytest.mark.parametrize(
    ("gamma", "drag", "nu", "bound"),
    [
        # measured ratios of the largest errors, with drag to without: 1.010, 0.994, 0.993
        (0.001, 0.01, 1.0, 1.05),
        (0.001, 0.01, 1.02, 1.05),
        (0.001, 0.01, 1.04, 1.05),
        # three times the drag: 1.065, 1.049
        (0.001, 0.03, 1.0, 1.1),
        (0.001, 0.03, 1.01, 1.1),
    ],
)
def test_rotary_harmonic_balance_with_drag_against_exact_orbits(gamma, drag, nu, bound):
    f = 0.005
    free = _errors(model(gamma=gamma), nu, f)
    dragged = _errors(model(gamma=gamma, drag=drag), nu, f)
    assert free and dragged
    e_free = max(e for e, _ in free)
    e_drag = max(e for e, _ in dragged)
    # one harmonic: measured 9e-4 … 2.7e-3 with and without the drag on these nearly
    # circular swirls (b/a ≥ 0.77)
    assert e_drag < 3e-3
    assert e_drag <= bound * e_free, (e_drag, e_free)
    # the drag matters: it moves the exact swirl by far more than harmonic balance misses it
    # (measured 0.10 … 0.60 of |X| against hb_error ≤ 2.7e-3)
    X_drag = max((x for _, x in dragged), key=lambda x: abs(x[0]))
    X_free = min((x for _, x in free), key=lambda x: np.linalg.norm(x - X_drag))
    assert np.linalg.norm(X_drag - X_free) > 10 * e_drag * np.linalg.norm(X_drag)


@pytest.mark.slow
def test_exact_branches_with_drag_count_and_end_where_harmonic_balance_says():
    # Continuation of exact orbits (the full equations with the drag; its rotary seeds come
    # from harmonic balance with the drag) against nonplanar harmonic balance with the drag.
    from sloshsim.continuation import BranchKind, continue_branches

    m, f = model(gamma=0.001, drag=0.01), 0.005
    bs = continue_branches(m, f, (0.95, 1.06))
    nus = np.array([0.97, 0.99, 1.0, 1.01, 1.02, 1.03, 1.04, 1.05])
    hbn = response.nonplanar(m, nus, f)
    for i, nu in enumerate(nus):
        for kind in (BranchKind.ROTARY_POSITIVE, BranchKind.ROTARY_NEGATIVE):
            assert sum(b.count_at(nu) for b in bs if b.kind == kind) == int(hbn.count[i]), nu
    # the drag ends the swirl below ν = 1.06, where it lives on without it ...
    assert list(response.nonplanar(m.replace(drag=0.0), [1.06], f).count) == [2]
    assert list(response.nonplanar(m, [1.055, 1.057], f).count) == [2, 0]
    # ... and the exact swirl ends there too (measured at ν = 1.0557; harmonic balance's
    # end lies between 1.055 and 1.056)
    ends = [float(np.max(b.nu)) for b in bs if b.kind != BranchKind.PLANAR]
    assert len(ends) == 2 and all(1.055 < e < 1.057 for e in ends)
