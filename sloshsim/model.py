"""Bauer's mechanical model of the liquid: one slosh mass, and the total liquid system (docs/model.md §3, §8).

A :class:`BauerModel` is one slosh mass m_s on the paraboloid
z_rise = (C/2a) r² fixed in the tank, with a radial spring of force
k_s r^(2p−1) and viscous damping c̄_s on its velocity relative to the
paraboloid.  Every derived quantity that an engine needs is a property here,
so the reference ODE, the MuJoCo analog and the theory read the same numbers.

A :class:`LiquidModel` is the whole liquid in a tank that translates and pitches:
N slosh masses (one BauerModel per mode, each at its height), the rigid
nonsloshing mass m0 with its inertia I0, and the sphere I_s with its damper c_s
(the module docstring of :mod:`sloshsim.liquid` has the details).

Both are :class:`~sloshsim.system.System` objects: each states its equations
through that interface (the one mass's in :mod:`sloshsim.dynamics`, the total
system's in :mod:`sloshsim.total`), so one driver runs them
(:func:`sloshsim.reference.simulate`).  A BauerModel under a pitching motion is
run as its one-mode LiquidModel (:meth:`BauerModel.as_liquid`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, ClassVar, TypeAlias, TypeVar

import numpy as np
import numpy.typing as npt

from . import _total_rigid, dynamics, total
from . import _validate as v
from ._integrate import Initial, disc_wall, preset_state
from ._typing import ArrayLike, FloatArray
from .excitation import Excitation, as_excitation
from .motion import TankMotion, as_motion
from .rigid import RigidMotion, as_rigid
from .system import System

if TYPE_CHECKING:
    from ._typing import Tank

__all__ = ["BauerModel", "LiquidModel", "kappa", "check_tank"]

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
class BauerModel(System):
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
    drag : float
        Quadratic damping coefficient δ_s (>= 0, dimensionless): beside the viscous
        force −c̄_s v the mass feels −m_s (δ_s/a) |v| v, v its velocity relative to
        the paraboloid (a drag, as of flow separating at the walls, a baffle or a
        breaking crest).  Its damping grows with the amplitude: for planar motion of
        amplitude A (in a) at ν = Ω/ω_s the equivalent damping ratio is
        γ_s + (4/3π) δ_s ν A (docs/model.md §4).  0 (default) is Bauer's model.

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
    drag: float = 0.0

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
        set_(self, "drag", v.nonnegative("drag", self.drag))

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
        drag: float = 0.0,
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
            drag=drag,
        )

    def replace(self, **changes: Any) -> BauerModel:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)

    # -- derived quantities (physical units) ----------------------------------
    kind: ClassVar[str] = "bauer"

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

    # -- the System (eqs. 2.12-2.13, sloshsim.dynamics) -------------------------------------------
    @property
    def state_size(self) -> int:
        """(η, ζ, η̇, ζ̇): 4."""
        return 4

    @property
    def fastest_frequency(self) -> float:
        """ω_s, rad/s."""
        return self.omega

    def initial_state(self, initial: Initial = None) -> FloatArray:
        """(η, ζ, η̇, ζ̇) from a preset, 4 numbers or None (:func:`sloshsim._integrate.preset_state`)."""
        return preset_state(initial, self.omega)

    def prepare(self, motion: Excitation | TankMotion | RigidMotion | None) -> tuple[System, Any]:
        """The lateral excitation; a motion that pitches (or a pivot), or a RigidMotion that moves
        more than y and pitch, runs the one-mode total system."""
        if isinstance(motion, RigidMotion):
            planar = motion.as_tank_motion()
            if planar is None:
                return self.as_liquid().prepare(motion)
            motion = planar
        if isinstance(motion, TankMotion):
            if motion.pitches or motion.pivot != 0.0:
                return self.as_liquid(), motion
            motion = motion.lateral
        return self, as_excitation(motion)

    def rhs(self, motion: Excitation) -> Callable[[float, Sequence[float] | FloatArray], list[float]]:
        return dynamics.make_rhs(self, motion)

    def wall(self, motion: Excitation) -> Callable[[float, FloatArray], float]:
        return disc_wall(1.0, 1)

    def fields(
        self,
        motion: Excitation,
        t: FloatArray,
        states: FloatArray,
        **reported: Any,
    ) -> dict[str, Any]:
        """Vertical rise and force on the tank from the equations unless reported (``vertical``, ``force``)."""
        vertical, force = self._reported(reported, ("vertical", "force"))
        t = np.asarray(t, dtype=float)
        states = np.asarray(states, dtype=float).reshape(len(t), 4)
        a, m = self.radius, self.mass
        ydd = np.asarray(motion.acceleration(t), dtype=float) * np.ones_like(t)
        qdd = dynamics.acceleration(self, states, -ydd / a)
        q, dq = states[:, :2], states[:, 2:]
        if vertical is None:
            vertical = 0.5 * self.C * a * np.sum(q * q, axis=1)
        if force is None:
            zdd = self.C * a * (np.sum(q * qdd, axis=1) + np.sum(dq * dq, axis=1))
            force = np.column_stack([-m * (ydd + a * qdd[:, 0]), -m * a * qdd[:, 1], -m * (zdd + self.gravity)])
        return {
            "t": t,
            "eta": states[:, 0],
            "zeta": states[:, 1],
            "eta_dot": states[:, 2],
            "zeta_dot": states[:, 3],
            "vertical": vertical,
            "force": force,
            "energy": m * a * a * dynamics.energy(self, states),
            "tank": np.asarray(motion.displacement(t), dtype=float) * np.ones_like(t),
        }

    @property
    def summary(self) -> str:
        """``a = …, α = …, C = …, γ = …``."""
        text = f"a = {self.radius:g} m, α = {self.alpha:.3g}, C = {self.C:.3g}, γ = {self.gamma:g}"
        return text + (f", δ = {self.drag:g}" if self.drag else "")

    @property
    def slosh_modes(self) -> tuple[BauerModel, ...]:
        """(self,): the one slosh mass."""
        return (self,)

    def as_liquid(self) -> LiquidModel:
        """The one-mode total system (:meth:`LiquidModel.from_bauer`: no rigid mass, no sphere)."""
        return LiquidModel.from_bauer(self)

    def linearized(self) -> BauerModel:
        """C = α = 0: linear theory's slosh mass."""
        return self.replace(C=0.0, alpha=0.0)

    def equivalent_bauer(self) -> BauerModel:
        """Itself."""
        return self

    def flow_with_monodromy(
        self,
        excitation: Excitation,
        state0: ArrayLike,
        t0: float,
        t1: float,
        *,
        rtol: float = 1e-11,
        atol: float = 1e-13,
    ) -> tuple[FloatArray, FloatArray]:
        """:func:`sloshsim.dynamics.flow_with_monodromy`."""
        return dynamics.flow_with_monodromy(self, excitation, state0, t0, t1, rtol=rtol, atol=atol)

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
            "drag": self.drag,
        }


_N = TypeVar("_N", int, float)
#: A per-mode parameter of :meth:`LiquidModel.from_tank`: one number for every mode, or
#: one per mode (None in it: that mode's default).
PerMode: TypeAlias = _N | Sequence[_N | None] | npt.NDArray[Any]


def _per_mode(name: str, value: PerMode[Any] | None, n_modes: int) -> list[Any]:
    """A list of ``n_modes`` values from a scalar (every mode) or a sequence (None: the default).

    The values are the user's, of any kind: :class:`BauerModel` checks them.
    """
    if value is None or np.isscalar(value):
        return [value] * n_modes
    values = list(value)
    if len(values) != n_modes:
        raise ValueError(
            f"{name} must be a number or a sequence of {n_modes} values, one per mode (got {len(values)} values)"
        )
    return values


@dataclass(frozen=True)
class LiquidModel(System):
    """Bauer's mechanical model of the total liquid: N slosh masses, m0 with I0, the sphere.

    Parameters
    ----------
    modes : sequence of BauerModel
        One slosh mass per mode (at least one), each with its ``height`` H_n;
        all of the same radius and gravity.
    rigid_mass : float
        m0, kg (>= 0).
    rigid_height : float
        H0, m above the quiescent c.g.
    rigid_inertia : float
        I0, kg m², about a transverse axis through m0.  Linear theory can give it
        slightly negative (a sphere with a few modes: its liquid does not turn at
        all when the sphere pitches about its centre, I0 + m0(H0 − d)² → 0, and a
        truncated model overshoots); the reference engine takes any finite value,
        a MuJoCo body only one >= 0.
    sphere_inertia : float
        I_s, kg m² (>= 0), about the transverse axes (0: no sphere).
    sphere_damping : float
        c_s, N m s (>= 0): the damper between the sphere and the tank, on
        every axis (the paper's c_s1 = c_s2).
    polar_inertia : float
        The sphere's inertia about the tank axis, kg m² (>= 0).
    general_motion : bool
        Run every motion through the equations of a general rigid motion
        (:mod:`sloshsim._total_rigid`, docs/rigid_motion.md); the state then
        holds the sphere's orientation relative to the tank (a unit quaternion)
        and its relative angular velocity, 7 numbers instead of ψ̇.
        :meth:`prepare` sets it for a :class:`~sloshsim.RigidMotion` that moves
        more than y and pitch; True forces the general path for any motion.
        Not compared, not saved.
    tank : tank or None
        The tank the parameters came from (for drawing and the conversion of
        amplitudes to wave heights); not compared.

    Use :meth:`from_tank` for a tank's linear-theory parameters.
    """

    modes: tuple[BauerModel, ...]
    rigid_mass: float
    rigid_height: float = 0.0
    rigid_inertia: float = 0.0
    sphere_inertia: float = 0.0
    sphere_damping: float = 0.0
    polar_inertia: float = 0.0
    tank: Tank | None = field(default=None, compare=False, repr=False)
    general_motion: bool = field(default=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        modes = tuple(self.modes) if not isinstance(self.modes, BauerModel) else (self.modes,)
        if len(modes) < 1:
            raise ValueError("modes must hold at least one BauerModel (got none): n_modes must be >= 1")
        for n, m in enumerate(modes):
            if not isinstance(m, BauerModel):
                raise ValueError(f"modes must be BauerModel objects (mode {n + 1} is {type(m).__name__})")
        radii = {m.radius for m in modes}
        gs = {m.gravity for m in modes}
        if len(radii) > 1:
            raise ValueError(f"modes must share one tank radius (got {sorted(radii)} m)")
        if len(gs) > 1:
            raise ValueError(f"modes must share one gravity (got {sorted(gs)} m/s²)")
        set_(self, "modes", modes)
        set_(self, "rigid_mass", v.nonnegative("rigid_mass", self.rigid_mass))
        set_(self, "rigid_height", v.finite("rigid_height", self.rigid_height))
        set_(self, "rigid_inertia", v.finite("rigid_inertia", self.rigid_inertia))
        set_(self, "sphere_inertia", v.nonnegative("sphere_inertia", self.sphere_inertia))
        set_(self, "sphere_damping", v.nonnegative("sphere_damping", self.sphere_damping))
        set_(self, "polar_inertia", v.nonnegative("polar_inertia", self.polar_inertia))
        if self.tank is not None:
            check_tank(self.tank)

    # -- constructors ----------------------------------------------------------------------------
    @classmethod
    def from_tank(
        cls,
        tank: Tank,
        *,
        n_modes: int = 3,
        alpha: PerMode[float] = 2.0 / 3.0,
        gamma: PerMode[float] = 0.0,
        order: PerMode[int] = 2,
        C: PerMode[float] | None = None,
        drag: PerMode[float] = 0.0,
        sphere_damping: float = 0.0,
    ) -> LiquidModel:
        """The linear-theory parameters of ``tank`` with ``n_modes`` slosh masses.

        Parameters
        ----------
        tank : CylindricalTank (or any tank passing :func:`sloshsim.model.check_tank`)
        n_modes : int
            Number of slosh masses (>= 1).  The modes left out move rigidly with
            the tank: their masses are in m0 and their share of the pitch
            inertia in I0.
        alpha, gamma, order, C, drag : number or sequence of n_modes values
            Per-mode α_n, γ_n, p_n, C_n and δ_n (the quadratic damping of
            :class:`BauerModel`, default 0); a number applies to every mode, a
            sequence gives each mode its own (None in it: the default).
            Defaults: α_n = 2/3 (the paper's fit for the first mode; the higher
            modes are far smaller and far less excited, and nothing better is
            known for them), γ_n = 0 (inviscid, as the linear theory), p = 2
            (cubic spring), C_n = ε_n tanh(ε_n h/a) (``tank.mode_paraboloid_parameter``:
            gravity on the paraboloid alone gives ω_n², as the paper's choice for
            the first mode, so the n-th mode's nonlinearity grows with its
            wavenumber).
        sphere_damping : float
            c_s, N m s (>= 0); 0 is the inviscid liquid.

        The rigid mass, its height and inertia and the sphere's come from
        ``tank.nonsloshing_mass(n_modes)``, ``nonsloshing_height(n_modes)``,
        ``rigid_inertia(n_modes)``, ``sphere_inertia`` and ``polar_inertia``
        (derivation in docs/total_system.md).
        """
        check_tank(tank)
        n_modes = v.integer_at_least("n_modes", n_modes, 1)
        top = getattr(tank, "max_modes", None)
        if top is not None and n_modes > top:
            raise ValueError(
                f"n_modes must be an integer in [1, {top}], the modes this {type(tank).__name__} gives (got {n_modes!r})"
            )
        alphas = _per_mode("alpha", alpha, n_modes)
        gammas = _per_mode("gamma", gamma, n_modes)
        drags = _per_mode("drag", drag, n_modes)
        orders = _per_mode("order", order, n_modes)
        Cs = _per_mode("C", C, n_modes)
        modes = tuple(
            BauerModel.from_tank(
                tank,
                mode=n + 1,
                alpha=2.0 / 3.0 if alphas[n] is None else alphas[n],
                gamma=0.0 if gammas[n] is None else gammas[n],
                order=2 if orders[n] is None else orders[n],
                C=Cs[n],
                drag=0.0 if drags[n] is None else drags[n],
            )
            for n in range(n_modes)
        )
        return cls(
            modes=modes,
            rigid_mass=tank.nonsloshing_mass(n_modes),
            rigid_height=tank.nonsloshing_height(n_modes),
            rigid_inertia=tank.rigid_inertia(n_modes),
            sphere_inertia=tank.sphere_inertia,
            sphere_damping=sphere_damping,
            polar_inertia=tank.polar_inertia,
            tank=tank,
        )

    @classmethod
    def from_bauer(
        cls, model: BauerModel, *, rigid_mass: float = 0.0, rigid_height: float | None = None, tank: Tank | None = None
    ) -> LiquidModel:
        """The one-mode system of a single slosh mass (no sphere).

        ``rigid_height`` defaults to the value that keeps the centre of mass at
        the c.g. (−m_s H/m0), or 0 without a rigid mass.
        """
        if not isinstance(model, BauerModel):
            raise ValueError(f"model must be a BauerModel (got {type(model).__name__})")
        rigid_mass = v.nonnegative("rigid_mass", rigid_mass)
        if rigid_height is None:
            rigid_height = -model.mass * model.height / rigid_mass if rigid_mass > 0 else 0.0
        return cls(modes=(model,), rigid_mass=rigid_mass, rigid_height=rigid_height, tank=tank)

    def replace(self, **changes: Any) -> LiquidModel:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)

    def with_modes(self, **changes: Any) -> LiquidModel:
        """A copy with the same changes made to every mode (e.g. ``gamma=0.01``)."""
        return replace(self, modes=tuple(m.replace(**changes) for m in self.modes))

    # -- derived quantities ------------------------------------------------------------------------
    kind: ClassVar[str] = "liquid"

    @property
    def n_modes(self) -> int:
        return len(self.modes)

    @property
    def first(self) -> BauerModel:
        """The first mode's slosh mass."""
        return self.modes[0]

    @property
    def radius(self) -> float:
        """Tank (free-surface) radius a, m."""
        return self.modes[0].radius

    @property
    def gravity(self) -> float:
        return self.modes[0].gravity

    @property
    def omega(self) -> float:
        """ω_1, rad/s (the first mode's)."""
        return self.modes[0].omega

    @property
    def natural_period(self) -> float:
        """2π/ω_1, s."""
        return self.modes[0].natural_period

    @property
    def mass(self) -> float:
        """m = m0 + Σ m_n, kg (eq. 2.23)."""
        return self.rigid_mass + sum(m.mass for m in self.modes)

    @property
    def slosh_masses(self) -> FloatArray:
        """(N,) m_n, kg."""
        return np.array([m.mass for m in self.modes])

    @property
    def heights(self) -> FloatArray:
        """(N,) H_n, m above the quiescent c.g."""
        return np.array([m.height for m in self.modes])

    @property
    def frequencies(self) -> FloatArray:
        """(N,) ω_n, rad/s."""
        return np.array([m.omega for m in self.modes])

    @property
    def first_moment(self) -> float:
        """m0 H0 + Σ m_n H_n, kg m: 0 for parameters of linear theory (the c.m. at the c.g.)."""
        return self.rigid_mass * self.rigid_height + float(np.sum(self.slosh_masses * self.heights))

    def carried_inertia(self, about: float = 0.0) -> float:
        """I0 + m0 (H0 − z)² + Σ m_n (H_n − z)², kg m²: the pitch inertia of the model about an
        axis at height ``about`` = z above the c.g. with every mass at rest in the tank and the
        sphere left out (for linear-theory parameters about the c.g.: the rigid-lid inertia)."""
        z = v.finite("about", about)
        return (
            self.rigid_inertia
            + self.rigid_mass * (self.rigid_height - z) ** 2
            + float(np.sum(self.slosh_masses * (self.heights - z) ** 2))
        )

    @property
    def locked_inertia(self) -> float:
        """carried_inertia() + I_s, kg m²: the pitch inertia about the c.g. with the sphere
        locked to the tank (for linear-theory parameters: the frozen liquid's)."""
        return self.carried_inertia() + self.sphere_inertia

    # -- the System (sloshsim.total) --------------------------------------------------------------
    @property
    def state_size(self) -> int:
        """4 per mode, plus for the sphere when I_s > 0 its rate (1), or under a general
        rigid motion (``general_motion``) its relative quaternion and rate (7)."""
        if self.general_motion:
            return _total_rigid.state_size(self)
        return 4 * self.n_modes + (1 if self.sphere_inertia > 0.0 else 0)

    @property
    def fastest_frequency(self) -> float:
        """The highest mode's ω_n, rad/s."""
        return max(m.omega for m in self.modes)

    def initial_state(self, initial: Initial = None) -> FloatArray:
        """The start of every mode (and the sphere, at rest relative to the tank).

        ``initial``: a preset or (η, ζ, η̇, ζ̇) of :func:`sloshsim._integrate.preset_state`
        for the first mode (the others at rest), or an (N, 4) array for every mode.
        """
        N = self.n_modes
        s = np.zeros(self.state_size)
        if self.general_motion and self.sphere_inertia > 0.0:
            s[4 * N] = 1.0  # the sphere's quaternion relative to the tank: the identity
        arr = None if initial is None or isinstance(initial, str) else np.asarray(initial, dtype=float)
        if arr is not None and arr.ndim == 2:
            if arr.shape != (N, 4):
                raise ValueError(
                    f"initial must be a preset, 4 numbers for the first mode or an ({N}, 4) array, "
                    f"one row per mode (got shape {arr.shape})"
                )
            for n in range(N):
                s[4 * n : 4 * n + 4] = self.modes[n].initial_state(arr[n])
            return s
        s[:4] = self.modes[0].initial_state(initial)
        return s

    def prepare(self, motion: Excitation | TankMotion | RigidMotion | None) -> tuple[System, Any]:
        """The motion as a TankMotion (an excitation: lateral only; None: still), or a
        RigidMotion that moves more than y and pitch with the model set to ``general_motion``
        (every motion as a RigidMotion if it is already set)."""
        if self.general_motion:
            return self, as_rigid(motion)
        if isinstance(motion, RigidMotion):
            planar = motion.as_tank_motion()
            if planar is None:
                return replace(self, general_motion=True), motion
            motion = planar
        return self, as_motion(motion)

    def rhs(self, motion: TankMotion | RigidMotion) -> Callable[[float, Sequence[float] | FloatArray], list[float]]:
        return total.make_rhs(self, motion)

    def wall(self, motion: TankMotion | RigidMotion) -> Callable[[float, FloatArray], float]:
        return disc_wall(1.0, self.n_modes)

    def fields(
        self,
        motion: TankMotion | RigidMotion,
        t: FloatArray,
        states: FloatArray,
        **reported: Any,
    ) -> dict[str, Any]:
        """:func:`sloshsim.total.fields`: force, moment and rises (``mode_vertical``) from the
        equations unless reported."""
        force, moment, mode_vertical = self._reported(reported, ("force", "moment", "mode_vertical"))
        return total.fields(self, motion, t, states, force=force, moment=moment, mode_vertical=mode_vertical)

    @property
    def summary(self) -> str:
        """The first mode's parameters and the number of modes."""
        return f"{self.modes[0].summary}, {self.n_modes} modes"

    @property
    def slosh_modes(self) -> tuple[BauerModel, ...]:
        """The modes' slosh masses."""
        return self.modes

    def as_liquid(self) -> LiquidModel:
        """Itself."""
        return self

    def linearized(self) -> LiquidModel:
        """Every mode with C = α = 0."""
        return self.with_modes(C=0.0, alpha=0.0)

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "LiquidModel",
            "modes": [m.to_dict() for m in self.modes],
            "rigid_mass": self.rigid_mass,
            "rigid_height": self.rigid_height,
            "rigid_inertia": self.rigid_inertia,
            "sphere_inertia": self.sphere_inertia,
            "sphere_damping": self.sphere_damping,
            "polar_inertia": self.polar_inertia,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> LiquidModel:
        modes = tuple(BauerModel(**{k: val for k, val in md.items() if k != "type"}) for md in d["modes"])
        return cls(
            modes=modes,
            **{
                k: d[k]
                for k in (
                    "rigid_mass",
                    "rigid_height",
                    "rigid_inertia",
                    "sphere_inertia",
                    "sphere_damping",
                    "polar_inertia",
                )
            },
        )
