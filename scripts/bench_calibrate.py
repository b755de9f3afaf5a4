"""What the calibration fits recover from the sample files, how long they take, and how honest their intervals are.

    python scripts/bench_calibrate.py                 # the sample files (about a minute)
    python scripts/bench_calibrate.py --ablations     # plus each method choice against its alternative
    python scripts/bench_calibrate.py --coverage 12   # plus interval coverage over fresh noise (minutes)
    python scripts/bench_calibrate.py --global        # plus the global stage against one local fit, bad starts
    python scripts/bench_calibrate.py --record-coverage 40  # plus record intervals under correlated noise
    python scripts/bench_calibrate.py --response-rig-coverage 40  # only lab response points of a drag truth

Prints, for each fit of examples/points.csv and examples/record.csv (synthetic, truth in
their headers): every parameter against the truth with its 95 % interval and the
error in half-widths z = (fit − truth) / half-width (|z| <= 1 inside), and the wall time.
With --coverage N, N fresh noise realizations of the response points (from one set of
exact orbits) and of the free decay are fitted and the fraction of truths outside
the intervals is printed (95 % intervals: about 5 % expected).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import sloshsim  # noqa: E402
from sloshsim import calibrate, stability  # noqa: E402
from sloshsim.calibrate import _hb  # noqa: E402

sys.path.insert(0, str(ROOT / "scripts"))
from make_calibration_samples import TANK, TRUTH  # noqa: E402

MODEL = sloshsim.BauerModel.from_tank(TANK, **TRUTH)


def show(title, res, elapsed, truth=MODEL):
    print(f"\n{title}  ({elapsed:.1f} s, {res.nfev} model evaluations)")
    for k in res.names:
        lo, hi = res.intervals[k]
        t = getattr(truth, k, None) if k in ("alpha", "C", "gamma", "omega") else None
        z = "" if t is None else f"   truth {t:.6g}   z = {(res.params[k] - t) / res.half_width(k):+.2f}"
        print(f"  {k:<13s} {res.params[k]:.6g}  [{lo:.6g}, {hi:.6g}]{z}")
    print(f"  relative RMS {res.relative_rms:.4g}")


def timed(fn, *a, **kw):
    t0 = time.perf_counter()
    res = fn(*a, **kw)
    return res, time.perf_counter() - t0


def edges_against_floquet():
    m = sloshsim.BauerModel.from_tank(TANK, alpha=2 / 3, gamma=0.005, C=1.8)
    print("\nregime edges: harmonic balance + slow-flow stability against Floquet (C = 1.8, α = 2/3, γ = 0.005)")
    for f in (0.003, 0.005):
        t0 = time.perf_counter()
        rm = stability.regime_map(m, [f], np.linspace(0.95, 1.04, 10))
        t_exact = time.perf_counter() - t0
        nus = np.arange(0.955, 1.035, 0.0001)
        t0 = time.perf_counter()
        pm, rmg = _hb.margins(_hb.solutions(m, f, nus))
        t_hb = time.perf_counter() - t0
        lab = [_hb.label(a, b) for a, b in zip(pm, rmg)]
        hb = [(0.5 * (nus[i - 1] + nus[i]), lab[i - 1], lab[i]) for i in range(1, len(nus)) if lab[i] != lab[i - 1]]
        print(f"  y0/a = {f}: Floquet {t_exact:.1f} s, slow flow {t_hb:.2f} s for {len(nus)} frequencies")
        for e in rm.edges[0]:
            near = min(hb, key=lambda h: abs(h[0] - e.nu) + 10 * ((h[1], h[2]) != (e.below, e.above)))
            same = (near[1], near[2]) == (e.below, e.above)
            print(
                f"    {e.below:>13s} -> {e.above:<13s} Floquet {e.nu:.5f}  slow flow {near[0]:.5f}  "
                f"Δν {near[0] - e.nu:+.1e}" + ("" if same else "  (labels differ)")
            )


def coverage(n: int):
    response_coverage(n)
    backbone_coverage(n)


def response_coverage(n: int):
    """Response fits (α, C, γ) to n realizations of 3 % noise on one set of exact orbits."""
    print(f"\ninterval coverage over {n} noise realizations")
    NU = np.round(
        np.concatenate([np.linspace(0.86, 0.95, 4), np.arange(0.965, 1.03, 0.007), np.linspace(1.05, 1.2, 4)]), 4
    )
    truth = sloshsim.BauerModel.from_tank(TANK, alpha=0.55, C=2.0, gamma=0.008)
    clean = calibrate.synthetic_points(truth, [0.004, 0.008], NU, tank=TANK, noise=0.0)
    z = []
    t0 = time.perf_counter()
    for seed in range(n):
        rng = np.random.default_rng(1000 + seed)
        p = dict(clean)
        for col in ("wave_m", "wave_cross_m"):
            p[col] = clean[col] * (1 + 0.03 * rng.standard_normal(len(clean[col])))
        res = calibrate.fit_response(p, TANK, check=False)
        z.append([(res.params[k] - getattr(truth, k)) / res.half_width(k) for k in ("alpha", "C", "gamma")])
    z = np.array(z)
    print(
        f"  response points (3 % noise, {len(NU) * 2} points, {time.perf_counter() - t0:.0f} s): rms z "
        f"{np.sqrt(np.mean(z**2, 0)).round(2)} (0.51 expected), outside {np.sum(np.abs(z) > 1, 0)} of {n} "
        f"for alpha, C, gamma; the truth inside {int(np.sum(np.abs(z) <= 1))} of {z.size} intervals "
        f"({100 * np.mean(np.abs(z) <= 1):.1f} %)"
    )


#: The rig's response points (tests/test_calibrate_rig_response.py): a truth with drag, two levels,
#: the lower one without a fold, the upper one bistable over 0.952-0.961, dense there.
RIG_TRUTH = {"alpha": 0.55, "C": 2.0, "gamma": 0.004, "drag": 0.1}
RIG_FORCING = [0.003, 0.008]
RIG_NU = [0.88, 0.92, 0.94, 0.95, 0.954, 0.958, 0.962, 0.966, 0.97, 0.98, 1.0, 1.04, 1.1]
RIG_NOISE, RIG_JITTER = 0.03, 5e-4


def rig_points(clean, rng):
    """One lab's measurement of the exact orbits ``clean``: 3 % amplitude noise, 5e-4 frequency jitter, planar only."""
    keep = np.asarray(clean["regime"]) == "planar"
    p = {k: np.asarray(v)[keep] for k, v in clean.items() if k not in ("regime", "wave_cross_m")}
    k = len(p["y0_m"])
    p["wave_m"] = p["wave_m"] * (1 + RIG_NOISE * rng.standard_normal(k))
    p["frequency_hz"] = p["frequency_hz"] * (1 + RIG_JITTER * rng.standard_normal(k))
    return p


def response_rig_coverage(n: int, first: int = 0):
    """Response fits (α, C, γ, δ) from the tank's default start to n lab measurements of a drag truth."""
    truth = sloshsim.BauerModel.from_tank(TANK, **RIG_TRUTH)
    t0 = time.perf_counter()
    clean = calibrate.synthetic_points(truth, RIG_FORCING, RIG_NU, tank=TANK, noise=0.0, branches="all")
    print(f"\nresponse rig coverage over {n} sets ({time.perf_counter() - t0:.0f} s for the exact orbits)")
    names = ("alpha", "C", "gamma", "drag")
    z = []
    t0 = time.perf_counter()
    for seed in range(first, first + n):
        p = rig_points(clean, np.random.default_rng(2000 + seed))
        res = calibrate.fit_response(p, TANK, fit=names, check=False)
        z.append([(res.params[k] - getattr(truth, k)) / res.half_width(k) for k in names])
        print(f"  seed {seed}: z {np.round(z[-1], 2)}", flush=True)
    z = np.array(z)
    print(
        f"  rig response points ({len(p['y0_m'])} planar points, {time.perf_counter() - t0:.0f} s): rms z "
        f"{np.sqrt(np.mean(z**2, 0)).round(2)} (0.51 expected), outside {np.sum(np.abs(z) > 1, 0)} of {n} "
        f"for alpha, C, gamma, drag; the truth inside {int(np.sum(np.abs(z) <= 1))} of {z.size} intervals "
        f"({100 * np.mean(np.abs(z) <= 1):.1f} %)"
    )


def backbone_coverage(n: int):
    """Backbones of n MuJoCo decays with fresh noise, from the wave and from the force.

    The seeds differ only in their noise, so the decay is simulated once and each seed adds
    the noise :func:`calibrate.synthetic_record` would (the same generator, sizes and order:
    the displacement's, the force's, the wave's; bit-identical records).
    """
    bb = sloshsim.BauerModel.from_tank(TANK, alpha=0.55, C=2.0, gamma=0.004)
    move = calibrate.ResonantMove(0.006, bb.omega * 0.96, cycles=6, start=0.5)
    clean = calibrate.synthetic_record(
        bb,
        move,
        36.0,
        tank=TANK,
        rate=100.0,
        wave_offset=1e-3,
        force_offset=0.2,
        displacement_noise=0.0,
        force_noise=0.0,
        wave_noise=0.0,
    )

    def noisy(seed: int) -> dict:
        rng = np.random.default_rng(seed)
        size = clean["t_s"].size
        rec = dict(clean)
        for column, sigma in (("y_m", 2e-5), ("force_N", 0.01), ("wave_m", 2e-4)):
            rec[column] = clean[column] + sigma * rng.standard_normal(size)
        return rec

    for signal in ("wave", "force"):
        z, zg = [], []
        t0 = time.perf_counter()
        for seed in range(n):
            res = calibrate.fit_backbone(noisy(seed), TANK, signal=signal, start={"C": 2.0})
            z.append([(res.params[k] - getattr(bb, k)) / res.half_width(k) for k in ("omega", "alpha", "gamma")])
            lo, hi = res.damping_slope_interval
            zg.append(2 * res.damping_slope / (hi - lo))
        z, zg = np.array(z), np.array(zg)
        print(
            f"  backbone from the {signal} ({time.perf_counter() - t0:.0f} s): rms z "
            f"{np.sqrt(np.mean(z**2, 0)).round(2)}, mean z {z.mean(0).round(2)}, outside "
            f"{np.sum(np.abs(z) > 1, 0)} of {n} for omega, alpha, gamma; truth inside "
            f"{int(np.sum(np.abs(z) <= 1))} of {z.size}; damping slope over its half-width: mean "
            f"{zg.mean():+.2f}, rms {np.sqrt(np.mean(zg**2)):.2f}, amplitude-dependent {int(np.sum(np.abs(zg) > 1))} "
            f"of {n}",
            flush=True,
        )


def ablations():
    """The choices docs/calibration.md defends, each against its alternative."""
    from scipy.interpolate import make_smoothing_spline

    from sloshsim.calibrate import _segments
    from sloshsim.calibrate._record import tank_acceleration

    print("\nablations")
    truth = sloshsim.BauerModel.from_tank(TANK, alpha=0.55, C=2.0, gamma=0.008)
    # (a) the smoothing spline: FITPACK quintic at s = n sigma^2 against scipy's cubic with GCV.
    move = calibrate.ResonantMove(0.002, truth.omega * 0.98, cycles=5, start=0.5)
    t = np.arange(0.0, 25.0, 0.01)
    y = move.displacement(t) + 2e-5 * np.random.default_rng(1).standard_normal(t.size)
    acc = move.acceleration(t)
    quintic = tank_acceleration(t, y)
    cubic_acc = make_smoothing_spline(t, y).derivative(2)
    for name, a, ex in (
        ("quintic, s = n sigma^2", quintic.acceleration(t), quintic.excitation(20.0)),
        ("cubic, GCV", cubic_acc(t), sloshsim.Prescribed(lambda tt: float(cubic_acc(tt)), max_frequency=20.0)),
    ):
        t0 = time.perf_counter()
        sloshsim.reference.simulate(truth, ex, float(t[-1]), initial="rest", t_eval=t)
        print(
            f"  (a) {name}: acceleration error RMS {np.sqrt(np.mean((a - acc) ** 2)):.2g} m/s^2 (peak "
            f"{np.max(np.abs(acc)):.2g}), one 25 s run at rtol 1e-10 {time.perf_counter() - t0:.2f} s"
        )
    # (b) rest before the record: the spline's free start.
    for pad in (0.0, 3 * truth.natural_period):
        m = tank_acceleration(t, y, rest_before=pad)
        e = m.acceleration(t) - acc
        print(
            f"  (b) rest_before {pad:.2f} s: acceleration error RMS over the 0.5 s before the shake "
            f"{np.sqrt(np.mean(e[t < move.start] ** 2)) / np.max(np.abs(acc)):.2%} of the peak"
        )
    # (c) the displacement-noise bootstrap, 20 µm on a 2 mm shake, fit of gamma and omega after the move.
    for seed in range(2):
        rec = calibrate.synthetic_record(
            truth,
            move,
            20.0,
            tank=TANK,
            force_noise=0.02,
            displacement_noise=2e-5,
            force_offset=0.3,
            seed=seed,
            streams=("force",),
        )
        for samples in (0, 24):
            res = calibrate.fit_record(
                rec,
                truth,
                tank=TANK,
                fit=("gamma", "omega"),
                window=(move.end, 20.0),
                start={"gamma": 0.012, "omega": truth.omega * 1.01},
                input_samples=samples,
            )
            g, w = res.intervals["gamma"], res.intervals["omega"]
            print(
                f"  (c) seed {seed}, bootstrap {samples:2d}: gamma {res.params['gamma']:.6f} [{g[0]:.6f}, "
                f"{g[1]:.6f}], omega {res.params['omega']:.5f} [{w[0]:.5f}, {w[1]:.5f}] (truth 0.008, "
                f"{truth.omega:.5f})"
            )
    # (d) harmonic balance against exact free orbits for the backbone, and (e) the local fits' harmonics.
    bb = truth.replace(gamma=0.004)
    big = calibrate.ResonantMove(0.006, bb.omega * 0.96, cycles=6, start=0.5)
    dec = calibrate.synthetic_record(bb, big, 36.0, tank=TANK, rate=100.0, wave_offset=1e-3, force_offset=0.2, seed=1)
    for method in ("harmonic-balance", "exact"):
        res = calibrate.fit_backbone(dec, TANK, start={"C": 2.0}, method=method)
        lo, hi = res.intervals["alpha"]
        print(
            f"  (d) backbone by {method}: alpha {res.params['alpha']:.4f} [{lo:.4f}, {hi:.4f}] (truth 0.55), "
            f"harmonic balance {100 * res.hb_error:.2f} % off the exact orbits at A <= "
            f"{res.measured.amplitude.max():.2f}"
        )
    saved = _segments._FORCE_HARMONICS
    try:
        for harmonics in ((1, 3), (1, 3, 5), (1, 3, 5, 7, 9)):
            _segments._FORCE_HARMONICS = harmonics
            z = []
            for seed in range(6):
                dec = calibrate.synthetic_record(
                    bb, big, 36.0, tank=TANK, rate=100.0, wave_offset=1e-3, force_offset=0.2, seed=seed
                )
                res = calibrate.fit_backbone(dec, TANK, signal="force", start={"C": 2.0})
                z.append((res.params["omega"] - bb.omega) / res.half_width("omega"))
            print(
                f"  (e) local fits with harmonics {harmonics}: omega from the force, z = "
                f"{' '.join(f'{v:+.2f}' for v in z)} (RMS {np.sqrt(np.mean(np.square(z))):.2f})"
            )
    finally:
        _segments._FORCE_HARMONICS = saved


def global_stage():
    """The global stage against one local fit, from the default start and from bad ones."""
    rec = ROOT / "examples" / "record.csv"
    four = ("gamma", "omega", "alpha", "C")
    print("\nglobal stage: the sample record's suggested 4-parameter fit (target: brackets the truth, <= 10 s)")
    for search in (False, True):
        res, dt = timed(calibrate.fit_record, rec, TANK, fit=four, search=search)
        inside = all(res.intervals[k][0] <= getattr(MODEL, k) <= res.intervals[k][1] for k in four)
        print(
            f"  search={search!s:<5s} {dt:5.1f} s  "
            + "  ".join(f"{k} {res.params[k]:.5g}" for k in four)
            + f"  cost {0.5 * float(res.residuals @ res.residuals):.5g}  truth inside all: {inside}"
        )
        for a in res.alternatives:
            print(
                f"      another optimum: cost {a.cost:.4g} (+{a.delta:.3g} s²), close {a.close}: "
                + ", ".join(f"{k} {a.params[k]:.4g}" for k in four)
            )
    print("  from bad starts (record):")
    for start in (
        {"gamma": 0.05},
        {"gamma": 0.001, "omega": 10.6},
        {"alpha": 0.0, "C": 1.2},
        {"alpha": 1.6, "C": 2.6, "omega": 11.4},
    ):
        for search in (False, True):
            try:
                res, dt = timed(calibrate.fit_record, rec, TANK, fit=four, start=start, search=search)
                out = (
                    "  ".join(f"{k} {res.params[k]:.5g}" for k in four)
                    + f"  cost {0.5 * float(res.residuals @ res.residuals):.5g}"
                )
            except ValueError as exc:
                dt, out = 0.0, f"failed: {exc}"
            print(f"    {str(start):<42s} search={search!s:<5s} {dt:5.1f} s  {out}")


def record_coverage(n: int):
    """Coverage of record-fit intervals over n records with noise correlated over 0.1 s (20 samples)."""
    truth = sloshsim.BauerModel.from_tank(TANK, C=2.0, alpha=0.55, gamma=0.006)
    move = calibrate.ResonantMove(0.003, truth.omega * 0.97, cycles=5, start=0.5)
    start = {"gamma": 0.008, "omega": truth.omega * 1.01}
    values = {"gamma": truth.gamma, "omega": truth.omega, "force_offset": 0.25, "wave_offset": 1.5e-3}
    kinds = {"correlated (default)": {}, "independent-noise s²(JᵀJ)⁻¹": {"correlated_noise": False, "input_samples": 0}}
    hits = {k: dict.fromkeys(values, 0) for k in kinds}
    z2 = {k: dict.fromkeys(values, 0.0) for k in kinds}
    t0 = time.perf_counter()
    for seed in range(n):
        data = calibrate.synthetic_record(
            truth,
            move,
            14.0,
            tank=TANK,
            rate=200.0,
            displacement_noise=5e-6,
            force_noise=0.02,
            wave_noise=3e-4,
            force_offset=0.25,
            wave_offset=1.5e-3,
            noise_correlation=0.1,
            seed=seed,
            engine="reference",
        )
        for kind, extra in kinds.items():
            res = calibrate.fit_record(
                data,
                truth,
                tank=TANK,
                fit=("gamma", "omega"),
                start=start,
                window=(move.end, 14.0),
                search=False,
                **extra,
            )
            for k, val in values.items():
                lo, hi = res.intervals[k]
                hits[kind][k] += lo <= val <= hi
                z2[kind][k] += ((res.params[k] - val) / res.half_width(k)) ** 2
    print(
        f"\nrecord intervals over {n} records, noise correlated over 0.1 s at 200 Hz ({time.perf_counter() - t0:.0f} s):"
    )
    for kind in kinds:
        total = sum(hits[kind].values())
        print(f"  {kind}: truth inside {total} of {n * len(values)} ({100 * total / (n * len(values)):.1f} %)")
        for k in values:
            print(f"    {k:<13s} {hits[kind][k]:3d} of {n}, RMS z {np.sqrt(z2[kind][k] / n):.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--coverage", type=int, default=0, metavar="N", help="also N noise realizations (default 0)")
    ap.add_argument("--ablations", action="store_true", help="also each method choice against its alternative")
    ap.add_argument("--global", dest="global_", action="store_true", help="also the global stage against one local fit")
    ap.add_argument(
        "--record-coverage", type=int, default=0, metavar="N", help="also record-interval coverage over N records"
    )
    ap.add_argument(
        "--backbone-coverage", type=int, default=0, metavar="N", help="only the backbones' coverage over N decays"
    )
    ap.add_argument(
        "--response-coverage", type=int, default=0, metavar="N", help="only the response fits' coverage over N sets"
    )
    ap.add_argument(
        "--response-rig-coverage",
        type=int,
        default=0,
        metavar="N",
        help="only the response fits' coverage over N lab measurements of a drag truth",
    )
    ap.add_argument("--first-seed", type=int, default=0, help="of --response-rig-coverage (to split a run)")
    args = ap.parse_args(argv)
    if args.response_rig_coverage:
        response_rig_coverage(args.response_rig_coverage, args.first_seed)
        return 0
    if args.response_coverage:
        response_coverage(args.response_coverage)
        return 0
    if args.backbone_coverage:
        backbone_coverage(args.backbone_coverage)
        return 0
    pts, rec = ROOT / "examples" / "points.csv", ROOT / "examples" / "record.csv"
    res, dt = timed(calibrate.fit_response, pts, TANK, check=False)
    show("response points, harmonic balance (alpha, C, gamma from the tank's defaults)", res, dt)
    t0 = time.perf_counter()
    res = calibrate.fit_response(pts, TANK)
    e = res.exact
    print(
        f"  with the exact check: {time.perf_counter() - t0:.1f} s; harmonic balance within "
        f"{100 * np.nanmax(e.hb_error):.2f} % of the exact orbits, relative RMS exact {e.relative_rms:.4g}; "
        f"{int(np.sum(e.regime_agrees))} of {len(e.regime_agrees)} regimes as the exact map says"
    )
    model_c2 = sloshsim.BauerModel.from_tank(TANK, C=2.0)
    res, dt = timed(calibrate.fit_record, rec, model_c2, tank=TANK, fit=("gamma", "omega", "alpha"))
    show("record, whole span (gamma, omega, alpha; C = 2 known)", res, dt)
    res, dt = timed(calibrate.fit_record, rec, model_c2, tank=TANK, fit=("gamma", "omega", "alpha"), input_samples=0)
    show("  the same without the displacement-noise bootstrap", res, dt)
    res, dt = timed(calibrate.fit_record, rec, TANK, fit=("gamma", "omega", "alpha"), window=(4.05, 40.0))
    show("record, free decay only, C at its default 1.839 (alpha compensates)", res, dt)
    res, dt = timed(calibrate.fit_record, rec, TANK, fit=("gamma", "omega", "alpha", "C"))
    show("record, whole span, all four from the tank's defaults", res, dt)
    print(f"  corr(alpha, C) = {res.corr('alpha', 'C'):+.4f}")
    for signal in ("wave", "force"):
        res, dt = timed(calibrate.fit_backbone, rec, model_c2, tank=TANK, signal=signal)
        show(f"backbone from the {signal} (omega, alpha; C = 2 known)", res, dt)
        print(
            "  harmonic balance alone: "
            + ", ".join(f"{k} = {v:.5g}" for k, v in res.hb_params.items())
            + f"; its backbone {100 * res.hb_error:.2f} % off the exact one"
        )
        print(
            f"  damping slope gamma2 {res.damping_slope:.3g} [{res.damping_slope_interval[0]:.3g}, "
            f"{res.damping_slope_interval[1]:.3g}]: constant damping {res.constant_damping}"
        )
    res, dt = timed(calibrate.fit_backbone, rec, TANK, fit=("omega", "alpha", "C"))
    show("backbone from the wave, C freed too", res, dt)
    print(f"  corr(alpha, C) = {res.corr('alpha', 'C'):+.4f}")
    edges_against_floquet()
    if args.ablations:
        ablations()
    if args.global_:
        global_stage()
    if args.record_coverage:
        record_coverage(args.record_coverage)
    if args.coverage:
        coverage(args.coverage)
    return 0


if __name__ == "__main__":
    sys.exit(main())
