"""Linear potential-flow properties of a flat-bottomed circular cylindrical tank.

The formulas are those of MODEL.md §6 (Bauer 1966, eqs. 2.1–2.7): natural
frequencies, modal slosh masses and their heights, the nonsloshing mass, the
pendulum-analog lengths, and the conversion between the wave amplitude at the
wall and the displacement of the first slosh mass; and, for the total liquid
system of §2.1.4, the pitch inertias from the potential flow of the liquid in a
pitching cylinder (derivation in ``docs/total_system.md``): the rigid-lid
(Stokes–Zhukovsky) inertia, the nonsloshing mass's moment of inertia I0 and the
sphere's inertia I_s.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, TypeAlias, overload

import numpy as np
import numpy.typing as npt
from scipy import special

from . import _validate as v
from ._typing import FloatArray

__all__ = ["CylindricalTank", "bessel_roots", "SERIES_TERMS"]

#: A mode number n (1-based) of the tanks' mode-dependent quantities: they return a float.
ModeNumber: TypeAlias = int | np.integer[Any]
#: Mode numbers (a sequence or an integer array): the quantities return an array of that shape.
ModeNumbers: TypeAlias = Sequence[int] | npt.NDArray[np.integer[Any]]
#: An array of real numbers (lengths, frequencies) that a tank method takes element-wise.
RealArray: TypeAlias = Sequence[float] | npt.NDArray[np.floating[Any] | np.integer[Any]]

#: Terms of the modal series summed for the pitch inertias (the terms fall as
#: ε_n⁻⁵, the tail after SERIES_TERMS terms is below 1e-12 of the sum).
SERIES_TERMS = 400


def _scalar_or_array(out: FloatArray) -> float | FloatArray:
    return float(out) if out.ndim == 0 else out


@functools.lru_cache(maxsize=8)
def _roots(n_modes: int) -> FloatArray:
    out = special.jnp_zeros(1, n_modes)
    out.setflags(write=False)
    return out


def bessel_roots(n_modes: int) -> FloatArray:
    """The first ``n_modes`` roots ε_n of J1'(ε) = 0 (1.841184, 5.331443, …)."""
    return _roots(v.integer_at_least("n_modes", n_modes, 1)).copy()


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

    def __post_init__(self) -> None:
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

    @property
    def cg_height(self) -> float:
        """Height of the quiescent liquid's centre of gravity above the bottom, h/2, m."""
        return self.fill_height / 2.0

    @property
    def frozen_inertia(self) -> float:
        """m (a²/4 + h²/12), kg m²: the frozen liquid's moment of inertia about a
        transverse axis through its centre of gravity."""
        a, h = self.radius, self.fill_height
        return self.liquid_mass * (a * a / 4.0 + h * h / 12.0)

    @property
    def polar_inertia(self) -> float:
        """m a²/2, kg m²: the frozen liquid's moment of inertia about the tank axis.

        Inviscid liquid in an axisymmetric tank does not follow a roll about the
        axis at all; the model gives this inertia to the sphere, so that a large
        sphere damping locks it to the tank as a viscous liquid would be.
        """
        return 0.5 * self.liquid_mass * self.radius**2

    @cached_property
    def lid_inertia(self) -> float:
        """I_lid, kg m²: the liquid's pitch inertia about its c.g. in potential flow
        with the free surface held flat (a rigid lid moving with the tank).

        The Stokes–Zhukovsky potential of a cylinder pitching about the c.g.
        gives (docs/total_system.md)

            I_lid = ρπ [a²h³/12 − ¾ a⁴h + 16 a⁵ Σ_n tanh(ε_n h/2a) / (ε_n³ (ε_n² − 1))].

        Linear potential theory of the free-surface problem then splits it as
        I_lid = I0 + m0 H0² + Σ_n m_n H_n² (all modes): the inertia the mechanical
        model carries with the tank.  It is below :attr:`frozen_inertia`
        (Kelvin's minimum-energy theorem); the difference is :attr:`sphere_inertia`.
        """
        a, h = self.radius, self.fill_height
        eps = bessel_roots(SERIES_TERMS)
        series = float(np.sum(np.tanh(eps * h / (2.0 * a)) / (eps**3 * (eps**2 - 1.0))))
        return float(self.density * np.pi * (a * a * h**3 / 12.0 - 0.75 * a**4 * h + 16.0 * a**5 * series))

    @property
    def sphere_inertia(self) -> float:
        """I_s = frozen_inertia − lid_inertia, kg m²: the pitch inertia of the liquid
        that does not follow the tank in potential flow (the paper's sphere).

        Locked to the tank (a large sphere damping c_s, as viscosity would), it
        restores the frozen liquid's inertia about its c.g.:
        I0 + m0 H0² + Σ m_n H_n² + I_s = m (a²/4 + h²/12).  It does not depend on
        the number of modes.
        """
        return self.frozen_inertia - self.lid_inertia

    def rigid_inertia(self, n_modes: int = 1) -> float:
        """I0, kg m²: the nonsloshing mass's moment of inertia about the pitch axis
        through its own centre (at height H0), for a model of ``n_modes`` modes.

        I0 = I_lid − m0 H0² − Σ_{n ≤ n_modes} m_n H_n²: the modes left out move
        rigidly with the tank, so their share of the rigid-lid inertia stays
        with m0 (docs/total_system.md).
        """
        n = np.arange(1, v.integer_at_least("n_modes", n_modes, 1) + 1)
        m0 = self.nonsloshing_mass(n_modes)
        h0 = self.nonsloshing_height(n_modes)
        return float(self.lid_inertia - m0 * h0 * h0 - np.sum(self.slosh_mass(n) * self.slosh_height(n) ** 2))

    # -- modes --------------------------------------------------------------------
    @staticmethod
    def _mode_index(n: ModeNumber | ModeNumbers) -> npt.NDArray[np.integer[Any]]:
        arr = np.asarray(n)
        if arr.ndim == 0:
            return np.asarray(v.integer_at_least("n", arr.item(), 1))
        if arr.size == 0 or not np.issubdtype(arr.dtype, np.integer) or np.any(arr < 1):
            raise ValueError(f"n must be integers >= 1 (got {n!r})")
        return arr

    @overload
    def epsilon(self, n: ModeNumber = 1) -> float: ...
    @overload
    def epsilon(self, n: ModeNumbers) -> FloatArray: ...
    def epsilon(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """ε_n, the n-th root of J1'(ε) = 0."""
        idx = self._mode_index(n)
        roots = bessel_roots(int(np.max(idx)))
        out = roots[idx - 1]
        return _scalar_or_array(out)

    def _tanh(self, n: ModeNumber | ModeNumbers) -> FloatArray:
        return np.tanh(np.asarray(self.epsilon(n)) * self.depth_ratio)

    @overload
    def omega(self, n: ModeNumber = 1) -> float: ...
    @overload
    def omega(self, n: ModeNumbers) -> FloatArray: ...
    def omega(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """Natural circular frequency ω_n = sqrt((g/a) ε_n tanh(ε_n h/a)), rad/s."""
        eps = np.asarray(self.epsilon(n))
        out = np.sqrt(self.gravity / self.radius * eps * np.tanh(eps * self.depth_ratio))
        return _scalar_or_array(out)

    @overload
    def frequency_hz(self, n: ModeNumber = 1) -> float: ...
    @overload
    def frequency_hz(self, n: ModeNumbers) -> FloatArray: ...
    def frequency_hz(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """Natural frequency ω_n / 2π, Hz."""
        return self.omega(n) / (2.0 * np.pi)

    @overload
    def period(self, n: ModeNumber = 1) -> float: ...
    @overload
    def period(self, n: ModeNumbers) -> FloatArray: ...
    def period(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """Natural period 2π / ω_n, s."""
        return 2.0 * np.pi / self.omega(n)

    @overload
    def mass_ratio(self, n: ModeNumber = 1) -> float: ...
    @overload
    def mass_ratio(self, n: ModeNumbers) -> FloatArray: ...
    def mass_ratio(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """m_n / m = 2 tanh(ε_n h/a) / (ε_n (h/a) (ε_n² − 1))   (eq. 2.6)."""
        eps = np.asarray(self.epsilon(n))
        out = 2.0 * np.tanh(eps * self.depth_ratio) / (eps * self.depth_ratio * (eps**2 - 1.0))
        return _scalar_or_array(out)

    @overload
    def slosh_mass(self, n: ModeNumber = 1) -> float: ...
    @overload
    def slosh_mass(self, n: ModeNumbers) -> FloatArray: ...
    def slosh_mass(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """m_n, kg."""
        return self.mass_ratio(n) * self.liquid_mass

    @overload
    def slosh_height(self, n: ModeNumber = 1) -> float: ...
    @overload
    def slosh_height(self, n: ModeNumbers) -> FloatArray: ...
    def slosh_height(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """H_n = h/2 − (2a/ε_n) tanh(ε_n h/2a), m above the quiescent liquid's c.g."""
        eps = np.asarray(self.epsilon(n))
        out = self.fill_height / 2.0 - 2.0 * self.radius / eps * np.tanh(eps * self.depth_ratio / 2.0)
        return _scalar_or_array(out)

    @overload
    def pendulum_length(self, n: ModeNumber = 1) -> float: ...
    @overload
    def pendulum_length(self, n: ModeNumbers) -> FloatArray: ...
    def pendulum_length(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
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

    @overload
    def mode_paraboloid_parameter(self, n: ModeNumber = 1) -> float: ...
    @overload
    def mode_paraboloid_parameter(self, n: ModeNumbers) -> FloatArray: ...
    def mode_paraboloid_parameter(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """C_n = ε_n tanh(ε_n h/a), for which g C_n / a = ω_n²: the default
        paraboloid parameter of mode n (``paraboloid_parameter`` is mode 1's)."""
        eps = np.asarray(self.epsilon(n))
        return _scalar_or_array(eps * np.tanh(eps * self.depth_ratio))

    @cached_property
    def wave_factor(self) -> float:
        """K in r_s = K x̄_w: (ε1² − 1) / (2 ε1 tanh(ε1 h/a))   (eq. 2.7)."""
        eps = self.epsilon(1)
        return float((eps**2 - 1.0) / (2.0 * eps * np.tanh(eps * self.depth_ratio)))

    @overload
    def mode_wave_factor(self, n: ModeNumber = 1) -> float: ...
    @overload
    def mode_wave_factor(self, n: ModeNumbers) -> FloatArray: ...
    def mode_wave_factor(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """K_n = (ε_n² − 1) / (2 ε_n tanh(ε_n h/a)): slosh-mass displacement of mode n per
        wall wave amplitude of its surface (eq. 2.7 for any mode; K_1 = ``wave_factor``)."""
        eps = np.asarray(self.epsilon(n))
        return _scalar_or_array((eps**2 - 1.0) / (2.0 * eps * np.tanh(eps * self.depth_ratio)))

    @overload
    def wave_to_displacement(self, wave_height: float) -> float: ...
    @overload
    def wave_to_displacement(self, wave_height: RealArray) -> FloatArray: ...
    def wave_to_displacement(self, wave_height: float | RealArray) -> float | FloatArray:
        """Slosh-mass radial displacement r_s (m) for a wall wave amplitude x̄_w (m)."""
        return _scalar_or_array(np.asarray(wave_height, dtype=float) * self.wave_factor)

    @overload
    def displacement_to_wave(self, displacement: float) -> float: ...
    @overload
    def displacement_to_wave(self, displacement: RealArray) -> FloatArray: ...
    def displacement_to_wave(self, displacement: float | RealArray) -> float | FloatArray:
        """Wall wave amplitude x̄_w (m) for a slosh-mass radial displacement r_s (m)."""
        return _scalar_or_array(np.asarray(displacement, dtype=float) / self.wave_factor)

    @overload
    def wall_wave_amplitude(self, amplitude: float, frequency: float, n_modes: int = 1) -> float: ...
    @overload
    def wall_wave_amplitude(self, amplitude: float, frequency: RealArray, n_modes: int = 1) -> FloatArray: ...
    def wall_wave_amplitude(
        self, amplitude: float, frequency: float | RealArray, n_modes: int = 1
    ) -> float | FloatArray:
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
