"""Linear potential-flow properties of a flat-bottomed circular cylindrical tank.

The formulas are those of MODEL.md §6 (Bauer 1966, eqs. 2.1–2.7): natural
frequencies, modal slosh masses and their heights, the nonsloshing mass, the
pendulum-analog lengths, and the conversion between the wave amplitude at the
wall and the displacement of the first slosh mass.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import special

from . import _validate as v

__all__ = ["CylindricalTank", "bessel_roots"]


def _scalar_or_array(out: np.ndarray):
    return float(out) if out.ndim == 0 else out


def bessel_roots(n_modes: int) -> np.ndarray:
    """The first ``n_modes`` roots ε_n of J1'(ε) = 0 (1.841184, 5.331443, …)."""
    n_modes = v.integer_at_least("n_modes", n_modes, 1)
    return special.jnp_zeros(1, n_modes)


@dataclass(frozen=True)
class CylindricalTank:
    """A flat-bottomed circular cylinder partly filled with liquid (SI units).

    Parameters
    ----------
    radius : float
        Tank radius a, m (> 0).
    fill_height : float
        Quiescent liquid depth h, m (> 0).
    density : float, optional
        Liquid density ρ, kg/m³ (> 0); water by default.
    gravity : float, optional
        Longitudinal acceleration g (gravity in a lab), m/s² (> 0).

    Mode-dependent quantities take the mode number ``n`` (1-based; an int or an
    integer array) and are vectorized over it.
    """

    radius: float
    fill_height: float
    density: float = 1000.0
    gravity: float = 9.81

    def __post_init__(self):
        for name in ("radius", "fill_height", "density", "gravity"):
            object.__setattr__(self, name, v.positive(name, getattr(self, name)))

    # -- whole liquid ---------------------------------------------------------
    @property
    def depth_ratio(self) -> float:
        """h/a."""
        return self.fill_height / self.radius

    @property
    def liquid_mass(self) -> float:
        """m = ρ π a² h, kg."""
        return self.density * np.pi * self.radius**2 * self.fill_height

    # -- modes --------------------------------------------------------------------
    @staticmethod
    def _mode_index(n) -> np.ndarray:
        arr = np.asarray(n)
        if arr.ndim == 0:
            return np.asarray(v.integer_at_least("n", arr.item(), 1))
        if arr.size == 0 or not np.issubdtype(arr.dtype, np.integer) or np.any(arr < 1):
            raise ValueError(f"n must be integers >= 1 (got {n!r})")
        return arr

    def epsilon(self, n=1):
        """ε_n, the n-th root of J1'(ε) = 0."""
        idx = self._mode_index(n)
        roots = bessel_roots(int(np.max(idx)))
        out = roots[idx - 1]
        return _scalar_or_array(out)

    def _tanh(self, n):
        return np.tanh(np.asarray(self.epsilon(n)) * self.depth_ratio)

    def omega(self, n=1):
        """Natural circular frequency ω_n = sqrt((g/a) ε_n tanh(ε_n h/a)), rad/s."""
        eps = np.asarray(self.epsilon(n))
        out = np.sqrt(self.gravity / self.radius * eps * np.tanh(eps * self.depth_ratio))
        return _scalar_or_array(out)

    def frequency_hz(self, n=1):
        """Natural frequency ω_n / 2π, Hz."""
        return self.omega(n) / (2.0 * np.pi)

    def period(self, n=1):
        """Natural period 2π / ω_n, s."""
        return 2.0 * np.pi / self.omega(n)

    def mass_ratio(self, n=1):
        """m_n / m = 2 tanh(ε_n h/a) / (ε_n (h/a) (ε_n² − 1))   (eq. 2.6)."""
        eps = np.asarray(self.epsilon(n))
        out = 2.0 * np.tanh(eps * self.depth_ratio) / (eps * self.depth_ratio * (eps**2 - 1.0))
        return _scalar_or_array(out)

    def slosh_mass(self, n=1):
        """m_n, kg."""
        return self.mass_ratio(n) * self.liquid_mass

    def slosh_height(self, n=1):
        """H_n = h/2 − (2a/ε_n) tanh(ε_n h/2a), m above the quiescent liquid's c.g."""
        eps = np.asarray(self.epsilon(n))
        out = self.fill_height / 2.0 - 2.0 * self.radius / eps * np.tanh(eps * self.depth_ratio / 2.0)
        return _scalar_or_array(out)

    def pendulum_length(self, n=1):
        """Pendulum-analog length L_n = g / ω_n², m."""
        return self.gravity / self.omega(n) ** 2

    def nonsloshing_mass(self, n_modes: int = 1) -> float:
        """m0 = m − Σ_{n ≤ n_modes} m_n, kg (eq. 2.23)."""
        n = np.arange(1, v.integer_at_least("n_modes", n_modes, 1) + 1)
        return self.liquid_mass - float(np.sum(self.slosh_mass(n)))

    def nonsloshing_height(self, n_modes: int = 1) -> float:
        """H0 with m0 H0 + Σ m_n H_n = 0, m above the quiescent c.g. (negative: below)."""
        n = np.arange(1, v.integer_at_least("n_modes", n_modes, 1) + 1)
        moment = float(np.sum(self.slosh_mass(n) * self.slosh_height(n)))
        return -moment / self.nonsloshing_mass(n_modes)

    # -- Bauer's model parameters ----------------------------------------------
    @cached_property
    def paraboloid_parameter(self) -> float:
        """Default C_s = ε1 tanh(ε1 h/a), for which g C_s / a = ω1²."""
        eps = self.epsilon(1)
        return float(eps * np.tanh(eps * self.depth_ratio))

    @cached_property
    def wave_factor(self) -> float:
        """K in r_s = K x̄_w: (ε1² − 1) / (2 ε1 tanh(ε1 h/a))   (eq. 2.7)."""
        eps = self.epsilon(1)
        return float((eps**2 - 1.0) / (2.0 * eps * np.tanh(eps * self.depth_ratio)))

    def wave_to_displacement(self, wave_height):
        """Slosh-mass radial displacement r_s (m) for a wall wave amplitude x̄_w (m)."""
        return _scalar_or_array(np.asarray(wave_height, dtype=float) * self.wave_factor)

    def displacement_to_wave(self, displacement):
        """Wall wave amplitude x̄_w (m) for a slosh-mass radial displacement r_s (m)."""
        return _scalar_or_array(np.asarray(displacement, dtype=float) / self.wave_factor)

    def wall_wave_amplitude(self, amplitude, frequency, n_modes: int = 1):
        """Linear-theory wall wave amplitude x̄_w at θ = 0 for y_T = y0 cos Ωt (eq. 2.1), m.

        ``frequency`` is Ω in rad/s (scalar or array); the series is summed over
        ``n_modes`` modes.  Positive: in phase with the tank displacement.
        """
        y0 = v.nonnegative("amplitude", amplitude)
        Om = np.asarray(frequency, dtype=float)
        if np.any(~np.isfinite(Om)) or np.any(Om <= 0):
            raise ValueError(f"frequency must be finite and > 0 rad/s (got {frequency!r})")
        n = np.arange(1, v.integer_at_least("n_modes", n_modes, 1) + 1)
        eps = np.asarray(self.epsilon(n))
        om = np.asarray(self.omega(n))
        nu2 = (Om[..., None] / om) ** 2
        terms = 1.0 / ((eps**2 - 1.0) * (1.0 - nu2))
        out = 2.0 * Om**2 * y0 / (self.gravity / self.radius) * np.sum(terms, axis=-1)
        return _scalar_or_array(out)
