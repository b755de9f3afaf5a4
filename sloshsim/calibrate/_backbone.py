"""The backbone of a free decay: frequency and damping against amplitude, and the model fitted to it."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, get_args

import numpy as np

from .. import _validate as v
from .. import response
from .._typing import ArrayLike, FloatArray
from ..model import BauerModel
from ..response import FreeOrbits
from ..tank import Tank
from ._common import FitResult, StartFrom, check_varies, start_from, window_mask
from ._data import Record, RecordSource, read_record
from ._lsq import PARAMETERS, check_fit, interval_stats, model_with, solve
from ._motion import MeasuredMotion, tank_acceleration
from ._search import Alternative, alternatives, global_start
from ._segments import MeasuredBackbone, _dominant_frequency, measure_backbone

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "fit_backbone",
    "BackboneFit",
    "measure_backbone",
    "MeasuredBackbone",
    "FIT_BACKBONE",
]

#: One of :data:`FIT_BACKBONE`.
BackboneParameter: TypeAlias = Literal["omega", "alpha", "C", "drag"]
#: Parameters :func:`fit_backbone` may free.
FIT_BACKBONE: tuple[BackboneParameter, ...] = get_args(BackboneParameter)


@dataclass(frozen=True, eq=False)
class BackboneFit(FitResult):
    """A fit of :func:`fit_backbone` (fields of :class:`FitResult` and these).

    ``params`` and ``intervals`` hold the backbone's freed parameters, fitted to
    the exact free orbits (``method="exact"``, default) or to harmonic balance,
    and ``gamma``, the constant damping ratio that explains the measured decay
    rates (estimated separately, so uncorrelated with the others) beside the drag
    δ_s, itself in them when freed (``fit=(..., "drag")``; correlated with ``gamma``),
    else held at the start's.
    ``residuals`` are (model − measured frequency) / its standard error, which
    includes the amplitude's error through the backbone's slope.
    ``relative_rms`` is RMS(model − measured ω) over the RMS of the measured shift ω − ω_s.

    Attributes
    ----------
    method : "exact" or "harmonic-balance", the backbone fitted.
    measured : MeasuredBackbone
    window : (t0, t1), s, the free decay read.
    omega_model : (k,) the fitted backbone at the measured amplitudes, rad/s.
    omega_hb, omega_exact : (k,) the fitted model's harmonic-balance and exact backbones there, rad/s.
    hb_error : float, max |omega_hb − omega_exact| / omega_exact: what harmonic balance costs here.
    hb_params, hb_intervals : dict, the harmonic-balance fit (the start of the exact one).
    damping : (k,) γ_k = σ_k / (ω_s D(A_k)): the damping ratio each segment's decay rate σ_k implies,
        D the model's decay factor of :class:`FreeOrbits` (constant γ_s gives constant γ_k).
    damping_se : (k,)
    damping_slope, damping_slope_interval : γ₂ of the weighted fit γ_k = γ₀ + γ₂ (A_k² − ⟨A²⟩),
        and its 95 % interval.
    constant_damping : bool, that interval contains 0 (a constant γ_s explains the decay).
    start_model : the model the fit started from.
    alternatives : tuple of Alternative
        Other local optima of the global stage (on the harmonic-balance backbone, with
        the measured frequencies' standard errors), lowest cost first.
    """

    method: str
    measured: MeasuredBackbone
    window: tuple[float, float]
    omega_model: FloatArray
    omega_hb: FloatArray
    omega_exact: FloatArray
    hb_error: float
    hb_params: dict[str, float]
    hb_intervals: dict[str, tuple[float, float]]
    damping: FloatArray
    damping_se: FloatArray
    damping_slope: float
    damping_slope_interval: tuple[float, float]
    constant_damping: bool
    start_model: BauerModel
    alternatives: tuple[Alternative, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        out = {"kind": "backbone", **self._base_dict()}
        m = self.measured
        out.update(
            {
                "backbone": self.method,
                "measurement": m.method,
                "signal": m.signal,
                "window_s": list(self.window),
                "measured": {
                    "time_s": m.time,
                    "amplitude_eta": m.amplitude,
                    "amplitude_se": m.amplitude_se,
                    "omega_rad_s": m.omega,
                    "omega_se": m.omega_se,
                    "decay_per_s": m.decay,
                    "decay_se": m.decay_se,
                    "damping_ratio": self.damping,
                    "damping_ratio_se": self.damping_se,
                },
                "omega_model_rad_s": self.omega_model,
                "omega_hb_rad_s": self.omega_hb,
                "omega_exact_rad_s": self.omega_exact,
                "hb_error": self.hb_error,
                "hb_fit": {
                    "params": self.hb_params,
                    "intervals_95": {k: list(iv) for k, iv in self.hb_intervals.items()},
                },
                "damping_slope": self.damping_slope,
                "damping_slope_interval_95": list(self.damping_slope_interval),
                "constant_damping": bool(self.constant_damping),
            }
        )
        return out

    def summary(self) -> str:
        lo, hi = self.damping_slope_interval
        hb = ", ".join(f"{k} = {self.hb_params[k]:.5g}" for k in self.hb_params)
        lines = [
            f"backbone fit ({self.method}; {len(self.measured)} segments of the free decay "
            f"{self.window[0]:.4g}-{self.window[1]:.4g} s, {self.measured.signal}):",
            super().summary(),
            f"  harmonic balance: within {100 * self.hb_error:.3g} % of the exact free orbits in frequency; "
            f"fitted alone it gives {hb}",
            f"  damping against amplitude: gamma_k = gamma0 + gamma2 (A^2 - <A^2>), gamma2 = "
            f"{self.damping_slope:.4g} [{lo:.4g}, {hi:.4g}]: "
            + ("a constant gamma_s holds" if self.constant_damping else "the damping depends on amplitude"),
        ]
        return "\n".join(lines)

    def plot(self, path: str | os.PathLike[str] | None = None, *, fig: Figure | None = None) -> Figure:
        """Measured and model backbones side by side, and damping against amplitude; the matplotlib Figure.

        ``path``: also write it there (PNG).  ``fig``: draw into it.  Drawn by
        :func:`sloshsim.figures.plot_backbone_fit`.
        """
        from .. import figures

        return figures.plot_backbone_fit(self, path, fig=fig)


def _free_window(rec: Record, motion: MeasuredMotion, model: BauerModel) -> tuple[float, float]:
    """From half a natural period after the tank's last motion to the end of the record."""
    acc = np.abs(motion.acceleration(rec.t))
    moved = float(np.ptp(motion.displacement(rec.t))) > 10 * motion.noise
    if not moved or acc.max() == 0:
        return float(rec.t[0]), float(rec.t[-1])
    # The spline's free end invents accelerations over the record's last natural period
    # (docs/calibration.md §6): the tank's last motion is looked for before it.
    body = rec.t < rec.t[-1] - model.natural_period
    if not np.any(body) or acc[body].max() == 0:
        return float(rec.t[0]), float(rec.t[-1])
    last = np.flatnonzero(body & (acc > 0.05 * acc[body].max()))[-1]
    return float(rec.t[last]) + 0.5 * model.natural_period, float(rec.t[-1])


class _Families:
    """FreeOrbits per (α_s, C_s): ω_s only scales time, so changing it needs no new orbits."""

    def __init__(self, top: float) -> None:
        self.top = top
        self.cache: dict[tuple[float, float, int], FreeOrbits] = {}

    def __call__(self, model: BauerModel) -> FreeOrbits:
        key = (model.alpha, model.C, model.order)
        fam = self.cache.get(key)
        if fam is None:
            if len(self.cache) > 64:
                self.cache.clear()
            fam = self.cache[key] = FreeOrbits(model, self.top)
        return fam


def fit_backbone(
    record: RecordSource,
    tank_or_model: StartFrom,
    *,
    window: Sequence[float] | None = None,
    fit: BackboneParameter | Sequence[BackboneParameter] = ("omega", "alpha"),
    start: dict[str, float] | None = None,
    tank: Tank | None = None,
    signal: Literal["auto", "wave", "force"] = "auto",
    method: Literal["exact", "harmonic-balance"] = "exact",
    periods: float = 3.0,
    min_snr: float = 20.0,
    search: bool = True,
    screen_points: int = 64,
    local_starts: int = 3,
) -> BackboneFit:
    """Read the backbone off a free decay and fit the model's planar backbone to it.

    Parameters
    ----------
    record : str, Path or Mapping
        A record CSV (``t_s, y_m`` and ``wave_m`` and/or ``force_N``) or its columns.
    tank_or_model : tank (CylindricalTank, RectangularTank, AxisymmetricTank), BauerModel or a previous fit result
        The start (a tank also gives the wave conversion K of eq. 2.7).
    window : (t0, t1), optional
        The free decay, s; default from half a natural period after the tank's
        last motion (|ÿ_T| above 5 % of its peak, from the smoothing spline) to the end.
    fit : sequence of str
        Of "omega", "alpha", "C", "drag"; default ω_s and α_s, with C_s from the start (the
        planar backbone sees essentially ¾α_s − ½C_s²: free both and their
        correlation shows it).  "drag" (with at least one of the others) frees δ_s beside
        γ_s in the decay rates, γ_k = γ_s + (4/3π) ν_k A_k δ_s; without it δ_s is held at
        the start's (default 0) and γ_s explains the rest.
    start : dict, optional
        Starting values of model fields.
    tank : tank, optional
        With a model as ``tank_or_model``: the tank it describes (wave factor K, m0).
    signal : {"auto", "wave", "force"}
        What to read ("auto": the wave if recorded, else the force).
    method : {"exact", "harmonic-balance"}
        The backbone fitted: the exact free periodic orbits (:class:`FreeOrbits`,
        started from the harmonic-balance fit) or harmonic balance alone.
    periods : float
        Segment length of the sliding fits, natural periods (>= 1.5).
    min_snr : float
        Segments whose amplitude is below this many standard errors are dropped.
    search : bool
        Run the global stage first (default): the start and a scrambled Sobol screen
        of ``screen_points`` parameter sets on the harmonic-balance backbone, then
        local fits from the ``local_starts`` best distinct ones
        (:mod:`sloshsim.calibrate._search`).  False: one local fit from the start.
    screen_points, local_starts : int
        Size of the screen (>= 2) and the local fits from it (>= 1).

    Returns
    -------
    BackboneFit

    Notes
    -----
    First the harmonic-balance backbone ν² = (1 + ακ_p A^(2p−2)) / (1 + ½C²A²) is
    fitted to the measured (A, ω) by weighted least squares (weights: the
    segments' standard errors); the exact free orbits then refine it and give the
    check ``hb_error``.  Harmonic balance alone is biased where its frequency error
    is not small beside the frequency shift: for the default tank at A = 0.22 its
    0.12 % error (3 % of the shift) moves α_s by 10 % (docs/calibration.md §5).

    The segments read a damped decay: beyond √(ω² − σ²), each segment's frequency is a
    parabolic-kernel average of the chirping frequency over it, and a damped nonlinear
    oscillator's frequency differs from the undamped orbit's at second order in γ_s
    (−1.06 γ_s² ω_s at A = 0.35 for α_s = 0.55, C_s = 2 in the 0.15 m tank).  The exact fit therefore
    reads the fitted model's own damped decay the same way and takes the bias it finds off the
    measured frequencies before fitting again (docs/calibration.md §4, "What the segments read
    of a damped decay"); ``relative_rms`` and ``residuals`` are against those frequencies.
    """
    t_start = time.perf_counter()
    names = check_fit(fit, FIT_BACKBONE, "fit_backbone")
    free_drag = "drag" in names
    names = tuple(n for n in names if n != "drag")
    if not names:
        raise ValueError("fit_backbone: fit 'drag' needs one of omega, alpha, C beside it (the backbone's frequencies)")
    v.choice("signal", signal, ("auto", "wave", "force"))
    v.choice("method", method, ("exact", "harmonic-balance"))
    min_snr = v.positive("min_snr", min_snr)
    screen_points = v.integer_at_least("screen_points", screen_points, 2)
    local_starts = v.integer_at_least("local_starts", local_starts, 1)
    rec = read_record(record)
    st = start_from(tank_or_model, start=start, tank=tank)
    kind = ("wave" if rec.wave is not None else "force") if signal == "auto" else signal
    if getattr(rec, kind) is None:
        raise ValueError(f"{rec.source} has no {kind!r} stream (column {'wave_m' if kind == 'wave' else 'force_N'})")
    if kind == "wave" and not math.isfinite(st.wave_factor):
        raise ValueError(f"{rec.source}: wall wave heights need the tank's depth (eq. 2.7); pass the tank")
    motion = tank_acceleration(rec.t, rec.y)
    win: tuple[float, ...]
    if window is None:
        win = _free_window(rec, motion, start_from(tank_or_model, tank=tank).model)
        mask = (rec.t >= win[0]) & (rec.t <= win[1])
        what = f"the free decay {win[0]:g}-{win[1]:g} s after the tank's last motion"
    else:
        mask = window_mask(rec.t, window)  # one line naming window: not two finite times, or no sample
        win = tuple(float(w) for w in window)
        what = f"window ({win[0]:g}, {win[1]:g}) s"
    if np.count_nonzero(mask) < 16:
        raise ValueError(
            f"{rec.source}: {what} holds {np.count_nonzero(mask)} sample(s) of the record ({rec.t[0]:g} … "
            f"{rec.t[-1]:g} s); the backbone needs at least 16: give window=(t0, t1) of a free decay"
        )
    check_varies(rec.source, kind, getattr(rec, kind)[mask], win)
    model0 = st.model
    # What is read off the decay must not depend on where the fit starts: the segment
    # fits start from the nominal model's ω_s (the tank's, before start values), or
    # from the decay's own spectral peak where that is more than 5 % away from it.
    nominal = start_from(tank_or_model, tank=tank).model
    w_peak = _dominant_frequency(rec.t[mask], getattr(rec, kind)[mask], nominal.omega)
    w_guess = nominal.omega if abs(w_peak / nominal.omega - 1.0) <= 0.05 else w_peak
    meas = measure_backbone(
        rec.t[mask],
        getattr(rec, kind)[mask],
        omega=w_guess,
        kind=kind,
        periods=periods,
        eta_per_unit=st.wave_factor / model0.radius,
        mass=model0.mass,
        radius=model0.radius,
        min_snr=min_snr,
        decay_guess=nominal.gamma * w_guess,
    )
    if len(meas) < len(names) + 2:
        raise ValueError(
            f"the free decay {win[0]:g}-{win[1]:g} s gives {len(meas)} usable segments of "
            f"{periods:g} periods; the backbone fit of {', '.join(names)} needs at least "
            f"{len(names) + 2} (a longer decay, a larger amplitude or shorter segments)"
        )
    A = meas.amplitude
    if float(np.max(A)) >= 0.8:
        raise ValueError(
            f"the measured amplitude reaches {np.max(A):.3g} a; free orbits beyond 0.8 a are outside "
            f"what the backbone fit handles"
        )
    families = _Families(float(np.max(A)))
    # The segments read a damped motion and the free orbits are undamped: decaying at σ_A, an
    # oscillator runs at ω_d = √(ω² − σ_A²) (exactly so when linear), so ω = √(ω_k² + σ_A,k²) is
    # compared with them.  Under drag σ_A/ω_s reaches 0.013 (a shift of 9e-5 ω_s, 4 % of the
    # backbone's); σ_A of the force's σ_R through the start model's slope (a correction's correction).
    sigma_eta = meas.decay if kind == "wave" else meas.decay / (1 + 2 * families(model0).log_slope(A))
    w = np.sqrt(meas.omega**2 + sigma_eta**2)
    w_se = meas.omega_se * meas.omega / w

    def hb_fun(x: FloatArray) -> FloatArray:
        model = model_with(model0, dict(zip(names, x)))
        return (model.omega * response.backbone(model, A) - w) / w_se

    def exact_fun(x: FloatArray) -> FloatArray:
        model = model_with(model0, dict(zip(names, x)))
        return (model.omega * families(model).ratio(A) - w) / se_eff

    typical = np.array([model0.omega if k == "omega" else PARAMETERS[k].typical for k in names])
    lower = np.array([PARAMETERS[k].lower for k in names])
    x0 = np.array([getattr(model0, k) for k in names], dtype=float)
    if "omega" in names:
        # The small-amplitude end of the measured backbone is the best start for ω_s.
        x0[names.index("omega")] = float(w[np.argmin(A)] / response.backbone(model0, float(np.min(A))))
    local: list[tuple[float, FloatArray]] = []
    if search:
        # the global stage on the harmonic-balance backbone (microseconds an evaluation)
        x0, local = global_start(
            hb_fun, names, x0, model0, typical, lower, points=screen_points, starts=local_starts, nominal=nominal
        )
    hb = solve(hb_fun, names, x0, typical=typical, lower=lower)
    # Errors in the amplitudes too: the frequency residual's variance gains (dω/dA · s.e.(A))²,
    # with the slope of the harmonic-balance fit (effective-variance weighting).
    hb_model = model_with(model0, dict(zip(names, hb.x)))
    h = 1e-4 * np.maximum(A, 1e-3)
    slope_w = hb_model.omega * (response.backbone(hb_model, A + h) - response.backbone(hb_model, A - h)) / (2 * h)
    se_eff = np.sqrt(w_se**2 + (slope_w * meas.amplitude_se) ** 2)
    w_se = se_eff
    hb = solve(hb_fun, names, hb.x, typical=typical, lower=lower)
    sol = hb if method == "harmonic-balance" else solve(exact_fun, names, hb.x, typical=typical, lower=lower)
    if method == "exact":
        # What the segments read of a damped decay beyond √(ω² − σ²): the same reading of the fitted
        # model's own decay (its damping, γ_s and δ_s, from these segments) gives the bias against amplitude,
        # taken off the measured frequencies, and the exact family is fitted again.
        first = model_with(model0, dict(zip(names, sol.x)))
        damped = first.replace(**_damping_estimate(meas, kind, families(first), first))
        A_b, bias = _reading_bias(
            damped,
            kind=kind,
            top=float(np.max(A)),
            duration=float(win[1] - win[0]),
            dt=float(np.median(np.diff(rec.t[mask]))),
            omega=w_guess,
            periods=periods,
            min_snr=min_snr,
        )
        if len(A_b) >= 2:
            w = w - np.interp(A, A_b, bias)
            sol = solve(exact_fun, names, sol.x, typical=typical, lower=lower)
    fitted = model_with(model0, dict(zip(names, sol.x)))
    w_s = fitted.omega
    fam = families(fitted)
    # Damping against amplitude: γ_k = σ_A,k / (ω_s D(A_k)), weighted fits of γ0 and γ0 + γ2 (A² − ⟨A²⟩).
    decay, decay_se = meas.decay, meas.decay_se
    if kind == "force":
        # The force's amplitude is m_s a ω² A and ω changes as A decays along the backbone:
        # d ln R/dt = d ln A/dt (1 + 2 d ln ω/d ln A), so σ_A = σ_R / (1 + 2 s).
        s_log = fam.log_slope(A)
        decay, decay_se = decay / (1 + 2 * s_log), decay_se / np.abs(1 + 2 * s_log)
    D = fam.damping_factor(A)
    g, g_se = decay / (w_s * D), decay_se / (w_s * D)
    # The drag's equivalent damping ratio at amplitude A_k and ν_k = ω_k/ω_s: (4/3π) ν_k A_k δ_s
    # (the first harmonic of |η̇|η̇; the orbits' shape, D for γ_s, taken as harmonic for it).
    drag_ratio = 4 / (3 * math.pi) * (w / w_s) * A
    from scipy.stats import t as student

    q1 = float(student.ppf(0.975, max(len(g) - 1, 1)))
    if free_drag:
        gamma, drag, gd_cov = _damping_with_drag(g, g_se, drag_ratio)
        slope, slope_half = _damping_trend(A, g - drag * drag_ratio, g_se)[2:]
        extra_names: tuple[str, ...] = ("gamma", "drag")
        extra_x = [gamma, drag]
        q_extra = float(student.ppf(0.975, max(len(g) - 2, 1)))
    else:
        drag = model0.drag
        gamma, gamma_var, slope, slope_half = _damping_trend(A, g - drag * drag_ratio, g_se)
        extra_names, extra_x, gd_cov, q_extra = ("gamma",), [gamma], np.array([[gamma_var]]), q1
    fitted = fitted.replace(gamma=max(gamma, 0.0), drag=max(drag, 0.0))

    all_names = tuple(names) + extra_names
    p = len(all_names)
    n_f = len(names)
    cov = np.zeros((p, p))
    cov[:n_f, :n_f] = sol.covariance
    cov[n_f:, n_f:] = gd_cov
    x_all = np.concatenate([sol.x, extra_x])
    undetermined = np.concatenate([~np.isfinite(np.diag(sol.covariance)), np.zeros(len(extra_x), dtype=bool)])
    intervals, corr = interval_stats(all_names, x_all, np.where(np.isfinite(cov), cov, 0.0), sol.dof, undetermined)
    for j, name in enumerate(extra_names):
        half = q_extra * math.sqrt(max(gd_cov[j, j], 0.0))
        intervals[name] = (extra_x[j] - half, extra_x[j] + half)
    # A is 1-D, so is its backbone (backbone's overloads give a float for a 0-d array, hence the union).
    w_hb = w_s * np.asarray(response.backbone(fitted, A))
    w_exact = w_s * fam.ratio(A)
    w_model = w_exact if method == "exact" else w_hb
    shift = _rms(w - w_s)
    rel = _rms(w_model - w) / shift if shift > 0 else math.inf
    return BackboneFit(
        model=fitted,
        params=dict(zip(all_names, map(float, x_all))),
        intervals=intervals,
        names=all_names,
        correlation=corr,
        covariance=cov,
        residuals=sol.residuals,
        relative_rms=rel,
        dof=sol.dof,
        nfev=hb.nfev + (0 if sol is hb else sol.nfev),
        elapsed=time.perf_counter() - t_start,
        message=sol.message,
        tank=st.tank,
        method=method,
        measured=meas,
        window=(float(win[0]), float(win[1])),
        omega_model=w_model,
        omega_hb=w_hb,
        omega_exact=w_exact,
        hb_error=float(np.max(np.abs(w_hb - w_exact) / w_exact)),
        hb_params=dict(zip(names, map(float, hb.x))),
        hb_intervals=hb.intervals,
        damping=g,
        damping_se=g_se,
        damping_slope=slope,
        damping_slope_interval=(slope - slope_half, slope + slope_half),
        constant_damping=bool(abs(slope) <= slope_half),
        start_model=model0,
        alternatives=alternatives(names, hb.x, hb.residuals, hb.dof, local, np.sqrt(np.diag(hb.covariance))),
    )


def _reading_bias(
    model: BauerModel,
    *,
    kind: Literal["wave", "force"],
    top: float,
    duration: float,
    dt: float,
    omega: float,
    periods: float,
    min_snr: float,
) -> tuple[FloatArray, FloatArray]:
    """What the segments read beyond the undamped backbone on the model's own free decay: (A_j, bias_j), rad/s.

    The model (with its damping) is integrated from a turning point high enough that its first
    segment's amplitude exceeds ``top``, sampled every ``dt`` for ``duration`` (and the time to
    decay to ``top``) from a quarter period on
    (so its segments meet the period elsewhere than a record's), and read by
    :func:`measure_backbone` as the record is (its η or its force on the still tank); bias_j is
    √(ω_j² + σ_A,j²) − ω_s ν(A_j), the part of the segments' frequency the undamped backbone does
    not hold (docs/calibration.md §4, "What the segments read of a damped decay").  Sorted by A.
    """
    from scipy.integrate import solve_ivp

    from .. import dynamics
    from ..excitation import Still

    # Its first segment's centre, a quarter period and half a segment on, above ``top``: the start
    # higher by the decay over that time (σ at ``top``, the drag's part included).
    t0 = 0.5 * math.pi / model.omega
    lead = t0 + 0.5 * periods * 2 * math.pi / omega
    sigma = model.omega * (model.gamma + 4 / (3 * math.pi) * model.drag * top)
    start = min(1.03 * top * math.exp(sigma * lead), 0.85)
    fam = FreeOrbits(model, min(1.1 * start, 0.9))
    eta0 = float(fam._eta0(np.array([start]))[0])
    rhs = dynamics.make_rhs(model, Still())
    t = t0 + np.arange(int((duration + 2 * lead) / dt) + 1) * dt
    sol = solve_ivp(rhs, (0.0, float(t[-1])), [eta0, 0.0, 0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13, t_eval=t)
    y = sol.y
    if kind == "wave":
        sig = y[0]
    else:
        acc = np.array([rhs(0.0, y[:, i])[2] for i in range(y.shape[1])])
        sig = -model.mass * model.radius * acc
    meas = measure_backbone(
        sol.t,
        sig,
        omega=omega,
        kind=kind,
        periods=periods,
        mass=model.mass,
        radius=model.radius,
        min_snr=min_snr,
        decay_guess=model.gamma * model.omega,
    )
    A = meas.amplitude
    decay = meas.decay if kind == "wave" else meas.decay / (1 + 2 * fam.log_slope(A))
    bias = np.sqrt(meas.omega**2 + decay**2) - model.omega * fam.ratio(A)
    order = np.argsort(A)
    return A[order], bias[order]


def _damping_estimate(meas: MeasuredBackbone, kind: str, fam: FreeOrbits, model: BauerModel) -> dict[str, float]:
    """γ_s and δ_s the segments' decay rates imply for ``model``: the weighted fit γ_k = γ_s + r_k δ_s.

    For :func:`_reading_bias`, whose decay must follow the record's σ(A) whatever the fit frees:
    a drag the fit holds at 0 still curves the record's envelope.  Both clipped at 0; with fewer
    than three segments, γ_s alone and the model's δ_s.
    """
    A = meas.amplitude
    decay, decay_se = meas.decay, meas.decay_se
    if kind == "force":
        s_log = fam.log_slope(A)
        decay, decay_se = decay / (1 + 2 * s_log), decay_se / np.abs(1 + 2 * s_log)
    D = fam.damping_factor(A)
    g, g_se = decay / (model.omega * D), decay_se / (model.omega * D)
    drag_ratio = 4 / (3 * math.pi) * (meas.omega / model.omega) * A
    if len(g) >= 3:
        gamma, drag, _ = _damping_with_drag(g, g_se, drag_ratio)
        if drag < 0:
            gamma, drag = _damping_trend(A, g, g_se)[0], 0.0
    else:
        drag = model.drag
        gamma = _damping_trend(A, g - drag * drag_ratio, g_se)[0]
    return {"gamma": max(gamma, 0.0), "drag": max(drag, 0.0)}


def _damping_trend(A: FloatArray, g: FloatArray, g_se: FloatArray) -> tuple[float, float, float, float]:
    """Weighted mean of γ_k (variance scaled by the reduced χ² when above 1) and the slope of γ_k on A²."""
    from scipy.stats import t as student

    wts = 1.0 / g_se**2
    k = len(g)
    gamma = float(np.sum(wts * g) / np.sum(wts))
    chi2 = float(np.sum(wts * (g - gamma) ** 2)) / max(k - 1, 1)
    gamma_var = max(chi2, 1.0) / float(np.sum(wts))
    a2 = A**2 - float(np.sum(wts * A**2) / np.sum(wts))
    G = np.column_stack([np.ones(k), a2]) * np.sqrt(wts)[:, None]
    coef, *_ = np.linalg.lstsq(G, g * np.sqrt(wts), rcond=None)
    red = float(np.sum((G @ coef - g * np.sqrt(wts)) ** 2)) / max(k - 2, 1)
    cov = max(red, 1.0) * np.linalg.inv(G.T @ G)
    q = float(student.ppf(0.975, max(k - 2, 1)))
    return gamma, gamma_var, float(coef[1]), q * math.sqrt(cov[1, 1])


def _damping_with_drag(g: FloatArray, g_se: FloatArray, drag_ratio: FloatArray) -> tuple[float, float, FloatArray]:
    """Weighted fit γ_k = γ_s + r_k δ_s: (γ_s, δ_s, their 2×2 covariance, scaled by the reduced χ² when above 1)."""
    k = len(g)
    sw = 1.0 / g_se
    G = np.column_stack([np.ones(k), drag_ratio]) * sw[:, None]
    coef, *_ = np.linalg.lstsq(G, g * sw, rcond=None)
    red = float(np.sum((G @ coef - g * sw) ** 2)) / max(k - 2, 1)
    cov = max(red, 1.0) * np.linalg.inv(G.T @ G)
    return float(coef[0]), float(coef[1]), cov


def _rms(x: ArrayLike) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan
