"""Bauer's model against measured sloshing in a rectangular tank (ZARM, Bäuerlein & Avila 2021).

    python scripts/validate_lab.py                      # the tables (a few seconds)
    python scripts/validate_lab.py --figure lab.png     # and a figure of fits and backbone
    python scripts/validate_lab.py --data DIR           # the data elsewhere

The data (B. Bäuerlein and K. Avila, J. Fluid Mech. 925, A22, 2021,
doi:10.1017/jfm.2021.576; files from haller-group/SSMLearn, see their NOTES.md)
are read from ``../shared/data/lab_rect_zarm/`` beside the repository; they are
not part of it.  The tank is :class:`sloshsim.RectangularTank` (L = 0.5 m,
h = 0.4 m).  The liquid's centre of mass moves X = (m1/m) x_s, x_s = η L/2 the
slosh mass's displacement, so the points are fitted as slosh-mass amplitudes
X/(m1/m).

Printed:

(a) the fit of α, C, γ, ω to the steady centre-of-mass response at A/L = 0.09 and
    0.17 %, and its prediction of the 0.32 % response peak against the measured one;
(b) the same with the quadratic damping (drag) fitted too, where
    :func:`sloshsim.calibrate.fit_response` can fit it;
(c) leave-one-out: each amplitude predicted from a fit to the other two;
(d) the free decays' frequency against amplitude (from zero crossings) beside the
    fitted model's backbone;
(e) the maximum wall elevation per centre-of-mass amplitude against linear theory's
    mode 1 (the wave factor K1 of :class:`sloshsim.RectangularTank`).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import sloshsim  # noqa: E402
from sloshsim import calibrate, response  # noqa: E402
from sloshsim._typing import FloatArray  # noqa: E402

DATA = ROOT / ".." / "shared" / "data" / "lab_rect_zarm"
LEVELS = (0.09, 0.17, 0.32)  # forcing amplitude A/L, %
OMEGA_REF = 7.8  # rad/s, the data's frequency unit
LENGTH, DEPTH = 0.5, 0.4  # m
TANK = sloshsim.RectangularTank(LENGTH, DEPTH)
MASS_RATIO = float(TANK.mass_ratio())
#: Drag can be fitted when fit_response knows the parameter.
HAS_DRAG = "drag" in calibrate.FIT_RESPONSE


@dataclass(frozen=True)
class Lab:
    """The measured responses and free decays (columns as in NOTES.md)."""

    level: FloatArray  # A/L, %
    nu_ref: FloatArray  # Ω/ω_ref
    com: FloatArray  # X/L, %
    decay_record: FloatArray
    decay_t: FloatArray  # s
    decay_com: FloatArray  # X/L, %


def _columns(path: Path) -> dict[str, FloatArray]:
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def load(data: Path = DATA) -> Lab:
    """Read the ZARM files from ``data`` (FileNotFoundError if absent)."""
    if not (data / "NOTES.md").is_file():
        raise FileNotFoundError(f"no ZARM data at {data} (see the module docstring)")
    frc = _columns(data / "frc_centre_of_mass.csv")
    dec = _columns(data / "free_decay.csv")
    return Lab(
        level=frc["A_percent_of_L"],
        nu_ref=frc["Omega_over_wref"],
        com=frc["X_com_percent_of_L"],
        decay_record=dec["record"],
        decay_t=dec["t_s"],
        decay_com=dec["X_com_percent_of_L"],
    )


def com_to_eta(com_percent: FloatArray | float) -> FloatArray:
    """η = x_s/(L/2) of the slosh mass for a centre-of-mass displacement X (% of L)."""
    return np.asarray(com_percent, dtype=float) / 100 * LENGTH / MASS_RATIO / TANK.radius


def eta_to_com(eta: FloatArray | float) -> FloatArray:
    """X (% of L) for the slosh mass at η."""
    return np.asarray(eta, dtype=float) * TANK.radius * MASS_RATIO / LENGTH * 100


def points(lab: Lab, levels: Sequence[float]) -> dict[str, FloatArray]:
    """The response points at ``levels`` as :func:`sloshsim.calibrate.fit_response` reads them."""
    s = np.isin(lab.level, levels)
    return {
        "y0_m": lab.level[s] / 100 * LENGTH,
        "frequency_hz": lab.nu_ref[s] * OMEGA_REF / (2 * math.pi),
        "mass_m": com_to_eta(lab.com[s]) * TANK.radius,
    }


def fit(lab: Lab, levels: Sequence[float], *, drag: bool = False) -> calibrate.ResponseFit:
    """α, C, γ, ω (and the drag δ when asked) fitted to the response at ``levels``.

    The global stage is twice the default (64 screened sets, 4 local fits): with the
    default's 32 and 2 the fit to 0.17 and 0.32 % stopped at a local optimum of 35
    times the cost (γ 0.0035, ω 7.865 rad/s, 17 % rms), which the larger screen
    lists among its alternatives.
    """
    names: tuple[str, ...] = ("alpha", "C", "gamma", "omega") + (("drag",) if drag else ())
    start = sloshsim.BauerModel.from_tank(TANK, gamma=0.01)
    return calibrate.fit_response(points(lab, levels), start, fit=names, check=False, screen_points=64, local_starts=4)  # type: ignore[arg-type]


def forcing(level: float) -> float:
    """f = y0/a for A/L = ``level`` %."""
    return level / 100 * LENGTH / TANK.radius


def predicted_peak(model: sloshsim.BauerModel, level: float) -> tuple[float, float]:
    """The planar harmonic-balance response's maximum at A/L = ``level`` %: (X % of L, Ω/ω_ref).

    The curve ν(R) is closed-form (:func:`sloshsim.response.planar_curve`); its
    two columns meet at the largest R of the curve that rises from R = 0, the end
    of the first run of amplitudes with a real ν (with drag the quartic in ν has
    roots at larger R too, off that curve): bracketed on a grid, then bisected.
    """
    f = forcing(level)

    def on_curve(nu: FloatArray) -> npt.NDArray[np.bool_]:
        return np.abs(nu - 1.0) < 0.5  # NaN (no real root) and the far roots of the drag's quartic: False

    def both(r: float) -> FloatArray:
        return response.planar_curve(model, f, np.array([r])).nu[0]

    R = np.linspace(1e-5, 0.95, 4001)
    ok = on_curve(response.planar_curve(model, f, R).nu[:, 0])
    first = int(np.argmax(ok))
    gap = ~ok[first:]
    if not np.any(gap):
        raise ValueError(f"the response at A/L = {level} % does not close below R = {R[-1]}")
    j = first + int(np.argmax(gap)) - 1
    lo, hi = float(R[j]), float(R[j + 1])
    # Bisect while both roots are real and on the curve; closer than ~1e-9 to the
    # top the pair is nearly double and the root polish is not to be trusted.
    while hi - lo > 1e-9 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if bool(np.all(on_curve(both(mid)))) else (lo, mid)
    nu_top = float(np.mean(both(lo)))  # the columns meet at the top: their mean is second-order accurate
    return float(eta_to_com(lo)), nu_top * model.omega / OMEGA_REF


def measured_peak(lab: Lab, level: float) -> tuple[float, float]:
    """The largest measured X (% of L) at A/L = ``level`` % and its Ω/ω_ref."""
    s = np.nonzero(lab.level == level)[0]
    k = s[np.argmax(lab.com[s])]
    return float(lab.com[k]), float(lab.nu_ref[k])


def curve_error(model: sloshsim.BauerModel, lab: Lab, level: float, frequency_scale: float = 0.003) -> float:
    """Relative rms of the model against the measured points at ``level``.

    Each point against the nearest planar solution at its frequency off the unstable
    middle branch, or against a fold of the curve (the end of a branch) where that is
    nearer in the fit's metric: relative amplitude error plus ν-distance /
    ``frequency_scale`` (:func:`sloshsim.calibrate.fit_response`).  The rms is of the
    amplitude errors alone.
    """
    s = lab.level == level
    nu = lab.nu_ref[s] * OMEGA_REF / model.omega
    sol = response.planar(model, nu, forcing(level))
    R = np.where(sol.branch == "middle", np.nan, np.abs(sol.amplitude))
    X = eta_to_com(R)
    folds = response.planar_folds(model, forcing(level))
    tip_X = np.array([float(eta_to_com(fo.amplitude)) for fo in folds])
    tip_nu = np.array([fo.nu for fo in folds])
    data = lab.com[s]
    best = np.zeros(len(data))
    for k, (row, d) in enumerate(zip(X, data)):
        row = row[np.isfinite(row)]
        cand = np.concatenate([row, tip_X])
        cost = np.concatenate(
            [((row - d) / d) ** 2, ((tip_X - d) / d) ** 2 + ((nu[k] - tip_nu) / frequency_scale) ** 2]
        )
        best[k] = cand[int(np.argmin(cost))] if len(cand) else 0.0
    return float(np.sqrt(np.mean((best - data) ** 2)) / np.sqrt(np.mean(data**2)))


@dataclass(frozen=True)
class Decay:
    """Frequency against amplitude of one free decay, one value per full cycle."""

    record: int
    com: FloatArray  # X amplitude, % of L
    omega: FloatArray  # rad/s
    rate: float  # decay rate of the small-amplitude tail, 1/s


def decays(lab: Lab) -> list[Decay]:
    """Zero crossings of each decay: a full cycle between every other crossing gives
    ω = 2π/period, its amplitude the mean of the cycle's two |X| peaks."""
    out = []
    for rec in np.unique(lab.decay_record):
        s = lab.decay_record == rec
        t, x = lab.decay_t[s], lab.decay_com[s] - np.mean(lab.decay_com[s][-300:])
        i = np.nonzero(np.signbit(x[:-1]) != np.signbit(x[1:]))[0]
        tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
        peaks = np.array([np.max(np.abs(x[a : b + 1])) for a, b in zip(i[:-1], i[1:])])
        omega = 2 * math.pi / (tc[2:] - tc[:-2])
        amp = 0.5 * (peaks[1:] + peaks[:-1])
        tail = amp < 0.5
        tm = 0.5 * (tc[2:] + tc[:-2])
        rate = -float(np.polyfit(tm[tail], np.log(amp[tail]), 1)[0]) if np.count_nonzero(tail) > 5 else math.nan
        out.append(Decay(int(rec), amp, omega, rate))
    return out


def wall_pairs(data: Path = DATA) -> tuple[FloatArray, FloatArray]:
    """The steady points measured in both files (same A/L, Ω/ω_ref within 2e-4): X and ζ_max, % of L."""
    frc = _columns(data / "frc_centre_of_mass.csv")
    wall = _columns(data / "frc_wall_elevation.csv")
    com, zeta = [], []
    for A, nu, X in zip(frc["A_percent_of_L"], frc["Omega_over_wref"], frc["X_com_percent_of_L"]):
        s = np.nonzero(wall["A_percent_of_L"] == A)[0]
        j = s[np.argmin(np.abs(wall["Omega_over_wref"][s] - nu))]
        if abs(wall["Omega_over_wref"][j] - nu) < 2e-4:
            com.append(X)
            zeta.append(100 * wall["zeta_max_over_L"][j])
    return np.array(com), np.array(zeta)


def backbone_omega(model: sloshsim.BauerModel, com: FloatArray | float) -> FloatArray:
    """The fitted model's planar backbone frequency (rad/s) at centre-of-mass amplitude X (% of L)."""
    return np.asarray(response.backbone(model, com_to_eta(com)), dtype=float) * model.omega


def _peak_row(label: str, model: sloshsim.BauerModel, lab: Lab, level: float) -> tuple[float, float]:
    Xp, nup = predicted_peak(model, level)
    Xm, num = measured_peak(lab, level)
    dX, dnu = 100 * (Xp / Xm - 1), 100 * (nup / num - 1)
    err = 100 * curve_error(model, lab, level)
    print(
        f"  {label:<28} {level:5.2f}  {Xp:6.3f}  {Xm:6.3f}  {dX:+6.1f} %  {nup:.4f}  {num:.4f}  {dnu:+5.2f} %  {err:5.1f} %"
    )
    return dX, dnu


def cost(res: calibrate.ResponseFit) -> float:
    """½‖r‖² of a fit's scaled residuals."""
    return 0.5 * float(np.sum(res.residuals**2))


def _params(res: calibrate.ResponseFit) -> str:
    return ", ".join(f"{k} {v:.4g}" for k, v in res.params.items()) + f"; rms {100 * res.relative_rms:.1f} %"


HEADER = "  fit                          A/L %  X_pred  X_meas   error    Ω_pred  Ω_meas  error    curve rms"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, default=DATA, help="the lab_rect_zarm directory")
    ap.add_argument("--figure", type=Path, help="write a figure (PNG) of the fits and the backbone")
    args = ap.parse_args(argv)
    try:
        lab = load(args.data)
    except FileNotFoundError as exc:
        print(exc, file=sys.stderr)
        return 2
    print(
        f"tank: L {LENGTH} m, h {DEPTH} m; linear theory ω1 {TANK.omega():.4f} rad/s, m1/m {MASS_RATIO:.4f}, "
        f"H1 {TANK.slosh_height():+.4f} m, K1 {TANK.wave_factor:.4f}, C1 {TANK.paraboloid_parameter:.4f}"
    )
    print("X: centre-of-mass amplitude, % of L; Ω/ω_ref, ω_ref = 7.8 rad/s; peak = the response maximum")

    print("\n(a) constant damping: fit to A/L = 0.09, 0.17 %, predict 0.32 %")
    const = fit(lab, (0.09, 0.17))
    print(f"  {_params(const)}  ({const.elapsed:.1f} s)")
    print(HEADER)
    for level in LEVELS:
        _peak_row("constant γ" + (" (held out)" if level == 0.32 else ""), const.model, lab, level)

    print("\n(b) with the drag δ fitted too")
    drag = None
    if HAS_DRAG:
        drag = fit(lab, (0.09, 0.17), drag=True)
        print(f"  {_params(drag)}  ({drag.elapsed:.1f} s)")
        c_drag, c_const = cost(drag), cost(const)
        print(f"  cost ½‖r‖² {c_drag:.4f} against constant damping's {c_const:.4f}", end="")
        print(": above it, though δ = 0 is in the fit's range" if c_drag > c_const else "")
        print(HEADER)
        for level in LEVELS:
            _peak_row("γ + drag" + (" (held out)" if level == 0.32 else ""), drag.model, lab, level)
    else:
        print("  not available: sloshsim.calibrate.fit_response cannot fit 'drag' in this version")

    print("\n(c) leave-one-out: each amplitude predicted from the other two")
    print(HEADER)
    kinds = [False] + ([True] if HAS_DRAG else [])
    for level in LEVELS:
        others = tuple(x for x in LEVELS if x != level)
        for with_drag in kinds:
            res = fit(lab, others, drag=with_drag)
            label = f"{'γ + drag' if with_drag else 'constant γ'} from {others[0]}, {others[1]}"
            _peak_row(label, res.model, lab, level)
            print(f"      {_params(res)}")

    print("\n(d) free decays: frequency against amplitude, measured (zero crossings) and the backbone of fit (a)")
    print(
        f"  ζ of fit (a) γ = {const.model.gamma:.4f}"
        + (f"; fit (b) γ {drag.model.gamma:.4f}, δ {drag.model.drag:.4g}" if drag else "")
    )
    bins = np.array([0.1, 0.3, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0])
    all_decays = decays(lab)
    print("  X bin (% of L)   cycles  ω measured  ω backbone  difference")
    com = np.concatenate([d.com for d in all_decays])
    om = np.concatenate([d.omega for d in all_decays])
    for lo, hi in zip(bins[:-1], bins[1:]):
        s = (com >= lo) & (com < hi)
        if not np.any(s):
            continue
        meas = float(np.mean(om[s]))
        model = float(np.mean(backbone_omega(const.model, com[s])))
        print(
            f"  {lo:4.1f} – {hi:4.1f}       {np.count_nonzero(s):5d}   {meas:8.4f}    {model:8.4f}   {100 * (model / meas - 1):+6.2f} %"
        )
    rates = ", ".join(f"{d.rate:.4f}" for d in all_decays)
    print(
        f"  decay rate of the tail (X < 0.5 %), 1/s: {rates}; the model's γω = {const.model.gamma * const.model.omega:.4f}"
    )

    print("\n(e) wall elevation per centre-of-mass amplitude, ζ_max/X, against mode 1's 1/((m1/m) K1) = π²h/2L")
    ratio = 1 / (MASS_RATIO * TANK.wave_factor)
    com, wall = wall_pairs(args.data)
    for lo, hi in zip(bins[:-1], bins[1:]):
        s = (com >= lo) & (com < hi)
        if np.any(s):
            r = float(np.mean(wall[s] / com[s]))
            print(
                f"  X {lo:4.1f} – {hi:4.1f} %: {np.count_nonzero(s):3d} points, {r:.3f}  ({100 * (r / ratio - 1):+5.1f} %)"
            )
    print(f"  linear theory, mode 1: {ratio:.3f}")

    if args.figure:
        _figure(args.figure, lab, const, drag, all_decays)
        print(f"\nwrote {args.figure}")
    return 0


def _figure(
    path: Path, lab: Lab, const: calibrate.ResponseFit, drag: calibrate.ResponseFit | None, ds: list[Decay]
) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax, bx = fig.subplots(1, 2)
    R = np.linspace(1e-4, 0.9, 4000)
    for level, colour in zip(LEVELS, ("C0", "C1", "C2")):
        s = lab.level == level
        ax.plot(lab.nu_ref[s], lab.com[s], "o", ms=3, color=colour, label=f"measured A/L {level} %")
        for res, style in ((const, "-"), (drag, "--")):
            if res is None:
                continue
            c = response.planar_curve(res.model, forcing(level), R)
            X = eta_to_com(R)
            for col in (0, 1):
                nu = c.nu[:, col] * res.model.omega / OMEGA_REF
                ax.plot(np.where(np.abs(nu - 1) < 0.2, nu, np.nan), X, style, color=colour, lw=1)
    ax.set(xlabel="Ω/ω_ref", ylabel="X, % of L", xlim=(0.92, 1.03), title="steady response; lines: fit to 0.09, 0.17 %")
    ax.legend(fontsize=7)
    for d in ds:
        bx.plot(d.com, d.omega, ".", ms=3, label=f"decay {d.record}")
    X = np.linspace(0.01, 5.5, 200)
    bx.plot(X, backbone_omega(const.model, X), "k-", label="backbone, fit (a)")
    bx.set(xlabel="X, % of L", ylabel="ω, rad/s", title="free decays: frequency against amplitude")
    bx.legend(fontsize=7)
    fig.savefig(path, dpi=130)


if __name__ == "__main__":
    sys.exit(main())
