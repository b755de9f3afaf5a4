"""The integration toolkit every reference engine shares (the role of scipy's ``_ivp/common.py``).

A leaf: it imports no model.  It holds what a run of any :class:`~sloshsim.system.System`
needs around :func:`scipy.integrate.solve_ivp`: the start presets (:data:`PRESETS`,
:func:`preset_state`), the checks of a run's duration, tolerances and output times
(:func:`check_run`, :func:`check_t_eval`, :func:`default_t_eval`), the restart at an
excitation's corners (:func:`solve_piecewise`) and the one driver with the wall as a
terminal event (:func:`integrate`), whose :class:`~sloshsim.SloshDivergence` always
carries the partial run.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Literal, Protocol, TypeAlias, get_args

import numpy as np
from scipy.integrate import solve_ivp

from . import _validate as v
from ._typing import ArrayLike, FloatArray
from .errors import SloshDivergence

if TYPE_CHECKING:
    from .excitation import Excitation
    from .motion import TankMotion
    from .trajectory import Trajectory

__all__ = [
    "PERTURBATION",
    "SWIRL_SEED",
    "PRESETS",
    "Preset",
    "Initial",
    "IVPMethod",
    "IVP_METHODS",
    "Rhs",
    "preset_state",
    "check_run",
    "disc_wall",
    "check_t_eval",
    "default_t_eval",
    "default_spacing",
    "solve_piecewise",
    "integrate",
]

#: Size of the out-of-plane seed of the default start: ζ(0) = 1e-6 (i.e. 1e-6 a).
#: A perfectly planar start stays planar forever (ζ ≡ 0 solves eq. 2.13), so a
#: stability question needs a seed; 1e-6 is far below any amplitude of interest
#: and far above the integrator's error.
PERTURBATION = 1e-6
#: Amplitude of the swirl seeds, 1e-3 a.
SWIRL_SEED = 1e-3

#: A start preset (one of :data:`PRESETS`).
Preset: TypeAlias = Literal["perturbed", "rest", "swirl+", "swirl-"]
PRESETS: tuple[Preset, ...] = get_args(Preset)
#: What ``initial`` takes: a preset, the 4 numbers (η, ζ, η̇, ζ̇), or None (the default preset).
Initial: TypeAlias = Preset | ArrayLike | None
#: The integrators of :func:`scipy.integrate.solve_ivp`.
IVPMethod: TypeAlias = Literal["RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA"]
IVP_METHODS: tuple[IVPMethod, ...] = get_args(IVPMethod)
#: ``f(t, s)``: the state's rates, as :func:`scipy.integrate.solve_ivp` calls it.
Rhs: TypeAlias = Callable[[float, FloatArray], Sequence[float] | FloatArray]


class _Timed(Protocol):
    """What :func:`default_t_eval` reads of a model: its fastest natural frequency (rad/s)."""

    @property
    def fastest_frequency(self) -> float: ...


def preset_state(initial: Initial, omega: float, limit: float = 1.0) -> FloatArray:
    """(η, ζ, η̇, ζ̇) of one slosh mass of natural frequency ``omega`` from ``initial``.

    Presets: ``"perturbed"`` (default, also for None) rest plus ζ = PERTURBATION;
    ``"rest"`` exactly at rest (stays planar); ``"swirl+"`` / ``"swirl-"`` a small
    circular seed η = SWIRL_SEED, ζ̇ = ±SWIRL_SEED·ω (clockwise / counter-clockwise
    seen from above, i.e. positive / negative η ζ̇ − ζ η̇: see
    :attr:`sloshsim.Trajectory.angular_momentum`).  Four numbers must be finite with
    the displacement inside ``limit`` (the tank wall, |(η, ζ)| < 1, unless the
    model's domain is smaller).
    """
    if initial is None:
        initial = "perturbed"
    if isinstance(initial, str):
        v.choice("initial", initial, PRESETS)
        return {
            "perturbed": np.array([0.0, PERTURBATION, 0.0, 0.0]),
            "rest": np.zeros(4),
            "swirl+": np.array([SWIRL_SEED, 0.0, 0.0, SWIRL_SEED * omega]),
            "swirl-": np.array([SWIRL_SEED, 0.0, 0.0, -SWIRL_SEED * omega]),
        }[initial]
    s = np.asarray(initial, dtype=float)
    if s.shape != (4,) or not np.all(np.isfinite(s)):
        raise ValueError(f"initial must be a preset {PRESETS} or 4 finite numbers (η, ζ, η̇, ζ̇) (got {initial!r})")
    if s[0] ** 2 + s[1] ** 2 >= 1.0:
        raise ValueError(f"initial displacement must lie inside the tank, |(η, ζ)| < 1 (got {np.hypot(s[0], s[1]):g})")
    if limit < 1.0 and math.hypot(s[0], s[1]) >= limit:
        raise ValueError(
            f"initial displacement |q| = {math.hypot(s[0], s[1]):g} must be < "
            f"{limit:g} (inside the tank and below the hinge)"
        )
    return s


def check_run(duration: float | None, rtol: float, atol: float) -> float:
    """``duration`` as a float; ValueError naming the parameter unless duration, rtol, atol are > 0."""
    if duration is None:
        raise ValueError("duration must be given, a finite number > 0 (s)")
    duration = v.positive("duration", duration)
    v.positive("rtol", rtol)
    v.positive("atol", atol)
    return duration


#: The most numbers (samples x state values) a run's default sampling keeps: some 800 MB in
#: each copy the integrator and the Trajectory make.  Longer runs pass the samples they need
#: (``t_eval``); the command line's cap is lower (``cli._common.MAX_RUN_VALUES``).
MAX_DEFAULT_VALUES = 100_000_000


def default_t_eval(
    model: _Timed | float,
    excitation: Excitation | TankMotion | None,
    duration: float,
    t0: float = 0.0,
    per_period: int = 50,
) -> FloatArray:
    """Samples at ``per_period`` points per shortest period: the model's fastest natural
    one (``model.fastest_frequency``, or a frequency in rad/s) or the motion's.

    Raises
    ------
    ValueError
        Naming ``duration`` (and the longest that fits) if the samples times the model's
        state size exceed :data:`MAX_DEFAULT_VALUES`, before anything is allocated.
    """
    spacing = default_spacing(model, excitation, per_period)
    n = math.ceil(duration / spacing) + 1
    width = 4 if isinstance(model, (int, float)) else int(getattr(model, "state_size", 4) or 4)
    if n * width > MAX_DEFAULT_VALUES:
        longest = (MAX_DEFAULT_VALUES // width - 1) * spacing
        unit = 10.0 ** (math.floor(math.log10(longest)) - 3)
        longest = math.floor(longest / unit) * unit  # four digits, rounded down: it fits
        raise ValueError(
            f"duration must be at most {longest:.4g} s at the default sampling ({per_period} samples per "
            f"shortest period, {spacing:.3g} s apart; got {duration:g} s: {n:.3g} samples of {width} values, "
            f"over {MAX_DEFAULT_VALUES:.0e} numbers); pass t_eval with the samples you need"
        )
    return np.linspace(t0, t0 + duration, int(n))


def default_spacing(model: _Timed | float, excitation: Excitation | TankMotion | None, per_period: int = 50) -> float:
    """The time between samples of :func:`default_t_eval`, s (what a run's length costs, before it is run)."""
    natural = float(model) if isinstance(model, (int, float)) else model.fastest_frequency
    fastest = max(natural, getattr(excitation, "max_frequency", 0.0) or 0.0)
    return 2.0 * math.pi / fastest / per_period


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


def disc_wall(limit: float, n_masses: int) -> Callable[[float, FloatArray], float]:
    """The wall |q| = ``limit`` as an event function: limit² − max_n |q_n|² over the masses'
    (η, ζ), the first two entries of each block of four (positive inside)."""
    lim2 = limit * limit
    if n_masses == 1:

        def one(t: float, s: FloatArray) -> float:
            return lim2 - (s[0] * s[0] + s[1] * s[1])

        return one

    def many(t: float, s: FloatArray) -> float:
        return lim2 - max(s[4 * n] ** 2 + s[4 * n + 1] ** 2 for n in range(n_masses))

    return many


def integrate(
    rhs: Rhs,
    s0: FloatArray,
    duration: float,
    t_eval: FloatArray,
    *,
    rtol: float,
    atol: float,
    method: IVPMethod,
    event: Callable[[float, FloatArray], float],
    assemble: Callable[[FloatArray, FloatArray], Trajectory],
    wall: str,
    breaks: Sequence[float] = (),
) -> Trajectory:
    """``solve_ivp`` from 0 to ``duration`` with the wall as a terminal event.

    The integration restarts at ``breaks`` (the excitation's ``breakpoints``, see
    :func:`solve_piecewise`).

    The wall is ``event(t, s)`` crossing zero downward (:func:`disc_wall` for slosh
    masses on their discs).  ``assemble(t, states)``
    turns the samples into a Trajectory.  A run that reaches the wall
    (``wall`` says what that means) or turns non-finite raises
    :class:`SloshDivergence` carrying the finite samples before it.
    """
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
