"""Calibration results (:mod:`sloshsim.calibrate`): a response fit, a backbone fit, a record fit, data against model."""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

import numpy as np

from .. import response
from ._common import _figure, _legend_right, _suptitle, _written

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..calibrate import BackboneFit, RecordFit, ResponseFit


def plot_response_fit(
    fit: ResponseFit, path: str | os.PathLike[str] | None = None, *, fig: Figure | None = None
) -> Figure:
    """A response fit (:func:`sloshsim.calibrate.fit_response`): amplitude against ν, one panel per excitation level.

    The measured points (in-plane and out-of-plane), the fitted model's harmonic
    balance (stable solutions coloured, unstable grey) with its regimes as
    background bands, the exact periodic orbits of the check, and the observed
    regimes on the axis.  :meth:`sloshsim.calibrate.ResponseFit.plot` draws this.

    Parameters
    ----------
    fit : ResponseFit
    path : str or path-like, optional
        Also write the figure there (PNG), atomically.
    fig : Figure, optional
        Draw into this figure (or SubFigure) instead of a new one.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..calibrate import _hb

    levels = np.unique(fit.forcing)
    if fig is None:
        fig = _figure(10.5, 3.6 * len(levels))
    axes = fig.subplots(len(levels), 1, squeeze=False)[:, 0]
    to_m = fit.unit_scale
    label_m = {"wave_m": "wall wave x̄_w, mm", "cg_m": "liquid c.g. amplitude, mm"}.get(
        fit.amplitude_kind, "slosh-mass amplitude, mm"
    )
    colors = {"planar": "C0", "rotary": "C3", "erratic": "C7"}
    for ax, f in zip(axes, levels):
        sel = fit.forcing == f
        nus = fit.nu[sel]
        lo, hi = np.nanmin(nus) - 0.03, np.nanmax(nus) + 0.03
        grid = np.linspace(lo, hi, 301)
        sol = _hb.solutions(fit.model, float(f), grid, nonplanar=True)
        # The fitted model's regimes (harmonic balance, slow-flow stability) as background bands.
        pm, rm = _hb.margins(sol)
        labels = [_hb.label(a, b) for a, b in zip(pm, rm)]
        shade = {"erratic": "0.85", "rotary": "#f6c9c3", "planar+rotary": "#ddd0ee"}
        k0 = 0
        for k in range(1, len(grid) + 1):
            if k == len(grid) or labels[k] != labels[k0]:
                if labels[k0] in shade:
                    ax.axvspan(
                        grid[k0],
                        grid[min(k, len(grid) - 1)],  # up to the next band: no gap between two
                        color=shade[labels[k0]],
                        lw=0,
                        zorder=0,
                        label=f"model: {labels[k0]}"
                        if labels[k0] not in [t.get_label()[7:] for t in ax.patches]
                        else None,
                    )
                k0 = k
        for kind, rows, growth, col in (
            ("planar", sol.planar, sol.planar_growth, "C0"),
            ("rotary", sol.nonplanar, sol.nonplanar_growth, "C3"),
        ):
            x_list, y_list, st_list = [], [], []
            for g, X, gr in zip(grid, rows, growth):
                for x, s in zip(X, gr):
                    x_list.append(g)
                    y_list.append(math.hypot(x[0], x[1]))
                    st_list.append(s <= _hb.STABLE_TOL)
            xs, ys, st = np.asarray(x_list), np.asarray(y_list), np.asarray(st_list)
            if xs.size:
                ax.plot(xs[st], 1e3 * to_m * ys[st], ".", ms=2, color=col, label=f"harmonic balance, stable {kind}")
                unstable = "harmonic balance, unstable"
                named = any(ln.get_label() == unstable for ln in ax.lines) or not np.any(~st)
                ax.plot(xs[~st], 1e3 * to_m * ys[~st], ".", ms=1, color="0.65", label=None if named else unstable)
            if kind == "rotary" and xs.size:
                cr = np.array([math.hypot(x[2], x[3]) for X in rows for x in X])
                ax.plot(
                    xs[st],
                    1e3 * to_m * cr[st],
                    ".",
                    ms=2,
                    color="C1",
                    label="harmonic balance, stable rotary (out-of-plane)",
                )
        for kind, marker in (("planar", "o"), ("rotary", "^")):
            m = sel & (fit.kind == kind)
            if np.any(m):
                ax.plot(
                    fit.nu[m],
                    1e3 * fit.amplitude[m],
                    marker,
                    mfc="none",
                    color=colors[kind],
                    label=f"measured, {kind} (in-plane)",
                )
        m = sel & (fit.kind == "rotary") & np.isfinite(fit.cross)
        if np.any(m):
            ax.plot(fit.nu[m], 1e3 * fit.cross[m], "v", mfc="none", color="C1", label="measured, out-of-plane")
        if fit.exact is not None:
            exact_rows = fit.exact.rows[sel[fit.exact.rows]]
            in_level = np.isin(fit.exact.rows, exact_rows)
            ax.plot(
                fit.nu[exact_rows],
                1e3 * fit.exact.amplitude_exact[in_level],
                "x",
                color="k",
                ms=4,
                label="exact periodic orbit",
            )
        obs = sel & (fit.regime != "")
        for lab in ("planar", "rotary", "erratic"):
            m = obs & (fit.regime == lab)
            if np.any(m):
                ax.plot(
                    fit.nu[m],
                    np.zeros(np.sum(m)),
                    "|",
                    ms=14,
                    mew=2,
                    color=colors[lab],
                    label=f"observed regime: {lab}",
                )
        ax.set_xlim(lo, hi)
        ax.set_ylim(bottom=-0.02 * ax.get_ylim()[1])
        ax.set_xlabel("frequency ratio ν = Ω/ω_s (fitted ω_s)")
        ax.set_ylabel(label_m)
        ax.set_title(f"y0/a = {f:.4g}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    p = fit.params
    _suptitle(fig, "response fit: " + ", ".join(f"{k} = {p[k]:.5g}" for k in fit.names))
    return _written(fig, path)


def plot_backbone_fit(
    fit: BackboneFit, path: str | os.PathLike[str] | None = None, *, fig: Figure | None = None
) -> Figure:
    """A backbone fit (:func:`sloshsim.calibrate.fit_backbone`): frequency and damping against amplitude.

    Left: the measured backbone (±2 standard errors) with the fitted model's exact
    free orbits, its harmonic-balance backbone and the start model's.  Right: the
    damping ratio each segment's decay implies, the fitted constant γ_s and the
    fitted trend in amplitude.  :meth:`sloshsim.calibrate.BackboneFit.plot` draws this.

    Parameters
    ----------
    fit : BackboneFit
    path : str or path-like, optional
        Also write the figure there (PNG), atomically.
    fig : Figure, optional
        Draw into this figure (or SubFigure) instead of a new one.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..response import FreeOrbits

    if fig is None:
        fig = _figure(10.0, 5.0)
    ax1, ax2 = fig.subplots(1, 2)
    m = fit.measured
    w_s = fit.model.omega
    top = 1.1 * float(np.max(m.amplitude))
    A = np.linspace(0.0, top, 200)
    ax1.errorbar(
        m.amplitude,
        m.omega / w_s,
        xerr=2 * m.amplitude_se,
        yerr=2 * m.omega_se / w_s,
        fmt="o",
        ms=3,
        color="k",
        mfc="none",
        lw=0.8,
        label="measured (±2 s.e.)",
    )
    fam = FreeOrbits(fit.model, top)
    ax1.plot(A[1:], fam.ratio(A[1:]), color="C3", label="fitted model, exact free orbits")
    ax1.plot(A, response.backbone(fit.model, A), "--", color="C0", label="fitted model, harmonic balance")
    ax1.plot(
        A,
        response.backbone(fit.start_model, A) * fit.start_model.omega / w_s,
        color="0.6",
        lw=0.8,
        label="start model (harmonic balance)",
    )
    ax1.set_xlabel("amplitude of η = y_s/a (first harmonic)")
    ax1.set_ylabel("ω / ω_s (fitted ω_s)")
    ax1.set_title("backbone: frequency against amplitude", fontsize=9)
    ax1.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    ax2.errorbar(
        m.amplitude,
        fit.damping,
        yerr=2 * fit.damping_se,
        fmt="o",
        ms=3,
        color="k",
        mfc="none",
        lw=0.8,
        label="γ implied by each segment's decay (±2 s.e.)",
    )
    g0 = fit.params["gamma"]
    ax2.axhline(g0, color="C3", label=f"constant γ_s = {g0:.4g}")
    mean_a2 = float(np.average(m.amplitude**2, weights=1 / fit.damping_se**2))
    ax2.plot(
        A,
        g0 + fit.damping_slope * (A**2 - mean_a2),
        "--",
        color="C1",
        label=f"γ0 + γ2 (A² − ⟨A²⟩), γ2 = {fit.damping_slope:.3g}",
    )
    ax2.set_xlabel("amplitude of η = y_s/a (first harmonic)")
    ax2.set_ylabel("damping ratio")
    ax2.set_title("damping against amplitude", fontsize=9)
    # below the axes: the error bars of small amplitudes reach the top and the bottom
    ax2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    _suptitle(fig, "free-decay backbone: " + ", ".join(f"{k} = {fit.params[k]:.5g}" for k in fit.names))
    return _written(fig, path)


def plot_record_fit(fit: RecordFit, path: str | os.PathLike[str] | None = None, *, fig: Figure | None = None) -> Figure:
    """A record fit (:func:`sloshsim.calibrate.fit_record`): the record against the fitted model's prediction.

    Top: the smoothed tank displacement and its acceleration.  Then each stream
    (force, wave, centre of mass), measured against predicted, and last the residuals over each
    stream's RMS in the window; the fitted window is shaded.
    :meth:`sloshsim.calibrate.RecordFit.plot` draws this.

    Parameters
    ----------
    fit : RecordFit
    path : str or path-like, optional
        Also write the figure there (PNG), atomically.
    fig : Figure, optional
        Draw into this figure (or SubFigure) instead of a new one.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = 1 + 2 * len(fit.streams)
    if fig is None:
        fig = _figure(9.0, 1.2 + 1.9 * (1 + len(fit.streams)) + 1.1 * len(fit.streams))
    # Each stream, then its residual right below it (one panel each: drawn together, one hid the other).
    axes = fig.subplots(n, 1, sharex=True, height_ratios=[1.0] + [1.0, 0.6] * len(fit.streams))
    t = fit.t
    axes[0].plot(t, 1e3 * fit.displacement, lw=1, color="0.3", label="tank y_T, mm (smoothing spline)")
    axes[0].set_ylabel("y_T, mm")
    ax2 = axes[0].twinx()
    ax2.plot(t, fit.acceleration, lw=0.6, color="C2", label="tank ÿ_T, m/s² (right axis)")
    ax2.set_ylabel("ÿ_T, m/s²", color="C2")
    axes[0].set_zorder(ax2.get_zorder() + 1)
    axes[0].patch.set_visible(False)
    _legend_right(
        axes[0], axes[0].get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0], bbox_to_anchor=(1.1, 1.0)
    )
    units = {"force": ("F_y, N", 1.0), "wave": ("wall wave, mm", 1e3), "cg": ("liquid c.g., mm", 1e3)}
    for j, s in enumerate(fit.streams):
        ax, rax = axes[1 + 2 * j], axes[2 + 2 * j]
        lab, k = units[s]
        ax.plot(t, k * fit.data[s], ".", ms=1.5, color="0.55", label="measured")
        ax.plot(t, k * fit.prediction[s], lw=1, color="C3", label="fitted model")
        ax.set_ylabel(lab)
        _legend_right(ax, markerscale=4)
        rms = np.sqrt(np.mean(np.square(fit.data[s][fit.mask] - fit.params[f"{s}_offset"])))  # in the window
        rax.plot(t, (fit.prediction[s] - fit.data[s]) / rms, lw=0.6, color=f"C{j}", label=f"{s}: residual / data RMS")
        rax.axhline(0.0, color="0.3", lw=0.6)
        rax.set_ylabel(f"{s} residual\n/ data RMS")
        _legend_right(rax)
    axes[-1].set_xlabel("time, s")
    for a in axes:
        a.axvspan(*fit.window, color="C0", alpha=0.07, lw=0)
        a.grid(alpha=0.3)
    _suptitle(
        fig, "record fit (shaded: the fitted window): " + ", ".join(f"{k} = {fit.params[k]:.6g}" for k in fit.names)
    )
    return _written(fig, path)
