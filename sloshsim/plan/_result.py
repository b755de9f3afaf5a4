"""Planned moves as excitations, their simulation in either engine, their predicted slosh.

A straight move is a :class:`Move`, a :class:`~sloshsim.Prescribed` excitation
(acceleration, displacement and rate of a :class:`~sloshsim.plan.Path`) that
every engine runs; a tilted move a :class:`TiltedMove`, a
:class:`~sloshsim.TankMotion` of two such paths; a move in the plane a
:class:`PlanarMove` of two axes, which :func:`simulate` runs (the engines'
own tank moves along one axis).  ``predicted`` holds the peak and residual wall
wave heights of the move simulated by an engine (``engine`` in it), not the
optimizer's own numbers.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, TypeVar, get_args

import numpy as np

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..excitation import Excitation, Prescribed
from ..motion import TankMotion
from ..rigid import RigidMotion
from ._path import Path, _path_of
from ._planar import simulate_planar
from ._wave import Model, measure, modes_of, wave_height

if TYPE_CHECKING:
    from typing import Self

    from matplotlib.figure import Figure

    from .._typing import Tank
    from ..reference import Initial
    from ..trajectory import Trajectory
    from ._rigid import RigidMove
    from ._shaper import Shaper

#: The engine a move is simulated in.
Engine: TypeAlias = Literal["reference", "mujoco"]

__all__ = ["Move", "TiltedMove", "PlanarMove", "simulate", "predict", "SETTLE_PERIODS", "ENGINES"]

ENGINES: tuple[Engine, ...] = get_args(Engine)
#: The residual is the largest wave in this many periods of the first mode after the move.
SETTLE_PERIODS = 3.0
#: Output samples per period of the fastest mode in predictions.
SAMPLES_PER_PERIOD = 60


def _path_dict(path: Path) -> dict[str, float]:
    return {
        "duration_s": path.duration,
        "distance_m": path.distance,
        "peak_velocity_m_s": path.peak_velocity,
        "peak_acceleration_m_s2": path.peak_acceleration,
    }


@dataclass(frozen=True)
class Move(Prescribed):
    """A planned straight move: a Prescribed excitation along the excitation axis y.

    Besides Prescribed's attributes:

    Attributes
    ----------
    path : Path or None
        y(t), m, from rest at t = 0 to rest at ``duration`` (:meth:`from_path` and the
        planners set it; a Move made without one cannot be timed, sampled or predicted).
    method : str
        ``"optimized"``, ``"min-jerk"``, ``"zvd-shaped"``, …
    predicted : dict
        ``peak_wave_m`` (largest wall wave during the move), ``residual_wave_m``
        (largest in the SETTLE_PERIODS first-mode periods after it), ``residual_bound_m``
        (the free-swing bound of the end state), ``engine``; empty until predicted
        (:meth:`predict`).
    shaper, base : Shaper or None, Path or None
        The shaper and the unshaped path of a shaped move (else None).
    info : dict
        The planner's report (bounds, iterations, the optimizer's own residual, time).
    """

    path: Path | None = None
    method: str = "path"
    predicted: dict[str, Any] = field(default_factory=dict)
    shaper: Shaper | None = None
    base: Path | None = None
    info: dict[str, Any] = field(default_factory=dict)
    run: Trajectory | None = field(default=None, compare=False, repr=False)

    @classmethod
    def from_path(cls, path: Path, *, method: str = "path", **kw: Any) -> Self:
        """The excitation of ``path`` (fast scalar evaluation for the engines)."""
        breaks = tuple(float(b) for b in path.ppoly.x)
        acc, disp, vel = path.functions()  # with their piecewise polynomials: the compiled physics runs them
        return cls(acc, disp=disp, vel=vel, name=method, breakpoints=breaks, path=path, method=method, **kw)

    @property
    def duration(self) -> float:
        """End of the move, s (it starts at 0)."""
        return _path_of(self).end

    @property
    def distance(self) -> float:
        return _path_of(self).distance

    def sample(self, t: ArrayLike) -> FloatArray:
        """(len(t), 3): y (m), ẏ (m/s), ÿ (m/s²)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        path = _path_of(self)
        return np.column_stack([path.displacement(t), path.velocity(t), path.acceleration(t)])

    def predict(self, model: Model, *, engine: Engine = "reference", tank: Tank | None = None) -> Move:
        """This move with ``predicted`` filled from a run of ``engine``."""
        return predict(model, self, engine=engine, tank=tank)

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d.update({"method": self.method, "path": _path_dict(_path_of(self)), "predicted": dict(self.predicted)})
        if self.shaper is not None:
            d["shaper"] = self.shaper.to_dict()
        return d

    def columns(self, t: ArrayLike) -> tuple[list[str], FloatArray]:
        """CSV header names and the (len(t), k) values at times ``t``."""
        return ["t_s", "y_m", "v_m_s", "a_m_s2"], np.column_stack([np.asarray(t, float), self.sample(t)])

    def plot(self, path: str | os.PathLike[str] | None = None, *, title: str | None = None) -> Figure:
        """Path (position, rate, acceleration) and, if predicted, the wall wave height; the matplotlib Figure.

        ``path``: also write it there (PNG).  Drawn by :func:`sloshsim.figures.plot_move`.
        """
        from .. import figures

        return figures.plot_move(self, path, title=title)


@dataclass(frozen=True)
class TiltedMove(TankMotion):
    """A planned straight move with pitch: a TankMotion of two Moves (lateral y, pitch φ about ``pivot``)."""

    method: str = "optimized+tilt"
    predicted: dict[str, Any] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    run: Trajectory | None = field(default=None, compare=False, repr=False)

    def _moves(self) -> tuple[Move, Move]:
        """The lateral and pitch Moves (a TiltedMove is made of two)."""
        lateral, pitch = self.lateral, self.pitch
        if not (isinstance(lateral, Move) and isinstance(pitch, Move)):
            raise ValueError(
                f"a TiltedMove's lateral and pitch must be Moves (got {type(lateral).__name__} and "
                f"{type(pitch).__name__})"
            )
        return lateral, pitch

    @property
    def path(self) -> Path:
        """The lateral path."""
        return _path_of(self._moves()[0])

    @property
    def duration(self) -> float:
        lateral, pitch = self._moves()
        return max(_path_of(lateral).end, _path_of(pitch).end)

    @property
    def distance(self) -> float:
        return _path_of(self._moves()[0]).distance

    def sample(self, t: ArrayLike) -> FloatArray:
        """(len(t), 6): y, ẏ, ÿ, φ (rad), φ̇, φ̈."""
        lateral, pitch = self._moves()
        return np.column_stack([lateral.sample(t), pitch.sample(t)])

    def predict(self, model: Model, *, engine: Engine = "reference", tank: Tank | None = None) -> TiltedMove:
        return predict(model, self, engine=engine, tank=tank)

    def to_dict(self) -> dict[str, Any]:
        lateral, pitch = self._moves()
        d = super().to_dict()
        d.update(
            {
                "method": self.method,
                "path": _path_dict(_path_of(lateral)),
                "pitch": {
                    "peak_rad": float(
                        np.max(np.abs(_path_of(pitch).displacement(np.linspace(0.0, self.duration, 2001))))
                    )
                },
                "predicted": dict(self.predicted),
            }
        )
        return d

    def columns(self, t: ArrayLike) -> tuple[list[str], FloatArray]:
        t = np.asarray(t, float)
        return (
            ["t_s", "y_m", "v_m_s", "a_m_s2", "pitch_rad", "pitch_rate_rad_s", "pitch_acc_rad_s2"],
            np.column_stack([t, self.sample(t)]),
        )

    def plot(self, path: str | os.PathLike[str] | None = None, *, title: str | None = None) -> Figure:
        """As :meth:`Move.plot`, with the pitch."""
        from .. import figures

        return figures.plot_move(self, path, title=title)


@dataclass(frozen=True)
class PlanarMove:
    """A planned move in the plane: ``lateral`` along the excitation axis y, ``cross`` along the
    other horizontal axis (the paper's z, MuJoCo X); both Moves from t = 0.  Run it with
    :func:`simulate` (either engine)."""

    lateral: Move
    cross: Move
    method: str = "optimized"
    predicted: dict[str, Any] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    run: Trajectory | None = field(default=None, compare=False, repr=False)

    @property
    def duration(self) -> float:
        return max(self.lateral.duration, self.cross.duration)

    @property
    def distance(self) -> FloatArray:
        return np.array([self.lateral.distance, self.cross.distance])

    @property
    def max_frequency(self) -> float:
        return 0.0

    def sample(self, t: ArrayLike) -> FloatArray:
        """(len(t), 6): y, ẏ, ÿ along the excitation axis, then the same across it."""
        return np.column_stack([self.lateral.sample(t), self.cross.sample(t)])

    def predict(self, model: Model, *, engine: Engine = "reference", tank: Tank | None = None) -> PlanarMove:
        return predict(model, self, engine=engine, tank=tank)

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "PlanarMove",
            "method": self.method,
            "lateral": self.lateral.to_dict(),
            "cross": self.cross.to_dict(),
            "predicted": dict(self.predicted),
        }

    def columns(self, t: ArrayLike) -> tuple[list[str], FloatArray]:
        t = np.asarray(t, float)
        return (["t_s", "y_m", "v_m_s", "a_m_s2", "x_m", "vx_m_s", "ax_m_s2"], np.column_stack([t, self.sample(t)]))

    def plot(self, path: str | os.PathLike[str] | None = None, *, title: str | None = None) -> Figure:
        """As :meth:`Move.plot`, both axes' paths."""
        from .. import figures

        return figures.plot_move(self, path, title=title)


# -- simulation ---------------------------------------------------------------------------------


#: A planned move (what :func:`predict` fills in).
PlannedMove = TypeVar("PlannedMove", bound="Move | TiltedMove | PlanarMove | RigidMove")


def _t_eval(model: Model, duration: float) -> FloatArray:
    fastest = max(m.omega for m in modes_of(model))
    n = int(math.ceil(duration * fastest / (2 * math.pi) * SAMPLES_PER_PERIOD)) + 1
    return np.linspace(0.0, duration, max(n, 2))


def simulate(
    model: Model,
    move: Excitation | TankMotion | PlanarMove | RigidMotion,
    duration: float | None = None,
    *,
    engine: Engine = "reference",
    t_eval: ArrayLike | None = None,
    initial: Initial = "rest",
    **options: Any,
) -> Trajectory:
    """Run ``move`` (any excitation, a RigidMotion or RigidMove, or a PlanarMove) from rest in ``engine``; a Trajectory.

    ``duration`` defaults to the move plus SETTLE_PERIODS periods of the first mode; the
    samples to 60 per period of the fastest mode.  A PlanarMove runs in
    :func:`sloshsim.plan._planar.simulate_planar` (both axes).  ``options`` go to the engine.
    """
    engine = v.choice("engine", engine, ENGINES)
    modes = modes_of(model)
    if duration is None:
        # A Move given only its acceleration (no path) cannot be timed: it settles from t = 0.
        untimed = isinstance(move, Move) and move.path is None
        end = 0.0 if untimed else float(getattr(move, "duration", 0.0))
        duration = end + SETTLE_PERIODS * modes[0].natural_period
    duration = v.positive("duration", duration)
    t_eval = _t_eval(model, duration) if t_eval is None else t_eval
    if isinstance(move, PlanarMove):
        return simulate_planar(model, move, duration, engine=engine, t_eval=t_eval, **options)
    from .. import engines

    # engines.simulate is typed for the motions every engine takes; both engines run a RigidMotion too.
    return engines.simulate(engine, model, move, duration, initial=initial, t_eval=t_eval, **options)  # type: ignore[arg-type]


def predict(model: Model, move: PlannedMove, *, engine: Engine = "reference", tank: Tank | None = None) -> PlannedMove:
    """``move`` with ``predicted`` from a run of ``engine``: peak and residual wall wave heights."""
    run = simulate(model, move, engine=engine)
    m: dict[str, Any] = {**measure(run, move.duration, model, tank=tank), "engine": engine}
    return replace(move, predicted=m, run=run)


def wave_of(
    move: Move | TiltedMove | PlanarMove | RigidMove, model: Model, tank: Tank | None = None
) -> tuple[FloatArray, FloatArray] | None:
    """(t, wall wave height) of a predicted move's run."""
    if move.run is None:
        return None
    return move.run.t, wave_height(move.run, model, tank=tank)
