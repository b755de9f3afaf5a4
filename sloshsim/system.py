"""The one interface every model implements, so that one driver runs them all.

:class:`System` is to sloshsim's models what scipy's ``OdeSolver`` is to its
integrators: a small abstract base whose docstring states the contract, with the
bookkeeping (sampling, checks) written once.  :class:`~sloshsim.BauerModel` (one
slosh mass), :class:`~sloshsim.LiquidModel` (the total liquid) and
:class:`~sloshsim.PendulumModel` (the spherical pendulum) implement it with their own
equations; :func:`sloshsim.reference.simulate` integrates any of them, a user's own
model included, and :func:`sloshsim.analog.simulate` builds the MuJoCo model of the
kinds it knows.

A leaf below the models: it imports only :mod:`sloshsim._integrate`.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar, cast

from ._integrate import IVP_METHODS, Initial, IVPMethod, Rhs, default_t_eval

if TYPE_CHECKING:
    from ._typing import ArrayLike, FloatArray
    from .excitation import Excitation
    from .model import BauerModel, LiquidModel
    from .motion import TankMotion

__all__ = ["System", "Motion", "check_model", "check_bauer"]

#: A tank motion as the models take it: an Excitation (lateral only), a TankMotion, or None (still).
Motion = Any


class System(abc.ABC):
    """A mechanical model of the liquid that the engines can run.

    The reference driver (:func:`sloshsim.reference.simulate`) relies on these rules;
    a subclass states its own equations through them.

    1. ``kind`` (class attribute): a short name, ``"bauer"``, ``"liquid"``,
       ``"pendulum"`` or a user's.  The MuJoCo engine's builders choose by it.
    2. ``state_size``: the length of the state vector s.  Its first four entries are
       the first slosh mass's (η, ζ, η̇, ζ̇), in units of the tank radius and 1/s:
       a :class:`~sloshsim.Trajectory` reads them.
    3. ``fastest_frequency``: the model's highest natural frequency, rad/s.  The
       default output samples 50 points per period of it or of the motion, whichever
       is shorter (:meth:`default_t_eval`).
    4. ``initial_state(initial)``: s at t = 0 from a preset of
       :data:`sloshsim._integrate.PRESETS`, numbers, or None (the default preset);
       a ValueError naming ``initial`` for anything else.
    5. ``prepare(motion)``: the (system, motion) pair the run integrates.  It checks
       the motion the model accepts (an Excitation, a TankMotion or None) and
       converts it to the form ``rhs`` takes; it may hand back another System that
       carries a motion this one cannot (a BauerModel under pitch: its one-mode
       LiquidModel, :meth:`as_liquid`).
    6. ``rhs(motion)``: ``f(t, s)`` for :func:`scipy.integrate.solve_ivp`.
    7. ``wall(motion)``: ``g(t, s)``, positive inside the model's domain, crossing zero
       downward at its wall (|q| = 1 for a slosh mass); ``wall_message`` says what
       reaching it means.  The run stops there with a
       :class:`~sloshsim.SloshDivergence` that carries the samples before it.
    8. ``fields(motion, t, states, **reported)``: the :class:`~sloshsim.Trajectory`
       fields (``eta`` … ``energy``, ``tank`` and the optional ones) from samples
       ``t`` (n,) and ``states`` (n, state_size).  An engine that measures a field
       itself (MuJoCo's force and moment sensors, the mass's height) passes it in
       ``reported``; the rest come from the equations.
    9. ``methods`` (class attribute): the :func:`~scipy.integrate.solve_ivp` methods
       the equations admit (default: all).

    The theory and the planners ask a model for what it has, and a model that has
    not got it says so with a ValueError: ``slosh_modes`` (its slosh masses as
    :class:`~sloshsim.BauerModel` objects), ``as_liquid()`` (the total liquid system
    it stands for), ``linearized()`` (C = α = 0), ``equivalent_bauer()`` (the Bauer
    model of the same harmonic balance), ``flow_with_monodromy`` (for exact periodic
    orbits) and ``to_dict()`` (what a saved Trajectory keeps).
    """

    kind: ClassVar[str] = ""
    methods: ClassVar[tuple[IVPMethod, ...]] = IVP_METHODS
    wall_message: ClassVar[str] = "a slosh mass reached the tank wall (|r| = a)"
    #: The ``engine`` name of the reference driver's Trajectory.
    reference_name: ClassVar[str] = "reference"

    # -- the contract ---------------------------------------------------------------------------
    @property
    @abc.abstractmethod
    def state_size(self) -> int:
        """Length of the state vector."""

    @property
    @abc.abstractmethod
    def fastest_frequency(self) -> float:
        """The highest natural frequency, rad/s."""

    @abc.abstractmethod
    def initial_state(self, initial: Initial = None) -> FloatArray:
        """The state at t = 0 (rule 4)."""

    @abc.abstractmethod
    def prepare(self, motion: Excitation | TankMotion | None) -> tuple[System, Any]:
        """The (system, motion) a run integrates (rule 5)."""

    @abc.abstractmethod
    def rhs(self, motion: Any) -> Rhs:
        """``f(t, s)`` under the prepared ``motion`` (rule 6)."""

    @abc.abstractmethod
    def wall(self, motion: Any) -> Callable[[float, FloatArray], float]:
        """The wall as an event function (rule 7)."""

    @abc.abstractmethod
    def fields(self, motion: Any, t: FloatArray, states: FloatArray, **reported: Any) -> dict[str, Any]:
        """The Trajectory's fields from samples (rule 8)."""

    @property
    def n_modes(self) -> int:
        """The number of slosh masses (1 unless the model has several modes)."""
        return 1

    @property
    def summary(self) -> str:
        """The model's parameters in one short line, for plot titles and overlays."""
        return type(self).__name__

    # -- what the theory may ask; a model that has not got it says so ---------------------------
    def _lacks(self, what: str) -> ValueError:
        return ValueError(f"model must be one that has {what} (got {type(self).__name__} of kind {self.kind!r})")

    @property
    def slosh_modes(self) -> tuple[BauerModel, ...]:
        """The slosh masses, one :class:`~sloshsim.BauerModel` per mode."""
        raise self._lacks("Bauer slosh masses (a BauerModel or a LiquidModel)")

    def as_liquid(self) -> LiquidModel:
        """The total liquid system this model stands for."""
        raise self._lacks("a total liquid system (a BauerModel or a LiquidModel)")

    def linearized(self) -> System:
        """The model with its slosh masses' nonlinearity removed (C = α = 0)."""
        raise self._lacks("Bauer slosh masses to linearize (a BauerModel or a LiquidModel)")

    def equivalent_bauer(self) -> BauerModel:
        """The one-mass Bauer model with this model's harmonic balance."""
        raise self._lacks("one slosh mass (a BauerModel or a PendulumModel)")

    def exact_rotary_backbone(self, amplitude: FloatArray) -> FloatArray:
        """ν of the steady free circular orbit of radius ``amplitude`` (in a), from the full equations."""
        raise ValueError("exact=True is for the rotary backbone of a PendulumModel")

    def flow_with_monodromy(
        self, excitation: Excitation, state0: ArrayLike, t0: float, t1: float, *, rtol: float, atol: float
    ) -> tuple[FloatArray, FloatArray]:
        """The state at ``t1`` from ``state0`` at ``t0`` and the monodromy Φ(t1, t0)."""
        raise self._lacks("one slosh mass (a BauerModel or a PendulumModel)")

    def to_dict(self) -> dict[str, Any]:
        """The parameters, with ``"type"``: the class name."""
        raise self._lacks("a saved form")

    # -- bookkeeping written once -----------------------------------------------------------------
    def _reported(self, reported: dict[str, Any], allowed: tuple[str, ...]) -> tuple[Any, ...]:
        """The values of ``allowed`` in ``reported`` (None where absent); a TypeError for any other name."""
        unknown = sorted(set(reported) - set(allowed))
        if unknown:
            raise TypeError(
                f"{type(self).__name__}.fields takes reported {', '.join(allowed)} (got {', '.join(unknown)})"
            )
        return tuple(reported.get(name) for name in allowed)

    def default_t_eval(
        self, motion: Excitation | TankMotion | None, duration: float, per_period: int = 50
    ) -> FloatArray:
        """``per_period`` samples per shortest period (the model's fastest or the motion's) over [0, duration]."""
        return default_t_eval(self, motion, duration, per_period=per_period)

    def check_method(self, method: str) -> IVPMethod:
        """``method`` if the equations admit it (rule 9), else a ValueError naming it."""
        if method not in self.methods:
            allowed = ", ".join(map(repr, self.methods))
            raise ValueError(f"method must be one of {allowed} for a {type(self).__name__} (got {method!r})")
        return method


def check_model(model: object) -> System:
    """``model`` if it is a :class:`System`, else a ValueError naming it."""
    if not isinstance(model, System):
        raise ValueError(
            "model must be a System: a BauerModel, a LiquidModel, a PendulumModel or a model of "
            f"your own that implements sloshsim.system.System (got {type(model).__name__})"
        )
    return model


def check_bauer(model: object, name: str = "model") -> BauerModel:
    """``model`` if it is one Bauer slosh mass (a System of kind ``"bauer"``), else a ValueError naming ``name``.

    For the theory written for eqs. (2.12–2.13) alone (Floquet analysis, continuation,
    the exact free orbits): a model of another kind is refused rather than converted.
    """
    if not isinstance(model, System) or model.kind != "bauer":
        raise ValueError(f"{name} must be a BauerModel (got {type(model).__name__})")
    return cast("BauerModel", model)
