"""Control design: the Bode plot of the liquid's linear force and moment (:func:`sloshsim.lti.bode_data`)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ._common import _figure, _written

if TYPE_CHECKING:
    from matplotlib.figure import Figure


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
    from matplotlib.ticker import NullFormatter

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
        for n, fm in enumerate(data["modes_hz"]):
            for row in (0, 1):
                axes[row, col].axvline(fm, color="0.6", lw=0.8, ls="--", zorder=0)
            axes[0, col].annotate(
                f"mode {n + 1}",
                (fm, 1.0),
                xycoords=("data", "axes fraction"),
                fontsize=7,
                rotation=90,
                va="top",
                ha="right",
                color="0.4",
            )
    for ax in axes.ravel():
        ax.xaxis.set_minor_formatter(NullFormatter())  # decades only: minor labels overlap
    fig.suptitle(title or f"liquid force and moment for {data['motion']} motion (linear model)")
    return _written(fig, path)
