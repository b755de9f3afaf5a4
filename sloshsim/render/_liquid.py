"""The liquid drawn into any MuJoCo scene (a tank riding on a user's model): surface, side wall, masses."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..tank import CylindricalTank
from ._geometry import _CREST, _TROUGH, _WATER, FrameState, _disc, surface_elevation

if TYPE_CHECKING:
    import mujoco

    from ..liquid import LiquidModel
    from ..model import BauerModel
    from ..pendulum import PendulumModel


def draw_liquid(
    scene: mujoco.MjvScene,
    tank: CylindricalTank,
    state: FrameState,
    origin: ArrayLike,
    rotation: ArrayLike,
    *,
    model: LiquidModel | BauerModel | PendulumModel | None = None,
    n_radial: int = 8,
    n_azimuth: int = 32,
    masses: bool = True,
    wall: bool = True,
    alpha: float = 0.75,
) -> int:
    """Add the liquid of ``state`` to any MuJoCo scene: its free surface, side wall and slosh masses.

    For drawing a tank that rides on a user's model (a robot carrying a glass):
    after ``mujoco.Renderer.update_scene``, pass the renderer's ``scene``, the
    tank and the tank frame's world ``origin`` (3,) — the centre of its bottom —
    and ``rotation`` (3, 3) (e.g. ``data.xpos``/``data.xmat`` of the tank body).
    The surface is the sum of the modes' shapes (:func:`surface_elevation`),
    coloured from trough to crest, drawn as triangles (user geoms);
    ``model`` (a LiquidModel) places the masses at their heights.  Returns the
    number of geoms added (fewer if the scene is full).  ``wall`` draws the
    container as a translucent cylinder a third higher than the liquid.
    """
    import mujoco

    a, h = tank.radius, tank.fill_height
    X, Y, faces, rim_idx = _disc(
        v.integer_at_least("n_radial", n_radial, 2), v.integer_at_least("n_azimuth", n_azimuth, 8)
    )
    X, Y = a * X, a * Y
    elev = np.asarray(surface_elevation(tank, state.eta, state.zeta, X, Y, higher=state.higher))
    origin = np.asarray(origin, float)
    R = np.asarray(rotation, float).reshape(3, 3)

    def world(p: ArrayLike) -> FloatArray:
        return np.asarray(p, float) @ R.T + origin

    top = world(np.column_stack([X, Y, h + elev]))
    scale = max(float(np.max(np.abs(elev))), 0.04 * a)
    start = scene.ngeom

    def triangle(p0: FloatArray, p1: FloatArray, p2: FloatArray, rgba: ArrayLike) -> None:
        if scene.ngeom >= scene.maxgeom:
            return
        e1, e2 = p1 - p0, p2 - p0
        n = np.cross(e1, e2)
        norm = np.linalg.norm(n)
        if norm == 0.0:
            return
        # A triangle geom spans (0,0,0), (1,0,0), (0,1,0) of its frame: a sheared frame maps it
        # onto any triangle.
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            g,
            mujoco.mjtGeom.mjGEOM_TRIANGLE,
            np.ones(3),
            p0,
            np.column_stack([e1, e2, n / norm]).ravel(),
            np.asarray(rgba, np.float32),
        )
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        scene.ngeom += 1

    for f in faces:
        u = 0.5 + 0.5 * np.clip(float(np.mean(elev[f])) / scale, -1.0, 1.0)
        triangle(top[f[0]], top[f[1]], top[f[2]], [*((1 - u) * _TROUGH + u * _CREST), alpha])
    rim = top[rim_idx]
    base = world(np.column_stack([X[rim_idx], Y[rim_idx], np.zeros(len(rim_idx))]))
    m = len(rim_idx)
    for j in range(m):
        k = (j + 1) % m
        triangle(base[j], rim[k], base[k], [*_WATER, 0.3 * alpha])
        triangle(base[j], rim[j], rim[k], [*_WATER, 0.3 * alpha])
    if wall and scene.ngeom < scene.maxgeom:
        g = scene.geoms[scene.ngeom]
        wall_h = 1.35 * h
        mujoco.mjv_initGeom(
            g,
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            np.array([1.01 * a, wall_h / 2, 0.0]),
            world([0.0, 0.0, wall_h / 2]),
            R.ravel(),
            np.array([0.8, 0.86, 0.92, 0.18], np.float32),
        )
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        scene.ngeom += 1
    if masses:
        modes = getattr(model, "modes", None)
        heights = [h / 2.0 + mo.height for mo in modes] if modes else [h / 2.0 + float(tank.slosh_height(1))]
        for n, ((eta, zeta), rest, rise) in enumerate(zip(state.modes, heights, state.rises)):
            if scene.ngeom >= scene.maxgeom:
                break
            g = scene.geoms[scene.ngeom]
            size = 0.1 * a * (0.6 if n else 1.0)
            mujoco.mjv_initGeom(
                g,
                mujoco.mjtGeom.mjGEOM_SPHERE,
                np.full(3, size),
                world([a * zeta, a * eta, rest + rise]),
                np.eye(3).ravel(),
                np.array([0.85, 0.2, 0.15, 1.0] if n == 0 else [0.9, 0.45, 0.35, 1.0], np.float32),
            )
            g.category = mujoco.mjtCatBit.mjCAT_DECOR
            scene.ngeom += 1
    return scene.ngeom - start
