"""The global stage of the fits: a space-filling screen, then local fits from the best distinct starts.

Least squares from one start finds the optimum of the basin it starts in.  A
record's objective has many (a sensor delay one slosh period off, a frequency
that puts the free decay a whole cycle out of phase over the record, a damping
an order of magnitude off), and α_s and C_s lie along a narrow curved valley
(planar motion sees mostly κα_s − ½C_s², the backbone's coefficient).  So the
fits first screen a box of the parameters with a scrambled Sobol design in
coordinates where these are simple — log γ_s, and β = κ_p α_s − ½C_s² in place
of α_s when both are freed (order 2) —, the parameters that enter linearly
(offsets, the rigidly carried mass) solved exactly at each point and the delay
profiled over one slosh period; then they run local least squares from the best
few distinct points and keep the lowest.  Any other local optimum whose cost is
within the 95 % likelihood-ratio threshold of the best is reported
(:class:`Alternative`): the data cannot tell the two apart.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._typing import FloatArray

__all__ = [
    "Alternative",
    "Coordinates",
    "sobol_box",
    "distinct_best",
    "lr_threshold",
    "search_box",
    "global_start",
    "alternatives",
]


@dataclass(frozen=True)
class Alternative:
    """Another local optimum the global stage found.

    Attributes
    ----------
    params : dict name → value, as in the result's ``params``.
    cost : ½‖r‖² there (the result's cost is ½‖r‖² at the optimum).
    delta : its cost above the optimum's, in units of the residual variance s²
        (the likelihood-ratio statistic; below :func:`lr_threshold` the data
        cannot tell it from the optimum at 95 %).
    close : bool, delta below that threshold.
    """

    params: dict[str, float]
    cost: float
    delta: float
    close: bool


class Coordinates:
    """The search coordinates u of the physical parameters x, and back.

    gamma → log γ; alpha → β = κα − ½C² when C is freed too (order 2); the rest as they are.
    """

    def __init__(self, names: Sequence[str], kappa: float, order: int) -> None:
        self.names = tuple(names)
        self.kappa = kappa
        self.beta = order == 2 and "alpha" in self.names and "C" in self.names
        self.ia = self.names.index("alpha") if "alpha" in self.names else -1
        self.ic = self.names.index("C") if "C" in self.names else -1
        self.ig = self.names.index("gamma") if "gamma" in self.names else -1

    def to_u(self, x: FloatArray) -> FloatArray:
        x = np.array(x, dtype=float)
        u = x.copy()
        if self.ig >= 0:
            u[..., self.ig] = np.log(np.maximum(x[..., self.ig], 1e-300))
        if self.beta:
            u[..., self.ia] = self.kappa * x[..., self.ia] - 0.5 * x[..., self.ic] ** 2
        return u

    def local_scale(self, typical: FloatArray, lower: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The typical sizes and lower bounds of x carried to u: log γ unbounded of size 1, β of size κ/2."""
        typ = np.array(typical, dtype=float)
        low = np.array(lower, dtype=float)
        if self.ig >= 0:
            typ[self.ig], low[self.ig] = 1.0, -np.inf
        if self.beta:
            typ[self.ia], low[self.ia] = self.kappa * 0.5, -np.inf
        return typ, low

    def to_x_inside(self, u: FloatArray) -> FloatArray:
        """:meth:`to_x` with α_s held at its bound 0 where β + ½C² < 0 (the local fits move β freely)."""
        x = self.to_x(u)
        if self.beta:
            x[..., self.ia] = np.maximum(x[..., self.ia], 0.0)
        return x

    def to_x(self, u: FloatArray) -> FloatArray:
        u = np.array(u, dtype=float)
        x = u.copy()
        if self.ig >= 0:
            x[..., self.ig] = np.exp(u[..., self.ig])
        if self.beta:
            x[..., self.ia] = (u[..., self.ia] + 0.5 * u[..., self.ic] ** 2) / self.kappa
        return x


def sobol_box(n: int, lower: FloatArray, upper: FloatArray, seed: int = 0) -> FloatArray:
    """``n`` points (rounded up to a power of two) of a scrambled Sobol design in the box, (n, d)."""
    from scipy.stats import qmc

    d = len(lower)
    m = max(1, math.ceil(math.log2(max(n, 2))))
    pts = qmc.Sobol(d, scramble=True, seed=seed).random_base2(m)
    return np.asarray(lower) + pts * (np.asarray(upper) - np.asarray(lower))


def distinct_best(
    points: FloatArray, costs: FloatArray, scale: FloatArray, k: int, min_distance: float = 0.1
) -> list[int]:
    """Indices of the ``k`` lowest finite costs whose points are at least ``min_distance`` apart (in units of ``scale``)."""
    order = [int(i) for i in np.argsort(costs) if np.isfinite(costs[i])]
    out: list[int] = []
    for i in order:
        if all(np.max(np.abs((points[i] - points[j]) / scale)) >= min_distance for j in out):
            out.append(i)
        if len(out) == k:
            break
    return out


def lr_threshold(p: int) -> float:
    """χ²_p's 95 % quantile over 2: the rise of ½‖r‖²/s² that the data resolve at 95 %."""
    from scipy.stats import chi2

    return 0.5 * float(chi2.ppf(0.95, p))


def local_fits(
    fun: Callable[[FloatArray], FloatArray],
    jac: Callable[[FloatArray], FloatArray],
    starts: Sequence[FloatArray],
    lower: FloatArray,
    scale: FloatArray,
    max_nfev: int,
) -> list[tuple[float, FloatArray]]:
    """Bounded least squares (trust-region reflective) from each start: [(½‖r‖², x)], lowest first."""
    from scipy.optimize import least_squares

    out = []
    for x0 in starts:
        x_in = np.maximum(np.asarray(x0, dtype=float), lower + 1e-9 * scale)
        res = least_squares(
            fun,
            x_in,
            jac=jac,
            bounds=(lower, np.full(len(x_in), np.inf)),
            method="trf",
            x_scale=scale,
            xtol=1e-10,
            ftol=1e-12,
            gtol=1e-12,
            max_nfev=max_nfev,
        )
        out.append((float(res.cost), np.asarray(res.x, dtype=float)))
    out.sort(key=lambda c: c[0])
    return out


def search_box(
    names: Sequence[str], model: Any, coords: Coordinates, nominal: Any | None = None
) -> tuple[FloatArray, FloatArray]:
    """The box of the screen in the search coordinates of ``names`` (model fields).

    It holds both the start ``model`` and the ``nominal`` one (the tank's, before a
    user's start values; default the start), so a bad start does not move the box
    off the truth: γ_s from a tenth of the smaller to ten times the larger
    (log-uniform), ω_s from 0.9 of the smaller to 1.1 of the larger, α_s from 0 to
    max(3 α_s, 1.5) of either, C_s from 0 to 2 max(C_s, 1) of either; with α_s and
    C_s both, β over the range they span (points with α_s < 0 are dropped); δ_s
    (drag) from 0 to max(3 δ_s, 1) of either, linear (0, no drag, is a value the
    data may ask for; a log scale would never reach it).
    """
    nominal = model if nominal is None else nominal
    both = (model, nominal)
    lo: list[float] = []
    hi: list[float] = []
    a_hi = max(max(3 * m.alpha for m in both), 1.5)
    c_hi = 2 * max(max(m.C for m in both), 1.0)
    for k in names:
        if k == "gamma":
            g = [max(m.gamma, 1e-4) for m in both]
            span = (math.log(min(g) / 10), math.log(max(g) * 10))
        elif k == "omega":
            span = (0.9 * min(m.omega for m in both), 1.1 * max(m.omega for m in both))
        elif k == "alpha":
            span = (-0.5 * c_hi * c_hi, model.kappa * a_hi) if coords.beta else (0.0, a_hi)
        elif k == "C":
            span = (0.0, c_hi)
        elif k == "drag":
            span = (0.0, max(max(3 * m.drag for m in both), 1.0))
        else:
            raise ValueError(f"no search range for {k!r}")
        lo.append(span[0])
        hi.append(span[1])
    return np.array(lo), np.array(hi)


def global_start(
    fun: Callable[[FloatArray], FloatArray],
    names: Sequence[str],
    x0: FloatArray,
    model: Any,
    typical: FloatArray,
    lower: FloatArray,
    *,
    points: int = 64,
    starts: int = 3,
    seed: int = 0,
    max_nfev: int = 100,
    nominal: Any | None = None,
) -> tuple[FloatArray, list[tuple[float, FloatArray]]]:
    """The global stage for a fit whose residuals are cheap (harmonic balance, a backbone).

    ``names`` are model fields (the parameters of x, in order).  The start and a
    Sobol screen of ``points`` in :func:`search_box`, then bounded least squares
    in the search coordinates from the ``starts`` best distinct points.  Returns
    the best x and every local fit's (½‖r‖², x), lowest first.
    """
    names = tuple(names)
    coords = Coordinates(names, model.kappa, model.order)
    lo, hi = search_box(names, model, coords, nominal)
    U = np.vstack([coords.to_u(np.asarray(x0, dtype=float))[None, :], sobol_box(points, lo, hi, seed)])
    X = coords.to_x(U)
    keep = np.all(X >= np.asarray(lower), axis=1)
    U, X = U[keep], X[keep]
    costs = np.full(len(U), np.inf)
    for i, x in enumerate(X):
        with np.errstate(all="ignore"):
            try:
                r = np.asarray(fun(x), dtype=float)
            except (ValueError, ArithmeticError):
                continue
        if np.all(np.isfinite(r)):
            costs[i] = 0.5 * float(r @ r)
    width = np.where(hi > lo, hi - lo, 1.0)
    chosen = distinct_best(U, costs, width, starts, min_distance=0.1)
    if not chosen or chosen == [0]:
        # the start is the screen's best (row 0) and the only candidate: the final fit goes on from it
        return np.asarray(x0, dtype=float), []
    typ_u, lower_u = coords.local_scale(typical, lower)
    to_x = coords.to_x_inside

    def fun_u(u: FloatArray) -> FloatArray:
        return np.asarray(fun(to_x(u)), dtype=float)

    def jac_u(u: FloatArray) -> FloatArray:
        h = 1e-6 * np.maximum(np.abs(u), typ_u)
        r0 = fun_u(u)
        return np.column_stack([(fun_u(u + h[j] * np.eye(len(u))[j]) - r0) / h[j] for j in range(len(u))])

    fits = local_fits(fun_u, jac_u, [U[i] for i in chosen], lower_u, typ_u, max_nfev)
    out = [(c, to_x(u)) for c, u in fits]
    return out[0][1], out


def alternatives(
    names: Sequence[str],
    x: FloatArray,
    residuals: FloatArray,
    dof: int,
    local: Sequence[tuple[float, FloatArray]],
    scale: FloatArray,
) -> tuple[Alternative, ...]:
    """The other local optima of a global stage, with their cost rise over s².

    A local fit's end counts as another optimum when it lies more than two of
    ``scale`` (the optimum's standard errors) from ``x`` in some parameter, and from
    every optimum already listed: a fit that stopped short of the same optimum is
    not one.
    """
    cost = 0.5 * float(residuals @ residuals)
    s2 = 2.0 * cost / max(dof, 1)
    thr = lr_threshold(len(names))
    scale = np.where(np.isfinite(scale) & (np.asarray(scale) > 0), scale, np.inf)
    out: list[Alternative] = []
    for c, xk in local:
        if np.max(np.abs(xk - x) / scale) < 2.0:
            continue
        if any(np.max(np.abs(xk - np.array([a.params[k] for k in names])) / scale) < 2.0 for a in out):
            continue
        delta = (c - cost) / s2 if s2 > 0 else math.inf
        out.append(Alternative({k: float(val) for k, val in zip(names, xk)}, c, float(delta), bool(delta < thr)))
    return tuple(sorted(out, key=lambda a: a.cost))
