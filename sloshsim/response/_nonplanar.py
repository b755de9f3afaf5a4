"""Every nonplanar harmonic-balance solution at each ν (:func:`nonplanar`), damped (viscous, drag) or not."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import numpy.typing as npt

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ._damped import _nonplanar_damped
from ._ritz import _forcing, _nu, _order, _wave, hb_equivalent
from ._undamped import _nonplanar_general, _nonplanar_p2_or_general

if TYPE_CHECKING:
    from ..tank import CylindricalTank
    from ._ritz import HBModel

# -- nonplanar response --------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class NonplanarResponse:
    """Every nonplanar harmonic-balance solution at each frequency.

    η = A cos Ωt + B sin Ωt, ζ = D cos Ωt + E sin Ωt; undamped B = D = 0.
    Of each mirror pair (ζ → −ζ is a symmetry) the one with E > 0 is reported
    (the swirl direction is not preferred).  Arrays (n, k), NaN-padded,
    sorted by A at each ν.

    Attributes
    ----------
    model, nu (n,), forcing
    A, B, D, E : (n, k)
    wave_height_eta, wave_height_zeta : (n, k) wall wave amplitudes x̄_w/a
        along and across the excitation: sqrt(A² + B²)/K and sqrt(D² + E²)/K,
        signed by A and E.
    """

    model: HBModel
    nu: FloatArray
    forcing: float
    A: FloatArray
    B: FloatArray
    D: FloatArray
    E: FloatArray
    wave_height_eta: FloatArray
    wave_height_zeta: FloatArray

    @property
    def count(self) -> npt.NDArray[np.intp]:
        return np.sum(np.isfinite(self.A), axis=1)

    def solution(self, i: int, j: int) -> dict[str, float]:
        """The (A, B, D, E) of solution j at frequency index i."""
        return {k: float(getattr(self, k)[i, j]) for k in "ABDE"}


def nonplanar(
    model: HBModel,
    nu: ArrayLike,
    forcing: float,
    *,
    method: Literal["auto", "closed", "numeric"] = "auto",
    tank: CylindricalTank | None = None,
    max_amplitude: float = 1.0,
) -> NonplanarResponse:
    """Every nonplanar harmonic-balance solution at each ν.

    Parameters
    ----------
    model : BauerModel or PendulumModel (order p >= 1)
    nu : float or array (n,)
        ν = Ω/ω_s (> 0).
    forcing : float
        f = y0/a (>= 0).
    method : {"auto", "closed", "numeric"}
        Undamped only: ``"closed"`` the p = 2 closed form (a cubic in A, docs/model.md §5),
        ``"numeric"`` the general-p Ritz conditions solved numerically
        (:func:`nonplanar_curve` plus Newton), ``"auto"`` closed for p = 2.
        With damping the four conditions in (A, B, D, E) are always solved by
        Newton with the analytic Jacobian of :func:`ritz_residual`, continued
        along the branch from the undamped solution.  A drag δ enters through
        its equivalent damping (:func:`drag_matrix`, docs/harmonic_balance.md §4a):
        exact for the circular swirl, and for planar motion the planar closed
        forms' (4/3π) δ ν R.
    tank : CylindricalTank, optional
        For wave heights.
    max_amplitude : float
        Solutions whose orbit reaches |q| >= this (the largest singular value
        of [[A, B], [D, E]]) are dropped; default 1, the tank wall.

    Returns
    -------
    NonplanarResponse
    """
    nus = _nu(nu)
    f = _forcing(forcing)
    bm = hb_equivalent(model)
    p = _order(bm)
    v.choice("method", method, ("auto", "closed", "numeric"))
    if method == "closed" and p != 2:
        raise ValueError(f"method='closed' needs order p = 2 (got order = {p}); use 'numeric'")
    if bm.gamma > 0 or bm.drag > 0:
        sols = [[tuple(X) for X in s] for s in _nonplanar_damped(bm, nus, f)]
    else:
        if method == "numeric" or p != 2:
            raw = _nonplanar_general(bm, nus, f)
        else:
            raw = _nonplanar_p2_or_general(bm, nus, f)
        sols = [[(A, 0.0, 0.0, math.sqrt(w)) for A, w in s if w > 0] for s in raw]
    rmax = v.positive("max_amplitude", max_amplitude)
    sols = [[X for X in s if np.linalg.norm(np.reshape(X, (2, 2)), 2) < rmax] for s in sols]
    k = max(1, max(len(s) for s in sols))
    arr = np.full((len(nus), k, 4), np.nan)
    for i, s in enumerate(sols):
        for j, X in enumerate(sorted(s)):
            arr[i, j] = X
    A, B, D, E = (arr[..., i] for i in range(4))
    inv_k = _wave(model, tank)
    return NonplanarResponse(
        model=model,
        nu=nus,
        forcing=f,
        A=A,
        B=B,
        D=D,
        E=E,
        wave_height_eta=np.copysign(np.hypot(A, B), A) * inv_k,
        wave_height_zeta=np.copysign(np.hypot(D, E), E) * inv_k,
    )
