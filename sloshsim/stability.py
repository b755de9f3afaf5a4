"""Stability of periodic slosh responses and the planar / erratic / rotary regime map.

* :func:`floquet` — Floquet multipliers of a T-periodic orbit from the exact
  monodromy matrix (analytic variational equations), with the in-plane and
  out-of-plane pairs of a planar orbit separately.
* :func:`mathieu` / :func:`mathieu_edges` — the Miles–Hutton approximate
  criterion the paper used: the out-of-plane perturbation about the
  harmonic-balance planar solution is a damped Mathieu equation, and the
  planar motion is unstable inside its first tongue.
* :func:`regime_map` — for each excitation amplitude and frequency ratio, which
  steady motions are stable, from continued branches of exact periodic orbits
  (:mod:`sloshsim.continuation`); the result plots itself like the paper's Fig. 7.

The derivations are in ``docs/stability.md``.
"""

from __future__ import annotations

import enum
import math
import os
import time
from collections.abc import Iterable
from concurrent.futures import Executor
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Protocol, TypeAlias, Unpack, overload

import numpy as np
import numpy.typing as npt
from scipy.optimize import brentq

from . import _validate as v
from ._pool import check_executor, run_tasks
from ._typing import ArrayLike, FloatArray
from .continuation import STABILITY_TOL, Branch, BranchKind, PeriodMap, continue_branches, to_unit
from .continuation._branch import ComplexArray
from .continuation._continue import ContinuationOptions
from .continuation._periodmap import _derivatives
from .system import check_bauer

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

    from .model import BauerModel

__all__ = [
    "Floquet",
    "floquet",
    "MathieuPoint",
    "mathieu",
    "mathieu_edges",
    "planar_harmonic_balance",
    "Regime",
    "BandEdge",
    "RegimeMap",
    "regime_map",
]

#: Merged ν-intervals (lo, hi), ascending.
_Intervals: TypeAlias = tuple[tuple[float, float], ...]


class _HasState0(Protocol):
    """An orbit given by its state at t = 0 (a PeriodicOrbit, an Event)."""

    @property
    def state0(self) -> FloatArray: ...


class RegimeOptions(ContinuationOptions, total=False):
    """What :func:`regime_map` passes on to :func:`sloshsim.continuation.continue_branches`."""

    seed: bool


#: A state counts as planar when |ζ| and |ζ̇|/ω_s are below this.
PLANAR_TOL = 1e-12
#: Largest accepted periodicity defect |P(s0) − s0|∞ (nondimensional) of an orbit given to floquet.
PERIODICITY_TOL = 1e-7


@dataclass(frozen=True)
class Floquet:
    """Floquet multipliers of one periodic orbit.

    Attributes
    ----------
    multipliers : ndarray (4,) complex
        Eigenvalues of the monodromy matrix, by decreasing modulus.
    monodromy : ndarray (4, 4)
        ∂s(T)/∂s(0) in physical state coordinates (η, ζ, η̇, ζ̇).
    planar : bool
        The orbit lies in ζ ≡ 0.
    in_plane, out_of_plane : ndarray (2,) complex or None
        For planar orbits, the multipliers of the (η, η̇) and (ζ, ζ̇) blocks.
    defect : float
        |P(s0) − s0|∞ of the given orbit (nondimensional), a check of its periodicity.
    """

    multipliers: ComplexArray
    monodromy: FloatArray
    planar: bool
    in_plane: ComplexArray | None
    out_of_plane: ComplexArray | None
    defect: float

    @property
    def stable(self) -> bool:
        """All |μ| <= 1 + STABILITY_TOL (neutral multipliers count as stable)."""
        return bool(np.all(np.abs(self.multipliers) <= 1.0 + STABILITY_TOL))

    @property
    def out_of_plane_stable(self) -> bool:
        if self.out_of_plane is None:
            raise ValueError("out_of_plane_stable is defined for planar orbits only")
        return bool(np.all(np.abs(self.out_of_plane) <= 1.0 + STABILITY_TOL))

    @property
    def exponents(self) -> ComplexArray:
        """Floquet exponents ln(μ)/T per forcing period (log of the multipliers), complex."""
        return np.log(self.multipliers.astype(complex))


def _sorted(mu: ArrayLike) -> ComplexArray:
    mu = np.asarray(mu, dtype=complex)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def floquet(model: BauerModel, nu: float, forcing: float, orbit: _HasState0 | ArrayLike, *, steps: int = 64) -> Floquet:
    """Floquet multipliers of the periodic orbit ``orbit`` of ``model`` at (ν, f).

    Parameters
    ----------
    model : BauerModel
    nu : float
        Ω/ω_s (> 0); the period is T = 2π/(ν ω_s).
    forcing : float
        f = y0/a (>= 0; 0 is a free oscillation of period T).
    orbit : PeriodicOrbit, Event, or array (4,)
        Anything with a ``state0`` attribute, or the physical state
        (η, ζ, η̇, ζ̇) (rates in 1/s) at t = 0, when y_T = +y0.
    steps : int
        Runge–Kutta steps per period of the variational integration.

    Returns
    -------
    Floquet

    Raises
    ------
    ValueError
        If ``orbit`` is not T-periodic to PERIODICITY_TOL.
    """
    check_bauer(model)
    nu = v.positive("nu", nu)
    forcing = v.nonnegative("forcing", forcing)
    steps = v.integer_at_least("steps", steps, 8)
    s0 = np.asarray(getattr(orbit, "state0", orbit), dtype=float)
    if s0.shape != (4,) or not np.all(np.isfinite(s0)):
        raise ValueError(f"orbit must have a state0 of 4 finite numbers (got {s0!r})")
    u0 = to_unit(model, s0)
    mv = PeriodMap(model, forcing, steps=steps)(u0, nu)
    monodromy, _ = _derivatives(mv)
    defect = float(np.max(np.abs(mv.end - u0)))
    if not defect <= PERIODICITY_TOL * max(1.0, float(np.max(np.abs(u0)))):
        raise ValueError(
            f"orbit is not periodic at nu = {nu:g}, forcing = {forcing:g}: "
            f"|P(s0) - s0| = {defect:.3g} > {PERIODICITY_TOL:g}"
        )
    D = np.diag([1.0, 1.0, model.omega, model.omega])
    Phi = D @ monodromy @ np.linalg.inv(D)
    planar = bool(abs(u0[1]) <= PLANAR_TOL and abs(u0[3]) <= PLANAR_TOL)
    ip: ComplexArray | None
    op: ComplexArray | None
    if planar:
        # ζ ≡ 0 is invariant (the equations are odd in (ζ, ζ̇) under the
        # reflection ζ → −ζ), and on it the Jacobian is block-diagonal: the ζ
        # equation has every term proportional to ζ or ζ̇, so ∂(ζ̈)/∂(η, η̇) = 0,
        # and the η equation is even in (ζ, ζ̇), so ∂(η̈)/∂(ζ, ζ̇) = 0.  The
        # monodromy is then block-diagonal too, and the out-of-plane pair alone
        # decides whether the planar motion survives a small swirl.
        ip = _sorted(np.linalg.eigvals(Phi[np.ix_([0, 2], [0, 2])]))
        op = _sorted(np.linalg.eigvals(Phi[np.ix_([1, 3], [1, 3])]))
        mu = _sorted(np.concatenate([ip, op]))
    else:
        ip = op = None
        mu = _sorted(np.linalg.eigvals(Phi))
    return Floquet(mu, Phi, planar, ip, op, defect)


# -- Miles–Hutton / Mathieu criterion ---------------------------------------------


def planar_harmonic_balance(model: BauerModel, nu: float, forcing: float) -> FloatArray:
    """Amplitudes R >= 0 of the damped one-harmonic planar solutions η = R cos(Ωt − φ).

    The Ritz conditions (docs/stability.md) give
    P = R(1 − ν²) + (¾α − ½C²ν²) R³ = ν² f cos φ and
    Q = 2γνR(1 + ¼C²R²) = ν² f sin φ, so P² + Q² = ν⁴ f², a cubic in R².
    Only p = 2 (cubic spring).  Returns the real roots, ascending.
    """
    check_bauer(model)
    if model.order != 2:
        raise ValueError(f"planar_harmonic_balance needs order 2 (got {model.order})")
    nu = v.positive("nu", nu)
    f = v.positive("forcing", forcing)
    C2, al, g = model.C**2, model.alpha, model.gamma
    x2 = nu * nu
    p1, p3 = 1.0 - x2, 0.75 * al - 0.5 * C2 * x2
    q1, q3 = 2.0 * g * nu, 0.5 * g * nu * C2
    # in X = R²: (p1 + p3 X)² X + (q1 + q3 X)² X − ν⁴ f² = 0
    coeffs = [p3 * p3 + q3 * q3, 2 * p1 * p3 + 2 * q1 * q3, p1 * p1 + q1 * q1, -x2 * x2 * f * f]
    roots = np.roots(coeffs)
    X = np.sort(roots[(np.abs(roots.imag) < 1e-9 * np.maximum(1, np.abs(roots))) & (roots.real > 0)].real)
    return np.sqrt(X)


@dataclass(frozen=True)
class MathieuPoint:
    """The Mathieu equation ζ'' + c ζ' + (a − 2q cos 2θ) ζ = 0 about one planar HB solution.

    Attributes
    ----------
    nu, amplitude : float
        ν and the HB amplitude R.
    a, q, c : float
        Mathieu parameters (θ = Ωt).
    margin : float
        q² − (a − c²/4 − 1)² − c²: > 0 inside the first (damped) tongue.
    unstable : bool
        margin > 0: the planar motion loses out-of-plane stability.
    """

    nu: float
    amplitude: float
    a: float
    q: float
    c: float
    margin: float
    unstable: bool


def _mathieu_params(model: BauerModel, nu: float, R: float) -> tuple[float, float, float, float]:
    C2, al, g = model.C**2, model.alpha, model.gamma
    a = (1.0 + 0.5 * al * R * R) / (nu * nu)
    q = R * R * math.hypot(C2 * nu * nu - 0.5 * al, g * C2 * nu) / (2.0 * nu * nu)
    c = 2.0 * g / nu
    margin = q * q - (a - 0.25 * c * c - 1.0) ** 2 - c * c
    return a, q, c, margin


def mathieu(model: BauerModel, nu: float, forcing: float) -> list[MathieuPoint]:
    """The Miles–Hutton criterion at one ν: a :class:`MathieuPoint` per planar HB solution."""
    out: list[MathieuPoint] = []
    for R in planar_harmonic_balance(model, nu, forcing):
        a, q, c, m = _mathieu_params(model, nu, float(R))
        out.append(MathieuPoint(float(nu), float(R), a, q, c, m, m > 0))
    return out


def mathieu_edges(
    model: BauerModel, forcing: float, nu_range: tuple[float, float] = (0.8, 1.2), *, samples: int = 4001
) -> FloatArray:
    """ν where the first Mathieu tongue boundary crosses the planar HB branch.

    The HB branch is parameterized by R: for each R, P² + Q² = ν⁴f² is a
    quadratic in ν², so the branch is the union of its two roots ν±(R).  The
    tongue margin is followed along each and its zeros located by Brent's
    method.  Returns the sorted edges in ``nu_range``.
    """
    check_bauer(model)
    f = v.positive("forcing", forcing)
    lo, hi = (v.positive("nu_range[0]", nu_range[0]), v.positive("nu_range[1]", nu_range[1]))
    C2, al, g = model.C**2, model.alpha, model.gamma

    def nus(R: float) -> list[float]:
        # P = R + 0.75αR³ − x(R + 0.5C²R³), Q² = x·4γ²R²(1 + C²R²/4)²
        P0, P1 = R + 0.75 * al * R**3, -(R + 0.5 * C2 * R**3)
        Q1 = 4 * g * g * R * R * (1 + 0.25 * C2 * R * R) ** 2
        # (P0 + P1 x)² + Q1 x − f² x² = 0
        A2, A1, A0 = P1 * P1 - f * f, 2 * P0 * P1 + Q1, P0 * P0
        disc = A1 * A1 - 4 * A2 * A0
        if disc < 0:
            return [np.nan, np.nan]
        r = [(-A1 - math.sqrt(disc)) / (2 * A2), (-A1 + math.sqrt(disc)) / (2 * A2)]
        return [math.sqrt(x) if x > 0 else np.nan for x in sorted(r)]

    def disc(R: float) -> float:
        P0, P1 = R + 0.75 * al * R**3, -(R + 0.5 * C2 * R**3)
        Q1 = 4 * g * g * R * R * (1 + 0.25 * C2 * R * R) ** 2
        A2, A1, A0 = P1 * P1 - f * f, 2 * P0 * P1 + Q1, P0 * P0
        return A1 * A1 - 4 * A2 * A0

    Rs = np.geomspace(1e-4, 0.95, samples)
    # Where the two roots ν±(R) merge (the top of the resonance curve, a zero
    # of the discriminant) the branches turn sharply: resolve it geometrically,
    # or a tongue edge close to the top falls between samples.
    d = np.array([disc(R) for R in Rs])
    extra: list[FloatArray] = []
    for j in np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1])):
        Rp = brentq(disc, Rs[j], Rs[j + 1], xtol=1e-16, rtol=1e-15)
        side = -1.0 if d[j] >= 0 else 1.0
        extra.append(Rp * (1.0 + side * np.geomspace(1e-13, 1e-1, 400)))
    Rs = np.unique(np.concatenate([Rs, *extra])) if extra else Rs
    edges: list[float] = []
    for k in range(2):

        def margin(R: float, k: int = k) -> float:
            n = nus(R)[k]
            return np.nan if not np.isfinite(n) else _mathieu_params(model, n, R)[3]

        m = np.array([margin(R) for R in Rs])
        for i in range(len(Rs) - 1):
            if np.isfinite(m[i]) and np.isfinite(m[i + 1]) and m[i] * m[i + 1] < 0:
                R = brentq(margin, Rs[i], Rs[i + 1], xtol=1e-15, rtol=1e-14)
                n = nus(R)[k]
                if lo <= n <= hi:
                    edges.append(n)
    return np.array(sorted(edges))


# -- the regime map ---------------------------------------------------------------


class Regime(str, enum.Enum):
    """Which steady motions are stable at a point of the map (the values of ``RegimeMap.labels``)."""

    PLANAR = "planar"
    ROTARY = "rotary"
    BOTH = "planar+rotary"
    ERRATIC = "erratic"


def _label(planar: bool, rotary: bool) -> str:
    if planar and rotary:
        return Regime.BOTH.value
    if planar:
        return Regime.PLANAR.value
    if rotary:
        return Regime.ROTARY.value
    return Regime.ERRATIC.value


@dataclass(frozen=True)
class BandEdge:
    """A frequency ratio where the regime changes: ``below`` for ν just under it, ``above`` just over."""

    nu: float
    below: str
    above: str


@dataclass(frozen=True, eq=False)
class RegimeMap:
    """Which steady motions are stable, per excitation amplitude and frequency ratio.

    Attributes
    ----------
    model : BauerModel
    forcing : ndarray (n_f,)
        y0/a.
    nu : ndarray (n_nu,)
        Ω/ω_s.
    labels : ndarray (n_f, n_nu) of str
        "planar", "rotary", "planar+rotary" or "erratic".
    planar_stable, rotary_stable : tuple (n_f) of tuple of (lo, hi)
        ν-intervals with a stable planar / rotary orbit (merged).
    edges : tuple (n_f) of tuple of BandEdge
        Every regime change inside the grid's ν range, located to ~1e-10.
    branches : tuple (n_f) of tuple of Branch
        The continued branches behind each row (planar first).
    elapsed : float
        Wall time, s.
    """

    model: BauerModel
    forcing: FloatArray
    nu: FloatArray
    labels: npt.NDArray[np.str_]
    planar_stable: tuple[_Intervals, ...]
    rotary_stable: tuple[_Intervals, ...]
    edges: tuple[tuple[BandEdge, ...], ...]
    branches: tuple[tuple[Branch, ...], ...]
    elapsed: float

    def label_at(self, i: int, nu: float) -> str:
        """The regime of forcing row ``i`` at any ν in the continued range (not only grid points)."""
        return _label(_inside(nu, self.planar_stable[i]), _inside(nu, self.rotary_stable[i]))

    def bands(self, i: int) -> list[tuple[float, float, str]]:
        """[(lo, hi, label), …] for forcing row ``i`` across the grid's ν range."""
        lo, hi = float(self.nu.min()), float(self.nu.max())
        cuts = [lo] + [e.nu for e in self.edges[i]] + [hi]
        return [(a, b, self.label_at(i, 0.5 * (a + b))) for a, b in zip(cuts[:-1], cuts[1:])]

    @overload
    def plot(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        ax: None = None,
        mark: tuple[float, float] | None = None,
    ) -> Figure: ...
    @overload
    def plot(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        ax: tuple[Axes, Axes],
        mark: tuple[float, float] | None = None,
    ) -> Figure | SubFigure: ...
    def plot(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        ax: tuple[Axes, Axes] | None = None,
        mark: tuple[float, float] | None = None,
    ) -> Figure | SubFigure:
        """Fig. 7-style figure: the regime map in (ν, y0/a) and the response curves; the matplotlib Figure.

        ``path``: also write it there (PNG), atomically.  ``ax``: draw into these two
        axes.  ``mark``: (ν, y0/a) of a point to star on the map, e.g. a run's.
        Drawn by :func:`sloshsim.figures.plot_regime_map`.
        """
        from . import figures

        return figures.plot_regime_map(self, path, ax=ax, mark=mark)


def _inside(x: float, intervals: Iterable[tuple[float, float]]) -> bool:
    return any(lo <= x <= hi for lo, hi in intervals)


def _merge(intervals: Iterable[tuple[float, float]]) -> _Intervals:
    out: list[tuple[float, float]] = []
    for lo, hi in sorted(intervals):
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return tuple(out)


def _row(model: BauerModel, f: float, nu_range: tuple[float, float], options: RegimeOptions) -> list[Branch]:
    return continue_branches(model, f, nu_range, **options)


def regime_map(
    model: BauerModel,
    forcing: ArrayLike,
    nu: ArrayLike,
    *,
    workers: int | None = None,
    executor: Executor | None = None,
    margin: float = 0.01,
    **options: Unpack[RegimeOptions],
) -> RegimeMap:
    """The regime map: stable planar / rotary / both / neither, per (y0/a, ν).

    Parameters
    ----------
    model : BauerModel
    forcing : array_like (n_f,)
        Excitation amplitudes y0/a (each > 0).
    nu : array_like (n_nu,)
        Frequency ratios Ω/ω_s (each > 0), ascending.
    workers : int, optional
        Processes to spread the amplitudes over: 1 computes in this process;
        default: a local process pool of the machine's CPUs (but in this
        process for a single amplitude).
    executor : concurrent.futures.Executor, optional
        Runs the amplitudes' rows instead of a local pool: any executor, such as
        a Dask cluster's ``distributed.Client(...).get_executor()``.  The map is
        the same wherever its rows run.
    margin : float
        The branches are continued over [min ν − margin, max ν + margin].
    **options
        Passed to :func:`sloshsim.continuation.continue_branches` (``seed``, and
        the continuation options of :func:`sloshsim.continuation.planar_branch`).

    Returns
    -------
    RegimeMap

    Raises
    ------
    ValueError
        Bad input (empty or non-positive grids).
    sloshsim.continuation.ContinuationError
        A branch could not be continued; the message states the last point reached.
    """
    check_bauer(model)
    t0 = time.perf_counter()
    forcing = _grid("forcing", forcing)
    nu = _grid("nu", nu)
    if np.any(np.diff(nu) <= 0):
        raise ValueError("nu must be strictly increasing")
    workers = (os.cpu_count() or 1) if workers is None else v.integer_at_least("workers", workers, 1)
    margin = v.positive("margin", margin)
    nu_range = (max(float(nu[0]) - margin, 1e-3), float(nu[-1]) + margin)
    if executor is not None:
        executor = check_executor(executor)
    # Larger amplitudes have longer branches: hand them out first, so that the
    # last row to finish is a short one (longest-processing-time order).
    rows = run_tasks(
        [partial(_row, model, float(f), nu_range, options) for f in forcing],
        workers=workers,
        executor=executor,
        order=np.argsort(-forcing, kind="stable").tolist(),
    )
    labels = np.empty((len(forcing), len(nu)), dtype=object)
    pst, rst, edges = [], [], []
    for i, branches in enumerate(rows):
        P = _merge(iv for b in branches if b.kind == BranchKind.PLANAR for iv in b.stable_intervals())
        R = _merge(iv for b in branches if b.kind != BranchKind.PLANAR for iv in b.stable_intervals())
        pst.append(P)
        rst.append(R)
        labels[i] = [_label(_inside(x, P), _inside(x, R)) for x in nu]
        cuts = sorted({c for iv in P + R for c in iv if nu[0] < c < nu[-1]})
        row_edges = []
        for c in cuts:
            below = _label(_inside_open(c, P, -1), _inside_open(c, R, -1))
            above = _label(_inside_open(c, P, +1), _inside_open(c, R, +1))
            if below != above:
                row_edges.append(BandEdge(float(c), below, above))
        edges.append(tuple(row_edges))
    return RegimeMap(
        model,
        forcing,
        nu,
        labels.astype(str),
        tuple(pst),
        tuple(rst),
        tuple(edges),
        tuple(tuple(b) for b in rows),
        time.perf_counter() - t0,
    )


def _inside_open(c: float, intervals: Iterable[tuple[float, float]], side: int) -> bool:
    """Is ν just beside c (side −1: below, +1: above) inside one of the intervals?"""
    for lo, hi in intervals:
        if side < 0 and lo < c <= hi:
            return True
        if side > 0 and lo <= c < hi:
            return True
    return False


def _grid(name: str, values: ArrayLike) -> FloatArray:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence of numbers > 0 (got {values!r})")
    bad = ~(np.isfinite(arr) & (arr > 0))
    if np.any(bad):
        raise ValueError(f"{name} must hold finite numbers > 0 (got {arr[bad][0]!r} at index {int(np.argmax(bad))})")
    return arr
