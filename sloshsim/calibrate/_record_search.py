"""The record fit's global stage: a screen of the parameter box on the batch engine, then local
fits from its best distinct points (:mod:`sloshsim.calibrate._search`).

Private to :mod:`sloshsim.calibrate._record`, split from it by concern.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._typing import FloatArray
from ..model import BauerModel
from ._lsq import MODEL_FIELDS, PARAMETERS

if TYPE_CHECKING:
    pass
from ._record_problem import _Fast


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
