"""Parameters of Bauer's nonlinear slosh analog (MODEL.md §3).

A :class:`BauerModel` is one slosh mass m_s on the paraboloid
z_rise = (C/2a) r² fixed in the tank, with a radial spring of force
k_s r^(2p−1) and viscous damping c̄_s on its velocity relative to the
paraboloid.  Every derived quantity that an engine needs is a property here,
so the reference ODE, the MuJoCo analog and the theory read the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, TypeVar

from . import _validate as v

if TYPE_CHECKING:
    from ._typing import Tank

__all__ = ["BauerModel", "kappa", "check_tank"]

_T = TypeVar("_T")


def check_tank(tank: _T) -> _T:
    """``tank`` itself; ValueError unless it is a :class:`sloshsim.Tank`."""
    from .tank import Tank

    if not isinstance(tank, Tank):
        raise ValueError(f"tank must be a Tank such as CylindricalTank or AxisymmetricTank (got {type(tank).__name__})")
    return tank


def kappa(order: int) -> float:
    """κ_p = (2p)! / (2^(2p−1) (p!)²): the mean of cos^(2p) τ times 2 (κ_2 = 3/4).

    It is the harmonic-balance coefficient of the spring term |q|^(2p−2) q for
    planar motion q = A cos τ.
    """
    p = v.integer_at_least("order", order, 1)
    return math.factorial(2 * p) / (2 ** (2 * p - 1) * math.factorial(p) ** 2)


@dataclass(frozen=True)
class BauerModel:
    """One slosh mass of Bauer's nonlinear mechanical model.

    Parameters
    ----------
    radius : float
        Tank radius a, m (> 0).
    omega : float
        Natural circular frequency ω_s of the first mode, rad/s (> 0).
    C : float
        Paraboloid parameter C_s (>= 0): the mass rises (C/2a) r².
    alpha : float
        Nondimensional spring constant α_s = k_s a^(2p−2) / (m_s ω_s²) (>= 0).
    gamma : float
        Damping ratio γ_s (>= 0); c̄_s = 2 m_s ω_s γ_s.
    order : int
        Spring order p (>= 1): spring force ∝ r^(2p−1); 2 is Bauer's cubic spring.
    mass : float
        Slosh mass m_s, kg (> 0).
    gravity : float
        Longitudinal acceleration g, m/s² (> 0).
    height : float
        Height H of the paraboloid's vertex (the mass at rest) above the
        quiescent liquid's centre of gravity, m (positive up; any finite
        value).  It matters only where the tank pitches (the total liquid
        system, :class:`sloshsim.LiquidModel`) and for the moment on the tank.

    Use :meth:`from_tank` to derive the parameters of mode n of a tank and
    :func:`dataclasses.replace` (or :meth:`replace`) for variations.  The
    frequency ω_s is the mode's own (ω_n); "first mode" in the docs means the
    mode this model stands for.
    """

    radius: float
    omega: float
    C: float
    alpha: float = 2.0 / 3.0
    gamma: float = 0.0
    order: int = 2
    mass: float = 1.0
    gravity: float = 9.81
    height: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "radius", v.positive("radius", self.radius))
        set_(self, "omega", v.positive("omega", self.omega))
        set_(self, "C", v.nonnegative("C", self.C))
        set_(self, "alpha", v.nonnegative("alpha", self.alpha))
        set_(self, "gamma", v.nonnegative("gamma", self.gamma))
        set_(self, "order", v.integer_at_least("order", self.order, 1))
        set_(self, "mass", v.positive("mass", self.mass))
        set_(self, "gravity", v.positive("gravity", self.gravity))
        set_(self, "height", v.finite("height", self.height))

    @classmethod
    def from_tank(
        cls,
        tank: Tank,
        *,
        alpha: float = 2.0 / 3.0,
        gamma: float = 0.0,
        order: int = 2,
        C: float | None = None,
        mode: int = 1,
    ) -> BauerModel:
        """The slosh mass of mode ``mode`` (1-based) of ``tank``.

        ω_s, m_s and the height H are the mode's linear-theory values.
        ``C=None`` takes C_n = ε_n tanh(ε_n h/a) (``tank.mode_paraboloid_parameter``),
        for which gravity on the paraboloid alone gives the linear stiffness ω_n².
        """
        check_tank(tank)
        n = v.integer_at_least("mode", mode, 1)
        return cls(
            radius=tank.radius,
            omega=float(tank.omega(n)),
            C=float(tank.mode_paraboloid_parameter(n)) if C is None else C,
            alpha=alpha,
            gamma=gamma,
            order=order,
            mass=float(tank.slosh_mass(n)),
            gravity=tank.gravity,
            height=float(tank.slosh_height(n)),
        )

    def replace(self, **changes: Any) -> BauerModel:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)

    # -- derived quantities (physical units) ----------------------------------
    @property
    def kind(self) -> str:
        return "bauer"

    @property
    def natural_period(self) -> float:
        """2π / ω_s, s."""
        return 2.0 * math.pi / self.omega

    @property
    def curvature(self) -> float:
        """ᾱ_s = C/(2a), 1/m: the rise is ᾱ_s r²."""
        return self.C / (2.0 * self.radius)

    @property
    def spring_constant(self) -> float:
        """k_s = α_s m_s ω_s² / a^(2p−2), N/m^(2p−1)."""
        return self.alpha * self.mass * self.omega**2 / self.radius ** (2 * self.order - 2)

    @property
    def damping_coefficient(self) -> float:
        """c̄_s = 2 m_s ω_s γ_s, N s/m."""
        return 2.0 * self.mass * self.omega * self.gamma

    @property
    def gravity_stiffness(self) -> float:
        """Linear radial stiffness that gravity on the paraboloid gives, m_s g C/a, N/m."""
        return self.mass * self.gravity * self.C / self.radius

    @property
    def correction_stiffness(self) -> float:
        """m_s (ω_s² − g C/a), N/m (may be negative).

        The equations (2.12–2.13) have linear stiffness ω_s²; gravity on the
        paraboloid gives g C/a.  A physical analog whose C is set independently
        of ω_s needs this extra linear radial spring to solve the same equations.
        """
        return self.mass * self.omega**2 - self.gravity_stiffness

    @property
    def kappa(self) -> float:
        """κ_p for this spring order (see :func:`kappa`)."""
        return kappa(self.order)

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "BauerModel",
            "radius": self.radius,
            "omega": self.omega,
            "C": self.C,
            "alpha": self.alpha,
            "gamma": self.gamma,
            "order": self.order,
            "mass": self.mass,
            "gravity": self.gravity,
            "height": self.height,
        }
