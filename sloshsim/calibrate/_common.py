"""What every fit shares: the model and tank it starts from, the result's common fields, JSON."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from .. import _validate as v
from .. import linear
from .._typing import FloatArray
from ..model import BauerModel
from ..tank import CylindricalTank
from ._lsq import MODEL_FIELDS, PARAMETERS, correlation_dict

__all__ = ["Start", "start_from", "FitResult", "StartFrom", "BoolArray", "IntArray", "ObjectArray"]

#: What a fit starts from: a tank, a model, or a previous fit's result (it starts where that ended).
StartFrom: TypeAlias = "CylindricalTank | BauerModel | FitResult"
#: Boolean masks, index arrays and object arrays (labels) of the fits' data and results.
BoolArray: TypeAlias = npt.NDArray[np.bool_]
IntArray: TypeAlias = npt.NDArray[np.intp]
ObjectArray: TypeAlias = npt.NDArray[np.object_]


@dataclass(frozen=True)
class Start:
    """The model a fit starts from and the tank facts it needs.

    Attributes
    ----------
    model : BauerModel, the starting (nominal) model.
    tank : CylindricalTank or None.
    wave_factor : K = r_s / x̄_w (eq. 2.7), or NaN when it cannot be known.
    rigid_mass : kg, the liquid's nonsloshing mass m0 of the tank (0 without a tank).
    """

    model: BauerModel
    tank: CylindricalTank | None
    wave_factor: float
    rigid_mass: float


def start_from(
    tank_or_model: StartFrom, *, start: dict[str, float] | None = None, tank: CylindricalTank | None = None
) -> Start:
    """Resolve ``tank_or_model`` (and the ``start`` values of parameters) to a :class:`Start`.

    A tank gives ``BauerModel.from_tank(tank)`` (α_s = 2/3, C_s = ε1 tanh(ε1 h/a),
    γ_s = 0.01: damping is never 0 in a real tank and a fit must not start on its bound).
    ``start`` maps model fields (alpha, C, gamma, omega, drag) to starting values.
    ``tank``, with a model, is the tank it describes: its K (eq. 2.7) and m0.
    """
    if tank is not None:
        if not isinstance(tank, CylindricalTank):
            raise ValueError(f"tank must be a CylindricalTank or None (got {type(tank).__name__})")
        if isinstance(tank_or_model, CylindricalTank):
            raise ValueError("give the tank once: as tank_or_model, or as tank= beside a model")
        model = v.instance(
            "tank_or_model",
            getattr(tank_or_model, "model", tank_or_model),
            BauerModel,
            "a BauerModel or a fit result when tank= is given",
        )
        if abs(model.radius - tank.radius) > 1e-12 * tank.radius:
            raise ValueError(f"the model's radius {model.radius:g} m is not the tank's {tank.radius:g} m")
        base = start_from(model, start=start)
        return Start(model=base.model, tank=tank, wave_factor=tank.wave_factor, rigid_mass=tank.nonsloshing_mass(1))
    if isinstance(tank_or_model, CylindricalTank):
        tank = tank_or_model
        model = BauerModel.from_tank(tank, gamma=0.01)
        K = tank.wave_factor
        m0 = tank.nonsloshing_mass(1)
    else:
        # A model, or a previous fit's result: start where it ended (on its tank, if it had one).
        model = v.instance(
            "tank_or_model",
            getattr(tank_or_model, "model", tank_or_model),
            BauerModel,
            "a CylindricalTank, a BauerModel or a fit result",
        )
        tank = getattr(tank_or_model, "tank", None) if model is not tank_or_model else None
        K = tank.wave_factor if tank is not None else _wave_factor_or_nan(model)
        m0 = tank.nonsloshing_mass(1) if tank is not None else 0.0
    if start:
        if not isinstance(start, dict):
            raise ValueError(f"start must be a dict of parameter name to value (got {type(start).__name__})")
        fields = {k: val for k, val in start.items() if k in MODEL_FIELDS}
        bad = [k for k in start if k not in fields and k not in PARAMETERS]
        if bad:
            raise ValueError(f"start names unknown parameter {bad[0]!r}; known: {', '.join(PARAMETERS)}")
        model = model.replace(**fields)
    return Start(model=model, tank=tank, wave_factor=K, rigid_mass=m0)


def _wave_factor_or_nan(model: BauerModel) -> float:
    try:
        return linear.wave_factor(model)
    except ValueError:
        return math.nan


@dataclass(frozen=True, eq=False)
class FitResult:
    """Fields every calibration result has.

    Attributes
    ----------
    model : BauerModel
        The fitted model (the starting model with the fitted values).
    params : dict
        Name → fitted value of every freed parameter (units: α_s, C_s, γ_s
        nondimensional; omega rad/s; delay s; rigid_mass kg; force_offset N;
        wave_offset m).
    intervals : dict
        Name → (low, high), the 95 % interval from the Jacobian at the optimum
        (infinite where the data do not determine the parameter).
    names : tuple of str
        The parameters in the order of ``correlation``'s rows.
    correlation : ndarray (p, p)
        Correlation of the parameter estimates (NaN where undetermined).
    covariance : ndarray (p, p)
    residuals : ndarray (n,)
        The residual vector at the optimum, as minimized (see each fit for its units).
    relative_rms : float
        RMS of (model − data) over the RMS of the data, over the data that count.
    dof : int
        Residuals minus parameters.
    nfev : int
        Model evaluations spent.
    elapsed : float
        Wall time of the fit, s.
    message : str
        The optimizer's status.
    tank : CylindricalTank or None
        The tank the fit started from, if any.
    """

    model: BauerModel
    params: dict[str, float]
    intervals: dict[str, tuple[float, float]]
    names: tuple[str, ...]
    correlation: FloatArray
    covariance: FloatArray
    residuals: FloatArray
    relative_rms: float
    dof: int
    nfev: int
    elapsed: float
    message: str
    tank: CylindricalTank | None

    def corr(self, a: str, b: str) -> float:
        """Correlation of the estimates of parameters ``a`` and ``b``."""
        i, j = self.names.index(a), self.names.index(b)
        return float(self.correlation[i, j])

    def half_width(self, name: str) -> float:
        """Half the 95 % interval of ``name``."""
        lo, hi = self.intervals[name]
        return 0.5 * (hi - lo)

    def _base_dict(self) -> dict[str, Any]:
        units = {k: PARAMETERS[k].unit for k in self.names}
        return {
            "params": {k: float(self.params[k]) for k in self.names},
            "units": units,
            "intervals_95": {k: [float(lo), float(hi)] for k, (lo, hi) in self.intervals.items()},
            "correlation": correlation_dict(self.names, self.correlation),
            "relative_rms": float(self.relative_rms),
            "dof": int(self.dof),
            "model": self.model.to_dict(),
            "evaluations": int(self.nfev),
            "elapsed_s": float(self.elapsed),
            "optimizer": self.message,
        }

    def summary(self) -> str:
        """A few lines: each parameter with its interval, the worst correlation, the relative RMS."""
        lines = []
        for k in self.names:
            lo, hi = self.intervals[k]
            u = PARAMETERS[k].unit
            lines.append(f"  {k:<13s} = {self.params[k]:.6g} {u:<6s} 95 % [{lo:.6g}, {hi:.6g}]")
        p = len(self.names)
        if p > 1:
            off = [
                (abs(self.correlation[i, j]), i, j)
                for i in range(p)
                for j in range(i + 1, p)
                if np.isfinite(self.correlation[i, j])
            ]
            if off:
                c, i, j = max(off)
                lines.append(f"  largest correlation {self.names[i]}-{self.names[j]}: {self.correlation[i, j]:+.3f}")
        lines.append(
            f"  relative RMS {self.relative_rms:.4g}, {self.dof} degrees of freedom, "
            f"{self.nfev} evaluations, {self.elapsed:.3g} s"
        )
        return "\n".join(lines)
