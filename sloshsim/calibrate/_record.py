"""Fit the model to a time record: the planar equation driven by the measured tank motion.

The fit runs on the compiled planar engine (:mod:`sloshsim.calibrate._batch`), which
meets the reference engine to 1e-8; the fitted model's prediction and trajectory
are the reference engine's.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, get_args

import numpy as np

from .. import _validate as v
from .. import reference
from .._typing import ArrayLike, FloatArray
from ..errors import SloshDivergence
from ..model import BauerModel
from ..tank import Tank
from ._common import (
    DRAG_START,
    BoolArray,
    FitResult,
    Start,
    StartFrom,
    check_excites,
    check_window_samples,
    start_from,
    stream_values,
    window_mask,
)
from ._data import Record, RecordSource, read_record
from ._lsq import MODEL_FIELDS, PARAMETERS, Solution, check_fit, interval_stats, model_with, solve
from ._motion import MeasuredMotion, tank_acceleration
from ._search import Alternative
from ._search import alternatives as _alternatives

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..trajectory import Trajectory

__all__ = ["fit_record", "RecordFit", "FIT_RECORD"]

#: One of :data:`FIT_RECORD`.
RecordParameter: TypeAlias = Literal["gamma", "omega", "alpha", "C", "drag", "delay", "rigid_mass"]
#: Parameters :func:`fit_record` may free (the sensor offsets are always fitted).
FIT_RECORD: tuple[RecordParameter, ...] = get_args(RecordParameter)


#: Rest assumed before the record (the simulation starts from rest), in natural periods:
#: the spline is fitted to the record preceded by this much of its first value, which
#: removes the free end's spurious acceleration at the start.
_PAD_PERIODS = 3.0


# -- the forward model -----------------------------------------------------------------------


class _Problem:
    """A record fit's data and start; the reference engine's simulation and residuals (the fit's check)."""

    def __init__(
        self,
        rec: Record,
        start: Start,
        names: tuple[str, ...],
        window_mask: BoolArray,
        motion: MeasuredMotion,
        rtol: float,
        drift: bool = False,
    ) -> None:
        self.rec = rec
        self.start = start
        self.names = names  # the freed physical parameters (offsets follow in x)
        self.mask = window_mask
        self.motion = motion
        self.rtol = rtol
        self.t_rel = rec.t - rec.t[0]
        self.duration = float(self.t_rel[-1])
        self.streams = rec.streams
        self.acc = motion.acceleration(rec.t)
        fastest = max(start.model.omega, 2 * math.pi / max(np.median(np.diff(rec.t)), 1e-12) / 10)
        self.excitation = motion.excitation(fastest)
        self.scale: dict[str, float] = {}
        for s in self.streams:
            dat = getattr(rec, s)[window_mask]
            self.scale[s] = float(np.sqrt(np.mean((dat - dat.mean()) ** 2))) or 1.0
        self.offsets = [f"{s}_offset" for s in self.streams]
        if drift:
            self.offsets += [f"{s}_drift" for s in self.streams]
        self.drift = drift
        # The drifts run from the window's centre: there the offset is the stream's mean misfit.
        self.drift_origin = float(np.mean(rec.t[window_mask]))
        self.t_win = rec.t[window_mask] - self.drift_origin
        self.all_names = tuple(names) + tuple(self.offsets)
        self.evaluations = 0
        # Step and scale of each parameter; fit_record sets it once the stream scales are known.
        self.typical: FloatArray | None = None

    def values(self, x: FloatArray) -> dict[str, float]:
        return dict(zip(self.all_names, x))

    def nuisance(self, stream: str, X: FloatArray, t: FloatArray | None = None) -> FloatArray:
        """Offset (+ drift) of ``stream`` for the rows of X (K, p) at times ``t`` (default the window's), (n, K)."""
        X = np.atleast_2d(X)
        i = self.all_names.index(f"{stream}_offset")
        out = np.broadcast_to(X[:, i][None, :], (len(self.t_win) if t is None else len(t), X.shape[0])).copy()
        if self.drift:
            tt = self.t_win if t is None else np.asarray(t, dtype=float) - self.drift_origin
            out += tt[:, None] * X[:, self.all_names.index(f"{stream}_drift")][None, :]
        return out

    def model(self, x: FloatArray) -> BauerModel:
        return model_with(self.start.model, self.values(x))

    def simulate(self, x: FloatArray) -> tuple[dict[str, FloatArray], Trajectory] | tuple[None, None]:
        """Model streams (without offsets) at every record time, and the Trajectory (None if it diverged)."""
        self.evaluations += 1
        p = self.values(x)
        model = self.model(x)
        delay = float(p.get("delay", 0.0))
        tau = self.t_rel - delay
        inside = (tau >= 0) & (tau <= self.duration)
        out = {s: np.zeros(len(tau)) for s in self.streams}
        try:
            run = reference.simulate(
                model,
                self.excitation,
                self.duration,
                initial="rest",
                t_eval=tau[inside],
                rtol=self.rtol,
                atol=self.rtol * 1e-2,
            )
        except SloshDivergence:
            return None, None
        m_rigid = float(p.get("rigid_mass", self.start.rigid_mass))
        acc = np.asarray(self.excitation.acceleration(tau[inside]), dtype=float)
        for s in out:
            if s == "force":
                out[s][inside] = run.force[:, 0] - m_rigid * acc
            else:
                out[s][inside] = stream_values(s, self.start, run.eta, run.eta, acc, m_rigid)
        return out, run

    def residuals_from(self, sim: Mapping[str, FloatArray], x: FloatArray) -> FloatArray:
        parts = []
        for s in self.streams:
            dat = getattr(self.rec, s)[self.mask]
            parts.append((sim[s][self.mask] + self.nuisance(s, x)[:, 0] - dat) / self.scale[s])
        return np.concatenate(parts)

    def fun(self, x: ArrayLike) -> FloatArray:
        x = np.asarray(x, dtype=float)
        sim, _ = self.simulate(x)
        if sim is None:
            # The mass reached the wall: a large, flat residual sends the optimizer back.
            return np.full(int(np.sum(self.mask)) * len(self.streams), 1e3)
        return self.residuals_from(sim, x)


class _Fast:
    """The record's residuals from :class:`~sloshsim.calibrate._batch.PlanarBatch`: many x at once.

    ``residuals(X)`` for X (K, p) gives (K, n) with the same definition as
    :meth:`_Problem.fun`; :meth:`jacobian` takes its forward or central
    differences as one batch.
    """

    def __init__(self, problem: _Problem, omega_max: float, steps_per_period: int = 24) -> None:
        from ._batch import PlanarBatch

        self.p = problem
        t0 = float(problem.rec.t[0])
        motion = problem.motion

        def acc(tt: FloatArray) -> FloatArray:
            return np.asarray(motion.acceleration(np.asarray(tt, dtype=float) + t0), dtype=float)

        self.acc = acc
        self.batch = PlanarBatch(
            acc, problem.start.model.radius, problem.duration, omega_max, steps_per_period=steps_per_period
        )
        self.index = {k: i for i, k in enumerate(problem.all_names)}
        self.n_win = int(np.sum(problem.mask))
        self.evaluations = 0

    def _column(self, X: FloatArray, name: str, default: float) -> FloatArray:
        i = self.index.get(name)
        return np.full(X.shape[0], default) if i is None else X[:, i]

    def streams(self, X: FloatArray) -> tuple[dict[str, FloatArray], np.ndarray]:
        """Model streams without offsets at the window's samples, (n_win, K) each; and which runs diverged."""
        p = self.p
        X = np.atleast_2d(np.asarray(X, dtype=float))
        K = X.shape[0]
        runs = self.run(X)
        delay = self._column(X, "delay", 0.0)
        m_rigid = self._column(X, "rigid_mass", p.start.rigid_mass)
        out = {s: np.zeros((self.n_win, K)) for s in p.streams}
        for d in np.unique(delay):
            cols = np.flatnonzero(delay == d)
            part = self.sample(runs.subset(cols), float(d), m_rigid[cols])
            for s in p.streams:
                out[s][:, cols] = part[s]
        return out, runs.diverged

    def run(self, X: FloatArray) -> Any:
        """The batch runs of the model fields in the rows of X."""
        m0 = self.p.start.model
        self.evaluations += X.shape[0]
        return self.batch.run(
            self._column(X, "alpha", m0.alpha),
            self._column(X, "C", m0.C),
            self._column(X, "gamma", m0.gamma),
            self._column(X, "omega", m0.omega),
            m0.order,
            drag=self._column(X, "drag", m0.drag),
        )

    def window_acceleration(self, delay: float) -> tuple[FloatArray, BoolArray]:
        """ÿ_T at the window's samples shifted by ``delay`` (0 outside the run), and where it is inside."""
        p = self.p
        tau = p.t_rel[p.mask] - delay
        inside = (tau >= 0) & (tau <= p.duration)
        return np.where(inside, self.acc(np.clip(tau, 0.0, p.duration)), 0.0), inside

    def sample(self, runs: Any, delay: float, m_rigid: FloatArray) -> dict[str, FloatArray]:
        """The streams (without offsets) of ``runs`` at the window's samples for one delay, (n_win, K) each."""
        p = self.p
        tau = p.t_rel[p.mask] - delay
        eta, _, eta_ddot = self.batch.sample(runs, tau)
        acc, inside = self.window_acceleration(delay)
        ins = inside[:, None]
        m_r = np.asarray(m_rigid)[None, :]
        return {s: np.where(ins, stream_values(s, p.start, eta, eta_ddot, acc[:, None], m_r), 0.0) for s in p.streams}

    def residuals(self, X: FloatArray) -> FloatArray:
        """(K, n) residuals, as :meth:`_Problem.fun` (a flat 1e3 where a run reached the wall)."""
        p = self.p
        X = np.atleast_2d(np.asarray(X, dtype=float))
        sim, dead = self.streams(X)
        parts = []
        for s in p.streams:
            dat = getattr(p.rec, s)[p.mask]
            parts.append((sim[s] + p.nuisance(s, X) - dat[:, None]) / p.scale[s])
        R = np.concatenate(parts, axis=0).T
        R[dead] = 1e3
        return R

    def fun(self, x: FloatArray) -> FloatArray:
        return self.residuals(x[None, :])[0]

    def jacobian(self, x: FloatArray, typical: FloatArray, *, central: bool = False) -> FloatArray:
        """∂r/∂x by differences of step 1e-6 max(|x|, typical), all columns in one batch."""
        x = np.asarray(x, dtype=float)
        p = len(x)
        h = 1e-6 * np.maximum(np.abs(x), typical)
        E = np.eye(p) * h
        if central:
            R = self.residuals(np.vstack([x + E, x - E]))
            return ((R[:p] - R[p:]) / (2 * h[:, None])).T
        R = self.residuals(np.vstack([x[None, :], x + E]))
        return ((R[1:] - R[0]) / h[:, None]).T


def _bootstrap_streams(fast: _Fast, x: FloatArray, motions: Sequence[MeasuredMotion]) -> FloatArray:
    """Residuals (K, n) at one x under K other tank motions (each run driven by its own acceleration)."""
    from ._batch import _C as nodes

    p = fast.p
    b = fast.batch
    t0 = float(p.rec.t[0])
    stage_t = b.t[:-1, None] + nodes[None, :] * b.h
    a = p.start.model.radius
    F_stage = np.stack([-np.asarray(m.acceleration(stage_t + t0)) / a for m in motions], axis=-1)
    F_grid = np.stack([-np.asarray(m.acceleration(b.t + t0)) / a for m in motions], axis=-1)
    vals = {k: x[i] for i, k in enumerate(p.all_names)}
    m0 = p.start.model
    runs = b.run(
        vals.get("alpha", m0.alpha),
        vals.get("C", m0.C),
        np.full(len(motions), vals.get("gamma", m0.gamma)),
        vals.get("omega", m0.omega),
        m0.order,
        drag=vals.get("drag", m0.drag),
        F_stage=F_stage,
        F_grid=F_grid,
    )
    fast.evaluations += len(motions)
    delay = float(vals.get("delay", 0.0))
    m_rigid = float(vals.get("rigid_mass", p.start.rigid_mass))
    tau = p.t_rel[p.mask] - delay
    inside = ((tau >= 0) & (tau <= p.duration))[:, None]
    tc = np.clip(tau, 0.0, p.duration) + t0
    acc = np.stack([np.asarray(m.acceleration(tc)) for m in motions], axis=-1)
    eta, _, eta_ddot = b.sample(runs, tau, F_tau=-acc / a)
    parts = []
    for s in p.streams:
        sim = np.where(inside, stream_values(s, p.start, eta, eta_ddot, acc, m_rigid), 0.0)
        dat = getattr(p.rec, s)[p.mask]
        parts.append((sim + p.nuisance(s, x) - dat[:, None]) / p.scale[s])
    R = np.concatenate(parts, axis=0).T
    R[runs.diverged] = np.nan
    return R


def _global_stage(
    fast: _Fast,
    x0: FloatArray,
    typical: FloatArray,
    *,
    points: int,
    starts: int,
    seed: int,
    max_nfev: int,
    nominal: BauerModel,
) -> tuple[FloatArray, list[tuple[float, FloatArray]]]:
    """Screen, then local fits from the best distinct points: (best x, [(cost, x)] of every local fit, lowest first).

    See :mod:`sloshsim.calibrate._search`.  The box: γ_s from a tenth to ten times
    its start (log-uniform), ω_s ±10 %, α_s from 0 to max(3 α_s, 1.5), C_s from 0 to
    2 max(C_s, 1) (with both, β = κα_s − ½C_s² over the range they span), the delay
    within one natural period of its start (49 values, profiled), the offsets and
    the carried mass solved exactly at each point.
    """
    from ._search import Coordinates, distinct_best, local_fits, search_box, sobol_box

    p = fast.p
    m0 = p.start.model
    names = p.all_names
    idx = {k: i for i, k in enumerate(names)}
    search = [k for k in p.names if k in MODEL_FIELDS]
    coords = Coordinates(search, m0.kappa, m0.order)
    lo_a, hi_a = search_box(search, m0, coords, nominal) if search else (np.zeros(0), np.zeros(0))
    si = [idx[k] for k in search]
    u0 = coords.to_u(x0[si]) if search else np.zeros(0)
    U = np.vstack([u0[None, :], sobol_box(points, lo_a, hi_a, seed)]) if search else np.zeros((1, 0))
    Xs = coords.to_x(U) if search else U
    ok = np.all(Xs >= 0.0, axis=1) if search else np.ones(1, bool)
    U, Xs = U[ok], Xs[ok]
    X = np.tile(x0, (len(U), 1))
    if search:
        X[:, si] = Xs
    T = m0.natural_period
    d0 = float(x0[idx["delay"]]) if "delay" in idx else 0.0
    delays = d0 + T * (np.arange(49) / 24 - 1.0) if "delay" in idx else np.array([d0])
    free_rigid = "rigid_mass" in idx
    m_rigid = np.zeros(len(U)) if free_rigid else np.full(len(U), p.start.rigid_mass)
    runs = fast.run(X)
    best_cost = np.full(len(U), np.inf)
    best_lin: list[tuple[float, FloatArray] | None] = [None] * len(U)
    n_win = fast.n_win
    for d in delays:
        sim = fast.sample(runs, float(d), m_rigid)
        R = np.concatenate([(sim[s] - getattr(p.rec, s)[p.mask][:, None]) / p.scale[s] for s in p.streams])
        cols = []
        for j, s in enumerate(p.streams):
            c = np.zeros(R.shape[0])
            c[j * n_win : (j + 1) * n_win] = 1.0 / p.scale[s]
            cols.append(c)
        if free_rigid and "force" in p.streams:
            c = np.zeros(R.shape[0])
            j = p.streams.index("force")
            c[j * n_win : (j + 1) * n_win] = -fast.window_acceleration(float(d))[0] / p.scale["force"]
            cols.append(c)
        for j, s in enumerate(p.streams if p.drift else ()):
            c = np.zeros(R.shape[0])
            c[j * n_win : (j + 1) * n_win] = p.t_win / p.scale[s]
            cols.append(c)
        D = np.column_stack(cols)
        coef, *_ = np.linalg.lstsq(D, -R, rcond=None)
        E = R + D @ coef
        cost = 0.5 * np.sum(E * E, axis=0)
        cost[runs.diverged | ~np.isfinite(cost)] = np.inf
        better = cost < best_cost
        for ib in np.flatnonzero(better):
            best_lin[int(ib)] = (float(d), coef[:, ib])
        best_cost = np.where(better, cost, best_cost)
    # the candidates: full x at each screened point's best delay and linear parameters
    cand = X.copy()
    for i, lin in enumerate(best_lin):
        if lin is None:
            continue
        d_best, c_best = lin
        if "delay" in idx:
            cand[i, idx["delay"]] = d_best
        for j, stream in enumerate(p.streams):
            cand[i, idx[f"{stream}_offset"]] = c_best[j]
        n_lin = len(p.streams)
        if free_rigid and "force" in p.streams:
            cand[i, idx["rigid_mass"]] = c_best[n_lin]
            n_lin += 1
        for j, stream in enumerate(p.streams if p.drift else ()):
            cand[i, idx[f"{stream}_drift"]] = c_best[n_lin + j]
    width = np.concatenate([hi_a - lo_a, [T] if "delay" in idx else []])
    where = np.column_stack([U] + ([cand[:, [idx["delay"]]]] if "delay" in idx else []))
    chosen = distinct_best(where, best_cost, np.where(width > 0, width, 1.0), starts, min_distance=0.1)

    # local fits in the search coordinates z (u in place of the model fields)
    def z_to_x(Z: FloatArray) -> FloatArray:
        Z = np.atleast_2d(Z)
        Xo = Z.copy()
        if search:
            Xo[:, si] = coords.to_x_inside(Z[:, si])
        return Xo

    def x_to_z(x: FloatArray) -> FloatArray:
        z = np.array(x, dtype=float)
        if search:
            z[si] = coords.to_u(x[si])
        return z

    typ_z = typical.copy()
    lower_z = np.array([PARAMETERS[k].lower for k in names], dtype=float)
    if search:
        typ_z[si], lower_z[si] = coords.local_scale(typ_z[si], lower_z[si])

    def fun_z(z: FloatArray) -> FloatArray:
        return fast.residuals(z_to_x(z))[0]

    def jac_z(z: FloatArray) -> FloatArray:
        h = 1e-6 * np.maximum(np.abs(z), typ_z)
        Z = np.vstack([z[None, :], z[None, :] + np.diag(h)])
        R = fast.residuals(z_to_x(Z))
        return ((R[1:] - R[0]) / h[:, None]).T

    fits = local_fits(fun_z, jac_z, [x_to_z(cand[k]) for k in chosen], lower_z, typ_z, max_nfev)
    out = [(c, z_to_x(z)[0]) for c, z in fits]
    return out[0][1], out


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
