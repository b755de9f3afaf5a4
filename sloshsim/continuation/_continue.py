"""The public continuations: the planar branch, the rotary branches born on it, those seeded from harmonic balance."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Literal, TypedDict, Unpack

import numpy as np

from .. import _validate as v
from .._typing import FloatArray
from ..system import check_bauer
from ._branch import Branch, BranchEnd, BranchKind, ContinuationError, Event, EventKind
from ._periodmap import _derivatives, to_unit
from ._tracer import _correct, _Point, _solve_fixed_nu, _Tracer

if TYPE_CHECKING:
    from ..model import BauerModel

# -- public API ------------------------------------------------------------------


def _check_common(model: BauerModel, forcing: float, nu_range: tuple[float, float]) -> tuple[float, float, float]:
    check_bauer(model)
    forcing = v.positive("forcing", forcing)
    if len(nu_range) != 2:
        raise ValueError(f"nu_range must be (low, high) (got {nu_range!r})")
    lo = v.positive("nu_range[0]", nu_range[0])
    hi = v.positive("nu_range[1]", nu_range[1])
    if not hi > lo:
        raise ValueError(f"nu_range must have high > low (got {nu_range!r})")
    return forcing, lo, hi


class ContinuationOptions(TypedDict, total=False):
    """The continuation options a caller may give (:func:`planar_branch`), each optional."""

    tol: float
    max_iter: int
    ds: float
    ds_min: float
    ds_max: float
    dnu_max: float
    r_max: float
    max_points: int
    steps: int


class _Options(TypedDict):
    """The continuation options completed by the defaults and checked: the keywords of ``_Tracer``."""

    tol: float
    max_iter: int
    ds: float
    ds_min: float
    ds_max: float
    dnu_max: float
    r_max: float
    max_points: int
    steps: int


_DEFAULTS: dict[str, float] = dict(
    tol=1e-11, max_iter=8, ds=0.01, ds_min=1e-6, ds_max=0.03, dnu_max=0.004, r_max=0.9, max_points=2000, steps=64
)


def planar_branch(
    model: BauerModel,
    forcing: float,
    nu_range: tuple[float, float] = (0.7, 1.3),
    *,
    start: Literal["low", "high"] = "low",
    **options: Unpack[ContinuationOptions],
) -> Branch:
    """Continue the planar (ζ ≡ 0) periodic branch across ``nu_range``.

    Parameters
    ----------
    model : BauerModel
    forcing : float
        f = y0/a (> 0).
    nu_range : (float, float)
        Start at ν = low (or high, see ``start``) on the small-amplitude
        (nearly linear) solution and follow the branch, through folds, until it
        leaves [low, high].
    start : {"low", "high"}
        Which end to start from.  With damping both give the same connected
        branch; without damping the in-phase (below resonance) and
        out-of-phase (above) branches are disconnected and this picks one.
    **options
        tol (Newton residual, 1e-11), ds / ds_min / ds_max (arclength steps in
        the nondimensional (η, η̇/ω, ν) space), dnu_max (largest ν step, 0.004),
        r_max (stop when max |q| exceeds it, 0.9), max_points, steps (RK steps
        per period, 64).

    Returns
    -------
    Branch
        kind PLANAR; events: folds, pitchforks (where the out-of-plane pair
        crosses +1 and a rotary branch is born), period doublings.

    Raises
    ------
    ContinuationError
        If the start or any step cannot converge; the message states the last
        point reached.  A branch is never returned truncated.
    """
    forcing, lo, hi = _check_common(model, forcing, nu_range)
    opts = _options(options)
    tr = _Tracer(model, forcing, planar=True, nu_range=(lo, hi), label=f"planar branch, f = {forcing:g}", **opts)
    v.choice("start", start, ("low", "high"))
    nu0 = lo if start == "low" else hi
    # the damped linear response as the first guess: η = A cos θ + B sin θ
    gam = model.gamma
    den = (1.0 - nu0**2) ** 2 + (2.0 * gam * nu0) ** 2
    A = forcing * nu0**2 * (1.0 - nu0**2) / den
    B = forcing * nu0**2 * (2.0 * gam * nu0) / den
    x0 = np.array([A, B * nu0, nu0])
    res = _solve_fixed_nu(tr.system, x0, tol=opts["tol"], max_iter=20)
    if res is None:
        raise ContinuationError(f"planar branch, f = {forcing:g}: no periodic orbit found at the start ν = {nu0:g}")
    x, Jx, mv, _ = res
    t0 = np.zeros(3)
    t0[-1] = 1.0 if start == "low" else -1.0
    first = tr._point(x, Jx, mv, t0)
    return tr.trace(first, BranchKind.PLANAR, far="high" if start == "low" else "low")


def _options(options: ContinuationOptions) -> _Options:
    unknown = set(options) - set(_DEFAULTS)
    if unknown:
        raise ValueError(f"unknown continuation options {sorted(unknown)} (valid: {sorted(_DEFAULTS)})")
    opts: dict[str, object] = dict(_DEFAULTS)
    opts.update(options)
    # checked in this order (the first bad one is reported): the positive reals, then the integers
    positive = {k: v.positive(k, opts[k]) for k in ("tol", "ds", "ds_min", "ds_max", "dnu_max", "r_max")}
    integer = {k: v.integer_at_least(k, opts[k], 1) for k in ("max_iter", "max_points", "steps")}
    return _Options(
        tol=positive["tol"],
        max_iter=integer["max_iter"],
        ds=positive["ds"],
        ds_min=positive["ds_min"],
        ds_max=positive["ds_max"],
        dnu_max=positive["dnu_max"],
        r_max=positive["r_max"],
        max_points=integer["max_points"],
        steps=integer["steps"],
    )


def rotary_branches(
    model: BauerModel,
    planar: Branch | Sequence[Branch],
    nu_range: tuple[float, float] | None = None,
    **options: Unpack[ContinuationOptions],
) -> list[Branch]:
    """Continue both swirl directions of every rotary branch born on ``planar``.

    Each pitchfork of the planar branch is the birth of a rotary branch; the
    two halves of the pitchfork (out-of-plane null vector ±v) are the two swirl
    directions, mirror images under ζ → −ζ.  Both are continued (not mirrored)
    until they leave the ν range, reach the wall limit, or return to the planar
    branch at another pitchfork (which is then not traced again).

    Parameters
    ----------
    model : BauerModel
    planar : Branch or sequence of Branch
        Planar branch(es) of one forcing (an undamped system has two
        disconnected ones); a rotary branch may join pitchforks of different ones.
    nu_range : (float, float), optional
        Default: the ν span of the planar branches.
    **options
        As for :func:`planar_branch`.

    Returns
    -------
    list of Branch
        Kinds ROTARY_POSITIVE / ROTARY_NEGATIVE, by the sign of the orbit-mean
        angular momentum η ζ̇ − ζ η̇.
    """
    given: list[object] = (
        [planar] if isinstance(planar, Branch) else list(planar) if isinstance(planar, (list, tuple)) else [planar]
    )
    if not given or any(not isinstance(b, Branch) or b.kind != BranchKind.PLANAR for b in given):
        raise ValueError("planar must be a planar Branch from planar_branch() (or a list of them)")
    planars = [b for b in given if isinstance(b, Branch)]  # all of them (checked above)
    if len({b.forcing for b in planars}) != 1:
        raise ValueError("planar branches must share one forcing")
    if nu_range is None:
        nu_range = (min(float(b.nu.min()) for b in planars), max(float(b.nu.max()) for b in planars))
    forcing, lo, hi = _check_common(model, planars[0].forcing, nu_range)
    opts = _options(options)
    pitch = [e for b in planars for e in b.events if e.kind == EventKind.PITCHFORK]
    traced: set[int] = set()
    out: list[Branch] = []
    for k, ev in enumerate(pitch):
        if k in traced:
            continue
        traced.add(k)
        for sign in (+1.0, -1.0):
            tr = _Tracer(
                model,
                forcing,
                planar=False,
                nu_range=(lo, hi),
                label=f"rotary branch from the pitchfork at ν = {ev.nu:.8f}, f = {forcing:g}",
                **opts,
            )
            u_star = to_unit(model, ev.state0)
            mv = tr.pmap(u_star, ev.nu)
            monodromy, _ = _derivatives(mv)
            Bo = monodromy[np.ix_([1, 3], [1, 3])]
            w, V = np.linalg.eig(Bo)
            vnull = np.real(V[:, np.argmin(np.abs(w - 1.0))])
            d = np.zeros(5)
            d[1], d[3] = vnull
            d /= np.linalg.norm(d)
            x_star = np.concatenate([u_star, [ev.nu]])
            eps = sign * opts["ds"] * 0.5
            res = None
            while res is None and abs(eps) >= opts["ds_min"]:
                res = _correct(
                    tr.system, x_star + eps * d, d, x_star, eps, tol=opts["tol"], max_iter=opts["max_iter"] + 4
                )
                if res is None:
                    eps *= 0.5
            if res is None:
                raise ContinuationError(f"{tr.label}: no rotary orbit found next to the pitchfork", ev.nu, ev.state0)
            x, Jx, mvx, _ = res
            first = tr._point(x, Jx, mvx, sign * d)
            # pointing away from the planar branch
            kind = BranchKind.ROTARY_POSITIVE if mvx.mean_angular_momentum > 0 else BranchKind.ROTARY_NEGATIVE
            br = tr.trace(first, kind, stop_on_planar=True)
            if br.end == BranchEnd.PLANAR:
                # the pitchfork it came back to: nearest in (ν, state)
                end = np.concatenate([to_unit(model, br.states[-1]), [br.nu[-1]]])
                others = [j for j in range(len(pitch)) if j != k]
                if others:
                    j = min(
                        others,
                        key=lambda j: np.linalg.norm(
                            np.concatenate([to_unit(model, pitch[j].state0), [pitch[j].nu]]) - end
                        ),
                    )
                    traced.add(j)
                    br = _close_at(br, pitch[j])
            out.append(_open_at(br, ev))
    return out


def _open_at(br: Branch, ev: Event) -> Branch:
    """Prepend the pitchfork the rotary branch is born at, as its first point.

    The bifurcation point takes the stability of its neighbour (the limit along
    the branch), so that stable intervals reach the pitchfork's ν.
    """
    events = tuple(Event(e.kind, e.nu, e.state0, e.index + 1, e.multipliers) for e in br.events)
    stable = np.concatenate([[br.stable[0]], br.stable])
    if br.end == BranchEnd.PLANAR and len(stable) > 2:
        stable[-1] = stable[-2]
    max_r, max_eta, max_zeta = (
        np.concatenate([[x0], x])
        for x, x0 in ((br.max_r, br.max_r[0]), (br.max_eta, br.max_eta[0]), (br.max_zeta, 0.0))
    )
    return Branch(
        br.kind,
        br.forcing,
        np.concatenate([[ev.nu], br.nu]),
        np.vstack([ev.state0, br.states]),
        np.vstack([ev.multipliers, br.multipliers]),
        stable,
        max_r,
        max_eta,
        max_zeta,
        events,
        br.end,
        br.evaluations,
    )


def _close_at(br: Branch, ev: Event) -> Branch:
    """Replace the last point (just across the planar subspace) by the planar pitchfork it reached."""
    nu = np.concatenate([br.nu[:-1], [ev.nu]])
    states = np.vstack([br.states[:-1], ev.state0])
    mus = np.vstack([br.multipliers[:-1], ev.multipliers])
    stable = np.concatenate([br.stable[:-1], [False]])
    # τ_ν and det(Φ − I) both vanish at the crossing itself (ν is even in the
    # out-of-plane amplitude there): those zeros are the pitchfork, not events.
    events = tuple(e for e in br.events if e.index < len(nu) - 1 or abs(e.nu - ev.nu) > 1e-7)
    max_r, max_eta, max_zeta = (
        np.concatenate([x[:-1], [x0]])
        for x, x0 in ((br.max_r, abs(ev.state0[0])), (br.max_eta, abs(ev.state0[0])), (br.max_zeta, 0.0))
    )
    return Branch(
        br.kind,
        br.forcing,
        nu,
        states,
        mus,
        stable,
        max_r,
        max_eta,
        max_zeta,
        events,
        BranchEnd.PLANAR,
        br.evaluations,
    )


def _on_branches(model: BauerModel, nu: float, u: FloatArray, branches: Iterable[Branch], rtol: float = 0.02) -> bool:
    """Does the orbit (ν, u) lie on one of ``branches`` (to ``rtol`` of its size)?"""
    scale = max(float(np.max(np.abs(u))), 1e-6)
    for b in branches:
        x = b.nu - nu
        for k in np.flatnonzero(np.sign(x[1:]) != np.sign(x[:-1])):
            w = x[k] / (x[k] - x[k + 1])
            s = (1 - w) * to_unit(model, b.states[k]) + w * to_unit(model, b.states[k + 1])
            if np.max(np.abs(s - u)) < rtol * scale:
                return True
    return False


def seeded_rotary_branches(
    model: BauerModel,
    forcing: float,
    known: Iterable[Branch],
    nu_range: tuple[float, float],
    *,
    samples: int = 17,
    **options: Unpack[ContinuationOptions],
) -> list[Branch]:
    """Rotary branches found from harmonic balance that ``known`` branches miss.

    Not every rotary branch is born at a pitchfork of the planar branch:
    without damping, for instance, the stable swirl above resonance is a
    separate curve.  At ``samples`` frequencies across ``nu_range`` every
    nonplanar harmonic-balance solution (:func:`sloshsim.response.nonplanar`)
    is corrected to an exact orbit by Newton; one that lies on no known branch
    seeds a new branch, continued both ways from it, for both swirl
    directions (the seed and its mirror ζ → −ζ).  Seeds that do not converge
    are skipped (harmonic balance is an approximation; the branches it misses
    by more than Newton's reach are then not found).
    """
    from .. import response
    from ..periodic import state_from_amplitudes

    forcing, lo, hi = _check_common(model, forcing, nu_range)
    opts = _options(options)
    known_list = list(known)
    found: list[Branch] = []
    nus = np.linspace(lo, hi, samples)
    # Harmonic balance seeds the corrector, which solves the full equations; with a
    # drag it carries the drag's equivalent damping (docs/harmonic_balance.md §4a).
    hb = response.nonplanar(model, nus, forcing)
    for i, nu in enumerate(nus):
        for j in range(hb.A.shape[1]):
            if not np.isfinite(hb.A[i, j]):
                continue
            s0 = state_from_amplitudes(model, nu, hb.solution(i, j))
            tr = _Tracer(
                model,
                forcing,
                planar=False,
                nu_range=(lo, hi),
                label=f"rotary branch seeded at ν = {nu:.6f}, f = {forcing:g}",
                **opts,
            )
            res = _solve_fixed_nu(tr.system, np.concatenate([to_unit(model, s0), [nu]]), tol=opts["tol"], max_iter=10)
            if res is None:
                continue
            x0 = res[0]
            for mirror in (1.0, -1.0):
                # the mirror image ζ → −ζ of an orbit is an orbit: the other swirl
                x = x0 * [1.0, mirror, 1.0, mirror, 1.0]
                if mirror < 0:
                    R, Jx, mv = tr.system.evaluate(x)
                else:
                    _, Jx, mv, _ = res
                if abs(x[1]) + abs(x[3]) < 1e-6 or mv.max_r > opts["r_max"]:
                    continue  # planar after all, or beyond the wall limit the branches stop at
                if _on_branches(model, float(nu), x[:4], known_list + found):
                    continue
                t0 = np.zeros(5)
                t0[-1] = 1.0
                first = tr._point(x, Jx, mv, t0)
                back = _Point(first.x, -first.t, first.mv, first.mu, first.Jx)
                pa, ea, end_a = tr.run(first, stop_on_planar=True)
                pb, eb, end_b = tr.run(back, stop_on_planar=True)
                nb = len(pb)
                pts = pb[::-1] + pa[1:]
                events = [Event(e.kind, e.nu, e.state0, nb - e.index, e.multipliers) for e in eb] + [
                    Event(e.kind, e.nu, e.state0, e.index + nb - 1, e.multipliers) for e in ea
                ]
                kind = BranchKind.ROTARY_POSITIVE if mv.mean_angular_momentum > 0 else BranchKind.ROTARY_NEGATIVE
                br = tr._branch(pts, events, kind, end_a)
                found.append(br)
    return found


def continue_branches(
    model: BauerModel,
    forcing: float,
    nu_range: tuple[float, float] = (0.7, 1.3),
    *,
    seed: bool = True,
    **options: Unpack[ContinuationOptions],
) -> list[Branch]:
    """The planar branch(es) and all rotary branches born on them, for one forcing.

    Returns a list of Branch, planar first.  When the planar branch started at
    the low end does not reach the high end (no damping, or the wall limit), a
    second one is continued from the high end.  With ``seed`` (default), rotary
    branches not connected to the planar ones are looked for from harmonic
    balance (:func:`seeded_rotary_branches`).
    """
    planars = [planar_branch(model, forcing, nu_range, **options)]
    if planars[0].end != BranchEnd.RANGE:
        # Without damping (or with a wall hit) the branch from the low end does
        # not reach the high end: the out-of-phase part is a separate curve.
        planars.append(planar_branch(model, forcing, nu_range, start="high", **options))
    rng = (min(nu_range), max(nu_range))
    rot = rotary_branches(model, planars, rng, **options)
    if seed:
        rot += seeded_rotary_branches(model, forcing, planars + rot, rng, **options)
    return planars + rot
