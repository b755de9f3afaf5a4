"""Frequency-response curves (harmonic balance, linear theory, the pendulum, backbones) as data and as a plot."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np

from .. import _validate as v
from .._progress import bar
from .._typing import ArrayLike, FloatArray
from ..config import require
from ._common import _bounded, _figure, _legend_right, _save, _write_json
from ._run import RunSummary, summarize

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from .._typing import Tank
    from ..model import BauerModel


class _Point(TypedDict):
    """One run's amplitudes drawn on the response plot."""

    nu: float
    eta: float
    zeta: float
    label: str
    regime: str | None


# -- response curves and regime maps (need sloshsim.response / sloshsim.stability) ------------


def response_data(model: BauerModel, forcing: float, nu: ArrayLike, *, tank: Tank | None = None) -> dict[str, Any]:
    """The response curves of ``model`` at y0/a = ``forcing`` over ``nu``, as plotted.

    Returns a dict of arrays over ``nu`` (n,): ``planar`` (signed amplitude per
    branch label: "in-phase", "out-of-phase", "middle"), ``nonplanar_A`` and
    ``nonplanar_E`` (n, k) (η and ζ amplitudes of every nonplanar solution),
    ``linear`` (signed amplitude of the linear spring-mass analog),
    ``pendulum`` (signed amplitude per branch of the spherical pendulum with
    L = g/ω_s²), and the free-vibration backbones ``backbone_amplitude`` with
    ``backbone_planar`` and ``backbone_rotary`` (ν).  Amplitudes are r_s/a.
    """
    response = require("response", "the response curves")
    pendulum = require("pendulum", "the pendulum comparison")
    nu = np.asarray(nu, dtype=float)
    pr = response.planar(model, nu, forcing, tank=tank)
    npr = response.nonplanar(model, nu, forcing, tank=tank)
    lin = response.linear(model, nu, forcing, tank=tank)
    pm = pendulum.PendulumModel.from_bauer(model)
    pp = response.planar(pm, nu, forcing)
    amp = np.linspace(0.0, 0.5, 101)
    return {
        "nu": nu,
        "forcing": float(forcing),
        "planar": {lab: pr.select(lab) for lab in ("in-phase", "out-of-phase", "middle")},
        "nonplanar_A": npr.A,
        "nonplanar_E": npr.E,
        # Amplitudes of η = A cos + B sin and ζ = D cos + E sin (B = D = 0 undamped).
        "nonplanar_eta": np.hypot(npr.A, npr.B),
        "nonplanar_zeta": np.hypot(npr.D, npr.E),
        "linear": lin.amplitude,
        "pendulum": {lab: pp.select(lab) for lab in ("in-phase", "out-of-phase", "middle")},
        "backbone_amplitude": amp,
        "backbone_planar": response.backbone(model, amp, "planar"),
        "backbone_rotary": response.backbone(model, amp, "rotary"),
    }


def nonplanar_tracks(
    nu: ArrayLike, eta: ArrayLike, zeta: ArrayLike, *, max_step: float = 0.05
) -> tuple[list[FloatArray], list[FloatArray]]:
    """The nonplanar solutions regrouped from columns into continuous curves, for drawing.

    :func:`sloshsim.response.nonplanar` sorts the solutions at each ν by A, so
    a column jumps from one branch to another where the number of solutions
    changes (near a fold); joined column by column the curve would zigzag.
    Here each solution is attached to the curve whose last point is nearest
    (at most ``max_step`` away in (|η|, |ζ|)); two curves that end at the same
    step meet at a fold between two grid frequencies, and so do two that
    start together (after the first frequency): each such pair gets a
    ``bridge`` segment.

    Parameters
    ----------
    nu : (n,) frequency ratios.
    eta, zeta : (n, k) amplitudes along and across the excitation, NaN-padded.

    Returns
    -------
    (tracks, bridges): lists of (m, 3) arrays of rows (ν, |η|, |ζ|); every
    finite solution is in exactly one track, bridges have two rows.
    """
    nu = np.asarray(nu, dtype=float)
    eta = np.atleast_2d(np.asarray(eta, dtype=float))
    zeta = np.atleast_2d(np.asarray(zeta, dtype=float))
    if eta.shape != zeta.shape or eta.shape[0] != len(nu):
        raise ValueError(
            f"eta and zeta must both have shape (len(nu), k) (got {eta.shape}, {zeta.shape}, len(nu) = {len(nu)})"
        )
    tracks: list[list[FloatArray]] = []
    bridges: list[FloatArray] = []
    active: list[int] = []

    def pair_up(ends: Iterable[FloatArray]) -> None:
        ends = list(ends)
        while len(ends) >= 2:
            best = min(
                (np.hypot(*(ends[i][1:] - ends[j][1:])), i, j)
                for i in range(len(ends))
                for j in range(i + 1, len(ends))
            )
            _, i, j = best
            bridges.append(np.array([ends[i], ends[j]]))
            ends = [e for k, e in enumerate(ends) if k not in (i, j)]

    for i, x in enumerate(nu):
        pts = [np.array([x, e, z]) for e, z in zip(eta[i], zeta[i]) if np.isfinite(e) and np.isfinite(z)]
        pairs = sorted((float(np.hypot(*(tracks[t][-1][1:] - q[1:]))), t, j) for t in active for j, q in enumerate(pts))
        used_t: dict[int, int] = {}
        used_p: set[int] = set()
        for dist, t, j in pairs:
            if dist <= max_step and t not in used_t and j not in used_p:
                used_t[t] = j
                used_p.add(j)
        pair_up(tracks[t][-1] for t in active if t not in used_t)
        for t, j in used_t.items():
            tracks[t].append(pts[j])
        born = [j for j in range(len(pts)) if j not in used_p]
        if i > 0:  # curves entering at the grid's first frequency were not born at a fold
            pair_up(pts[j] for j in born)
        active = list(used_t)
        for j in born:
            tracks.append([pts[j]])
            active.append(len(tracks) - 1)
    return [np.array(t) for t in tracks], bridges


def _plot_tracks(
    ax: Axes,
    nu: ArrayLike,
    eta: ArrayLike,
    zeta: ArrayLike,
    which: Callable[[FloatArray, FloatArray], FloatArray],
    style: str,
    color: str,
    label: str,
    lw: float = 1.4,
) -> None:
    """Draw the nonplanar curves of :func:`nonplanar_tracks`; ``which`` maps (|η|, |ζ|) to the plotted value."""
    tracks, bridges = nonplanar_tracks(nu, eta, zeta)
    for k, seg in enumerate([*tracks, *bridges]):
        ax.plot(seg[:, 0], which(seg[:, 1], seg[:, 2]), style, color=color, lw=lw, label=label if k == 0 else None)


def _plot_planar_branches(
    ax: Axes, nu: ArrayLike, branches: Mapping[str, ArrayLike], style: str, label: str, color: str
) -> None:
    first = True
    for lab, y in branches.items():
        if lab == "middle":  # its own entry: dotted like the backbones, but thicker, and said to be unstable
            if np.any(np.isfinite(np.asarray(y, dtype=float))):
                ax.plot(nu, np.abs(y), ls=(0, (1, 1.5)), color=color, lw=1.8, label=f"{label}, middle (unstable)")
            continue
        ax.plot(nu, np.abs(y), style, color=color, lw=1.4, label=label if first else None)
        first = False


def response_figure(
    model: BauerModel,
    forcing: float,
    nu: ArrayLike,
    out: str | os.PathLike[str],
    *,
    tank: Tank | None = None,
    points: Iterable[tuple[float, RunSummary, str]] = (),
    simulate_points: int = 0,
    duration: float = 60.0,
    progress: bool | None = None,
    name: str = "response",
) -> dict[str, Any]:
    """Frequency-response plot and data of ``model`` at y0/a = ``forcing``.

    Writes ``<out>/<name>.png`` and ``<out>/<name>.json`` (the arrays of
    :func:`response_data` plus any simulation points).  ``points`` are
    (ν, summary, label) of runs already made (:func:`summarize`);
    ``simulate_points`` > 0 adds that many reference runs of ``duration`` s,
    from a swirl seed, spread over ``nu``.

    Returns
    -------
    dict with ``plot`` and ``data`` paths and the ``curves`` and ``points`` drawn.
    """
    from .. import reference
    from ..excitation import Harmonic

    out = Path(out)
    d = response_data(model, forcing, nu, tank=tank)
    pts: list[_Point] = [
        {
            "nu": float(x),
            "eta": float(sm["eta_amplitude"]),
            "zeta": float(sm["zeta_amplitude"]),
            "label": lab,
            "regime": sm.get("regime"),
        }
        for x, sm, lab in points
    ]
    n_sim = v.integer_at_least("simulate_points", simulate_points, 0)
    if n_sim:
        grid = np.linspace(float(np.min(nu)), float(np.max(nu)), n_sim + 2)[1:-1]
        for x in bar(grid, desc="simulating", unit="run", progress=progress):
            tr = reference.simulate(model, Harmonic.from_ratio(model, float(x), forcing), duration, initial="swirl+")
            sm = summarize(tr, tank=tank)
            pts.append(
                {
                    "nu": float(x),
                    "eta": sm["eta_amplitude"],
                    "zeta": sm["zeta_amplitude"],
                    "label": "reference ODE",
                    "regime": sm.get("regime"),
                }
            )
    fig = _figure(10.5, 5.0)
    ax = fig.subplots()
    x = d["nu"]
    _plot_planar_branches(ax, x, d["planar"], "-", "planar (harmonic balance)", "C0")
    _plot_tracks(
        ax,
        x,
        d["nonplanar_eta"],
        d["nonplanar_zeta"],
        lambda e, z: e,
        "-",
        "C3",
        "nonplanar, along excitation |η|",
        lw=1.2,
    )
    _plot_tracks(
        ax,
        x,
        d["nonplanar_eta"],
        d["nonplanar_zeta"],
        lambda e, z: z,
        "--",
        "C3",
        "nonplanar, across excitation |ζ|",
        lw=1.2,
    )
    ax.plot(x, np.abs(d["linear"]), "--", color="0.4", lw=1.0, label="linear theory")
    _plot_planar_branches(ax, x, d["pendulum"], "-.", "spherical pendulum (planar)", "C2")
    ax.plot(d["backbone_planar"], d["backbone_amplitude"], ":", color="C0", lw=1.0, label="planar backbone")
    ax.plot(d["backbone_rotary"], d["backbone_amplitude"], ":", color="C3", lw=1.0, label="rotary backbone")
    # A marker per label, and the "e<label>"/"z<label>" keys: that label's |η|, |ζ| are in the legend.
    markers: dict[str, str | bool] = {}
    for p_ in pts:
        mk = str(markers.setdefault(p_["label"], "os^vD"[len(markers) % 5]))
        ax.plot(
            p_["nu"],
            p_["eta"],
            mk,
            mfc="none",
            mec="k",
            ms=7,
            label=f"|η| max, {p_['label']}" if f"e{p_['label']}" not in markers else None,
        )
        markers[f"e{p_['label']}"] = True
        ax.plot(
            p_["nu"],
            p_["zeta"],
            mk,
            mfc="C3",
            mec="k",
            ms=6,
            alpha=0.8,
            label=f"|ζ| max, {p_['label']}" if f"z{p_['label']}" not in markers else None,
        )
        markers[f"z{p_['label']}"] = True
    ax.set_xlim(float(np.min(x)), float(np.max(x)))
    _bounded(ax, 0.45)
    ax.set_xlabel("frequency ratio ν = Ω/ω_s")
    ax.set_ylabel("slosh-mass amplitude r_s/a")
    ax.set_title(
        f"response at y0/a = {forcing:g}: C = {model.C:.3g}, α = {model.alpha:.3g}, "
        f"γ = {model.gamma:g}, p = {model.order}",
        fontsize=10,
    )
    _legend_right(ax)  # outside the axes: inside, it hid the curves
    plot = _save(fig, out / f"{name}.png")
    data = _write_json({"curves": d, "points": pts}, out / f"{name}.json")
    return {"plot": plot, "data": data, "curves": d, "points": pts}
