"""rest_to_rest: the shortest (or a given-duration) move that leaves the liquid still.

Checks the input, picks the spline's resolution, solves first on the linearized
modes (C = α = 0: a smooth quadratic-like problem from the minimum-jerk start)
and then on the nonlinear ones from there, makes the end state and the bounds
exact, and predicts the slosh with an engine; a bound that cannot be met ends
in a ValueError naming it and the best reachable value.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Literal, TypedDict, overload

import numpy as np

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..errors import SloshDivergence
from ..model import BauerModel
from ..motion import PITCH_WARNING
from ._optimize import (
    MIN_JERK_PEAK_ACCELERATION,
    MIN_JERK_PEAK_VELOCITY,
    STEPS_PER_INTERVAL,
    STEPS_PER_PERIOD,
    WALL,
    Basis,
    Problem,
    Solution,
)
from ._path import Path, spline_path
from ._result import ENGINES, Engine, Move, PlanarMove, PlannedMove, TiltedMove, predict
from ._rigid import RigidMove, peak_lean
from ._shoot import Kind
from ._wave import Model, modes_of

if TYPE_CHECKING:
    from .._typing import Tank

__all__ = ["rest_to_rest", "bound_limited_time", "family_time", "lean_acceleration", "KNOTS_PER_PERIOD"]

#: Spline intervals per period of the fastest mode (at least MIN_INTERVALS over the move).
KNOTS_PER_PERIOD = 4.0
MIN_INTERVALS = 10
MAX_INTERVALS = 96
#: Smoothness weights of a tilted move's pitch, in the order solved (the last is the result's).
TILT_WEIGHTS = (1e-1, 1e-2, 1e-3)
#: The shortest move's duration falls by at most this factor per solve, in at most MAX_T_STEPS solves.
T_STEP = 0.8
MAX_T_STEPS = 12
#: SLSQP iterations allowed for each lower pitch weight.
LOWERING_ITERATIONS = 60
#: Largest constraint violation of an accepted solution (constraints scaled to order 1).
TOLERANCE = 1e-7
#: The engine's run must confirm the bounds: a predicted peak or residual above them (the
#: shooting's RK4 against the engine) makes the planner refine its steps and tighten its
#: margins, up to REFINEMENTS times.
REFINEMENTS = 2
#: residual=None asks every mode at rest: the engine's run must show below this fraction of the peak wave.
AT_REST = 1e-5
#: ... or below this fraction of the tank radius (a move that raises almost no wave: a lean about the
#: slosh mass's height raises 1e-17 m, whose residual is the engine's round-off).
AT_REST_FLOOR = 1e-9


class _Options(TypedDict):
    """The bounds and settings every :class:`Problem` of one planning gets (its keywords)."""

    tank: Tank | None
    pivot: float
    max_velocity: float | None
    max_acceleration: float | None
    max_wave: float | None
    residual: float | None
    max_tilt: float | None
    turn: float | Path | None
    lean: bool


def bound_limited_time(
    distance: float, max_velocity: float | None = None, max_acceleration: float | None = None
) -> float:
    """The shortest rest-to-rest time any path can have within the bounds, s (no slosh).

    Bang-bang 2√(D/a) or trapezoidal D/v + v/a acceleration; D/v with a rate bound
    alone; 0 with neither.
    """
    D = abs(float(distance))
    if max_acceleration is None:
        return D / max_velocity if max_velocity is not None else 0.0
    if max_velocity is None or D * max_acceleration <= max_velocity**2:
        return 2.0 * math.sqrt(D / max_acceleration)
    return D / max_velocity + max_velocity / max_acceleration


def family_time(
    basis: Basis,
    target: ArrayLike,
    max_velocity: float | None = None,
    max_acceleration: float | None = None,
    *,
    rtol: float = 1e-9,
) -> float:
    """The shortest duration of a path of ``basis``'s family within the bounds (no slosh), s.

    For each axis, a duration T is feasible when some coefficients meet s'(1) = 0, s(1) = D/L
    and the convex-hull bounds |c_j| <= a T²/L, |d_j| <= v T/L: a linear program (HiGHS);
    the shortest T is found by bisection between the bang-bang time and the minimum-jerk
    move's (which is in the family).
    """
    from scipy.optimize import linprog

    target = np.atleast_1d(np.asarray(target, dtype=float))
    L = float(np.max(np.abs(target)))
    free = np.arange(1, basis.nb - 1)
    A_eq = np.array([basis.integral[free], basis.moment[free]])
    Rv = basis.rate_hull[1:-1, free]
    K = len(free)

    def feasible(T: float, u: float) -> bool:
        bounds: list[tuple[float | None, float | None]] = [(None, None)] * K
        A_ub, b_ub = None, None
        if max_acceleration is not None:
            lim = max_acceleration * T * T / L
            bounds = [(-lim, lim)] * K
        if max_velocity is not None:
            lim = max_velocity * T / L
            A_ub, b_ub = np.vstack([Rv, -Rv]), np.full(2 * len(Rv), lim)
        res = linprog(np.zeros(K), A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=[0.0, u], bounds=bounds, method="highs")
        return res.status == 0

    out = 0.0
    for d in target:
        if d == 0.0:
            continue
        lo = bound_limited_time(d, max_velocity, max_acceleration)
        hi = max(lo, 1e-12)
        while not feasible(hi, d / L):
            hi *= 1.25
        while hi - lo > rtol * hi:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if feasible(mid, d / L) else (mid, hi)
        out = max(out, hi)
    return out


def _optional_positive(name: str, value: float | None) -> float | None:
    return None if value is None else v.positive(name, value)


def _distance(distance: ArrayLike) -> FloatArray:
    arr = np.asarray(distance, dtype=float) if not isinstance(distance, (str, bytes)) else None
    if arr is not None and arr.ndim == 0:
        return np.array([v.positive("distance", float(arr))])
    if arr is None or arr.shape not in ((2,), (3,)) or not np.all(np.isfinite(arr)) or not np.any(arr != 0):
        raise ValueError(
            f"distance must be a finite number > 0 (m), a 2-vector (along y, across) or a 3-vector "
            f"(along y, across, up) with a nonzero length (got {distance!r})"
        )
    return arr


def _turn(turn: float | Path | None, duration: float | None) -> tuple[float | Path | None, float | None]:
    """(the turn as the Problem takes it: a nonzero angle, a Path or None; the duration)."""
    if turn is None:
        return None, duration
    if isinstance(turn, Path):
        if turn.start != 0.0:
            raise ValueError(f"turn must be a Path that starts at t = 0 (got one starting at {turn.start!r} s)")
        if duration is not None and abs(duration - turn.end) > 1e-12 * turn.end:
            raise ValueError(
                f"duration must be the turn Path's own, {turn.end!r} s, or None (the move then takes it): a "
                f"given turn fixes the move's time course (got {duration!r} s)"
            )
        return turn, turn.end
    if isinstance(turn, bool) or not isinstance(turn, (int, float, np.floating, np.integer)):
        raise ValueError(f"turn must be an angle in rad (a finite number) or a plan.Path (got {turn!r})")
    ang = v.finite("turn", float(turn))
    return (ang if ang != 0.0 else None), duration


def lean_acceleration(max_tilt: float, horizontal_axes: int, vertical: bool, gravity: float) -> float:
    """The per-axis acceleration bound that keeps a leaning tank within ``max_tilt``, m/s².

    The lean tilts the axis from the vertical by atan(|p̈_h| / (g + z̈)); with |ẍ|, |ÿ|, |z̈| <= A,
    |p̈_h| <= √k A (k horizontal axes planned) and g + z̈ >= g − A (if z is planned), so
    A = g tan(max_tilt) / (√k + tan(max_tilt) [z planned]).
    """
    tn = math.tan(max_tilt)
    return gravity * tn / (math.sqrt(horizontal_axes) + (tn if vertical else 0.0))


def _resolution(modes: Sequence[BauerModel], T: float) -> tuple[int, int]:
    """(spline intervals M, RK4 steps n) for a move of up to ``T`` s."""
    w_max = max(m.omega * math.sqrt(1.0 + m.alpha) for m in modes)
    periods = T * w_max / (2.0 * math.pi)
    M = int(min(MAX_INTERVALS, max(MIN_INTERVALS, math.ceil(KNOTS_PER_PERIOD * periods) + 4)))
    n = int(max(STEPS_PER_PERIOD * periods, STEPS_PER_INTERVAL * M, 60))
    return M, int(math.ceil(n))


@overload
def rest_to_rest(
    model: Model,
    distance: float,
    *,
    duration: float | None = None,
    max_velocity: float | None = None,
    max_acceleration: float | None = None,
    max_wave: float | None = None,
    residual: float | None = None,
    tilt: Literal[False] = False,
    engine: Engine = "reference",
    max_tilt: None = None,
    pivot: float = 0.0,
    tank: Tank | None = None,
    turn: None = None,
    lean: Literal[False] = False,
) -> Move: ...
@overload
def rest_to_rest(
    model: Model,
    distance: float,
    *,
    duration: float | None = None,
    max_velocity: float | None = None,
    max_acceleration: float | None = None,
    max_wave: float | None = None,
    residual: float | None = None,
    tilt: Literal[True],
    engine: Engine = "reference",
    max_tilt: float | None = None,
    pivot: float = 0.0,
    tank: Tank | None = None,
    turn: None = None,
    lean: Literal[False] = False,
) -> TiltedMove: ...
@overload
def rest_to_rest(
    model: Model,
    distance: Sequence[float],
    *,
    duration: float | None = None,
    max_velocity: float | None = None,
    max_acceleration: float | None = None,
    max_wave: float | None = None,
    residual: float | None = None,
    tilt: Literal[False] = False,
    engine: Engine = "reference",
    max_tilt: None = None,
    pivot: float = 0.0,
    tank: Tank | None = None,
    turn: None = None,
    lean: Literal[False] = False,
) -> PlanarMove: ...
@overload
def rest_to_rest(
    model: Model,
    distance: ArrayLike,
    *,
    duration: float | None = None,
    max_velocity: float | None = None,
    max_acceleration: float | None = None,
    max_wave: float | None = None,
    residual: float | None = None,
    tilt: bool = False,
    engine: Engine = "reference",
    max_tilt: float | None = None,
    pivot: float = 0.0,
    tank: Tank | None = None,
    turn: float | Path | None = None,
    lean: bool = False,
) -> Move | TiltedMove | PlanarMove | RigidMove: ...
def rest_to_rest(
    model: Model,
    distance: ArrayLike,
    *,
    duration: float | None = None,
    max_velocity: float | None = None,
    max_acceleration: float | None = None,
    max_wave: float | None = None,
    residual: float | None = None,
    tilt: bool = False,
    engine: Engine = "reference",
    max_tilt: float | None = None,
    pivot: float = 0.0,
    tank: Tank | None = None,
    turn: float | Path | None = None,
    lean: bool = False,
) -> Move | TiltedMove | PlanarMove | RigidMove:
    """The shortest move over ``distance`` (or the move of ``duration``) that leaves the liquid still.

    Solved on the nonlinear model: a cubic-spline acceleration profile and, when
    ``duration`` is None, the duration itself are the unknowns of SLSQP; every
    evaluation shoots the slosh modes through the move with their sensitivities
    (the reference engine's equations, RK4).  The result's ``predicted`` slosh is
    then that of a run of ``engine``.

    Parameters
    ----------
    model : BauerModel or LiquidModel
        Every slosh mode of it is brought to rest.
    distance : float, (2,) or (3,) floats
        m, > 0 along the excitation axis y; a 2-vector (along y, across) plans a
        move in the plane (both axes free, the bounds per axis); a 3-vector (along y,
        across, up: world Y, X, Z) a move in space (a RigidMove; z planned when nonzero).
    duration : float, optional
        s (> 0).  None: the shortest move; then max_velocity, max_acceleration or
        max_wave must bound it.
    max_velocity, max_acceleration : float, optional
        |ẏ| (m/s) and |ÿ| (m/s²) on the whole path (per axis in the plane).
    max_wave : float, optional
        Largest wall wave height during the move, m (> 0).
    residual : float, optional
        Largest wall wave height after the move, m (> 0): the free-swing bound
        Σ_n (a/K_n) r_n of the end state.  None: every mode ends at rest (zero residual).
    tilt : bool
        Also plan the tank's pitch (a straight move of a LiquidModel or BauerModel):
        the result is a TankMotion.
    engine : ``"reference"`` or ``"mujoco"``
        The engine whose run gives ``predicted``.
    max_tilt : float, optional
        |φ| bound of a tilted move, or the lean's tilt from the vertical, rad (default 10°,
        the PitchWarning threshold).
    pivot : float
        Pitch axis height above the quiescent c.g., m (tilt; of a RigidMove the pivot, the
        axes of its turn and lean; default 0).
    tank : optional
        The tank of a BauerModel, for the wave-height conversion (default: the
        cylinder's (2.7) with the model's frequency; a LiquidModel's own tank).
    turn : float or Path, optional
        Rotation about the tank's own (vertical) axis, RigidMotion's roll, rad: an angle is
        planned from rest to rest as one more spline of the path's family (no rate bound); a
        Path is followed as given (its time course fixed: ``duration`` must be None or its
        own).  The result is a RigidMove.
    lean : bool
        Lean the tank into the apparent gravity p̈ + g e_Z (pitch and yaw in closed form from
        the planned acceleration, inside the shooting); the tilt stays within ``max_tilt``
        through a per-axis acceleration bound (:func:`lean_acceleration`).  A RigidMove.

    Returns
    -------
    Move, TiltedMove, PlanarMove or RigidMove
        An excitation (Prescribed, TankMotion) or a move in the plane, with
        ``predicted`` (peak and residual wave, m) and ``info`` (the optimizer's report).

    Raises
    ------
    ValueError
        Bad input (naming the parameter, its value and the valid range); a duration
        below what the bounds allow; a bound that cannot be met (naming it and the
        best reachable value).
    """
    t_start = time.perf_counter()
    modes = modes_of(model)
    target = _distance(distance)
    duration = _optional_positive("duration", duration)
    if not isinstance(lean, bool):
        raise ValueError(f"lean must be True or False (got {lean!r})")
    turn_in, duration = _turn(turn, duration)
    rigid = len(target) == 3 or turn is not None or lean
    if rigid and len(target) == 3 and target[2] == 0.0:
        target = target[:2]  # a move that does not lift plans no vertical axis
    planar = len(target) == 2 and not rigid
    vmax = _optional_positive("max_velocity", max_velocity)
    amax = _optional_positive("max_acceleration", max_acceleration)
    mwave = _optional_positive("max_wave", max_wave)
    resid = _optional_positive("residual", residual)
    engine = v.choice("engine", engine, ENGINES)
    if not isinstance(tilt, bool):
        raise ValueError(f"tilt must be True or False (got {tilt!r})")
    if tilt and rigid:
        raise ValueError(
            f"tilt must be False with a turn, a lean or a 3-vector distance (got turn={turn!r}, lean={lean!r}, "
            f"distance={distance!r}): a RigidMove's pitch is its lean"
        )
    if tilt and planar:
        raise ValueError(
            "tilt must be False for a move in the plane (distance a 2-vector): the tank pitches "
            "about one axis, normal to a straight move"
        )
    pivot = v.finite("pivot", pivot)
    if max_tilt is not None and not (tilt or lean):
        raise ValueError(
            f"max_tilt bounds a tilted or leaning move; give tilt=True or lean=True with it (got max_tilt={max_tilt!r})"
        )
    tmax = (
        (PITCH_WARNING if max_tilt is None else v.in_range("max_tilt", max_tilt, 0.0, math.pi / 2, closed=False))
        if tilt or lean
        else None
    )
    amax_given = amax
    if lean:
        assert tmax is not None
        cap = lean_acceleration(tmax, min(len(target), 2), len(target) == 3, modes[0].gravity)
        amax = cap if amax is None else min(amax, cap)
    if rigid:
        from ..motion import MAX_PIVOT

        pivot = v.in_range("pivot", pivot, -MAX_PIVOT, MAX_PIVOT)
    if mwave is not None and resid is not None and resid > mwave:
        resid = mwave  # the wave after the move is a wave too
    L = float(np.max(np.abs(target)))
    T_bound = max(bound_limited_time(d, vmax, amax) for d in target)
    lean_note = (
        f" (max_tilt={tmax!r} rad of the lean caps it at {amax:.6g} m/s²)" if lean and amax != amax_given else ""
    )
    if duration is not None and duration < T_bound:
        raise ValueError(
            f"duration must be at least {T_bound:.6g} s, the shortest any path takes within "
            f"max_velocity={vmax} m/s and max_acceleration={amax} m/s²{lean_note} (got {duration!r} s)"
        )
    if duration is None and vmax is None and amax is None and mwave is None:
        raise ValueError(
            "duration must be given, or a bound that makes the shortest move finite: max_velocity, "
            "max_acceleration or max_wave (got none of them)"
        )
    kind: Kind = "rigid" if rigid else "planar" if planar else "tilt" if tilt else "lateral"
    opts = _Options(
        tank=tank,
        pivot=pivot,
        max_velocity=vmax,
        max_acceleration=amax,
        max_wave=mwave,
        residual=resid,
        max_tilt=tmax if tilt else None,
        turn=turn_in,
        lean=lean,
    )

    if duration is not None:
        T_guess = duration
    else:
        T_guess = _shortest_min_jerk(modes, model, L, vmax, amax, mwave, kind, opts)
    T_span = max(T_guess, duration or 0.0) * (1.0 if duration is not None else 1.6)
    M, n = _resolution(modes, T_span)
    # The path family's own shortest time within the bounds (acceleration continuous, the bounds on
    # the convex hull) is a little over the bang-bang or trapezoid time and nears it as the spline
    # refines: a duration close to the bounds' limit gets the intervals it needs.
    bounded = vmax is not None or amax is not None
    T_family = family_time(Basis(M), target, vmax, amax) if bounded else 0.0
    while duration is not None and duration < T_family and M < MAX_INTERVALS:
        M = min(MAX_INTERVALS, int(math.ceil(1.5 * M)))
        n = max(n, STEPS_PER_INTERVAL * M)
        T_family = family_time(Basis(M), target, vmax, amax)
    if duration is not None and duration < T_family:
        raise ValueError(
            f"duration must be at least {T_family:.6g} s within max_velocity={vmax} m/s and max_acceleration="
            f"{amax} m/s²{lean_note}: the shortest path of the planner's family (acceleration continuous, zero at both ends; "
            f"{M} spline intervals) takes that, any path at all {T_bound:.6g} s (got {duration!r} s)"
        )
    T_bound = max(T_bound, T_family)

    def build(linear: bool, M: int = M, n: int = n) -> Problem:
        return Problem(model, modes, kind, target, M=M, n=n, linear=linear, **opts)

    lin, non = build(True), build(False)
    x0 = np.concatenate(lin.min_jerk_coefficients() + ([np.zeros(lin.Kt)] if kind == "tilt" else []))
    if kind == "tilt":
        assert tmax is not None  # set whenever tilt is
        x0[lin.K : lin.K + lin.Kt] = _tilt_start(lin, x0[: lin.K], T_guess, tmax)
    free_time = duration is None
    T_lo = max(T_bound, 1e-3 * modes[0].natural_period)
    T_bounds = (T_lo, 20.0 * max(T_guess, T_lo))
    iters = []
    if free_time:
        x0 = np.append(x0, T_guess)
    # A tilted move's pitch is nearly free (many pitch histories serve): its smoothness weight
    # starts high, where SLSQP converges, and is lowered in steps from each solution; a step
    # that does not converge leaves the previous weight's move (info["tilt_weight"]).
    weights = TILT_WEIGHTS if kind == "tilt" else (TILT_WEIGHTS[-1],)
    T_fixed = None if free_time else duration

    def solve(prob: Problem, x: FloatArray, w: float, maxiter: int = 200) -> Solution:
        if not free_time:
            out = prob.solve(x, T_fixed, tilt_weight=w, maxiter=maxiter)
            iters.append(out.nit)
            return out
        # The duration may fall by at most T_STEP per solve: SLSQP's first steps otherwise drop it
        # to the bang-bang time, where the linearized constraints are inconsistent and it stops.
        # While that floor binds, the solve is repeated from its solution with a lower one.
        for _ in range(MAX_T_STEPS):
            lo = max(T_bounds[0], T_STEP * float(x[-1]))
            out = prob.solve(x, None, T_bounds=(lo, T_bounds[1]), T_ref=T_guess, tilt_weight=w, maxiter=maxiter)
            iters.append(out.nit)
            if out.violation >= TOLERANCE or lo <= T_bounds[0] or out.T > lo * (1.0 + 1e-6):
                return out
            x = out.x
        return out

    if free_time:
        # The shortest move starts from a feasible point: the linearized modes brought to rest at
        # the starting duration (a few iterations).  From the minimum-jerk move itself SLSQP's first
        # step can drop T to the bang-bang time, where the linearized constraints are inconsistent.
        first = lin.solve(x0[:-1], T_guess, tilt_weight=weights[0])
        iters.append(first.nit)
        if first.violation < TOLERANCE:
            x0 = np.append(first.x, T_guess)
    sol = solve(lin, x0, weights[0])
    best, weight = None, weights[0]
    for w in weights:
        # Lowering the weight is a refinement: it gets fewer iterations than the first solve.
        trial = solve(non, sol.x if best is None else best.x, w, 200 if best is None else LOWERING_ITERATIONS)
        if trial.violation >= TOLERANCE:
            if best is None:
                trial = _rescue(non, trial, duration, resid, mwave)
                iters.append(trial.nit)
                best, weight = trial, w
            break
        best, weight = trial, w
    assert best is not None  # the first weight's solve gives one (or _rescue raises)
    sol = best
    # Warm refinements: the engine's run must confirm the optimizer's residual and peak.
    move = _predicted(model, _make_move(non, sol.x, T_fixed, kind, vmax, amax), engine, tank)
    refine = 0
    while refine < REFINEMENTS and not _confirmed(move, resid, mwave, modes[0].radius):
        refine += 1
        M2, n2 = M, 2 * non.n
        non = build(False, M=M2, n=n2)
        margin = 1.0 - 0.02 * refine
        if mwave is not None:
            non.max_wave = mwave * margin
        if resid is not None:
            non.residual = resid * margin
        sol = non.solve(sol.x, T_fixed, T_bounds=T_bounds, T_ref=T_guess, tilt_weight=weight)
        iters.append(sol.nit)
        if not (sol.violation < TOLERANCE):
            sol = _rescue(non, sol, duration, resid, mwave)
            iters.append(sol.nit)
        move = _predicted(model, _make_move(non, sol.x, T_fixed, kind, vmax, amax), engine, tank)
    if not _confirmed(move, resid, mwave, modes[0].radius):
        p = move.predicted
        if mwave is not None and p["peak_wave_m"] > mwave:
            name, got, asked = "max_wave", p["peak_wave_m"], mwave
        else:
            name, got = "residual", p["residual_wave_m"]
            asked = resid if resid is not None else max(AT_REST * p["peak_wave_m"], AT_REST_FLOOR * modes[0].radius)
        raise ValueError(
            f"{name} must be met in the {engine} engine's run of the planned move: it gives "
            f"{got:.6g} m against {asked:.6g} m after {REFINEMENTS} refinements of the shooting; "
            f"give {name} at least {got:.4g} m"
        )
    info = {
        "iterations": iters,
        "intervals": M,
        "steps": non.n,
        "refinements": refine,
        "optimizer_message": sol.message,
        "constraint_violation": sol.violation,
        "bound_limited_time_s": T_bound,
        "initial_duration_s": T_guess,
        "duration_s": move.duration,
        "max_velocity": vmax,
        "max_acceleration": amax,
        "max_wave": mwave,
        "residual": resid,
        "max_tilt": tmax,
        "tilt_weight": weight if kind == "tilt" else None,
        "turn_rad": move.turn if isinstance(move, RigidMove) else None,
        "lean": lean,
        "peak_lean_rad": peak_lean(move) if isinstance(move, RigidMove) and lean else None,
        "planning_time_s": time.perf_counter() - t_start,
        "kind": kind,
    }
    return replace(move, info=info)


def _predicted(model: Model, move: PlannedMove, engine: Engine, tank: Tank | None) -> PlannedMove:
    """``move`` predicted by ``engine``; a run that reaches the tank wall is a ValueError."""
    try:
        return predict(model, move, engine=engine, tank=tank)
    except SloshDivergence as exc:
        raise ValueError(
            f"max_wave must bound this move: in the {engine} engine's run a slosh mass reaches the "
            f"tank wall ({exc}); give max_wave or a longer duration"
        ) from None


def _confirmed(
    move: Move | TiltedMove | PlanarMove | RigidMove, resid: float | None, mwave: float | None, radius: float
) -> bool:
    p = move.predicted
    ok = True
    if resid is not None:
        ok &= p["residual_wave_m"] <= resid
    else:
        # At rest: to the shooting's accuracy, a small fraction of the wave the move raised.
        ok &= p["residual_wave_m"] <= max(AT_REST * p["peak_wave_m"], AT_REST_FLOOR * radius)
    if mwave is not None:
        ok &= p["peak_wave_m"] <= mwave
    return bool(ok)


def _tilt_start(prob: Problem, c: FloatArray, T: float, tmax: float) -> FloatArray:
    """Pitch coefficients of φ ≈ ÿ/g (tilting into the acceleration), clipped to the tilt bound."""
    tau = np.linspace(0.0, 1.0, 8 * prob.basis.nb)
    ydd = prob.L / T**2 * (prob.basis.design(tau)[:, prob.free] @ c)
    phi = np.clip(ydd / prob.ma.g, -0.9 * tmax, 0.9 * tmax)
    B = prob.basis.design(tau)[:, prob.free_tilt]
    d, *_ = np.linalg.lstsq(B, phi, rcond=None)
    return np.clip(d, -0.95 * tmax, 0.95 * tmax)


def _shortest_min_jerk(
    modes: Sequence[BauerModel],
    model: Model,
    L: float,
    vmax: float | None,
    amax: float | None,
    mwave: float | None,
    kind: Kind,
    opts: _Options,
) -> float:
    """The shortest minimum-jerk move within the bounds: the start of the search for the shortest move."""
    T = 0.0
    if vmax is not None:
        T = max(T, MIN_JERK_PEAK_VELOCITY * L / vmax)
    if amax is not None:
        T = max(T, math.sqrt(MIN_JERK_PEAK_ACCELERATION * L / amax))
    if mwave is not None:
        # The linear modes' peak wave falls as the move slows: double T until it fits.
        T = max(T, 0.5 * modes[0].natural_period)
        for _ in range(12):
            M, n = _resolution(modes, T)
            prob = Problem(model, modes, "lateral", np.array([L]), M=M, n=n, linear=True, tank=opts["tank"])
            x = np.concatenate(prob.min_jerk_coefficients())
            X, S = prob.evaluate(x, T)
            W, _ = prob._wave_rows(X, S)
            if float(np.max(np.abs(W))) <= mwave:
                break
            T *= 1.5
    return T


def _make_move(
    prob: Problem, x: FloatArray, T_fixed: float | None, kind: Kind, vmax: float | None, amax: float | None
) -> Move | TiltedMove | PlanarMove | RigidMove:
    """The Move (TiltedMove, PlanarMove) of the solution: end state exact, bounds exact."""
    cs, d, T = prob.split(x, T_fixed)
    A_rows = [prob.basis.integral[prob.free], prob.basis.moment[prob.free]]
    A = np.array(A_rows)
    paths = []
    for k, c in enumerate(cs):
        # Project onto s'(1) = 0, s(1) = D_k/L exactly (SLSQP meets them to its tolerance).
        b = np.array([0.0, prob.unit[k]])
        c = c - A.T @ np.linalg.solve(A @ A.T, A @ c - b)
        paths.append(spline_path(prob.full(c), T, prob.scales[k], knots=prob.basis.knots))
    # Bounds: the hull keeps them to SLSQP's tolerance; a path over by that (or round-off) is run
    # slower until its exact peaks are within them.
    for _ in range(8):
        stretch = 1.0
        for p in paths[: prob.n_trans]:
            if amax is not None:
                stretch = max(stretch, math.sqrt(p.peak_acceleration / amax))
            if vmax is not None:
                stretch = max(stretch, p.peak_velocity / vmax)
        if stretch == 1.0:
            break
        stretch = stretch * (1.0 + 4e-16) + 1e-16
        paths = [_retime(p, stretch) for p in paths]
        T = T * stretch
    method = "optimized"
    if kind == "rigid":
        world: list[Path | None] = [None, None, None]
        for k, p in zip((1, 0, 2), paths[: prob.n_trans]):
            world[k] = p
        turn = paths[prob.n_trans] if prob.turn is not None else prob.turn_path
        return RigidMove.from_paths(
            world[0], world[1], world[2], turn, lean=prob.lean, pivot=prob.ma.pivot, gravity=prob.ma.g, method=method
        )
    if kind == "planar":
        return PlanarMove(
            Move.from_path(paths[0], method=method), Move.from_path(paths[1], method=method), method=method
        )
    if kind == "lateral":
        return Move.from_path(paths[0], method=method)
    tilt = _tilt_path(prob, d, T)
    return TiltedMove(
        lateral=Move.from_path(paths[0], method=method),
        pitch=Move.from_path(tilt, method="tilt"),
        pivot=prob.ma.pivot,
        method="optimized+tilt",
    )


def _retime(path: Path, stretch: float) -> Path:
    """The same path run ``stretch`` times slower (rates / stretch, accelerations / stretch²)."""
    from scipy.interpolate import PPoly

    pp = path.ppoly
    k = pp.c.shape[0] - 1
    powers = np.arange(k, -1, -1)
    return Path(PPoly(pp.c / stretch ** powers[:, None], pp.x * stretch))


def _tilt_path(prob: Problem, d: FloatArray, T: float) -> Path:
    from scipy.interpolate import BSpline, PPoly

    spl = BSpline(prob.basis.knots, prob.full_tilt(d), 3, extrapolate=False)
    pp = PPoly.from_spline(spl.tck)
    x = pp.x
    sel = (x[:-1] >= 0.0) & (x[1:] <= 1.0) & (np.diff(x) > 0)
    c = pp.c[:, sel]
    k = c.shape[0] - 1
    powers = np.arange(k, -1, -1)
    return Path(PPoly(c / T ** powers[:, None], np.append(x[:-1][sel], 1.0) * T))


def _rescue(prob: Problem, sol: Solution, duration: float | None, resid: float | None, mwave: float | None) -> Solution:
    """A failed solve: the path of least residual if it meets the bound, else the ValueError naming it.

    With a fixed duration the smallest reachable residual within the bounds is solved for
    from where SLSQP stopped; a path that reaches it and meets ``residual`` (or, without
    one, leaves the liquid at rest to 1e-6 of the radius) is the answer.
    """
    if duration is not None:
        saved = prob.residual
        prob.residual = None
        try:
            least = prob.minimize_residual(sol.x[: prob.n_params(False)], duration)
        finally:
            prob.residual = saved
        best = least.residual
        enough = resid if resid is not None else 1e-6 * prob.ma.a
        if least.violation < TOLERANCE and best <= enough:
            return least
        if prob._wall(least.x, duration)[0] < -TOLERANCE:
            raise ValueError(
                f"duration {duration:g} s is too short: within the bounds every path of it drives a slosh mass "
                f"beyond {WALL:g} of the tank radius (the model's domain); give a longer duration"
            )
        if resid is not None and best > resid:
            raise ValueError(
                f"residual must be reachable: {resid:.4g} m cannot be met in {duration:g} s within the "
                f"bounds; the smallest reachable residual is {best:.4g} m"
            )
        if resid is None and best > enough:
            raise ValueError(
                f"duration {duration:g} s is too short to leave the liquid at rest within the bounds "
                f"(the smallest reachable residual wave is {best:.4g} m); give a longer duration or a "
                f"residual of at least that"
            )
    if mwave is not None:
        raise ValueError(
            f"max_wave must be reachable: {mwave:.4g} m cannot be kept (the optimizer stopped at a "
            f"constraint violation of {sol.violation:.3g}: {sol.message})"
        )
    raise ValueError(
        f"the bounds cannot be met together (the optimizer stopped at a constraint violation of "
        f"{sol.violation:.3g}: {sol.message}); relax max_velocity, max_acceleration or residual"
    )
