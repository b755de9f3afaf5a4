"""Frequency-response sweeps by simulation: the steady response at many frequencies, in parallel.

What a test rig measures, computed: at each frequency ratio ν, run the model
from a given start under y_T = y0 cos Ωt long enough to settle, then read the
steady amplitudes of the last periods and the regime
(:func:`sloshsim.regimes.classify`).  Harmonic balance
(:mod:`sloshsim.response`) is the fast theory of the same curve; a sweep is the
brute-force check of it, and the way to a curve of a model harmonic balance
does not cover (several modes, pitch, a vehicle).

The runs are independent, so they spread:

* ``engine="mujoco"`` runs them as one :func:`sloshsim.analog.simulate_batch`
  on MuJoCo's thread pool (``threads``);
* ``engine="reference"`` on a process pool (``workers``);
* ``executor=`` (any :class:`concurrent.futures.Executor`: a process pool, or a
  Dask cluster's ``distributed.Client(...).get_executor()``) runs them, a chunk
  of frequencies per task, wherever the executor does.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, cast

import numpy as np
import numpy.typing as npt

from . import _validate as v
from ._pool import check_executor, run_tasks
from ._typing import ArrayLike, FloatArray
from .excitation import Harmonic
from .regimes import classify
from .system import check_model

if TYPE_CHECKING:
    from .liquid import LiquidModel
    from .model import BauerModel
    from .pendulum import PendulumModel
    from .reference import Initial
    from .trajectory import Trajectory

__all__ = ["SweepResult", "frequency_sweep", "ENGINES"]

ENGINES = ("reference", "mujoco")

#: The summary of one run: (eta amplitude, zeta amplitude, regime, swirl sense).
_Row: TypeAlias = tuple[float, float, str, int]


@dataclass(frozen=True)
class SweepResult:
    """Steady response of a sweep, one entry per frequency ratio.

    Attributes
    ----------
    nu : (k,) frequency ratios Ω/ω_1.
    forcing : y0/a.
    eta, zeta : (k,) amplitudes of η and ζ at the forcing frequency over the last
        ``periods`` periods (least squares: the first harmonic, what harmonic
        balance predicts, independent of where the samples fall).
    regime : (k,) str, "planar" / "rotary" / "erratic" ("diverged" where a run
        left the model's domain).
    swirl : (k,) int, the swirl sense of rotary runs (+1 clockwise seen from above), else 0.
    engine : the engine that ran them.
    """

    nu: FloatArray
    forcing: float
    eta: FloatArray
    zeta: FloatArray
    regime: npt.NDArray[np.object_]
    swirl: npt.NDArray[np.int_]
    engine: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "nu": self.nu.tolist(),
            "forcing": self.forcing,
            "eta": self.eta.tolist(),
            "zeta": self.zeta.tolist(),
            "regime": self.regime.tolist(),
            "swirl": self.swirl.tolist(),
            "engine": self.engine,
        }


def _summary(tr: Trajectory | None, T: float, periods: int, end: float | None = None) -> _Row:
    """The row of a run ``tr`` (None: it diverged) under a forcing of period ``T`` (s)."""
    if tr is None or "diverged" in tr.meta or len(tr) < 2:
        return np.nan, np.nan, "diverged", 0
    end = float(tr.t[-1]) if end is None else min(end, float(tr.t[-1]))
    w = (tr.t >= end - periods * T) & (tr.t <= end)
    c = classify(tr, periods=periods, period=T, end=end)
    swirl = int(np.sign(np.mean(tr.angular_momentum[w]))) if c.motion.value == "rotary" else 0
    return _first_harmonic(tr.t[w], tr.eta[w], T), _first_harmonic(tr.t[w], tr.zeta[w], T), c.motion.value, swirl


def _first_harmonic(t: FloatArray, x: FloatArray, T: float) -> float:
    """Amplitude of the forcing-frequency component of x(t) (least squares over whole periods).

    Independent of where the samples fall in a period, unlike a sampled maximum;
    it is the amplitude harmonic balance predicts."""
    w = 2.0 * np.pi / T
    A = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
    (a, b, _c), *_ = np.linalg.lstsq(A, x, rcond=None)
    return float(np.hypot(a, b))


def _reference_chunk(
    model: BauerModel | LiquidModel | PendulumModel,
    nus: FloatArray,
    forcing: float,
    duration_periods: int,
    initial: Initial,
    periods: int,
    rtol: float,
) -> list[_Row]:
    from . import reference
    from .errors import SloshDivergence

    out: list[_Row] = []
    for nu in nus:
        ex = Harmonic.from_ratio(model, float(nu), forcing)
        try:
            tr = reference.simulate(
                model, ex, duration_periods * ex.period, initial=initial, rtol=rtol, atol=rtol * 1e-2
            )
        except SloshDivergence:
            tr = None
        out.append(_summary(tr, ex.period, periods))
    return out


def _mujoco_chunk(
    model: BauerModel | LiquidModel,
    nus: FloatArray,
    forcing: float,
    duration_periods: int,
    initial: Initial,
    periods: int,
    threads: int | None,
) -> list[_Row]:
    from . import analog

    exs = [Harmonic.from_ratio(model, float(nu), forcing) for nu in nus]
    # The shortest period sets a duration long enough for the slowest member's periods.
    duration = duration_periods * max(ex.period for ex in exs)
    runs = analog.simulate_batch(model, exs, duration, initial=initial, threads=threads)
    # Each member counts its own last periods of its own duration_periods, as a run of its own would.
    return [_summary(tr, ex.period, periods, end=duration_periods * ex.period) for tr, ex in zip(runs, exs)]


def frequency_sweep(
    model: BauerModel | LiquidModel | PendulumModel,
    nu: ArrayLike,
    forcing: float,
    *,
    engine: Literal["reference", "mujoco"] = "reference",
    periods: int = 20,
    duration_periods: int = 200,
    initial: Initial = "perturbed",
    workers: int | None = None,
    threads: int | None = None,
    executor: Executor | None = None,
    chunks: int | None = None,
    rtol: float = 1e-9,
) -> SweepResult:
    """Steady response of ``model`` at every ratio in ``nu`` for y_T = (forcing·a) cos(ν ω_1 t).

    Parameters
    ----------
    model : BauerModel or LiquidModel (engine "mujoco"); BauerModel, LiquidModel or PendulumModel (reference)
    nu : array_like (k,)
        Frequency ratios Ω/ω_1 (each > 0).
    forcing : float
        y0/a (>= 0).
    engine : {"reference", "mujoco"}
    periods : int
        Forcing periods at the end that count (>= 3).
    duration_periods : int
        Length of each run in forcing periods (> periods).
    initial : start of every run (a preset or a state, as the engines take).
    workers : int, optional
        Processes for the reference engine (default: the machine's CPUs; 1: here).
    threads : int, optional
        Threads of MuJoCo's batch (engine "mujoco"; default: every CPU).
    executor : concurrent.futures.Executor, optional
        Runs chunks of frequencies instead (a process pool, a Dask client's executor).
    chunks : int, optional
        Number of chunks for ``executor`` (default: 4 per worker it reports, else 8).
    rtol : float
        Reference engine tolerance (atol = rtol/100).

    Returns
    -------
    SweepResult
    """
    nu = v.positive_array("nu", nu)
    forcing = v.nonnegative("forcing", forcing)
    v.choice("engine", engine, ENGINES)
    periods = v.integer_at_least("periods", periods, 3)
    duration_periods = v.integer_at_least("duration_periods", duration_periods, periods + 1)
    rtol = v.positive("rtol", rtol)
    # Every count is checked before any run, whichever engine or pool will use it.
    for name, count in (("workers", workers), ("threads", threads), ("chunks", chunks)):
        if count is not None:
            v.integer_at_least(name, count, 1)
    # A task runs a chunk of frequencies: run(nus), a partial of a module-level function, so that
    # a process pool can pickle it.
    run: Callable[[FloatArray], list[_Row]]
    if engine == "mujoco":
        if threads is not None:
            threads = v.integer_at_least("threads", threads, 1)
        # The batch runs the slosh analog: a model without a total liquid system is refused
        # before any run starts.
        check_model(model).as_liquid()
        run = partial(
            _mujoco_chunk,
            cast("BauerModel | LiquidModel", model),
            forcing=forcing,
            duration_periods=duration_periods,
            initial=initial,
            periods=periods,
            threads=threads,
        )
    else:
        run = partial(
            _reference_chunk,
            model,
            forcing=forcing,
            duration_periods=duration_periods,
            initial=initial,
            periods=periods,
            rtol=rtol,
        )
    rows: list[_Row]
    if executor is not None:
        executor = check_executor(executor)
        if chunks is None:
            chunks = 4 * (getattr(executor, "_max_workers", None) or 2)
        parts = [p for p in np.array_split(nu, max(1, min(v.integer_at_least("chunks", chunks, 1), len(nu)))) if len(p)]
        rows = [row for part in run_tasks([partial(run, p) for p in parts], executor=executor) for row in part]
    elif engine == "mujoco":
        rows = run(nu)
    else:
        workers = (os.cpu_count() or 1) if workers is None else v.integer_at_least("workers", workers, 1)
        workers = min(workers, len(nu))
        if workers == 1:
            rows = run(nu)
        else:
            parts = [p for p in np.array_split(nu, workers * 4) if len(p)]
            rows = [row for part in run_tasks([partial(run, p) for p in parts], workers=workers) for row in part]
    eta, zeta, regime, swirl = zip(*rows)
    return SweepResult(
        nu=nu,
        forcing=forcing,
        eta=np.array(eta),
        zeta=np.array(zeta),
        regime=np.array(regime, dtype=object),
        swirl=np.array(swirl, dtype=int),
        engine=engine,
    )
