"""Harmonic balance: closed forms, the general Ritz conditions, and the gap to exact periodic orbits."""

import math

import numpy as np
import pytest
import sympy as sp

from sloshsim import BauerModel, CylindricalTank, kappa
from sloshsim import response as R
from sloshsim.pendulum import PendulumModel
from sloshsim.periodic import shoot, state_from_amplitudes

PAPER = BauerModel(radius=0.5, omega=6.0, C=1.8, alpha=2.0 / 3.0)


def _ritz_max(model, nu, f, X):
    return float(np.max(np.abs(R.ritz_residual(model, nu, f, X))))


# -- the Ritz conditions themselves ------------------------------------------------------

_Z = sp.Symbol("z")
_COS = (_Z + 1 / _Z) / 2
_SIN = (_Z - 1 / _Z) / (2 * sp.I)


def _mean(expr, c, s):
    """Exact period average of a polynomial in c = cos τ, s = sin τ: the z⁰ term of its Laurent form, z = e^{iτ}."""
    lau = sp.expand(expr.subs({c: _COS, s: _SIN}, simultaneous=True))
    return sp.expand(sum(t for t in sp.Add.make_args(lau) if not t.has(_Z)))


def _sympy_galerkin(p, damped=True):
    """Symbolic Ritz projections 2⟨ρ·basis⟩ of the residual (response module docstring) for (A, B, D, E)."""
    A, B, D, E, nu, f, C, al, ga = sp.symbols("A B D E nu f C alpha gamma", real=True)
    c, s = sp.symbols("c s")
    eta, zeta = A * c + B * s, D * c + E * s
    deta, dzeta = -A * s + B * c, -D * s + E * c  # d/dτ with c' = −s, s' = c
    q = sp.Matrix([eta, zeta])
    dq = sp.Matrix([deta, dzeta])
    ddq = -q
    M = sp.eye(2) + C**2 * q * q.T
    r2 = eta**2 + zeta**2
    sig = 1 + al * r2 ** (p - 1)
    g = ga if damped else 0
    rho = nu**2 * M * ddq + 2 * g * nu * M * dq + nu**2 * C**2 * (dq.T * dq)[0] * q + sig * q
    rho[0] -= nu**2 * f * c
    out = [2 * _mean(rho[comp] * basis, c, s) for comp in (0, 1) for basis in (c, s)]
    return (A, B, D, E, nu, f, C, al, ga), out


@pytest.mark.parametrize("p", [1, 2, 3])
def test_ritz_residual_matches_sympy_integrals(p):
    syms, exprs = _sympy_galerkin(p)
    fn = sp.lambdify(syms, exprs, "math")
    rng = np.random.default_rng(p)
    for _ in range(3):
        X = rng.uniform(-0.4, 0.4, 4)
        nu, f, C, al, ga = rng.uniform(0.7, 1.3), 0.01, 1.8, 0.6, 0.03
        model = BauerModel(radius=1.0, omega=1.0, C=C, alpha=al, gamma=ga, order=p)
        want = np.array(fn(*X, nu, f, C, al, ga), dtype=float)
        got = R.ritz_residual(model, nu, f, X)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("p", [2, 3, 4])
def test_general_p_nonplanar_ritz_conditions_by_sympy(p):
    """The undamped nonplanar conditions with the spring moments S_c, S_s (eqs. 2.19–2.20, any p)."""
    A, E = sp.symbols("A E", real=True)
    c, s = sp.symbols("c s")
    r2 = A**2 * c**2 + E**2 * s**2
    Sc = 2 * _mean(r2 ** (p - 1) * c**2, c, s)
    Ss = 2 * _mean(r2 ** (p - 1) * s**2, c, s)
    cc, ss = R.spring_moments(p)
    Sc_code = sum(sp.nsimplify(cc[k]) * A ** (2 * k) * E ** (2 * (p - 1 - k)) for k in range(p))
    Ss_code = sum(sp.nsimplify(ss[k]) * A ** (2 * k) * E ** (2 * (p - 1 - k)) for k in range(p))
    assert sp.expand(Sc - Sc_code) == 0
    assert sp.expand(Ss - Ss_code) == 0
    # The planar limit E = 0 is κ_p.
    assert sp.expand(Sc.subs(E, 0) - sp.nsimplify(kappa(p)) * A ** (2 * p - 2)) == 0
    # And the whole condition equals the Galerkin projection of the residual.
    syms, exprs = _sympy_galerkin(p, damped=False)
    Ag, Bg, Dg, Eg, nug, fg, Cg, alg, _ = syms
    g1 = exprs[0].subs({Bg: 0, Dg: 0})
    g2 = exprs[3].subs({Bg: 0, Dg: 0})
    sub = {A: Ag, E: Eg}
    G1 = -Ag * nug**2 - Cg**2 * Ag * nug**2 * (Ag**2 - Eg**2) / 2 + Ag * (1 + alg * Sc_code.subs(sub)) - nug**2 * fg
    G2 = Eg * (-(nug**2) + Cg**2 * nug**2 * (Ag**2 - Eg**2) / 2 + 1 + alg * Ss_code.subs(sub))
    assert sp.expand(g1 - G1) == 0
    assert sp.expand(g2 - G2) == 0


def test_damped_planar_conditions_by_sympy():
    """Eqs. (2.15–2.16) re-derived: for η = R cos(τ − ψ)."""
    syms, exprs = _sympy_galerkin(2)
    A, B, D, E, nu, f, C, al, ga = syms
    Rr, cp, sp_ = sp.symbols("R cpsi spsi", real=True)  # cos ψ, sin ψ
    sub = {A: Rr * cp, B: Rr * sp_, D: 0, E: 0}
    c1 = sp.expand(exprs[0].subs(sub))
    s1 = sp.expand(exprs[1].subs(sub))
    # Rotate the (cos τ, sin τ) projections into the (cos(τ−ψ), sin(τ−ψ)) frame.
    unit = {cp**2: 1 - sp_**2}
    in_phase = sp.expand(sp.expand(c1 * cp + s1 * sp_).subs(unit))
    quad = sp.expand(sp.expand(-c1 * sp_ + s1 * cp).subs(unit))
    want_in = Rr * (1 + sp.Rational(3, 4) * al * Rr**2) - nu**2 * Rr * (1 + C**2 * Rr**2 / 2) - nu**2 * f * cp
    want_q = -2 * ga * nu * Rr * (1 + C**2 * Rr**2 / 4) + nu**2 * f * sp_
    # cos²ψ + sin²ψ = 1 is used by replacing cos²ψ; higher even powers follow.
    for _ in range(3):
        in_phase = sp.expand(in_phase.subs(unit))
        quad = sp.expand(quad.subs(unit))
    assert sp.expand(in_phase - sp.expand(want_in.subs(unit))) == 0
    assert sp.expand(quad - want_q) == 0
    # The package's damped planar solutions solve these conditions: at given ν
    # (response.planar, polynomial roots) and at given amplitude (planar_curve, the
    # quadratic in ν² they reduce to once ψ is eliminated), with their phases.
    cond = sp.lambdify((Rr, cp, sp_, nu, f, C, al, ga), [in_phase, quad], "numpy")
    model = PAPER.replace(gamma=0.01)  # two folds at f = 0.01 (harmonic_balance.md §2)
    fo = 0.01
    pr = R.planar(model, np.linspace(0.85, 1.1, 26), fo)
    ok = np.isfinite(pr.amplitude)
    nus = np.broadcast_to(pr.nu[:, None], pr.amplitude.shape)[ok]
    got = np.array(
        cond(
            np.abs(pr.amplitude[ok]),
            np.cos(pr.phase[ok]),
            np.sin(pr.phase[ok]),
            nus,
            fo,
            model.C,
            model.alpha,
            model.gamma,
        )
    )
    assert ok.sum() > 26  # three solutions between the folds
    assert np.max(np.abs(got)) < 5e-16  # measured 8e-17 (the terms are ~ ν² f = 0.01)
    amps = np.linspace(0.01, 0.25, 25)
    c = R.planar_curve(model, fo, amps)
    ok = np.isfinite(c.nu)
    got = np.array(
        cond(
            np.broadcast_to(amps[:, None], c.nu.shape)[ok],
            np.cos(c.phase[ok]),
            np.sin(c.phase[ok]),
            c.nu[ok],
            fo,
            model.C,
            model.alpha,
            model.gamma,
        )
    )
    assert ok.sum() > 25
    assert np.max(np.abs(got)) < 2e-14  # measured 2.8e-15, at the damped peak where the two roots meet


def test_ritz_jacobian_against_finite_differences():
    model = PAPER.replace(gamma=0.02, order=3)
    X = np.array([0.12, -0.05, 0.08, 0.15])
    nu, f = 1.02, 0.01
    _, J, Jn = R.ritz_residual(model, nu, f, X, jacobian=True)
    h = 1e-6
    for k in range(4):
        d = np.zeros(4)
        d[k] = h
        fd = (R.ritz_residual(model, nu, f, X + d) - R.ritz_residual(model, nu, f, X - d)) / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, rtol=1e-7, atol=1e-9)
    fd = (R.ritz_residual(model, nu + h, f, X) - R.ritz_residual(model, nu - h, f, X)) / (2 * h)
    np.testing.assert_allclose(Jn, fd, rtol=1e-7, atol=1e-9)


# -- planar -----------------------------------------------------------------------------


@pytest.mark.parametrize("p", [1, 2, 3, 4])
def test_planar_closed_form_is_eq_2_17(p):
    model = PAPER.replace(order=p)
    f = 0.01
    nus = np.linspace(0.6, 1.4, 41)
    pr = R.planar(model, nus, f)
    kap = kappa(p)
    n = 0
    for i, nu in enumerate(nus):
        for A in pr.amplitude[i][np.isfinite(pr.amplitude[i])]:
            # ν² = A (1 + ακ A^(2p−2)) / (A + ½C²A³ + f) with signed A (eq. 2.17)
            nu2 = A * (1 + model.alpha * kap * A ** (2 * p - 2)) / (A + 0.5 * model.C**2 * A**3 + f)
            assert nu2 == pytest.approx(nu * nu, rel=1e-12)
            assert _ritz_max(model, nu, f, [A, 0, 0, 0]) < 1e-13
            n += 1
    assert n > len(nus)  # several branches somewhere


def test_planar_closed_form_agrees_with_numerically_solved_ritz_conditions():
    """Newton on the four general conditions from a perturbed start lands on the closed form to 1e-10."""
    for model in (
        PAPER,
        PAPER.replace(gamma=0.03),
        PAPER.replace(order=3, gamma=0.01),
        PAPER.replace(order=1, gamma=0.01),
        PAPER.replace(order=4, gamma=0.005, C=0.5),
    ):
        pr = R.planar(model, [0.8, 0.95, 1.1], 0.01, max_amplitude=0.9)
        for i, nu in enumerate(pr.nu):
            for j in np.flatnonzero(np.isfinite(pr.A[i])):
                X0 = np.array([pr.A[i, j] * 1.01, pr.B[i, j] + 1e-3, 0.0, 0.0])
                X = R._newton_fixed(model, nu, 0.01, X0)
                assert X is not None
                np.testing.assert_allclose(X, [pr.A[i, j], pr.B[i, j], 0, 0], atol=1e-10)


def test_planar_branches_and_labels_below_the_fold():
    pr = R.planar(PAPER, 0.9, 0.01)
    assert sorted(pr.branch[0]) == ["in-phase", "middle", "out-of-phase"]
    assert pr.select("in-phase")[0] > 0 and pr.select("middle")[0] > pr.select("in-phase")[0]
    assert pr.select("out-of-phase")[0] < 0
    assert np.all(pr.phase[0][pr.amplitude[0] > 0] == 0) and np.all(pr.phase[0][pr.amplitude[0] < 0] == math.pi)
    # Above resonance only the out-of-phase branch (softening bends the in-phase one left).
    pr = R.planar(PAPER, 1.1, 0.01)
    assert list(pr.branch[0]) == ["out-of-phase"]


def test_fold_is_exact_jump_point():
    f = 0.01
    (fold,) = R.planar_folds(PAPER, f)
    assert fold.kind == "max" and fold.branch == 0
    # Exactly at the fold the in-phase and middle branches merge; just above they vanish.
    below = R.planar(PAPER, fold.nu * (1 - 1e-10), f)
    above = R.planar(PAPER, fold.nu * (1 + 1e-10), f)
    pos_below = below.amplitude[0][below.amplitude[0] > 0]
    # two roots ~ sqrt(1e-10) apart around the fold amplitude
    assert len(pos_below) == 2 and np.allclose(pos_below, fold.amplitude, rtol=1e-4)
    assert np.sum(above.amplitude[0] > 0) == 0
    # dν/dR = 0 there: ν(R ± δ) lies below by O(δ²).
    d = 1e-4
    c = R.planar_curve(PAPER, f, [fold.amplitude - d, fold.amplitude, fold.amplitude + d])
    assert c.nu[1, 0] == pytest.approx(fold.nu, rel=1e-13)
    assert c.nu[0, 0] < fold.nu and c.nu[2, 0] < fold.nu
    assert fold.nu - c.nu[0, 0] < 1e-6


def test_damped_fold_pair_bounds_the_three_solution_band():
    f, model = 0.01, PAPER.replace(gamma=0.01)
    folds = R.planar_folds(model, f)
    assert [fo.kind for fo in folds] == ["max", "min"]  # jump-down (in-phase) and jump-up points
    hi, lo = folds[0].nu, folds[1].nu
    assert lo < hi
    for fo, sign in ((folds[0], 1), (folds[1], -1)):
        inside = R.planar(model, fo.nu * (1 - sign * 1e-9), f).count[0]
        outside = R.planar(model, fo.nu * (1 + sign * 1e-9), f).count[0]
        assert (inside, outside) == (3, 1)
    assert R.planar(model, 0.5 * (lo + hi), f).count[0] == 3
    # Heavier damping removes the jump.
    assert R.planar_folds(PAPER.replace(gamma=0.02), f) == []


def test_hardening_fold_is_a_minimum_on_the_out_of_phase_branch():
    """Small C (¾α > ½C²): the response hardens and the jump point is the lowest ν of the
    out-of-phase branch; the fold is exact (dense sampling of the closed form never goes below it)."""
    model = PAPER.replace(C=0.3)
    f = 0.01
    (fold,) = R.planar_folds(model, f)
    assert fold.kind == "min" and fold.branch == 1 and fold.nu > 1.0
    Rs = np.linspace(0.01, 0.99, 200001)
    nu_dense = R.planar_curve(model, f, Rs).nu[:, 1]
    assert np.nanmin(nu_dense) >= fold.nu * (1 - 1e-15)
    assert np.nanmin(nu_dense) - fold.nu < 1e-9
    assert abs(Rs[np.nanargmin(nu_dense)] - fold.amplitude) < 1e-4
    # one solution below the jump point, three above it (two of them out of phase)
    assert R.planar(model, fold.nu * (1 - 1e-9), f).count[0] == 1
    above = R.planar(model, fold.nu * (1 + 1e-9), f)
    assert sorted(above.branch[0]) == ["in-phase", "middle", "out-of-phase"]
    assert np.sum(above.amplitude[0] < 0) == 2


def test_planar_curve_round_trip_and_damped_phase():
    model = PAPER.replace(gamma=0.02)
    f = 0.01
    pr = R.planar(model, np.linspace(0.7, 1.3, 25), f)
    for i, nu in enumerate(pr.nu):
        for j in np.flatnonzero(np.isfinite(pr.amplitude[i])):
            c = R.planar_curve(model, f, [abs(pr.amplitude[i, j])])
            k = np.nanargmin(np.abs(c.nu[0] - nu))
            assert c.nu[0, k] == pytest.approx(nu, rel=1e-10)
            assert c.phase[0, k] == pytest.approx(pr.phase[i, j], abs=1e-9)
            # The phase lag grows through resonance; the response lags (ψ in (0, π)).
            assert 0 < pr.phase[i, j] < math.pi


def test_planar_curve_at_zero_forcing_is_the_backbone():
    A = np.linspace(0.01, 0.6, 30)
    for p in (2, 3):
        model = PAPER.replace(order=p)
        c = R.planar_curve(model, 0.0, A)
        bb = R.backbone(model, A, "planar")
        np.testing.assert_allclose(c.nu[:, 0], bb, rtol=1e-12)
    np.testing.assert_allclose(
        R.backbone(PAPER, A, "planar"),
        np.sqrt((1 + 0.75 * PAPER.alpha * A**2) / (1 + 0.5 * PAPER.C**2 * A**2)),
        rtol=1e-14,
    )


# -- nonplanar --------------------------------------------------------------------------


def test_nonplanar_closed_form_agrees_with_general_p_numeric():
    nus = np.linspace(0.9, 1.3, 21)
    for f in (0.002, 0.01):
        closed = R.nonplanar(PAPER, nus, f, method="closed")
        numeric = R.nonplanar(PAPER, nus, f, method="numeric")
        assert np.array_equal(closed.count, numeric.count) and closed.count.sum() > 20
        ok = np.isfinite(closed.A)
        np.testing.assert_allclose(numeric.A[ok], closed.A[ok], atol=3e-15)  # measured 5e-16
        np.testing.assert_allclose(numeric.E[ok], closed.E[ok], atol=3e-15)


def test_nonplanar_solutions_agree_with_newton_on_the_four_ritz_conditions():
    """Closed form (p = 2) and general-p elimination (p = 3) against Newton on the four
    conditions R(A, B, D, E) = 0 of :func:`ritz_residual`, started off the solution (measured 2e-14)."""
    checked = 0
    for model in (PAPER, PAPER.replace(order=3), PAPER.replace(C=0.5, alpha=0.5)):
        for f in (0.002, 0.01):
            npr = R.nonplanar(model, [0.97, 1.03, 1.1], f)
            for i, nu in enumerate(npr.nu):
                for j in range(npr.count[i]):
                    X = np.array(list(npr.solution(i, j).values()))
                    X0 = X * 1.003 + np.array([0.0, 2e-3, -2e-3, 0.0])
                    got = R._newton_fixed(model, nu, f, X0)
                    assert got is not None
                    np.testing.assert_allclose(got, X, rtol=0, atol=1e-13)
                    checked += 1
    assert checked > 15


@pytest.mark.parametrize("p", [1, 2, 3])
def test_backbones_solve_the_free_ritz_conditions(p):
    """ν(A) of both backbones makes the four (sympy-checked) Ritz conditions vanish at f = 0:
    planar η = A cos τ, rotary η = A cos τ, ζ = A sin τ."""
    for model in (PAPER.replace(order=p), PAPER.replace(order=p, C=0.3, alpha=1.5)):
        for A in (0.05, 0.3, 0.7):
            nu_p = R.backbone(model, A, "planar")
            nu_r = R.backbone(model, A, "rotary")
            assert _ritz_max(model, nu_p, 0.0, [A, 0, 0, 0]) < 1e-14
            assert _ritz_max(model, nu_r, 0.0, [A, 0, 0, A]) < 1e-14
            # and nowhere else along the frequency axis
            assert _ritz_max(model, nu_p * 1.001, 0.0, [A, 0, 0, 0]) > 1e-6
            assert _ritz_max(model, nu_r * 1.001, 0.0, [A, 0, 0, A]) > 1e-6


def test_nonplanar_solutions_satisfy_ritz_conditions_and_model_md_formulas():
    f = 0.005
    C2, al = PAPER.C**2, PAPER.alpha
    for p, model in ((2, PAPER), (3, PAPER.replace(order=3))):
        npr = R.nonplanar(model, np.linspace(0.95, 1.2, 11), f)
        assert npr.count.sum() > 10
        for i, nu in enumerate(npr.nu):
            for j in range(npr.count[i]):
                X = [npr.A[i, j], 0, 0, npr.E[i, j]]
                assert _ritz_max(model, nu, f, X) < 1e-12
                if p == 2:
                    A, E, x = npr.A[i, j], npr.E[i, j], nu * nu
                    # docs/model.md §5: E² = A² + ν² f / (A (C²ν² − α/2)) and the quadratic in ν².
                    assert E**2 == pytest.approx(A**2 + x * f / (A * (C2 * x - 0.5 * al)), rel=1e-9)
                    quad = (
                        C2 * (2 * A + f) * x**2
                        - (al * A + 1.5 * al * f + 2 * C2 * A * (1 + al * A**2)) * x
                        + al * A * (1 + al * A**2)
                    )
                    assert abs(quad) < 1e-12


def test_nonplanar_curve_is_the_solution_set():
    f = 0.005
    c = R.nonplanar_curve(PAPER.replace(order=3), f, [-0.4, 0.3])
    for i, A in enumerate(c.A):
        for nu, E in zip(c.nu[i], c.E[i]):
            if np.isfinite(nu):
                assert _ritz_max(PAPER.replace(order=3), nu, f, [A, 0, 0, E]) < 1e-12


def test_damped_nonplanar_solves_the_four_conditions_and_tends_to_undamped():
    f = 0.005
    nus = np.array([0.97, 1.0, 1.01])
    model = PAPER.replace(gamma=0.005)
    npr = R.nonplanar(model, nus, f)
    assert np.all(npr.count >= 1)
    for i, nu in enumerate(nus):
        for j in range(npr.count[i]):
            assert _ritz_max(model, nu, f, list(npr.solution(i, j).values())) < 1e-11
    # Light damping: the solutions approach the undamped ones (B, D → 0).
    light = R.nonplanar(PAPER.replace(gamma=1e-6), [1.05], f)
    und = R.nonplanar(PAPER, [1.05], f)
    assert light.count[0] == und.count[0] == 2
    np.testing.assert_allclose(light.A[0], und.A[0], atol=1e-4)
    np.testing.assert_allclose(light.E[0], und.E[0], atol=1e-4)
    assert np.nanmax(np.abs(light.B)) < 1e-3 and np.nanmax(np.abs(light.D)) < 1e-3


def test_damped_nonplanar_any_order_is_continued_from_the_undamped_branch():
    """p = 3: the damped (A, B, D, E) solve the four conditions, every undamped solution has
    its damped continuation (including the second rotary branch, of larger amplitude
    only), and the departure from the undamped (A, 0, 0, E) is first order in γ."""
    f, nus = 0.005, np.array([1.0, 1.03])
    m3 = PAPER.replace(order=3)
    und = R.nonplanar(m3, nus, f)
    assert list(und.count) == [1, 2]
    devs = []
    for gamma in (1e-3, 1e-4, 1e-5):
        model = m3.replace(gamma=gamma)
        npr = R.nonplanar(model, nus, f)
        assert np.array_equal(npr.count, und.count)
        for i, nu in enumerate(nus):
            for j in range(npr.count[i]):
                assert _ritz_max(model, nu, f, list(npr.solution(i, j).values())) < 1e-11
        devs.append(
            max(
                np.nanmax(np.abs(npr.A - und.A)),
                np.nanmax(np.abs(npr.E - und.E)),
                np.nanmax(np.abs(npr.B)),
                np.nanmax(np.abs(npr.D)),
            )
        )
    assert devs[2] < 3e-3
    assert devs[1] / devs[2] == pytest.approx(10.0, rel=0.02)


@pytest.mark.parametrize("changes", [{}, {"order": 3}, {"order": 4}, {"C": 0.5, "alpha": 0.5}])
def test_light_damping_keeps_every_undamped_nonplanar_solution(changes):
    """The damped solver's branch set is complete: at γ = 1e-6 it has, at every ν, the undamped solutions."""
    model = PAPER.replace(**changes)
    nus = np.linspace(0.9, 1.2, 31)
    und = R.nonplanar(model, nus, 0.002)
    light = R.nonplanar(model.replace(gamma=1e-6), nus, 0.002)
    assert np.array_equal(light.count, und.count) and und.count.sum() > 30
    for k in "AE":
        np.testing.assert_allclose(getattr(light, k), getattr(und, k), atol=1e-3)


# -- backbones and limits -----------------------------------------------------------------


def test_rotary_backbone_closed_forms():
    A = np.linspace(0.0, 0.8, 17)
    np.testing.assert_allclose(R.backbone(PAPER, A, "rotary"), np.sqrt(1 + PAPER.alpha * A**2), rtol=1e-15)
    np.testing.assert_allclose(R.backbone(PAPER.replace(order=3), A, "rotary"), np.sqrt(1 + PAPER.alpha * A**4))
    # α = 0: the paraboloid mass swirls at ν = 1 at any amplitude (and independently of C).
    for C in (0.5, 1.8, 3.0):
        assert np.all(R.backbone(PAPER.replace(alpha=0.0, C=C), A, "rotary") == 1.0)


def test_rotary_backbone_is_an_exact_free_motion():
    """A circular orbit at the backbone frequency stays circular in the ODE (|q| constant)."""
    from sloshsim import reference

    for model in (PAPER, PAPER.replace(order=3), PAPER.replace(alpha=0.0)):
        A = 0.4
        nu = R.backbone(model, A, "rotary")
        s0 = [A, 0.0, 0.0, nu * model.omega * A]
        tr = reference.simulate(model, None, 3 * model.natural_period, initial=s0, rtol=1e-12, atol=1e-14)
        assert np.max(np.abs(tr.r - A)) < 1e-9


def test_nonplanar_f_to_zero_approaches_the_free_backbones():
    f = 1e-7
    nus = np.array([0.9, 1.02, 1.1])
    npr = R.nonplanar(PAPER, nus, f)
    for i, nu in enumerate(nus):
        assert npr.count[i] >= 1
        for j in range(npr.count[i]):
            A, E = npr.A[i, j], npr.E[i, j]
            on_rotary = abs(abs(A) - E) < 1e-3 and R.backbone(PAPER, E, "rotary") == pytest.approx(nu, abs=1e-4)
            on_planar = abs(A) < 1e-3 and R.backbone(PAPER, E, "planar") == pytest.approx(nu, abs=1e-4)
            assert on_rotary or on_planar


def test_planar_linear_limit():
    f = 1e-7
    for model in (PAPER, PAPER.replace(gamma=0.05), PAPER.replace(order=3, gamma=0.01)):
        nus = np.array([0.5, 0.8, 0.95, 1.05, 1.3, 2.0])
        pr = R.planar(model, nus, f)
        lin = R.linear(model, nus, f)
        main = np.array([pr.A[i, np.nanargmin(np.abs(pr.A[i] - lin.A[i]))] for i in range(len(nus))])
        np.testing.assert_allclose(main, lin.A, rtol=1e-6)
        mainB = np.array([pr.B[i, np.nanargmin(np.abs(pr.A[i] - lin.A[i]))] for i in range(len(nus))])
        np.testing.assert_allclose(mainB, lin.B, rtol=1e-6, atol=1e-18)


def test_every_curve_reduces_to_the_linear_one_at_small_forcing():
    """Small y0: the amplitude curve ν(R), the pendulum's response and the exact orbit are the
    linear spring-mass response; both backbones start at ν = 1."""
    f = 1e-7
    nus = np.array([0.5, 0.8, 0.95, 1.05, 1.3, 2.0])
    for model in (
        PAPER,
        PAPER.replace(gamma=0.05, order=3),
        PendulumModel(radius=0.5, length=0.3),
        PendulumModel(radius=0.5, length=0.3, gamma=0.02),
    ):
        lin = R.linear(model, nus, f)
        c = R.planar_curve(model, f, np.abs(lin.amplitude))
        # the curve through the linear amplitude passes through ν (one of its two columns)
        assert np.all(np.nanmin(np.abs(c.nu - nus[:, None]), axis=1) < 1e-6 * nus)
        pr = R.planar(model, nus, f)
        main = np.array([pr.A[i, np.nanargmin(np.abs(pr.A[i] - lin.A[i]))] for i in range(len(nus))])
        np.testing.assert_allclose(main, lin.A, rtol=1e-6)
    for model in (PAPER, PAPER.replace(order=3), PendulumModel(radius=0.5, length=0.3)):
        for kind in ("planar", "rotary"):
            assert R.backbone(model, 0.0, kind) == 1.0
            assert abs(R.backbone(model, 1e-4, kind) - 1.0) < 1e-7
    o = R.periodic_orbit(PAPER.replace(gamma=0.02), 0.9, 1e-5)
    lin = R.linear(PAPER.replace(gamma=0.02), 0.9, 1e-5)
    assert o.amplitudes["A"] == pytest.approx(lin.A[0], rel=1e-6)
    assert o.amplitudes["B"] == pytest.approx(lin.B[0], rel=1e-5)


def test_pendulum_rotary_backbone_hardens_more_than_the_cubic_spring():
    tank = CylindricalTank(radius=0.5, fill_height=0.75)
    bauer = BauerModel.from_tank(tank, alpha=2.0 / 3.0)
    pend = PendulumModel.from_bauer(bauer)
    A = np.linspace(0.05, 0.5, 10)
    nb = R.backbone(bauer, A, "rotary")
    npd = R.backbone(pend, A, "rotary")
    assert np.all(npd > nb)
    # its expansion is ν² = 1 + ½ (r/L)², and the exact conical pendulum hardens more still
    np.testing.assert_allclose(npd**2, 1 + 0.5 * (A * tank.radius / pend.length) ** 2, rtol=1e-14)
    exact = R.backbone(pend, A, "rotary", exact=True)
    assert np.all(exact > npd)
    small = np.array([1e-3, 2e-3])
    err = R.backbone(pend, small, "rotary", exact=True) ** 2 - R.backbone(pend, small, "rotary") ** 2
    assert np.all(np.abs(err) < 1.0 * (pend.ratio * small) ** 4)  # agree to fourth order


def test_entry_points_take_the_pendulum_through_its_third_order_equivalent():
    pend = PendulumModel(radius=0.5, length=0.3, gamma=0.001)
    eq = R.hb_equivalent(pend)
    assert (eq.C, eq.alpha, eq.order) == (pytest.approx(0.5 / 0.3), pytest.approx(0.5 * (0.5 / 0.3) ** 2), 2)
    nus = np.linspace(0.9, 1.1, 7)
    a, b = R.planar(pend, nus, 0.003), R.planar(eq, nus, 0.003)
    assert a.model is pend
    for k in ("amplitude", "phase", "A", "B"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    a, b = R.nonplanar(pend, nus, 0.003), R.nonplanar(eq, nus, 0.003)
    assert a.count.sum() > 3
    for k in "ABDE":
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    for kind in ("planar", "rotary"):
        np.testing.assert_array_equal(R.backbone(pend, [0.1, 0.2], kind), R.backbone(eq, [0.1, 0.2], kind))
    # the exact orbit, though, is the pendulum's own
    o = R.periodic_orbit(pend, 0.9, 0.003)
    assert o.model is pend and o.hb_error < 1e-3


def test_wave_height_conversion():
    tank = CylindricalTank(radius=0.4, fill_height=0.6)
    model = BauerModel.from_tank(tank)
    pr = R.planar(model, 0.9, 0.01, tank=tank)
    np.testing.assert_allclose(pr.wave_height, pr.amplitude / tank.wave_factor, rtol=1e-14)
    pr2 = R.planar(model, 0.9, 0.01)  # K from ω_s alone
    np.testing.assert_allclose(pr2.wave_height, pr.wave_height, rtol=1e-12)
    w = np.array([0.05, 0.2])
    np.testing.assert_allclose(
        R.backbone(model, w, wave_height=True), R.backbone(model, w * tank.wave_factor), rtol=1e-14
    )
    npr = R.nonplanar(model, 1.05, 0.005, tank=tank)
    np.testing.assert_allclose(npr.wave_height_zeta, npr.E / tank.wave_factor, rtol=1e-14)
    np.testing.assert_allclose(npr.wave_height_eta, npr.A / tank.wave_factor, rtol=1e-14)
    # the amplitude curve can be asked for by wave height: the same curve
    c = R.planar_curve(model, 0.01, [abs(pr.wave_height[0, 0])], wave_height=True, tank=tank)
    assert c.amplitude[0] == pytest.approx(abs(pr.amplitude[0, 0]), rel=1e-14)
    assert np.nanmin(np.abs(c.nu[0] - 0.9)) < 1e-12
    np.testing.assert_allclose(c.wave_height, np.abs(pr.wave_height[0, :1]), rtol=1e-14)
    # a model whose ω_s is no tank frequency has no wave height unless a tank is given
    fast = model.replace(omega=100.0)
    assert np.all(np.isnan(R.planar(fast, 0.9, 0.01).wave_height))
    np.testing.assert_allclose(
        R.planar(fast, 0.9, 0.01, tank=tank).wave_height,
        R.planar(fast, 0.9, 0.01).amplitude / tank.wave_factor,
        rtol=1e-14,
    )


# -- against exact periodic orbits -----------------------------------------------------------


# (ν, f, branch, hb_error measured at this commit): held to twice the figure
@pytest.mark.parametrize(
    "nu,f,guess,measured",
    [
        (0.8, 0.01, "in-phase", 1.33e-7),
        (0.9, 0.01, "in-phase", 1.14e-5),
        (0.95, 0.01, "in-phase", 1.18e-3),
        (1.1, 0.01, "out-of-phase", 4.37e-5),
        (1.2, 0.02, "out-of-phase", 4.32e-5),
        (1.02, 0.005, "out-of-phase", 1.06e-3),
        (1.0, 0.0005, "out-of-phase", 1.36e-3),
        (0.97, 0.002, "in-phase", 1.46e-5),
    ],
)
def test_planar_hb_against_exact_orbits_at_small_amplitude(nu, f, guess, measured):
    o = R.periodic_orbit(PAPER, nu, f, guess=guess)
    assert abs(o.amplitudes["A"]) <= 0.2
    assert o.kind == "planar" and o.residual <= 1e-11
    assert o.hb_error <= 2 * measured


@pytest.mark.parametrize("nu,f", [(1.0, 0.001), (1.01, 0.001), (1.0, 0.0005), (1.01, 0.0005), (1.005, 0.0005)])
def test_rotary_hb_within_a_tenth_of_a_percent_of_exact_for_small_amplitude(nu, f):
    # The README's "within 0.1 % for rotary ones" (measured 1.8e-4 … 8.7e-4 here).
    npr = R.nonplanar(PAPER, nu, f)
    checked = 0
    for j in range(npr.count[0]):
        hb = npr.solution(0, j)
        if max(abs(hb["A"]), abs(hb["E"])) > 0.2:
            continue
        o = shoot(PAPER, nu, f, state_from_amplitudes(PAPER, nu, hb), harmonic_balance=hb)
        assert o.kind == "nonplanar" and o.amplitudes["max_zeta"] > 0.01
        assert o.hb_error <= 0.001
        checked += 1
    assert checked >= 1


def _sensitivity(model, f, A):
    """S = |d ln R / d ln ν| along the undamped harmonic-balance curve at signed amplitude A."""
    R0, h = abs(A), 1e-6 * abs(A)
    c = R.planar_curve(model, f, [R0 - h, R0 + h])
    col = 0 if A > 0 else 1
    return abs(math.log((R0 + h) / (R0 - h)) / math.log(c.nu[1, col] / c.nu[0, col]))


@pytest.mark.parametrize("f", [0.01, 0.001])
def test_planar_gap_law_over_the_resonance(f):
    """Every planar branch with |A| ≤ 0.2 from ν = 0.9 to 1.1 against its exact orbit.

    At a given amplitude harmonic balance misses the frequency by c A⁴, c = 0.31 (ν = 0.9)
    … 0.49 (ν = 1.1) (the third harmonic's effect, second order in the A² nonlinearity);
    at a given ν that becomes an amplitude error S times larger, S = |d ln R/d ln ν| of
    the curve.  So the error is ≤ 1 % wherever 0.55 S A⁴ ≤ 0.01, and exceeds it, at
    |A| ≤ 0.2, only where the curve is steep: the middle branch and next to a fold.
    At f = 0.01 every such solution is within the README's 0.6 % (largest 5.98e-3).
    """
    over, worst = [], 0.0
    for nu in np.round(np.arange(0.90, 1.101, 0.01), 3):
        pr = R.planar(PAPER, nu, f)
        for j in np.flatnonzero(np.isfinite(pr.A[0]) & (np.abs(pr.A[0]) <= 0.2)):
            A = pr.A[0, j]
            hb = {"A": A, "B": 0.0, "D": 0.0, "E": 0.0}
            o = shoot(PAPER, nu, f, state_from_amplitudes(PAPER, nu, hb), planar=True, harmonic_balance=hb)
            S = _sensitivity(PAPER, f, A)
            # frequency error at the exact amplitude
            c = R.planar_curve(PAPER, f, [abs(o.amplitudes["A"])])
            nu_err = abs(c.nu[0, 0 if A > 0 else 1] / nu - 1)
            assert 0.28 * A**4 <= nu_err <= 0.52 * A**4
            assert 0.28 * S * A**4 <= o.hb_error <= 0.52 * S * A**4
            if 0.55 * S * A**4 <= 0.01:
                assert o.hb_error <= 0.01
            if o.hb_error > 0.01:
                over.append((pr.branch[0, j], S))
            worst = max(worst, o.hb_error)
    # More than 1 % only where the curve is steep (S A⁴ large: the law above puts
    # it there), on the middle branch, between the fold and the backbone.
    assert all(b == "middle" and S > 20 for b, S in over)
    if f == 0.01:
        assert worst <= 0.006
    else:
        assert over  # reported, not hidden: it is there at f = 0.001


def _model_md_nonplanar(model, nu, f):
    """Undamped p = 2 nonplanar solutions (A, E > 0) of docs/model.md §5, by numpy's roots: its quadratic
    in ν² read as a cubic in A, then E² = A² + ν² f / (A (C²ν² − ½α))."""
    C2, al, x = model.C**2, model.alpha, nu * nu
    roots = np.roots(
        [al * al - 2 * C2 * al * x, 0.0, 2 * C2 * x * x - al * x - 2 * C2 * x + al, C2 * f * x * x - 1.5 * al * f * x]
    )
    A = roots[np.abs(roots.imag) < 1e-12].real
    E2 = A * A + x * f / (A * (C2 * x - 0.5 * al))
    return [(a, math.sqrt(e2)) for a, e2 in zip(A, E2) if e2 > 0]


def test_every_small_nonplanar_solution_against_exact():
    """All nonplanar solutions with |q| ≤ 0.2 on a grid through the rotary range, each found
    independently from docs/model.md's formulas: the nearly circular ones (rotary) are within 0.1 %;
    the nearly planar motion across the excitation (E ≫ |A|, next to the planar backbone in
    the ζ direction) has the planar gap near a backbone (reported, not hidden)."""
    rotary, across = [], []
    for f in (0.0005, 0.001):
        nus = np.array([0.98, 1.0, 1.01, 1.02])
        npr = R.nonplanar(PAPER, nus, f)
        for i, nu in enumerate(nus):
            want = sorted((a, e) for a, e in _model_md_nonplanar(PAPER, nu, f) if max(abs(a), e) <= 0.2)
            got = []
            for j in range(npr.count[i]):
                hb = npr.solution(i, j)
                if np.linalg.norm(np.reshape(list(hb.values()), (2, 2)), 2) > 0.2:
                    continue
                got.append((hb["A"], hb["E"]))
                o = shoot(PAPER, nu, f, state_from_amplitudes(PAPER, nu, hb), harmonic_balance=hb)
                ratio = hb["E"] / abs(hb["A"])
                if 0.5 < ratio < 2:
                    rotary.append(o.hb_error)
                else:
                    assert ratio > 10 and abs(R.backbone(PAPER, hb["E"]) - nu) < 0.01
                    across.append(o.hb_error)
            np.testing.assert_allclose(sorted(got), want, rtol=1e-9)
    assert rotary and max(rotary) < 0.001  # measured 8.7e-4
    assert across and all(0.01 < e < 0.015 for e in across)  # measured 1.27e-2


def test_gap_grows_with_amplitude_and_is_reported():
    """Larger planar amplitudes: harmonic balance drifts from the exact orbit (reported, not hidden)."""
    errs = []
    for nu in (0.95, 0.9, 0.8):  # out-of-phase branch, |A| ≈ 0.36, 0.50, 0.83
        o = R.periodic_orbit(PAPER, nu, 0.01, guess="out-of-phase")
        errs.append((abs(o.amplitudes["A"]), o.hb_error))
    amps, gaps = zip(*errs)
    assert np.all(np.diff(amps) > 0) and np.all(np.diff(gaps) > 0)
    assert gaps[-1] > 0.05


def test_gap_is_amplified_near_the_backbone():
    """Close to the free-oscillation backbone the forced amplitude is set by a small
    frequency difference, so the third harmonic's shift of the backbone moves the
    first harmonic by more than 1 % even at |A| < 0.2 (reported, not hidden)."""
    # The forcing that puts the harmonic-balance amplitude at A = 0.18 at ν = 0.9 (eq. 2.17
    # solved for f), against a middle-branch solution of about the same size near the backbone.
    A, nu = 0.18, 0.9
    f_far = A * (1 + 0.75 * PAPER.alpha * A * A) / nu**2 - A - 0.5 * PAPER.C**2 * A**3
    assert np.any(np.abs(R.planar(PAPER, nu, f_far).A[0] - A) < 1e-12)
    far = R.periodic_orbit(PAPER, nu, f_far, guess="in-phase")
    near = R.periodic_orbit(PAPER, 0.98, 0.001, guess="middle")
    for o in (far, near):
        assert 0.17 < abs(o.amplitudes["A"]) < 0.19
    assert abs(R.backbone(PAPER, abs(near.amplitudes["A"])) - 0.98) < 0.004
    assert abs(R.backbone(PAPER, abs(far.amplitudes["A"])) - 0.9) > 0.08
    assert far.hb_error < 0.01 < near.hb_error < 0.02


def test_damped_hb_against_exact_orbits():
    # Near resonance the damped rotary solutions are within the 0.3 % of
    # docs/harmonic_balance.md §4 (measured 2.7e-3 at ν = 1, 1.4e-3 and 1.7e-3 at 1.015);
    # the damped planar ones far from it much closer (6.8e-7 at ν = 0.9, 5.6e-5 at 1.05).
    model = PAPER.replace(gamma=0.005)
    f = 0.005
    for nu in (1.0, 1.015):
        npr = R.nonplanar(model, nu, f)
        assert npr.count[0] >= 1
        for j in range(npr.count[0]):
            hb = npr.solution(0, j)
            o = shoot(model, nu, f, state_from_amplitudes(model, nu, hb), harmonic_balance=hb)
            assert o.hb_error < 0.003
    pr = R.planar(model, [0.9, 1.05], f)
    for i, bound in ((0, 2e-6), (1, 1.2e-4)):
        o = R.periodic_orbit(model, pr.nu[i], f, guess=pr.branch[i, 0])
        assert o.hb_error < bound and abs(o.amplitudes["B"]) > 1e-4


def test_pendulum_hb_against_its_exact_orbit():
    """The pendulum's third-order harmonic balance: within 1 % at small amplitude, the gap growing like A²."""
    pend = PendulumModel(radius=0.5, length=0.5 / 1.75)
    o = R.periodic_orbit(pend, 0.9, 0.005)
    assert o.amplitudes["A"] > 0 and o.hb_error < 1e-6  # measured 3.3e-7
    gaps = []
    for nu, f in ((1.002, 1e-4), (1.01, 5e-4)):
        o = R.periodic_orbit(pend, nu, f, guess="rotary")
        assert o.kind == "nonplanar"
        gaps.append((o.amplitudes["max_r"], o.hb_error))
    (r1, g1), (r2, g2) = gaps
    assert g1 < 0.006  # measured 3.3e-3 at |q| = 0.06
    assert 0.3 < (g2 / g1) / (r2 / r1) ** 2 < 3.0


# -- input checking --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call,message",
    [
        (lambda: R.planar(PAPER, 0.0, 0.01), r"nu must be .*> 0.*\(got 0\.0\)"),
        (lambda: R.planar(PAPER, np.array([1.0, -1.0]), 0.01), r"nu must be .*> 0.*\(got -1\.0 among 2 values\)"),
        (lambda: R.planar(PAPER, [[1.0]], 0.01), r"nu must be .*1-D array.*\(got shape \(1, 1\)\)"),
        (lambda: R.nonplanar(PAPER, -0.5, 0.01), r"nu must be .*> 0.*\(got -0\.5\)"),
        (lambda: R.backbone(PAPER, 0.1, kind="spiral"), r"kind must be one of 'planar', 'rotary' \(got 'spiral'\)"),
        (lambda: R.nonplanar(PAPER, 1.0, -0.01), r"forcing must be .*>= 0 \(got -0\.01\)"),
        (lambda: R.planar(PAPER, 1.0, -1e-3), r"forcing must be .*>= 0 \(got -0\.001\)"),
        (lambda: R.planar_curve(PAPER, -1e-3, [0.1]), r"forcing must be .*>= 0 \(got -0\.001\)"),
        (lambda: R.periodic_orbit(PAPER, 1.0, -0.01), r"forcing must be .*>= 0 \(got -0\.01\)"),
        (lambda: R.periodic_orbit(PAPER, -1.0, 0.01), r"nu must be .*> 0 \(got -1\.0\)"),
        (lambda: R.backbone(PAPER, -0.1), r"amplitude must be .*>= 0 \(got -0\.1\)"),
        (lambda: R.nonplanar(PAPER.replace(order=3), 1.0, 0.01, method="closed"), r"order p = 2 \(got order = 3\)"),
        (lambda: R.nonplanar(PAPER.replace(order=0), 1.0, 0.01), r"order must be an integer >= 1 \(got 0\)"),
        (lambda: R.spring_moments(0), r"order must be an integer >= 1 \(got 0\)"),
        (lambda: R.periodic_orbit(PAPER, 1.0, 0.01, guess="sideways"), r"guess must be one of .*\(got 'sideways'\)"),
        (lambda: R.planar(PAPER, 1.0, 0.01, max_amplitude=0.0), r"max_amplitude must be .*> 0 \(got 0\.0\)"),
    ],
)
def test_bad_input_names_the_parameter_its_value_and_range(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_nonplanar_rejects_order_below_one_even_for_a_duck_typed_model():
    class Fake:
        kind = "bauer"

    with pytest.raises(ValueError, match="model must be"):
        R.nonplanar(Fake(), 1.0, 0.01)
