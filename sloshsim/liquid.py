"""The total liquid system of Bauer's model (§2.1.4, eqs. 2.23–2.33; MODEL.md §8).

A :class:`LiquidModel` is the mechanical model of the whole liquid in a tank
that translates and pitches:

* a rigid **nonsloshing mass** m0 at height H0, with moment of inertia I0 about
  the transverse axes through itself, carried rigidly by the tank;
* one **slosh mass** per mode n, a :class:`~sloshsim.BauerModel` (m_n, ω_n,
  C_n, α_n, γ_n, p) whose paraboloid vertex is H_n above the quiescent c.g.;
* a massless **sphere** of transverse inertia I_s at the quiescent c.g., free to
  rotate relative to the tank but for a damper c_s: the part of the liquid that
  does not follow the tank when it pitches (potential flow leaves it at rest).
  Its inertia about the tank axis is the frozen liquid's polar inertia (which
  an inviscid liquid does not follow in roll either), so that a large c_s locks
  the whole frozen liquid's inertia to the tank.

Heights are m above the quiescent liquid's centre of gravity, positive up.  The
masses add up to the liquid's, m = m0 + Σ m_n (2.23), and the centre of mass
sits at the c.g. at rest, m0 H0 + Σ m_n H_n = 0.  Today's single slosh mass is
the one-mode case (:meth:`LiquidModel.from_bauer`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, TypeAlias, TypeVar

import numpy as np
import numpy.typing as npt

from . import _validate as v
from ._typing import FloatArray
from .model import BauerModel, check_tank

if TYPE_CHECKING:
    from ._typing import Tank

__all__ = ["LiquidModel"]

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
class LiquidModel:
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
        alpha, gamma, order, C : number or sequence of n_modes values
            Per-mode α_n, γ_n, p_n and C_n; a number applies to every mode, a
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
        alphas = _per_mode("alpha", alpha, n_modes)
        gammas = _per_mode("gamma", gamma, n_modes)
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
    @property
    def kind(self) -> str:
        return "liquid"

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
