"""A free decay read in segments: each segment's amplitude, frequency and decay rate (the backbone's measurements).

:func:`measure_backbone` fits every segment of a decaying signal (η from a wave, or the
force on the still tank) by its odd harmonics with their own decay rates, a chirp and a
changing decay rate (docs/calibration.md §4); :func:`sloshsim.calibrate.fit_backbone` fits
the model to what it returns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .. import _validate as v
from .._typing import ArrayLike, FloatArray

__all__ = ["measure_backbone", "MeasuredBackbone"]


@dataclass(frozen=True, eq=False)
class MeasuredBackbone:
    """Frequency, amplitude and decay rate of a free decay, one estimate per segment.

    Arrays (k,), one entry per segment of ``periods`` natural periods.

    Attributes
    ----------
    time : segment centres, s (record time).
    amplitude, amplitude_se : first-harmonic amplitude of η = y_s/a at the centre, and its standard error.
    omega, omega_se : instantaneous circular frequency of η, rad/s (from a force, with the drift
        of its phase lead under drag added back); that of a damped motion, ω_d.
    decay, decay_se : envelope decay rate σ (amplitude ∝ e^(−σt)), 1/s.
    signal : "wave" or "force", what was read.
    method : str, how (for reports).
    """

    time: FloatArray
    amplitude: FloatArray
    amplitude_se: FloatArray
    omega: FloatArray
    omega_se: FloatArray
    decay: FloatArray
    decay_se: FloatArray
    signal: str
    method: str

    def __len__(self) -> int:
        return len(self.time)


_METHOD = (
    "sliding damped-sine fits: in consecutive, non-overlapping segments of {periods:g} natural periods "
    "the signal is fitted by c + sum over k = 1, 3, 5 (a force: 1, 3, ..., 9) of exp(-k (s u + s' u^2/2) - d_k u) "
    "(a_k cos k phi + b_k sin k phi), phi = w u + w' u^2/2, u = t - t_c, d_1 = 0 and d_k free where "
    "harmonic k is at least 10 standard errors, else 0 (Levenberg-Marquardt, started from the previous segment); "
    "w is the instantaneous "
    "frequency, sqrt(a_1^2 + b_1^2) the first-harmonic amplitude at the centre t_c and s the local decay rate, "
    "each with its standard error from the local fit"
)


#: Odd harmonics in the local model of a segment of a wave (the motion is odd in η: no even ones).
_HARMONICS = (1, 3, 5)
#: Those of a force: ∝ η̈, it carries the k-th harmonic k² times stronger than η (docs/calibration.md §4).
_FORCE_HARMONICS = (1, 3, 5, 7, 9)
#: A harmonic's decay rate is freed when its amplitude is at least this many standard errors.
_FREE_RATE_SNR = 10.0


def _segment_fit(
    t: FloatArray,
    y: FloatArray,
    tc: float,
    w0: float,
    s0: float,
    harmonics: Sequence[int] = _HARMONICS,
    free_rates: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Damped-sine fit of one segment with its odd harmonics; (params, standard errors, covariance) or None.

    Model: c + Σ_k e^(−(kσ + Δ_k)τ − ½kκτ²) (a_k cos k(ωτ + ½χτ²) + b_k sin k(ωτ + ½χτ²)),
    k in ``harmonics``, τ = t − t_c, Δ_1 = 0.  The harmonics are the motion's own: left
    out, they leak into the first harmonic of a segment that is not a whole number
    of periods, and a force, ∝ η̈, carries the k-th k² times stronger than η.
    χ = ω̇ and κ = σ̇ are the segment's chirp and the change of its decay rate: under drag σ
    falls with the amplitude, and a fixed σ and ω left the curved envelope and the chirp to
    bias ω by up to 5e-4 of itself, by how the segment met the period.

    The model is fitted first with Δ_k = 0 (a harmonic ∝ A^k decays k times as fast), then, with
    ``free_rates`` (default), again with Δ_k free for each harmonic k > 1 whose amplitude is at
    least :data:`_FREE_RATE_SNR` standard errors.  The harmonics do not decay at exactly kσ: A_k is
    not exactly ∝ A^k, and the k-th harmonic of a force, k²ω²A_k, decays at about
    (k + 2 d ln ω/d ln A) σ_A where its first decays at σ_R = (1 + 2 d ln ω/d ln A) σ_A.  Tied to kσ,
    a strong third harmonic (17 % of the first in a force at A = 0.32) pulls σ off the first
    harmonic's; freed, σ is the first harmonic's own.
    Harmonics at or above 0.9 of the Nyquist frequency (from the sample spacing and ``w0``) are left out.
    Params (ω, σ, χ, κ, a1, b1, a3, b3, …, c), the Δ_k not among them.
    """
    from scipy.optimize import least_squares

    tt = t - tc
    if len(t) > 1:
        nyquist = math.pi / float(np.median(np.diff(t)))
        harmonics = [k for k in harmonics if k == 1 or k * w0 < 0.9 * nyquist]
    ks = np.array(harmonics, dtype=float)
    nh = len(ks)
    ku = np.outer(tt, ks)
    ku2 = 0.5 * np.outer(tt * tt, ks)

    def run(free: Sequence[int], x0: FloatArray | None) -> tuple[Any, FloatArray, FloatArray] | None:
        """Fit with Δ_j free for the harmonic indices ``free``; (result, params, covariance) or None."""
        nd = len(free)
        o = 4 + nd

        def parts(p: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
            w, s, chi, kap = p[0], p[1], p[2], p[3]
            ex = ku * s + ku2 * kap
            for i, j in enumerate(free):
                ex[:, j] += tt * p[4 + i]
            return np.exp(-ex), np.cos(ku * w + ku2 * chi), np.sin(ku * w + ku2 * chi)

        def basis(p: FloatArray) -> FloatArray:
            e, c, sn = parts(p)
            cols = []
            for j in range(nh):
                cols += [e[:, j] * c[:, j], e[:, j] * sn[:, j]]
            return np.column_stack(cols + [np.ones_like(tt)])

        def fun(p: FloatArray) -> FloatArray:
            return basis(p) @ p[o:] - y

        def jac(p: FloatArray) -> FloatArray:
            e, c, sn = parts(p)
            a, b = p[o:-1:2], p[o + 1 : -1 : 2]
            osc = e * (a * c + b * sn)
            quad = e * (-a * sn + b * c)
            cols = [
                np.sum(ku * quad, axis=1),
                -np.sum(ku * osc, axis=1),
                np.sum(ku2 * quad, axis=1),
                -np.sum(ku2 * osc, axis=1),
            ]
            cols += [-tt * osc[:, j] for j in free]
            return np.column_stack(cols + [basis(p)])

        if x0 is None:
            nl0 = np.array([w0, s0, 0.0, 0.0])
            coef, *_ = np.linalg.lstsq(basis(nl0), y, rcond=None)
            x0 = np.concatenate([nl0, coef])
        res = least_squares(fun, x0, jac=jac, method="lm", xtol=1e-12, ftol=1e-12)
        if not res.success:
            return None
        dof = len(t) - len(res.x)
        if dof <= 0:
            return None
        J = res.jac
        if not isinstance(J, np.ndarray):  # "lm" with a Jacobian function returns it as an array
            raise TypeError(f"least_squares returned a {type(J).__name__} Jacobian, not an array")
        try:
            cov = float(res.fun @ res.fun) / dof * np.linalg.inv(J.T @ J)
        except np.linalg.LinAlgError:
            return None
        # Back to the layout without the Δ_k.
        keep = np.r_[0:4, o : len(res.x)]
        return res, res.x[keep], cov[np.ix_(keep, keep)]

    tied = run((), None)
    if tied is None or not free_rates:
        return None if tied is None else (tied[1], np.sqrt(np.maximum(np.diag(tied[2]), 0.0)), tied[2])
    x, cov = tied[1], tied[2]
    free = []
    for j in range(1, nh):
        i = 4 + 2 * j
        amp = math.hypot(x[i], x[i + 1])
        g = np.array([x[i], x[i + 1]]) / amp if amp > 0 else np.zeros(2)
        amp_se = math.sqrt(max(float(g @ cov[i : i + 2, i : i + 2] @ g), 0.0))
        if amp > _FREE_RATE_SNR * amp_se:
            free.append(j)
    if free:
        freed = run(free, np.concatenate([x[:4], np.zeros(len(free)), x[4:]]))
        if freed is not None:
            x, cov = freed[1], freed[2]
    return x, np.sqrt(np.maximum(np.diag(cov), 0.0)), cov


def measure_backbone(
    t: ArrayLike,
    signal: ArrayLike,
    *,
    omega: float,
    kind: Literal["wave", "force"],
    periods: float = 3.0,
    eta_per_unit: float = 1.0,
    mass: float | None = None,
    radius: float | None = None,
    min_snr: float = 20.0,
    decay_guess: float = 0.0,
) -> MeasuredBackbone:
    """Frequency, amplitude and decay of a free decay by sliding damped-sine fits.

    Parameters
    ----------
    t, signal : arrays (n,)
        Times (s) inside the free decay and the wave (m) or force (N) there.
    omega : float
        Nominal ω_s, rad/s: sets the segment length and the first guess.
    kind : {"wave", "force"}
        A wall wave w = (a/K) η, or the force F = −m_s a η̈ of the slosh mass on the still tank.
    periods : float
        Segment length in natural periods (>= 1.5).
    eta_per_unit : float
        For a wave: K/a, η per metre of wall wave.
    mass, radius : float, optional
        For a force (required then): m_s (kg) and a (m).
    min_snr : float
        A segment counts only if its amplitude is at least this many standard errors.
    decay_guess : float
        First guess of the decay rate, 1/s.

    Returns
    -------
    MeasuredBackbone

    Notes
    -----
    Why not the Hilbert transform: its instantaneous frequency is the derivative of
    a phase that carries the noise (so it needs heavy smoothing, which blurs the
    amplitude dependence), and the band-pass it needs rings at the ends of the
    record, spoiling the largest amplitudes, which carry the nonlinearity.  A local
    fit has no end effects, averages the noise over its segment, returns the decay
    rate without differentiating an envelope, and gives each estimate a standard
    error from its own residuals — the weights of the backbone fit.
    """
    v.choice("kind", kind, ("wave", "force"))
    omega = v.positive("omega", omega)
    periods = v.in_range("periods", periods, 1.5, 100.0)
    force_per_eta = math.nan  # m_s a, N per unit η̈ (a force F = −m_s a η̈)
    if kind == "force":
        if mass is None or radius is None:
            raise ValueError("kind 'force' needs mass and radius (m_s in kg, a in m) to read η off the force")
        force_per_eta = mass * radius
    t = np.asarray(t, dtype=float)
    y = np.asarray(signal, dtype=float)
    L = periods * 2 * math.pi / omega
    harmonics = _HARMONICS if kind == "wave" else _FORCE_HARMONICS
    out: dict[str, list[float]] = {k: [] for k in ("time", "A", "A_se", "w", "w_se", "s", "s_se")}
    w, s = omega, decay_guess
    t0 = t[0]
    while t0 + L <= t[-1] + 1e-12:
        sel = (t >= t0) & (t < t0 + L)
        t0 += L
        if np.sum(sel) < 12:
            continue
        ts, ys = t[sel], y[sel]
        tc = 0.5 * (ts[0] + ts[-1])
        fit = _segment_fit(ts, ys, tc, w, s, harmonics)
        if fit is None:
            continue
        p, se, cov = fit
        wk, sk, a, b = p[0], p[1], p[4], p[5]
        R = math.hypot(a, b)
        # Standard error of R = |(a, b)| from the (a, b) block of the covariance.
        g = np.array([a, b]) / R if R > 0 else np.zeros(2)
        R_se = math.sqrt(max(float(g @ cov[4:6, 4:6] @ g), 0.0))
        if not (R > min_snr * R_se and wk > 0.5 * omega and wk < 2.0 * omega):
            continue
        if kind == "wave":
            A, A_se = R * eta_per_unit, R_se * eta_per_unit
        else:
            # F = −m_s a η̈ and η̈ of A e^(−σt) cos ωt has amplitude A (ω² + σ²).
            f = force_per_eta * (wk * wk + sk * sk)
            A, A_se = R / f, R_se / f
        for key, val in (
            ("time", tc),
            ("A", A),
            ("A_se", A_se),
            ("w", wk),
            ("w_se", se[0]),
            ("s", sk),
            ("s_se", se[1]),
        ):
            out[key].append(val)
        w, s = wk, sk
    arr = {k: np.array(val, dtype=float) for k, val in out.items()}
    if kind == "force":
        arr["w"] = arr["w"] + _force_phase_drift(arr["A"], arr["w"], arr["s"], arr["s_se"])
    return MeasuredBackbone(
        time=arr["time"],
        amplitude=arr["A"],
        amplitude_se=arr["A_se"],
        omega=arr["w"],
        omega_se=arr["w_se"],
        decay=arr["s"],
        decay_se=arr["s_se"],
        signal=kind,
        method=_METHOD.format(periods=periods),
    )


def _force_phase_drift(A: FloatArray, w: FloatArray, s: FloatArray, s_se: FloatArray) -> FloatArray:
    """What the force's frequency lacks of η's where the decay rate changes along the decay, rad/s.

    η = A cos φ decaying at σ = −Ȧ/A gives F ∝ −η̈ = A√(…) cos(φ + ψ), the phase lead
    ψ = atan2(2σω, ω² − σ²) ≈ 2σ/ω.  Constant σ (linear damping) keeps ψ constant, but
    under drag σ falls with the amplitude, so the force's instantaneous frequency is
    φ̇ + ψ̇, ψ̇ = ψ′(A) Ȧ = −ψ′(A) σ A, below η's.  ψ(A) is a weighted polynomial (degree
    up to 2) through the segments' ψ_k; the return is −ψ̇ at each segment.
    """
    k = len(A)
    deg = min(2, k - 2)
    if deg < 1:
        return np.zeros(k)
    psi = np.arctan2(2 * s * w, w * w - s * s)
    psi_se = np.maximum(2 * s_se / w, 1e-300)
    coef = np.polynomial.polynomial.polyfit(A, psi, deg, w=1.0 / psi_se)
    dpsi_dA = np.polynomial.polynomial.polyval(A, np.polynomial.polynomial.polyder(coef))
    return np.asarray(dpsi_dA * s * A, dtype=float)


def _dominant_frequency(t: FloatArray, y: FloatArray, near: float) -> float:
    """The circular frequency of the largest spectral peak of ``y`` within a factor 2 of ``near``, rad/s.

    A Hann-windowed FFT, zero-padded 8 times, its peak refined by a parabola through
    the three largest bins of the log amplitude; ``near`` where none is found.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if len(t) < 16:
        return near
    dt = float(np.median(np.diff(t)))
    y = (y - y.mean()) * np.hanning(len(y))
    nfft = 8 * int(2 ** math.ceil(math.log2(len(y))))
    spec = np.abs(np.fft.rfft(y, nfft))
    w = 2 * math.pi * np.fft.rfftfreq(nfft, dt)
    band = np.flatnonzero((w > 0.5 * near) & (w < 2.0 * near))
    if band.size < 3:
        return near
    k = int(band[np.argmax(spec[band])])
    if 0 < k < len(spec) - 1 and np.all(spec[k - 1 : k + 2] > 0):
        a, b, c = np.log(spec[k - 1 : k + 2])
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
        return float(w[k] + shift * (w[1] - w[0]))
    return float(w[k])
