"""The proof in the time domain: long simulations land in the regime that the
Floquet map predicts; slow sweeps show the hysteresis; the swirl follows the seed."""

import math

import numpy as np
import pytest

from sloshsim import BauerModel, Chirp, CylindricalTank, Harmonic, analog, reference
from sloshsim.continuation import BranchKind
from sloshsim.periodic import shoot
from sloshsim.regimes import MODULATION, PLANAR_RATIO, Motion, classify
from sloshsim.stability import floquet, regime_map

MODEL = BauerModel.from_tank(CylindricalTank(0.15, 0.3), C=1.8, gamma=0.005)
FORCING = (0.003, 0.01)
#: Long enough for the transients: they decay on 1/(γω) ≈ 32 periods, and an
#: out-of-plane seed of 1e-6 grows out of an unstable planar orbit in ~150.
PERIODS = 600
WINDOW = 30


@pytest.fixture(scope="module")
def rmap():
    return regime_map(MODEL, FORCING, np.linspace(0.9, 1.12, 221))


def _run(nu, f, initial="perturbed", periods=PERIODS, engine=reference):
    ex = Harmonic.from_ratio(MODEL, nu, f)
    kw = dict(rtol=1e-8, atol=1e-10) if engine is reference else {}
    return engine.simulate(MODEL, ex, periods * ex.period, initial=initial, **kw)


#: How far inside a band (in ν) the time-domain checks sit.
INSIDE = 0.01


def _test_points(rmap, i):
    """Points INSIDE from each regime change of every band at least 2·INSIDE wide
    (the grid's ends are not regime changes); the midpoint of narrower bands
    at least 0.008 wide, which are then only half their width inside."""
    pts = []
    lo_grid, hi_grid = float(rmap.nu[0]), float(rmap.nu[-1])
    for lo, hi, label in rmap.bands(i):
        if hi - lo >= 2 * INSIDE:
            if lo > lo_grid:
                pts.append((lo + INSIDE, label, hi - lo))
            if hi < hi_grid:
                pts.append((hi - INSIDE, label, hi - lo))
        elif hi - lo >= 0.008:
            pts.append((0.5 * (lo + hi), label, hi - lo))
    return pts


def _rotary_state(rmap, i, nu):
    """The state at t = 0 of the stable rotary orbit at ν: shot from the
    nearest stable point of the continued rotary branches."""
    best = None
    for b in rmap.branches[i]:
        if b.kind == BranchKind.PLANAR:
            continue
        k = np.flatnonzero(b.stable)
        j = k[np.argmin(np.abs(b.nu[k] - nu))]
        if best is None or abs(b.nu[j] - nu) < abs(best[0] - nu):
            best = (b.nu[j], b.states[j])
    orb = shoot(MODEL, nu, rmap.forcing[i], best[1], planar=False)
    assert orb.kind == "nonplanar" and floquet(MODEL, nu, rmap.forcing[i], orb).stable
    return orb.state0


@pytest.mark.slow
@pytest.mark.parametrize("i", [0, 1])
def test_long_simulations_land_in_the_predicted_regime(rmap, i):
    f = FORCING[i]
    pts = _test_points(rmap, i)
    labels = {p[1] for p in pts}
    assert {"planar", "erratic", "rotary"} <= labels
    if f == 0.01:
        # every band is wide enough for points 0.01 inside both its edges
        assert "planar+rotary" in labels and all(width >= 2 * INSIDE for _, _, width in pts)
    else:
        # the erratic and rotary bands are 0.0128 and 0.0137 wide: no point is
        # 0.01 inside both edges, so their midpoints (~0.0065 inside) are used
        narrow = {label for _, label, width in pts if width < 2 * INSIDE}
        assert {"erratic", "rotary"} <= narrow
    for nu, label, width in pts:
        if label == "planar+rotary":
            # both are attractors: each start stays on its own branch
            assert classify(_run(nu, f), periods=WINDOW).motion == Motion.PLANAR
            seed = _rotary_state(rmap, i, nu) + np.array([1e-4, 1e-4, 0.0, 0.0])
            c = classify(_run(nu, f, initial=seed, periods=300), periods=WINDOW)
            assert c.motion == Motion.ROTARY, (nu, c)
            continue
        c = classify(_run(nu, f), periods=WINDOW)
        expected = {"planar": Motion.PLANAR, "rotary": Motion.ROTARY, "erratic": Motion.ERRATIC}[label]
        assert c.motion == expected, (f, nu, label, width, c)


def test_swirl_direction_follows_the_seed(rmap):
    i = 1
    lo, hi, _ = next(b for b in rmap.bands(i) if b[2] == "rotary" and b[1] - b[0] > 0.02)
    nu = 0.5 * (lo + hi)
    for seed, sign in (("swirl+", 1), ("swirl-", -1)):
        c = classify(_run(nu, FORCING[i], initial=seed, periods=300), periods=WINDOW)
        assert c.motion == Motion.ROTARY and c.swirl == sign
    # from rest with a 1e-6 out-of-plane displacement the swirl grows out of the
    # unstable planar motion; the swirl is not preferred (docs/model.md §9): the
    # mirrored perturbation gives the mirrored swirl
    swirls = []
    for zeta0 in (reference.PERTURBATION, -reference.PERTURBATION):
        c = classify(_run(nu, FORCING[i], initial=[0.0, zeta0, 0.0, 0.0]), periods=WINDOW)
        assert c.motion == Motion.ROTARY
        swirls.append(c.swirl)
    assert swirls[0] == -swirls[1] != 0


def test_mujoco_analog_lands_in_the_predicted_rotary_regime(rmap):
    i = 1
    lo, hi, _ = next(b for b in rmap.bands(i) if b[2] == "rotary" and b[1] - b[0] > 0.02)
    nu = 0.5 * (lo + hi)
    tr = _run(nu, FORCING[i], initial="swirl-", periods=200, engine=analog)
    assert tr.engine == "mujoco"
    c = classify(tr, periods=WINDOW)
    assert c.motion == Motion.ROTARY and c.swirl == -1


@pytest.mark.slow
@pytest.mark.parametrize("label", ["erratic", "rotary"])
def test_mujoco_analog_from_rest_lands_in_the_predicted_regime(rmap, label):
    # the instability has to grow out of the 1e-6 seed in the analog too
    i = 1
    lo, hi, _ = next(b for b in rmap.bands(i) if b[2] == label and b[1] - b[0] > 0.02)
    tr = _run(0.5 * (lo + hi), FORCING[i], periods=PERIODS, engine=analog)
    assert tr.engine == "mujoco"
    assert classify(tr, periods=WINDOW).motion == Motion(label)


def _sweep(f, nu0, nu1, periods):
    w = MODEL.omega
    T_mean = 2 * math.pi / (0.5 * (nu0 + nu1) * w)
    ex = Chirp(f * MODEL.radius, nu0 * w, nu1 * w, periods * T_mean)
    return ex, reference.simulate(MODEL, ex, ex.sweep_time, rtol=1e-8, atol=1e-10)


def _at(ex, tr, nu, periods=5):
    """Classify the few periods before the chirp passes ν (few: the frequency drifts)."""
    t = (nu * MODEL.omega - ex.start_frequency) / ex.rate
    return classify(tr, periods=periods, period=2 * math.pi / (nu * MODEL.omega), end=t)


@pytest.mark.slow
def test_sweeps_show_hysteresis_where_both_branches_are_stable(rmap):
    i = 1
    f = FORCING[i]
    both = next(b for b in rmap.bands(i) if b[2] == "planar+rotary" and b[1] - b[0] > 0.02)
    nu_mid = 0.5 * (both[0] + both[1])
    # ~1e-4 in ν per period: slow against the 32-period damping time
    up_ex, up = _sweep(f, 0.97, 1.16, 1600)
    down_ex, down = _sweep(f, 1.16, 0.97, 1600)
    # the up-sweep enters the rotary band from below and keeps swirling across
    # the band where both are stable; the down-sweep arrives planar and stays so
    for nu in (both[0] + 0.01, nu_mid, both[1] - 0.01):
        c_up, c_down = _at(up_ex, up, nu), _at(down_ex, down, nu)
        assert c_up.motion == Motion.ROTARY, (nu, c_up)
        assert c_down.motion == Motion.PLANAR, (nu, c_down)
    # the up-sweep has jumped at the rotary fold (and its swirl has decayed,
    # ~30 periods per e-fold) well above it
    assert _at(up_ex, up, 1.15).motion == Motion.PLANAR


def test_classify_closed_forms():
    T = 2 * math.pi / (1.0 * MODEL.omega)
    t = np.linspace(0, 40 * T, 40 * 60 + 1)
    ex = Harmonic(0.001, MODEL.omega)
    w = MODEL.omega

    def traj(eta, zeta, de, dz):
        return reference.assemble(MODEL, ex, t, np.column_stack([eta, zeta, de, dz]))

    c = np.cos(w * t)
    s = np.sin(w * t)
    planar = classify(traj(0.1 * c, 1e-6 * c, -0.1 * w * s, -1e-6 * w * s))
    assert planar.motion == Motion.PLANAR and planar.swirl == 0 and planar.out_of_plane < PLANAR_RATIO
    # η = Y/a, ζ = X/a, Z up: q turning from η toward ζ turns from Y toward X, clockwise
    # seen from above (angular momentum about +Z ∝ ζ η̇ − η ζ̇ < 0)
    cw = classify(traj(0.1 * c, 0.05 * s, -0.1 * w * s, 0.05 * w * c))
    assert cw.motion == Motion.ROTARY and cw.swirl == 1 and cw.modulation < 1e-2
    assert cw.description == "rotary, clockwise seen from above"
    ccw = classify(traj(0.1 * c, -0.05 * s, -0.1 * w * s, -0.05 * w * c))
    assert ccw.motion == Motion.ROTARY and ccw.swirl == -1
    assert ccw.description == "rotary, counter-clockwise seen from above"
    assert planar.description == "planar"
    # a nodal diameter that turns slowly back and forth: the swirl reverses
    th = 0.8 * np.sin(0.05 * w * t)
    wander = classify(
        traj(0.1 * c * np.cos(th), 0.1 * c * np.sin(th), -0.1 * w * s * np.cos(th), -0.1 * w * s * np.sin(th))
    )
    assert wander.motion == Motion.ERRATIC
    # a modulated swirl of one sign (a torus): not T-periodic
    m = 1 + 0.3 * np.sin(0.07 * w * t)
    mod = classify(traj(0.1 * m * c, 0.05 * m * s, -0.1 * w * m * s, 0.05 * w * m * c))
    assert mod.motion == Motion.ERRATIC and mod.persistence == 1.0 and mod.modulation > MODULATION


def test_classify_bad_input():
    ex = Harmonic.from_ratio(MODEL, 1.0, 0.003)
    tr = reference.simulate(MODEL, ex, 5 * ex.period)
    with pytest.raises(ValueError, match="periods"):
        classify(tr, periods=20)
    with pytest.raises(ValueError, match="periods"):
        classify(tr, periods=1)
    with pytest.raises(ValueError, match="trajectory"):
        classify("run")
    with pytest.raises(ValueError, match="end"):
        classify(tr, periods=3, end=-1.0)
    ch = Chirp(0.001, 10.0, 11.0, 10.0)
    trc = reference.simulate(MODEL, ch, 10.0)
    with pytest.raises(ValueError, match="period must be given"):
        classify(trc, periods=3)
