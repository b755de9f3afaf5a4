"""What every fit shares: the model and tank it starts from, the result's common fields, JSON."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np
import numpy.typing as npt

from .. import _validate as v
from .. import linear
from .._typing import FloatArray
from ..model import BauerModel
from ..tank import Tank
from ._data import STREAM_COLUMNS
from ._lsq import MODEL_FIELDS, PARAMETERS, correlation_dict

if TYPE_CHECKING:
    from ._data import Record
    from ._motion import MeasuredMotion

__all__ = [
    "Start",
    "start_from",
    "FitResult",
    "StartFrom",
    "BoolArray",
    "IntArray",
    "ObjectArray",
    "DRAG_START",
    "stream_values",
    "window_mask",
    "check_window_samples",
    "check_varies",
    "check_excites",
]

#: Where a fit of the drag δ_s starts when the start model has none: on the bound 0 the
#: optimizer would have no gradient to leave it, and at δ_s = 0.1 the drag's equivalent
#: damping (4/3π) δ_s ν A is ≈ 0.01 at a resonant amplitude A ≈ 0.25 a, as large as the
#: tank start's γ_s: the start splits the damping between the two.
DRAG_START = 0.1

#: What a fit starts from: a tank, a model, or a previous fit's result (it starts where that ended).
StartFrom: TypeAlias = "Tank | BauerModel | FitResult"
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
    tank : tank (any of sloshsim's) or None.
    wave_factor : K = r_s / x̄_w (eq. 2.7), or NaN when it cannot be known.
    rigid_mass : kg, the liquid's nonsloshing mass m0 of the tank (0 without a tank).
    cg_factor : m_s / (m_s + m0), the liquid's centre-of-mass displacement per unit
        slosh-mass displacement, or NaN when m0 cannot be known (no tank).
    """

    model: BauerModel
    tank: Tank | None
    wave_factor: float
    rigid_mass: float
    cg_factor: float = math.nan


def _cg_factor(model: BauerModel, tank: Tank | None) -> float:
    if tank is None:
        return math.nan
    return model.mass / (model.mass + tank.nonsloshing_mass(1))


def stream_values(
    kind: str, start: Start, eta: FloatArray, eta_ddot: FloatArray, acc: FloatArray, rigid_mass: FloatArray | float
) -> FloatArray:
    """A record stream of the model (without offsets) from η, η̈ and the tank acceleration ÿ_T.

    * ``"force"``: F_y = −m_s (ÿ_T + a η̈) − m_rigid ÿ_T, N (on the tank);
    * ``"wave"``: the wall elevation at θ = 0, a η / K, m (eq. 2.7);
    * ``"cg"``: the liquid's centre of mass relative to the tank, m_s a η / (m_s + m0), m
      (the nonsloshing mass m0 moves with the tank).

    The arrays broadcast against each other (e.g. (n, 1) accelerations against (n, K) runs).
    """
    m = start.model
    if kind == "force":
        return np.asarray(-m.mass * (acc + m.radius * eta_ddot) - np.asarray(rigid_mass) * acc, dtype=float)
    if kind == "wave":
        return np.asarray(m.radius * eta / start.wave_factor, dtype=float)
    if kind == "cg":
        return np.asarray(start.cg_factor * m.radius * eta, dtype=float)
    raise ValueError(f"stream must be one of force, wave, cg (got {kind!r})")


def start_from(tank_or_model: StartFrom, *, start: dict[str, float] | None = None, tank: Tank | None = None) -> Start:
    """Resolve ``tank_or_model`` (and the ``start`` values of parameters) to a :class:`Start`.

    A tank gives ``BauerModel.from_tank(tank)`` (α_s = 2/3, C_s = ε1 tanh(ε1 h/a),
    γ_s = 0.01: damping is never 0 in a real tank and a fit must not start on its bound).
    ``start`` maps model fields (alpha, C, gamma, omega, drag) to starting values.
    ``tank``, with a model, is the tank it describes: its K (eq. 2.7) and m0.
    """
    if tank is not None:
        if not isinstance(tank, Tank):
            raise ValueError(
                f"tank must be a tank (CylindricalTank, RectangularTank, ...) or None (got {type(tank).__name__})"
            )
        if isinstance(tank_or_model, Tank):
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
        return Start(
            model=base.model,
            tank=tank,
            wave_factor=tank.wave_factor,
            rigid_mass=tank.nonsloshing_mass(1),
            cg_factor=_cg_factor(base.model, tank),
        )
    if isinstance(tank_or_model, Tank):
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
            "a tank, a BauerModel or a fit result",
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
    return Start(model=model, tank=tank, wave_factor=K, rigid_mass=m0, cg_factor=_cg_factor(model, tank))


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
        wave_offset, cg_offset m; a record fit's ``*_drift`` per second).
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
    tank : tank (any of sloshsim's) or None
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
    tank: Tank | None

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


def window_mask(t: FloatArray, window: Sequence[float] | None) -> BoolArray:
    """The samples of times ``t`` inside ``window`` (t0, t1), s (all of them for None); one error line if none."""
    if window is None:
        return np.ones(len(t), bool)
    try:
        t0, t1 = (float(w) for w in window)
    except (TypeError, ValueError):
        raise ValueError(f"window must be (t0, t1) in s (got {window!r})") from None
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
        raise ValueError(f"window must be (t0, t1) with t0 < t1, finite, s (got {window!r})")
    mask = (t >= t0) & (t <= t1)
    if not np.any(mask):
        raise ValueError(f"window ({t0:g}, {t1:g}) s holds no sample of the record ({t[0]:g} … {t[-1]:g} s)")
    return mask


def check_window_samples(mask: BoolArray, window: Sequence[float], streams: int, parameters: int) -> None:
    """One error line naming ``window`` when its samples of ``streams`` streams are too few for ``parameters``."""
    n = int(np.sum(mask))
    if n * streams <= parameters:
        need = parameters // streams + 1
        raise ValueError(
            f"window ({float(window[0]):g}, {float(window[1]):g}) s holds {n} sample(s) of {streams} stream(s), "
            f"too few for {parameters} parameters; give a window of at least {need} samples"
        )


def check_varies(source: str, stream: str, values: FloatArray, window: Sequence[float]) -> None:
    """One error line when a sensor stream is constant in ``window`` (a dead or unplugged sensor)."""
    if not float(np.ptp(values)) > 1e-12 * float(np.max(np.abs(values))):
        raise ValueError(
            f"{source}: {STREAM_COLUMNS[stream]} is constant ({float(values[0]):g}) in the window "
            f"({float(window[0]):g}, {float(window[1]):g}) s: a stream that does not vary carries no slosh to fit "
            f"(check the sensor, or fit another stream)"
        )


def check_excites(rec: Record, motion: MeasuredMotion, mask: BoolArray, window: Sequence[float]) -> None:
    """One error line when the record does not move the tank or a stream of it is constant in the window."""
    motion.check_moves(rec.t, rec.source)
    for s in rec.streams:
        check_varies(rec.source, s, getattr(rec, s)[mask], window)
