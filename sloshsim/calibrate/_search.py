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

import numpy as np

from .._typing import FloatArray

__all__ = ["Alternative", "Coordinates", "sobol_box", "distinct_best", "lr_threshold"]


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
