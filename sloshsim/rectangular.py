"""The rectangular tank forced along its length: two-dimensional sloshing.

:class:`RectangularTank` is a :class:`sloshsim.Tank` for a box of length L along
the motion, breadth B across it and liquid depth h, forced along L.  The
liquid's motion is two-dimensional (the x–z plane of the forcing); its
antisymmetric modes n = 1, 2, … are those of standard linear potential theory
(Abramson, NASA SP-106, 1966, ch. 6 and 7; Ibrahim, *Liquid Sloshing Dynamics*,
2005, §1.3 and ch. 7, the Graham–Rodriguez mechanical model).  With the tank
spanning −L/2 ≤ x ≤ L/2, −h ≤ z ≤ 0 (z = 0 the quiescent surface) and
k_n = (2n−1)π/L, mode n has the potential ∝ cosh k_n(z+h) sin k_n x and

* ω_n² = g k_n tanh(k_n h);
* m_n / m = 8 tanh(k_n h) / ((2n−1)³ π³ h/L)   (Σ_n m_n/m → 1 as h/L → 0);
* H_n = h/2 − (2/k_n) tanh(k_n h/2) above the quiescent liquid's c.g.: the
  wall and bottom pressures of the mode give the moment about the bottom over
  the force M/F = h − (cosh k_n h − 2)/(k_n sinh k_n h) (Housner's height
  "including the bottom pressure"); the mechanical model's moment is that of
  the spring force at H_n plus the slosh mass's weight m_n g x_n, so
  M/F = h_n + g/ω_n², whence h_n = h − (2/k_n) tanh(k_n h/2) above the bottom
  (the cylinder's form, docs/model.md §6, with ε_n/a → k_n).

The nonsloshing mass and its height follow from the base as for every tank
(m0 = m − Σ m_n, m0 H0 + Σ m_n H_n = 0).

Bauer's model is scaled by the half-length a = L/2 (:attr:`radius`): the slosh
mass's nondimensional displacement is q = x_s/(L/2), and its paraboloid
parameter C_n = a ω_n²/g = ((2n−1)π/2) tanh(k_n h).

Wave factor (slosh-mass displacement per wall elevation).  Mode n's surface is
ζ(x') = ζ_w cos k_n x', x' = x + L/2 the distance from the wall at x = −L/2,
where it has the elevation ζ_w.  The liquid's centre of mass moves only by the
change of the region it fills, to first order
m X = ρB ∫₀ᴸ (x' − L/2) ζ_w cos k_n x' dx' = −2 ρ B ζ_w / k_n²
(sin k_n L = 0, cos k_n L = −1): toward the wall that rises, by 2ζ_w/(k_n² L h).
In the mechanical model only the slosh mass moves, m X = m_n x_n, so
x_n = 2ρBζ_w/(k_n² m_n) and

    K_n = x_n / ζ_w = k_n L / (4 tanh k_n h) = (2n−1)π / (4 tanh k_n h),

K_1 = π/(4 tanh(πh/L)); and X = (m_1/m) x_1 = 2Lζ_w/(π²h) for mode 1.

Pitch inertias (for :class:`sloshsim.LiquidModel`; the slosh theory above does
not need them).  Pitch is rotation about the transverse axis (along B) in the
plane of the motion, so the two-dimensional results apply: the frozen liquid's
m(L² + h²)/12, and the rigid-lid (Stokes–Zhukovsky) inertia ρB(I_p − J), where
I_p = Lh(L² + h²)/12 is the polar moment of the liquid's section and J its
Saint-Venant torsion constant (the potential flow in a rotating container is
the torsion problem, ∇²χ = −2 with χ = 0 on the boundary, J = 2∫χ dA); for a
rectangle of sides s ≥ t, J = s t³ [1/3 − (64/π⁵)(t/s) Σ_{n odd} tanh(nπs/2t)/n⁵]
(Timoshenko & Goodier, *Theory of Elasticity*, §109).  The polar (yaw) inertia is
the frozen box's m(L² + B²)/12: the tank is not axisymmetric, and nothing in the
two-dimensional theory gives the liquid's yaw response.  Bauer's model lets the
slosh mass move across the forcing as well; in this tank a motion across would
be the tank's other family of modes (wavenumbers along B), which the model does
not describe: use the planar responses only.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from . import _validate as v
from ._typing import FloatArray
from .tank import SERIES_TERMS, ModeArray, Tank

__all__ = ["RectangularTank", "torsion_constant"]


def torsion_constant(width: float, height: float, terms: int = SERIES_TERMS) -> float:
    """Saint-Venant's torsion constant J of a width × height rectangle, m⁴.

    J = s t³ [1/3 − (64/π⁵)(t/s) Σ_{n odd} tanh(nπs/2t)/n⁵] with s ≥ t the sides
    (Timoshenko & Goodier, §109): 2∫χ dA of the solution of ∇²χ = −2, χ = 0 on the edge.
    """
    s, t = max(width, height), min(width, height)
    n = 2.0 * np.arange(terms) + 1.0
    series = float(np.sum(np.tanh(n * np.pi * s / (2.0 * t)) / n**5))
    return s * t**3 * (1.0 / 3.0 - 64.0 / np.pi**5 * (t / s) * series)


@dataclass(frozen=True)
class RectangularTank(Tank):
    """A rectangular tank partly filled with liquid, forced along its length (SI units).

    Parameters
    ----------
    length : float
        L, m (> 0): the tank's inner length along the motion.
    fill_height : float
        Quiescent liquid depth h, m (> 0).
    breadth : float, optional
        B, m (> 0): the inner breadth across the motion; it scales the masses and
        inertias only (1 m by default: the quantities are then per metre of breadth).
    density : float, optional
        Liquid density ρ, kg/m³ (> 0); water by default.
    gravity : float, optional
        g, m/s² (> 0).

    The formulas and their sources are in the module docstring
    (:mod:`sloshsim.rectangular`).  :attr:`radius` is the free surface's
    half-length L/2, the length Bauer's model is scaled by.

    Examples
    --------
    >>> tank = RectangularTank(0.5, 0.4)
    >>> round(tank.omega(), 4), round(tank.mass_ratio(), 3)
    (7.7996, 0.318)
    """

    length: float
    fill_height: float
    breadth: float = 1.0
    density: float = 1000.0
    gravity: float = 9.81

    def __post_init__(self) -> None:
        for name in ("length", "fill_height", "breadth", "density", "gravity"):
            object.__setattr__(self, name, v.positive(name, getattr(self, name)))

    @property
    def radius(self) -> float:
        """a = L/2, m: the free surface's half-length (q = x_s / a in Bauer's model)."""
        return self.length / 2.0

    # -- whole liquid ---------------------------------------------------------
    @property
    def liquid_mass(self) -> float:
        """m = ρ L B h, kg."""
        return self.density * self.length * self.breadth * self.fill_height

    @property
    def cg_height(self) -> float:
        """h/2, m above the bottom."""
        return self.fill_height / 2.0

    @property
    def frozen_inertia(self) -> float:
        """m (L² + h²)/12, kg m²: about the transverse axis (along B) through the c.g."""
        return self.liquid_mass * (self.length**2 + self.fill_height**2) / 12.0

    @property
    def polar_inertia(self) -> float:
        """m (L² + B²)/12, kg m²: the frozen liquid about the vertical axis.

        The tank is not axisymmetric and the two-dimensional theory says nothing of
        the liquid's yaw response; this is the frozen box's value, which the model
        gives to its sphere.
        """
        return self.liquid_mass * (self.length**2 + self.breadth**2) / 12.0

    @cached_property
    def lid_inertia(self) -> float:
        """I_lid = ρB (Lh(L² + h²)/12 − J), kg m²: the rigid-lid (Stokes–Zhukovsky) pitch
        inertia about the c.g., J the section's torsion constant (:func:`torsion_constant`)."""
        L, h = self.length, self.fill_height
        polar_area = L * h * (L * L + h * h) / 12.0
        return float(self.density * self.breadth * (polar_area - torsion_constant(L, h)))

    # -- modes ----------------------------------------------------------------
    def wavenumber(self, n: int = 1) -> float:
        """k_n = (2n−1)π/L, 1/m."""
        return float(self._k(self._mode_numbers(n)))

    def _k(self, n: ModeArray) -> FloatArray:
        return np.asarray((2 * n - 1) * np.pi / self.length, dtype=float)

    def _omega(self, n: ModeArray) -> FloatArray:
        """ω_n = sqrt(g k_n tanh(k_n h)), rad/s."""
        k = self._k(n)
        return np.sqrt(self.gravity * k * np.tanh(k * self.fill_height))

    def _mass_ratio(self, n: ModeArray) -> FloatArray:
        """m_n / m = 8 tanh(k_n h) / ((2n−1)³ π³ h/L)."""
        j = 2.0 * n - 1.0
        return 8.0 * np.tanh(self._k(n) * self.fill_height) / (j**3 * np.pi**3 * self.fill_height / self.length)

    def _slosh_mass(self, n: ModeArray) -> FloatArray:
        return self._mass_ratio(n) * self.liquid_mass

    def _slosh_height(self, n: ModeArray) -> FloatArray:
        """H_n = h/2 − (2/k_n) tanh(k_n h/2), m above the c.g."""
        k = self._k(n)
        return self.fill_height / 2.0 - 2.0 / k * np.tanh(k * self.fill_height / 2.0)

    def _paraboloid_parameter(self, n: ModeArray) -> FloatArray:
        """C_n = a ω_n²/g = k_n (L/2) tanh(k_n h)."""
        k = self._k(n)
        return k * self.radius * np.tanh(k * self.fill_height)

    def _wave_factor(self, n: ModeArray) -> FloatArray:
        """K_n = k_n L / (4 tanh(k_n h)) (the module docstring derives it)."""
        k = self._k(n)
        return k * self.length / (4.0 * np.tanh(k * self.fill_height))
