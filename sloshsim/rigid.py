"""Any rigid tank motion: three translations and three rotations (docs/rigid_motion.md).

A :class:`RigidMotion` moves the tank frame by six excitations, each any
:class:`~sloshsim.Excitation` (``Harmonic``, ``Chirp``, a piecewise polynomial
``Prescribed``, ``Still``):

* ``x``, ``y``, ``z``: the world position of the *pivot* (m), a point on the tank
  axis ``pivot`` metres above the quiescent liquid's centre of gravity, along
  MuJoCo's X, Y and Z (Z up; the paper's lateral y is Y, its z is X);
* ``pitch``, ``yaw``, ``roll``: the tank's orientation as three angles (rad)
  about the pivot, named as the moment columns of :class:`~sloshsim.Trajectory`
  (the paper's and a rocket's convention: the tank axis is the roll axis) and
  applied as a gimbal, outermost first:

      R = R_Z(ρ) · R_X(−φ) · R_Y(χ),

  ρ = roll about the tank axis, which at rest is the vertical (right-handed about
  +Z: counter-clockwise seen from above; a robot would call it yaw), φ = pitch
  with the paper's sign (positive tilts the top toward +Y: a right-handed rotation
  about −X, as :class:`~sloshsim.TankMotion` has it), χ = yaw (positive tilts the
  top toward +X, the paper's z: right-handed about +Y).  A tank-frame point ρ
  (origin at the quiescent c.g.) is at  r = p + R (ρ − (0, 0, pivot)).

The angles are a representation with exact derivatives (each excitation's rate
and acceleration are analytic), so the body's angular velocity Ω and angular
acceleration Ω̇ follow from them without differencing (:meth:`body_kinematics`).
Any angles are valid here (the forward kinematics have no singularity); reading
the angles back from a rotation (:meth:`RigidMotion.from_poses`) is singular where
the middle angle, pitch, reaches ±90°, far beyond a tank's tilt, and refused near it.

:class:`~sloshsim.TankMotion` ``(lateral, pitch, pivot)`` is the special case
``RigidMotion(y=lateral, pitch=pitch, pivot=pivot)`` (:func:`as_rigid`), and a
RigidMotion that only moves along Y and pitches turns back into one
(:meth:`RigidMotion.as_tank_motion`).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _validate as v
from ._motionfn import scalar_motion
from ._poses import excitation_from_dict, excitation_to_dict, joint_log_poses, pose_excitations
from ._typing import ArrayLike, FloatArray
from .excitation import Excitation, Prescribed, Still, as_excitation
from .motion import MAX_PIVOT, PITCH_WARNING, PitchWarning, TankMotion, _check_twice_differentiable

__all__ = ["RigidMotion", "as_rigid", "AXES", "GIMBAL", "rotation_matrix", "body_kinematics_from_angles"]

#: The six components in the order of :meth:`RigidMotion.sample`'s column triples.
AXES: tuple[str, ...] = ("x", "y", "z", "pitch", "yaw", "roll")

#: The gimbal's angles, outermost first (R = R_Z(roll) R_X(−pitch) R_Y(yaw)).
GIMBAL: tuple[str, ...] = ("roll", "pitch", "yaw")

#: The gimbal's unit axes in their own (local) frames, in the order of :data:`GIMBAL`: roll about +Z,
#: pitch about −X, yaw about +Y.
_GIMBAL_AXES = (np.array([0.0, 0.0, 1.0]), np.array([-1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))


def _axis_rotation(axis: FloatArray, angle: FloatArray) -> FloatArray:
    """Rotation matrices (..., 3, 3) by ``angle`` (...) about the unit ``axis`` (Rodrigues)."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    K = np.array(
        [[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]],
    )
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def rotation_matrix(pitch: ArrayLike, yaw: ArrayLike, roll: ArrayLike) -> FloatArray:
    """R = R_Z(roll) R_X(−pitch) R_Y(yaw), shape (..., 3, 3): tank frame → world."""
    out = np.eye(3)
    for axis, angle in zip(_GIMBAL_AXES, (roll, pitch, yaw)):
        out = out @ _axis_rotation(axis, np.asarray(angle, dtype=float))
    return np.asarray(out, dtype=float)


def body_kinematics_from_angles(angles: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """R (n, 3, 3), Ω (n, 3) and Ω̇ (n, 3) in the tank frame from the gimbal's angles.

    ``angles`` is (n, 9), in the order of :data:`GIMBAL`: (roll, its rate and acceleration,
    pitch, …, yaw, …).  Along the chain R = R1 R2 R3,
    each link's body rate is Ω_k = R_kᵀ Ω_(k−1) + e_k ȧ_k and, differentiating,
    Ω̇_k = R_kᵀ Ω̇_(k−1) − ȧ_k e_k × (R_kᵀ Ω_(k−1)) + e_k ä_k (Ω̇ is the same vector
    differentiated in either frame).
    """
    angles = np.atleast_2d(np.asarray(angles, dtype=float))
    n = len(angles)
    R = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    W = np.zeros((n, 3))
    Wd = np.zeros((n, 3))
    for k, e in enumerate(_GIMBAL_AXES):
        a, ad, add = angles[:, 3 * k], angles[:, 3 * k + 1], angles[:, 3 * k + 2]
        Rk = _axis_rotation(e, a)
        RkT = np.swapaxes(Rk, -1, -2)
        W_in = np.einsum("nij,nj->ni", RkT, W)
        Wd = np.einsum("nij,nj->ni", RkT, Wd) - ad[:, None] * np.cross(e, W_in) + add[:, None] * e
        W = W_in + ad[:, None] * e
        R = R @ Rk
    return R, W, Wd


@dataclass(frozen=True)
class RigidMotion:
    """Prescribed rigid motion of the tank: three translations and three rotations.

    Parameters
    ----------
    x, y, z : Excitation or None
        World position of the pivot along MuJoCo X, Y (the paper's lateral y) and
        Z (up), m, from its rest position (None: still).
    pitch, yaw, roll : Excitation or None
        The gimbal angles, rad (None: still): pitch φ (top toward +Y, the paper's
        sign), yaw χ (top toward +X), roll ρ about the tank axis (counter-clockwise
        seen from above); R = R_Z(ρ) R_X(−φ) R_Y(χ).  Each needs its angle, rate
        and acceleration (a ``Prescribed`` angle needs ``disp`` and ``vel``).
    pivot : float
        Height of the pivot above the quiescent liquid's centre of gravity, on the
        tank axis, m (within ±:data:`~sloshsim.motion.MAX_PIVOT`; default 0).

    Warns
    -----
    PitchWarning
        If a pitch or yaw amplitude that can be read off its excitation exceeds
        10° (the liquid parameters' small-angle validity; roll about the tank axis
        is not limited).
    """

    if TYPE_CHECKING:
        x: Excitation = field(default_factory=Still)
        y: Excitation = field(default_factory=Still)
        z: Excitation = field(default_factory=Still)
        pitch: Excitation = field(default_factory=Still)
        yaw: Excitation = field(default_factory=Still)
        roll: Excitation = field(default_factory=Still)

        def __init__(
            self,
            x: Excitation | None = None,
            y: Excitation | None = None,
            z: Excitation | None = None,
            pitch: Excitation | None = None,
            yaw: Excitation | None = None,
            roll: Excitation | None = None,
            pivot: float = 0.0,
        ) -> None: ...
    else:
        x: Excitation | None = None
        y: Excitation | None = None
        z: Excitation | None = None
        pitch: Excitation | None = None
        yaw: Excitation | None = None
        roll: Excitation | None = None
    pivot: float = 0.0

    def __post_init__(self) -> None:
        for name in AXES:
            object.__setattr__(self, name, as_excitation(getattr(self, name), name))
        object.__setattr__(self, "pivot", v.in_range("pivot", self.pivot, -MAX_PIVOT, MAX_PIVOT))
        for name in GIMBAL:
            _check_twice_differentiable(name, getattr(self, name))
        for name in ("pitch", "yaw"):
            amp = getattr(getattr(self, name), "amplitude", None)
            if amp is not None and float(amp) > PITCH_WARNING:
                warnings.warn(
                    f"{name} amplitude {float(amp):.4g} rad exceeds {PITCH_WARNING:.4g} rad (10°), the "
                    f"small-angle validity of the liquid model's linear-theory parameters",
                    PitchWarning,
                    stacklevel=3,
                )

    @classmethod
    def from_poses(
        cls,
        times: ArrayLike,
        positions: ArrayLike,
        orientations: ArrayLike,
        *,
        pivot: float = 0.0,
        smoothing: float | Sequence[float] | None = None,
        max_frequency: float = 0.0,
    ) -> RigidMotion:
        """The rigid motion through sampled poses of the tank (docs/rigid_motion_input.md).

        Parameters
        ----------
        times : array (n,)
            Strictly increasing, s (n >= 6); the motion keeps them (it is not shifted to
            start at 0), and holds the first and last pose outside them.
        positions : array (n, 3)
            World position of the pivot at each time (MuJoCo axes, Z up), m.
        orientations : array (n, 4) or (n, 3, 3)
            The tank frame's orientation: unit quaternions in MuJoCo's (w, x, y, z)
            order (norm within 1e-5 of 1; q and −q are the same rotation, so a sign
            flip between samples does nothing), or rotation matrices tank → world.
        pivot : float
            Height of the pivot above the quiescent liquid's c.g., m (as the constructor's).
        smoothing : None, 0 or (σ_position, σ_angle)
            The noise the spline of each component may leave: the RMS distance of the
            samples from it, a pair (m for x, y, z; rad for the angles).  None (the
            default) estimates each component's σ from its 4th differences, as the
            record fit does for a measured tank displacement; 0 interpolates.
        max_frequency : float
            The motion's highest circular frequency, rad/s (>= 0; the engines' output
            sampling; default 0: the model's own frequencies set it).

        Returns
        -------
        RigidMotion
            Each component a piecewise-polynomial :class:`~sloshsim.Prescribed` (a quintic
            spline with its exact rate and acceleration), which the compiled MuJoCo plugin runs.

        Raises
        ------
        ValueError
            In one line naming the parameter: shapes that do not match, fewer than six
            samples, times not strictly increasing, NaNs, quaternions that are not unit or
            matrices that are not rotations, a pitch (the gimbal's middle angle) beyond ±85°.

        Warns
        -----
        PitchWarning
            If the pitch or the yaw exceeds 10°.
        """
        parts = pose_excitations(times, positions, orientations, smoothing=smoothing, max_frequency=max_frequency)
        return cls(**parts, pivot=pivot)

    @classmethod
    def from_joint_log(
        cls,
        robot: object,
        times: ArrayLike,
        q: ArrayLike,
        body_or_site: str,
        *,
        pivot: float = 0.0,
        offset_pos: ArrayLike | None = None,
        offset_quat: ArrayLike | None = None,
        smoothing: float | Sequence[float] | None = None,
        max_frequency: float = 0.0,
    ) -> RigidMotion:
        """The rigid motion of a tank carried by a robot, from the robot's joint log.

        Parameters
        ----------
        robot : path, MjModel or MjSpec
            The robot: an MJCF (``<mujoco>``) or URDF (``<robot>``) file, which MuJoCo loads.
        times : array (n,)
            The log's times, s (as :meth:`from_poses`').
        q : array (n, nq)
            The joint log: the robot's ``qpos`` at each time (a free or ball joint's
            quaternion included).
        body_or_site : str
            The body or site that carries the tank (``"body:NAME"`` or ``"site:NAME"``
            if a body and a site share the name).
        pivot : float
            Height of the pivot above the quiescent liquid's c.g., m.
        offset_pos, offset_quat : array (3,), array (4,), optional
            The tank frame in the body's or site's frame: its origin, the pivot, m, and
            its orientation, a unit quaternion (w, x, y, z) (default: the frame itself).
        smoothing, max_frequency
            As :meth:`from_poses`'.

        Notes
        -----
        MuJoCo's forward kinematics (``mj_kinematics``) gives the frame's world pose at
        each sample; moved by the offset it is the tank frame at the pivot: its origin is
        the pivot and its z axis the tank axis.  A site on the tank's bottom centre with
        the liquid's c.g. h above it is ``pivot=-h``.  The poses go to :meth:`from_poses`.
        """
        t, pos, rot = joint_log_poses(robot, times, q, body_or_site, offset_pos=offset_pos, offset_quat=offset_quat)
        return cls.from_poses(t, pos, rot, pivot=pivot, smoothing=smoothing, max_frequency=max_frequency)

    def __repr__(self) -> str:
        parts = [f"{n}={_summary(getattr(self, n))}" for n in self.moving]
        return f"RigidMotion({', '.join(parts + [f'pivot={self.pivot!r}'])})"

    def component(self, name: str) -> Excitation:
        """The excitation of one of :data:`AXES`."""
        if name not in AXES:
            raise ValueError(f"component must be one of {', '.join(AXES)} (got {name!r})")
        return getattr(self, name)

    @property
    def moving(self) -> tuple[str, ...]:
        """The components that are not :class:`~sloshsim.Still`, in the order of :data:`AXES`."""
        return tuple(n for n in AXES if not isinstance(getattr(self, n), Still))

    @property
    def rotates(self) -> bool:
        """True if any angle moves."""
        return any(n in self.moving for n in GIMBAL)

    @property
    def max_frequency(self) -> float:
        """Highest circular frequency of any component, rad/s."""
        return max(float(getattr(self, n).max_frequency or 0.0) for n in AXES)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Where any component's acceleration or one of its derivatives jumps, s."""
        return tuple(sorted({b for n in AXES for b in getattr(self, n).breakpoints}))

    def as_tank_motion(self) -> TankMotion | None:
        """The equal :class:`~sloshsim.TankMotion` if only ``y`` and ``pitch`` move, else None."""
        if set(self.moving) <= {"y", "pitch"}:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PitchWarning)
                return TankMotion(self.y, self.pitch, self.pivot)
        return None

    def sample(self, t: ArrayLike) -> FloatArray:
        """(x, ẋ, ẍ, y, ẏ, ÿ, z, ż, z̈, then pitch, yaw, roll with their rates and accelerations)
        at ``t``, shape (len(t), 18): a triple per component of :data:`AXES`."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ones = np.ones_like(t)
        cols = []
        for name in AXES:
            ex = getattr(self, name)
            cols += [ex.displacement(t), ex.velocity(t), ex.acceleration(t)]
        return np.column_stack([np.asarray(c, dtype=float) * ones for c in cols])

    def rotation(self, t: ArrayLike) -> FloatArray:
        """R(t), tank frame → world, shape (len(t), 3, 3)."""
        s = self.sample(t)
        return rotation_matrix(s[:, 9], s[:, 12], s[:, 15])

    def body_kinematics(self, t: ArrayLike, gravity: float = 9.81) -> dict[str, FloatArray]:
        """The motion as the tank feels it at ``t`` (n,), all in the tank frame.

        Returns ``R`` (n, 3, 3) tank → world; ``position`` (n, 3), ``velocity``,
        ``acceleration`` of the pivot (world, m, m/s, m/s²); ``specific_force``
        f = Rᵀ(p̈ + g e_Z) (n, 3; m/s²: what an accelerometer at the pivot reads, so
        a tank at rest reads (0, 0, g)); ``omega`` Ω and ``omega_dot`` Ω̇ (n, 3;
        rad/s, rad/s²), the body's angular velocity and acceleration.
        """
        s = self.sample(t)
        R, W, Wd = body_kinematics_from_angles(s[:, [15, 16, 17, 9, 10, 11, 12, 13, 14]])
        acc = s[:, [2, 5, 8]].copy()
        acc[:, 2] += gravity
        return {
            "R": R,
            "position": s[:, [0, 3, 6]],
            "velocity": s[:, [1, 4, 7]],
            "acceleration": s[:, [2, 5, 8]],
            "specific_force": np.einsum("nji,nj->ni", R, acc),
            "omega": W,
            "omega_dot": Wd,
        }

    def scalar_components(self) -> tuple[Callable[[float], tuple[float, float, float]], ...]:
        """``t -> (x, ẋ, ẍ)`` in plain floats per component (the engines' inner loops)."""
        return tuple(scalar_motion(getattr(self, n)) for n in AXES)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able: every component's ``to_dict()``, a piecewise-polynomial Prescribed's with its
        tables (:meth:`from_poses`' splines, a planned path), so that :meth:`from_dict` rebuilds it."""
        d: dict[str, Any] = {"type": "RigidMotion"}
        for name in AXES:
            d[name] = excitation_to_dict(getattr(self, name))
        d["pivot"] = self.pivot
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> RigidMotion | None:
        """The motion :meth:`to_dict` saved; None if a component cannot be rebuilt (a Prescribed
        of a user's own functions)."""
        if d.get("type", "RigidMotion") != "RigidMotion":
            raise ValueError(f"a RigidMotion's dict must have type 'RigidMotion' (got {d.get('type')!r})")
        unknown = sorted(set(d) - {"type", "pivot", *AXES})
        if unknown:
            raise ValueError(
                f"a RigidMotion's dict has the keys type, pivot, {', '.join(AXES)} (got also {', '.join(unknown)})"
            )
        parts = {name: excitation_from_dict(d.get(name, {"type": "Still"})) for name in AXES}
        if any(p is None for p in parts.values()):
            return None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PitchWarning)
            return cls(**parts, pivot=d.get("pivot", 0.0))


def _summary(ex: Excitation) -> str:
    """An excitation in a line: its repr, a Prescribed's name, span and pieces instead of its functions."""
    if not isinstance(ex, Prescribed):
        return repr(ex)
    table = getattr(ex.accel, "piecewise", None)
    if callable(table):
        tb = table()
        return f"Prescribed({ex.name!r}, {tb.breaks[0]:.6g}–{tb.breaks[-1]:.6g} s, {len(tb.coefficients)} pieces)"
    return f"Prescribed({ex.name!r})"


def as_rigid(motion: RigidMotion | TankMotion | Excitation | None) -> RigidMotion:
    """A :class:`RigidMotion` from any motion (a TankMotion, an excitation: lateral along Y, None: still)."""
    if isinstance(motion, RigidMotion):
        return motion
    if motion is None or isinstance(motion, (Excitation, TankMotion)):
        from .motion import as_motion

        tm = as_motion(motion)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PitchWarning)
            return RigidMotion(y=tm.lateral, pitch=tm.pitch, pivot=tm.pivot)
    raise ValueError(
        f"motion must be a RigidMotion, a TankMotion, an Excitation (Harmonic, Chirp, Prescribed, Still) "
        f"or None (got {type(motion).__name__})"
    )
