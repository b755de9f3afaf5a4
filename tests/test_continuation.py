"""Continuation of exact periodic branches: the fast period map against the
foundation's variational equations, branch counts against harmonic balance,
event location, mirror symmetry of the swirl directions, failures."""

import numpy as np
import pytest

from sloshsim import BauerModel, CylindricalTank, Harmonic, dynamics, response
from sloshsim.continuation import (
    BranchEnd,
    BranchKind,
    ContinuationError,
    EventKind,
    PeriodMap,
    jacobian_batch,
    planar_branch,
    rotary_branches,
    to_physical,
    to_unit,
)
from sloshsim.periodic import shoot
from sloshsim.stability import floquet

MODEL = BauerModel.from_tank(CylindricalTank(0.15, 0.3), C=1.8, gamma=0.005)
F = 0.003


@pytest.fixture(scope="module")
def branches():
    pl = planar_branch(MODEL, F, (0.9, 1.1))
    return pl, rotary_branches(MODEL, pl)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_jacobian_batch_equals_dynamics_jacobian(order):
    m = MODEL.replace(order=order)
    rng = np.random.default_rng(order)
    S = rng.uniform(-0.5, 0.5, size=(20, 4)) * [1, 1, 10, 10]
    Fc = rng.normal(size=20)
    J = jacobian_batch(m, S, Fc)
    for i in range(20):
        np.testing.assert_allclose(J[i], dynamics.jacobian(m, S[i], Fc[i]), rtol=1e-13, atol=1e-12)


def test_period_map_matches_flow_with_monodromy():
    nu, f = 0.97, 0.01
    u0 = np.array([0.2, 0.1, -0.05, 0.15])
    mv = PeriodMap(MODEL, f)(u0, nu)
    ex = Harmonic.from_ratio(MODEL, nu, f)
    rtol, atol = 1e-12, 1e-14
    s1, Phi = dynamics.flow_with_monodromy(MODEL, ex, to_physical(MODEL, u0), 0.0, ex.period, rtol=rtol, atol=atol)
    end = to_physical(MODEL, mv.end)
    # the fixed-step map is within the adaptive run's own tolerance (measured 0.07 of it)
    assert np.all(np.abs(end - s1) / (atol + rtol * np.abs(s1)) < 0.5)
    D = np.diag([1, 1, MODEL.omega, MODEL.omega])
    # and its monodromy within 2e-12 of the adaptive one (measured 3.4e-13)
    np.testing.assert_allclose(D @ mv.monodromy @ np.linalg.inv(D), Phi, rtol=0, atol=2e-12 * np.abs(Phi).max())
    # ∂P/∂ν against central differences of the map, Richardson-extrapolated
    # (error O(h⁴) + roundoff/h ≈ 1e-12 at h = 4e-4); the test only, never in the inner loop
    pm = PeriodMap(MODEL, f)

    def central(h):
        return (pm(u0, nu + h, derivatives=False).end - pm(u0, nu - h, derivatives=False).end) / (2 * h)

    h = 4e-4
    fd = (4 * central(h / 2) - central(h)) / 3
    np.testing.assert_allclose(mv.dnu, fd, rtol=0, atol=2e-11 * np.abs(fd).max())  # measured 2.5e-12


def test_unit_state_conversion_round_trips():
    s = np.array([0.1, -0.2, 3.0, -4.0])
    np.testing.assert_allclose(to_physical(MODEL, to_unit(MODEL, s)), s)


#: chosen away from folds and pitchforks (harmonic balance moves them slightly)
COUNT_NU = np.array([0.92, 0.95, 0.97, 0.975, 0.99, 1.0, 1.05, 1.09])


def test_branch_count_matches_harmonic_balance(branches):
    pl, rot = branches
    hb = response.planar(MODEL, COUNT_NU, F)
    hbn = response.nonplanar(MODEL, COUNT_NU, F)
    plus = [b for b in rot if b.kind == BranchKind.ROTARY_POSITIVE]
    minus = [b for b in rot if b.kind == BranchKind.ROTARY_NEGATIVE]
    for i, nu in enumerate(COUNT_NU):
        assert pl.count_at(nu) == int(hb.count[i]), nu
        # harmonic balance reports one of each mirror pair; the continuation has both
        n_plus = sum(b.count_at(nu) for b in plus)
        assert n_plus == sum(b.count_at(nu) for b in minus) == int(hbn.count[i]), nu
    # and the counts are not trivial: 3 planar orbits between the folds, rotary ones above
    assert pl.count_at(0.97) == 3 and sum(b.count_at(1.0) for b in plus) >= 1


def test_branches_end_where_they_should(branches):
    pl, rot = branches
    assert pl.end == BranchEnd.RANGE and pl.nu[0] == 0.9 and pl.nu[-1] > 1.1
    kinds = [e.kind for e in pl.events]
    assert kinds.count(EventKind.FOLD) == 2 and kinds.count(EventKind.PITCHFORK) == 2
    pitch = sorted(e.nu for e in pl.events if e.kind == EventKind.PITCHFORK)
    assert len(rot) == 2
    for b in rot:
        # born at one pitchfork, back on the planar branch at the other
        assert b.end == BranchEnd.PLANAR
        assert {b.nu[0], b.nu[-1]} == set(pitch)


def test_swirl_directions_are_mirror_images(branches):
    _, rot = branches
    plus = next(b for b in rot if b.kind == BranchKind.ROTARY_POSITIVE)
    minus = next(b for b in rot if b.kind == BranchKind.ROTARY_NEGATIVE)
    assert len(plus) == len(minus)
    np.testing.assert_allclose(plus.nu, minus.nu, atol=1e-9)
    np.testing.assert_allclose(plus.states * [1, -1, 1, -1], minus.states, atol=1e-8)
    L = plus.states[1:-1, 0] * plus.states[1:-1, 3] - plus.states[1:-1, 1] * plus.states[1:-1, 2]
    assert np.all(plus.max_zeta[1:-1] > 0)
    assert np.mean(L) > 0


def test_pitchfork_located_to_1e10_in_nu(branches):
    pl, _ = branches
    for ev in (e for e in pl.events if e.kind == EventKind.PITCHFORK):
        signs = []
        for dn in (-1e-10, 1e-10):
            orb = shoot(MODEL, ev.nu + dn, F, ev.state0, planar=True)
            fl = floquet(MODEL, ev.nu + dn, F, orb)
            op = fl.monodromy[np.ix_([1, 3], [1, 3])]
            signs.append(np.sign(np.linalg.det(op - np.eye(2))))
        # the out-of-plane multiplier crosses +1 between ν* − 1e-10 and ν* + 1e-10 (it
        # still does at ±1e-11, where det(Φ_out − I) = ±3e-11 and ±4.5e-12)
        assert signs[0] != signs[1]


def _periodicity_residual(model, f, u, nu):
    """P(u; ν) − u (nondimensional) and Φ by the foundation's adaptive variational flow."""
    ex = Harmonic.from_ratio(model, nu, f)
    sT, Phi = dynamics.flow_with_monodromy(model, ex, to_physical(model, u), 0.0, ex.period, rtol=1e-12, atol=1e-14)
    return to_unit(model, sT) - u, Phi


def _nu_with_component_held(model, f, u_guess, nu_guess, k, free):
    """ν of the orbit on the branch with u_k held at u_guess[k].

    An independent parameterization of the branch (not arclength, not the
    period map under test): Newton on the periodicity residual in the other
    free components and ν, with the monodromy of ``dynamics.flow_with_monodromy``
    and ∂/∂ν by a central difference (test only).
    """
    u, nu = np.array(u_guess, dtype=float), float(nu_guess)
    others = [j for j in free if j != k]
    D = np.diag([1.0, 1.0, model.omega, model.omega])
    for _ in range(20):
        r, Phi = _periodicity_residual(model, f, u, nu)
        if np.max(np.abs(r[free])) < 1e-13:
            return nu
        dPu = np.linalg.inv(D) @ Phi @ D - np.eye(4)
        h = 1e-6
        dnu = (_periodicity_residual(model, f, u, nu + h)[0] - _periodicity_residual(model, f, u, nu - h)[0]) / (2 * h)
        J = np.column_stack([dPu[np.ix_(free, others)], dnu[free]])
        dx = np.linalg.solve(J, -r[free])
        u[others] += dx[:-1]
        nu += dx[-1]
    raise AssertionError("the held-component Newton did not converge")


def test_folds_located_to_1e10_in_nu(branches):
    # At a fold ν is extremal along the branch.  Parameterize the branch
    # independently by the state component that moves most through the fold,
    # solve for ν at that component's fold value and ±h, and take the vertex
    # of the parabola through the three: the exact fold ν (to O(h⁴) and the
    # solver's 1e-12).  Planar folds are the jumps of a sweep; the rotary fold
    # ends the hysteresis band.
    pl, rot = branches
    checked = 0
    for b in (pl, rot[0]):
        free = [0, 2] if b.kind == BranchKind.PLANAR else [0, 1, 2, 3]
        for e in (e for e in b.events if e.kind == EventKind.FOLD):
            du = to_unit(MODEL, b.states[e.index]) - to_unit(MODEL, b.states[e.index - 1])
            k = free[int(np.argmax(np.abs(du[free])))]
            h = 0.02 * abs(du[k])
            u = to_unit(MODEL, e.state0)
            nus = []
            for d in (-h, 0.0, h):
                g = u.copy()
                g[k] += d
                nus.append(_nu_with_component_held(MODEL, F, g, e.nu, k, free))
            lo, mid, hi = nus
            curv, slope = 0.5 * (hi + lo) - mid, 0.5 * (hi - lo)
            vertex = mid - slope * slope / (4 * curv)
            # an extremum (both neighbours on one side) at the located ν
            assert np.sign(lo - mid) == np.sign(hi - mid) != 0
            assert abs(vertex - e.nu) < 2e-11, (b.kind, e.nu, vertex - e.nu)  # measured ≤ 2.5e-12
            checked += 1
    assert checked == 4


def test_torus_points_located_to_1e10_in_nu(branches):
    # The Neimark–Sacker points of the rotary branch bound the erratic band
    # (below them no steady swirl is stable): independently shot orbits at
    # ν* ± 1e-10 have their complex multiplier pair on opposite sides of |μ| = 1
    # (|μ| − 1 = ±2e-9 and ±1e-9 there; still opposite at ±1e-11).
    _, rot = branches
    tori = [e for e in rot[0].events if e.kind == EventKind.TORUS]
    assert len(tori) == 2
    for ev in tori:
        side = []
        for dn in (-1e-10, 1e-10):
            orb = shoot(MODEL, ev.nu + dn, F, ev.state0, planar=False)
            mu = floquet(MODEL, ev.nu + dn, F, orb).multipliers
            cpx = mu[np.abs(mu.imag) > 1e-6]
            assert cpx.size >= 2
            side.append(np.sign(np.max(np.abs(cpx)) - 1.0))  # the pair that crosses
        assert side[0] == -side[1] != 0, ev.nu


def test_folds_have_a_unit_multiplier_and_extremal_nu(branches):
    pl, rot = branches
    folds = [(b, e) for b in [pl, *rot] for e in b.events if e.kind == EventKind.FOLD]
    assert len(folds) >= 3
    for b, e in folds:
        assert np.min(np.abs(e.multipliers - 1.0)) < 5e-14  # measured ≤ 8e-15
        # ν of the fold is an extremum of ν along the branch nearby
        i = e.index
        lo, hi = b.nu[max(i - 1, 0)], b.nu[min(i, len(b) - 1)]
        assert (e.nu >= max(lo, hi) - 1e-12) or (e.nu <= min(lo, hi) + 1e-12)


def test_multipliers_on_branches_are_those_of_the_adaptive_flow(branches):
    # The branch's multipliers and stability come from the fixed-step period map;
    # here the monodromy of each sampled point comes from the adaptive variational
    # flow (dynamics.flow_with_monodromy, DOP853 at rtol 1e-12), an independent
    # integration, and both stable and unstable points are sampled.
    pl, rot = branches
    seen = set()
    defect = 0.0
    for b in (pl, rot[0]):
        for k in range(3, len(b) - 3, max(1, len(b) // 12)):
            ex = Harmonic.from_ratio(MODEL, b.nu[k], F)
            end, Phi = dynamics.flow_with_monodromy(MODEL, ex, b.states[k], 0.0, ex.period, rtol=1e-12, atol=1e-14)
            # the branch point is a periodic orbit of the adaptive flow too
            defect = max(defect, np.max(np.abs(to_unit(MODEL, end) - to_unit(MODEL, b.states[k]))))
            mu = np.linalg.eigvals(Phi)
            mu_b = b.multipliers[k]
            # the same spectrum: each multiplier of one within 1e-11 of one of the other
            err = max(np.min(np.abs(mu_b - m)) for m in mu)
            assert err < 1e-11, (b.kind, b.nu[k], mu, mu_b)  # measured 1.5e-12
            stable = bool(np.max(np.abs(mu)) <= 1 + 1e-7)
            assert stable == bool(b.stable[k]), (b.kind, b.nu[k], mu)
            seen.add(stable)
    assert seen == {True, False}
    assert defect < 5e-11  # measured 8.9e-12 (the corrector stops at a residual of 1e-11)


def test_bad_input():
    with pytest.raises(ValueError, match="forcing"):
        planar_branch(MODEL, 0.0)
    with pytest.raises(ValueError, match="forcing"):
        planar_branch(MODEL, -0.01)
    with pytest.raises(ValueError, match="nu_range"):
        planar_branch(MODEL, F, (1.1, 0.9))
    with pytest.raises(ValueError, match="nu_range"):
        planar_branch(MODEL, F, (0.0, 1.0))
    with pytest.raises(ValueError, match="start"):
        planar_branch(MODEL, F, start="middle")
    with pytest.raises(ValueError, match="unknown continuation options"):
        planar_branch(MODEL, F, stepsize=0.1)
    with pytest.raises(ValueError, match="planar"):
        rotary_branches(MODEL, "not a branch")


def test_non_convergence_states_the_last_point():
    # too few points to cross the resonance: an error, never a truncated branch
    with pytest.raises(ContinuationError, match=r"last point reached ν = 0\.9") as info:
        planar_branch(MODEL, F, (0.9, 1.1), max_points=5)
    assert info.value.last_nu is not None and 0.9 < info.value.last_nu < 1.0
    assert info.value.last_state.shape == (4,)
    # a corrector that cannot converge (one Newton step, absurd tolerance)
    with pytest.raises(ContinuationError, match="last point reached|no periodic orbit"):
        planar_branch(MODEL, F, (0.9, 1.1), tol=1e-30, max_iter=1)


def test_branch_count_matches_harmonic_balance_at_larger_forcing():
    # y0/a = 0.01: two rotary orbits per swirl direction above the resonance
    # (the stable one and the unstable one returning to the planar branch).
    # Not near ν ≈ 0.86: there the exact lower fold (0.8644) and harmonic
    # balance's differ by more than the distance to it.
    f = 0.01
    pl = planar_branch(MODEL, f, (0.88, 1.15))
    rot = rotary_branches(MODEL, pl)
    nus = np.array([0.9, 0.95, 0.97, 1.0, 1.05, 1.09, 1.12])
    hb = response.planar(MODEL, nus, f)
    hbn = response.nonplanar(MODEL, nus, f)
    for i, nu in enumerate(nus):
        assert pl.count_at(nu) == int(hb.count[i]), nu
        for kind in (BranchKind.ROTARY_POSITIVE, BranchKind.ROTARY_NEGATIVE):
            assert sum(b.count_at(nu) for b in rot if b.kind == kind) == int(hbn.count[i]), nu
    assert int(hbn.count[4]) == 2
    # the middle branch folds back at ν ≈ 0.864, below the range's low end: the
    # branch must come back rather than stop there
    assert pl.end == BranchEnd.RANGE and pl.nu[-1] > 1.15
    folds = sorted(e.nu for e in pl.events if e.kind == EventKind.FOLD)
    assert len(folds) == 2 and folds[0] < 0.88 < folds[1] < 1.0


def test_undamped_branches_complete_by_harmonic_balance_seeds():
    # Without damping the in-phase and out-of-phase planar branches are
    # separate curves, and the stable swirl above resonance is born at no
    # pitchfork: it is found from a harmonic-balance seed.  Counts at chosen ν
    # must then match harmonic balance's, with both swirl directions.
    from sloshsim.continuation import continue_branches

    m = MODEL.replace(gamma=0.0)
    bs = continue_branches(m, F, (0.9, 1.1), r_max=0.55)
    planar = [b for b in bs if b.kind == BranchKind.PLANAR]
    assert len(planar) == 2
    nus = np.array([0.95, 0.99, 1.0, 1.02, 1.05, 1.08])
    hb = response.planar(m, nus, F)
    hbn = response.nonplanar(m, nus, F)
    for i, nu in enumerate(nus):
        assert sum(b.count_at(nu) for b in planar) == int(hb.count[i]), nu
        for kind in (BranchKind.ROTARY_POSITIVE, BranchKind.ROTARY_NEGATIVE):
            assert sum(b.count_at(nu) for b in bs if b.kind == kind) == int(hbn.count[i]), nu
    # the seeded swirl is the stable one above resonance
    seeded = [b for b in bs if b.kind == BranchKind.ROTARY_POSITIVE and b.stable.any()]
    assert seeded and any(lo < 1.0 < 1.05 < hi for b in seeded for lo, hi in b.stable_intervals())


def test_rotary_branch_that_rejoins_the_planar_branch_ends_at_its_pitchfork():
    # The default tank (C = ε1 tanh(2 ε1) = 1.84, γ = 0.01) at y0/a = 0.003: both swirl
    # branches run from one planar pitchfork to the other.  On the step that crosses
    # back through ζ = 0 the rotary branch's ν turns at the branch point, where the
    # bordered Jacobian is singular: that step must end the branch, not be searched
    # for a fold (which once raised "corrector failed while locating a special point").
    from sloshsim.continuation import continue_branches

    m = BauerModel.from_tank(CylindricalTank(0.15, 0.3), gamma=0.01)
    bs = continue_branches(m, 0.003, (0.9, 1.1))
    planar = [b for b in bs if b.kind == BranchKind.PLANAR]
    rotary = [b for b in bs if b.kind != BranchKind.PLANAR]
    assert len(planar) == 1 and len(rotary) == 2
    forks = sorted(e.nu for e in planar[0].events if e.kind == EventKind.PITCHFORK)
    assert len(forks) == 2
    for b in rotary:
        assert b.end == BranchEnd.PLANAR
        assert abs(b.nu[0] - forks[0]) < 1e-6  # born at the first pitchfork
        assert abs(b.nu[-1] - forks[1]) < 1e-3  # the step that crossed ζ = 0 ends near the second
        assert not any(e.kind == EventKind.FOLD for e in b.events)
        assert np.all(b.max_zeta[1:-1] > 0)


def test_locate_keeps_the_bracket_seen_on_the_branch_points():
    """A sign change between two branch points is located even when the point
    re-corrected at b's arclength (which differs from b by the corrector's
    tolerance) has the other sign: the bracket's ends are a and b themselves."""
    from sloshsim.continuation._continue import _DEFAULTS
    from sloshsim.continuation._tracer import _correct, _solve_fixed_nu, _Tracer

    tr = _Tracer(MODEL, F, planar=True, nu_range=(0.9, 1.1), label="test", **_DEFAULTS)
    res = _solve_fixed_nu(tr.system, np.array([0.01, 0.0, 0.95]), tol=tr.tol, max_iter=20)
    assert res is not None
    t0 = np.array([0.0, 0.0, 1.0])
    a = tr._point(res[0], res[1], res[2], t0)
    step = _correct(tr.system, a.x + 0.01 * a.t, a.t, a.x, 0.01, tol=tr.tol, max_iter=tr.max_iter)
    assert step is not None
    b = tr._point(step[0], step[1], step[2], a.t)
    sb = float(a.t @ (b.x - a.x))
    # the test function changes sign between a and b, but not between a and any
    # other point: the re-corrected point at sb has a's sign
    p = tr._locate_bracketed(a, b, lambda q: 1.0 if q is b else -1.0)
    s = float(a.t @ (p.x - a.x))
    assert 0.0 <= s <= sb
    assert sb - s < 1e-12 * (1.0 + sb)  # Brent's method closes on the sign change, at b
    # no sign change, no point
    assert tr._locate(a, b, lambda q: 1.0) is None
