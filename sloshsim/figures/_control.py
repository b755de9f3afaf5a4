"""Control design: the Bode plot of the liquid's linear force and moment (:func:`sloshsim.lti.bode_data`)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import _figure, _suptitle, _written

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .._typing import FloatArray


def _log_ticks(axis: Any, lo: float, hi: float) -> None:
    """Enough labelled ticks on a log axis: decades (10ⁿ) if it spans three, else 1-2-5 or 1…9 as plain numbers.

    Matplotlib's default labels only the decades: a span of one decade or less had one label, or none.
    """
    from matplotlib.ticker import FuncFormatter, LogFormatterSciNotation, LogLocator, NullFormatter

    if lo <= 0 or hi <= lo:
        return
    decades = np.log10(hi / lo)
    if decades >= 3:
        axis.set_major_locator(LogLocator(base=10, subs=(1.0,)))
        axis.set_major_formatter(LogFormatterSciNotation())
    else:
        subs = (1.0, 2.0, 5.0) if decades >= 0.8 else tuple(float(k) for k in range(1, 10))
        axis.set_major_locator(LogLocator(base=10, subs=subs))
        axis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:g}"))
    axis.set_minor_formatter(NullFormatter())


def _mode_axis(ax: Any, modes: FloatArray, span: tuple[float, float]) -> None:
    """The modes' numbers above ``ax``, on a top axis at their frequencies: off the curves' peaks.

    A label that would run into the previous one is left out (the dashed line stays):
    the higher modes crowd together on a log axis.
    """
    from matplotlib.ticker import NullLocator

    lo, hi = span
    inside = [(n, fm) for n, fm in enumerate(modes) if lo <= fm <= hi]
    # at least 0.15 in between two labels (a two-digit number at 9 pt), of an axes about 4.2 in wide
    gap = 0.15 / 4.2 * np.log10(hi / lo) if hi > lo > 0 else 0.0
    shown: list[tuple[int, float]] = []
    for n, fm in inside:
        if not shown or np.log10(fm / shown[-1][1]) >= gap:
            shown.append((n, fm))
    top = ax.secondary_xaxis("top")
    top.set_xticks([fm for _, fm in shown], [f"{n + 1}" for n, _ in shown], fontsize=9)
    top.xaxis.set_minor_locator(NullLocator())
    top.set_xlabel("slosh mode", fontsize=9)


def bode_figure(
    data: Mapping[str, Any], path: str | os.PathLike[str] | None = None, *, title: str | None = None
) -> Figure:
    """Bode plot of :func:`sloshsim.lti.bode_data`'s result: magnitude and phase of force and moment.

    One column per output (``data["units"]``'s keys: force, then moment), the
    slosh modes' frequencies as dashed lines; a pole (an infinite magnitude) is
    a gap in the curves.  :func:`sloshsim.lti.bode_figure` draws this.

    Parameters
    ----------
    data : dict
        What :func:`sloshsim.lti.bode_data` returns.
    path : str or path-like, optional
        Also write the figure there (PNG), atomically.
    title : str, optional
        Default: the motion, and that the model is linear.

    Returns
    -------
    matplotlib.figure.Figure
    """
    f = np.asarray(data["frequency_hz"])
    fig = _figure(10.0, 6.5)
    axes = fig.subplots(2, 2, sharex=True)
    for col, output in enumerate(data["units"]):
        mag = np.asarray(data[output]["magnitude"])
        ph = np.asarray(data[output]["phase_deg"])
        axes[0, col].loglog(f, np.where(np.isfinite(mag) & (mag > 0), mag, np.nan), lw=1.3)  # a pole: a gap
        axes[1, col].semilogx(f, ph, lw=1.3)
        axes[0, col].set_title(
            f"{'lateral force F_y' if output == 'force' else 'pitch moment M'} per unit "
            f"{'displacement' if data['motion'] == 'lateral' else 'pitch angle'}"
        )
        axes[0, col].set_ylabel(f"|H|, {data['units'][output]}")
        axes[1, col].set_ylabel("phase, degrees")
        axes[1, col].set_xlabel("frequency, Hz")
        axes[1, col].set_yticks([-180, -90, 0, 90, 180])
        for fm in data["modes_hz"]:
            for row in (0, 1):
                axes[row, col].axvline(fm, color="0.6", lw=0.8, ls="--", zorder=0)
        _mode_axis(axes[0, col], np.asarray(data["modes_hz"], dtype=float), (float(f.min()), float(f.max())))
    for ax in axes.ravel():
        _log_ticks(ax.xaxis, *ax.get_xlim())
    for ax in axes[0]:
        _log_ticks(ax.yaxis, *ax.get_ylim())
    _suptitle(fig, title or f"liquid force and moment for {data['motion']} motion (linear model)", fontsize=11)
    return _written(fig, path)
