"""Planned moves (:mod:`sloshsim.plan`): a move's path and wall wave, and the comparison of moves."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from ..plan._wave import wave_height
from ._common import _figure, _legend_right, _suptitle, _written

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..plan import Comparison, Move, PlanarMove, TiltedMove


def plot_move(
    move: Move | TiltedMove | PlanarMove, path: str | os.PathLike[str] | None = None, *, title: str | None = None
) -> Figure:
    """A planned move's path (position, rate, acceleration; the pitch of a tilted move) and its wall wave.

    The wave height is that of the move's run (``move.run``, set by
    :meth:`sloshsim.plan.Move.predict`), with the predicted residual as a dashed
    line; the move itself is shaded.  A :class:`~sloshsim.plan.PlanarMove` shows
    both axes.  :meth:`sloshsim.plan.Move.plot` draws this.

    Parameters
    ----------
    move : Move, TiltedMove or PlanarMove
    path : str or path-like, optional
        Also write the figure there (PNG), atomically.
    title : str, optional
        Default: the method, the distance and the duration.

    Returns
    -------
    matplotlib.figure.Figure
    """
    T = move.duration
    end = float(move.run.t[-1]) if move.run is not None else T * 1.2
    t = np.linspace(0.0, end, 1500)
    s = move.sample(t)
    # A TiltedMove (a TankMotion) has a pitch, a PlanarMove a cross axis: both sample 6 columns.
    tilted = hasattr(move, "pitch")
    planar = hasattr(move, "cross")
    rows = 4 + (1 if tilted else 0)
    fig = _figure(7.5, 1.9 * rows + 0.6)
    ax = fig.subplots(rows, 1, sharex=True)
    labels = ("position, m", "rate, m/s", "acceleration, m/s²")
    for k in range(3):
        ax[k].plot(t, s[:, k], color="C0", label="y (excitation axis)" if planar else None)
        if planar:
            ax[k].plot(t, s[:, 3 + k], color="C1", label="x (cross axis)")
        ax[k].set_ylabel(labels[k])
    if planar:
        _legend_right(ax[0])
    if tilted:
        ax[3].plot(t, np.degrees(s[:, 3]), color="C2")
        ax[3].set_ylabel("pitch, deg")
    wa = ax[-1]
    if move.run is not None:
        p = move.predicted
        wa.plot(move.run.t, wave_height(move.run) * 1000.0, color="C3", label=f"wall wave ({p['engine']} run)")
        wa.axhline(p["residual_wave_m"] * 1000.0, color="0.5", lw=0.8, ls="--", label="residual after the move")
        wa.legend(fontsize=8, loc="upper right")
        wa.set_title(
            f"{p['engine']}: peak wave {p['peak_wave_m'] * 1000:.2f} mm, residual {p['residual_wave_m'] * 1000:.3g} mm",
            fontsize=9,
        )
    else:
        wa.text(0.5, 0.5, "not predicted (Move.predict(model))", ha="center", va="center", transform=wa.transAxes)
    wa.set_ylabel("wall wave, mm")
    wa.set_xlabel("time, s")
    for a in ax:
        a.axvspan(0.0, T, color="0.93", zorder=0)
    _suptitle(fig, title or f"{move.method} move over {np.round(move.distance, 4)} m in {T:.3f} s (shaded: the move)")
    return _written(fig, path)


def plot_move_comparison(cmp: Comparison, path: str | os.PathLike[str] | None = None) -> Figure:
    """The moves of :func:`sloshsim.plan.compare_moves`: acceleration profiles, wall waves, residuals.

    Top: each move's tank acceleration.  Middle: the wall wave height of each
    move's run in each engine (solid: the first engine, dashed: the second).
    Bottom: the residual wall wave per move and engine (log scale).
    :meth:`sloshsim.plan.Comparison.plot` draws this.

    Parameters
    ----------
    cmp : Comparison
    path : str or path-like, optional
        Also write the figure there (PNG), atomically.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure(8.5, 9.5)
    ax = fig.subplots(3, 1)
    end = max(float(run.t[-1]) for run in cmp.runs.values())
    t = np.linspace(0.0, end, 2000)
    for k, (name, mv) in enumerate(cmp.moves.items()):
        c = f"C{k}"
        ax[0].plot(t, mv.sample(t)[:, 2], color=c, label=f"{name} ({mv.duration:.3f} s)")
        for e, ls in zip(cmp.engines, ("-", "--")):
            run = cmp.runs.get((name, e))
            if run is not None:
                ax[1].plot(
                    run.t,
                    wave_height(run, cmp.model) * 1000.0,
                    color=c,
                    ls=ls,
                    lw=1.1,
                    label=f"{name}, {e}" if k == 0 or e == cmp.engines[0] else None,
                )
    ax[0].set_ylabel("tank acceleration, m/s²")
    _legend_right(ax[0])
    ax[1].set_ylabel("wall wave height, mm")
    ax[1].set_xlabel("time, s (solid: reference engine, dashed: MuJoCo)")
    _legend_right(ax[1])
    names = [r["method"] for r in cmp.rows]
    x = np.arange(len(names))
    width = 0.8 / len(cmp.engines)
    for j, e in enumerate(cmp.engines):
        vals = [max(r[e + "_residual_wave_m"] * 1000.0, 1e-9) for r in cmp.rows]
        ax[2].bar(x + (j - 0.5 * (len(cmp.engines) - 1)) * width, vals, width, label=e)
    ax[2].set_yscale("log")
    ax[2].set_xticks(x, names, fontsize=8, rotation=12)
    ax[2].set_ylabel("residual wall wave, mm")
    _legend_right(ax[2])
    s = cmp.settings
    _suptitle(
        fig,
        f"{s.get('distance_m')} m move, bounds v <= {s.get('max_velocity')} m/s, a <= {s.get('max_acceleration')} m/s²",
    )
    return _written(fig, path)
