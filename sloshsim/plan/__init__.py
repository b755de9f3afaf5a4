"""Moves that leave the liquid still: input shapers and optimised rest-to-rest paths (docs/planning.md).

* :func:`shaper` — Singer & Seering's ZV and ZVD shapers and the extra-insensitive
  EI shaper, one per slosh mode (its linear ω_n and damping ratio), convolved;
  ``shaper(model, "zvd").apply(path)`` gives the shaped excitation.
* :func:`rest_to_rest` — the shortest move over a distance (or the move of a given
  duration) whose residual wave stays below a bound (default: every mode at rest)
  and whose peak wave, rate and acceleration stay within theirs, on the
  **nonlinear** modes: a cubic-spline acceleration profile shot through the
  reference engine's equations with exact sensitivities, solved by SLSQP; with
  ``tilt=True`` the tank's pitch is planned too (the total system), with a
  2-vector distance the move in the plane; a 3-vector distance, a ``turn`` about
  the tank's axis or ``lean=True`` (the tank leaned into the apparent gravity)
  plan a move under any rigid motion (:class:`RigidMove`, a RigidMotion).  The result is an excitation
  (:class:`Move`, a Prescribed; :class:`TiltedMove`, a TankMotion) or a
  :class:`PlanarMove`, with ``predicted`` peak and residual wall wave heights
  from an engine's run and ``plot()``.
* :func:`lean` leans any given translation into its apparent gravity (a RigidMove).
* :func:`compare_moves` — the same move as minimum-jerk, shaped and optimised
  moves in the reference engine and in MuJoCo, as a table and a plot.
* :func:`simulate` runs any of them in either engine; :func:`wave_height` and
  :func:`measure` read wall wave heights off a run.
"""

from ._compare import Comparison, compare_moves, linearized, min_jerk_move, shortest_min_jerk
from ._path import Path, min_jerk, sampled_path
from ._rest import bound_limited_time, lean_acceleration, rest_to_rest
from ._result import ENGINES, SETTLE_PERIODS, Move, PlanarMove, TiltedMove, predict, simulate
from ._rigid import RigidMove, lean, peak_lean
from ._shaper import EI_TOLERANCE, KINDS, Shaper, shaper
from ._wave import free_amplitude, measure, wave_factors, wave_height

__all__ = [
    "Comparison",
    "EI_TOLERANCE",
    "ENGINES",
    "KINDS",
    "Move",
    "Path",
    "PlanarMove",
    "RigidMove",
    "SETTLE_PERIODS",
    "Shaper",
    "TiltedMove",
    "bound_limited_time",
    "compare_moves",
    "free_amplitude",
    "lean",
    "lean_acceleration",
    "linearized",
    "measure",
    "min_jerk",
    "min_jerk_move",
    "peak_lean",
    "predict",
    "rest_to_rest",
    "sampled_path",
    "shaper",
    "shortest_min_jerk",
    "simulate",
    "wave_factors",
    "wave_height",
]
