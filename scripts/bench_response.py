"""Speed and accuracy of the harmonic-balance response (prints figures).

    PYTHONPATH=. python scripts/bench_response.py

Timings are the best of three runs of a curve of 1000 frequencies; the exit
status is 1 if a planar or undamped nonplanar curve takes longer than
BUDGET_S (wall-clock budgets are kept here, not in the tests, where a loaded
machine would make them flaky).  The accuracy tables compare harmonic balance
with the exact periodic orbit (shooting) for C = 1.8, α = 2/3 (chosen points,
every planar solution with |A| ≤ 0.2 on a grid of ν, the damped nonplanar
branch) and for the paper's pendulum.
"""

from __future__ import annotations

import time

import numpy as np

from sloshsim import BauerModel, CylindricalTank
from sloshsim import response as R
from sloshsim.pendulum import PendulumModel
from sloshsim.periodic import shoot, state_from_amplitudes

#: Longest a 1000-frequency planar or undamped nonplanar curve may take, s.
BUDGET_S = 0.5


def best_of(fn, n=3):
    best = np.inf
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _frequency_error(model, nu, f, orbit):
    """(|ν_HB(A_exact)/ν − 1|, S = |d ln R/d ln ν|) of a planar orbit on the undamped HB curve."""
    A = orbit.amplitudes["A"]
    col = 0 if A > 0 else 1
    c = R.planar_curve(model, f, [abs(A)])
    h = 1e-6 * abs(A)
    d = R.planar_curve(model, f, [abs(A) - h, abs(A) + h])
    S = abs(np.log((abs(A) + h) / (abs(A) - h)) / np.log(d.nu[1, col] / d.nu[0, col]))
    return abs(c.nu[0, col] / nu - 1.0), S


def forcing_for(model, nu, A):
    """f that puts the undamped in-phase harmonic-balance amplitude at A (eq. 2.17 solved for f, p = 2)."""
    return A * (1 + 0.75 * model.alpha * A * A) / nu**2 - A - 0.5 * model.C**2 * A**3


def main(argv=None) -> int:
    model = BauerModel(radius=0.5, omega=6.0, C=1.8, alpha=2.0 / 3.0)
    nu = np.linspace(0.5, 1.5, 1000)
    f = 0.005
    # (name, function, held to BUDGET_S)
    rows = [
        ("planar, undamped, p=2", lambda: R.planar(model, nu, f), True),
        ("planar, damped g=0.01, p=2", lambda: R.planar(model.replace(gamma=0.01), nu, f), False),
        ("planar, damped g=0.01, p=3", lambda: R.planar(model.replace(gamma=0.01, order=3), nu, f), True),
        ("planar, undamped, p=3", lambda: R.planar(model.replace(order=3), nu, f), False),
        (
            "planar curve nu(R), damped",
            lambda: R.planar_curve(model.replace(gamma=0.01), f, np.linspace(0, 0.9, 1000)),
            False,
        ),
        ("planar folds, damped", lambda: R.planar_folds(model.replace(gamma=0.01), 0.01), False),
        ("nonplanar, undamped, p=2 closed", lambda: R.nonplanar(model, nu, f), True),
        ("nonplanar, undamped, p=2 numeric", lambda: R.nonplanar(model, nu, f, method="numeric"), False),
        ("nonplanar, undamped, p=3 numeric", lambda: R.nonplanar(model.replace(order=3), nu, f), True),
        ("nonplanar, damped g=0.005, p=2", lambda: R.nonplanar(model.replace(gamma=0.005), nu, f), False),
        (
            "backbones (1000 amplitudes)",
            lambda: (R.backbone(model, nu - 0.5, "planar"), R.backbone(model, nu - 0.5, "rotary")),
            False,
        ),
    ]
    print(f"harmonic balance, 1000 frequencies (best of 3; * = budget {BUDGET_S * 1e3:.0f} ms)")
    over_budget = []
    for name, fn, budget in rows:
        t = best_of(fn)
        print(f"  {name:36s} {t * 1e3:8.1f} ms{' *' if budget else ''}")
        if budget and t > BUDGET_S:
            over_budget.append(name)
    t = best_of(lambda: R.periodic_orbit(model, 0.9, 0.01), n=3)
    print(f"  {'one exact planar orbit (shooting)':36s} {t * 1e3:8.1f} ms")
    t = best_of(lambda: R.periodic_orbit(model, 1.01, 0.001, guess="rotary"), n=3)
    print(f"  {'one exact rotary orbit (shooting)':36s} {t * 1e3:8.1f} ms")

    print("\nplanar folds (jump points), C = 1.8, alpha = 2/3")
    for g, ff in ((0.0, 0.01), (0.01, 0.01), (0.02, 0.01), (0.0, 0.003)):
        folds = R.planar_folds(model.replace(gamma=g), ff)
        text = "; ".join(f"{fo.kind} nu = {fo.nu:.6f}, R = {fo.amplitude:.6f}" for fo in folds) or "none"
        print(f"  gamma = {g:4.2f}, f = {ff:6.4f}: {text}")

    print("\nharmonic balance vs exact periodic orbit, C = 1.8, alpha = 2/3 (hb_error = |X_hb - X| / |X|)")
    print("  planar: nu_err = HB frequency error at the exact amplitude, S = |d ln R / d ln nu| of the HB curve")
    print("  c = nu_err / A^4, the constant of the gap law (docs/harmonic_balance.md §6)")
    print(
        f"  {'kind':12s} {'nu':>6s} {'f':>7s} {'|A| exact':>10s} {'max r':>7s} {'hb_error':>10s} {'nu_err':>9s} "
        f"{'S':>6s} {'c':>5s}"
    )
    f18 = forcing_for(model, 0.9, 0.18)  # harmonic balance's |A| = 0.18 at nu = 0.9
    cases = [
        ("in-phase", 0.8, 0.01),
        ("in-phase", 0.9, 0.01),
        ("in-phase", 0.95, 0.01),
        ("in-phase", 0.9, f18),
        ("in-phase", 0.98, 0.003),
        ("out-of-phase", 1.1, 0.01),
        ("out-of-phase", 1.02, 0.005),
        ("middle", 0.98, 0.001),
        ("out-of-phase", 0.95, 0.01),
        ("out-of-phase", 0.9, 0.01),
        ("out-of-phase", 0.8, 0.01),
    ]
    for guess, n, ff in cases:
        o = R.periodic_orbit(model, n, ff, guess=guess)
        nu_err, S = _frequency_error(model, n, ff, o)
        print(
            f"  {guess:12s} {n:6.3f} {ff:7.4f} {abs(o.amplitudes['A']):10.4f} {o.amplitudes['max_r']:7.4f} "
            f"{o.hb_error:10.2e} {nu_err:9.2e} {S:6.1f} {nu_err / o.amplitudes['A'] ** 4:5.2f}"
        )
    print(
        f"  {'nonplanar':12s} {'nu':>6s} {'f':>7s} {'|A| exact':>10s} {'max r':>7s} {'hb_error':>10s} "
        f"{'E/|A| (1 = circle)':>19s}"
    )
    rotary_worst = 0.0
    for n, ff in (
        (0.98, 0.001),
        (1.0, 0.0005),
        (1.01, 0.001),
        (1.02, 0.002),
        (1.03, 0.002),
        (1.05, 0.005),
        (1.1, 0.005),
    ):
        npr = R.nonplanar(model, n, ff)
        for j in range(npr.count[0]):
            hb = npr.solution(0, j)
            o = shoot(model, n, ff, state_from_amplitudes(model, n, hb), harmonic_balance=hb)
            ratio = hb["E"] / abs(hb["A"])
            # nearly circular: rotary; E ≫ |A|: a nearly planar motion across the excitation
            kind = "rotary" if 0.5 < ratio < 2.0 else "across"
            if kind == "rotary":
                rotary_worst = max(rotary_worst, o.hb_error)
            print(
                f"  {kind:12s} {n:6.3f} {ff:7.4f} {abs(o.amplitudes['A']):10.4f} {o.amplitudes['max_r']:7.4f} "
                f"{o.hb_error:10.2e} {ratio:19.2f}"
            )
    print(f"  largest hb_error of the rotary solutions above: {rotary_worst:.2e}")

    damped = model.replace(gamma=0.005)
    print("\ndamped nonplanar branch, gamma = 0.005, f = 0.005: harmonic balance vs exact orbit")
    print(f"  {'nu':>6s} {'max r':>7s} {'hb_error':>10s}")
    for n in (0.93, 0.96, 0.98, 1.0, 1.01, 1.015, 1.02):
        npr = R.nonplanar(damped, n, 0.005)
        for j in range(npr.count[0]):
            hb = npr.solution(0, j)
            o = shoot(damped, n, 0.005, state_from_amplitudes(damped, n, hb), harmonic_balance=hb)
            print(f"  {n:6.3f} {o.amplitudes['max_r']:7.4f} {o.hb_error:10.2e}")

    print("\nplanar branches with |A| <= 0.2, nu = 0.90 ... 1.10 step 0.01: where harmonic balance is off by > 1 %")
    for ff in (0.01, 0.003, 0.001):
        n_pts, worst, over = 0, 0.0, []
        for n in np.round(np.arange(0.90, 1.101, 0.01), 3):
            pr = R.planar(model, n, ff)
            for j in np.flatnonzero(np.isfinite(pr.A[0]) & (np.abs(pr.A[0]) <= 0.2)):
                hb = {"A": float(pr.A[0, j])}
                o = shoot(model, n, ff, state_from_amplitudes(model, n, hb), planar=True, harmonic_balance=hb)
                n_pts += 1
                worst = max(worst, o.hb_error)
                if o.hb_error > 0.01:
                    _, S = _frequency_error(model, n, ff, o)
                    over.append(f"{pr.branch[0, j]} nu={n:.2f} |A|={abs(pr.A[0, j]):.3f} {o.hb_error:.2e} (S={S:.0f})")
        print(
            f"  f = {ff:6.4f}: {n_pts:2d} solutions, largest hb_error {worst:.2e}; > 1 %: {'; '.join(over) or 'none'}"
        )

    tank = CylindricalTank(radius=0.5, fill_height=0.5)
    pend = PendulumModel.from_bauer(BauerModel.from_tank(tank))
    print(f"\nspherical pendulum a/L = {pend.ratio:.3f}: third-order harmonic balance vs exact orbit")
    print(f"  {'kind':10s} {'nu':>6s} {'f':>7s} {'|A| exact':>10s} {'max r':>7s} {'hb_error':>10s}")
    for guess, n, ff in (
        ("in-phase", 0.9, 0.005),
        ("rotary", 1.002, 1e-4),
        ("rotary", 1.01, 5e-4),
        ("rotary", 1.03, 2e-3),
    ):
        o = R.periodic_orbit(pend, n, ff, guess=guess)
        print(
            f"  {guess:10s} {n:6.3f} {ff:7.4f} {abs(o.amplitudes['A']):10.4f} {o.amplitudes['max_r']:7.4f} "
            f"{o.hb_error:10.2e}"
        )

    from sloshsim import analog
    from sloshsim.excitation import Harmonic
    from sloshsim.pendulum import simulate_reference

    pend = pend.replace(gamma=0.01)
    exc = Harmonic.from_ratio(pend, 0.97, 0.01)
    T = 20 * pend.natural_period
    s0 = [0.05, 0.02, 0.0, 0.1]
    t0 = time.perf_counter()
    ref = simulate_reference(pend, exc, T, initial=s0, rtol=1e-12, atol=1e-14)
    t_ref = time.perf_counter() - t0
    print(f"\npendulum engines, 20 forcing periods, gamma = 0.01 (reference {t_ref * 1e3:.0f} ms)")
    for spp in (100, 200, 400, 800):
        t0 = time.perf_counter()
        mj = analog.simulate(pend, exc, T, initial=s0, steps_per_period=spp)
        dt = time.perf_counter() - t0
        err = np.max(np.abs(mj.state - ref.state) / np.max(np.abs(ref.state), axis=0))
        print(f"  MuJoCo RK4 {spp:4d} steps/period: max relative state difference {err:.2e}  ({dt * 1e3:.0f} ms)")

    if over_budget:
        print(f"\nover the {BUDGET_S:g} s budget: {', '.join(over_budget)}")
        return 1
    print(f"\nevery budgeted curve within {BUDGET_S:g} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
