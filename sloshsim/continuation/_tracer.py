"""Pseudo-arclength continuation of one branch: the bordered Newton corrector, the step
control, and the location of folds, pitchforks and stability changes along it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Literal, NoReturn, TypeAlias, overload

import numpy as np
from scipy.optimize import brentq

from .._typing import ArrayLike, FloatArray
from ..model import BauerModel
from ._branch import (
    STABILITY_TOL,
    Branch,
    BranchEnd,
    BranchKind,
    ComplexArray,
    ContinuationError,
    Event,
    EventKind,
)
from ._periodmap import MapValue, PeriodMap, _derivatives, to_physical

#: What the corrector returns: (x, the bordered Jacobian's top rows Jx, the map value, iterations).
_Corrected: TypeAlias = tuple[FloatArray, FloatArray, MapValue, int]

# -- Newton and continuation ------------------------------------------------------


class _System:
    """Residual of the fixed-point problem in the unknowns x = (u_free, ν)."""

    def __init__(self, pmap: PeriodMap, planar: bool) -> None:
        self.pmap = pmap
        self.planar = planar
        self.idx = np.array([0, 2]) if planar else np.arange(4)

    def full(self, x: FloatArray) -> FloatArray:
        if self.planar:
            return np.array([x[0], 0.0, x[1], 0.0])
        return np.asarray(x[:4], dtype=float)

    def evaluate(self, x: FloatArray) -> tuple[FloatArray, FloatArray, MapValue]:
        u0 = self.full(x)
        mv = self.pmap(u0, float(x[-1]))
        monodromy, dnu = _derivatives(mv)
        idx = self.idx
        R = mv.end[idx] - u0[idx]
        Jx = np.empty((len(idx), len(idx) + 1))
        Jx[:, :-1] = monodromy[np.ix_(idx, idx)] - np.eye(len(idx))
        Jx[:, -1] = dnu[idx]
        return R, Jx, mv


def _tangent(Jx: FloatArray, t_prev: FloatArray) -> FloatArray:
    A = np.vstack([Jx, t_prev])
    rhs = np.zeros(A.shape[0])
    rhs[-1] = 1.0
    t = np.linalg.solve(A, rhs)
    return t / np.linalg.norm(t)


def _correct(
    system: _System, x_pred: ArrayLike, t: FloatArray, anchor: FloatArray, s: float, *, tol: float, max_iter: int
) -> _Corrected | None:
    """Newton on R(x) = 0, t·(x − anchor) = s.  Returns (x, Jx, mv, iterations) or None."""
    x = np.array(x_pred, dtype=float)
    for it in range(max_iter + 1):
        if x[-1] <= 0 or not np.all(np.isfinite(x)):
            return None
        u = system.full(x)
        if u[0] ** 2 + u[1] ** 2 >= 1.0:
            return None
        R, Jx, mv = system.evaluate(x)
        if not np.all(np.isfinite(R)):
            return None
        c = float(t @ (x - anchor) - s)
        if np.max(np.abs(R)) < tol and abs(c) < tol:
            return x, Jx, mv, it
        if it == max_iter:
            return None
        A = np.vstack([Jx, t])
        try:
            dx = np.linalg.solve(A, -np.concatenate([R, [c]]))
        except np.linalg.LinAlgError:
            return None
        x = x + dx
    return None


def _solve_fixed_nu(system: _System, x0: FloatArray, *, tol: float, max_iter: int) -> _Corrected | None:
    """Newton at fixed ν (the last unknown held)."""
    t = np.zeros(len(x0))
    t[-1] = 1.0
    return _correct(system, x0, t, x0, 0.0, tol=tol, max_iter=max_iter)


def _multipliers(mv: MapValue, planar: bool) -> ComplexArray:
    Phi, _ = _derivatives(mv)
    if planar:
        # On ζ ≡ 0 the Jacobian is block-diagonal (see stability.floquet), so the
        # monodromy is too: in-plane block (η, η̇), out-of-plane block (ζ, ζ̇).
        mi = np.linalg.eigvals(Phi[np.ix_([0, 2], [0, 2])])
        mo = np.linalg.eigvals(Phi[np.ix_([1, 3], [1, 3])])
        return np.concatenate([_sort(mi), _sort(mo)])
    return _sort(np.linalg.eigvals(Phi))


def _sort(mu: ArrayLike) -> ComplexArray:
    mu = np.asarray(mu, dtype=complex)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def _unstable_count(mu: ComplexArray) -> int:
    return int(np.sum(np.abs(mu) > 1.0 + STABILITY_TOL))


@dataclass
class _Point:
    x: FloatArray
    t: FloatArray
    mv: MapValue
    mu: ComplexArray
    Jx: FloatArray


class _Tracer:
    #: Which end of the ν range is final (set by :meth:`run`; see :meth:`_outside`).
    far: str | None

    def __init__(
        self,
        model: BauerModel,
        forcing: float,
        *,
        planar: bool,
        nu_range: tuple[float, float],
        tol: float,
        max_iter: int,
        ds: float,
        ds_min: float,
        ds_max: float,
        dnu_max: float,
        r_max: float,
        max_points: int,
        steps: int,
        label: str,
    ) -> None:
        self.pmap = PeriodMap(model, forcing, steps=steps)
        self.system = _System(self.pmap, planar)
        self.model = model
        self.forcing = forcing
        self.planar = planar
        self.nu_lo, self.nu_hi = nu_range
        self.tol = tol
        self.max_iter = max_iter
        self.ds, self.ds_min, self.ds_max = ds, ds_min, ds_max
        self.dnu_max = dnu_max
        self.r_max = r_max
        self.max_points = max_points
        self.label = label

    # test functions (smooth along the branch) -------------------------------
    def _blocks(self, mv: MapValue) -> list[FloatArray]:
        Phi, _ = _derivatives(mv)
        if self.planar:
            return [Phi[np.ix_([0, 2], [0, 2])], Phi[np.ix_([1, 3], [1, 3])]]
        return [Phi]

    def _point(self, x: FloatArray, Jx: FloatArray, mv: MapValue, t_prev: FloatArray) -> _Point:
        t = _tangent(Jx, t_prev)
        return _Point(x, t, mv, _multipliers(mv, self.planar), Jx)

    def _fail(self, msg: str, last: _Point | None) -> NoReturn:
        last_nu = None if last is None else float(last.x[-1])
        last_state = None if last is None else to_physical(self.model, self.system.full(last.x))
        raise ContinuationError(f"{self.label}: {msg}", last_nu, last_state)

    def _outside(self, nu: float) -> bool:
        """Has the branch left the range for good?

        A branch may leave [lo, hi] on the near side and come back (the middle
        branch between two folds can reach below lo), so only the far end
        (for a planar branch started at one end) is final; elsewhere the branch
        is followed out to an extended window of one range width either side.
        """
        lo, hi = self.nu_lo, self.nu_hi
        ext = hi - lo
        if self.far == "high" and nu > hi:
            return True
        if self.far == "low" and nu < lo:
            return True
        return nu < lo - ext or nu > hi + ext

    def trace(self, first: _Point, kind: BranchKind, stop_on_planar: bool = False, far: str | None = None) -> Branch:
        pts, events, end = self.run(first, stop_on_planar, far)
        return self._branch(pts, events, kind, end)

    def run(
        self, first: _Point, stop_on_planar: bool = False, far: str | None = None
    ) -> tuple[list[_Point], list[Event], BranchEnd]:
        """Points, events and end reason of the branch from ``first`` along its tangent."""
        self.far = far
        pts = [first]
        events: list[Event] = []
        ds = self.ds
        end: BranchEnd
        L0 = np.sign(first.mv.mean_angular_momentum)
        while True:
            cur = pts[-1]
            if len(pts) >= self.max_points:
                self._fail(f"no end of the branch within {self.max_points} points", cur)
            accepted: tuple[_Point, int] | None = None
            while accepted is None:
                if ds < self.ds_min:
                    self._fail(f"corrector did not converge with step {ds:.3g} (< ds_min)", cur)
                # keep ν steps bounded so narrow bands are not stepped over
                if abs(cur.t[-1]) * ds > self.dnu_max:
                    ds = self.dnu_max / abs(cur.t[-1])
                res = _correct(self.system, cur.x + ds * cur.t, cur.t, cur.x, ds, tol=self.tol, max_iter=self.max_iter)
                if res is None:
                    ds *= 0.5
                    continue
                x, Jx, mv, it = res
                new = self._point(x, Jx, mv, cur.t)
                if float(new.t @ cur.t) < 0.95:  # a sharp turn: possible branch jump
                    ds *= 0.5
                    continue
                accepted = (new, it)
            new, it = accepted
            back_on_planar = stop_on_planar and np.sign(new.mv.mean_angular_momentum) != L0
            if not back_on_planar:
                # events between cur and new.  On the step that carries a rotary
                # branch back through the planar branch there is nothing to locate:
                # it ends at the pitchfork it bifurcates from (located on the planar
                # branch), where its ν turns and the bordered Jacobian is singular.
                events.extend(self._locate_events(cur, new, len(pts)))
            pts.append(new)
            if it <= 2:
                ds = min(ds * 1.5, self.ds_max)
            elif it >= 4:
                ds *= 0.7
            nu = new.x[-1]
            if self._outside(nu):
                end = BranchEnd.RANGE
                break
            if new.mv.max_r > self.r_max:
                end = BranchEnd.WALL
                break
            if back_on_planar:
                end = BranchEnd.PLANAR
                break
        return pts, events, end

    def _branch(self, pts: Sequence[_Point], events: Iterable[Event], kind: BranchKind, end: BranchEnd) -> Branch:
        states = np.array([to_physical(self.model, self.system.full(p.x)) for p in pts])
        mus = np.array([p.mu for p in pts])
        stable = np.array([_unstable_count(p.mu) == 0 for p in pts])
        return Branch(
            kind=kind,
            forcing=self.forcing,
            nu=np.array([p.x[-1] for p in pts]),
            states=states,
            multipliers=mus,
            stable=stable,
            max_r=np.array([p.mv.max_r for p in pts]),
            max_eta=np.array([p.mv.max_eta for p in pts]),
            max_zeta=np.array([p.mv.max_zeta for p in pts]),
            events=tuple(sorted(events, key=lambda e: (e.index, e.nu))),
            end=end,
            evaluations=self.pmap.evaluations,
        )

    def _at(self, a: _Point, s: float) -> _Point:
        """The branch point at arclength ``s`` from ``a`` along a's tangent."""
        res = _correct(self.system, a.x + s * a.t, a.t, a.x, s, tol=self.tol, max_iter=self.max_iter + 4)
        if res is None:
            self._fail("corrector failed while locating a special point", a)
        x, Jx, mv, _ = res
        return self._point(x, Jx, mv, a.t)

    def _locate(self, a: _Point, b: _Point, fun: Callable[[_Point], float]) -> _Point | None:
        """The point between a and b where ``fun`` vanishes, or None if fun(a), fun(b) share a sign.

        The bracket's ends are a and b themselves, not points re-corrected at their
        arclengths: a re-corrected point differs from b by the corrector's tolerance,
        so near a zero of ``fun`` its sign may differ from fun(b) and the bracket
        seen on the branch's own points would vanish under Brent's method.
        """
        sb = float(a.t @ (b.x - a.x))
        cache: dict[float, _Point] = {0.0: a, sb: b}

        def g(s: float) -> float:
            if s not in cache:
                cache[s] = self._at(a, s)
            return fun(cache[s])

        fa, fb = fun(a), fun(b)
        if fa == 0.0:
            return a
        if fb == 0.0:
            return b
        if fa * fb > 0 or not (np.isfinite(fa) and np.isfinite(fb)) or sb == 0.0:
            return None
        s = brentq(g, 0.0, sb, xtol=1e-13, rtol=4 * np.finfo(float).eps, maxiter=60)
        return cache[s] if s in cache else self._at(a, s)

    def _locate_bracketed(self, a: _Point, b: _Point, fun: Callable[[_Point], float]) -> _Point:
        """:meth:`_locate` where the caller has seen ``fun`` change sign between a and b (so it finds a point)."""
        p = self._locate(a, b, fun)
        if p is None:  # not reached: fun(a) and fun(b) are the values the caller tested
            self._fail("a bracketed special point was not located", a)
        return p

    def _event(self, kind: EventKind, p: _Point, index: int) -> Event:
        return Event(kind, float(p.x[-1]), to_physical(self.model, self.system.full(p.x)), index, p.mu)

    def _locate_events(self, a: _Point, b: _Point, index: int) -> list[Event]:
        out: list[Event] = []
        # folds: the ν-component of the tangent changes sign
        if a.t[-1] * b.t[-1] < 0:
            fold = self._locate_bracketed(a, b, lambda q: q.t[-1])
            out.append(self._event(EventKind.FOLD, fold, index))
        blocks_a = self._blocks(a.mv)
        blocks_b = self._blocks(b.mv)
        for k, (Ba, Bb) in enumerate(zip(blocks_a, blocks_b)):
            dim = Ba.shape[0]
            eye = np.eye(dim)
            # a real multiplier through +1: in-plane (or rotary) it is the fold
            # found above; out-of-plane on the planar branch it is the pitchfork
            fa = np.linalg.det(Ba - eye)
            fb = np.linalg.det(Bb - eye)
            is_fold_block = (not self.planar) or k == 0
            has_fold = any(e.kind == EventKind.FOLD for e in out)
            if fa * fb < 0 and not (is_fold_block and has_fold):

                def f1(q: _Point, blk: int = k, eye: FloatArray = eye) -> float:
                    return np.linalg.det(self._blocks(q.mv)[blk] - eye)

                kind = EventKind.PITCHFORK if (self.planar and k == 1) else EventKind.STABILITY
                out.append(self._event(kind, self._locate_bracketed(a, b, f1), index))
            ga = np.linalg.det(Ba + eye)
            gb = np.linalg.det(Bb + eye)
            if ga * gb < 0:

                def f2(q: _Point, blk: int = k, eye: FloatArray = eye) -> float:
                    return np.linalg.det(self._blocks(q.mv)[blk] + eye)

                out.append(self._event(EventKind.PERIOD_DOUBLING, self._locate_bracketed(a, b, f2), index))
            if dim == 4:
                # complex pair through the unit circle: the bialternate test
                # Π_{i<j} (μ_i μ_j − 1) vanishes there; track it only when a
                # complex pair is involved on either side.
                ca = _ns_test(a.mu)
                cb = _ns_test(b.mu)
                if ca is not None and cb is not None and ca * cb < 0:
                    p = self._locate(a, b, lambda q: _ns_test(q.mu, force=True))
                    if p is not None:
                        out.append(self._event(EventKind.TORUS, p, index))
        na, nb = _unstable_count(a.mu), _unstable_count(b.mu)
        if na != nb and not out:
            # a change no test function above caught (e.g. a complex pair that
            # turns real outside the unit circle): locate it on the modulus of
            # the multiplier whose rank changes side
            rank = min(na, nb)

            def h(q: _Point, rank: int = rank) -> float:
                return float(np.sort(np.abs(q.mu))[::-1][rank]) - 1.0

            p = self._locate(a, b, h)
            if p is not None:
                mu_c = p.mu[np.argmin(np.abs(np.abs(p.mu) - 1.0))]
                kind = EventKind.TORUS if abs(mu_c.imag) > 1e-6 else EventKind.STABILITY
                out.append(self._event(kind, p, index))
        return out


@overload
def _ns_test(mu: ArrayLike, force: Literal[True]) -> float: ...
@overload
def _ns_test(mu: ArrayLike, force: bool = False) -> float | None: ...
def _ns_test(mu: ArrayLike, force: bool = False) -> float | None:
    """|μ| − 1 of the largest complex pair, or None when there is none."""
    mu = np.asarray(mu)
    cpx = mu[np.abs(mu.imag) > 1e-9 * np.maximum(1.0, np.abs(mu))]
    if cpx.size == 0:
        return (float(np.max(np.abs(mu))) - 1.0) if force else None
    return float(np.max(np.abs(cpx))) - 1.0
