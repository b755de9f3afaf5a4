"""Synthetic measurements from known parameters: what a test rig would record, plus noise.

They are made independently of the fits that read them: response points from
exact periodic orbits (shooting) and their exact Floquet stability, records
from the MuJoCo analog.  The sample files in ``examples/`` and the tests use them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np

from .. import _validate as v
from .. import engines, periodic, response
from .._typing import ArrayLike, FloatArray
from ..excitation import Excitation
from ..model import BauerModel
from ..periodic import ShootingError
from ..tank import Tank

if TYPE_CHECKING:
    from ..excitation import ArrayTimes
    from ..periodic import PeriodicOrbit

__all__ = ["synthetic_points", "synthetic_record", "ResonantMove", "RIG"]

#: A laboratory rig's imperfections at realistic sizes, as keyword arguments of
#: :func:`synthetic_record` (``synthetic_record(model, move, T, tank=tank, **RIG)``):
#: 500 Hz position encoders of 1 µm resolution, a 40 ms motion-to-sensor delay, a
#: load cell in steps of 1/160 N with 0.02 N of noise correlated over 20 ms, a
#: 0.05 N offset drifting by 2 mN/s, a 0.03 N structural vibration at 23 Hz, and a
#: wave probe and a centre-of-mass stream with their own offsets, drifts and noise.
RIG: dict[str, Any] = {
    "rate": 500.0,
    "encoder_step": 1e-6,
    "displacement_noise": 0.0,
    "delay": 0.04,
    "force_noise": 0.02,
    "force_step": 1.0 / 160.0,
    "force_offset": 0.05,
    "force_drift": 0.002,
    "vibration_amplitude": 0.03,
    "vibration_frequency": 23.0,
    "wave_noise": 2e-4,
    "wave_offset": 1e-3,
    "wave_drift": 2e-5,
    "cg_noise": 2e-5,
    "cg_offset": 1e-4,
    "cg_drift": 2e-6,
    "noise_correlation": 0.02,
}


def _exact_candidates(model: BauerModel, nu: float, f: float) -> list[tuple[str, PeriodicOrbit, bool]]:
    """Exact orbits started from every planar and nonplanar harmonic-balance solution: (kind, orbit, stable)."""
    out: list[tuple[str, PeriodicOrbit, bool]] = []
    pr = response.planar(model, nu, f)
    for A, B in zip(pr.A[0], pr.B[0]):
        if not np.isfinite(A):
            continue
        X = {"A": float(A), "B": float(B), "D": 0.0, "E": 0.0}
        try:
            orb = periodic.shoot(model, nu, f, periodic.state_from_amplitudes(model, nu, X), planar=True)
        except (ShootingError, ValueError, RuntimeError):
            continue
        out.append(("planar", orb, bool(np.all(np.abs(orb.multipliers) <= 1 + 1e-7))))
    # Nonplanar harmonic balance only seeds the shooting, which solves the full equations
    # (a drag included): a drag-free seed is a seed all the same.
    npr = response.nonplanar(model.replace(drag=0.0), nu, f)
    for j in range(int(npr.count[0])):
        X = npr.solution(0, j)
        try:
            orb = periodic.shoot(model, nu, f, periodic.state_from_amplitudes(model, nu, X), planar=False)
        except (ShootingError, ValueError, RuntimeError):
            continue
        if orb.amplitudes["max_zeta"] < 1e-6:
            continue  # fell back onto the plane
        out.append(("rotary", orb, bool(np.all(np.abs(orb.multipliers) <= 1 + 1e-7))))
    return out


def synthetic_points(
    model: BauerModel,
    forcing: ArrayLike,
    nu: ArrayLike,
    *,
    tank: Tank | None = None,
    noise: float = 0.03,
    seed: int = 0,
    wave: bool = True,
    frequency_jitter: float = 0.0,
    branches: Literal["rest", "all"] = "rest",
) -> dict[str, np.ndarray]:
    """Steady responses a test rig would measure, as the columns of a points file.

    At every (y0/a, ν) of the grid ``forcing`` × ``nu`` the exact periodic
    orbits near every harmonic-balance solution are found by shooting and
    judged by their exact Floquet multipliers.  The observed motion is the
    stable planar orbit of smallest amplitude (what a run from rest settles
    on), else the stable rotary one ("rotary", with its out-of-plane
    amplitude), else none ("erratic", no amplitude); with ``branches="all"``
    every stable planar orbit is a point (both branches where the response is
    bistable past a fold, as sweeps up and down in frequency find them).
    Amplitudes are first-harmonic amplitudes, multiplied by 1 + ``noise`` × N(0, 1).

    Parameters
    ----------
    model : BauerModel
        The truth.
    forcing : array (m,)
        y0/a, each > 0.
    nu : array (k,)
        Ω/ω_s, each > 0.
    tank : tank, optional
        For wall wave heights (default: K from the model's ω_s).
    noise : float
        Relative standard deviation of the amplitude noise (>= 0).
    seed : int
        Of the noise generator (``numpy.random.default_rng``).
    wave : bool
        Wall wave heights ``wave_m``/``wave_cross_m`` (True) or slosh-mass
        displacements ``mass_m``/``mass_cross_m``.
    frequency_jitter : float
        Relative standard deviation of the recorded frequency (>= 0): the orbit is
        the one at ν, ``frequency_hz`` is ν ω_s/2π × (1 + jitter × N(0, 1)) — a rig
        whose drive frequency is known only so well.
    branches : {"rest", "all"}
        Which stable planar orbits are points: the smallest (default) or every one.

    Returns
    -------
    dict of column name → array (m·k,): ``y0_m``, ``frequency_hz``, the
    amplitude columns (m; NaN where none) and ``regime``; readable by
    :func:`sloshsim.calibrate.fit_response` as it is.
    """
    forcing = v.positive_array("forcing", forcing)
    nu = v.positive_array("nu", nu)
    noise = v.nonnegative("noise", noise)
    jitter = v.nonnegative("frequency_jitter", frequency_jitter)
    v.choice("branches", branches, ("rest", "all"))
    rng = np.random.default_rng(v.integer_at_least("seed", seed, 0))
    from .. import linear

    a = model.radius
    scale = a / linear.wave_factor(model, tank) if wave else a
    cols: dict[str, list[Any]] = {"y0_m": [], "frequency_hz": [], "amp": [], "cross": [], "regime": []}
    for f in forcing:
        for n in nu:
            cands = _exact_candidates(model, float(n), float(f))
            planar = sorted(
                (math.hypot(o.amplitudes["A"], o.amplitudes["B"]), o) for k, o, s in cands if s and k == "planar"
            )
            rotary = [o for k, o, s in cands if s and k == "rotary"]
            found: list[tuple[str, dict[str, float] | None, float]]
            if planar:
                # orbits shot from different harmonic-balance seeds may be one orbit: counted once
                distinct = [p for i, p in enumerate(planar) if i == 0 or p[0] > planar[i - 1][0] * (1 + 1e-6)]
                found = [("planar", o.amplitudes, 0.0) for _, o in (distinct if branches == "all" else distinct[:1])]
            elif rotary:
                ra = rotary[0].amplitudes
                found = [("rotary", ra, math.hypot(ra["D"], ra["E"]))]
            else:
                found = [("erratic", None, math.nan)]
            for regime, got, cross in found:
                amp = math.nan if got is None else math.hypot(got["A"], got["B"])
                cols["y0_m"].append(f * a)
                # (no draw without jitter: the noise of earlier point sets stays as it was)
                shake = 1 + jitter * rng.standard_normal() if jitter > 0 else 1.0
                cols["frequency_hz"].append(n * model.omega / (2 * math.pi) * shake)
                cols["amp"].append(scale * amp * (1 + noise * rng.standard_normal()))
                cols["cross"].append(
                    scale * cross * (1 + noise * rng.standard_normal())
                    if regime == "rotary"
                    else (0.0 if regime == "planar" else math.nan)
                )
                cols["regime"].append(regime)
    kind = "wave" if wave else "mass"
    return {
        "y0_m": np.array(cols["y0_m"]),
        "frequency_hz": np.array(cols["frequency_hz"]),
        f"{kind}_m": np.array(cols["amp"]),
        f"{kind}_cross_m": np.array(cols["cross"]),
        "regime": np.array(cols["regime"], dtype=object),
    }


@dataclass(frozen=True)
class ResonantMove(Excitation):
    """A rest-to-rest shake: y_T = Y sin²(π s) sin(Ω (t − t0)), s = (t − t0)/T, for t0 <= t <= t0 + T.

    T = ``cycles`` · 2π/Ω, so displacement, velocity and acceleration are zero
    at both ends and continuous; outside the window the tank stands still.
    A few cycles near ω_s leave the liquid sloshing freely afterwards — the
    move-then-free-decay record of a test rig.

    Parameters
    ----------
    amplitude : float
        Y, m (>= 0).
    frequency : float
        Ω, rad/s (> 0).
    cycles : int
        Whole periods of the shake (>= 1).
    start : float
        t0, s (>= 0).
    """

    amplitude: float
    frequency: float
    cycles: int = 6
    start: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", v.nonnegative("amplitude", self.amplitude))
        object.__setattr__(self, "frequency", v.positive("frequency", self.frequency))
        object.__setattr__(self, "cycles", v.integer_at_least("cycles", self.cycles, 1))
        object.__setattr__(self, "start", v.nonnegative("start", self.start))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The window's ends, where the jerk jumps."""
        T = self.cycles * 2.0 * math.pi / self.frequency
        return (self.start, self.start + T)

    @property
    def duration(self) -> float:
        """T, s."""
        return self.cycles * 2 * math.pi / self.frequency

    @property
    def end(self) -> float:
        """t0 + T, s: the tank stands still from here on."""
        return self.start + self.duration

    @property
    def max_frequency(self) -> float:
        return self.frequency + 2 * math.pi / self.duration

    def _terms(
        self, t: ArrayLike
    ) -> tuple[np.ndarray, float, float, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        t = np.asarray(t, dtype=float)
        T, Om, Y = self.duration, self.frequency, self.amplitude
        inside = (t > self.start) & (t < self.end)
        s = np.where(inside, (t - self.start) / T, 0.0)
        ph = Om * (t - self.start)
        w = np.sin(np.pi * s) ** 2
        w1 = np.pi / T * np.sin(2 * np.pi * s)
        w2 = 2 * np.pi**2 / T**2 * np.cos(2 * np.pi * s)
        return inside, Y, Om, w, w1, w2, np.sin(ph), np.cos(ph)

    @staticmethod
    def _out(x: FloatArray) -> float | FloatArray:
        return float(x) if np.ndim(x) == 0 else x

    @overload
    def displacement(self, t: float) -> float: ...
    @overload
    def displacement(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def displacement(self, t: ArrayLike) -> float | FloatArray: ...
    def displacement(self, t: ArrayLike) -> float | FloatArray:
        inside, Y, Om, w, w1, w2, sn, cs = self._terms(t)
        return self._out(np.where(inside, Y * w * sn, 0.0))

    @overload
    def velocity(self, t: float) -> float: ...
    @overload
    def velocity(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def velocity(self, t: ArrayLike) -> float | FloatArray: ...
    def velocity(self, t: ArrayLike) -> float | FloatArray:
        inside, Y, Om, w, w1, w2, sn, cs = self._terms(t)
        return self._out(np.where(inside, Y * (w1 * sn + w * Om * cs), 0.0))

    @overload
    def acceleration(self, t: float) -> float: ...
    @overload
    def acceleration(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def acceleration(self, t: ArrayLike) -> float | FloatArray: ...
    def acceleration(self, t: ArrayLike) -> float | FloatArray:
        inside, Y, Om, w, w1, w2, sn, cs = self._terms(t)
        return self._out(np.where(inside, Y * (w2 * sn + 2 * w1 * Om * cs - w * Om * Om * sn), 0.0))

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "ResonantMove",
            "amplitude": self.amplitude,
            "frequency": self.frequency,
            "cycles": self.cycles,
            "start": self.start,
        }


def synthetic_record(
    model: BauerModel,
    motion: Excitation,
    duration: float,
    *,
    tank: Tank | None = None,
    rate: float = 100.0,
    displacement_noise: float = 2e-5,
    force_noise: float = 0.01,
    wave_noise: float = 2e-4,
    force_offset: float = 0.0,
    wave_offset: float = 0.0,
    rigid_mass: float | None = None,
    delay: float = 0.0,
    seed: int = 0,
    streams: Sequence[Literal["force", "wave", "cg"]] = ("force", "wave"),
    engine: Literal["mujoco", "reference"] = "mujoco",
    noise_correlation: float = 0.0,
    cg_noise: float = 2e-5,
    cg_offset: float = 0.0,
    force_drift: float = 0.0,
    wave_drift: float = 0.0,
    cg_drift: float = 0.0,
    force_step: float = 0.0,
    encoder_step: float = 0.0,
    vibration_amplitude: float = 0.0,
    vibration_frequency: float = 0.0,
) -> dict[str, FloatArray]:
    """A record a test rig would take, simulated by the MuJoCo analog, as the columns of a record file.

    Parameters
    ----------
    model : BauerModel
        The truth.
    motion : Excitation
        The tank's path y_T(t) (it must know its displacement), e.g. :class:`ResonantMove`.
    duration : float
        s (> 0); samples at 0, 1/rate, … < duration.
    tank : tank, optional
        Its nonsloshing mass m0 moves rigidly with the tank (default ``rigid_mass``)
        and its depth converts the slosh mass to a wall wave (2.7).
    rate : float
        Samples per second (> 0).
    displacement_noise, force_noise, wave_noise, cg_noise : float
        Standard deviations of the noise added to y_m (m, white), force_N (N), wave_m,
        cg_m (m) (white or correlated, ``noise_correlation``); each >= 0.
    force_offset, wave_offset, cg_offset : float
        Sensor offsets at t = 0, N and m.
    rigid_mass : float, optional
        Mass moving rigidly with the tank that the force sensor carries, kg
        (default: the tank's m0, or 0 without a tank).
    delay : float
        The sensor streams lag the motion by this, s (>= 0).
    seed : int
    streams : sequence of "force", "wave", "cg"
        The sensor streams: the force on the tank, the wall wave at θ = 0 (needs a
        tank: K), the lateral displacement of the whole liquid's centre of mass
        relative to the tank, m_s a η / (m_s + m0) (needs a tank: m0).
    engine : {"mujoco", "reference"}
        The simulator: the MuJoCo analog (default; independent of the reference
        engine that :func:`fit_record` fits with) or the reference ODE.
    noise_correlation : float
        Correlation time of the force and wave noise, s (>= 0): first-order
        autoregressive noise of the same σ, its correlation e^(−lag/τ) — a sensor's
        filter and a rig's vibration make real noise correlated over many samples.
        0 (default): white.
    force_drift, wave_drift, cg_drift : float
        Linear drift of each sensor's offset, N/s and m/s (a strain gauge warming up).
    force_step : float
        The load cell's resolution, N (>= 0): force_N is rounded to multiples of it
        (after noise, offset and drift, as an A/D converter does); 0: not quantised.
    encoder_step : float
        The position encoder's resolution, m (>= 0): y_m is rounded to multiples of it;
        0: not quantised.  The tank motion is then known only as these sampled positions.
    vibration_amplitude, vibration_frequency : float
        A structural vibration of the rig seen by the load cell: A sin(2π f t + φ), N
        (>= 0) and Hz (> 0 and below the Nyquist frequency rate/2 when A > 0), φ random.

    The model's amplitude-dependent damping (its drag δ_s, quadratic in velocity) is
    simulated as it is.  :data:`RIG` holds realistic sizes of all these effects.

    Returns
    -------
    dict with ``t_s``, ``y_m`` and ``force_N``/``wave_m``/``cg_m``; readable by
    :func:`sloshsim.calibrate.fit_record` as it is.
    """
    from .. import linear

    duration = v.positive("duration", duration)
    rate = v.positive("rate", rate)
    delay = v.nonnegative("delay", delay)
    noise_correlation = v.nonnegative("noise_correlation", noise_correlation)
    sigmas = {
        k: v.nonnegative(k, val)
        for k, val in (
            ("displacement_noise", displacement_noise),
            ("force_noise", force_noise),
            ("wave_noise", wave_noise),
            ("cg_noise", cg_noise),
        )
    }
    offsets = {
        k: v.finite(k, val)
        for k, val in (
            ("force_offset", force_offset),
            ("wave_offset", wave_offset),
            ("cg_offset", cg_offset),
            ("force_drift", force_drift),
            ("wave_drift", wave_drift),
            ("cg_drift", cg_drift),
        )
    }
    force_step = v.nonnegative("force_step", force_step)
    encoder_step = v.nonnegative("encoder_step", encoder_step)
    vibration_amplitude = v.nonnegative("vibration_amplitude", vibration_amplitude)
    if vibration_amplitude > 0:
        vibration_frequency = v.in_range("vibration_frequency", vibration_frequency, 0.0, rate / 2, closed=False)
    rng = np.random.default_rng(v.integer_at_least("seed", seed, 0))
    streams = tuple(streams)
    if not streams:
        raise ValueError("streams must name at least one of force, wave, cg (got none)")
    for s in streams:
        v.choice("streams", s, ("force", "wave", "cg"))
    if "cg" in streams and tank is None:
        raise ValueError("streams 'cg' needs the tank (its nonsloshing mass m0): pass tank=")
    m0 = (
        (tank.nonsloshing_mass(1) if tank is not None else 0.0)
        if rigid_mass is None
        else v.nonnegative("rigid_mass", rigid_mass)
    )
    t = np.arange(0.0, duration, 1.0 / rate)
    ts = np.unique(np.concatenate([t, t - delay]))
    ts = ts[(ts >= 0) & (ts <= duration)]
    run = engines.simulate(engines.check(engine), model, motion, duration, t_eval=ts, initial="rest")

    def at(values: FloatArray, times: FloatArray) -> FloatArray:
        out = np.interp(times, run.t, values)
        return np.where(times < 0, 0.0, out)

    acc = np.asarray(motion.acceleration(ts), dtype=float)
    force = run.force[:, 0] - m0 * acc
    y = np.asarray(motion.displacement(t), dtype=float) + sigmas["displacement_noise"] * rng.standard_normal(t.size)
    out = {"t_s": t, "y_m": encoder_step * np.round(y / encoder_step) if encoder_step > 0 else y}
    phi = math.exp(-1.0 / (rate * noise_correlation)) if noise_correlation > 0 else 0.0

    def noise(sigma: float) -> FloatArray:
        e = rng.standard_normal(t.size)
        if phi == 0.0:
            return sigma * e
        from scipy.signal import lfilter

        # AR(1), stationary from the first sample: y_k = φ y_(k−1) + √(1 − φ²) e_k, var y = 1
        y = lfilter([math.sqrt(1.0 - phi * phi)], [1.0, -phi], e, zi=[phi * rng.standard_normal()])[0]
        return sigma * np.asarray(y, dtype=float)

    def sensor(name: str, truth: FloatArray) -> FloatArray:
        base = at(truth, t - delay) + offsets[f"{name}_offset"] + offsets[f"{name}_drift"] * t
        return np.asarray(base + noise(sigmas[f"{name}_noise"]), dtype=float)

    if "force" in streams:
        f_meas = sensor("force", force)
        if vibration_amplitude > 0:
            phase = 2 * math.pi * rng.uniform()
            f_meas = f_meas + vibration_amplitude * np.sin(2 * math.pi * vibration_frequency * t + phase)
        out["force_N"] = force_step * np.round(f_meas / force_step) if force_step > 0 else f_meas
    if "wave" in streams:
        K = linear.wave_factor(model, tank)
        out["wave_m"] = sensor("wave", model.radius * run.eta / K)
    if "cg" in streams:
        assert tank is not None
        m_s = model.mass
        out["cg_m"] = sensor("cg", m_s * model.radius * run.eta / (m_s + tank.nonsloshing_mass(1)))
    return out
