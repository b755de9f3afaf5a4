"""The reference engine: any model's equations integrated by scipy (docs/model.md §4).

Independent of MuJoCo: it is what every MuJoCo result is checked against.
:func:`simulate` is the one reference driver.  It runs any
:class:`~sloshsim.system.System` (a :class:`~sloshsim.BauerModel` by eqs.
2.12–2.13, a :class:`~sloshsim.LiquidModel` by the total system's equations, a
:class:`~sloshsim.PendulumModel`, or a user's own model) with the checks, the
sampling, the restarts at the motion's corners and the wall event written once
(:mod:`sloshsim._integrate`).  The toolkit's names (:func:`initial_state`,
:func:`check_t_eval`, :func:`default_t_eval`, :func:`integrate` …) are re-exported
here for the code that imports them from this module.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypedDict, Unpack, cast

import numpy as np

from ._integrate import (
    IVP_METHODS,
    PERTURBATION,
    PRESETS,
    SWIRL_SEED,
    Initial,
    IVPMethod,
    Preset,
    Rhs,
    check_run,
    check_t_eval,
    default_t_eval,
    integrate,
    solve_piecewise,
)
from ._typing import ArrayLike, FloatArray
from .system import System, check_bauer, check_model
from .trajectory import Trajectory

if TYPE_CHECKING:
    from .excitation import Excitation
    from .model import BauerModel
    from .motion import TankMotion
    from .trajectory import TrajectoryModel

__all__ = [
    "simulate",
    "simulate_bauer",
    "check_model",
    "initial_state",
    "integrate",
    "check_t_eval",
    "PRESETS",
    "PERTURBATION",
    "SWIRL_SEED",
    "Preset",
    "Initial",
    "IVPMethod",
    "IVP_METHODS",
    "Rhs",
    "default_t_eval",
    "assemble",
    "solve_piecewise",
]


class ReferenceOptions(TypedDict, total=False):
    """The keywords :func:`simulate` takes besides the model, the motion and the duration."""

    initial: Initial
    t_eval: ArrayLike | None
    rtol: float
    atol: float
    method: IVPMethod


def initial_state(model: System, initial: Initial = None) -> FloatArray:
    """The model's state at t = 0 from ``initial``: a preset name, numbers, or None.

    For one slosh mass (η, ζ, η̇, ζ̇): ``"perturbed"`` (default) rest plus ζ =
    PERTURBATION; ``"rest"`` exactly at rest (stays planar); ``"swirl+"`` /
    ``"swirl-"`` a small circular seed η = SWIRL_SEED, ζ̇ = ±SWIRL_SEED·ω_s (clockwise /
    counter-clockwise seen from above, i.e. positive / negative η ζ̇ − ζ η̇: see
    :attr:`sloshsim.Trajectory.angular_momentum`).  See :meth:`System.initial_state`.
    """
    return check_model(model).initial_state(initial)


def assemble(
    model: BauerModel,
    excitation: Excitation,
    t: ArrayLike,
    states: ArrayLike,
    *,
    engine: str = "reference",
    vertical: FloatArray | None = None,
    force: FloatArray | None = None,
    meta: dict[str, Any] | None = None,
) -> Trajectory:
    """A :class:`Trajectory` of one slosh mass from states (n, 4); vertical and force
    from the equations unless given (:meth:`BauerModel.fields`)."""
    t = np.asarray(t, dtype=float)
    got = model.fields(excitation, t, np.asarray(states, dtype=float), vertical=vertical, force=force)
    return Trajectory(**got, model=model, excitation=excitation, engine=engine, meta=meta or {})


def simulate(
    model: System,
    excitation: Excitation | TankMotion | None = None,
    duration: float | None = None,
    *,
    initial: Initial = None,
    t_eval: ArrayLike | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: IVPMethod = "DOP853",
) -> Trajectory:
    """Integrate the equations of ``model`` from t = 0 to ``duration`` (s).

    Parameters
    ----------
    model : System
        A :class:`~sloshsim.BauerModel` (eqs. 2.12–2.13), a
        :class:`~sloshsim.LiquidModel` (the total system, exact pitch kinematics), a
        :class:`~sloshsim.PendulumModel`, or any :class:`~sloshsim.system.System`.
    excitation : Excitation, TankMotion or None
        Prescribed tank motion (None: the tank stands still).  A BauerModel under a
        pitching TankMotion runs as its one-mode LiquidModel (:meth:`System.prepare`).
    duration : float
        Length of the run, s (> 0).
    initial : str, numbers or None
        The state at t = 0 in physical time, or a preset (:func:`initial_state`);
        default: rest plus ζ = 1e-6.  A LiquidModel also takes an (N, 4) array.
    t_eval : array, optional
        Output times within [0, duration]; default 50 per shortest period (the
        model's fastest natural one or the motion's).
    rtol, atol : float
        Tolerances of :func:`scipy.integrate.solve_ivp`.
    method : str
        Its method (DOP853 by default; a model may admit fewer).

    Returns
    -------
    Trajectory

    Raises
    ------
    SloshDivergence
        If the state or the equations' rates become non-finite (e.g. a NaN or
        infinite excitation) or a mass reaches the model's wall (|q| = 1); the
        trajectory up to that time is attached.
    """
    system, motion = check_model(model).prepare(excitation)
    duration = check_run(duration, rtol, atol)
    method = system.check_method(method)
    s0 = system.initial_state(initial)
    t_eval = system.default_t_eval(motion, duration) if t_eval is None else check_t_eval(t_eval, 0.0, duration)
    name = system.reference_name

    def build(t: FloatArray, states: FloatArray) -> Trajectory:
        got = system.fields(motion, t, states)
        return Trajectory(**got, model=cast("TrajectoryModel", system), excitation=motion, engine=name)

    return integrate(
        system.rhs(motion),
        s0,
        duration,
        t_eval,
        rtol=rtol,
        atol=atol,
        method=method,
        event=system.wall(motion),
        assemble=build,
        wall=system.wall_message,
        breaks=motion.breakpoints,
    )


def simulate_bauer(
    model: BauerModel,
    excitation: Excitation | TankMotion | None = None,
    duration: float | None = None,
    **options: Unpack[ReferenceOptions],
) -> Trajectory:
    """:func:`simulate` of a :class:`~sloshsim.BauerModel` (a ValueError for any other model)."""
    return simulate(check_bauer(model), excitation, duration, **options)
