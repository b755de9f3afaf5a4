"""Planned moves under any rigid motion: the drive of a 3-D path with a turn, and the lean.

The planner's ``"rigid"`` kind shoots the modes in the tank frame under the drive
u = (f, Ω, Ω̇) of :mod:`sloshsim._rigid_eqs`.  The path gives, at each RK4 stage,
twelve path quantities, each linear in the spline coefficients,

    q = (p̈ (3), p⃛ (3), p⁗ (3), ρ, ρ̇, ρ̈)     (world X, Y, Z; ρ the turn, RigidMotion's roll),

and :func:`drive` maps them to u: the tank's orientation R = R_Z(ρ) R_X(−φ) R_Y(χ)
with, when it leans, the pitch φ and yaw χ that put the tank axis along the
apparent gravity a = p̈ + g e_Z (:func:`lean_angles`), else φ = χ = 0; then
f = Rᵀ a and the gimbal's body rates.  The map is complex-safe arithmetic, so
∂u/∂q follows by complex step (exact to round-off) and ∂u/∂p = ∂u/∂q · ∂q/∂p.

The lean's rates need the path's jerk and its acceleration the snap (the angles are
functions of p̈); the cubic-spline acceleration makes the snap piecewise linear,
continuous with a kink at every knot, and nonzero at the ends (the angular acceleration
jumps there; the engines restart at the knots).
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeAlias, cast

import numpy as np
from scipy.interpolate import PPoly

from .._typing import ArrayLike, FloatArray
from ..excitation import Prescribed, Still
from ..motion import PitchWarning
from ..rigid import RigidMotion
from ._path import Path

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .._typing import Tank
    from ..trajectory import Trajectory
    from ._result import Engine
    from ._wave import Model

__all__ = ["drive", "drive_jacobian", "lean_angles", "RigidMove", "lean", "N_PATH"]

#: Path quantities per stage: acceleration, jerk, snap (X, Y, Z), then ρ, ρ̇, ρ̈.
N_PATH = 12
_CS = 1e-30

#: A time jet (value, first and second time derivative), complex-safe arrays.
Jet: TypeAlias = tuple[Any, Any, Any]


def _mul(a: Jet, b: Jet) -> Jet:
    return (a[0] * b[0], a[1] * b[0] + a[0] * b[1], a[2] * b[0] + 2.0 * a[1] * b[1] + a[0] * b[2])


def _add(a: Jet, b: Jet) -> Jet:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _fn(a: Jet, f0: Any, f1: Any, f2: Any) -> Jet:
    """h(a) for h(a0) = f0, h'(a0) = f1, h''(a0) = f2 (the chain rule to second order)."""
    return (f0, f1 * a[1], f2 * a[1] * a[1] + f1 * a[2])


class _Math:
    """The functions :func:`lean_angles` needs, for plain floats (an engine's scalar calls: no numpy overhead)."""

    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    sqrt = staticmethod(math.sqrt)
    arctan = staticmethod(math.atan)
    arcsin = staticmethod(math.asin)


def _sin(a: Jet, xp: Any = np) -> Jet:
    s, c = xp.sin(a[0]), xp.cos(a[0])
    return _fn(a, s, c, -s)


def _cos(a: Jet, xp: Any = np) -> Jet:
    s, c = xp.sin(a[0]), xp.cos(a[0])
    return _fn(a, c, -s, -c)


def _recip(a: Jet) -> Jet:
    x = a[0]
    return _fn(a, 1.0 / x, -1.0 / (x * x), 2.0 / (x * x * x))


def _sqrt(a: Jet, xp: Any = np) -> Jet:
    r = xp.sqrt(a[0])
    return _fn(a, r, 0.5 / r, -0.25 / (r * a[0]))


def _atan(a: Jet, xp: Any = np) -> Jet:
    x = a[0]
    d = 1.0 / (1.0 + x * x)
    return _fn(a, xp.arctan(x), d, -2.0 * x * d * d)


def _asin(a: Jet, xp: Any = np) -> Jet:
    x = a[0]
    d = 1.0 / xp.sqrt(1.0 - x * x)
    return _fn(a, xp.arcsin(x), d, x * d * d * d)


def lean_angles(q: Any, gravity: float, xp: Any = np) -> tuple[Jet, Jet]:
    """(φ, χ) jets that put the tank axis along a = p̈ + g e_Z, from path quantities ``q`` (..., 12).

    With b = R_Z(ρ)ᵀ a (the apparent gravity in the turned frame), R_X(−φ) R_Y(χ) e_Z = b/|b|
    gives sin χ = b_x/|b| and tan φ = b_y/b_z (b_z = z̈ + g > 0 is required).  ``xp``: numpy
    (arrays, complex steps) or :class:`_Math` (``q`` a sequence of 12 floats).
    """
    if xp is np:
        q = np.asarray(q)
        col = [q[..., j] for j in range(N_PATH)]
    else:
        col = list(q)
    ax: Jet = (col[0], col[3], col[6])
    ay: Jet = (col[1], col[4], col[7])
    az: Jet = (col[2] + gravity, col[5], col[8])
    rho: Jet = (col[9], col[10], col[11])
    c, s = _cos(rho, xp), _sin(rho, xp)
    bx = _add(_mul(c, ax), _mul(s, ay))
    by = _add(_mul(c, ay), _mul((-s[0], -s[1], -s[2]), ax))
    bz = az
    nb = _sqrt(_add(_add(_mul(bx, bx), _mul(by, by)), _mul(bz, bz)), xp)
    phi = _atan(_mul(by, _recip(bz)), xp)
    chi = _asin(_mul(bx, _recip(nb)), xp)
    return phi, chi


def _rot(axis: int, a: Any) -> Any:
    """Rotation matrices (..., 3, 3) about the unit ``axis`` by ``a`` (complex-safe)."""
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(c), np.zeros_like(c)
    if axis == 0:
        rows = [[one, zero, zero], [zero, c, -s], [zero, s, c]]
    elif axis == 1:
        rows = [[c, zero, s], [zero, one, zero], [-s, zero, c]]
    else:
        rows = [[c, -s, zero], [s, c, zero], [zero, zero, one]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def drive(q: Any, gravity: float, lean: bool) -> Any:
    """The drive u = (f, Ω, Ω̇) (..., 9), tank frame, of path quantities ``q`` (..., 12) (complex-safe).

    The gimbal R = R_Z(ρ) R_X(−φ) R_Y(χ) (sloshsim.rigid): each link's body rate
    Ω_k = R_kᵀ Ω_(k−1) + e_k ȧ_k and Ω̇_k = R_kᵀ Ω̇_(k−1) − ȧ_k e_k × (R_kᵀ Ω_(k−1)) + e_k ä_k,
    as :func:`sloshsim.rigid.body_kinematics_from_angles`; f = Rᵀ (p̈ + g e_Z).
    """
    q = np.asarray(q)
    rho: Jet = (q[..., 9], q[..., 10], q[..., 11])
    zero = np.zeros_like(q[..., 0])
    phi, chi = lean_angles(q, gravity) if lean else ((zero, zero, zero), (zero, zero, zero))
    shape = q.shape[:-1]
    R = np.broadcast_to(np.eye(3), shape + (3, 3)).astype(q.dtype)
    W = np.zeros(shape + (3,), dtype=q.dtype)
    Wd = np.zeros(shape + (3,), dtype=q.dtype)
    for (axis, sign), ang in zip(((2, 1.0), (0, -1.0), (1, 1.0)), (rho, phi, chi)):
        if ang is not rho and not lean:
            continue
        a, ad, add = ang
        Rk = _rot(axis, sign * a)
        RkT = np.swapaxes(Rk, -1, -2)
        W_in = np.einsum("...ij,...j->...i", RkT, W)
        e = np.zeros(3)
        e[axis] = sign
        cr = np.cross(np.broadcast_to(e, W_in.shape), W_in)
        Wd = np.einsum("...ij,...j->...i", RkT, Wd) - ad[..., None] * cr + add[..., None] * e
        W = W_in + ad[..., None] * e
        R = R @ Rk
    acc = np.stack([q[..., 0], q[..., 1], q[..., 2] + gravity], axis=-1)
    f = np.einsum("...ji,...j->...i", R, acc)
    return np.concatenate([f, W, Wd], axis=-1)


def drive_jacobian(q: FloatArray, gravity: float, lean: bool) -> tuple[FloatArray, FloatArray]:
    """(u (..., 9), ∂u/∂q (..., 9, 12)) at real path quantities ``q`` (..., 12), by complex step."""
    q = np.asarray(q, dtype=float)
    steps = np.eye(N_PATH) * (1j * _CS)
    qc = q[None, ...] + steps.reshape((N_PATH,) + (1,) * (q.ndim - 1) + (N_PATH,))
    stacked = np.concatenate([q[None].astype(complex), qc], axis=0)
    u = drive(stacked, gravity, lean)
    du = np.moveaxis(u[1:].imag / _CS, 0, -1)  # (..., 9, 12)
    return u[0].real, du


# -- the motion as the engines run it ---------------------------------------------------------------


class _LeanAngle:
    """φ or χ of a leaning move, its rate or acceleration, at a float time (or an array of times).

    The path's acceleration, jerk and snap and the turn come from the executed paths, by
    :func:`lean_angles`, so that the engines run exactly the lean the planner shot.
    """

    def __init__(self, src: _LeanSource, which: int, order: int) -> None:
        self._src, self._which, self._order = src, which, order

    def __call__(self, t: float) -> float:
        return float(self._src.at(float(t))[self._which][self._order])


class _LeanSource:
    """The lean's jets at a time (cached: an engine asks for angle, rate and acceleration at each time)."""

    def __init__(self, paths: tuple[Path | None, Path | None, Path | None], turn: Path | None, gravity: float) -> None:
        self.g = gravity
        self._acc = [None if p is None else Path(p.ppoly.derivative(2)) for p in paths]
        self._turn = turn
        self._cache: dict[float, tuple[Jet, Jet]] = {}

    def quantities(self, t: float) -> list[float]:
        q = [0.0] * N_PATH
        for k, p in enumerate(self._acc):
            if p is not None:
                q[k], q[3 + k], q[6 + k] = p.y(t), p.ydot(t), p.yddot(t)
        if self._turn is not None:
            q[9], q[10], q[11] = self._turn.y(t), self._turn.ydot(t), self._turn.yddot(t)
        return q

    def at(self, t: float) -> tuple[Jet, Jet]:
        val = self._cache.get(t)
        if val is None:
            if len(self._cache) > 100_000:
                self._cache.clear()
            val = lean_angles(self.quantities(t), self.g, _Math)
            self._cache[t] = val
        return val


def _lean_excitations(
    paths: tuple[Path | None, Path | None, Path | None], turn: Path | None, gravity: float, breaks: tuple[float, ...]
) -> tuple[Prescribed, Prescribed]:
    src = _LeanSource(paths, turn, gravity)
    out = []
    for which, name in ((0, "lean pitch"), (1, "lean yaw")):
        fns = [_LeanAngle(src, which, k) for k in range(3)]
        out.append(Prescribed(fns[2], disp=fns[0], vel=fns[1], name=name, breakpoints=breaks))
    return out[0], out[1]


def _move_of(path: Path | None, method: str) -> Any:
    if path is None:
        return Still()
    from ._result import Move

    return Move.from_path(path, method=method)


def _end(paths: tuple[Path | None, ...]) -> float:
    return max((p.end for p in paths if p is not None), default=0.0)


@dataclass(frozen=True)
class RigidMove(RigidMotion):
    """A planned 3-D move (a RigidMotion): x, y, z of the pivot and the turn (roll) as planned
    paths, the pitch and yaw the lean into the apparent gravity (or still).

    Besides RigidMotion's attributes: ``paths`` (x, y, z, turn; None where still),
    ``leaning``, ``method``, ``predicted``, ``info`` and ``run`` as the other planned moves.
    """

    paths: tuple[Path | None, Path | None, Path | None, Path | None] = (None, None, None, None)
    leaning: bool = False
    gravity: float = 9.81
    method: str = "optimized"
    predicted: dict[str, Any] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    run: Trajectory | None = field(default=None, compare=False, repr=False)

    @classmethod
    def from_paths(
        cls,
        x: Path | None,
        y: Path | None,
        z: Path | None,
        turn: Path | None,
        *,
        lean: bool = False,
        pivot: float = 0.0,
        gravity: float = 9.81,
        method: str = "optimized",
    ) -> RigidMove:
        """The move of the given paths (world X, Y, Z of the pivot, m; the turn, rad), leaning if ``lean``."""
        trans = (x, y, z)
        pitch: Any = Still()
        yaw: Any = Still()
        if lean:
            breaks = tuple(sorted({float(b) for p in (*trans, turn) if p is not None for b in p.ppoly.x}))
            pitch, yaw = _lean_excitations(trans, turn, gravity, breaks)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PitchWarning)
            return cls(
                x=_move_of(x, method),
                y=_move_of(y, method),
                z=_move_of(z, method),
                pitch=pitch,
                yaw=yaw,
                roll=_move_of(turn, "turn"),
                pivot=pivot,
                paths=(x, y, z, turn),
                leaning=lean,
                gravity=gravity,
                method=method + ("+lean" if lean else ""),
            )

    @property
    def duration(self) -> float:
        """End of the move, s (it starts at 0)."""
        return _end(self.paths)

    @property
    def distance(self) -> FloatArray:
        """(along y, across x, up z), m, as rest_to_rest takes it."""
        x, y, z, _ = self.paths
        return np.array([0.0 if p is None else p.distance for p in (y, x, z)])

    @property
    def path(self) -> Path | None:
        """The path along y (a straight move's own; None if y is still)."""
        return self.paths[1]

    def columns(self, t: ArrayLike) -> tuple[list[str], FloatArray]:
        """CSV header names and the (len(t), 19) values: t, then each of x, y, z, pitch, yaw, roll
        with its rate and acceleration (m, m/s, m/s²; rad, rad/s, rad/s²)."""
        t = np.asarray(t, float)
        names = ["t_s"]
        for c in ("x", "y", "z"):
            names += [f"{c}_m", f"v{c}_m_s", f"a{c}_m_s2"]
        for c in ("pitch", "yaw", "roll"):
            names += [f"{c}_rad", f"{c}_rate_rad_s", f"{c}_acc_rad_s2"]
        return names, np.column_stack([t, self.sample(t)])

    @property
    def turn(self) -> float:
        """The turn, rad."""
        t = self.paths[3]
        return 0.0 if t is None else t.distance

    def predict(self, model: Model, *, engine: Engine = "reference", tank: Tank | None = None) -> RigidMove:
        """This move with ``predicted`` filled from a run of ``engine``."""
        from ._result import predict

        return predict(model, self, engine=engine, tank=tank)

    def to_dict(self) -> dict[str, Any]:
        """RigidMotion's dict (None for the lean's components, functions of the paths) and the plan's figures."""
        d = super().to_dict()
        d.update(
            {
                "type": "RigidMove",
                "method": self.method,
                "distance_m": self.distance.tolist(),
                "turn_rad": self.turn,
                "lean": self.leaning,
                "duration_s": self.duration,
                "predicted": dict(self.predicted),
            }
        )
        return d

    def plot(self, path: str | os.PathLike[str] | None = None, *, title: str | None = None) -> Figure:
        """The pivot's acceleration per axis, the turn and lean angles and, if predicted, the wall wave."""
        from ..figures._common import _figure, _written

        T = self.duration
        end = float(self.run.t[-1]) if self.run is not None else 1.2 * T
        t = np.linspace(0.0, end, 1500)
        s = self.sample(t)
        fig = _figure(7.5, 6.0)
        ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
        for k, name in enumerate(("x", "y", "z")):
            ax1.plot(t, s[:, 3 * k + 2], label=f"{name}̈")
        ax1.set_ylabel("acceleration (m/s²)")
        ax1.legend(loc="upper right", fontsize=8)
        for k, name in ((3, "pitch"), (4, "yaw"), (5, "roll (turn)")):
            ax2.plot(t, np.degrees(s[:, 3 * k]), label=name)
        ax2.set_ylabel("angle (°)")
        ax2.legend(loc="upper right", fontsize=8)
        if self.run is not None:
            from ._wave import wave_height

            ax3.plot(self.run.t, wave_height(self.run, cast("Model", self.run.model)))
        ax3.set_ylabel("wall wave (m)")
        ax3.set_xlabel("t (s)")
        for ax in (ax1, ax2, ax3):
            ax.axvspan(0.0, T, color="0.92", zorder=0)
        default = (
            f"{self.method}: {np.round(self.distance, 4).tolist()} m, turn {math.degrees(self.turn):.4g}°, {T:.4g} s"
        )
        fig.suptitle(title or default)
        return _written(fig, path)


def _as_path(name: str, value: Any) -> Path | None:
    from ._path import as_path

    if value is None:
        return None
    try:
        return as_path(value)
    except ValueError as exc:
        raise ValueError(
            f"{name} must be a Path, a planned Move or an excitation with its displacement ({exc})"
        ) from None


def lean(
    motion: Any = None,
    *,
    x: Any = None,
    y: Any = None,
    z: Any = None,
    turn: Any = None,
    pivot: float = 0.0,
    gravity: float = 9.81,
    max_tilt: float | None = None,
) -> RigidMove:
    """Any given translation leaned into its apparent gravity: a RigidMove whose pitch and yaw put
    the tank axis along p̈ + g e_Z at every instant (closed form, from the paths' acceleration,
    jerk and snap).  Each path's jerk must vanish at its ends (else the lean's rate would step
    there); a path leaned here is not replanned, so its residual wave is whatever the leaned
    tank leaves (:meth:`RigidMove.predict` measures it).

    Parameters
    ----------
    motion : RigidMove, Move, Path, optional
        A planned move (its paths; a RigidMove's x, y, z and turn) or a path along y.
    x, y, z, turn : Path or Move, optional
        The pivot's paths (world X, Y, Z, m) and the turn (roll, rad), instead of or besides ``motion``.
    pivot : float
        Height of the lean's axes above the quiescent c.g., m (the first mode's ``height``
        cancels its forcing by the lean's angular acceleration: docs/planning.md).
    gravity : float
        m/s² (> 0).
    max_tilt : float, optional
        rad: a lean beyond it is a ValueError naming the peak.
    """
    from .. import _validate as v
    from ._result import Move

    gravity = v.positive("gravity", gravity)
    px: Path | None = None
    py: Path | None = None
    pz: Path | None = None
    pt: Path | None = None
    if isinstance(motion, RigidMove):
        px, py, pz, pt = motion.paths
    elif motion is not None:
        py = _as_path("motion", motion.path if isinstance(motion, Move) else motion)
    px = _as_path("x", x) or px
    py = _as_path("y", y) or py
    pz = _as_path("z", z) or pz
    pt = _as_path("turn", turn) or pt
    if px is None and py is None and pz is None:
        raise ValueError("motion must give a translation to lean: a RigidMove, a Move or Path, or x, y, z (got none)")
    for name, p in (("x", px), ("y", py), ("z", pz)):
        if p is not None:
            jerk = p.ppoly.derivative(3)
            ends = np.abs(jerk(np.array([p.start, p.end])))
            peak = float(np.max(np.abs(jerk(np.linspace(p.start, p.end, 2001)))))
            if float(np.max(ends)) > 1e-9 * peak:
                raise ValueError(
                    f"{name} must have zero jerk at both ends to be leaned (the lean's rate is a function of "
                    f"it: a jerk at an end steps the tank's angular velocity); its jerk there is "
                    f"{float(np.max(ends)):.4g} m/s³ (plan the path with lean=True, or use a path whose "
                    f"acceleration starts and ends flat)"
                )
    out = RigidMove.from_paths(px, py, pz, pt, lean=True, pivot=pivot, gravity=gravity, method="given")
    peak = peak_lean(out)
    if max_tilt is not None and peak > v.in_range("max_tilt", max_tilt, 0.0, math.pi / 2, closed=False):
        raise ValueError(
            f"max_tilt must be at least the lean's peak {peak:.6g} rad for this motion (got {max_tilt!r} rad)"
        )
    return out


def peak_lean(move: RigidMotion, samples: int = 4001) -> float:
    """The largest tilt of the tank axis from the vertical, rad, sampled over the move."""
    T = float(getattr(move, "duration", 0.0)) or 1.0
    s = move.sample(np.linspace(0.0, T, samples))
    phi, chi = s[:, 9], s[:, 12]
    return float(np.max(np.arccos(np.clip(np.cos(phi) * np.cos(chi), -1.0, 1.0))))


def path_quantities_from(paths: tuple[Path | None, Path | None, Path | None, Path | None], t: ArrayLike) -> FloatArray:
    """The twelve path quantities (n, 12) of the paths x, y, z, turn at times ``t``."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    q = np.zeros((len(t), N_PATH))
    for k, p in enumerate(paths[:3]):
        if p is not None:
            pp: PPoly = p.ppoly
            inside = (t > p.start) & (t < p.end)
            for j, nu in enumerate((2, 3, 4)):
                q[:, 3 * j + k] = np.where(inside, pp(np.clip(t, p.start, p.end), nu), 0.0)
    turn = paths[3]
    if turn is not None:
        q[:, 9] = turn.displacement(t)
        q[:, 10] = turn.velocity(t)
        q[:, 11] = turn.acceleration(t)
    return q
