"""What a frame shows, computed without OpenGL: the state of a run at a time, the free surface's elevation, the
surface and side-wall meshes, the liquid's colours.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
import numpy.typing as npt

from .. import linear
from .._typing import ArrayLike, FloatArray
from ..tank import CylindricalTank

if TYPE_CHECKING:
    from ..trajectory import Trajectory

#: Vertex indices of a mesh's faces (or of a ring of vertices).
IntArray: TypeAlias = npt.NDArray[np.int_]

_WATER = np.array([0.16, 0.45, 0.85])
_TROUGH = np.array([0.05, 0.22, 0.55])
_CREST = np.array([0.72, 0.90, 1.00])


@dataclass(frozen=True)
class FrameState:
    """What one frame shows.

    ``eta``, ``zeta``: slosh-mass displacement / a (Y and X, tank frame);
    ``rise``: its rise on the paraboloid, m; ``tank``: tank displacement y_T
    along Y, m; ``time``: s (for the overlay); ``pitch``: rad; ``pose``: the six
    components of a :class:`~sloshsim.RigidMotion` (x, y, z of the pivot, m;
    pitch, yaw, roll, rad), or empty for a tank that only moves along Y and
    pitches (``tank`` and ``pitch`` say it all).
    """

    eta: float
    zeta: float
    rise: float = 0.0
    tank: float = 0.0
    time: float = 0.0
    pitch: float = 0.0
    higher: tuple[tuple[float, float, float], ...] = ()
    pose: tuple[float, ...] = ()

    @property
    def modes(self) -> FloatArray:
        """(N, 2) (η_n, ζ_n) of every mode."""
        return np.array([(self.eta, self.zeta)] + [(e, z) for e, z, _ in self.higher], dtype=float)

    @property
    def rises(self) -> FloatArray:
        """(N,) every mode's rise, m."""
        return np.array([self.rise] + [r for _, _, r in self.higher], dtype=float)


def state_at(traj: Trajectory, t: float) -> FrameState:
    """The trajectory linearly interpolated at time ``t`` (s): every mode, the tank's motion."""
    t = float(t)
    if not traj.t[0] - 1e-9 <= t <= traj.t[-1] + 1e-9:
        raise ValueError(f"time must lie in the run, [{traj.t[0]:g}, {traj.t[-1]:g}] s (got {t:g})")

    def f(arr: FloatArray) -> float:
        return float(np.interp(t, traj.t, arr))

    tank = f(traj.tank) if np.all(np.isfinite(traj.tank)) else 0.0
    higher = tuple(
        (f(traj.modes[:, n, 0]), f(traj.modes[:, n, 1]), f(traj.mode_vertical[:, n])) for n in range(1, traj.n_modes)
    )
    # A run beyond y and pitch is drawn in its whole pose (the gimbal's angles interpolate
    # as the other fields: the frames are far closer than the motion changes).
    pose = tuple(f(traj.pose[:, k]) for k in range(6)) if traj.moves_in_3d else ()
    return FrameState(
        eta=f(traj.eta),
        zeta=f(traj.zeta),
        rise=f(traj.vertical),
        tank=tank,
        time=t,
        pitch=f(traj.pitch),
        higher=higher,
        pose=pose,
    )


def surface_elevation(
    tank: CylindricalTank,
    eta: float,
    zeta: float,
    X: ArrayLike,
    Y: ArrayLike,
    *,
    higher: Sequence[Sequence[float]] = (),
) -> float | FloatArray:
    """Free-surface elevation x̄ (m, up) at tank-frame points (X, Y) (m) for masses at (η, ζ), ….

    First mode (docs/model.md §6): x̄ = x̄_w J1(ε1 r/a)/J1(ε1) cos(θ − θ_s) with
    x̄_w = (a |q|)/K (eq. 2.7), θ measured from the excitation axis Y toward X
    and θ_s = atan2(ζ, η); ``higher`` ((η_n, ζ_n), … for modes 2, 3, …) adds
    their shapes.  Evaluated by :func:`sloshsim.linear.modal_surface` (linear
    in q, no division by |q| at rest).
    """
    X = np.asarray(X, dtype=float)
    Y = np.asarray(Y, dtype=float)
    r = np.hypot(X, Y)
    # wall vertices may land an ulp outside r = a
    r = np.where((r > tank.radius) & (r <= tank.radius * (1.0 + 1e-12)), tank.radius, r)
    modes = np.array([(eta, zeta)] + [tuple(q[:2]) for q in higher], dtype=float)
    # the theory's surface (sloshsim.linear), with θ measured from Y toward X
    return linear.modal_surface(tank, modes, r, np.arctan2(X, Y))


def _disc(n_radial: int, n_azimuth: int) -> tuple[FloatArray, FloatArray, IntArray, IntArray]:
    """Polar grid of the unit disc: (X, Y) vertices (θ from Y toward X) and faces, normals up."""
    rr = np.linspace(0.0, 1.0, n_radial + 1)[1:]
    th = np.linspace(0.0, 2.0 * np.pi, n_azimuth, endpoint=False)
    R, TH = np.meshgrid(rr, th, indexing="ij")
    X = np.concatenate([[0.0], (R * np.sin(TH)).ravel()])
    Y = np.concatenate([[0.0], (R * np.cos(TH)).ravel()])

    def idx(k: int, j: ArrayLike) -> IntArray:  # ring k >= 1, sector j
        return 1 + (k - 1) * n_azimuth + (np.asarray(j) % n_azimuth)

    j = np.arange(n_azimuth)
    faces = [np.column_stack([np.zeros_like(j), idx(1, j + 1), idx(1, j)])]
    for k in range(1, n_radial):
        faces.append(np.column_stack([idx(k, j), idx(k, j + 1), idx(k + 1, j + 1)]))
        faces.append(np.column_stack([idx(k, j), idx(k + 1, j + 1), idx(k + 1, j)]))
    return X, Y, np.concatenate(faces).astype(int), idx(n_radial, j)


def _side(n_azimuth: int) -> IntArray:
    """Open tube of the liquid's side wall: vertices 0..m-1 at the bottom, m..2m-1 at the top; normals out."""
    m = n_azimuth
    j = np.arange(m)
    j1 = (j + 1) % m
    # With θ from Y toward X (clockwise seen from above) this order faces outward.
    faces = np.concatenate([np.column_stack([j, j1 + m, j1]), np.column_stack([j, j + m, j1 + m])])
    return faces.astype(int)
