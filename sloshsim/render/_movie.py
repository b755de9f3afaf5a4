"""A run as a frame (PNG) or a movie (MP4, GIF): frame times, overlay text, the scene of a trajectory."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from .. import _validate as v
from .._io import atomic_path
from .._progress import bar
from .._typing import FloatArray
from ..tank import CylindricalTank
from ._geometry import FrameState, state_at
from ._tankscene import TankScene, View

if TYPE_CHECKING:
    from .._typing import Tank
    from ..trajectory import Trajectory


@runtime_checkable
class _Tone(Protocol):
    """A single-frequency excitation (``Harmonic`` and the like): what the overlay reports."""

    @property
    def frequency(self) -> float: ...
    @property
    def amplitude(self) -> float: ...


def frame_times(start: float, end: float, fps: float, speed: float = 1.0) -> FloatArray:
    """Simulated times of the frames: ``fps`` frames per movie second, ``speed`` simulated s per movie s.

    ``speed`` = 1 is real time, 0.5 twice slowed down.  The last frame is at
    or before ``end``.
    """
    start = v.nonnegative("start", start) if start >= 0 else v.finite("start", start)
    end = v.finite("end", end)
    fps = v.positive("fps", fps)
    speed = v.positive("speed", speed)
    if end < start:
        raise ValueError(f"end must not be before start (got start={start:g} s, end={end:g} s)")
    dt = speed / fps
    n = int(math.floor((end - start) / dt + 1e-9)) + 1
    return start + dt * np.arange(n, dtype=np.float64)


def _tank_for(traj: Trajectory, tank: Tank | None, fill_height: float | None) -> CylindricalTank:
    if tank is None and fill_height is None:
        tank = getattr(traj.model, "tank", None)  # a LiquidModel knows its tank
    if tank is not None:
        if not isinstance(tank, CylindricalTank):
            raise ValueError(
                f"tank must be a CylindricalTank: the renderer draws cylinders (got {type(tank).__name__})"
            )
        return tank
    if fill_height is None:
        raise ValueError("give tank=CylindricalTank(...) or fill_height= (m): a trajectory does not record the depth")
    radius = traj.model.radius if traj.model is not None else None
    if radius is None:
        raise ValueError("the trajectory records no model; give tank=CylindricalTank(...)")
    return CylindricalTank(radius, fill_height)


def _scene(
    traj: Trajectory,
    tank: CylindricalTank,
    width: int,
    height: int,
    view: View | None,
    arrow_reference: float | None,
) -> TankScene:
    """The scene of ``traj``: its model's masses, its motion's pivot."""
    model = traj.model
    C = getattr(model, "C", None)
    pivot = float(getattr(traj.excitation, "pivot", 0.0) or 0.0)
    return TankScene(
        tank, C=C, width=width, height=height, view=view, arrow_reference=arrow_reference, model=model, pivot=pivot
    )


def speed_text(speed: float) -> str:
    """How a movie's ``speed`` (simulated s per movie s) reads: "real time", "4x slow motion", …"""
    if speed == 1.0:
        return "real time"
    return f"{1 / speed:g}x slow motion" if speed < 1.0 else f"{speed:g}x fast motion"


def _overlay_text(
    traj: Trajectory, s: FrameState, regime: str | None, arrow_factor: float | None, speed: float | None = None
) -> str:
    """The frame's text: time (and, in a movie, its speed), ν and y0/a, regime, arrow scale."""
    lines = [f"t = {s.time:6.2f} s"]
    if speed is not None and speed != 1.0:
        lines[0] += f"  ({speed_text(speed)})"
    ex, m = traj.excitation, traj.model
    lateral = getattr(ex, "lateral", ex)  # a TankMotion's lateral part, or the excitation itself
    if isinstance(lateral, _Tone) and lateral.frequency and m is not None:
        lines.append(f"nu = {lateral.frequency / m.omega:.3f}, y0/a = {lateral.amplitude / m.radius:.3g}")
    pitch = getattr(ex, "pitch", None)
    if isinstance(pitch, _Tone) and pitch.frequency and m is not None:
        lines.append(f"pitch: nu = {pitch.frequency / m.omega:.3f}, {math.degrees(pitch.amplitude):.2g} deg")
    if m is not None and m.n_modes > 1:
        lines.append(f"{m.n_modes} modes")
    if regime:
        lines.append(f"regime: {regime}")
    if arrow_factor:
        lines.append(f"tank motion (arrow) x{arrow_factor:.0f}")
    return "\n".join(lines)


def render_frame(
    traj: Trajectory,
    time: float | None = None,
    *,
    tank: Tank | None = None,
    fill_height: float | None = None,
    width: int = 480,
    height: int = 360,
    view: View | None = None,
    overlay: bool = True,
    regime: str | None = None,
) -> npt.NDArray[np.uint8]:
    """One frame of ``traj`` at ``time`` (s; default the end): (height, width, 3) uint8."""
    tank = _tank_for(traj, tank, fill_height)
    time = float(traj.t[-1]) if time is None else time
    s = state_at(traj, time)
    ref = _arrow_reference(traj)
    with _scene(traj, tank, width, height, view, ref) as scene:
        text = _overlay_text(traj, s, regime, 0.6 * tank.radius / ref if ref else None) if overlay else None
        return scene.render(s, overlay=text)


def write_frame(traj: Trajectory, path: str | os.PathLike[str], time: float | None = None, **kwargs: Any) -> Path:
    """:func:`render_frame` written to a PNG at ``path`` (atomically)."""
    import imageio.v3 as iio

    img = render_frame(traj, time, **kwargs)
    path = Path(path)
    with atomic_path(path) as tmp:
        iio.imwrite(tmp, img)
    return path


def _arrow_reference(traj: Trajectory) -> float | None:
    tank = np.asarray(traj.tank)
    if not np.all(np.isfinite(tank)):
        return None
    ref = float(np.max(np.abs(tank)))
    return ref if ref > 0 else None


@dataclass(frozen=True)
class MovieInfo:
    """What :func:`write_movie` wrote: path, frame count, fps, speed, simulated span (s), size (px)."""

    path: Path
    frames: int
    fps: float
    speed: float
    start: float
    end: float
    width: int
    height: int


def write_movie(
    traj: Trajectory,
    path: str | os.PathLike[str],
    *,
    tank: Tank | None = None,
    fill_height: float | None = None,
    fps: float = 20.0,
    width: int = 480,
    height: int = 360,
    speed: float = 1.0,
    start: float | None = None,
    end: float | None = None,
    view: View | None = None,
    overlay: bool = True,
    regime: str | None = None,
    progress: bool | None = None,
) -> MovieInfo:
    """Render ``traj`` into an MP4 or GIF at ``path`` (atomically).

    Parameters
    ----------
    traj : Trajectory
    path : str or Path
        ``.mp4`` (H.264 by the ffmpeg binary of imageio-ffmpeg) or ``.gif``.
    tank : CylindricalTank, optional
        The tank drawn (an AxisymmetricTank is refused with ValueError: the
        renderer draws cylinders); or give ``fill_height`` (m) and the radius is
        the model's.
    fps : float
        Frames per movie second.  A GIF stores each frame's delay in whole
        hundredths of a second (at least 2), so its fps is 100/n: the
        nearest such value is used, the frames are sampled for it (the speed
        stays exact) and :attr:`MovieInfo.fps` reports it.
    width, height : int
        Pixels; an MP4 (H.264, yuv420p) needs both even.  Default 480×360.
    speed : float
        Simulated seconds per movie second: 1 real time, 0.25 four times slower.
    start, end : float, optional
        Simulated span shown, s (default: the whole run).
    overlay : bool
        Time, ν, y0/a (and ``regime`` if given) in the corner; a ``speed``
        other than 1 is stated beside the time ("4x slow motion").
    regime : str, optional
        Label shown in the overlay (e.g. the run's ``regimes.classify`` label).

    Returns
    -------
    MovieInfo
    """
    import imageio.v2 as imageio

    path = Path(path)
    fmt = path.suffix.lower()
    if fmt not in (".mp4", ".gif"):
        raise ValueError(f"path must end in .mp4 or .gif (got {str(path)!r})")
    tank = _tank_for(traj, tank, fill_height)
    width = v.integer_at_least("width", width, 16)
    height = v.integer_at_least("height", height, 16)
    if fmt == ".mp4" and (width % 2 or height % 2):
        raise ValueError(f"width and height must be even for MP4 (got {width}x{height})")
    fps = v.positive("fps", fps)
    if fmt == ".gif":
        fps = 100.0 / max(2, round(100.0 / fps))
    t0 = float(traj.t[0]) if start is None else max(float(start), float(traj.t[0]))
    t1 = float(traj.t[-1]) if end is None else min(float(end), float(traj.t[-1]))
    times = frame_times(t0, t1, fps, speed)
    ref = _arrow_reference(traj)
    factor = 0.6 * tank.radius / ref if ref else None
    with atomic_path(path) as tmp:
        if fmt == ".mp4":
            writer = imageio.get_writer(
                tmp,
                format="FFMPEG",
                mode="I",
                fps=fps,
                codec="libx264",
                quality=6,
                macro_block_size=1,
                pixelformat="yuv420p",
                ffmpeg_log_level="error",
            )
        else:
            writer = imageio.get_writer(tmp, format="GIF", mode="I", duration=1000.0 / fps, loop=0)
        try:
            with _scene(traj, tank, width, height, view, ref) as scene:
                for t in bar(times, desc=f"rendering {path.name}", unit="frame", progress=progress):
                    s = state_at(traj, t)
                    text = _overlay_text(traj, s, regime, factor, speed) if overlay else None
                    writer.append_data(scene.render(s, overlay=text))
        finally:
            writer.close()
    return MovieInfo(
        path=path,
        frames=len(times),
        fps=float(fps),
        speed=float(speed),
        start=t0,
        end=float(times[-1]),
        width=width,
        height=height,
    )
