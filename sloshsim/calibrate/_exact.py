"""The exact check of a response fit: exact periodic orbits and the exact regime map beside harmonic balance."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from .. import periodic, stability
from .._typing import FloatArray
from ..continuation import ContinuationError
from ..periodic import ShootingError
from ._common import BoolArray, IntArray, ObjectArray

if TYPE_CHECKING:
    from ..model import BauerModel
    from ._response import _Evaluation, _Problem

__all__ = ["ExactCheck", "exact_check"]


@dataclass(frozen=True, eq=False)
class ExactCheck:
    """The fitted model's exact periodic orbits and exact regimes beside harmonic balance.

    Arrays over the points whose amplitudes were fitted, in the data's order.

    Attributes
    ----------
    rows : (k,) indices of those points among all points.
    amplitude_hb, amplitude_exact : (k,) in-plane first-harmonic amplitude, m (the data's kind).
    cross_hb, cross_exact : (k,) out-of-plane first-harmonic amplitude, m.
    stable : (k,) object array: True/False by the exact Floquet multipliers, None where shooting failed.
    hb_error : (k,) |amplitude_hb − amplitude_exact| / amplitude_exact.
    relative_rms : float
        The fit's relative RMS with exact amplitudes in place of harmonic balance.
    regime_rows : (j,) indices of the points with an observed regime.
    regime_observed, regime_exact, regime_hb : (j,) labels; exact from the regime map
        (:func:`sloshsim.stability.regime_map`), None where it failed.
    regime_agrees : (j,) bool, the observation is consistent with the exact map.
    elapsed : float, s.
    """

    rows: IntArray
    amplitude_hb: FloatArray
    amplitude_exact: FloatArray
    cross_hb: FloatArray
    cross_exact: FloatArray
    stable: ObjectArray
    hb_error: FloatArray
    relative_rms: float
    regime_rows: IntArray
    regime_observed: npt.NDArray[np.str_]
    regime_exact: ObjectArray
    regime_hb: ObjectArray
    regime_agrees: BoolArray
    elapsed: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "amplitude_hb_m": self.amplitude_hb,
            "amplitude_exact_m": self.amplitude_exact,
            "cross_hb_m": self.cross_hb,
            "cross_exact_m": self.cross_exact,
            "stable_exact": [None if s is None else bool(s) for s in self.stable],
            "hb_error": self.hb_error,
            "relative_rms_exact": self.relative_rms,
            "hb_error_max": float(np.nanmax(self.hb_error)) if np.any(np.isfinite(self.hb_error)) else None,
            "regime_observed": list(self.regime_observed),
            "regime_exact": list(self.regime_exact),
            "regime_hb": list(self.regime_hb),
            "regime_agrees": [bool(a) for a in self.regime_agrees],
            "elapsed_s": self.elapsed,
        }


_CONSISTENT = {"planar": ("planar", "planar+rotary"), "rotary": ("rotary", "planar+rotary"), "erratic": ("erratic",)}


def exact_check(model: BauerModel, problem: _Problem, ev: _Evaluation) -> ExactCheck:
    t0 = time.perf_counter()
    d = problem.data
    rows = problem.amp_rows
    k = len(rows)
    a_ex, c_ex = np.full(k, np.nan), np.full(k, np.nan)
    stable = np.full(k, None, dtype=object)
    for j, i in enumerate(rows):
        X = ev.X[i]
        if X is None:  # evaluate() chooses a solution for every point whose amplitude is fitted
            raise RuntimeError(f"point {i} has no harmonic-balance solution to start the exact orbit from")
        nu = d.Omega[i] / model.omega
        planar = X[2] == 0.0 and X[3] == 0.0
        try:
            orb = periodic.shoot(
                model,
                nu,
                d.f[i],
                periodic.state_from_amplitudes(model, nu, X),
                planar=planar,
                harmonic_balance=dict(zip("ABDE", map(float, X))),
            )
        except (ShootingError, ValueError, RuntimeError):
            continue
        am = orb.amplitudes
        a_ex[j] = math.hypot(am["A"], am["B"])
        c_ex[j] = math.hypot(am["D"], am["E"])
        stable[j] = bool(np.all(np.abs(orb.multipliers) <= 1.0 + 1e-7))
    a_hb, c_hb = ev.amp[rows], ev.cross[rows]
    with np.errstate(invalid="ignore", divide="ignore"):
        hb_err = np.abs(a_hb - a_ex) / a_ex
    # The fit's residual vector with exact amplitudes in place of harmonic balance.
    sel = np.isfinite(a_ex)
    data_in = d.amp[rows]
    crows = np.isin(rows, problem.cross_rows)
    diffs = np.concatenate([(a_ex - data_in)[sel], (c_ex - d.cross[rows])[crows & sel]])
    datas = np.concatenate([data_in[sel], d.cross[rows][crows & sel]])
    rel = float(np.sqrt(np.mean(diffs**2)) / np.sqrt(np.mean(datas**2))) if datas.size else math.nan
    obs = problem.obs_rows
    exact_labels = np.full(len(obs), None, dtype=object)
    for f, _, obs_idx in problem.groups:
        if not len(obs_idx):
            continue
        nus = d.Omega[obs_idx] / model.omega
        grid = np.unique(nus)
        try:
            rm = stability.regime_map(model, [f], grid)
        except (ContinuationError, ValueError, RuntimeError):
            continue
        for i, nu in zip(obs_idx, nus):
            exact_labels[np.flatnonzero(obs == i)[0]] = rm.label_at(0, float(nu))
    agrees = np.array(
        [lab is not None and lab in _CONSISTENT[d.regime[i]] for i, lab in zip(obs, exact_labels)], dtype=bool
    )
    to_m = d.to_m
    return ExactCheck(
        rows=rows,
        amplitude_hb=a_hb * to_m,
        amplitude_exact=a_ex * to_m,
        cross_hb=c_hb * to_m,
        cross_exact=c_ex * to_m,
        stable=stable,
        hb_error=hb_err,
        relative_rms=rel,
        regime_rows=obs,
        regime_observed=d.regime[obs].astype(str),
        regime_exact=exact_labels,
        regime_hb=ev.hb_label[obs],
        regime_agrees=agrees,
        elapsed=time.perf_counter() - t0,
    )
