"""Plots: every plot of sloshsim — runs, response curves, regime maps, fits, moves, the demo, Bauer's Figs. 3–7.

Everything here draws with :class:`matplotlib.figure.Figure` directly (no
pyplot), so it works headless and never touches a user's interactive backend.
Every plot is written atomically (:func:`sloshsim._io.atomic_path`).

Two kinds of function:

* the plots of result objects, ``plot_<thing>(obj, path=None, **options)`` (and
  :func:`bode_figure`): they return the :class:`~matplotlib.figure.Figure` and,
  given ``path``, also write it there, atomically, its format by the suffix.  The objects' own ``plot()`` (:meth:`sloshsim.Trajectory.plot`,
  :meth:`sloshsim.RegimeMap.plot`, the calibration fits', the planned moves',
  :meth:`sloshsim.axisym.FillSweep.plot`) call them, importing this package when
  called; the modules here import those objects' modules only for type checking,
  so the import graph has no circle;
* the figures that compute what they draw (:func:`response_figure`,
  :func:`regime_figure`, :func:`figure3` …): they write PNG and JSON into a folder
  and return the numbers they drew, so tests check data, not pixels.

Layout (private submodules, everything public re-exported here):

* ``_common`` — the headless figure, atomic PNG/JSON writes, the labels kept with the data;
* ``_run`` — one run: :func:`summarize`, :func:`summary_text`, :func:`plot_trajectory`,
  :func:`compare`;
* ``_response`` — :func:`response_data`, :func:`nonplanar_tracks`, :func:`response_figure`;
* ``_regimes`` — :func:`plot_regime_map`, :func:`regime_map_rows`, :func:`dropped_reason`,
  :func:`regime_figure`;
* ``_calibration`` — the fits of :mod:`sloshsim.calibrate`: :func:`plot_response_fit`,
  :func:`plot_backbone_fit`, :func:`plot_record_fit`;
* ``_plan`` — planned moves: :func:`plot_move`, :func:`plot_move_comparison`;
* ``_control`` — :func:`bode_figure` of :func:`sloshsim.lti.bode_data`;
* ``_tanks`` — :func:`plot_fill_sweep` of :func:`sloshsim.axisym.fill_sweep`;
* ``_demo`` — :func:`demo`, the README's first command;
* ``_paper`` — Bauer's Figs. 3–7 (:func:`figure3` … :func:`figure7`, :func:`make_all`)
  and the paper's model and constants.
"""

from ._calibration import plot_backbone_fit, plot_record_fit, plot_response_fit
from ._control import bode_figure
from ._demo import demo
from ._paper import (
    FIGURES,
    PAPER_FORCING,
    PAPER_FORCINGS,
    PAPER_GAMMA,
    PAPER_TANK,
    exact_rotary_branch,
    figure3,
    figure4,
    figure5,
    figure6,
    figure7,
    make_all,
    paper_model,
)
from ._plan import plot_move, plot_move_comparison
from ._regimes import dropped_reason, plot_regime_map, regime_figure, regime_map_rows
from ._response import nonplanar_tracks, response_data, response_figure
from ._run import compare, plot_trajectory, summarize, summary_text
from ._tanks import plot_fill_sweep

__all__ = [
    "plot_trajectory",
    "summarize",
    "summary_text",
    "compare",
    "demo",
    "response_data",
    "response_figure",
    "nonplanar_tracks",
    "plot_regime_map",
    "regime_map_rows",
    "dropped_reason",
    "regime_figure",
    "plot_response_fit",
    "plot_backbone_fit",
    "plot_record_fit",
    "plot_move",
    "plot_move_comparison",
    "bode_figure",
    "plot_fill_sweep",
    "exact_rotary_branch",
    "paper_model",
    "figure3",
    "figure4",
    "figure5",
    "figure6",
    "figure7",
    "make_all",
    "FIGURES",
    "PAPER_TANK",
    "PAPER_FORCING",
    "PAPER_FORCINGS",
    "PAPER_GAMMA",
]
