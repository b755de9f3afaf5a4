"""Bauer's Figs. 3–7: the paper's model and tank, each figure with the simulations that check it."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable, Mapping
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
import numpy.typing as npt

from .. import _validate as v
from .._progress import bar
from .._typing import ArrayLike, FloatArray
from ..config import Unavailable, jsonable, require
from ._common import _bounded, _describe, _figure, _save, _write_json
from ._regimes import dropped_reason, plot_regime_map, regime_map_rows
from ._response import _plot_planar_branches, _plot_tracks, response_data
from ._run import _classify, _steady

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..continuation import Branch
    from ..model import BauerModel
    from ..reference import Initial
    from ..tank import CylindricalTank
    from ..trajectory import Trajectory

_K = TypeVar("_K")

# -- the paper's figures ------------------------------------------------------------------------

#: The tank behind the paper's figures.  Bauer states C_s ≈ 2 and α_s = ½ … ⅔
#: but not the tank's size or depth; the nondimensional curves depend on the
#: tank only through the wave factor K of eq. (2.7) (h/a), used for the
#: right-hand wave-height axes.
PAPER_TANK = dict(radius=0.15, fill_height=0.3)
#: Excitation amplitude y0/a of Figs. 3–6 (not stated in the paper).
PAPER_FORCING = 0.01
#: Damping ratio of the curves and simulations (the paper's curves are
#: undamped; a little damping lets the time-domain runs settle, and the curves
#: are drawn with the same value so that both describe the same system).
PAPER_GAMMA = 0.01
#: Excitation amplitudes y0/a of Fig. 7.
PAPER_FORCINGS = (0.003, 0.005, 0.01, 0.015)

FIGURES = ("3", "4", "5", "6", "7")


def paper_model(*, alpha: float = 2.0 / 3.0, C: float = 2.0, gamma: float = PAPER_GAMMA, order: int = 2) -> BauerModel:
    """The slosh model of the paper's figures: the tank :data:`PAPER_TANK` with C_s = 2."""
    from ..model import BauerModel
    from ..tank import CylindricalTank

    return BauerModel.from_tank(CylindricalTank(**PAPER_TANK), alpha=alpha, gamma=gamma, order=order, C=C)


def _paper_tank() -> CylindricalTank:
    from ..tank import CylindricalTank

    return CylindricalTank(**PAPER_TANK)


def _wave_axis(ax: Axes, tank: CylindricalTank) -> None:
    K = tank.wave_factor
    sec = ax.secondary_yaxis("right", functions=(lambda r: np.divide(r, K), lambda w: np.multiply(w, K)))
    sec.set_ylabel("wall wave amplitude x̄_w/a")


def _legend_below(ax: Axes, fontsize: float = 8) -> None:
    """The legend under the axes' x label, in two columns: the curves fill the axes (and the wave axis its right)."""
    ax.legend(fontsize=fontsize, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, borderaxespad=0.0)


def _caption(fig: Figure, text: str, width: int = 130) -> None:
    """``text`` under the axes; the layout keeps room for it."""
    import textwrap

    from matplotlib.layout_engine import ConstrainedLayoutEngine, TightLayoutEngine

    lines = textwrap.wrap(text, width=int(width * fig.get_figwidth() / 7.5))
    h = (0.02 + 0.14 * len(lines)) / fig.get_figheight()  # inches of 7-pt lines over the figure height
    engine = fig.get_layout_engine()
    if isinstance(engine, (ConstrainedLayoutEngine, TightLayoutEngine)):  # the layouts that take a rect
        engine.set(rect=(0.0, h, 1.0, 1.0 - h))
    fig.text(0.01, 0.005, "\n".join(lines), fontsize=7, ha="left", va="bottom", color="0.25")


def _runs(
    jobs: Iterable[tuple[_K, Callable[[], Trajectory]]], desc: str, progress: bool | None
) -> list[tuple[_K, Trajectory | None]]:
    """Run ``jobs`` [(key, callable)] with a progress bar; a diverged run gives None."""
    from ..errors import SloshDivergence

    out: list[tuple[_K, Trajectory | None]] = []
    for key, fn in bar(jobs, desc=desc, unit="run", progress=progress):
        try:
            out.append((key, fn()))
        except SloshDivergence:
            out.append((key, None))
    return out


def _harmonic_run(model: BauerModel, nu: float, forcing: float, duration: float, initial: Initial) -> Trajectory:
    """A reference run of ``model`` shaken at ν = ``nu``, y0/a = ``forcing`` (a job of :func:`_runs`)."""
    from .. import reference
    from ..excitation import Harmonic

    return reference.simulate(model, Harmonic.from_ratio(model, nu, forcing), duration, initial=initial)


def _steady_amplitudes(traj: Trajectory) -> tuple[float, float]:
    s = _steady(traj)
    return float(np.max(np.abs(s.eta))), float(np.max(np.abs(s.zeta)))


def figure3(out: str | os.PathLike[str], *, quick: bool = False, progress: bool | None = None) -> dict[str, Any]:
    """Fig. 3: planar response, this model (α = ⅔, C = 2) against linear theory and the pendulum.

    Simulation points: reference runs from rest (ζ ≡ 0 stays exactly 0, so
    the motion is planar whether or not it is stable out of plane), steady
    max |η| over the last quarter of the run.
    """

    model, tank, f = paper_model(), _paper_tank(), PAPER_FORCING
    nu = np.linspace(0.8, 1.2, 81 if quick else 241)
    d = response_data(model, f, nu, tank=tank)
    sim_nu = np.array([0.85, 1.1]) if quick else np.array([0.82, 0.86, 0.9, 0.93, 0.96, 1.0, 1.04, 1.08, 1.12, 1.18])
    dur = 40.0 if quick else 80.0
    runs = _runs([(x, partial(_harmonic_run, model, x, f, dur, "rest")) for x in sim_nu], "Fig. 3 runs", progress)
    pts = [{"nu": float(x), "eta": _steady_amplitudes(tr)[0]} for x, tr in runs if tr is not None]
    fig = _figure(7.5, 5.0)
    ax = fig.subplots()
    _plot_planar_branches(ax, nu, d["planar"], "-", f"this model, α = {model.alpha:.3g}, C = {model.C:g}", "C0")
    ax.plot(nu, np.abs(d["linear"]), "--", color="0.3", lw=1.1, label="linear theory")
    _plot_planar_branches(ax, nu, d["pendulum"], "-.", "spherical pendulum, L = g/ω_s²", "C2")
    ax.plot(
        [p_["nu"] for p_ in pts],
        [p_["eta"] for p_ in pts],
        "o",
        mfc="none",
        mec="k",
        label="time-domain simulation (reference ODE)",
    )
    ax.set_xlim(nu[0], nu[-1])
    _bounded(ax, 0.4)
    _wave_axis(ax, tank)
    ax.set_xlabel("frequency ratio ν = Ω/ω_s")
    ax.set_ylabel("planar amplitude |η| = r_s/a")
    ax.set_title("Fig. 3  Planar liquid motion", fontsize=10)
    _legend_below(ax)
    caption = (
        f"y0/a = {f:g}, γ = {model.gamma:g} (curves and runs), C = {model.C:g}, α = {model.alpha:.3g}, "
        f"p = 2; tank a = {tank.radius:g} m, h = {tank.fill_height:g} m for the wave axis "
        f"(K = {tank.wave_factor:.3f}); not stated in the paper. Dotted: middle (unstable) branch."
    )
    _caption(fig, caption)
    path = _save(fig, Path(out) / "fig3_planar_response.png")
    return {
        "path": path,
        "caption": caption,
        "text": _describe(fig),
        "model": model.to_dict(),
        "forcing": f,
        "curves": d,
        "points": pts,
    }


def _nonplanar_runs(
    model: BauerModel, f: float, sim_nu: FloatArray, dur: float, progress: bool | None, desc: str
) -> list[dict[str, Any]]:
    """Runs started on the harmonic-balance nonplanar solution (plus a small swirl seed), classified."""
    from ..periodic import state_from_amplitudes

    response = require("response", "the nonplanar response")
    jobs: list[tuple[float, Callable[[], Trajectory]]] = []
    for x in sim_nu:
        sol = response.nonplanar(model, [x], f)
        if sol.count[0] == 0:
            continue
        j = int(np.nanargmax(np.hypot(sol.D[0], sol.E[0])))
        s0 = state_from_amplitudes(model, x, sol.solution(0, j))
        jobs.append((float(x), partial(_harmonic_run, model, x, f, dur, s0)))
    pts: list[dict[str, Any]] = []
    for x, tr in _runs(jobs, desc, progress):
        if tr is None:
            continue
        eta, zeta = _steady_amplitudes(tr)
        pts.append({"nu": x, "eta": eta, "zeta": zeta, "regime": _classify(tr)})
    return pts


#: exact_rotary_branch's results by (model, forcing, ν range).
_EXACT: dict[tuple[str, float, float, float], Branch | None] = {}


def exact_rotary_branch(model: BauerModel, forcing: float, nu: ArrayLike) -> Branch | None:
    """The rotary+ branch (clockwise seen from above) of exact periodic orbits, with stability, or None.

    From :func:`sloshsim.stability.regime_map` (pseudo-arclength continuation
    of the period map); the counter-clockwise branch is its mirror image.  None when
    the stability module is missing or the branch cannot be continued.  Kept
    per (model, forcing, ν range), so Figs. 4 and 5 share one continuation.
    """
    from ..continuation import BranchKind

    nu = np.asarray(nu, dtype=float)
    key = (json.dumps(jsonable(model.to_dict()), sort_keys=True), float(forcing), float(nu.min()), float(nu.max()))
    if key not in _EXACT:
        try:
            rm, _ = regime_map_rows(model, [forcing], np.linspace(nu.min(), nu.max(), 41))
            found = [b for b in rm.branches[0] if b.kind == BranchKind.ROTARY_POSITIVE]
            _EXACT[key] = found[0] if found else None
        except (Unavailable, RuntimeError, ArithmeticError):
            _EXACT[key] = None
    return _EXACT[key]


def _plot_by_stability(
    ax: Axes, x: FloatArray, y: FloatArray, stable: npt.NDArray[np.bool_], color: str, labels: Mapping[bool, str]
) -> None:
    """Stable runs of points solid and thick, unstable ones dotted; neighbouring runs share their end point."""
    n = len(x)
    k, first = 0, {True: True, False: True}
    while k < n:
        j = k
        while j + 1 < n and stable[j + 1] == stable[k]:
            j += 1
        sl = slice(k, min(j + 2, n))
        st = bool(stable[k])
        ax.plot(
            x[sl],
            y[sl],
            "-" if st else ":",
            color=color,
            lw=2.4 if st else 1.3,
            alpha=0.55 if st else 0.9,
            label=labels[st] if first[st] else None,
        )
        first[st] = False
        k = j + 1


def _nonplanar_figure(
    out: str | os.PathLike[str], which: str, *, quick: bool = False, progress: bool | None = None
) -> dict[str, Any]:
    model, tank, f = paper_model(), _paper_tank(), PAPER_FORCING
    nu = np.linspace(0.9, 1.1, 81 if quick else 801)
    d = response_data(model, f, nu, tank=tank)
    exact = exact_rotary_branch(model, f, nu)
    sim_nu = np.array([1.0]) if quick else np.array([0.97, 0.985, 1.0, 1.01, 1.02, 1.03])
    pts = _nonplanar_runs(model, f, sim_nu, 40.0 if quick else 100.0, progress, f"Fig. {which} runs")
    key, comp = ("nonplanar_eta", "eta") if which == "4" else ("nonplanar_zeta", "zeta")
    fig = _figure(7.5, 5.0)
    ax = fig.subplots()
    _plot_tracks(
        ax,
        nu,
        d["nonplanar_eta"],
        d["nonplanar_zeta"],
        (lambda e, z: e) if which == "4" else (lambda e, z: z),
        "-",
        "C3",
        "nonplanar (harmonic balance)",
    )
    if exact is not None:
        _plot_by_stability(
            ax,
            exact.nu,
            exact.max_eta if which == "4" else exact.max_zeta,
            exact.stable,
            "k",
            {True: "exact rotary orbits, stable", False: "exact rotary orbits, unstable"},
        )
    if which == "4":
        _plot_planar_branches(ax, nu, d["planar"], ":", "planar (harmonic balance)", "C0")
    ax.plot(d["backbone_rotary"], d["backbone_amplitude"], "--", color="0.4", lw=1.0, label="rotary backbone")
    for lab, mk, fill in (("rotary", "o", "C3"), (None, "s", "none")):
        sel = [p_ for p_ in pts if (p_["regime"] == "rotary") == (lab == "rotary")]
        if sel:
            ax.plot(
                [p_["nu"] for p_ in sel],
                [p_[comp] for p_ in sel],
                mk,
                mfc=fill,
                mec="k",
                label="simulation, steady rotary" if lab else "simulation, not steady rotary",
            )
    ax.set_xlim(nu[0], nu[-1])
    _bounded(ax, 0.4)
    _wave_axis(ax, tank)
    ax.set_xlabel("frequency ratio ν = Ω/ω_s")
    ax.set_ylabel(
        ("|η|, along the excitation" if which == "4" else "|ζ|, perpendicular to the excitation") + " (r_s/a)"
    )
    title = {
        "4": "Fig. 4  Nonplanar response in the direction of excitation",
        "5": "Fig. 5  Nonplanar response perpendicular to the excitation",
    }[which]
    ax.set_title(title, fontsize=10)
    _legend_below(ax)
    caption = (
        f"y0/a = {f:g}, γ = {model.gamma:g}, C = {model.C:g}, α = {model.alpha:.3g}, p = 2; runs (reference "
        f"ODE) start on the harmonic-balance solution, amplitude = max over the last quarter"
        + (
            "; exact orbits: continued periodic orbits, max over a period, stability from their Floquet multipliers"
            if exact is not None
            else ""
        )
        + f"; tank a = {tank.radius:g} m, h = {tank.fill_height:g} m for the wave axis (not stated in the "
        f"paper)."
    )
    _caption(fig, caption)
    name = "fig4_nonplanar_along.png" if which == "4" else "fig5_nonplanar_across.png"
    path = _save(fig, Path(out) / name)
    ex = (
        None
        if exact is None
        else {"nu": exact.nu, "max_eta": exact.max_eta, "max_zeta": exact.max_zeta, "stable": exact.stable}
    )
    return {
        "path": path,
        "caption": caption,
        "text": _describe(fig),
        "model": model.to_dict(),
        "forcing": f,
        "curves": d,
        "exact": ex,
        "points": pts,
    }


def figure4(out: str | os.PathLike[str], *, quick: bool = False, progress: bool | None = None) -> dict[str, Any]:
    """Fig. 4: nonplanar response along the excitation (|η|): harmonic balance, exact orbits with stability, runs."""
    return _nonplanar_figure(out, "4", quick=quick, progress=progress)


def figure5(out: str | os.PathLike[str], *, quick: bool = False, progress: bool | None = None) -> dict[str, Any]:
    """Fig. 5: nonplanar response across the excitation (|ζ|): harmonic balance, exact orbits with stability, runs."""
    return _nonplanar_figure(out, "5", quick=quick, progress=progress)


def _rotary_rate(traj: Trajectory) -> float:
    """Mean angular rate of the azimuth over the run / ω_s: the measured ν of a free swirl."""
    if traj.model is None:
        raise ValueError("the run records no model: its rate cannot be scaled by ω_s")
    th = np.unwrap(traj.azimuth)
    slope = np.polyfit(traj.t, th, 1)[0]
    return abs(float(slope)) / traj.model.omega


def figure6(out: str | os.PathLike[str], *, quick: bool = False, progress: bool | None = None) -> dict[str, Any]:
    """Fig. 6: rotary backbones (cubic α = ½, ⅔; fifth-order; pendulum) and the nonplanar response.

    Simulation points: free (y0 = 0, γ = 0) circular swirls started at radius
    r with the backbone's rate, run for 10 natural periods; ν is their
    measured mean angular rate.  For the pendulum the start uses the exact
    conical-pendulum rate.
    """
    from .. import reference

    response = require("response", "the rotary backbones")
    pendulum = require("pendulum", "the pendulum comparison")
    tank, f = _paper_tank(), PAPER_FORCING
    amp = np.linspace(0.0, 0.5, 101)
    variants = {
        "cubic spring, α = 2/3": paper_model(alpha=2 / 3, gamma=0.0),
        "cubic spring, α = 1/2": paper_model(alpha=0.5, gamma=0.0),
        "fifth-order spring, α = 2/3": paper_model(alpha=2 / 3, gamma=0.0, order=3),
    }
    curves = {name: response.backbone(m, amp, "rotary") for name, m in variants.items()}
    pm = pendulum.PendulumModel.from_bauer(variants["cubic spring, α = 2/3"])
    curves["spherical pendulum (exact)"] = response.backbone(pm, amp, "rotary", exact=True)
    curves["spherical pendulum (3rd order)"] = response.backbone(pm, amp, "rotary")
    nu = np.linspace(0.9, 1.15, 81 if quick else 1001)
    d = response_data(paper_model(), f, nu, tank=tank)
    radii = np.array([0.2]) if quick else np.array([0.1, 0.2, 0.3, 0.4])
    jobs: list[tuple[tuple[str, float], Callable[[], Trajectory]]] = []
    for name, m in variants.items():
        for r in radii:
            w = float(response.backbone(m, r, "rotary")) * m.omega
            jobs.append(
                (
                    (name, float(r)),
                    partial(reference.simulate, m, None, 10 * m.natural_period, initial=[r, 0.0, 0.0, r * w]),
                )
            )
    for r in radii:
        w = float(response.backbone(pm, r, "rotary", exact=True)) * pm.omega
        jobs.append(
            (
                ("spherical pendulum (exact)", float(r)),
                partial(pendulum.simulate_reference, pm, None, 10 * pm.natural_period, initial=[r, 0.0, 0.0, r * w]),
            )
        )
    pts: list[dict[str, Any]] = [
        {"curve": k[0], "r": k[1], "nu": _rotary_rate(tr), "r_mean": float(np.mean(tr.r))}
        for k, tr in _runs(jobs, "Fig. 6 runs", progress)
        if tr is not None
    ]
    fig = _figure(7.5, 5.0)
    ax = fig.subplots()
    styles = ["-", "-", "-", "--", ":"]
    colors = ["C3", "C1", "C4", "C2", "C2"]
    for (name, y), ls, col in zip(curves.items(), styles, colors):
        ax.plot(y, amp, ls, color=col, lw=1.4, label=f"backbone, {name}")
    _plot_tracks(
        ax,
        nu,
        d["nonplanar_eta"],
        d["nonplanar_zeta"],
        lambda e, z: np.hypot(e, z) / math.sqrt(2),
        "-",
        "0.5",
        f"nonplanar response, y0/a = {f:g} (rms radius)",
        lw=0.9,
    )
    for name, col in zip(curves, colors):
        sel = [p_ for p_ in pts if p_["curve"] == name]
        if sel:
            ax.plot([p_["nu"] for p_ in sel], [p_["r"] for p_ in sel], "o", mfc="none", mec=col, ms=7)
    ax.plot([], [], "o", mfc="none", mec="k", label="simulated free swirls (measured rate)")
    ax.set_xlim(0.95, 1.15)
    _bounded(ax, 0.5)
    _wave_axis(ax, tank)
    ax.set_xlabel("frequency ratio ν = Ω/ω_s")
    ax.set_ylabel("swirl radius r_s/a")
    ax.set_title("Fig. 6  Rotary motion: backbones of spring orders 3 and 5 and the pendulum", fontsize=10)
    _legend_below(ax, 7)
    caption = (
        f"C = 2, undamped free swirls; the fifth-order spring's α (2/3) is not stated in the paper; the "
        f"nonplanar response (α = 2/3, γ = {PAPER_GAMMA:g}, y0/a = {f:g}) is shown as sqrt((|η|² + |ζ|²)/2); "
        f"tank a = {tank.radius:g} m, h = {tank.fill_height:g} m for the wave axis."
    )
    _caption(fig, caption)
    path = _save(fig, Path(out) / "fig6_rotary_backbones.png")
    return {
        "path": path,
        "caption": caption,
        "text": _describe(fig),
        "amplitude": amp,
        "curves": curves,
        "response": d,
        "points": pts,
        "models": {k: m.to_dict() for k, m in variants.items()},
        "pendulum": pm.to_dict(),
    }


def figure7(out: str | os.PathLike[str], *, quick: bool = False, progress: bool | None = None) -> dict[str, Any]:
    """Fig. 7: regime boundaries for several excitation amplitudes, with classified simulations.

    Left panel: :func:`sloshsim.stability.regime_map` (stable planar / rotary
    / both / neither = erratic) in the (ν, y0/a) plane; markers: reference
    runs from a small swirl seed, labelled by :func:`sloshsim.regimes.classify`
    over their last 20 periods.
    """

    model = paper_model()
    forcings = np.array([PAPER_FORCING]) if quick else np.array(PAPER_FORCINGS)
    nu = np.linspace(0.9, 1.1, 41 if quick else 101)
    rm, dropped = regime_map_rows(model, forcings, nu, progress=progress, desc="Fig. 7 map")
    forcings = rm.forcing
    sim_nu = np.array([0.94, 1.0]) if quick else np.array([0.92, 0.96, 0.98, 1.0, 1.02, 1.06])
    # The swirl grows from the seed at a rate ~ y0/a: a small amplitude needs a
    # longer run to reach its steady state (at y0/a = 0.003, ν = 1 it is still
    # planar after 150 s and rotary after 600 s).
    durations = {float(f): (60.0 if quick else max(150.0, 2.0 / float(f))) for f in forcings}
    jobs: list[tuple[tuple[float, float], Callable[[], Trajectory]]] = [
        ((float(f), float(x)), partial(_harmonic_run, model, x, f, durations[float(f)], "swirl+"))
        for f in forcings
        for x in sim_nu
    ]
    pts: list[dict[str, Any]] = []
    for (f, x), tr in _runs(jobs, "Fig. 7 runs", progress):
        i = int(np.argmin(np.abs(forcings - f)))
        pts.append(
            {
                "forcing": f,
                "nu": x,
                "duration_s": durations[f],
                "regime": _classify(tr) if tr is not None else "diverged",
                "map": rm.label_at(i, x),
            }
        )
    fig = plot_regime_map(rm)
    fig.set_size_inches(11, 5.6)
    a1 = fig.axes[0]
    marker = {"planar": "o", "rotary": "*", "erratic": "X", "diverged": "x", None: "."}
    seen: set[str | None] = set()
    for p_ in pts:
        i = int(np.argmin(np.abs(forcings - p_["forcing"])))
        a1.plot([p_["nu"]], [i], marker.get(p_["regime"], "."), ms=9, mfc="white", mec="k")
        seen.add(p_["regime"])
    from matplotlib.lines import Line2D

    old = a1.get_legend()
    regime_handles = list(getattr(old, "legend_handles", None) or getattr(old, "legendHandles", []))
    sim_handles = [
        Line2D([], [], ls="none", marker=marker.get(r, "."), mfc="white", mec="k", ms=8, label=f"simulation: {r}")
        for r in sorted(seen, key=str)
    ]
    a1.legend(
        handles=regime_handles + sim_handles,
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.13),
        ncol=3,  # four columns ran past the figure's left edge once the band edges were named
        frameon=False,
    )
    fig.suptitle("Fig. 7  Regimes near the first resonance for several excitation amplitudes", fontsize=10)
    spans = sorted(set(durations.values()))
    dur_text = (
        f"{spans[0]:.0f} s"
        if len(spans) == 1
        else ", ".join(f"{d:.0f} s" for d in spans) + " (longer at smaller y0/a, where the swirl grows slowly)"
    )
    caption = (
        f"C = 2, α = 2/3, γ = {model.gamma:g} (map and runs); runs of {dur_text} from a 1e-3 swirl seed, "
        f"classified over their last 20 forcing periods; in 'planar+rotary' the seed decides which appears."
        + (
            f" Rows y0/a = {', '.join(f'{x:g}' for x in dropped)} left out: {dropped_reason(dropped)}"
            if dropped
            else ""
        )
    )
    _caption(fig, caption)
    path = _save(fig, Path(out) / "fig7_regimes.png", dpi=90)
    return {
        "path": path,
        "caption": caption,
        "text": _describe(fig),
        "model": model.to_dict(),
        "forcing": rm.forcing,
        "nu": rm.nu,
        "labels": rm.labels,
        "dropped": dropped,
        "bands": [rm.bands(i) for i in range(len(rm.forcing))],
        "points": pts,
    }


def make_all(
    out: str | os.PathLike[str],
    *,
    which: Iterable[str | int] | None = None,
    quick: bool = False,
    progress: bool | None = None,
) -> dict[str, dict[str, Any]]:
    """Figs. 3–7 (or those in ``which``) as PNG into the folder ``out``, with ``figures.json``.

    ``quick`` uses fewer points and shorter runs (for tests and a fast look).
    Returns {figure number: {"path", "caption", …data…}}.
    """
    makers = {"3": figure3, "4": figure4, "5": figure5, "6": figure6, "7": figure7}
    which = FIGURES if not which else tuple(str(w) for w in which)
    for w in which:
        v.choice("figure", w, FIGURES)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    res = {w: makers[w](out, quick=quick, progress=progress) for w in which}
    _write_json(res, out / "figures.json")
    return res
