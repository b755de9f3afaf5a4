"""Offscreen rendering of a run: translucent tank, moving free surface, slosh mass and spring.

Frames are drawn by :class:`mujoco.Renderer` (headless through EGL on Linux:
``MUJOCO_GL=egl``; Debian packages ``libegl1 libegl-mesa0 libgl1-mesa-dri``
give Mesa's software EGL on a machine without a GPU).  The static scene
(floor, lights, the tank's walls on a slide joint) is a small MJCF model
built here; what moves with the liquid is added to the scene every frame as
user geoms:

* the **free surface** as a triangle mesh: the sum of the modes' shapes
  (docs/model.md §6), mode n contributing x̄_n J1(ε_n r/a)/J1(ε_n) cos(θ − θ_n), its
  wall amplitude x̄_n from its slosh mass's radial displacement by eq. (2.7)
  (:func:`sloshsim.linear.modal_surface`) and θ_n the mass's azimuth, so the
  surface is high on the side where the masses are; the liquid's side wall
  follows the surface's height at the wall;
* every **slosh mass** on its paraboloid (the first one's drawn as faint
  rings), the **radial springs** from the tank axis to the masses, and an
  **arrow** for the tank's displacement (magnified: the excitation is
  millimetres).  A pitching tank (the total liquid system) is drawn tilted
  about its pivot; the surface is drawn relative to the tank, as the modes
  describe it.

Axes: MuJoCo z up; the excitation (paper's y, η, ``Trajectory.tank``) is
along MuJoCo Y; the paper's z (ζ) along MuJoCo X (docs/model.md §2 map
(x, y, z) → (−Z, Y, X)).

Layout (private submodules, everything public re-exported here):

* ``_gl`` — MUJOCO_GL defaults to EGL; EGL for mujoco.Renderer even when mujoco was imported first;
* ``_geometry`` — :class:`FrameState`, :func:`state_at`, :func:`surface_elevation`, the meshes;
* ``_tankscene`` — :class:`TankScene`, :class:`View`, :data:`PARTS`, :func:`unavailable_reason`;
* ``_liquid`` — :func:`draw_liquid`, the liquid in any MuJoCo scene;
* ``_movie`` — :func:`render_frame`, :func:`write_frame`, :func:`write_movie`,
  :func:`frame_times`, :func:`speed_text`, :class:`MovieInfo`.
"""

# _gl first: importing it sets MUJOCO_GL before anything imports mujoco.
from ._gl import _egl_context_patch  # noqa: F401  (scripts/arm_carry.py renders its own scene with it)

# isort: split
from ._geometry import FrameState, state_at, surface_elevation
from ._liquid import draw_liquid
from ._movie import (
    MovieInfo,
    _overlay_text,  # noqa: F401  (tests read a frame's text)
    frame_times,
    render_frame,
    speed_text,
    write_frame,
    write_movie,
)
from ._tankscene import MAX_FRAME, PARTS, TankScene, View, unavailable_reason

__all__ = [
    "View",
    "FrameState",
    "TankScene",
    "MovieInfo",
    "speed_text",
    "surface_elevation",
    "state_at",
    "frame_times",
    "render_frame",
    "write_frame",
    "write_movie",
    "draw_liquid",
    "unavailable_reason",
    "PARTS",
    "MAX_FRAME",
]
