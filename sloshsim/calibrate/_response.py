"""Fit α_s, C_s, γ_s (and ω_s) to measured steady responses: harmonic balance, regimes, exact check."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, get_args, overload

import numpy as np
import numpy.typing as npt

from .. import _validate as v
from .. import response
from .._typing import ArrayLike, FloatArray
from ..model import BauerModel
from ..tank import Tank
from . import _hb
from ._common import DRAG_START, FitResult, IntArray, ObjectArray, Start, StartFrom, start_from
from ._data import PointsSource, read_points
from ._exact import ExactCheck, exact_check
from ._lsq import PARAMETERS, check_fit, model_with, solve
from ._search import Alternative, alternatives, global_start

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["fit_response", "ResponseFit", "ExactCheck", "FIT_RESPONSE"]

#: One of :data:`FIT_RESPONSE`.
ResponseParameter: TypeAlias = Literal["alpha", "C", "gamma", "omega", "drag"]
#: Parameters :func:`fit_response` may free.
FIT_RESPONSE: tuple[ResponseParameter, ...] = get_args(ResponseParameter)

#: Half-width (in ν) of the band searched around regime observations for the model's band edges,
#: and its step: margins are interpolated linearly between steps (docs/calibration.md §3).
_REGIME_REACH = 0.06
_REGIME_STEP = 0.001


@dataclass(frozen=True, eq=False)
class _Data:
    f: FloatArray  # (n,) y0/a
    Omega: FloatArray  # (n,) rad/s
    amp: FloatArray  # (n,) in-plane amplitude, units of a (NaN: none)
    cross: FloatArray  # (n,) out-of-plane amplitude, units of a (NaN: none)
    regime: ObjectArray  # (n,) observed label or ""
    kind: ObjectArray  # (n,) "planar", "rotary" or "" (amplitude not fitted)
    to_m: float  # data unit (m) per unit of a
    unit: str  # "wave_m", "mass_m" or "cg_m"
    source: str


def _resolve(points: PointsSource, start: Start) -> _Data:
    pts = read_points(points)
    model = start.model
    a = model.radius
    f = pts.excitation / a if pts.excitation_kind == "y0_m" else pts.excitation.copy()
    Om = 2 * math.pi * pts.frequency if pts.frequency_kind == "frequency_hz" else pts.frequency * model.omega
    if pts.amplitude_kind == "wave_m":
        K = start.wave_factor
        if not math.isfinite(K):
            raise ValueError(
                f"{pts.source}: wall wave heights (wave_m) need the tank's depth to be converted "
                f"to slosh-mass displacements (eq. 2.7); pass the tank as tank_or_model"
            )
        per = K / a
    elif pts.amplitude_kind == "cg_m":
        cg = start.cg_factor  # the liquid's centre-of-mass displacement per slosh-mass displacement
        if not math.isfinite(cg):
            raise ValueError(
                f"{pts.source}: centre-of-mass amplitudes (cg_m) need the tank's nonsloshing mass m0 to be "
                f"converted to slosh-mass displacements; pass the tank as tank_or_model"
            )
        per = 1.0 / (cg * a)
    else:
        per = 1.0 / a
    amp = pts.amplitude * per
    cross = pts.cross * per if pts.cross is not None else np.full(len(pts), np.nan)
    kind = np.full(len(pts), "", dtype=object)
    for i in range(len(pts)):
        if math.isnan(amp[i]) or pts.regime[i] == "erratic":
            continue
        rotary = pts.regime[i] == "rotary" or (pts.regime[i] == "" and cross[i] > 0)
        kind[i] = "rotary" if rotary else "planar"
    if np.any(f <= 0):
        raise ValueError(f"{pts.source}: excitation amplitude must be > 0 in every row")
    return _Data(
        f=f,
        Omega=Om,
        amp=amp,
        cross=cross,
        regime=pts.regime,
        kind=kind,
        to_m=1.0 / per,
        unit=pts.amplitude_kind,
        source=pts.source,
    )


#: Per y0/a with regime observations: (grid ν, nonplanar solutions at each observation, at each grid ν).
_RegimeSolutions: TypeAlias = tuple[FloatArray, list[FloatArray], list[FloatArray]]


@dataclass
class _Evaluation:
    amp: FloatArray  # (n,) model in-plane amplitude at each point (NaN where not fitted)
    cross: FloatArray  # (n,) model out-of-plane amplitude
    X: list[FloatArray | None]  # per point the chosen (A, B, D, E) or None
    # (n,) ν of the point minus ν of the chosen solution: 0 on a branch at the point's ν, ν − ν_fold
    # where the point is matched with the end (fold) of a planar branch
    defect: FloatArray
    distance: FloatArray  # (n,) ν-distance to the nearest band of the observed regime (NaN: no obs)
    margin: FloatArray  # (n,) stability margin of the observed regime at the point
    hb_label: ObjectArray  # (n,) the harmonic-balance regime at the point ("" where not evaluated)
    # per y0/a with regime observations: (grid ν, nonplanar solutions at each observation, at each grid ν),
    # for following the band edges by Newton under small parameter changes
    regime_np: dict[float, _RegimeSolutions] = field(default_factory=dict)


_label = _hb.label


class _Problem:
    """The residual vector of a response fit and its cheap finite-difference Jacobian."""

    def __init__(
        self,
        data: _Data,
        start: Start,
        names: tuple[str, ...],
        regime_scale: float,
        floor: float,
        typical: ArrayLike,
        frequency_scale: float = 0.003,
    ) -> None:
        self.data = data
        self.typical = np.asarray(typical, dtype=float)
        self.start = start
        self.names = names
        self.regime_scale = regime_scale
        self.frequency_scale = frequency_scale
        self.floor = floor
        d = data
        # Per y0/a: the points whose amplitudes are fitted and those with an observed regime.
        self.groups: list[tuple[float, IntArray, IntArray]] = []
        for fv in np.unique(d.f):
            idx = np.flatnonzero(d.f == fv)
            amp_idx = idx[d.kind[idx] != ""]
            obs_idx = idx[d.regime[idx] != ""]
            self.groups.append((float(fv), amp_idx, obs_idx))
        self.amp_rows = np.flatnonzero(d.kind != "")
        self.planar_rows = np.flatnonzero(d.kind == "planar")
        self.cross_rows = np.flatnonzero((d.kind == "rotary") & np.isfinite(d.cross))
        self.obs_rows = np.flatnonzero(d.regime != "")
        self._cache: tuple[FloatArray, _Evaluation] | None = None
        self.evaluations = 0

    def model(self, x: FloatArray) -> BauerModel:
        return model_with(self.start.model, dict(zip(self.names, x)))

    # -- model predictions -------------------------------------------------------------
    def evaluate(self, model: BauerModel, base: _Evaluation | None = None) -> _Evaluation:
        self.evaluations += 1
        d = self.data
        n = len(d.f)
        ev = _Evaluation(
            amp=np.full(n, np.nan),
            cross=np.full(n, np.nan),
            X=[None] * n,
            defect=np.zeros(n),
            distance=np.full(n, np.nan),
            margin=np.full(n, np.nan),
            hb_label=np.full(n, "", dtype=object),
            regime_np={},
        )
        for f, amp_idx, obs_idx in self.groups:
            if base is None or not self._warm(model, f, amp_idx, obs_idx, base, ev):
                self._fresh(model, f, amp_idx, obs_idx, ev)
        return ev

    def _fresh(self, model: BauerModel, f: float, amp_idx: IntArray, obs_idx: IntArray, ev: _Evaluation) -> None:
        d = self.data
        w = model.omega
        nu_pts = d.Omega[amp_idx] / w
        nu_obs = d.Omega[obs_idx] / w
        if len(obs_idx):
            lo, hi = nu_obs.min() - _REGIME_REACH, nu_obs.max() + _REGIME_REACH
            grid = np.arange(max(lo, 0.05), hi + 0.5 * _REGIME_STEP, _REGIME_STEP)
        else:
            grid = np.zeros(0)
        need_np = bool(len(obs_idx)) or bool(np.any(d.kind[amp_idx] == "rotary"))
        nu_all = np.concatenate([nu_pts, nu_obs, grid])
        sol = _hb.solutions(model, f, nu_all, nonplanar=need_np)
        tips = self._tips(model, f, amp_idx)
        for k, i in enumerate(amp_idx):
            X, defect = self._choose(sol, k, d.kind[i], d.amp[i], d.cross[i], tips)
            self._store(ev, i, X, defect)
        if len(obs_idx):
            m0, k = len(amp_idx), len(obs_idx)
            ev.regime_np[f] = (grid, sol.nonplanar[m0 : m0 + k], sol.nonplanar[m0 + k :])
            pm, rm = _hb.margins(sol)
            self._regimes(obs_idx, nu_obs, grid, pm[m0:], rm[m0:], ev)

    def _regimes(
        self, obs_idx: IntArray, nu_obs: FloatArray, grid: FloatArray, pm: FloatArray, rm: FloatArray, ev: _Evaluation
    ) -> None:
        """Labels, margins and band distances of the observations from the margins at (ν_obs…, grid…)."""
        d = self.data
        k = len(obs_idx)
        po, ro, pg, rg = pm[:k], rm[:k], pm[k:], rm[k:]
        for j, i in enumerate(obs_idx):
            ev.hb_label[i] = _label(po[j], ro[j])
            here = self._regime_margin(d.regime[i], po[j], ro[j])
            ev.margin[i] = here
            if here > 0:
                ev.distance[i] = 0.0
                continue
            mg = self._regime_margin(d.regime[i], pg, rg)
            ev.distance[i] = _distance_to_band(nu_obs[j], here, grid, mg)

    def _warm_regimes(self, model: BauerModel, f: float, obs_idx: IntArray, base: _Evaluation, ev: _Evaluation) -> bool:
        """The band edges under a small parameter change: the base nonplanar solutions followed by Newton."""
        grid, at_obs, at_grid = base.regime_np[f]
        nu_obs = self.data.Omega[obs_idx] / model.omega
        nus = np.concatenate([nu_obs, grid])
        rows = list(at_obs) + list(at_grid)
        counts = [len(r) for r in rows]
        if sum(counts):
            X, ok = _hb.polish_nonplanar(model, np.repeat(nus, counts), f, np.concatenate([r for r in rows if len(r)]))
            if not np.all(ok):
                return False
            rows = np.split(X, np.cumsum(counts)[:-1])
        planar = _hb.solutions(model, f, nus, nonplanar=False)
        sol = _hb.Solutions(
            nus, planar.planar, planar.planar_growth, planar.planar_in_plane, rows, _hb.growths(model, f, nus, rows)
        )
        pm, rm = _hb.margins(sol)
        k = len(obs_idx)
        ev.regime_np[f] = (grid, rows[:k], rows[k:])
        self._regimes(obs_idx, nu_obs, grid, pm, rm, ev)
        return True

    @overload
    @staticmethod
    def _regime_margin(label: str, pm: float, rm: float) -> float: ...
    @overload
    @staticmethod
    def _regime_margin(label: str, pm: FloatArray, rm: FloatArray) -> FloatArray: ...
    @staticmethod
    def _regime_margin(label: str, pm: float | FloatArray, rm: float | FloatArray) -> float | FloatArray:
        if label == "planar":
            return pm
        if label == "rotary":
            return rm
        return np.minimum(-pm, -rm)  # erratic: neither stable

    def _tips(self, model: BauerModel, f: float, amp_idx: IntArray) -> list[tuple[float, FloatArray]]:
        """The folds of the planar response at y0/a = f, as (ν, (A, B, 0, 0)): the ends of its stable branches."""
        if not np.any(self.data.kind[amp_idx] == "planar"):
            return []
        try:
            folds = response.planar_folds(model, f, n_grid=1000)  # Brent refines: the grid only brackets
        except ValueError:  # a curve the fold search cannot follow: no ends offered
            return []
        return [
            (fo.nu, np.array([fo.amplitude * math.cos(fo.phase), fo.amplitude * math.sin(fo.phase), 0.0, 0.0]))
            for fo in folds
        ]

    def _tip_cost(self, nu: float, amp: float, scale: float, tips: list[tuple[float, FloatArray]]) -> FloatArray:
        """Each fold's squared distance from the point (ν, amp): relative amplitude and ν / frequency_scale."""
        return np.array(
            [((math.hypot(X[0], X[1]) - amp) / scale) ** 2 + ((nu - nt) / self.frequency_scale) ** 2 for nt, X in tips]
        )

    def _choose(
        self,
        sol: _hb.Solutions,
        k: int,
        kind: str,
        amp: float,
        cross: float,
        tips: list[tuple[float, FloatArray]],
    ) -> tuple[FloatArray, float]:
        """The solution at row k that the measured point belongs to (the nearest stable one), and its ν defect.

        A planar point may also belong to the end of a branch, a fold a little off its ν:
        where a parameter change moves the fold past the point, the branch it was on
        ends there, and the fold, at a cost growing with the ν-distance, takes over
        from it continuously (instead of a jump to another branch).
        """
        scale = max(amp, self.floor)
        if kind == "rotary" and len(sol.nonplanar[k]):
            cands = sol.nonplanar[k]
            stable = sol.nonplanar_growth[k] <= _hb.STABLE_TOL
            if np.any(stable):
                cands = cands[stable]
            dist = ((np.hypot(cands[:, 0], cands[:, 1]) - amp) / scale) ** 2
            if math.isfinite(cross):
                dist += ((np.hypot(cands[:, 2], cands[:, 3]) - cross) / max(cross, self.floor)) ** 2
            return cands[int(np.argmin(dist))], 0.0
        cands = sol.planar[k]
        nu = float(sol.nu[k])
        tip_cost = self._tip_cost(nu, amp, scale, tips) if kind == "planar" else np.zeros(0)
        if not len(cands) and not len(tip_cost):
            return np.zeros(4), 0.0
        if len(cands):
            stable = sol.planar_in_plane[k] <= _hb.STABLE_TOL
            if np.any(stable):
                cands = cands[stable]
            dist = ((np.hypot(cands[:, 0], cands[:, 1]) - amp) / scale) ** 2
        else:
            dist = np.zeros(0)
        j = int(np.argmin(np.concatenate([dist, tip_cost])))
        if j < len(dist):
            return cands[j], 0.0
        nt, X = tips[j - len(dist)]
        return X, nu - nt

    @staticmethod
    def _store(ev: _Evaluation, i: int, X: FloatArray, defect: float = 0.0) -> None:
        ev.X[i] = np.asarray(X, dtype=float)
        ev.defect[i] = defect
        ev.amp[i] = math.hypot(X[0], X[1])
        ev.cross[i] = math.hypot(X[2], X[3])

    def _warm(
        self, model: BauerModel, f: float, amp_idx: IntArray, obs_idx: IntArray, base: _Evaluation, ev: _Evaluation
    ) -> bool:
        """Small parameter change: follow the base solutions instead of searching (False: cannot)."""
        d = self.data
        w = model.omega
        # A regime observation outside its band, or on its edge, needs the band edges followed.
        edges = any(not (base.distance[i] == 0.0 and base.margin[i] > 1e-6) for i in obs_idx)
        if edges and not self._warm_regimes(model, f, obs_idx, base, ev):
            return False
        rot = [i for i in amp_idx if base.X[i] is not None and np.hypot(base.X[i][2], base.X[i][3]) > 0]
        if rot:
            X, ok = _hb.polish_nonplanar(model, d.Omega[rot] / w, f, np.array([base.X[i] for i in rot]))
            if not np.all(ok):
                return False
            for k, i in enumerate(rot):
                self._store(ev, i, X[k])
        planar = [i for i in amp_idx if i not in rot]
        if planar:
            nus = d.Omega[planar] / w
            pr = response.planar(model, nus, f)
            tips = self._tips(model, f, np.asarray(planar))
            for k, i in enumerate(planar):
                # the solution nearest the base one: a root at the point's ν, or a fold (the end of the
                # base's branch, when the change moved it past the point)
                ok = np.isfinite(pr.A[k])
                scale = max(d.amp[i], self.floor)
                amps = np.hypot(pr.A[k][ok], pr.B[k][ok])
                cost = np.concatenate(
                    [
                        ((amps - base.amp[i]) / scale) ** 2 + (base.defect[i] / self.frequency_scale) ** 2,
                        [  # folds only for planar points, as in _choose (a rotary one's planar base has none)
                            ((math.hypot(X[0], X[1]) - base.amp[i]) / scale) ** 2
                            + ((nus[k] - nt - base.defect[i]) / self.frequency_scale) ** 2
                            for nt, X in (tips if d.kind[i] == "planar" else [])
                        ],
                    ]
                )
                if not len(cost):
                    return False
                j = int(np.argmin(cost))
                if j < len(amps):
                    self._store(ev, i, np.array([pr.A[k][ok][j], pr.B[k][ok][j], 0.0, 0.0]))
                else:
                    nt, X = tips[j - len(amps)]
                    self._store(ev, i, X, float(nus[k] - nt))
        if not edges:
            for i in obs_idx:
                ev.distance[i] = 0.0
                ev.margin[i] = base.margin[i]
                ev.hb_label[i] = base.hb_label[i]
            if f in base.regime_np:
                ev.regime_np[f] = base.regime_np[f]
        return True

    # -- residuals -----------------------------------------------------------------------
    def residuals(self, ev: _Evaluation) -> FloatArray:
        d = self.data
        r_amp = (ev.amp[self.amp_rows] - d.amp[self.amp_rows]) / np.maximum(d.amp[self.amp_rows], self.floor)
        r_cross = (ev.cross[self.cross_rows] - d.cross[self.cross_rows]) / np.maximum(
            d.cross[self.cross_rows], self.floor
        )
        r_reg = ev.distance[self.obs_rows] / self.regime_scale
        r_end = ev.defect[self.planar_rows] / self.frequency_scale
        return np.concatenate([r_amp, r_cross, r_reg, r_end])

    def fun(self, x: ArrayLike) -> FloatArray:
        x = np.asarray(x, dtype=float)
        return self.residuals(self._evaluate_at(x))

    def _evaluate_at(self, x: FloatArray) -> _Evaluation:
        """The evaluation at ``x``, kept for the Jacobian at the same point."""
        ev = self.evaluate(self.model(x))
        self._cache = (x.copy(), ev)
        return ev

    def jac(self, x: ArrayLike) -> FloatArray:
        x = np.asarray(x, dtype=float)
        if self._cache is not None and np.array_equal(self._cache[0], x):
            base = self._cache[1]
        else:
            base = self._evaluate_at(x)
        r0 = self.residuals(base)
        typical = self.typical
        h = 1e-6 * np.maximum(np.abs(x), typical)
        cols = []
        for k in range(len(x)):
            xp = x.copy()
            xp[k] += h[k]
            cols.append((self.residuals(self.evaluate(self.model(xp), base)) - r0) / h[k])
        return np.column_stack(cols)


def _distance_to_band(nu0: float, m0: float, grid: FloatArray, mg: FloatArray) -> float:
    """ν-distance from nu0 (margin m0 <= 0) to the nearest zero crossing of the margin into > 0."""
    best = math.inf
    for side in (-1, 1):
        sel = np.flatnonzero(grid > nu0) if side > 0 else np.flatnonzero(grid < nu0)[::-1]
        prev_nu, prev_m = nu0, m0
        for j in sel:
            if mg[j] > 0:
                # Linear interpolation of the margin between the last point outside and this one.
                t = (0.0 - prev_m) / (mg[j] - prev_m) if mg[j] != prev_m else 0.5
                best = min(best, abs(prev_nu + t * (grid[j] - prev_nu) - nu0))
                break
            prev_nu, prev_m = grid[j], mg[j]
    return best if math.isfinite(best) else _REGIME_REACH


# -- the result -----------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ResponseFit(FitResult):
    """A fit of :func:`fit_response` (fields of :class:`FitResult` and these).

    ``residuals`` are, in order: the in-plane amplitude residuals
    (model − data)/max(data, floor) of the fitted points, the out-of-plane ones,
    the regime penalties d/regime_scale (d: ν-distance of the observation to
    the nearest band of the model where its regime is stable), and per planar
    point its ν-distance past the fold it is matched with / frequency_scale (0 on a branch).

    Attributes
    ----------
    forcing : (n,) y0/a of every point.
    nu : (n,) Ω/ω_s of every point for the fitted ω_s.
    amplitude, amplitude_model : (n,) in-plane amplitude, data and harmonic balance, m
        (the data's kind: wall wave, slosh mass or liquid centre of mass; NaN where not fitted).
    cross, cross_model : (n,) out-of-plane amplitude, data and harmonic balance, m.
    kind : (n,) "planar", "rotary" or "" (amplitude not fitted: regime only, or erratic).
    regime, regime_model : (n,) observed regime and the harmonic-balance regime of the fitted model.
    regime_distance : (n,) ν-distance to the nearest band of the observed regime (0: consistent).
    amplitude_kind : "wave_m", "mass_m" or "cg_m".
    unit_scale : float
        m of the data's amplitude per unit of a (a/K for wall waves, a for the slosh mass).
    exact : ExactCheck or None
        The check by exact periodic orbits (None with ``check=False``).
    alternatives : tuple of Alternative
        Other local optima of the global stage, lowest cost first (``close``: the data
        cannot tell it from the optimum at 95 %).
    """

    forcing: FloatArray
    nu: FloatArray
    amplitude: FloatArray
    amplitude_model: FloatArray
    cross: FloatArray
    cross_model: FloatArray
    kind: npt.NDArray[np.str_]
    regime: npt.NDArray[np.str_]
    regime_model: npt.NDArray[np.str_]
    regime_distance: FloatArray
    amplitude_kind: str
    unit_scale: float
    exact: ExactCheck | None
    alternatives: tuple[Alternative, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """Everything as JSON-ready Python values (arrays as lists, NaN as None by the writer)."""
        out = {"kind": "response", **self._base_dict()}
        out["points"] = {
            "forcing": self.forcing,
            "nu": self.nu,
            f"{self.amplitude_kind}": self.amplitude,
            f"{self.amplitude_kind}_model": self.amplitude_model,
            "cross_m": self.cross,
            "cross_model_m": self.cross_model,
            "fitted_as": list(self.kind),
            "regime": list(self.regime),
            "regime_model": list(self.regime_model),
            "regime_distance": self.regime_distance,
        }
        out["exact_check"] = self.exact.to_dict() if self.exact is not None else None
        return out

    def summary(self) -> str:
        lines = ["response fit (harmonic balance):", super().summary()]
        if self.exact is not None:
            e = self.exact
            err = np.nanmax(e.hb_error) if np.any(np.isfinite(e.hb_error)) else math.nan
            lines.append(
                f"  exact periodic orbits: relative RMS {e.relative_rms:.4g}, harmonic balance within "
                f"{100 * err:.3g} % of the exact amplitudes"
            )
            if len(e.regime_rows):
                lines.append(
                    f"  regimes: {int(np.sum(e.regime_agrees))} of {len(e.regime_rows)} observations "
                    f"consistent with the exact regime map"
                )
        return "\n".join(lines)

    def plot(self, path: str | os.PathLike[str] | None = None, *, fig: Figure | None = None) -> Figure:
        """Amplitude against ν per excitation level: data, fitted harmonic balance, exact orbits, regimes.

        Returns the matplotlib Figure.  ``path``: also write it there (PNG).  ``fig``:
        draw into it.  Drawn by :func:`sloshsim.figures.plot_response_fit`.
        """
        from .. import figures

        return figures.plot_response_fit(self, path, fig=fig)


# -- the public function ----------------------------------------------------------------------


def fit_response(
    points: PointsSource,
    tank_or_model: StartFrom,
    *,
    fit: ResponseParameter | Sequence[ResponseParameter] = ("alpha", "C", "gamma"),
    start: dict[str, float] | None = None,
    tank: Tank | None = None,
    regime_scale: float = 0.1,
    frequency_scale: float = 0.003,
    amplitude_floor: float = 0.02,
    check: bool = True,
    max_nfev: int = 100,
    search: bool = True,
    screen_points: int = 32,
    local_starts: int = 2,
) -> ResponseFit:
    """Fit the model's harmonic-balance response to measured steady amplitudes and regimes.

    Parameters
    ----------
    points : str, Path or Mapping
        A points CSV or a mapping with its columns (README, "Calibration"):
        ``y0_m`` or ``forcing``; ``frequency_hz`` or ``nu``; ``wave_m``,
        ``mass_m`` or ``cg_m`` (m); optional ``wave_cross_m``/``mass_cross_m``/``cg_cross_m``
        and ``regime``.
        Amplitudes are first-harmonic amplitudes of the steady motion.
    tank_or_model : tank (CylindricalTank, RectangularTank, AxisymmetricTank), BauerModel or a previous fit result
        The start: a tank gives ``BauerModel.from_tank`` (α_s = 2/3, default C_s,
        γ_s = 0.01) and the wave-height conversion (2.7); a model is used as is.
    fit : sequence of str
        The parameters freed, of "alpha", "C", "gamma", "omega", "drag"; the
        others keep the start's values.  "drag" (the quadratic damping δ_s,
        whose equivalent damping γ_s + (4/3π) δ_s ν A grows with the planar
        amplitude A, and is ½ δ_s ν R for a circular swirl of radius R: harmonic
        balance carries it for planar and rotary motion, docs/harmonic_balance.md
        §4a).  A start without drag starts it at 0.1.
    start : dict, optional
        Starting values of model fields, overriding the start model's.
    tank : tank, optional
        With a model as ``tank_or_model``: the tank it describes (wave factor K, m0).
    regime_scale : float
        ν-distance (> 0) that costs as much as a 100 % amplitude error when an
        observed regime lies outside the model's band for it (default 0.1:
        a band edge 0.001 in ν on the wrong side weighs like a 1 % amplitude error).
    frequency_scale : float
        ν-distance (> 0) that costs as much as a 100 % amplitude error when a
        planar point lies beyond the end (fold) of the branch it belongs to
        (default 0.003: 1e-4 in ν past the fold weighs like a 3 % amplitude
        error, a rig's frequency resolution beside its amplitude scatter).  It
        keeps the fit's cost continuous when a parameter change moves a fold
        past a point near the top of the resonance (docs/calibration.md).
    amplitude_floor : float
        Relative residuals divide by max(data, floor × largest in-plane amplitude);
        in (0, 1], default 0.02.
    check : bool
        Check the fit by exact periodic orbits and the exact regime map (a few
        seconds); the result's ``exact``.
    max_nfev : int
        Optimizer iterations allowed.
    search : bool
        Run the global stage first (default): the start and a scrambled Sobol screen
        of ``screen_points`` parameter sets, then local fits from the
        ``local_starts`` best distinct ones (:mod:`sloshsim.calibrate._search`); the
        result's ``alternatives`` lists the other local optima.  False: one local fit.
    screen_points, local_starts : int
        Size of the screen (>= 2; an evaluation costs about 0.3 s) and the local
        fits from it (>= 1).  Fewer are faster: with 16 and 1, the sample's points
        fitted from α_s 1.8, C_s 2.8, γ_s 0.001 ended at a local optimum (α_s 0.51,
        C_s 2.62, 70 times the cost), with 32 and 2 at the optimum.

    Returns
    -------
    ResponseFit

    Notes
    -----
    A planar point is compared with the nearest in-plane-stable planar
    solution, a rotary point (regime "rotary", or an out-of-plane amplitude > 0
    without a regime) with the nearest stable nonplanar one; the amplitude of an
    "erratic" row is not fitted (there is no steady motion to compare).  Stability
    comes from the slow flow of the harmonic-balance ansatz (docs/calibration.md).
    """
    t0 = time.perf_counter()
    names = check_fit(fit, FIT_RESPONSE, "fit_response")
    regime_scale = v.positive("regime_scale", regime_scale)
    frequency_scale = v.positive("frequency_scale", frequency_scale)
    amplitude_floor = v.positive("amplitude_floor", amplitude_floor)
    if amplitude_floor > 1.0:
        raise ValueError(f"amplitude_floor must be a fraction in (0, 1] (got {amplitude_floor!r})")
    max_nfev = v.integer_at_least("max_nfev", max_nfev, 1)
    screen_points = v.integer_at_least("screen_points", screen_points, 2)
    local_starts = v.integer_at_least("local_starts", local_starts, 1)
    st = start_from(tank_or_model, start=start, tank=tank)
    if "gamma" in names and st.model.gamma == 0.0:
        # The damping's bound: a start on it leaves the optimizer no gradient to leave it.
        st = replace(st, model=st.model.replace(gamma=0.01))
    if "drag" in names and st.model.drag == 0.0:
        st = replace(st, model=st.model.replace(drag=DRAG_START))
    data = _resolve(points, st)
    if "omega" in names and not np.any(data.kind != ""):
        raise ValueError("fit 'omega' needs measured amplitudes, not only regimes")
    biggest = np.nanmax(data.amp) if np.any(np.isfinite(data.amp)) else 1.0
    if biggest <= 0.0:
        raise ValueError(
            f"{data.source}: every in-plane amplitude ({data.unit}) is 0: the points show no response "
            f"to fit (at least one must be > 0)"
        )
    typical = np.array([st.model.omega if k == "omega" else PARAMETERS[k].typical for k in names])
    problem = _Problem(data, st, names, regime_scale, amplitude_floor * biggest, typical, frequency_scale)
    lower = np.array([PARAMETERS[k].lower for k in names])
    x0 = np.array([getattr(st.model, k) for k in names], dtype=float)
    local: list[tuple[float, FloatArray]] = []
    if search:
        # the local fits stop early (the final fit below goes on from the best)
        nominal = start_from(tank_or_model, tank=tank).model
        x0, local = global_start(
            problem.fun,
            names,
            x0,
            st.model,
            typical,
            lower,
            points=screen_points,
            starts=local_starts,
            max_nfev=10,
            nominal=nominal,
        )
    # The statistics too take the Jacobian that follows the solutions (forward steps of 1e-6):
    # a fresh search per central difference would double the cost of a fit.
    sol = solve(
        problem.fun,
        names,
        x0,
        typical=typical,
        lower=lower,
        jac=lambda x: problem.jac(x),
        max_nfev=max_nfev,
        n_data=len(problem.amp_rows) + len(problem.cross_rows),
        stat_jac=lambda x: problem.jac(x),
    )
    model = problem.model(sol.x)
    ev = problem.evaluate(model)
    d = data
    fitted = d.kind != ""
    diffs = np.concatenate([(ev.amp - d.amp)[fitted], (ev.cross - d.cross)[problem.cross_rows]])
    datas = np.concatenate([d.amp[fitted], d.cross[problem.cross_rows]])
    rel = float(np.sqrt(np.mean(diffs**2)) / np.sqrt(np.mean(datas**2))) if datas.size else math.nan
    exact = exact_check(model, problem, ev) if check else None
    params = dict(zip(names, map(float, sol.x)))
    to_m = d.to_m
    amp_model = np.where(fitted, ev.amp, np.nan) * to_m
    cross_model = np.where(d.kind == "rotary", ev.cross, np.nan) * to_m
    return ResponseFit(
        model=model,
        params=params,
        intervals=sol.intervals,
        names=names,
        correlation=sol.correlation,
        covariance=sol.covariance,
        residuals=sol.residuals,
        relative_rms=rel,
        dof=sol.dof,
        nfev=problem.evaluations,
        elapsed=time.perf_counter() - t0,
        message=sol.message,
        tank=st.tank,
        forcing=d.f,
        nu=d.Omega / model.omega,
        amplitude=d.amp * to_m,
        amplitude_model=amp_model,
        cross=d.cross * to_m,
        cross_model=cross_model,
        kind=d.kind.astype(str),
        regime=d.regime.astype(str),
        regime_model=ev.hb_label.astype(str),
        regime_distance=ev.distance,
        amplitude_kind=d.unit,
        unit_scale=to_m,
        exact=exact,
        alternatives=alternatives(names, sol.x, sol.residuals, sol.dof, local, np.sqrt(np.diag(sol.covariance))),
    )
