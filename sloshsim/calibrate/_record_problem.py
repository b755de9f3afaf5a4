"""The record fit's forward model: the data and start of a fit, its residuals from the reference
engine (the check) and from the compiled planar batch (the fit), and the bootstrap's runs.

Private to :mod:`sloshsim.calibrate._record`, split from it by concern.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import reference
from .._typing import ArrayLike, FloatArray
from ..errors import SloshDivergence
from ..model import BauerModel
from ._common import (
    BoolArray,
    Start,
    stream_values,
)
from ._data import Record
from ._lsq import model_with
from ._motion import MeasuredMotion

if TYPE_CHECKING:
    from ..trajectory import Trajectory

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
