"""The same move four ways (minimum jerk, ZV- and ZVD-shaped, optimised) in both engines.

Every move goes the same distance within the same bounds.  Without a duration,
the minimum-jerk move is the shortest one within the bounds, the shaped moves
shape it (their positive impulses keep its rate and acceleration bounds) and
end later by the shaper's delay, and the optimised move is the shortest that
leaves the liquid at rest.  With a duration, every move takes it (the shaped
ones shape a shorter minimum-jerk move).  The optimiser's move planned on the
linearized modes (C = α = 0) is run on the nonlinear model beside them: what
ignoring the amplitude-dependent frequency costs.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast, overload

from .. import _validate as v
from ..liquid import LiquidModel
from ..model import BauerModel
from ..system import check_model
from ._optimize import MIN_JERK_PEAK_ACCELERATION, MIN_JERK_PEAK_VELOCITY
from ._path import min_jerk
from ._rest import rest_to_rest
from ._result import ENGINES, Engine, Move, _path_of, simulate
from ._shaper import KINDS, ShaperKind, shaper
from ._wave import Model, measure, modes_of

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .._typing import Tank
    from ..trajectory import Trajectory

__all__ = ["Comparison", "compare_moves", "linearized", "min_jerk_move"]


@overload
def linearized(model: BauerModel) -> BauerModel: ...
@overload
def linearized(model: LiquidModel) -> LiquidModel: ...
def linearized(model: Model) -> Model:
    """The model with its modes' nonlinearity removed (C = α = 0): linear theory's slosh masses."""
    return cast(Model, check_model(model).linearized())


def min_jerk_move(distance: float, duration: float) -> Move:
    """The minimum-jerk rest-to-rest move as an excitation."""
    return Move.from_path(min_jerk(distance, duration), method="min-jerk")


def shortest_min_jerk(
    distance: float, max_velocity: float | None = None, max_acceleration: float | None = None
) -> float:
    """The duration of the shortest minimum-jerk move within the bounds, s."""
    T = 0.0
    if max_velocity is not None:
        T = max(T, MIN_JERK_PEAK_VELOCITY * distance / max_velocity)
    if max_acceleration is not None:
        T = max(T, math.sqrt(MIN_JERK_PEAK_ACCELERATION * distance / max_acceleration))
    return T


@dataclass(frozen=True)
class Comparison:
    """Rows of moves with their slosh in each engine.

    Attributes
    ----------
    rows : list of dict
        ``method``, ``duration_s``, ``peak_velocity_m_s``, ``peak_acceleration_m_s2``, and per
        engine ``<engine>_peak_wave_m``, ``<engine>_residual_wave_m``.
    moves : dict method → Move; runs : dict (method, engine) → Trajectory.
    """

    rows: list[dict[str, Any]]
    moves: dict[str, Move] = field(repr=False)
    runs: dict[tuple[str, str], Trajectory] = field(repr=False)
    engines: tuple[Engine, ...] = ENGINES
    model: Model | None = field(default=None, repr=False)
    settings: dict[str, Any] = field(default_factory=dict)

    def table(self) -> str:
        """The rows as a fixed-width text table (mm, s)."""
        eng = self.engines
        head = (
            f"{'move':<26}{'duration s':>11}"
            + "".join(f"{'peak ' + e[:3]:>11}" for e in eng)
            + "".join(f"{'resid ' + e[:3]:>12}" for e in eng)
            + f"{'resid/min-jerk':>16}"
        )
        unit = (
            f"{'':<26}{'':>11}"
            + "".join(f"{'mm':>11}" for _ in eng)
            + "".join(f"{'mm':>12}" for _ in eng)
            + f"{'(' + eng[0] + ')':>16}"
        )
        lines = [head, unit]
        base = next((r for r in self.rows if r["method"] == "min-jerk"), None)
        for r in self.rows:
            peaks = "".join(f"{r[e + '_peak_wave_m'] * 1000:11.3f}" for e in eng)
            res = "".join(f"{r[e + '_residual_wave_m'] * 1000:12.4g}" for e in eng)
            rel = r[eng[0] + "_residual_wave_m"] / base[eng[0] + "_residual_wave_m"] if base else math.nan
            lines.append(f"{r['method']:<26}{r['duration_s']:11.4f}{peaks}{res}{rel:16.3g}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {"settings": dict(self.settings), "engines": list(self.engines), "rows": [dict(r) for r in self.rows]}

    def plot(self, path: str | os.PathLike[str] | None = None) -> Figure:
        """Acceleration profiles, wall wave heights (both engines), residuals; the matplotlib Figure.

        ``path``: also write it there (PNG).  Drawn by :func:`sloshsim.figures.plot_move_comparison`.
        """
        from .. import figures

        return figures.plot_move_comparison(self, path)


def compare_moves(
    model: Model,
    distance: float,
    *,
    duration: float | None = None,
    max_velocity: float | None = None,
    max_acceleration: float | None = None,
    max_wave: float | None = None,
    residual: float | None = None,
    shapers: Sequence[ShaperKind] = ("zv", "zvd"),
    engines: Sequence[Engine] = ENGINES,
    linear: bool = True,
    tank: Tank | None = None,
) -> Comparison:
    """Plan and run the same straight move as minimum-jerk, shaped and optimised moves.

    Parameters
    ----------
    model : BauerModel or LiquidModel
    distance : float
        m (> 0).
    duration : float, optional
        s; default: the shortest minimum-jerk move within the bounds (and the shortest optimised one).
    max_velocity, max_acceleration, max_wave, residual : float, optional
        As :func:`~sloshsim.plan.rest_to_rest` (max_wave and residual bind the optimised move only).
    shapers : sequence of ``"zv"``, ``"zvd"``, ``"ei"``
        Shaped versions of the minimum-jerk move, one shaper per mode of the model.
    engines : sequence of ``"reference"``, ``"mujoco"``
    linear : bool
        Also the optimised move planned on the linearized modes, run on the model.

    Returns
    -------
    Comparison
        ``table()`` prints it, ``plot()`` draws it, ``to_dict()`` for JSON.
    """
    D = v.positive("distance", distance)
    engines = tuple(v.choice("engines", e, ENGINES) for e in engines)
    if not engines:
        raise ValueError("engines must name at least one engine ('reference', 'mujoco')")
    for k in shapers:
        v.choice("shapers", k, KINDS)
    modes = modes_of(model)
    t0 = time.perf_counter()
    if duration is None:
        T = shortest_min_jerk(D, max_velocity, max_acceleration)
        if T == 0.0:
            raise ValueError("duration must be given, or max_velocity or max_acceleration (got none of them)")
        opt = rest_to_rest(
            model,
            D,
            max_wave=max_wave,
            residual=residual,
            tank=tank,
            max_velocity=max_velocity,
            max_acceleration=max_acceleration,
        )
    else:
        T = v.positive("duration", duration)
        opt = rest_to_rest(
            model,
            D,
            duration=T,
            max_wave=max_wave,
            residual=residual,
            tank=tank,
            max_velocity=max_velocity,
            max_acceleration=max_acceleration,
        )
    plan_time = time.perf_counter() - t0
    moves = {"min-jerk": min_jerk_move(D, T)}
    for k in shapers:
        sh = shaper(model, k)
        base_T = T if duration is None else T - sh.delay
        if base_T <= 0:
            continue
        moves[f"{k.upper()}-shaped"] = sh.apply(min_jerk(D, base_T))
    if linear:
        try:
            # The shortest linear move, or the linear move of the duration (None: rest_to_rest's default).
            lin = rest_to_rest(
                linearized(model),
                D,
                duration=None if duration is None else T,
                tank=tank,
                max_velocity=max_velocity,
                max_acceleration=max_acceleration,
            )
            moves["optimized (linear model)"] = Move.from_path(_path_of(lin), method="optimized (linear model)")
        except ValueError:
            pass
    moves["optimized"] = opt
    settle = 3.0 * modes[0].natural_period
    horizon = max(mv.duration for mv in moves.values()) + settle
    runs: dict[tuple[str, str], Trajectory] = {}
    rows: list[dict[str, Any]] = []
    for name, mv in moves.items():
        path = _path_of(mv)
        row: dict[str, Any] = {
            "method": name,
            "duration_s": mv.duration,
            "peak_velocity_m_s": path.peak_velocity,
            "peak_acceleration_m_s2": path.peak_acceleration,
        }
        for e in engines:
            run = simulate(model, mv, horizon, engine=e)
            runs[(name, e)] = run
            m = measure(run, mv.duration, model, tank=tank)
            row[e + "_peak_wave_m"] = m["peak_wave_m"]
            row[e + "_residual_wave_m"] = m["residual_wave_m"]
        rows.append(row)
    settings = {
        "distance_m": D,
        "duration_s": duration,
        "max_velocity": max_velocity,
        "max_acceleration": max_acceleration,
        "max_wave": max_wave,
        "residual": residual,
        "modes": len(modes),
        "shapers": list(shapers),
        "planning_time_s": plan_time,
        "residual_window_s": settle,
    }
    return Comparison(rows, moves, runs, engines, model, settings)
