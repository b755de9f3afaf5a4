"""Free vibration (the backbones ν(A), planar and rotary) and the linear limit."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal, overload

import numpy as np

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..linear import LinearResponse, spring_mass_response
from ..model import kappa
from ._ritz import _order, _wave, hb_equivalent

if TYPE_CHECKING:
    from ..tank import CylindricalTank
    from ._ritz import HBModel

# -- backbones and the linear limit ---------------------------------------------------------


@overload
def backbone(
    model: HBModel,
    amplitude: float,
    kind: Literal["planar", "rotary"] = "planar",
    *,
    wave_height: bool = False,
    exact: bool = False,
    tank: CylindricalTank | None = None,
) -> float: ...
@overload
def backbone(
    model: HBModel,
    amplitude: ArrayLike,
    kind: Literal["planar", "rotary"] = "planar",
    *,
    wave_height: bool = False,
    exact: bool = False,
    tank: CylindricalTank | None = None,
) -> float | FloatArray: ...
def backbone(
    model: HBModel,
    amplitude: ArrayLike,
    kind: Literal["planar", "rotary"] = "planar",
    *,
    wave_height: bool = False,
    exact: bool = False,
    tank: CylindricalTank | None = None,
) -> float | FloatArray:
    """Free-vibration frequency ν = Ω/ω_s versus amplitude (y0 = 0, undamped).

    Parameters
    ----------
    model : BauerModel or PendulumModel
    amplitude : float or array
        Amplitude of η (planar) or radius |q| of the circular motion (rotary),
        >= 0; wall wave height x̄_w/a when ``wave_height`` is True.
    kind : {"planar", "rotary"}
        planar: ν² = (1 + ακ_p A^(2p−2)) / (1 + ½C²A²);
        rotary: ν² = 1 + αA^(2p−2) (independent of C; exact for Bauer's
        model, since a circular orbit has constant |q| and q·q̇ = 0).
    exact : bool
        PendulumModel, rotary only: the exact conical pendulum
        ν² = 1/sqrt(1 − (a/L)² A²) instead of its third-order expansion.

    Returns
    -------
    float or array of ν, the shape of ``amplitude``.
    """
    v.choice("kind", kind, ("planar", "rotary"))
    bm = hb_equivalent(model)
    p = _order(bm)
    amp = np.asarray(amplitude, dtype=float)
    if np.any(~np.isfinite(amp)) or np.any(amp < 0):
        raise ValueError(f"amplitude must be finite and >= 0 (got {amplitude!r})")
    A = amp / _wave(model, tank) if wave_height else amp
    if exact:
        if kind != "rotary":
            raise ValueError("exact=True is for the rotary backbone of a PendulumModel")
        out = np.asarray(model.exact_rotary_backbone(A), dtype=float)
    elif kind == "planar":
        out = np.sqrt((1.0 + bm.alpha * kappa(p) * A ** (2 * p - 2)) / (1.0 + 0.5 * bm.C**2 * A * A))
    else:
        out = np.sqrt(1.0 + bm.alpha * A ** (2 * p - 2))
    return float(out) if out.ndim == 0 else out


def linear(model: HBModel, nu: ArrayLike, forcing: float, *, tank: CylindricalTank | None = None) -> LinearResponse:
    """The linear spring-mass response (:func:`sloshsim.linear.spring_mass_response`)."""
    return spring_mass_response(model, nu, forcing, tank=tank)
