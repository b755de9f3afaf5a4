"""The damped nonplanar response: continuation of the four Ritz conditions from the undamped solutions.

The undamped solutions (:mod:`._undamped`) are carried to the model's γ (and
drag δ, both scaled together) by a homotopy at fixed ν, traced as branches in (A, B, D, E, ν) by
pseudo-arclength continuation, cut at each requested ν and refined by Newton
with the analytic Jacobian of :func:`sloshsim.response.ritz_residual`.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .._typing import ArrayLike, FloatArray
from ..model import BauerModel
from ._ritz import ritz_residual
from ._undamped import _nonplanar_p2_or_general


def _at(bm: BauerModel, g: float) -> BauerModel:
    """The model at homotopy parameter g: γ = g without drag; with a drag, g ∈ [0, 1] scales γ and δ."""
    if bm.drag:
        return bm.replace(gamma=bm.gamma * g, drag=bm.drag * g)
    return bm.replace(gamma=g)


def _homotopy_gamma(bm: BauerModel, nu: float, f: float, X0: ArrayLike) -> FloatArray | None:
    """Follow a solution from γ = 0 to bm.gamma at fixed ν (adaptive steps); None if it folds.

    With a drag the parameter runs from 0 to 1 and scales γ and δ together (:func:`_at`).

    Each step starts Newton from the secant predictor through the last two
    solutions, so that a converging step needs a few iterations; Newton is
    therefore given few (a start that folds in γ is abandoned after the step
    has been halved ten times, and most of the cost of a failed start is
    the Newton iterations spent on the halvings).
    """
    g_target = 1.0 if bm.drag else bm.gamma
    g, X, dg = 0.0, np.array(X0, dtype=float), g_target / 4.0
    g_prev: float | None = None
    X_prev = X  # read only once g_prev is set
    while g < g_target:
        g_next = min(g_target, g + dg)
        guess = X if g_prev is None else X + (X - X_prev) * ((g_next - g) / (g - g_prev))
        Xn = _newton_fixed(_at(bm, g_next), nu, f, guess, iters=_HOMOTOPY_NEWTON)
        if Xn is None:
            dg *= 0.5
            if dg < g_target * 1e-3:
                return None
            continue
        g_prev, X_prev, g, X = g, X, g_next, Xn
        dg = min(2.0 * dg, g_target)
    return X


#: Newton iterations per homotopy step (from the secant predictor, 3–5 suffice).
_HOMOTOPY_NEWTON = 10
#: Equal steps of the batched homotopy in γ (:func:`_homotopy_gamma_batch`).
_HOMOTOPY_STEPS = 16


def _homotopy_gamma_batch(
    bm: BauerModel, nus: ArrayLike, f: float, X0: ArrayLike, steps: int = _HOMOTOPY_STEPS
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Many solutions at once from γ = 0 to bm.gamma at fixed ν, in ``steps`` equal steps.

    Each step starts a batched Newton from the secant predictor 2X_k − X_(k−1);
    a drag is scaled in the same steps as γ.
    Returns (X (m, 4), ok (m,)); a start whose Newton fails at some step (the
    solution folds in γ, i.e. the damped branch does not reach that ν) is
    dropped.
    """
    nus = np.asarray(nus, dtype=float)
    X = np.array(X0, dtype=float)
    ok = np.ones(len(X), dtype=bool)
    X_prev = X.copy()
    for k in range(1, steps + 1):
        act = np.flatnonzero(ok)
        if act.size == 0:
            break
        guess = 2.0 * X[act] - X_prev[act] if k > 1 else X[act]
        with np.errstate(invalid="ignore", over="ignore"):
            step = bm.replace(gamma=bm.gamma * k / steps)
            if bm.drag:
                step = step.replace(drag=bm.drag * k / steps)
            Xn, good = _newton_batch(step, nus[act], f, guess)
        good &= np.max(np.abs(np.where(np.isfinite(Xn), Xn, np.inf)), axis=1) < 10.0
        X_prev[act], X[act] = X[act], np.where(good[:, None], Xn, X[act])
        ok[act[~good]] = False
    return X, ok


def _nonplanar_damped(
    bm: BauerModel, nus: FloatArray, f: float, *, max_steps: int = 3000, max_branches: int = 6, max_starts: int = 8
) -> list[list[FloatArray]]:
    """Damped nonplanar solutions (A, B, D, E) by continuation from the undamped ones.

    Starting points: every undamped nonplanar solution on a probe grid of ν,
    carried to the model's γ at fixed ν by a homotopy in γ (all at once,
    :func:`_homotopy_gamma_batch`).  The starts, smallest amplitude first,
    are traced by pseudo-arclength continuation in (X, ν) both ways until the
    branch joins the planar solution (D, E → 0), closes, or leaves |q| < 1,
    and cut at each requested ν; each cut is refined by Newton at fixed ν.
    Starts already on a traced branch are skipped, so that every branch any
    start reaches is traced once (an undamped solution set can have branches
    of larger amplitude only, e.g. the second rotary branch for p = 3).
    If no start survives the batched homotopy, the first ``max_starts``
    are retried with adaptive steps (:func:`_homotopy_gamma`).
    """
    undamped = bm.replace(gamma=0.0, drag=0.0)
    lo, hi = float(np.min(nus)), float(np.max(nus))
    probe = np.linspace(max(0.05, lo - 0.1), hi + 0.1, 25)
    und = _nonplanar_p2_or_general(undamped, probe, f)
    cands = [(nu, A, w) for nu, sols in zip(probe, und) for A, w in sols]
    cands.sort(key=lambda c: c[1] ** 2 + c[2])  # small amplitudes first
    starts: list[tuple[float, FloatArray | None]] = []
    if cands:
        nu0s = np.array([c[0] for c in cands])
        X0s = np.array([[A, 0.0, 0.0, math.sqrt(w)] for _, A, w in cands])
        Xs, ok = _homotopy_gamma_batch(bm, nu0s, f, X0s)
        starts = [(nu0, X) for nu0, X, good in zip(nu0s, Xs, ok) if good]
        if not starts:
            starts = [
                (nu0, _homotopy_gamma(bm, nu0, f, [A, 0.0, 0.0, math.sqrt(w)])) for nu0, A, w in cands[:max_starts]
            ]
    branches: list[FloatArray] = []
    for nu0, X0 in starts:
        if len(branches) >= max_branches:
            break
        if X0 is None or abs(X0[2]) + abs(X0[3]) < 1e-6:
            continue
        if any(_on_branch(b, nu0, X0) for b in branches):
            continue
        branches.append(_trace(bm, f, nu0, X0, max_steps=max_steps))
    # Cut every branch at every requested ν, then refine all cuts at once
    # (ritz_residual is vectorized, so one batched Newton serves them all).
    idx: list[int] = []
    guesses: list[FloatArray] = []
    for b in branches:
        for i_nu, nu in enumerate(nus):
            d = b[:, 4] - nu
            for i in np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) <= 0):
                t = d[i] / (d[i] - d[i + 1]) if d[i] != d[i + 1] else 0.5
                idx.append(i_nu)
                guesses.append(b[i, :4] + t * (b[i + 1, :4] - b[i, :4]))
    out: list[list[FloatArray]] = [[] for _ in nus]
    if not idx:
        return out
    at = np.array(idx)
    Xs, ok = _newton_batch(bm, nus[at], f, np.array(guesses))
    for i_nu, X, good in zip(at, Xs, ok):
        if not good or abs(X[2]) + abs(X[3]) < 1e-6:
            continue
        if X[3] < 0:
            X = X * np.array([1, 1, -1, -1])
        if not any(np.max(np.abs(X - s)) < 1e-8 for s in out[i_nu]):
            out[i_nu].append(X)
    return out


def _newton_batch(
    bm: BauerModel, nus: FloatArray, f: float, X0: ArrayLike, iters: int = 30, tol: float = 1e-13
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Newton on the Ritz conditions at many (ν, X) at once; returns (X (m, 4), converged (m,))."""
    X = np.array(X0, dtype=float)
    done = np.zeros(len(X), dtype=bool)
    for _ in range(iters):
        act = ~done
        if not np.any(act):
            break
        R, J, _ = ritz_residual(bm, nus[act], f, X[act], jacobian=True)
        bad = np.abs(np.linalg.det(J)) < 1e-300
        J[bad] = np.eye(4)
        d = np.linalg.solve(J, -R[..., None])[..., 0]
        d[bad] = np.nan
        X[act] += d
        small = np.max(np.abs(d), axis=1) <= tol * (1 + np.max(np.abs(X[act]), axis=1))
        sub = np.flatnonzero(act)
        done[sub[small | ~np.all(np.isfinite(d), axis=1)]] = True
    R = ritz_residual(bm, nus, f, np.where(np.isfinite(X), X, 0.0))
    ok = np.all(np.isfinite(X), axis=1) & (np.max(np.abs(R), axis=1) < 1e-10)
    return X, ok


def _on_branch(branch: FloatArray, nu0: float, X0: FloatArray, tol: float = 5e-3) -> bool:
    """Whether (X0, ν0) or its mirror (ζ → −ζ) lies within ``tol`` of the traced polyline."""
    pts = np.concatenate([branch[:, :4], branch[:, 4:5]], axis=1)
    y = np.concatenate([X0, [nu0]])
    a, seg = pts[:-1], pts[1:] - pts[:-1]
    len2 = np.maximum(np.sum(seg * seg, axis=1), 1e-300)
    d = np.inf
    for yy in (y, y * np.array([1, 1, -1, -1, 1])):
        t = np.clip(np.sum((yy - a) * seg, axis=1) / len2, 0.0, 1.0)
        near = a + t[:, None] * seg
        d = min(d, float(np.min(np.linalg.norm(near - yy, axis=1))) if len(a) else float(np.linalg.norm(pts[0] - yy)))
    return d < tol


def _newton_fixed(
    bm: BauerModel, nu: float, f: float, X0: ArrayLike, iters: int = 40, tol: float = 1e-13
) -> FloatArray | None:
    X = np.array(X0, dtype=float)
    for _ in range(iters):
        R, J, _ = ritz_residual(bm, nu, f, X, jacobian=True)
        try:
            d = np.linalg.solve(J, -R)
        except np.linalg.LinAlgError:
            return None
        X = X + d
        if not np.all(np.isfinite(X)) or np.max(np.abs(X)) > 10:
            return None
        if np.max(np.abs(d)) <= tol * (1 + np.max(np.abs(X))):
            R = ritz_residual(bm, nu, f, X)
            return X if np.max(np.abs(R)) < 1e-10 else None
    return None


def _trace(
    bm: BauerModel,
    f: float,
    nu0: float,
    X0: FloatArray,
    *,
    max_steps: int,
    h0: float = 1e-2,
    hmin: float = 1e-7,
    hmax: float = 4e-2,
) -> FloatArray:
    """Pseudo-arclength continuation of the Ritz conditions in Y = (A, B, D, E, ν)."""
    Y0 = np.concatenate([X0, [nu0]])

    def tangent(Y: FloatArray, prev: FloatArray | None = None) -> FloatArray:
        _, Jx, Jn = ritz_residual(bm, Y[4], f, Y[:4], jacobian=True)
        Jf = np.concatenate([Jx, Jn[:, None]], axis=1)
        # Null vector of the 4×5 Jacobian.
        _, _, vt = np.linalg.svd(Jf)
        t = vt[-1]
        if prev is not None and t @ prev < 0:
            t = -t
        return t

    pieces: list[FloatArray] = []
    closed = False
    for direction in (1.0, -1.0):
        if closed:
            pieces.append(Y0[None, :])
            break
        Y = Y0.copy()
        t = tangent(Y) * direction
        h = h0
        pts = [Y.copy()]
        for _ in range(max_steps // 2):
            ok = False
            while h >= hmin:
                Yp = Y + h * t
                Z = Yp.copy()
                for it in range(12):  # noqa: B007  (it is read after the loop)
                    R, Jx, Jn = ritz_residual(bm, Z[4], f, Z[:4], jacobian=True)
                    G = np.concatenate([R, [t @ (Z - Yp)]])
                    JJ = np.vstack([np.concatenate([Jx, Jn[:, None]], axis=1), t])
                    try:
                        d = np.linalg.solve(JJ, -G)
                    except np.linalg.LinAlgError:
                        break
                    Z = Z + d
                    if np.max(np.abs(d)) < 1e-13:
                        ok = np.max(np.abs(ritz_residual(bm, Z[4], f, Z[:4]))) < 1e-10
                        break
                if ok:
                    break
                h *= 0.5
            if not ok:
                break
            # The branch ends on the planar solution (a pitchfork, D = E = 0);
            # a step across it lands on the mirror branch (−D, −E): the
            # out-of-plane vector reversing marks it.
            if Z[2] * Y[2] + Z[3] * Y[3] < 0:
                break
            t = tangent(Z, t)
            Y = Z
            pts.append(Y.copy())
            if len(pts) > 10 and np.linalg.norm(Y - Y0) < 1.5 * h:
                closed = True
                break
            if it <= 3:
                h = min(hmax, 1.5 * h)
            # Stop where the branch joins the planar solution (its out-of-plane
            # part vanishes; beyond it lies the mirror image or the planar branch).
            if np.hypot(Y[2], Y[3]) < 1e-4 * (1.0 + np.hypot(Y[0], Y[1])) or Y[4] <= 0.02 or Y[4] > 10.0:
                break
            if (Y[0] ** 2 + Y[1] ** 2 + Y[2] ** 2 + Y[3] ** 2) > 2.0:
                break
        pieces.append(np.array(pts))
    return np.concatenate([pieces[1][::-1], pieces[0][1:]], axis=0)
