"""The undamped nonplanar response (B = D = 0): the p = 2 closed form and the exact curve ν(A) for any p.

For η = A cos τ, ζ = E sin τ the two remaining Ritz conditions are solved for
(A, w = E²): for p = 2 as a cubic in A (docs/model.md §5), for any p by
eliminating ν² (a polynomial of degree p in w for each A,
:func:`nonplanar_curve`) and refining each crossing of a requested ν by
Newton.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
import numpy.typing as npt
from numpy.polynomial import polynomial as P

from .._typing import ArrayLike, FloatArray
from ..model import BauerModel
from ._ritz import _forcing, _order, _planar_only, _roots_rows, _spring_moments, hb_equivalent

if TYPE_CHECKING:
    from ._ritz import HBModel

#: The undamped nonplanar solutions at each ν: a list of (A, w = E²) per frequency.
_AW: TypeAlias = list[list[tuple[float, float]]]


def _nonplanar_p2(bm: BauerModel, nus: ArrayLike, f: float) -> _AW:
    """Undamped p = 2 closed form: for each ν, list of (A, E²)."""
    C2, al = bm.C**2, bm.alpha
    x = np.asarray(nus, dtype=float) ** 2
    # Cubic in A from eliminating E² (docs/model.md §5):
    # (α² − 2C²αx) A³ + (2C²x² − 2C²x − αx + α) A + (C²x² − 3/2 αx) f = 0
    c = np.column_stack(
        [
            (C2 * x * x - 1.5 * al * x) * f,
            2 * C2 * x * x - 2 * C2 * x - al * x + al,
            np.zeros_like(x),
            al * al - 2 * C2 * al * x,
        ]
    )
    out: _AW = []
    for xi, roots in zip(x, _roots_rows(c)):
        # E² from the second Ritz condition divided by E (exact for it):
        den = 0.75 * al - 0.5 * xi * C2
        if den == 0.0:
            out.append([])
            continue
        out.append([(A, (xi - 1.0 - 0.5 * xi * C2 * A * A - 0.25 * al * A * A) / den) for A in roots if A != 0.0])
    return out


def _g1g2(bm: BauerModel, x: FloatArray, f: float, A: FloatArray, w: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Undamped nonplanar Ritz conditions G1 (η, cos) and G2/E (ζ, sin) at A, w = E²."""
    p = bm.order
    cc, ss = _spring_moments(p)
    a2 = A * A
    Sc = sum(cc[k] * a2**k * w ** (p - 1 - k) for k in range(p))
    Ss = sum(ss[k] * a2**k * w ** (p - 1 - k) for k in range(p))
    C2, al = bm.C**2, bm.alpha
    g1 = -x * A - 0.5 * C2 * x * A * (a2 - w) + A * (1.0 + al * Sc) - x * f
    g2 = -x + 0.5 * C2 * x * (a2 - w) + 1.0 + al * Ss
    return g1, g2


def _g_jac(bm: BauerModel, x: FloatArray, f: float, A: FloatArray, w: FloatArray) -> FloatArray:
    """∂(G1, G2/E)/∂(A, w)."""
    p = bm.order
    cc, ss = _spring_moments(p)
    a2 = A * A
    C2, al = bm.C**2, bm.alpha
    Sc = sum(cc[k] * a2**k * w ** (p - 1 - k) for k in range(p))
    dSc_da2 = sum(cc[k] * k * a2 ** (k - 1) * w ** (p - 1 - k) for k in range(1, p))
    dSc_dw = sum(cc[k] * (p - 1 - k) * a2**k * w ** (p - 2 - k) for k in range(p - 1))
    dSs_da2 = sum(ss[k] * k * a2 ** (k - 1) * w ** (p - 1 - k) for k in range(1, p))
    dSs_dw = sum(ss[k] * (p - 1 - k) * a2**k * w ** (p - 2 - k) for k in range(p - 1))
    g1A = -x - 0.5 * C2 * x * (3 * a2 - w) + 1.0 + al * Sc + A * al * dSc_da2 * 2 * A
    g1w = 0.5 * C2 * x * A + A * al * dSc_dw
    g2A = C2 * x * A + al * dSs_da2 * 2 * A
    g2w = -0.5 * C2 * x + al * dSs_dw
    return np.array([[g1A, g1w], [g2A, g2w]])


def _newton_aw_batch(
    bm: BauerModel, x: ArrayLike, f: float, A: ArrayLike, w: ArrayLike, iters: int = 30
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.bool_]]:
    """Newton on (G1, G2/E) in (A, w = E²) at many (x = ν², A, w) at once.

    Returns (A, w, converged), each shape (m,); converged means both
    conditions hold to 1e-11 (1 + x + f).
    """
    A, w, x = (np.array(z, dtype=float) for z in (A, w, x))
    done = np.zeros(len(A), dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for _ in range(iters):
            act = np.flatnonzero(~done)
            if act.size == 0:
                break
            g1, g2 = _g1g2(bm, x[act], f, A[act], w[act])
            (j11, j12), (j21, j22) = _g_jac(bm, x[act], f, A[act], w[act])
            det = j11 * j22 - j12 * j21
            dA = (-g1 * j22 + g2 * j12) / det
            dw = (-g2 * j11 + g1 * j21) / det
            A[act] += dA
            w[act] += dw
            small = (np.abs(dA) <= 1e-15 * (1 + np.abs(A[act]))) & (np.abs(dw) <= 1e-15 * (1 + np.abs(w[act])))
            done[act[small | ~np.isfinite(dA) | ~np.isfinite(dw)]] = True
        g1, g2 = _g1g2(bm, x, f, A, w)
        ok = (
            np.isfinite(A)
            & np.isfinite(w)
            & (np.abs(g1) <= 1e-11 * (1 + np.abs(x) + abs(f)))
            & (np.abs(g2) <= 1e-11 * (1 + np.abs(x) + abs(f)))
        )
    return A, w, ok


@dataclass(frozen=True, eq=False)
class NonplanarCurve:
    """The undamped nonplanar curve as a function of A (exact).

    For each A (n,), up to k solutions (ν, E) of the two Ritz conditions:
    nu, E have shape (n, k), NaN-padded; E > 0.
    """

    model: HBModel
    forcing: float
    A: FloatArray
    nu: FloatArray
    E: FloatArray


def _curve_points(bm: BauerModel, f: float, A: ArrayLike) -> _AW:
    """For each A (array): list of (x, w) on the undamped nonplanar curve (any p)."""
    p = bm.order
    cc, ss = _spring_moments(p)
    C2, al = bm.C**2, bm.alpha
    A = np.asarray(A, dtype=float)
    a2 = A * A
    n = len(A)
    # S(a2, w) as polynomials in w: coefficient of w^(p−1−k) is c_k a2^k.
    Sc = np.zeros((n, p))
    Ss = np.zeros((n, p))
    for k in range(p):
        Sc[:, p - 1 - k] += cc[k] * a2**k
        Ss[:, p - 1 - k] += ss[k] * a2**k
    # From G1: x (A + ½C²A(a2 − w) + f) = A (1 + α Sc);  from G2/E: x (1 − ½C²(a2 − w)) = 1 + α Ss.
    n1 = al * A[:, None] * Sc
    n1[:, 0] += A
    d1 = np.column_stack([A + 0.5 * C2 * A * a2 + f, -0.5 * C2 * A])
    n2 = al * Ss
    n2[:, 0] += 1.0
    d2 = np.column_stack([1.0 - 0.5 * C2 * a2, np.full(n, 0.5 * C2)])
    poly = np.zeros((n, p + 1))
    for i in range(p):
        for j in range(2):
            poly[:, i + j] += n1[:, i] * d2[:, j] - n2[:, i] * d1[:, j]
    out = []
    for i, roots in enumerate(_roots_rows(poly)):
        pts = []
        if A[i] != 0:
            for w in roots[roots > 0]:
                den = d2[i, 0] + d2[i, 1] * w
                if den == 0:
                    continue
                x = P.polyval(w, n2[i]) / den
                if x > 0:
                    pts.append((x, w))
        out.append(pts)
    return out


def nonplanar_curve(model: HBModel, forcing: float, A: ArrayLike) -> NonplanarCurve:
    """The undamped nonplanar response ν(A), E(A) for any spring order p (exact).

    Eliminating ν² between the two Ritz conditions leaves a polynomial of
    degree p in w = E² for each A; each positive root gives ν² > 0 back.

    Parameters
    ----------
    model : BauerModel or PendulumModel (damping ignored)
    forcing : float (>= 0)
    A : array (n,), nonzero amplitudes of η (the cos Ωt part, signed).
    """
    f = _forcing(forcing)
    bm = _planar_only(hb_equivalent(model), "nonplanar harmonic balance")
    _order(bm)
    A = np.atleast_1d(np.asarray(A, dtype=float))
    if np.any(~np.isfinite(A)):
        raise ValueError(f"A must be finite (got {A!r})")
    pts = _curve_points(bm, f, A)
    k = max(1, max(len(s) for s in pts))
    nu = np.full((len(A), k), np.nan)
    E = np.full((len(A), k), np.nan)
    for i, s in enumerate(sorted(s_, key=lambda t: t[0]) for s_ in pts):
        for j, (x, w) in enumerate(s):
            nu[i, j] = math.sqrt(x)
            E[i, j] = math.sqrt(w)
    return NonplanarCurve(model=model, forcing=f, A=A, nu=nu, E=E)


def _nonplanar_general(bm: BauerModel, nus: Sequence[float] | FloatArray, f: float, n_grid: int = 3000) -> _AW:
    """Undamped nonplanar solutions at each ν for any p, from the exact curve ν(A).

    The curve is sampled at ``n_grid`` amplitudes in (−1, 1); each crossing
    of a requested ν between neighbouring samples (same root index) is
    refined by Newton on the two Ritz conditions in (A, E²).
    """
    A = np.concatenate([-np.geomspace(1.0, 1e-6, n_grid // 2), np.geomspace(1e-6, 1.0, n_grid // 2)])
    pts = [sorted(row, key=lambda t: t[1]) for row in _curve_points(bm, f, A)]
    k = max([len(s) for s in pts] + [0])
    X = np.full((len(A), k), np.nan)
    W = np.full((len(A), k), np.nan)
    for i, s in enumerate(pts):
        for j, (x, w) in enumerate(s):
            X[i, j], W[i, j] = x, w
    # Every crossing of every requested ν first, then one batched Newton for all.
    idx: list[int] = []
    a0: list[float] = []
    w0: list[float] = []
    for i_nu, nu in enumerate(nus):
        x = nu * nu
        for j in range(k):
            d = X[:, j] - x
            hit = np.flatnonzero(
                np.isfinite(d[:-1])
                & np.isfinite(d[1:])
                & (np.sign(d[:-1]) * np.sign(d[1:]) <= 0)
                & (np.sign(A[:-1]) == np.sign(A[1:]))
            )
            den = d[hit] - d[hit + 1]
            t = np.where(den != 0, d[hit] / np.where(den != 0, den, 1.0), 0.5)
            idx.extend([i_nu] * len(hit))
            a0.extend(A[hit] + t * (A[hit + 1] - A[hit]))
            w0.extend(W[hit, j] + t * (W[hit + 1, j] - W[hit, j]))
    out: _AW = [[] for _ in nus]
    if not idx:
        return out
    at = np.array(idx)
    As, ws, ok = _newton_aw_batch(bm, np.asarray(nus, dtype=float)[at] ** 2, f, np.array(a0), np.array(w0))
    for i_nu, Ar, wr, good in zip(at, As, ws, ok):
        if not good or wr <= 0:
            continue
        sols = out[i_nu]
        if not any(abs(Ar - s[0]) < 1e-9 * (1 + abs(s[0])) and abs(wr - s[1]) < 1e-9 for s in sols):
            sols.append((float(Ar), float(wr)))
    return out


def _nonplanar_p2_or_general(bm: BauerModel, nus: FloatArray, f: float) -> _AW:
    if bm.order == 2:
        return [[(A, w) for A, w in row if w > 0] for row in _nonplanar_p2(bm, nus, f)]
    return _nonplanar_general(bm, nus, f)
