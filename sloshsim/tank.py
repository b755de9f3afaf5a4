"""The tank base class and the flat-bottomed circular cylindrical tank.

:class:`Tank` is what every slosh model takes (:meth:`sloshsim.BauerModel.from_tank`,
:meth:`sloshsim.LiquidModel.from_tank`, :func:`sloshsim.axisym.fill_sweep`, ...):
a kind of tank gives its whole-liquid properties and a few numbers per sloshing
mode, and the base derives the rest once for every kind (the nonsloshing mass
and its height, the pitch inertias of the model, the wave conversions).

:class:`CylindricalTank` gives them in closed form, by the formulas of docs/model.md §6
(Bauer 1966, eqs. 2.1–2.7): natural frequencies, modal slosh masses and their
heights, and the conversion between the wave amplitude at the wall and the
displacement of a slosh mass; and, for the total liquid system of §2.1.4, the
pitch inertias from the potential flow of the liquid in a pitching cylinder
(derivation in ``docs/total_system.md``): the rigid-lid (Stokes–Zhukovsky)
inertia, from which follow the nonsloshing mass's moment of inertia I0 and the
sphere's inertia I_s.  :class:`sloshsim.AxisymmetricTank` gives them by finite
elements for any tank of revolution.
"""

from __future__ import annotations

import abc
import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, TypeAlias, overload

import numpy as np
import numpy.typing as npt
from scipy import special

from . import _validate as v
from ._typing import ArrayLike, FloatArray

__all__ = ["Tank", "CylindricalTank", "bessel_roots", "SERIES_TERMS"]

#: A mode number n (1-based) of the tanks' mode-dependent quantities: they return a float.
ModeNumber: TypeAlias = int | np.integer[Any]
#: Mode numbers (a sequence or an integer array): the quantities return an array of that shape.
ModeNumbers: TypeAlias = Sequence[int] | npt.NDArray[np.integer[Any]]
#: An array of real numbers (lengths, frequencies) that a tank method takes element-wise.
RealArray: TypeAlias = Sequence[float] | npt.NDArray[np.floating[Any] | np.integer[Any]]
#: Checked 1-based mode numbers as the per-mode primitives of a :class:`Tank` receive them.
ModeArray: TypeAlias = npt.NDArray[np.integer[Any]]

#: Terms of the modal series summed for the pitch inertias (the terms fall as
#: ε_n⁻⁵, the tail after SERIES_TERMS terms is below 1e-12 of the sum).
SERIES_TERMS = 400


def _scalar_or_array(out: ArrayLike) -> float | FloatArray:
    out = np.asarray(out, dtype=float)
    return float(out) if out.ndim == 0 else out


class Tank(abc.ABC):
    """A tank partly filled with liquid: the linear slosh parameters every model takes.

    The package's kinds are :class:`CylindricalTank` (closed forms) and
    :class:`sloshsim.AxisymmetricTank` (finite elements, any tank of revolution).
    A tank kind of one's own subclasses this class, and whatever takes a tank
    (:meth:`sloshsim.BauerModel.from_tank`, :meth:`sloshsim.LiquidModel.from_tank`,
    :func:`sloshsim.axisym.fill_sweep`, ...) takes it as it takes those two; the
    check of a tank argument is ``isinstance(tank, Tank)``.  The contract of a
    subclass (SI units throughout):

    1. Provide the attributes ``radius`` (the free-surface radius a, m: the
       length Bauer's model is scaled by), ``fill_height`` (the quiescent liquid
       depth h, m) and ``gravity`` (the longitudinal acceleration g, m/s²), as
       dataclass fields, plain attributes or properties.  They are not abstract
       properties here because a dataclass field cannot override a property of
       its base; :func:`~sloshsim.axisym.fill_sweep` also needs ``fill_height``
       to be a field of a dataclass (it makes each level by
       :func:`dataclasses.replace`).
    2. Implement the whole-liquid properties (abstract here): ``liquid_mass``
       (m, kg), ``cg_height`` (the quiescent liquid's centre of gravity above the
       bottom, m), ``frozen_inertia`` (the frozen liquid's moment of inertia about
       a transverse axis through its c.g., kg m²), ``polar_inertia`` (about the
       tank axis, kg m²) and ``lid_inertia`` (I_lid, the liquid's pitch inertia
       about its c.g. in potential flow with the free surface held flat, kg m²).
    3. Implement the per-mode primitives (abstract here).  Each is called with
       ``n``, an integer array of 1-based mode numbers (any shape, a 0-d array
       for one mode), already checked to be >= 1 and <= ``max_modes``, and
       returns an array of floats of n's shape:

       * ``_omega(n)``: the natural circular frequency ω_n, rad/s;
       * ``_slosh_mass(n)``: the slosh mass m_n, kg;
       * ``_slosh_height(n)``: its height H_n above the quiescent liquid's c.g.,
         m (positive up);
       * ``_paraboloid_parameter(n)``: C_n, the default paraboloid parameter of
         mode n's Bauer model (nondimensional; g C_n / a = ω_n² makes gravity
         on the paraboloid alone the mode's linear stiffness);
       * ``_wave_factor(n)``: K_n, the slosh-mass displacement of mode n per
         wave amplitude of its surface at the wall (nondimensional).
    4. Optionally override ``max_modes`` (a property; None, the default, allows
       any n) where a kind gives only so many modes, and ``_mass_ratio(n)``
       (m_n / m; by default ``_slosh_mass(n) / liquid_mass``) where a kind has
       it in closed form.
    5. Make the tank immutable and hashable (a frozen dataclass of floats and
       tuples): a model keeps it (:attr:`sloshsim.LiquidModel.tank`) and
       compares and hashes with it.

    The base derives everything else, once for every kind: the public per-mode
    methods :meth:`omega`, :meth:`frequency_hz`, :meth:`period`,
    :meth:`pendulum_length`, :meth:`slosh_mass`, :meth:`mass_ratio`,
    :meth:`slosh_height`, :meth:`mode_paraboloid_parameter` and
    :meth:`mode_wave_factor` (each takes an int or an integer array ``n`` and
    returns a float or an array of n's shape); mode 1's :attr:`paraboloid_parameter`
    and :attr:`wave_factor`; the model of ``n_modes`` modes,
    :meth:`nonsloshing_mass`, :meth:`nonsloshing_height` and
    :meth:`rigid_inertia`; :attr:`sphere_inertia`; :attr:`depth_ratio`; and
    the wave conversions :meth:`wave_to_displacement`,
    :meth:`displacement_to_wave` and :meth:`wall_wave_amplitude`.  A subclass
    overrides one of them only where it has a closed form that is better than
    the derivation.

    Examples
    --------
    A tank whose per-mode numbers come from elsewhere (a table, another solver):

    >>> from dataclasses import dataclass
    >>> import numpy as np
    >>> @dataclass(frozen=True)
    ... class TabulatedTank(Tank):
    ...     radius: float
    ...     fill_height: float
    ...     mass: float
    ...     cg: float
    ...     inertias: tuple[float, float, float]  # frozen, polar, lid, kg m²
    ...     omegas: tuple[float, ...]
    ...     masses: tuple[float, ...]
    ...     heights: tuple[float, ...]
    ...     wave_factors: tuple[float, ...]
    ...     gravity: float = 9.81
    ...     liquid_mass = property(lambda self: self.mass)
    ...     cg_height = property(lambda self: self.cg)
    ...     frozen_inertia = property(lambda self: self.inertias[0])
    ...     polar_inertia = property(lambda self: self.inertias[1])
    ...     lid_inertia = property(lambda self: self.inertias[2])
    ...     max_modes = property(lambda self: len(self.omegas))
    ...     def _omega(self, n): return np.asarray(self.omegas)[n - 1]
    ...     def _slosh_mass(self, n): return np.asarray(self.masses)[n - 1]
    ...     def _slosh_height(self, n): return np.asarray(self.heights)[n - 1]
    ...     def _paraboloid_parameter(self, n):
    ...         return self.radius * self._omega(n) ** 2 / self.gravity
    ...     def _wave_factor(self, n): return np.asarray(self.wave_factors)[n - 1]
    >>> tank = TabulatedTank(0.15, 0.3, mass=21.2, cg=0.15, inertias=(0.278, 0.239, 0.0455),
    ...                      omegas=(10.97, 18.67), masses=(4.81, 0.145), heights=(-0.0049, 0.094),
    ...                      wave_factors=(0.650, 2.572))
    >>> import sloshsim
    >>> liquid = sloshsim.LiquidModel.from_tank(tank, n_modes=2)
    >>> round(liquid.rigid_mass, 3), round(liquid.modes[1].omega, 2)  # m − m_1 − m_2, ω_2
    (16.245, 18.67)
    """

    if TYPE_CHECKING:  # rule 1: attributes, not properties at run time (see above)

        @property
        def radius(self) -> float: ...
        @property
        def fill_height(self) -> float: ...
        @property
        def gravity(self) -> float: ...

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # A dataclass field over one of the base's properties would take the property
        # object as its default (an abstract one then stays abstract): say so at once.
        for name in cls.__dict__.get("__annotations__", {}):
            if name not in cls.__dict__ and isinstance(getattr(cls, name, None), property):
                raise TypeError(
                    f"{cls.__name__}.{name} is a property of Tank, which a dataclass field or an "
                    f"attribute cannot override: store the number under another name and return "
                    f"it from a property {name}"
                )

    # -- rule 2: the whole liquid -----------------------------------------------------------
    @property
    @abc.abstractmethod
    def liquid_mass(self) -> float:
        """m, kg."""

    @property
    @abc.abstractmethod
    def cg_height(self) -> float:
        """Height of the quiescent liquid's centre of gravity above the bottom, m."""

    @property
    @abc.abstractmethod
    def frozen_inertia(self) -> float:
        """The frozen liquid's moment of inertia about a transverse axis through its c.g., kg m²."""

    @property
    @abc.abstractmethod
    def polar_inertia(self) -> float:
        """The frozen liquid's moment of inertia about the tank axis, kg m².

        Inviscid liquid in an axisymmetric tank does not follow a roll about the
        axis at all; the model gives this inertia to the sphere, so that a large
        sphere damping locks it to the tank as a viscous liquid would be.
        """

    @property
    @abc.abstractmethod
    def lid_inertia(self) -> float:
        """I_lid, kg m²: the liquid's pitch inertia about its c.g. in potential flow
        with the free surface held flat (a rigid lid moving with the tank).

        Linear potential theory of the free-surface problem splits it as
        I_lid = I0 + m0 H0² + Σ_n m_n H_n² (all modes): the inertia the mechanical
        model carries with the tank.  It is below :attr:`frozen_inertia`
        (Kelvin's minimum-energy theorem); the difference is :attr:`sphere_inertia`.
        """

    # -- rule 3: the per-mode primitives ------------------------------------------------------
    @abc.abstractmethod
    def _omega(self, n: ModeArray) -> ArrayLike:
        """ω_n, rad/s, of the checked 1-based mode numbers ``n`` (n's shape)."""

    @abc.abstractmethod
    def _slosh_mass(self, n: ModeArray) -> ArrayLike:
        """m_n, kg."""

    @abc.abstractmethod
    def _slosh_height(self, n: ModeArray) -> ArrayLike:
        """H_n, m above the quiescent liquid's c.g. (positive up)."""

    @abc.abstractmethod
    def _paraboloid_parameter(self, n: ModeArray) -> ArrayLike:
        """C_n, nondimensional (g C_n / a = ω_n² for the default)."""

    @abc.abstractmethod
    def _wave_factor(self, n: ModeArray) -> ArrayLike:
        """K_n: slosh-mass displacement per wall wave amplitude of mode n."""

    # -- rule 4: optional -------------------------------------------------------------------------
    @property
    def max_modes(self) -> int | None:
        """The highest mode number the tank gives (None: any)."""
        return None

    def _mass_ratio(self, n: ModeArray) -> ArrayLike:
        """m_n / m."""
        return np.asarray(self._slosh_mass(n), dtype=float) / self.liquid_mass

    # -- mode numbers ---------------------------------------------------------------------------
    def _mode_numbers(self, n: ModeNumber | ModeNumbers) -> ModeArray:
        """``n`` as an integer array (0-d for one mode); ValueError unless every n is in [1, max_modes]."""
        arr = np.asarray(n)
        if arr.ndim == 0:
            arr = np.asarray(v.integer_at_least("n", arr.item(), 1))
        elif arr.size == 0 or not np.issubdtype(arr.dtype, np.integer) or np.any(arr < 1):
            raise ValueError(f"n must be integers >= 1 (got {n!r})")
        top = self.max_modes
        if top is not None and np.any(arr > top):
            raise ValueError(f"n must be <= {top}, the modes this {type(self).__name__} gives (got {n!r})")
        return arr

    def _upto(self, n_modes: int) -> ModeArray:
        """The mode numbers 1 … n_modes of a model of ``n_modes`` modes."""
        k = v.integer_at_least("n_modes", n_modes, 1)
        top = self.max_modes
        if top is not None and k > top:
            raise ValueError(f"n_modes must be an integer in [1, {top}] (got {n_modes!r})")
        return np.arange(1, k + 1)

    def _per_mode(self, primitive: Callable[[ModeArray], ArrayLike], n: ModeNumber | ModeNumbers) -> float | FloatArray:
        return _scalar_or_array(primitive(self._mode_numbers(n)))

    # -- the modes --------------------------------------------------------------------------------
    @property
    def depth_ratio(self) -> float:
        """h/a."""
        return self.fill_height / self.radius

    @overload
    def omega(self, n: ModeNumber = 1) -> float: ...
    @overload
    def omega(self, n: ModeNumbers) -> FloatArray: ...
    def omega(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """Natural circular frequency ω_n, rad/s."""
        return self._per_mode(self._omega, n)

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
    def pendulum_length(self, n: ModeNumber = 1) -> float: ...
    @overload
    def pendulum_length(self, n: ModeNumbers) -> FloatArray: ...
    def pendulum_length(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """Pendulum-analog length L_n = g / ω_n², m."""
        return self.gravity / self.omega(n) ** 2

    @overload
    def slosh_mass(self, n: ModeNumber = 1) -> float: ...
    @overload
    def slosh_mass(self, n: ModeNumbers) -> FloatArray: ...
    def slosh_mass(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """Slosh mass m_n, kg."""
        return self._per_mode(self._slosh_mass, n)

    @overload
    def mass_ratio(self, n: ModeNumber = 1) -> float: ...
    @overload
    def mass_ratio(self, n: ModeNumbers) -> FloatArray: ...
    def mass_ratio(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """m_n / m."""
        return self._per_mode(self._mass_ratio, n)

    @overload
    def slosh_height(self, n: ModeNumber = 1) -> float: ...
    @overload
    def slosh_height(self, n: ModeNumbers) -> FloatArray: ...
    def slosh_height(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """H_n, m above the quiescent liquid's c.g. (positive up)."""
        return self._per_mode(self._slosh_height, n)

    # -- the model of n_modes modes ---------------------------------------------------------------
    def _masses_and_heights(self, n_modes: int) -> tuple[FloatArray, FloatArray]:
        n = self._upto(n_modes)
        return np.asarray(self._slosh_mass(n), dtype=float), np.asarray(self._slosh_height(n), dtype=float)

    def nonsloshing_mass(self, n_modes: int = 1) -> float:
        """m0 = m − Σ_{n ≤ n_modes} m_n, kg (eq. 2.23)."""
        m, _ = self._masses_and_heights(n_modes)
        return self.liquid_mass - float(np.sum(m))

    def nonsloshing_height(self, n_modes: int = 1) -> float:
        """H0 with m0 H0 + Σ m_n H_n = 0, m above the quiescent c.g. (negative: below)."""
        m, h = self._masses_and_heights(n_modes)
        return -float(np.sum(m * h)) / self.nonsloshing_mass(n_modes)

    def rigid_inertia(self, n_modes: int = 1) -> float:
        """I0, kg m²: the nonsloshing mass's moment of inertia about the pitch axis
        through its own centre (at height H0), for a model of ``n_modes`` modes.

        I0 = I_lid − m0 H0² − Σ_{n ≤ n_modes} m_n H_n²: the modes left out move
        rigidly with the tank, so their share of the rigid-lid inertia stays
        with m0 (docs/total_system.md).
        """
        m, h = self._masses_and_heights(n_modes)
        m0, h0 = self.nonsloshing_mass(n_modes), self.nonsloshing_height(n_modes)
        return float(self.lid_inertia - m0 * h0 * h0 - np.sum(m * h**2))

    @property
    def sphere_inertia(self) -> float:
        """I_s = frozen_inertia − lid_inertia, kg m²: the pitch inertia of the liquid
        that does not follow the tank in potential flow (the paper's sphere).

        Locked to the tank (a large sphere damping c_s, as viscosity would), it
        restores the frozen liquid's inertia about its c.g.:
        I0 + m0 H0² + Σ m_n H_n² + I_s = frozen_inertia.  It does not depend on
        the number of modes.
        """
        return self.frozen_inertia - self.lid_inertia

    # -- Bauer's model parameters -----------------------------------------------------------------
    @overload
    def mode_paraboloid_parameter(self, n: ModeNumber = 1) -> float: ...
    @overload
    def mode_paraboloid_parameter(self, n: ModeNumbers) -> FloatArray: ...
    def mode_paraboloid_parameter(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """C_n, for which g C_n / a = ω_n²: the default paraboloid parameter of mode n
        (:attr:`paraboloid_parameter` is mode 1's)."""
        return self._per_mode(self._paraboloid_parameter, n)

    @property
    def paraboloid_parameter(self) -> float:
        """Default C_s of mode 1, for which g C_s / a = ω1²."""
        return float(self.mode_paraboloid_parameter(1))

    @overload
    def mode_wave_factor(self, n: ModeNumber = 1) -> float: ...
    @overload
    def mode_wave_factor(self, n: ModeNumbers) -> FloatArray: ...
    def mode_wave_factor(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """K_n: slosh-mass displacement of mode n per wall wave amplitude of its surface
        (eq. 2.7 for any mode; K_1 = :attr:`wave_factor`)."""
        return self._per_mode(self._wave_factor, n)

    @property
    def wave_factor(self) -> float:
        """K in r_s = K x̄_w: slosh-mass displacement per wall wave amplitude of mode 1 (eq. 2.7)."""
        return float(self.mode_wave_factor(1))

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
        """Linear-theory wall wave amplitude x̄_w at θ = 0 for y_T = y0 cos Ωt, m.

        Σ_n Ω² y0 / (K_n (ω_n² − Ω²)) over ``n_modes`` modes (eq. 2.1 at the wall
        for the cylinder): each mode's slosh mass answers the lateral motion with
        the amplitude Ω² y0 / (ω_n² − Ω²), and its wall wave is that over K_n.
        ``frequency`` is Ω in rad/s (scalar or array).  Positive: in phase with the
        tank displacement.
        """
        y0 = v.nonnegative("amplitude", amplitude)
        Om = np.asarray(frequency, dtype=float)
        if np.any(~np.isfinite(Om)) or np.any(Om <= 0):
            raise ValueError(f"frequency must be finite and > 0 rad/s (got {frequency!r})")
        n = self._upto(n_modes)
        om = np.asarray(self._omega(n), dtype=float)
        K = np.asarray(self._wave_factor(n), dtype=float)
        terms = 1.0 / (K * (om**2 - Om[..., None] ** 2))
        return _scalar_or_array(Om**2 * y0 * np.sum(terms, axis=-1))


@functools.lru_cache(maxsize=8)
def _roots(n_modes: int) -> FloatArray:
    out = special.jnp_zeros(1, n_modes)
    out.setflags(write=False)
    return out


def bessel_roots(n_modes: int) -> FloatArray:
    """The first ``n_modes`` roots ε_n of J1'(ε) = 0 (1.841184, 5.331443, …)."""
    return _roots(v.integer_at_least("n_modes", n_modes, 1)).copy()


@dataclass(frozen=True)
class CylindricalTank(Tank):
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
    integer array) and are vectorized over it.  Every parameter is a closed form
    in the roots ε_n of J1'(ε) = 0 (:meth:`epsilon`); the rest is derived as for
    any :class:`Tank`.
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

    # -- modes: the closed forms --------------------------------------------------
    @overload
    def epsilon(self, n: ModeNumber = 1) -> float: ...
    @overload
    def epsilon(self, n: ModeNumbers) -> FloatArray: ...
    def epsilon(self, n: ModeNumber | ModeNumbers = 1) -> float | FloatArray:
        """ε_n, the n-th root of J1'(ε) = 0."""
        return self._per_mode(self._epsilon, n)

    def _epsilon(self, n: ModeArray) -> FloatArray:
        return bessel_roots(int(np.max(n)))[n - 1]

    def _omega(self, n: ModeArray) -> FloatArray:
        """ω_n = sqrt((g/a) ε_n tanh(ε_n h/a)), rad/s."""
        eps = self._epsilon(n)
        return np.sqrt(self.gravity / self.radius * eps * np.tanh(eps * self.depth_ratio))

    def _mass_ratio(self, n: ModeArray) -> FloatArray:
        """m_n / m = 2 tanh(ε_n h/a) / (ε_n (h/a) (ε_n² − 1))   (eq. 2.6)."""
        eps = self._epsilon(n)
        return 2.0 * np.tanh(eps * self.depth_ratio) / (eps * self.depth_ratio * (eps**2 - 1.0))

    def _slosh_mass(self, n: ModeArray) -> FloatArray:
        # The closed form is the ratio (eq. 2.6); the mass follows from it, not the other way.
        return self._mass_ratio(n) * self.liquid_mass

    def _slosh_height(self, n: ModeArray) -> FloatArray:
        """H_n = h/2 − (2a/ε_n) tanh(ε_n h/2a), m above the quiescent liquid's c.g."""
        eps = self._epsilon(n)
        return self.fill_height / 2.0 - 2.0 * self.radius / eps * np.tanh(eps * self.depth_ratio / 2.0)

    def _paraboloid_parameter(self, n: ModeArray) -> FloatArray:
        """C_n = ε_n tanh(ε_n h/a), for which g C_n / a = ω_n²."""
        eps = self._epsilon(n)
        return eps * np.tanh(eps * self.depth_ratio)

    def _wave_factor(self, n: ModeArray) -> FloatArray:
        """K_n = (ε_n² − 1) / (2 ε_n tanh(ε_n h/a))   (eq. 2.7 for mode n)."""
        eps = self._epsilon(n)
        return (eps**2 - 1.0) / (2.0 * eps * np.tanh(eps * self.depth_ratio))
