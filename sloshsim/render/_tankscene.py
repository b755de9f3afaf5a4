"""The offscreen scene of one tank (:class:`TankScene`), its camera (:class:`View`), and whether it can render here."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import numpy.typing as npt

from .. import _validate as v
from .._typing import ArrayLike, FloatArray
from ..tank import CylindricalTank
from ._geometry import _CREST, _TROUGH, _WATER, FrameState, IntArray, _disc, _side, surface_elevation
from ._gl import _egl_context_patch

if TYPE_CHECKING:
    import mujoco

    from ..liquid import LiquidModel
    from ..model import BauerModel
    from ..pendulum import PendulumModel

#: What a frame can show; ``TankScene(parts=...)`` selects a subset.
PARTS = ("floor", "tank", "liquid", "surface", "mass", "spring", "paraboloid", "axis", "arrow")

#: Texels of the surface's trough-to-crest colour ramp.
#: The largest frame width or height, pixels (OpenGL's renderbuffers are 8192 or more everywhere).
MAX_FRAME = 8192
_RAMP = 64


@dataclass(frozen=True)
class View:
    """Camera: degrees and multiples of the tank radius.

    ``azimuth`` 150° looks obliquely across the excitation axis (MuJoCo Y runs
    left to right on the screen); ``elevation`` is negative looking down.
    ``distance`` is in tank radii from the look-at point at the liquid's
    surface height; None chooses one that fits the tank.
    """

    azimuth: float = 145.0
    elevation: float = -22.0
    distance: float | None = None

    @classmethod
    def top(cls) -> View:
        """Straight down (MuJoCo Y up on the screen, X to the right)."""
        return cls(azimuth=90.0, elevation=-90.0)


def _floats(a: ArrayLike) -> str:
    return " ".join(f"{x:.6g}" for x in np.asarray(a, dtype=float).ravel())


def _mjcf(
    tank: CylindricalTank,
    width: int,
    height: int,
    wall_height: float,
    disc: tuple[FloatArray, FloatArray, IntArray, IntArray],
    side_faces: IntArray,
    n_azimuth: int,
    pivot_height: float,
) -> str:
    a, h = tank.radius, tank.fill_height
    floor = 4.0 * a + 2.0 * h
    X, Y, faces, _ = disc
    surf_v = np.column_stack([a * X, a * Y, np.full_like(X, h)])
    th = np.linspace(0.0, 2.0 * np.pi, n_azimuth, endpoint=False)
    ring = np.column_stack([a * np.sin(th), a * np.cos(th)])
    side_v = np.concatenate(
        [np.column_stack([ring, np.zeros(n_azimuth)]), np.column_stack([ring, np.full(n_azimuth, h)])]
    )
    side_n = np.concatenate([np.column_stack([ring / a, np.zeros(n_azimuth)])] * 2)
    return f"""
<mujoco model="sloshsim-render">
  <visual>
    <global offwidth="{width}" offheight="{height}"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.93 0.93 0.93" rgb2="0.83 0.83 0.85"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.0"/>
    <!-- Its pixels are replaced after compilation by a trough-to-crest colour ramp;
         the surface's texture coordinate u follows the local elevation. -->
    <texture name="ramp" type="2d" builtin="flat" width="{_RAMP}" height="2" rgb1="0.2 0.5 0.9"/>
    <material name="water" texture="ramp" rgba="1 1 1 0.62" specular="0.5" shininess="0.5"/>
    <material name="water_side" rgba="{_floats(_WATER)} 0.25" specular="0.2"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="1 1 1" rgb2="0.82 0.86 0.92"
             width="64" height="64"/>
    <mesh name="surface" inertia="shell" vertex="{_floats(surf_v)}"
          texcoord="{_floats(np.tile([0.5, 0.5], (len(surf_v), 1)))}"
          normal="{_floats(np.tile([0.0, 0.0, 1.0], (len(surf_v), 1)))}" face="{" ".join(map(str, faces.ravel()))}"/>
    <mesh name="side" inertia="shell" vertex="{_floats(side_v)}" normal="{_floats(side_n)}"
          face="{" ".join(map(str, side_faces.ravel()))}"/>
  </asset>
  <worldbody>
    <light name="key" pos="{-2 * a} {-1.5 * a} {h + 6 * a}" dir="0.3 0.25 -1" diffuse="0.6 0.6 0.6"
           castshadow="false"/>
    <geom name="floor" type="plane" size="{floor} {floor} 0.01" material="floor" contype="0" conaffinity="0"/>
    <body name="tank">
      <joint name="tank_x" type="slide" axis="1 0 0"/>
      <joint name="tank_y" type="slide" axis="0 1 0"/>
      <joint name="tank_z" type="slide" axis="0 0 1"/>
      <joint name="tank_roll" type="hinge" axis="0 0 1" pos="0 0 {pivot_height}"/>
      <joint name="tank_pitch" type="hinge" axis="-1 0 0" pos="0 0 {pivot_height}"/>
      <joint name="tank_yaw" type="hinge" axis="0 1 0" pos="0 0 {pivot_height}"/>
      <geom name="wall" type="cylinder" size="{a} {wall_height / 2}" pos="0 0 {wall_height / 2}"
            rgba="0.75 0.82 0.9 0.16" contype="0" conaffinity="0" mass="1"/>
      <geom name="base" type="cylinder" size="{1.04 * a} {0.02 * a}" pos="0 0 {-0.025 * a}"
            rgba="0.35 0.38 0.42 1" contype="0" conaffinity="0" mass="1"/>
      <geom name="rim" type="cylinder" size="{1.02 * a} {0.01 * a}" pos="0 0 {wall_height}"
            rgba="0.55 0.6 0.66 0.7" contype="0" conaffinity="0" mass="0.1"/>
      <geom name="surface" type="mesh" mesh="surface" material="water" contype="0" conaffinity="0" mass="0.1"/>
      <geom name="side" type="mesh" mesh="side" material="water_side" contype="0" conaffinity="0" mass="0.1"/>
    </body>
  </worldbody>
</mujoco>
"""


class TankScene:
    """An offscreen renderer of one tank; call :meth:`render` per frame, then :meth:`close`.

    Parameters
    ----------
    tank : CylindricalTank
        Radius and fill height of what is drawn (and ε1, K of eq. 2.7).
    C : float, optional
        Paraboloid parameter of the drawn paraboloid (default: the tank's).
    width, height : int
        Image size, pixels.
    view : View, optional
        Camera.
    parts : sequence of str, optional
        Which of :data:`PARTS` to draw (default all).
    n_radial, n_azimuth : int
        Resolution of the surface mesh (rings, sectors).
    arrow_reference : float, optional
        Tank displacement (m) drawn as an arrow 0.6 a long; default: the
        displacement itself (the arrow then only shows the direction).
    model : BauerModel or LiquidModel, optional
        Where the slosh masses sit (their heights H_n) and, for a BauerModel,
        C; default one mass at the tank's first-mode height.
    pivot : float
        Height of the pitch axis above the quiescent c.g., m (a TankMotion's pivot).

    The free surface and the liquid's side wall are two meshes of the model
    whose vertices are rewritten and uploaded to the GPU at every frame
    (``mjr_uploadMesh``): one draw call each, where hundreds of separate
    triangles would make a frame several times slower.
    """

    def __init__(
        self,
        tank: CylindricalTank,
        *,
        C: float | None = None,
        width: int = 480,
        height: int = 360,
        view: View | None = None,
        parts: Collection[str] = PARTS,
        n_radial: int = 14,
        n_azimuth: int = 64,
        arrow_reference: float | None = None,
        model: BauerModel | LiquidModel | PendulumModel | None = None,
        pivot: float = 0.0,
    ) -> None:
        import mujoco

        if not isinstance(tank, CylindricalTank):
            raise ValueError(f"tank must be a CylindricalTank (got {type(tank).__name__})")
        self.tank = tank
        self.width = v.integer_at_least("width", width, 16)
        self.height = v.integer_at_least("height", height, 16)
        for label, size in (("width", self.width), ("height", self.height)):
            if size > MAX_FRAME:
                raise ValueError(
                    f"{label} must be an integer in [16, {MAX_FRAME}] (got {size}): larger frames exceed "
                    f"OpenGL's offscreen buffers"
                )
        self.view = view or View()
        unknown = set(parts) - set(PARTS)
        if unknown:
            raise ValueError(f"parts must be among {', '.join(PARTS)} (got {', '.join(sorted(unknown))})")
        self.parts = frozenset(parts)
        self.C = tank.paraboloid_parameter if C is None else v.nonnegative("C", C)
        a, h = tank.radius, tank.fill_height
        self.wall_height = h + max(0.8 * a, 0.35 * h)
        modes = getattr(model, "modes", None)
        if modes is not None:  # a LiquidModel: every mode at its own height
            self.rest_heights = [h / 2.0 + m.height for m in modes]
            if C is None:
                self.C = modes[0].C
        else:
            self.rest_heights = [h / 2.0 + float(tank.slosh_height(1))]
        self.rest_height = self.rest_heights[0]
        self.pivot = v.finite("pivot", pivot)
        self.arrow_reference = arrow_reference
        self._mj = mujoco
        nr = v.integer_at_least("n_radial", n_radial, 2)
        na = v.integer_at_least("n_azimuth", n_azimuth, 8)
        self._disc = _disc(nr, na)
        self._side_faces = _side(na)
        self._na = na
        self.model = mujoco.MjModel.from_xml_string(
            _mjcf(
                tank, self.width, self.height, self.wall_height, self._disc, self._side_faces, na, h / 2.0 + self.pivot
            )
        )

        def name(kind: mujoco.mjtObj, n: str) -> int:
            return mujoco.mj_name2id(self.model, kind, n)

        hide = {"floor": ("floor",), "tank": ("wall", "base", "rim"), "surface": ("surface",), "liquid": ("side",)}
        for part, geoms in hide.items():
            if part not in self.parts:
                for g in geoms:
                    self.model.geom_rgba[name(mujoco.mjtObj.mjOBJ_GEOM, g)] = 0.0
                    self.model.geom_matid[name(mujoco.mjtObj.mjOBJ_GEOM, g)] = -1
        self._meshes: dict[str, tuple[int, FloatArray, FloatArray, int, int, int, int]] = {}
        for m in ("surface", "side"):
            gid = name(mujoco.mjtObj.mjOBJ_GEOM, m)
            mid = name(mujoco.mjtObj.mjOBJ_MESH, m)
            # The compiler moves a mesh to its centroid and principal axes and
            # puts that transform into the geom: undo it to write body-frame
            # vertices.
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, self.model.geom_quat[gid])
            self._meshes[m] = (
                mid,
                self.model.geom_pos[gid].copy(),
                R.reshape(3, 3),
                int(self.model.mesh_vertadr[mid]),
                int(self.model.mesh_vertnum[mid]),
                int(self.model.mesh_normaladr[mid]),
                int(self.model.mesh_normalnum[mid]),
            )
        mid = self._meshes["surface"][0]
        self._tc = (int(self.model.mesh_texcoordadr[mid]), int(self.model.mesh_texcoordnum[mid]))
        tid = name(mujoco.mjtObj.mjOBJ_TEXTURE, "ramp")
        tadr, tw, th, tc = (
            int(self.model.tex_adr[tid]),
            int(self.model.tex_width[tid]),
            int(self.model.tex_height[tid]),
            int(self.model.tex_nchannel[tid]),
        )
        u = np.linspace(0.0, 1.0, tw)[:, None]
        ramp = (255 * ((1 - u) * _TROUGH + u * _CREST)).astype(np.uint8)
        img = np.broadcast_to(
            ramp[None, :, :tc] if tc <= 3 else np.concatenate([ramp, np.full((tw, 1), 255, np.uint8)], 1)[None],
            (th, tw, tc),
        )
        self.model.tex_data[tadr : tadr + tw * th * tc] = img.ravel()
        self.data = mujoco.MjData(self.model)
        self._qadr = self.model.jnt_qposadr[name(mujoco.mjtObj.mjOBJ_JOINT, "tank_y")]
        self._padr = self.model.jnt_qposadr[name(mujoco.mjtObj.mjOBJ_JOINT, "tank_pitch")]
        # The pose's six components in the order of RigidMotion's AXES (the joints compose as
        # its gimbal: slides, then roll, pitch, yaw about the pivot, each about its turned axis).
        self._pose_adr = [
            self.model.jnt_qposadr[name(mujoco.mjtObj.mjOBJ_JOINT, j)]
            for j in ("tank_x", "tank_y", "tank_z", "tank_pitch", "tank_yaw", "tank_roll")
        ]
        self._tank_body = name(mujoco.mjtObj.mjOBJ_BODY, "tank")
        with _egl_context_patch():
            self.renderer = mujoco.Renderer(self.model, self.height, self.width, max_geom=2000)
        mujoco.mjr_uploadTexture(self.model, self.renderer._mjr_context, tid)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.azimuth = self.view.azimuth
        self.camera.elevation = self.view.elevation
        if self.view.distance is None:
            # Fit the tank's height (or width, if wider) with some margin.
            self.camera.distance = 1.6 * max(self.wall_height, 2.0 * a) / min(1.0, self.width / self.height)
        else:
            self.camera.distance = self.view.distance * a
        self._lookat = np.array([0.0, 0.0, 0.5 * self.wall_height])
        self._depth = False

    # -- geometry ----------------------------------------------------------------
    def _set_mesh(self, which: str, verts: FloatArray, normals: FloatArray, texcoord: FloatArray | None = None) -> None:
        mid, pos, R, vadr, vnum, nadr, nnum = self._meshes[which]
        if len(verts) != vnum or len(normals) != nnum:
            raise RuntimeError(f"mesh {which!r} changed size in compilation ({vnum} vertices, {nnum} normals)")
        self.model.mesh_vert[vadr : vadr + vnum] = (verts - pos) @ R
        self.model.mesh_normal[nadr : nadr + nnum] = normals @ R
        if texcoord is not None:
            tadr, tnum = self._tc
            if tnum == len(texcoord):
                self.model.mesh_texcoord[tadr : tadr + tnum] = texcoord
        ctx = getattr(self.renderer, "_gl_context", None)
        if ctx is not None:
            ctx.make_current()
        # Renderer keeps its MjrContext private; uploading a changed mesh needs it.
        self._mj.mjr_uploadMesh(self.model, self.renderer._mjr_context, mid)

    def surface_vertices(self, state: FrameState) -> FloatArray:
        """(n, 3) free-surface vertices in the tank frame, m (z up from the tank bottom)."""
        a, h = self.tank.radius, self.tank.fill_height
        X, Y = a * self._disc[0], a * self._disc[1]
        return np.column_stack(
            [X, Y, h + surface_elevation(self.tank, state.eta, state.zeta, X, Y, higher=state.higher)]
        )

    def _update_liquid(self, state: FrameState) -> None:
        V = self.surface_vertices(state)
        faces = self._disc[2]
        fn = np.cross(V[faces[:, 1]] - V[faces[:, 0]], V[faces[:, 2]] - V[faces[:, 0]])
        N = np.zeros_like(V)
        for k in range(3):
            np.add.at(N, faces[:, k], fn)
        N /= np.linalg.norm(N, axis=1, keepdims=True)
        # Colour by elevation: crests light, troughs dark.  The scale follows
        # the wave so that a small wave still shows its high side, but not
        # below 4 % of a, so that a still surface stays one colour.
        elev = V[:, 2] - self.tank.fill_height
        scale = max(float(np.max(np.abs(elev))), 0.04 * self.tank.radius)
        tc = np.column_stack([0.5 + 0.5 * np.clip(elev / scale, -1.0, 1.0), np.full(len(V), 0.5)])
        self._set_mesh("surface", V, N, tc)
        rim = V[self._disc[3]]
        bottom = rim.copy()
        bottom[:, 2] = 0.0
        side = np.concatenate([bottom, rim])
        normals = np.concatenate([np.column_stack([rim[:, :2] / self.tank.radius, np.zeros(len(rim))])] * 2)
        self._set_mesh("side", side, normals)

    def _add(
        self, gtype: mujoco.mjtGeom, size: ArrayLike, pos: ArrayLike, mat: ArrayLike, rgba: ArrayLike
    ) -> mujoco.MjvGeom | None:
        scn = self.renderer.scene
        if scn.ngeom >= scn.maxgeom:
            return None
        g = scn.geoms[scn.ngeom]
        self._mj.mjv_initGeom(
            g,
            gtype,
            np.asarray(size, float),
            np.asarray(pos, float),
            np.asarray(mat, float).ravel(),
            np.asarray(rgba, np.float32),
        )
        g.category = self._mj.mjtCatBit.mjCAT_DECOR
        scn.ngeom += 1
        return g

    def _connector(self, gtype: mujoco.mjtGeom, width: float, p0: ArrayLike, p1: ArrayLike, rgba: ArrayLike) -> None:
        g = self._add(gtype, (0.0, 0.0, 0.0), np.zeros(3), np.eye(3), rgba)
        if g is not None:
            self._mj.mjv_connector(g, gtype, width, np.asarray(p0, float), np.asarray(p1, float))

    def _world(self, p: ArrayLike) -> FloatArray:
        """Tank-frame point(s) (m, from the bottom centre) in the world, as the tank is now."""
        d = self.data
        R = d.xmat[self._tank_body].reshape(3, 3)
        return np.asarray(p, float) @ R.T + d.xpos[self._tank_body]

    def _draw(self, s: FrameState) -> None:
        mj = self._mj
        a = self.tank.radius
        off = np.array([0.0, s.tank, 0.0])
        w = self._world
        if "axis" in self.parts:
            self._connector(
                mj.mjtGeom.mjGEOM_CAPSULE, 0.012 * a, w([0, 0, 0]), w([0, 0, self.wall_height]), (0.3, 0.3, 0.3, 0.8)
            )
        if "paraboloid" in self.parts:
            th = np.linspace(0, 2 * np.pi, 25)
            for rho in (0.3, 0.6):
                r = rho * a
                z = self.rest_height + self.C / (2 * a) * r * r
                pts = w(np.stack([r * np.sin(th), r * np.cos(th), np.full_like(th, z)], axis=-1))
                for p0, p1 in zip(pts[:-1], pts[1:]):
                    self._connector(mj.mjtGeom.mjGEOM_LINE, 1.5, p0, p1, (0.9, 0.55, 0.1, 1.0))
        rises = s.rises
        for n, ((eta, zeta), rest) in enumerate(zip(s.modes, self.rest_heights)):
            z_mass = rest + rises[n]
            mass_pos = w([a * zeta, a * eta, z_mass])
            # Higher modes' masses are smaller (and drawn smaller), in a fainter red.
            size = 0.1 * a * (0.6 if n else 1.0)
            if "spring" in self.parts:
                self._spring(w([0.0, 0.0, z_mass]), mass_pos)
            if "mass" in self.parts:
                self._add(
                    mj.mjtGeom.mjGEOM_SPHERE,
                    (size,) * 3,
                    mass_pos,
                    np.eye(3),
                    (0.85, 0.2, 0.15, 1.0) if n == 0 else (0.9, 0.45, 0.35, 1.0),
                )
        if "arrow" in self.parts and s.tank != 0.0:
            ref = self.arrow_reference or abs(s.tank)
            length = 0.6 * a * s.tank / ref
            start = np.array([0.0, 1.06 * a * np.sign(length), 0.0]) + off
            if abs(length) > 1e-3 * a:
                self._connector(
                    mj.mjtGeom.mjGEOM_ARROW, 0.05 * a, start, start + [0.0, length, 0.0], (0.1, 0.6, 0.2, 1.0)
                )

    def _spring(self, p0: ArrayLike, p1: ArrayLike, turns: int = 6, points: int = 37) -> None:
        p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
        d = p1 - p0
        L = float(np.linalg.norm(d))
        a = self.tank.radius
        if L < 0.02 * a:
            return
        e = d / L
        n1 = np.cross(e, [0.0, 0.0, 1.0])
        if np.linalg.norm(n1) < 1e-9:
            n1 = np.array([1.0, 0.0, 0.0])
        n1 /= np.linalg.norm(n1)
        n2 = np.cross(e, n1)
        s = np.linspace(0.0, 1.0, points)
        coil = 0.04 * a * ((s > 0.1) & (s < 0.9))
        ph = 2 * np.pi * turns * s
        pts = p0 + np.outer(s * L, e) + coil[:, None] * (np.outer(np.cos(ph), n1) + np.outer(np.sin(ph), n2))
        for q0, q1 in zip(pts[:-1], pts[1:]):
            self._connector(self._mj.mjtGeom.mjGEOM_CAPSULE, 0.006 * a, q0, q1, (0.25, 0.25, 0.3, 1.0))

    # -- rendering ---------------------------------------------------------------------
    def render(self, state: FrameState, *, depth: bool = False, overlay: str | None = None) -> npt.NDArray[Any]:
        """One frame: (height, width, 3) uint8, or with ``depth`` the (height, width) depth in m."""
        mj = self._mj
        if {"surface", "liquid"} & self.parts:
            self._update_liquid(state)
        if state.pose:
            self.data.qpos[self._pose_adr] = state.pose
        else:
            self.data.qpos[self._pose_adr] = 0.0
            self.data.qpos[self._qadr] = state.tank
            self.data.qpos[self._padr] = state.pitch
        mj.mj_forward(self.model, self.data)
        # The camera looks at the tank's mean position, not its shaking: the
        # tank's motion stays visible against the floor.
        self.camera.lookat[:] = self._lookat
        self.renderer.update_scene(self.data, camera=self.camera)
        self._draw(state)
        if depth != self._depth:
            (self.renderer.enable_depth_rendering if depth else self.renderer.disable_depth_rendering)()
            self._depth = depth
        img = self.renderer.render()
        if overlay and not depth:
            img = _overlay(img, overlay)
        return img

    def close(self) -> None:
        if getattr(self, "renderer", None) is not None:
            self.renderer.close()
            self.renderer = None

    def __enter__(self) -> TankScene:
        return self

    def __exit__(self, *exc: object) -> Literal[False]:
        self.close()
        return False


def _overlay(img: npt.NDArray[np.uint8], text: str) -> npt.NDArray[np.uint8]:
    """Text in the two top corners (Pillow, which imageio depends on), beside the tank.

    The first half of the lines stands top left, the rest top right (right-aligned),
    each line wrapped at word boundaries to under a quarter of the frame's width:
    there the default camera shows the floor and the sky, not the tank, whose lid
    the text ran over when it spanned the frame (and, in one tall column, over a
    wide tank's lid).  A pale box behind each part keeps it readable on the floor.
    """
    from PIL import Image, ImageDraw, ImageFont

    im = Image.fromarray(img).convert("RGBA")
    draw = ImageDraw.Draw(im)
    size = max(10, img.shape[0] // 30)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has one bitmap size
        font = ImageFont.load_default()
    room = 0.23 * img.shape[1]

    def wrapped(block: list[str]) -> str:
        lines: list[str] = []
        for line in block:
            # whole clauses ("nu = 1.000,") where they fit, else words
            clauses = [c + "," for c in line.split(", ")]
            clauses[-1] = clauses[-1][:-1]
            words = [w for c in clauses for w in ([c] if draw.textlength(c, font=font) <= room else c.split(" "))]
            cur = words[0]
            for w in words[1:]:
                if draw.textlength(f"{cur} {w}", font=font) <= room:
                    cur = f"{cur} {w}"
                else:
                    lines.append(cur)
                    cur = "  " + w
            lines.append(cur)
        return "\n".join(lines)

    given = text.splitlines() or [""]
    half = (len(given) + 1) // 2
    shade = Image.new("RGBA", im.size, (0, 0, 0, 0))
    parts = []
    for block, right in ((given[:half], False), (given[half:], True)):
        if not block:
            continue
        part = wrapped(block)
        box = draw.multiline_textbbox((0, 0), part, font=font, spacing=2, align="right" if right else "left")
        x = img.shape[1] - 6 - (box[2] - box[0]) - box[0] if right else 6
        box = draw.multiline_textbbox((x, 5), part, font=font, spacing=2, align="right" if right else "left")
        ImageDraw.Draw(shade).rectangle((box[0] - 3, box[1] - 3, box[2] + 3, box[3] + 4), fill=(255, 255, 255, 190))
        parts.append(((x, 5), part, right))
    im = Image.alpha_composite(im, shade)
    draw = ImageDraw.Draw(im)
    for xy, part, right in parts:
        draw.multiline_text(xy, part, fill=(20, 20, 30), font=font, spacing=2, align="right" if right else "left")
    return np.asarray(im.convert("RGB"))


_REASON: str | None = None


def unavailable_reason() -> str | None:
    """None if offscreen rendering works here; otherwise one line saying why not."""
    global _REASON
    if _REASON is not None:
        return _REASON or None
    try:
        import mujoco

        blank = mujoco.MjModel.from_xml_string(
            "<mujoco><visual><global offwidth='32' offheight='24'/></visual><worldbody/></mujoco>"
        )
        with _egl_context_patch():
            mujoco.Renderer(blank, 24, 32).close()
    except Exception as exc:  # any failure to get a GL context means: cannot render here
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        _REASON = (
            f"no OpenGL/EGL rendering available ({type(exc).__name__}: {first}); on Debian/Ubuntu "
            f"install libegl1 libegl-mesa0 libgl1-mesa-dri and set MUJOCO_GL=egl"
        )
        return _REASON
    # GL works: a failure from here on is a defect of the scene, and it surfaces.
    with TankScene(CylindricalTank(0.1, 0.1), width=32, height=24) as scene:
        scene.render(FrameState(0.0, 0.0))
    _REASON = ""
    return None
