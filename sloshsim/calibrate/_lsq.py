"""Least squares with bounds, and what the Jacobian at the optimum says about the parameters.

Every fit of :mod:`sloshsim.calibrate` minimizes ½‖r(x)‖² over the freed
parameters x with :func:`scipy.optimize.least_squares` (trust-region
reflective, so that α_s, C_s, γ_s stay >= 0), then linearizes at the optimum:

    cov = s² (JᵀJ)⁻¹,   s² = ‖r‖² / (n − p),

J the Jacobian of the residuals by central differences, n residuals, p
parameters.  The 95 % interval of parameter i is x_i ± t₀.₉₇₅(n − p) √cov_ii,
the correlation is cov_ij / √(cov_ii cov_jj).  A direction of parameter space
the data do not see at all (a singular value of J below 1e-10 of the largest)
makes the parameters along it undetermined: their intervals are infinite and
their correlations NaN, rather than a confident number.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .. import _validate as v
from .._typing import ArrayLike, FloatArray

if TYPE_CHECKING:
    from ..model import BauerModel

__all__ = [
    "Parameter",
    "PARAMETERS",
    "check_fit",
    "solve",
    "Solution",
    "model_with",
    "MODEL_FIELDS",
    "interval_stats",
    "fd_jacobian",
    "correlation_dict",
    "hac_covariance",
    "bartlett_bandwidth",
]


@dataclass(frozen=True)
class Parameter:
    """A parameter a fit may free: its name, symbol, unit, lower bound and typical size (for scaling)."""

    name: str
    symbol: str
    unit: str
    lower: float
    typical: float


#: Every parameter any fit knows; ``typical`` of "omega" and the masses is replaced by the model's own value.
PARAMETERS = {
    "alpha": Parameter("alpha", "α_s", "", 0.0, 0.5),
    "C": Parameter("C", "C_s", "", 0.0, 1.0),
    "gamma": Parameter("gamma", "γ_s", "", 0.0, 0.01),
    "omega": Parameter("omega", "ω_s", "rad/s", 1e-12, 1.0),
    "drag": Parameter("drag", "δ_s", "", 0.0, 0.1),
    "delay": Parameter("delay", "τ_d", "s", -math.inf, 0.01),
    "rigid_mass": Parameter("rigid_mass", "m_rigid", "kg", -math.inf, 1.0),
    "force_offset": Parameter("force_offset", "F_0", "N", -math.inf, 1.0),
    "wave_offset": Parameter("wave_offset", "w_0", "m", -math.inf, 1e-3),
    "cg_offset": Parameter("cg_offset", "c_0", "m", -math.inf, 1e-3),
    "force_drift": Parameter("force_drift", "Ḟ_0", "N/s", -math.inf, 0.01),
    "wave_drift": Parameter("wave_drift", "ẇ_0", "m/s", -math.inf, 1e-5),
    "cg_drift": Parameter("cg_drift", "ċ_0", "m/s", -math.inf, 1e-5),
}

#: Parameters that are fields of :class:`sloshsim.BauerModel`.
MODEL_FIELDS = ("alpha", "C", "gamma", "omega", "drag")


def check_fit(fit: str | Iterable[str], allowed: tuple[str, ...], what: str) -> tuple[str, ...]:
    """``fit`` as a tuple of distinct names, each one of ``allowed``."""
    if isinstance(fit, str):
        fit = (fit,)
    try:
        names = tuple(fit)
    except TypeError:
        raise ValueError(f"fit must be a sequence of parameter names from {', '.join(allowed)} (got {fit!r})") from None
    if not names:
        raise ValueError(f"fit must name at least one parameter of {what}: {', '.join(allowed)}")
    for name in names:
        v.choice("fit", name, allowed)
    if len(set(names)) != len(names):
        raise ValueError(f"fit names a parameter twice (got {names!r})")
    return names


def model_with(model: BauerModel, values: Mapping[str, float]) -> BauerModel:
    """``model`` with the model fields among ``values`` replaced."""
    changes = {k: float(values[k]) for k in MODEL_FIELDS if k in values}
    return model.replace(**changes) if changes else model


@dataclass(frozen=True, eq=False)
class Solution:
    """The optimum and its linearized statistics.

    Attributes
    ----------
    names : tuple of str, the parameters in the order of x.
    x : (p,) optimum.
    residuals : (n,) r(x).
    jacobian : (n, p) ∂r/∂x at x (central differences).
    covariance : (p, p).
    intervals : dict name → (low, high), 95 %.
    correlation : (p, p), NaN where undetermined.
    dof : n − p.
    sigma : s, the residuals' standard deviation estimate.
    nfev : residual evaluations spent (the optimizer's and the differences').
    elapsed : wall time, s.
    message : the optimizer's status message.
    """

    names: tuple[str, ...]
    x: FloatArray
    residuals: FloatArray
    jacobian: FloatArray
    covariance: FloatArray
    intervals: dict[str, tuple[float, float]]
    correlation: FloatArray
    dof: int
    sigma: float
    nfev: int
    elapsed: float
    message: str


def _steps(x: FloatArray, typical: ArrayLike, rel: float) -> FloatArray:
    return rel * np.maximum(np.abs(x), typical)


def fd_jacobian(
    fun: Callable[[FloatArray], FloatArray],
    x: ArrayLike,
    typical: ArrayLike,
    *,
    rel: float = 1e-6,
    central: bool = True,
    r0: FloatArray | None = None,
    lower: FloatArray | None = None,
) -> FloatArray:
    """∂fun/∂x by finite differences (central, or forward from ``r0``), columns of (n, p).

    Steps are ``rel`` × max(|x_i|, typical_i).  A central step that would cross
    a lower bound is made one-sided there.
    """
    x = np.asarray(x, dtype=float)
    h = _steps(x, typical, rel)
    cols = []
    if r0 is None:
        r0 = fun(x)
    for i in range(len(x)):
        e = np.zeros_like(x)
        e[i] = h[i]
        if central and (lower is None or x[i] - h[i] >= lower[i]):
            cols.append((fun(x + e) - fun(x - e)) / (2 * h[i]))
        else:
            cols.append((fun(x + e) - r0) / h[i])
    return np.column_stack(cols)


def solve(
    fun: Callable[[FloatArray], ArrayLike],
    names: Iterable[str],
    x0: ArrayLike,
    *,
    typical: ArrayLike,
    lower: ArrayLike,
    jac: Callable[[FloatArray], FloatArray] | None = None,
    max_nfev: int = 200,
    rel_step: float = 1e-6,
    n_data: int | None = None,
    stat_jac: Callable[[FloatArray], ArrayLike] | None = None,
    series: Sequence[slice] | None = None,
) -> Solution:
    """Minimize ½‖fun(x)‖² from ``x0`` with x >= ``lower``; statistics at the optimum.

    Parameters
    ----------
    fun : callable (p,) → (n,)
        Residuals.
    names : sequence of str, the parameters.
    x0, typical, lower : (p,) start, typical magnitude (step and scale), lower bounds.
    jac : callable x → (n, p), optional
        Jacobian used during the iterations (default: forward differences).
        The statistics always use central differences of ``fun``.
    max_nfev : int
        Iterations allowed to the optimizer.
    n_data : int, optional
        How many of the residuals are noisy data (the first ones); the rest are
        penalties, which enter ‖r‖² but not the degrees of freedom n − p of s².
        Default: all.
    stat_jac : callable x → (n, p), optional
        Jacobian for the statistics (default: central differences of ``fun``).
    series : sequence of slice, optional
        The residuals are time series, one per slice (a record's streams), whose
        errors may be correlated in time: the covariance is then Newey and West's
        (:func:`hac_covariance`) instead of s² (JᵀJ)⁻¹, which assumes independent
        errors and is far too narrow for a densely sampled record.
    """
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    names = tuple(names)
    x0 = np.asarray(x0, dtype=float)
    typical = np.asarray(typical, dtype=float)
    lower = np.asarray(lower, dtype=float)
    count = [0]

    def counted(x: FloatArray) -> FloatArray:
        count[0] += 1
        return np.asarray(fun(x), dtype=float)

    jac_used: Callable[[FloatArray], FloatArray]
    if jac is None:

        def jac_fd(x: FloatArray) -> FloatArray:
            return fd_jacobian(counted, x, typical, rel=rel_step, central=False, lower=lower)

        jac_used = jac_fd
    else:
        jac_used = jac
    r_start = counted(x0)
    n, p = len(r_start) if n_data is None else int(n_data), len(x0)
    if n <= p:
        raise ValueError(
            f"the data give {n} residuals for {p} parameters ({', '.join(names)}); "
            f"a fit needs more data than parameters"
        )
    # x0 strictly inside the bounds (trf requires it).
    x_inside = np.maximum(x0, lower + 1e-9 * typical)
    res = least_squares(
        counted,
        x_inside,
        jac=jac_used,
        bounds=(lower, np.full(p, np.inf)),
        method="trf",
        x_scale=typical,
        xtol=1e-10,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=max_nfev,
    )
    x = res.x
    r = counted(x)
    if stat_jac is None:
        J = fd_jacobian(counted, x, typical, rel=max(rel_step, 1e-7) * 10, central=True, r0=r, lower=lower)
    else:
        J = np.asarray(stat_jac(x), dtype=float)
    dof = n - p
    s2 = float(r @ r) / dof
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    keep = S > 1e-10 * (S[0] if S.size and S[0] > 0 else 1.0)
    inv = np.where(keep, 1.0 / np.where(keep, S, 1.0) ** 2, np.inf)
    # Directions the data cannot see get infinite variance; keep them out of the finite entries.
    Vk = Vt[keep]
    cov = s2 * (Vk.T * inv[keep]) @ Vk
    if series is not None:
        # J⁺ restricted to the directions the data see
        pinv = (Vk.T / S[keep]) @ U[:, keep].T
        cov = hac_covariance(pinv, r, series)
    undetermined = np.any(np.abs(Vt[~keep]) > 1e-8, axis=0) if np.any(~keep) else np.zeros(p, bool)
    intervals, corr = interval_stats(names, x, cov, dof, undetermined)
    cov = np.where(np.outer(undetermined, undetermined) & np.eye(p, dtype=bool), np.inf, cov)
    return Solution(
        names=names,
        x=x,
        residuals=r,
        jacobian=J,
        covariance=cov,
        intervals=intervals,
        correlation=corr,
        dof=dof,
        sigma=math.sqrt(s2),
        nfev=count[0],
        elapsed=time.perf_counter() - t0,
        message=str(res.message),
    )


def bartlett_bandwidth(r: FloatArray) -> int:
    """Lags of the Bartlett kernel for a series ``r``: Andrews' (1991) AR(1) plug-in rule.

    L = 1.1447 (a n)^(1/3), a = 4ρ² / ((1 − ρ)² (1 + ρ)²), ρ the lag-one
    autocorrelation (capped at 0.999); at most n − 1.
    """
    r = np.asarray(r, dtype=float) - np.mean(r)
    n = len(r)
    den = float(r @ r)
    if n < 3 or den == 0.0:
        return 0
    rho = min(max(float(r[1:] @ r[:-1]) / den, -0.999), 0.999)
    a = 4 * rho * rho / ((1 - rho) ** 2 * (1 + rho) ** 2)
    return int(min(n - 1, math.ceil(1.1447 * (a * n) ** (1.0 / 3.0))))


def hac_covariance(pinv: FloatArray, r: FloatArray, series: Sequence[slice]) -> FloatArray:
    """Covariance of x̂ = x − J⁺ r for residuals correlated in time within each series.

    The sandwich J⁺ Σ J⁺ᵀ, Σ the residuals' covariance, by Newey and West's
    estimator (Econometrica 55, 703, 1987) prewhitened as Andrews and Monahan
    (Econometrica 60, 953, 1992) do: per series, the scores g_t = J⁺[:, t] r_t are
    filtered by the residuals' lag-one autocorrelation ρ (capped at ±0.97),
    g*_t = g_t − ρ g_(t−1); their long-run covariance is the Bartlett-weighted sum

        S* = Σ_{|l| ≤ L} (1 − |l|/(L + 1)) Σ_t g*_t g*_(t−l)ᵀ,

    L from :func:`bartlett_bandwidth` of the whitened residuals; recoloured,
    S = S* / (1 − ρ)².  The series add up; times n/(n − p).  With independent
    errors (ρ = 0, L = 0) it is White's heteroskedasticity-consistent estimator,
    which for equal variances is s² (JᵀJ)⁻¹; for noise correlated over many
    samples (a 500 Hz record) it is many times wider, as it must be.
    """
    pinv = np.asarray(pinv, dtype=float)
    r = np.asarray(r, dtype=float)
    p, n = pinv.shape
    G = pinv * r[None, :]
    S = np.zeros((p, p))
    for sl in series:
        g = G[:, sl]
        rs = r[sl]
        m = g.shape[1]
        if m < 3:
            S += g @ g.T
            continue
        rc = rs - rs.mean()
        den = float(rc @ rc)
        rho = 0.0 if den == 0.0 else min(max(float(rc[1:] @ rc[:-1]) / den, -0.97), 0.97)
        gw = g[:, 1:] - rho * g[:, :-1]
        L = bartlett_bandwidth(rs[1:] - rho * rs[:-1])
        Sw = gw @ gw.T
        for lag in range(1, min(L, gw.shape[1] - 1) + 1):
            w = 1.0 - lag / (L + 1.0)
            Gl = gw[:, lag:] @ gw[:, :-lag].T
            Sw += w * (Gl + Gl.T)
        S += Sw / (1.0 - rho) ** 2
    return S * (n / max(n - p, 1))


def interval_stats(
    names: Sequence[str], x: ArrayLike, cov: FloatArray, dof: int, undetermined: ArrayLike | None = None
) -> tuple[dict[str, tuple[float, float]], FloatArray]:
    """95 % intervals (Student's t with ``dof``) and the correlation matrix from a covariance.

    ``undetermined`` (p,) bool marks parameters of infinite variance (intervals ±inf,
    correlations NaN).  Returns (intervals dict, correlation (p, p)).
    """
    from scipy.stats import t as student

    x = np.asarray(x, dtype=float)
    p = len(x)
    undetermined = np.zeros(p, bool) if undetermined is None else np.asarray(undetermined, bool)
    var = np.diag(cov).copy()
    var[undetermined] = np.inf
    q = float(student.ppf(0.975, dof))
    half = q * np.sqrt(var)
    intervals = {name: (float(x[i] - half[i]), float(x[i] + half[i])) for i, name in enumerate(names)}
    with np.errstate(invalid="ignore", divide="ignore"):
        sd = np.sqrt(var)
        corr = np.asarray(cov, dtype=float) / np.outer(sd, sd)
    corr[undetermined, :] = np.nan
    corr[:, undetermined] = np.nan
    np.fill_diagonal(corr, 1.0)
    return intervals, corr


def correlation_dict(names: Sequence[str], corr: FloatArray) -> dict[str, dict[str, float | None]]:
    """The correlation matrix as {name: {name: r}} (None where undetermined), for JSON."""
    return {
        a: {b: (None if not np.isfinite(corr[i, j]) else float(corr[i, j])) for j, b in enumerate(names)}
        for i, a in enumerate(names)
    }
