"""The reference engine: eqs. (2.12–2.13) integrated by scipy (MODEL.md §4).

Independent of MuJoCo: it is what every MuJoCo result is checked against.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Literal, Protocol, TypeAlias, TypedDict, Unpack, get_args

import numpy as np
from scipy.integrate import solve_ivp

from . import _validate as v
from . import engines
from ._typing import ArrayLike, FloatArray
from .dynamics import acceleration, energy, make_rhs
from .errors import SloshDivergence
from .excitation import Excitation, as_excitation
from .model import BauerModel
from .trajectory import Trajectory

if TYPE_CHECKING:
    from .motion import TankMotion
    from .pendulum import PendulumModel

__all__ = [
    "simulate",
    "simulate_bauer",
    "initial_state",
    "integrate",
    "check_t_eval",
    "PRESETS",
    "PERTURBATION",
    "default_t_eval",
    "assemble",
    "solve_piecewise",
]

#: Size of the out-of-plane seed of the default start: ζ(0) = 1e-6 (i.e. 1e-6 a).
#: A perfectly planar start stays planar forever (ζ ≡ 0 solves eq. 2.13), so a
#: stability question needs a seed; 1e-6 is far below any amplitude of interest
#: and far above the integrator's error.
PERTURBATION = 1e-6
#: Amplitude of the swirl seeds, 1e-3 a.
SWIRL_SEED = 1e-3

#: A start preset of :func:`initial_state` (one of :data:`PRESETS`).
Preset: TypeAlias = Literal["perturbed", "rest", "swirl+", "swirl-"]
PRESETS: tuple[Preset, ...] = get_args(Preset)
#: What ``initial`` takes: a preset, the 4 numbers (η, ζ, η̇, ζ̇), or None (the default preset).
Initial: TypeAlias = Preset | ArrayLike | None
#: The integrators of :func:`scipy.integrate.solve_ivp`.
IVPMethod: TypeAlias = Literal["RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA"]
#: ``f(t, s)``: the state's rates, as :func:`scipy.integrate.solve_ivp` calls it.
Rhs: TypeAlias = Callable[[float, FloatArray], Sequence[float] | FloatArray]


class ReferenceOptions(TypedDict, total=False):
    """The keywords :func:`simulate` passes on to every built-in reference engine."""

    initial: Initial
    t_eval: ArrayLike | None
    rtol: float
    atol: float
    method: IVPMethod


class EngineModel(Protocol):
    """A model an engine can be registered for (:mod:`sloshsim.engines`): it names its kind."""

    @property
    def kind(self) -> str: ...


def initial_state(model: BauerModel | PendulumModel, initial: Initial = None) -> FloatArray:
    """(η, ζ, η̇, ζ̇) from ``initial``: a preset name, a 4-sequence, or None.

    Presets: ``"perturbed"`` (default) rest plus ζ = PERTURBATION;
    ``"rest"`` exactly at rest (stays planar); ``"swirl+"`` / ``"swirl-"`` a
    small circular seed η = SWIRL_SEED, ζ̇ = ±SWIRL_SEED·ω_s (clockwise /
    counter-clockwise seen from above, i.e. positive / negative η ζ̇ − ζ η̇:
    see :attr:`sloshsim.Trajectory.angular_momentum`).
    """
    if initial is None:
        initial = "perturbed"
    if isinstance(initial, str):
        v.choice("initial", initial, PRESETS)
        w = model.omega
        return {
            "perturbed": np.array([0.0, PERTURBATION, 0.0, 0.0]),
            "rest": np.zeros(4),
            "swirl+": np.array([SWIRL_SEED, 0.0, 0.0, SWIRL_SEED * w]),
            "swirl-": np.array([SWIRL_SEED, 0.0, 0.0, -SWIRL_SEED * w]),
        }[initial]
    s = np.asarray(initial, dtype=float)
    if s.shape != (4,) or not np.all(np.isfinite(s)):
        raise ValueError(f"initial must be a preset {PRESETS} or 4 finite numbers (η, ζ, η̇, ζ̇) (got {initial!r})")
    if s[0] ** 2 + s[1] ** 2 >= 1.0:
        raise ValueError(f"initial displacement must lie inside the tank, |(η, ζ)| < 1 (got {np.hypot(s[0], s[1]):g})")
    return s


def default_t_eval(
    model: BauerModel | PendulumModel,
    excitation: Excitation | TankMotion,
    duration: float,
    t0: float = 0.0,
    per_period: int = 50,
) -> FloatArray:
    """Samples at ``per_period`` points per shortest period (natural or forcing)."""
    fastest = max(model.omega, getattr(excitation, "max_frequency", 0.0) or 0.0)
    dt = 2.0 * math.pi / fastest / per_period
    n = int(math.ceil(duration / dt)) + 1
    return np.linspace(t0, t0 + duration, n)


def check_t_eval(t_eval: ArrayLike, t0: float, t1: float) -> FloatArray:
    """``t_eval`` as a float array; ValueError unless 1-D, finite, strictly increasing, within [t0, t1]."""
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or t_eval.size == 0 or not np.all(np.isfinite(t_eval)):
        raise ValueError(f"t_eval must be a non-empty 1-D array of finite times (got shape {t_eval.shape})")
    if np.any(np.diff(t_eval) <= 0):
        raise ValueError("t_eval must be strictly increasing")
    # Times a rounding error outside the span (np.arange(0, 25, 0.01)[-1] is
    # 24.990000000000002 for a 24.99 s run) are the span's ends.
    slack = 64 * np.finfo(float).eps * max(abs(t0), abs(t1), 1.0)
    if t_eval[0] < t0 - slack or t_eval[-1] > t1 + slack:
        raise ValueError(f"t_eval must lie in [{t0:g}, {t1:g}] s, the run's span (got [{t_eval[0]:g}, {t_eval[-1]:g}])")
    if t_eval[0] < t0 or t_eval[-1] > t1:
        t_eval = t_eval.copy()
        t_eval[0], t_eval[-1] = max(t_eval[0], t0), min(t_eval[-1], t1)
    return t_eval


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
    """A :class:`Trajectory` from states (n, 4); vertical and force from the equations unless given."""
    t = np.asarray(t, dtype=float)
    states = np.asarray(states, dtype=float).reshape(len(t), 4)
    a = model.radius
    m = model.mass
    ydd = np.asarray(excitation.acceleration(t), dtype=float) * np.ones_like(t)
    qdd = acceleration(model, states, -ydd / a)
    q, dq = states[:, :2], states[:, 2:]
    if vertical is None:
        vertical = 0.5 * model.C * a * np.sum(q * q, axis=1)
    if force is None:
        zdd = model.C * a * (np.sum(q * qdd, axis=1) + np.sum(dq * dq, axis=1))
        force = np.column_stack([-m * (ydd + a * qdd[:, 0]), -m * a * qdd[:, 1], -m * (zdd + model.gravity)])
    return Trajectory(
        t=t,
        eta=states[:, 0],
        zeta=states[:, 1],
        eta_dot=states[:, 2],
        zeta_dot=states[:, 3],
        vertical=vertical,
        force=force,
        energy=m * a * a * energy(model, states),
        tank=np.asarray(excitation.displacement(t), dtype=float) * np.ones_like(t),
        model=model,
        excitation=excitation,
        engine=engine,
        meta=meta or {},
    )


def simulate(
    model: EngineModel,
    excitation: Excitation | TankMotion | None = None,
    duration: float | None = None,
    **options: Unpack[ReferenceOptions],
) -> Trajectory:
    """Integrate the reference equations of ``model`` from t = 0 to ``duration`` (s).

    The engine is the one registered for the model's kind (:mod:`sloshsim.engines`):
    :func:`simulate_bauer` for a :class:`~sloshsim.BauerModel` (eqs. 2.12–2.13),
    :func:`sloshsim.total.simulate` for a :class:`~sloshsim.LiquidModel`,
    :func:`sloshsim.pendulum.simulate_reference` for a
    :class:`~sloshsim.PendulumModel`.  ``excitation`` is an Excitation or a
    :class:`~sloshsim.TankMotion`; ``options`` (initial, t_eval, rtol, atol,
    method) are the engine's.
    """
    return engines.simulate("reference", model, excitation, duration, **options)


def simulate_bauer(
    model: BauerModel,
    excitation: Excitation | TankMotion | None = None,
    duration: float | None = None,
    *,
    initial: Initial = None,
    t_eval: ArrayLike | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: IVPMethod = "DOP853",
) -> Trajectory:
    """Integrate eqs. (2.12–2.13) of one slosh mass from t = 0 to ``duration`` (s).

    Parameters
    ----------
    model : BauerModel
    excitation : Excitation, TankMotion or None
        Prescribed tank motion (None: the tank stands still).  A pitching
        TankMotion runs the one-mode total system (:func:`sloshsim.total.simulate`
        of ``LiquidModel.from_bauer(model)``).
    duration : float
        Length of the run, s (> 0).
    initial : str or sequence of 4 floats, optional
        (η, ζ, η̇, ζ̇) at t = 0 in physical time, or a preset (see
        :func:`initial_state`); default: rest plus ζ = 1e-6.
    t_eval : array, optional
        Output times within [0, duration]; default 50 per shortest period.
    rtol, atol : float
        Tolerances of :func:`scipy.integrate.solve_ivp` (DOP853 by default).

    Returns
    -------
    Trajectory

    Raises
    ------
    SloshDivergence
        If the state or the equations' rates become non-finite (e.g. a NaN or
        infinite excitation) or the mass passes the wall (|q| = 1); the
        trajectory up to that time is attached.
    """
    if not isinstance(model, BauerModel):
        raise ValueError(f"model must be a BauerModel (got {type(model).__name__})")
    from .motion import TankMotion

    if isinstance(excitation, TankMotion):
        if excitation.pitches or excitation.pivot != 0.0:
            from . import total
            from .liquid import LiquidModel

            return total.simulate(
                LiquidModel.from_bauer(model),
                excitation,
                duration,
                initial=initial,
                t_eval=t_eval,
                rtol=rtol,
                atol=atol,
                method=method,
            )
        excitation = excitation.lateral
    excitation = as_excitation(excitation)
    if duration is None:
        raise ValueError("duration must be given, a finite number > 0 (s)")
    duration = v.positive("duration", duration)
    v.positive("rtol", rtol)
    v.positive("atol", atol)
    s0 = initial_state(model, initial)
    t_eval = default_t_eval(model, excitation, duration) if t_eval is None else check_t_eval(t_eval, 0.0, duration)

    return integrate(
        make_rhs(model, excitation),
        s0,
        duration,
        t_eval,
        rtol=rtol,
        atol=atol,
        method=method,
        limit=1.0,
        assemble=lambda t, states: assemble(model, excitation, t, states),
        wall="the slosh mass reached the tank wall (|r| = a)",
        breaks=excitation.breakpoints,
    )


def solve_piecewise(
    fun: Rhs,
    t_span: tuple[float, float],
    y0: FloatArray,
    *,
    t_eval: FloatArray,
    breaks: Sequence[float] = (),
    events: Callable[[float, FloatArray], float] | None = None,
    **options: Any,
) -> Any:
    """:func:`scipy.integrate.solve_ivp` restarted at each of ``breaks`` inside ``t_span``.

    Where the rates' forcing has a corner (a piecewise polynomial's knot, where the
    jerk or a higher derivative jumps) an explicit Runge-Kutta step that straddles it
    has an error its embedded estimate does not measure: the step control stays blind
    to it and the run's error is no longer set by ``rtol`` and ``atol`` (on a shaped
    move it came to 100-1000 times the tolerance, at a size that changed with the
    CPU's rounding).  Restarting at the corners puts every step on one smooth piece.

    Returns solve_ivp's result, with ``t`` and ``y`` at ``t_eval`` joined over the
    pieces; a terminal event or a failure on one piece ends the run there (its
    ``status``, ``message`` and ``t_events``).  Without breaks inside the span it
    is one solve_ivp call, unchanged.
    """
    t0, t1 = float(t_span[0]), float(t_span[1])
    eps = 1e-12 * max(1.0, abs(t0), abs(t1))
    cuts: list[float] = []
    for b in sorted(float(b) for b in breaks):
        if t0 + eps < b < t1 - eps and (not cuts or b > cuts[-1] + eps):
            cuts.append(b)
    if not cuts:
        return solve_ivp(fun, (t0, t1), y0, t_eval=t_eval, events=events, **options)
    t_eval = np.asarray(t_eval, dtype=float)
    edges = [t0, *cuts, t1]
    ts: list[FloatArray] = []
    ys: list[FloatArray] = []
    y = np.asarray(y0, dtype=float)
    sol: Any = None
    for i, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
        last = i == len(edges) - 2
        te = t_eval[(t_eval >= a) & ((t_eval <= b) if last else (t_eval < b))]
        # the piece's end is always sampled: it starts the next piece
        te_run = te if last else np.append(te, b)
        sol = solve_ivp(fun, (a, b), y, t_eval=te_run, events=events, **options)
        n = len(sol.t) if last or sol.status != 0 else len(sol.t) - 1
        ts.append(sol.t[:n])
        ys.append(sol.y[:, :n])
        if sol.status != 0 or not sol.success:
            break
        y = sol.y[:, -1]
    sol.t = np.concatenate(ts)
    sol.y = np.concatenate(ys, axis=1)
    return sol


def integrate(
    rhs: Rhs,
    s0: FloatArray,
    duration: float,
    t_eval: FloatArray,
    *,
    rtol: float,
    atol: float,
    method: IVPMethod,
    limit: float | None = None,
    event: Callable[[float, FloatArray], float] | None = None,
    assemble: Callable[[FloatArray, FloatArray], Trajectory],
    wall: str,
    breaks: Sequence[float] = (),
) -> Trajectory:
    """``solve_ivp`` from 0 to ``duration`` with the wall as a terminal event.

    The integration restarts at ``breaks`` (the excitation's ``breakpoints``, see
    :func:`solve_piecewise`).

    The wall is |q| = ``limit`` for the first two state components, or
    ``event(t, s)`` crossing zero downward if given.  ``assemble(t, states)``
    turns the samples into a Trajectory.  A run that reaches the wall
    (``wall`` says what that means) or turns non-finite raises
    :class:`SloshDivergence` carrying the finite samples before it.
    """
    if event is None:
        if limit is None:
            raise ValueError("limit or event must be given (got neither)")
        lim2 = limit * limit

        def event(t: float, s: FloatArray) -> float:
            return lim2 - (s[0] * s[0] + s[1] * s[1])

    # solve_ivp reads these attributes of the event function; mypy does not model attributes set on a function.
    event.terminal = True  # type: ignore[attr-defined]
    event.direction = -1  # type: ignore[attr-defined]
    # From non-finite rates at its first point solve_ivp takes a NaN first step and
    # rejects it for ever (a NaN or infinite excitation at t = 0); later ones only
    # shorten its steps until it fails, which the checks below turn into a divergence.
    s0 = np.asarray(s0, dtype=float)
    if np.all(np.isfinite(s0)) and event(0.0, s0) > 0.0 and not np.all(np.isfinite(rhs(0.0, s0))):
        at0 = np.asarray(t_eval, dtype=float)
        at0 = at0[at0 <= 0.0]
        raise SloshDivergence(
            "the equations' rates are non-finite at t = 0 s from a finite state inside the wall "
            "(is the tank motion's acceleration NaN or infinite there?)",
            0.0,
            assemble(at0, np.tile(s0, (len(at0), 1))),
        )
    sol = solve_piecewise(
        rhs, (0.0, duration), s0, t_eval=t_eval, breaks=breaks, method=method, rtol=rtol, atol=atol, events=event
    )
    states = sol.y.T
    finite = np.all(np.isfinite(states), axis=1)
    if sol.status == 1 or not sol.success or not np.all(finite):
        good = np.cumprod(finite).astype(bool)
        partial = assemble(sol.t[good], states[good])
        if sol.status == 1:
            assert sol.t_events is not None  # set whenever events are given (they always are)
            raise SloshDivergence(wall, float(sol.t_events[0][0]), partial)
        t_bad = float(sol.t[~good][0]) if np.any(~good) else float(partial.t[-1] if len(partial) else 0.0)
        raise SloshDivergence(f"non-finite state ({sol.message})", t_bad, partial)
    return assemble(sol.t, states)


engines.register("reference", "bauer", simulate_bauer)
