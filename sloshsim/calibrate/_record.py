"""Fit the model to a time record: the planar equation driven by the measured tank motion.

The fit runs on the compiled planar engine (:mod:`sloshsim.calibrate._batch`), which
meets the reference engine to 1e-8; the fitted model's prediction and trajectory
are the reference engine's.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, get_args

import numpy as np

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..tank import Tank
from ._common import (
    DRAG_START,
    BoolArray,
    FitResult,
    StartFrom,
    check_excites,
    check_window_samples,
    start_from,
    window_mask,
)
from ._data import Record, RecordSource, read_record
from ._lsq import MODEL_FIELDS, PARAMETERS, Solution, check_fit, interval_stats, solve
from ._motion import MeasuredMotion, tank_acceleration
from ._search import Alternative
from ._search import alternatives as _alternatives

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..trajectory import Trajectory
from ._record_problem import _PAD_PERIODS, _bootstrap_streams, _Fast, _Problem
from ._record_search import _global_stage

__all__ = ["fit_record", "RecordFit", "FIT_RECORD"]

#: One of :data:`FIT_RECORD`.
RecordParameter: TypeAlias = Literal["gamma", "omega", "alpha", "C", "drag", "delay", "rigid_mass"]
#: Parameters :func:`fit_record` may free (the sensor offsets are always fitted).
FIT_RECORD: tuple[RecordParameter, ...] = get_args(RecordParameter)


@dataclass(frozen=True, eq=False)
class RecordFit(FitResult):
    """A fit of :func:`fit_record` (fields of :class:`FitResult` and these).

    ``params`` holds the freed parameters and the sensor offsets ``force_offset``
    (N) and/or ``wave_offset`` (m).  ``residuals`` are (model − data) / (the
    stream's RMS about its mean in the window), the streams one after the other,
    window samples only.  ``relative_rms`` is the root mean square over the
    streams of each stream's RMS(model − data) / RMS(data − offset) in the window.

    Attributes
    ----------
    t : (n,) record times, s.
    window : (t0, t1), s, the span whose residuals count.
    mask : (n,) bool, the samples inside it.
    streams : tuple of "force", "wave".
    data : dict stream → (n,) the measurements (N, m).
    prediction : dict stream → (n,) the fitted model with its offset, over the whole record.
    relative_rms_by_stream : dict stream → float, in the window.
    displacement : (n,) the smoothed tank displacement, m.
    acceleration : (n,) the tank acceleration from the spline, m/s².
    displacement_noise : float, σ of the displacement the spline was set for, m.
    trajectory : Trajectory of the fitted model over the record (engine time 0 = first sample,
        shifted by any fitted delay).
    alternatives : tuple of Alternative
        The other local optima the global stage found, lowest cost first; ``close``
        marks one the data cannot tell from the optimum at 95 %.
    """

    t: FloatArray
    window: tuple[float, float]
    mask: BoolArray
    streams: tuple[str, ...]
    data: dict[str, FloatArray]
    prediction: dict[str, FloatArray]
    relative_rms_by_stream: dict[str, float]
    displacement: FloatArray
    acceleration: FloatArray
    displacement_noise: float
    trajectory: Trajectory
    alternatives: tuple[Alternative, ...] = ()

    def evaluate(self, window: Sequence[float] | None) -> dict[str, float]:
        """RMS(model − data) / RMS(data − offset) per stream over another ``window`` (t0, t1), s.

        The fitted model predicts the whole record; this measures how well it
        predicts a part it was not fitted to.
        """
        mask = window_mask(self.t, window)
        return {
            s: _relative(self.prediction[s][mask], self.data[s][mask], self.params[f"{s}_offset"]) for s in self.streams
        }

    def to_dict(self) -> dict[str, Any]:
        out = {"kind": "record", **self._base_dict()}
        out.update(
            {
                "window_s": list(self.window),
                "streams": list(self.streams),
                "relative_rms_by_stream": self.relative_rms_by_stream,
                "displacement_noise_m": self.displacement_noise,
                "samples_in_window": int(np.sum(self.mask)),
            }
        )
        return out

    def summary(self) -> str:
        lines = [
            f"record fit ({self.t[-1] - self.t[0]:.4g} s, window {self.window[0]:.4g}-{self.window[1]:.4g} s):",
            super().summary(),
        ]
        for s, r in self.relative_rms_by_stream.items():
            lines.append(f"  {s}: relative RMS {r:.4g} in the window")
        return "\n".join(lines)

    def plot(self, path: str | os.PathLike[str] | None = None, *, fig: Figure | None = None) -> Figure:
        """Tank motion, each stream's data against the fitted model, and the residuals; the matplotlib Figure.

        ``path``: also write it there (PNG).  ``fig``: draw into it.  Drawn by
        :func:`sloshsim.figures.plot_record_fit`.
        """
        from .. import figures

        return figures.plot_record_fit(self, path, fig=fig)


def _rms(x: ArrayLike) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def _relative(pred: FloatArray, data: FloatArray, offset: float) -> float:
    return _rms(pred - data) / _rms(data - offset)


def fit_record(
    record: RecordSource,
    tank_or_model: StartFrom,
    *,
    fit: RecordParameter | Sequence[RecordParameter] = ("gamma",),
    window: Sequence[float] | None = None,
    start: dict[str, float] | None = None,
    tank: Tank | None = None,
    noise: float | None = None,
    input_samples: int = 24,
    seed: int = 0,
    rtol: float = 1e-8,
    max_nfev: int = 50,
    search: bool = True,
    screen_points: int = 64,
    local_starts: int = 3,
    correlated_noise: bool = True,
    drift: bool = False,
) -> RecordFit:
    """Fit the model to a time record by least squares on simulations of the whole record.

    The tank acceleration is taken from the measured displacement by a quintic
    smoothing spline (:func:`tank_acceleration`); the planar equation runs the
    whole record from rest under it (the compiled batch engine, within 1e-8 of
    :func:`sloshsim.reference.simulate`, which gives the fitted model's prediction
    and trajectory), and the model's streams are compared with the measured ones
    in ``window``:

    * force: F_y = −m_s (ÿ_T + a η̈) − m_rigid ÿ_T + F_0 (N, on the tank), m_rigid the
      mass moving rigidly with the tank that the sensor carries (the tank's
      nonsloshing liquid m0 by default);
    * wave: the wall elevation at θ = 0, a η / K + w_0 (m), K of eq. (2.7);
    * cg: the liquid's centre of mass relative to the tank, m_s a η / (m_s + m0) + c_0 (m),
      m0 the tank's nonsloshing mass.

    Parameters
    ----------
    record : str, Path or Mapping
        A record CSV (``t_s, y_m`` and any of ``force_N``, ``wave_m``, ``cg_m``) or a mapping of its columns.
    tank_or_model : tank (CylindricalTank, RectangularTank, AxisymmetricTank), BauerModel or a previous fit result (e.g. of :func:`fit_backbone`)
        The start.  A tank also gives m0 and K; with a bare model m_rigid starts at 0
        (free ``"rigid_mass"`` or fit a window where the tank stands still).
    fit : sequence of str
        Freed parameters, of "gamma", "omega", "alpha", "C", "drag" (δ_s, the
        quadratic damping; a start without it starts at 0.1), "delay" (s, the sensor
        streams lag the motion by it) and "rigid_mass" (kg).  Each stream's offset is always fitted.
    window : (t0, t1), optional
        The span (record time, s) whose residuals count; default the whole record.
    start : dict, optional
        Starting values of model fields and of "delay", "rigid_mass".
    tank : tank, optional
        With a model as ``tank_or_model``: the tank it describes (wave factor K, m0).
    noise : float, optional
        Displacement noise σ for the smoothing spline, m (default: estimated).
    input_samples : int
        Re-smoothings of the displacement with fresh noise of that σ, to carry the
        displacement noise into the intervals (>= 0; 0 leaves it out; see Notes).
    seed : int
        Of that noise (``numpy.random.default_rng``).
    rtol : float
        Relative tolerance of the simulations (the absolute one is 1e-2 of it).
    max_nfev : int
        Optimizer iterations allowed.
    search : bool
        Run the global stage first (default): a scrambled Sobol screen of
        ``screen_points`` parameter sets, the delay profiled within one natural
        period either side of its start, then local fits from the ``local_starts`` best distinct ones
        (:mod:`sloshsim.calibrate._search`, ``docs/calibration.md`` §3).  False: one
        local fit from the start.
    screen_points, local_starts : int
        Size of the screen (rounded up to a power of two; >= 2) and local fits from it (>= 1).
    correlated_noise : bool
        Intervals that allow for sensor noise correlated in time (default): the
        prewhitened Newey–West covariance of each stream
        (:func:`~sloshsim.calibrate._lsq.hac_covariance`).  False: s² (JᵀJ)⁻¹,
        right only for independent noise of one variance in every stream.
    drift : bool
        Also fit a linear drift of every stream as a nuisance parameter (a strain gauge's
        slow thermal drift): ``{stream}_offset`` + ``{stream}_drift`` · (t − t_c), t_c the
        window's mean time (``force_drift`` N/s, ``wave_drift``, ``cg_drift`` m/s).  Default False.

    Returns
    -------
    RecordFit

    Notes
    -----
    The intervals carry two sources of error.  The sensor noise enters through
    the Jacobian J at the optimum: J⁺ Σ J⁺ᵀ with Σ the residuals' covariance,
    correlated in time (``correlated_noise``).  The displacement noise enters
    through the acceleration the spline makes of it, which drives the model: an
    acceleration error during a move changes the slosh that the window then
    sees, and no residual shows it.  It is estimated by a linearized parametric
    bootstrap: the smoothed displacement plus fresh noise of the same σ is smoothed again
    (``input_samples`` times), the residuals r_k of the optimum under each new
    acceleration give the parameter shift δx_k = −J⁺(r_k − r), and their
    covariance is added.  ``docs/calibration.md`` §4 shows both are needed.
    """
    t_start = time.perf_counter()
    names = check_fit(fit, FIT_RECORD, "fit_record")
    rtol = v.positive("rtol", rtol)
    max_nfev = v.integer_at_least("max_nfev", max_nfev, 1)
    rec = read_record(record)
    st = start_from(tank_or_model, start=start, tank=tank)
    if "gamma" in names and st.model.gamma == 0.0:
        st = replace(st, model=st.model.replace(gamma=0.01))
    if "drag" in names and st.model.drag == 0.0:  # off its bound, as fit_response's
        st = replace(st, model=st.model.replace(drag=DRAG_START))
    if "wave" in rec.streams and not math.isfinite(st.wave_factor):
        raise ValueError(
            f"{rec.source}: wall wave heights (wave_m) need the tank's depth (eq. 2.7); pass the tank as tank_or_model"
        )
    if "cg" in rec.streams and not math.isfinite(st.cg_factor):
        raise ValueError(
            f"{rec.source}: the liquid's centre of mass (cg_m) needs the tank's nonsloshing mass m0; "
            f"pass the tank as tank_or_model or tank="
        )
    if not isinstance(drift, bool):
        raise ValueError(f"drift must be True or False (got {drift!r})")
    mask = window_mask(rec.t, window)
    win = (float(rec.t[mask][0]), float(rec.t[mask][-1]))
    given = win if window is None else window
    check_window_samples(mask, given, len(rec.streams), len(names) + len(rec.streams) * (2 if drift else 1))
    input_samples = v.integer_at_least("input_samples", input_samples, 0)
    seed = v.integer_at_least("seed", seed, 0)
    screen_points = v.integer_at_least("screen_points", screen_points, 2)
    local_starts = v.integer_at_least("local_starts", local_starts, 1)
    # The padding and the engine's step come from the model before ``start`` is applied,
    # so that a fit's data (the spline of the motion) do not change with where it starts.
    nominal = start_from(tank_or_model, tank=tank).model
    rest = _PAD_PERIODS * nominal.natural_period
    motion = tank_acceleration(rec.t, rec.y, noise=noise, rest_before=rest)
    check_excites(rec, motion, mask, given)
    problem = _Problem(rec, st, names, mask, motion, rtol, drift=drift)
    extra = dict(start or {})
    starts: list[float] = []
    for k in problem.all_names:
        if k in MODEL_FIELDS:
            starts.append(getattr(st.model, k))
        elif k == "delay":
            starts.append(float(extra.get("delay", 0.0)))
        elif k == "rigid_mass":
            starts.append(float(extra.get("rigid_mass", st.rigid_mass)))
        else:
            starts.append(0.0)  # offsets: solved exactly below before the iterations
    x0 = np.array(starts, dtype=float)
    # The offsets are linear: start them at the mean misfit of the start model.
    fast = _Fast(problem, omega_max=1.25 * max(nominal.omega, st.model.omega))
    win_sim, dead = fast.streams(x0)
    if dead[0] and not search:
        raise ValueError(
            "the start model diverges (the slosh mass reaches the wall) under this record's motion; "
            "start from a model with more damping or a smaller amplitude (or let the global search run)"
        )
    for s in rec.streams:
        j = problem.all_names.index(f"{s}_offset")
        model_part = 0.0 if dead[0] else win_sim[s][:, 0]
        misfit = getattr(rec, s)[mask] - model_part
        x0[j] = float(np.mean(misfit))
        if drift:  # t_win has mean 0: the slope is independent of the mean
            x0[problem.all_names.index(f"{s}_drift")] = float(
                np.sum(problem.t_win * misfit) / max(np.sum(problem.t_win**2), 1e-300)
            )
    typical: list[float] = []
    for k in problem.all_names:
        if k == "omega":
            typical.append(st.model.omega)
        elif k.endswith("_offset"):
            typical.append(problem.scale[k[: -len("_offset")]])
        elif k.endswith("_drift"):
            span = float(np.ptp(problem.t_win)) or 1.0
            typical.append(problem.scale[k[: -len("_drift")]] / span)
        elif k == "rigid_mass":
            typical.append(max(st.rigid_mass, st.model.mass))
        elif k == "delay":
            typical.append(0.1 / st.model.omega)
        else:
            typical.append(PARAMETERS[k].typical)
    problem.typical = np.array(typical)
    typ = problem.typical
    lower = np.array([PARAMETERS[k].lower for k in problem.all_names])
    local: list[tuple[float, FloatArray]] = []
    if search:
        x0, local = _global_stage(
            fast, x0, typ, points=screen_points, starts=local_starts, seed=seed, max_nfev=max_nfev, nominal=nominal
        )
    n_win = int(np.sum(mask))
    series = [slice(j * n_win, (j + 1) * n_win) for j in range(len(rec.streams))]
    sol = solve(
        fast.fun,
        problem.all_names,
        x0,
        typical=typ,
        lower=lower,
        jac=lambda x: fast.jacobian(x, typ),
        max_nfev=max_nfev,
        stat_jac=lambda x: fast.jacobian(x, typ, central=True),
        series=series if correlated_noise else None,
    )
    sim, run = problem.simulate(sol.x)
    if sim is None or run is None:
        raise ValueError(
            "the fitted model diverges (the slosh mass reaches the wall) under this record's motion; "
            "start from a model with more damping or fit a shorter window"
        )
    cov, intervals, corr = sol.covariance, sol.intervals, sol.correlation
    if input_samples and motion.noise > 0:
        cov_in = _input_covariance(fast, sol, rec, motion, rest, input_samples, seed)
        cov = sol.covariance + cov_in
        intervals, corr = interval_stats(problem.all_names, sol.x, cov, sol.dof)
    alternatives = _alternatives(problem.all_names, sol.x, sol.residuals, sol.dof, local, np.sqrt(np.diag(cov)))
    params = dict(zip(problem.all_names, map(float, sol.x)))
    prediction = {s: sim[s] + problem.nuisance(s, sol.x, rec.t)[:, 0] for s in rec.streams}
    data = {s: getattr(rec, s) for s in rec.streams}
    by_stream = {s: _relative(prediction[s][mask], data[s][mask], params[f"{s}_offset"]) for s in rec.streams}
    rel = float(np.sqrt(np.mean([r * r for r in by_stream.values()])))
    return RecordFit(
        model=problem.model(sol.x),
        params=params,
        intervals=intervals,
        names=problem.all_names,
        correlation=corr,
        covariance=cov,
        residuals=sol.residuals,
        relative_rms=rel,
        dof=sol.dof,
        nfev=problem.evaluations + fast.evaluations,
        elapsed=time.perf_counter() - t_start,
        message=sol.message,
        tank=st.tank,
        t=rec.t,
        window=win,
        mask=mask,
        streams=rec.streams,
        data=data,
        prediction=prediction,
        relative_rms_by_stream=by_stream,
        displacement=motion.displacement(rec.t),
        acceleration=motion.acceleration(rec.t),
        displacement_noise=motion.noise,
        trajectory=run,
        alternatives=alternatives,
    )


def _input_covariance(
    fast: _Fast, sol: Solution, rec: Record, motion: MeasuredMotion, rest: float, samples: int, seed: int
) -> FloatArray:
    """Covariance of the parameters from the displacement noise (linearized parametric bootstrap)."""
    rng = np.random.default_rng(seed)
    pinv = np.linalg.pinv(sol.jacobian)
    r0 = sol.residuals
    smooth = motion.displacement(rec.t)
    others = []
    for _ in range(samples):
        # Parametric bootstrap about the smoothed path: data with exactly the noise σ the
        # smoother was set for, so each re-smoothing is the same kind of spline.
        y = smooth + motion.noise * rng.standard_normal(len(rec.y))
        others.append(tank_acceleration(rec.t, y, noise=motion.noise, rest_before=rest))
    R = _bootstrap_streams(fast, sol.x, others)
    shifts = [-pinv @ (r - r0) for r in R if np.all(np.isfinite(r))]
    if not shifts:
        return np.zeros_like(sol.covariance)
    D = np.array(shifts)
    # The shifts scatter about zero (the same smoother, fresh noise): their second moment.
    return D.T @ D / len(D)
