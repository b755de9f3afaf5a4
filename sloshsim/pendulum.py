"""The spherical-pendulum comparison model (docs/model.md §7; Berlot, Freed, Miles 1962).

A point mass m_s on a massless rod of length L = g/ω_s² hinged on the tank
axis, in the translating tank frame.  It is written in the horizontal
coordinates of the bob, q = (η, ζ) = (y, z)/a as for Bauer's model, which are
regular at the bottom (spherical angles are not).  With λ = a/L,
s = sqrt(1 − λ²|q|²) and the rise of the bob h = a (1 − s)/λ, per unit m_s a²:

    T = ½ [|q̇|² + β (q·q̇)²],  β = λ²/s²,        V = ω² (1 − s)/λ²,
    D = ωγ · 2T  (viscous damping on the bob's velocity relative to the tank),

and Lagrange's equations are

    M(q) (q̈ + 2ωγ q̇) + β [|q̇|² + β (q·q̇)²] q + ω² q / s = F(t) e_η,

M = I + β q qᵀ, M⁻¹ = I − λ² q qᵀ, F = −ÿ_T/a (derivation checked by sympy in
tests/test_pendulum.py).  To third order this is Bauer's model with C = λ,
α = λ²/2, p = 2 (see :func:`sloshsim.response.hb_equivalent`).  The domain is
|q| < min(1, 1/λ): the bob must stay inside the tank and below the hinge.

:class:`PendulumModel` is a :class:`~sloshsim.system.System`: the reference
driver runs it (:func:`simulate_reference` is that run), and so does MuJoCo's
ball joint (``sloshsim.analog.simulate(model, ...)``, no callback; the engine is
:mod:`sloshsim.analog._pendulum`, so this module does not import MuJoCo); both
return :class:`sloshsim.Trajectory` with the same meaning of every field as for
Bauer's model.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, ClassVar, Literal, TypeVar

import numpy as np
from scipy.integrate import solve_ivp

from . import _validate as v
from ._integrate import Initial, disc_wall, preset_state
from ._typing import ArrayLike, FloatArray
from .dynamics import _check_start
from .excitation import Excitation, Harmonic, as_excitation
from .model import BauerModel
from .system import System
from .trajectory import Trajectory

if TYPE_CHECKING:
    from .motion import TankMotion

#: What :func:`_accel` computes on: floats (the right-hand side), complex numbers
#: (complex-step derivatives) or arrays (vectorized over states).
_Num = TypeVar("_Num", float, complex, FloatArray)

__all__ = [
    "PendulumModel",
    "make_rhs",
    "jacobian",
    "flow_with_monodromy",
    "energy",
    "acceleration",
    "simulate_reference",
]


@dataclass(frozen=True)
class PendulumModel(System):
    """A spherical pendulum analog of the first slosh mode.

    Parameters
    ----------
    radius : float
        Tank radius a, m (> 0): the unit of η and ζ.
    length : float
        Rod length L, m (> 0); ω_s = sqrt(g/L).
    mass : float
        Bob mass m_s, kg (> 0).
    gravity : float
        g, m/s² (> 0).
    gamma : float
        Damping ratio γ (>= 0): the bob feels −2 m_s ω_s γ v_rel.
    """

    radius: float
    length: float
    mass: float = 1.0
    gravity: float = 9.81
    gamma: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("radius", "length", "mass", "gravity"):
            set_(self, name, v.positive(name, getattr(self, name)))
        set_(self, "gamma", v.nonnegative("gamma", self.gamma))

    @classmethod
    def from_bauer(cls, model: BauerModel) -> PendulumModel:
        """The pendulum the paper compares with: L = g/ω_s², same a, m_s, g, γ."""
        if not isinstance(model, BauerModel):
            raise ValueError(f"model must be a BauerModel (got {type(model).__name__})")
        return cls(
            radius=model.radius,
            length=model.gravity / model.omega**2,
            mass=model.mass,
            gravity=model.gravity,
            gamma=model.gamma,
        )

    def replace(self, **changes: float) -> PendulumModel:
        return replace(self, **changes)

    kind: ClassVar[str] = "pendulum"
    methods: ClassVar[tuple[Literal["DOP853"], ...]] = ("DOP853",)
    wall_message: ClassVar[str] = "the bob reached the tank wall or the hinge's horizontal plane"
    reference_name: ClassVar[str] = "pendulum-reference"

    @property
    def omega(self) -> float:
        """ω_s = sqrt(g/L), rad/s."""
        return math.sqrt(self.gravity / self.length)

    @property
    def natural_period(self) -> float:
        return 2.0 * math.pi / self.omega

    @property
    def ratio(self) -> float:
        """λ = a/L."""
        return self.radius / self.length

    @property
    def max_displacement(self) -> float:
        """Largest |q| in the domain: min(1, L/a)."""
        return min(1.0, 1.0 / self.ratio)

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "PendulumModel",
            "radius": self.radius,
            "length": self.length,
            "mass": self.mass,
            "gravity": self.gravity,
            "gamma": self.gamma,
        }

    @property
    def summary(self) -> str:
        """``a = …, L = …, γ = …`` (a pendulum has no spring and no paraboloid)."""
        return f"a = {self.radius:g} m, L = {self.length:g} m, γ = {self.gamma:g}"

    # -- the System (the equations below) ---------------------------------------------------------
    @property
    def state_size(self) -> int:
        """(η, ζ, η̇, ζ̇): 4."""
        return 4

    @property
    def fastest_frequency(self) -> float:
        """ω_s, rad/s."""
        return self.omega

    def initial_state(self, initial: Initial = None) -> FloatArray:
        """(η, ζ, η̇, ζ̇) as for a BauerModel, inside min(1, L/a) (the tank and below the hinge)."""
        return preset_state(initial, self.omega, limit=self.max_displacement)

    def prepare(self, motion: Excitation | TankMotion | None) -> tuple[System, Any]:
        """The lateral excitation (the pendulum's tank does not pitch)."""
        return self, as_excitation(motion)  # type: ignore[arg-type]  # as_excitation names a TankMotion in its error

    def rhs(self, motion: Excitation) -> Callable[[float, Sequence[float] | FloatArray], list[float]]:
        return make_rhs(self, motion)

    def wall(self, motion: Excitation) -> Callable[[float, FloatArray], float]:
        # The reference run stops a hair inside the domain (WALL_MARGIN).
        return disc_wall(self.max_displacement * (1.0 - WALL_MARGIN), 1)

    def fields(self, motion: Excitation, t: FloatArray, states: FloatArray, **reported: Any) -> dict[str, Any]:
        """The bob's rise and its force on the tank from the equations (the rise unless reported: ``vertical``)."""
        (vertical,) = self._reported(reported, ("vertical",))
        return _fields(self, motion, t, states, vertical=vertical)

    def equivalent_bauer(self) -> BauerModel:
        """The third-order equivalent: C = a/L, α = ½ (a/L)², p = 2 (:func:`sloshsim.response.hb_equivalent`)."""
        lam = self.radius / self.length
        return BauerModel(
            radius=self.radius,
            omega=self.omega,
            C=lam,
            alpha=0.5 * lam * lam,
            gamma=self.gamma,
            order=2,
            mass=self.mass,
            gravity=self.gravity,
        )

    def exact_rotary_backbone(self, amplitude: FloatArray) -> FloatArray:
        """The conical pendulum: ν² = 1/sqrt(1 − (a/L)² A²) (NaN beyond the hinge's plane)."""
        lam2 = self.ratio**2
        A = np.asarray(amplitude, dtype=float)
        with np.errstate(invalid="ignore"):
            return np.asarray(np.sqrt(1.0 / np.sqrt(1.0 - lam2 * A * A)))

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
        """:func:`flow_with_monodromy` of this model."""
        return flow_with_monodromy(self, excitation, state0, t0, t1, rtol=rtol, atol=atol)


def _check_model(model: PendulumModel) -> None:
    if not isinstance(model, PendulumModel):
        raise ValueError(f"model must be a PendulumModel (got {type(model).__name__})")


# -- equations ----------------------------------------------------------------


def _accel(lam2: float, w2: float, d: float, F: _Num, e: _Num, z: _Num, de: _Num, dz: _Num) -> tuple[_Num, _Num]:
    """q̈ from scalar (real or complex) arithmetic, so that complex steps differentiate it."""
    r2 = e * e + z * z
    s2 = 1.0 - lam2 * r2
    beta = lam2 / s2
    qqd = e * de + z * dz
    k = beta * (de * de + dz * dz + beta * qqd * qqd) + w2 / s2**0.5
    g1 = F - k * e
    g2 = -k * z
    proj = lam2 * (e * g1 + z * g2)
    return g1 - proj * e - d * de, g2 - proj * z - d * dz


def _consts(model: PendulumModel) -> tuple[float, float, float]:
    return model.ratio**2, model.omega**2, 2.0 * model.omega * model.gamma


def _forcing_fn(model: PendulumModel, excitation: Excitation) -> Callable[[float], float]:
    inv_a = 1.0 / model.radius
    if isinstance(excitation, Harmonic):
        amp = excitation.frequency**2 * excitation.amplitude * inv_a
        Om = excitation.frequency
        return lambda t: amp * math.cos(Om * t)
    acc = excitation.acceleration
    return lambda t: -acc(t) * inv_a


#: The reference run stops where |q| reaches max_displacement·(1 − WALL_MARGIN):
#: the bob's equations in horizontal coordinates are singular at the hinge's
#: plane (|q| = L/a), which the solver can approach but never step across.
WALL_MARGIN = 1e-6


def make_rhs(
    model: PendulumModel, excitation: Excitation
) -> Callable[[float, Sequence[float] | FloatArray], list[float]]:
    """``f(t, s)`` for solve_ivp, s = (η, ζ, η̇, ζ̇)."""
    lam2, w2, d = _consts(model)
    forcing = _forcing_fn(model, excitation)

    def rhs(t: float, s: Sequence[float] | FloatArray) -> list[float]:
        e, z, de, dz = s
        if lam2 * (e * e + z * z) >= 1.0:
            # A trial stage at or beyond the hinge's horizontal plane, where the
            # equations are singular: NaN makes the solver reject the step and
            # shorten it, so the wall event is found from inside the domain
            # (reference.integrate lets NaN rates through beyond the wall).
            return [de, dz, math.nan, math.nan]
        a1, a2 = _accel(lam2, w2, d, forcing(t), e, z, de, dz)
        return [de, dz, a1, a2]

    return rhs


def acceleration(model: PendulumModel, state: ArrayLike, forcing: ArrayLike) -> FloatArray:
    """q̈ (..., 2) for states (..., 4) and F = −ÿ_T/a (broadcast)."""
    lam2, w2, d = _consts(model)
    s = np.asarray(state, dtype=float)
    a1, a2 = _accel(lam2, w2, d, np.asarray(forcing, dtype=float), s[..., 0], s[..., 1], s[..., 2], s[..., 3])
    return np.stack(np.broadcast_arrays(a1, a2), axis=-1)


def jacobian(model: PendulumModel, state: ArrayLike, forcing: float) -> FloatArray:
    """∂ṡ/∂s (4×4) by complex-step differentiation: exact to rounding (no subtraction)."""
    lam2, w2, d = _consts(model)
    s = np.asarray(state, dtype=float)
    h = 1e-30
    J = np.zeros((4, 4))
    J[0, 2] = J[1, 3] = 1.0
    for k in range(4):
        z = s.astype(complex)
        z[k] += 1j * h
        a1, a2 = _accel(lam2, w2, d, forcing, z[0], z[1], z[2], z[3])
        J[2, k] = a1.imag / h
        J[3, k] = a2.imag / h
    return J


def flow_with_monodromy(
    model: PendulumModel,
    excitation: Excitation,
    state0: ArrayLike,
    t0: float,
    t1: float,
    *,
    rtol: float = 1e-11,
    atol: float = 1e-13,
) -> tuple[FloatArray, FloatArray]:
    """State at ``t1`` and Φ(t1, t0), integrating the variational equations (DOP853)."""
    rhs = make_rhs(model, excitation)
    forcing = _forcing_fn(model, excitation)

    def var(t: float, y: FloatArray) -> FloatArray:
        s = y[:4]
        Phi = y[4:].reshape(4, 4)
        return np.concatenate([rhs(t, s), (jacobian(model, s, forcing(t)) @ Phi).ravel()])

    y0 = np.concatenate([np.asarray(state0, float), np.eye(4).ravel()])
    _check_start(var, t0, y0)
    sol = solve_ivp(var, (t0, t1), y0, method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"integration failed: {sol.message}")
    return sol.y[:4, -1], sol.y[4:, -1].reshape(4, 4)


def energy(model: PendulumModel, state: ArrayLike) -> FloatArray:
    """E = T + V per unit m_s a² (1/s²), vectorized; multiply by m_s a² for joules."""
    lam2, w2, _ = _consts(model)
    s = np.asarray(state, dtype=float)
    e, z, de, dz = s[..., 0], s[..., 1], s[..., 2], s[..., 3]
    s2 = 1.0 - lam2 * (e * e + z * z)
    qqd = e * de + z * dz
    return 0.5 * (de * de + dz * dz + lam2 / s2 * qqd * qqd) + w2 * (1.0 - np.sqrt(s2)) / lam2


def _fields(
    model: PendulumModel,
    excitation: Excitation,
    t: ArrayLike,
    states: ArrayLike,
    *,
    vertical: FloatArray | None = None,
) -> dict[str, Any]:
    """A Trajectory's fields; force on the tank from the equations at the engine's states."""
    t = np.asarray(t, dtype=float)
    states = np.asarray(states, dtype=float).reshape(len(t), 4)
    a, m, lam = model.radius, model.mass, model.ratio
    ydd = np.asarray(excitation.acceleration(t), dtype=float) * np.ones_like(t)
    qdd = acceleration(model, states, -ydd / a)
    q, dq = states[:, :2], states[:, 2:]
    r2 = np.sum(q * q, axis=1)
    s = np.sqrt(1.0 - lam * lam * r2)
    if vertical is None:
        vertical = a * (1.0 - s) / lam
    qqd = np.sum(q * dq, axis=1)
    # ḧ = aλ [(|q̇|² + q·q̈)/s + λ² (q·q̇)²/s³]
    hdd = a * lam * ((np.sum(dq * dq, axis=1) + np.sum(q * qdd, axis=1)) / s + lam * lam * qqd**2 / s**3)
    force = np.column_stack([-m * (ydd + a * qdd[:, 0]), -m * a * qdd[:, 1], -m * (hdd + model.gravity)])
    return {
        "t": t,
        "eta": states[:, 0],
        "zeta": states[:, 1],
        "eta_dot": states[:, 2],
        "zeta_dot": states[:, 3],
        "vertical": vertical,
        "force": force,
        "energy": m * a * a * energy(model, states),
        "tank": np.asarray(excitation.displacement(t), dtype=float) * np.ones_like(t),
    }


def simulate_reference(
    model: PendulumModel,
    excitation: Excitation | None = None,
    duration: float | None = None,
    *,
    initial: Initial = None,
    t_eval: ArrayLike | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: Literal["DOP853"] = "DOP853",
) -> Trajectory:
    """Integrate the pendulum's equations (module docstring) with DOP853.

    Parameters
    ----------
    model : PendulumModel
    excitation : Excitation or None
        Tank motion y_T(t) (None: still).
    duration : float
        s (> 0).
    initial : preset name or (η, ζ, η̇, ζ̇)
        As for :func:`sloshsim.reference.simulate`.
    t_eval : array, optional
        Output times in [0, duration]; default 50 per shortest period.
    rtol, atol : float
        solve_ivp tolerances.

    Returns
    -------
    Trajectory (engine ``"pendulum-reference"``)

    Raises
    ------
    SloshDivergence
        If |q| reaches min(1, L/a) (to :data:`WALL_MARGIN`) or the state becomes non-finite.
    """
    _check_model(model)
    from .reference import simulate

    return simulate(model, excitation, duration, initial=initial, t_eval=t_eval, rtol=rtol, atol=atol, method=method)
