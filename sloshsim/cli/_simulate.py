"""``sloshsim simulate`` and ``sloshsim render``: one run of an engine, saved or as a movie."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .. import config as cfg
from ._common import Subparsers, _check_run, _common, _emit, _integer_at_least, _nonneg, _pos, _settings


def add_simulate(sub: Subparsers) -> None:
    """The ``simulate`` subcommand: the shared options, ``--no-plot``."""
    sm = sub.add_parser(
        "simulate",
        help="one run; writes the trajectory (CSV or NPZ) and a time-history plot",
        parents=[_common(out_help="trajectory file, .npz or .csv", out_default="sloshsim-run.npz")],
        description="Simulate the tank shaken by y_T = y0 cos(Omega t) with MuJoCo or the reference "
        "ODE; write the trajectory (time, slosh-mass state, forces, energy, tank motion) and "
        "<out>.png, and print the steady state (amplitudes, wall wave height, swirl, regime).",
    )
    sm.add_argument("--no-plot", action="store_true", help="do not write the time-history plot (<out>.png)")
    sm.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .. import figures
    from .._io import atomic_set

    s = _settings(args)
    out = Path(args.out)
    if out.suffix.lower() not in (".npz", ".csv"):
        raise ValueError(f"--out must end in .npz or .csv (got {str(out)!r})")
    _check_run(args, s)
    traj = cfg.simulate(s, progress=args.progress)
    plot = None if args.no_plot else out.with_suffix(".png")
    # The trajectory and its plot are one set: both replace the previous run's, or neither.
    with atomic_set(out, *([plot] if plot else [])) as tmps:
        traj.save(tmps[0])
        if plot:
            figures.plot_trajectory(traj, tmps[1], tank=s.tank)
    summ = figures.summarize(traj, tank=s.tank)
    result = {"trajectory": out, "plot": plot, "engine": traj.engine, "settings": s.to_dict(), "summary": summ}
    text = (
        f"{traj.engine}: {len(traj)} samples over {traj.t[-1]:g} s -> {out}"
        + (f", plot {plot}" if plot else "")
        + "\n"
        + figures.summary_text(summ)
    )
    _emit(args, result, text)
    return 0


def add_render(sub: Subparsers) -> None:
    """The ``render`` subcommand: the shared options and the movie's."""
    rn = sub.add_parser(
        "render",
        help="an animation of a run (MP4 or GIF)",
        parents=[_common(out_help="movie file, .mp4 or .gif", out_default="sloshsim.mp4")],
        description="Render a run offscreen (MuJoCo Renderer, EGL): translucent tank, free "
        "surface in the first-mode shape, slosh mass and spring, tank displacement.",
    )
    rn.add_argument(
        "--trajectory",
        metavar="FILE",
        help="render a saved trajectory (.npz/.csv) instead of running one; give the tank flags it was made with",
    )
    rn.add_argument("--fps", type=_pos, default=20.0, help="frames per second of the movie (default 20)")
    rn.add_argument("--width", type=_integer_at_least(16), default=480, help="pixels (default 480)")
    rn.add_argument("--height", type=_integer_at_least(16), default=360, help="pixels (default 360)")
    rn.add_argument(
        "--speed",
        type=_pos,
        default=1.0,
        help="simulated seconds per movie second: 1 real time, 0.5 slow motion (default 1)",
    )
    rn.add_argument("--start", type=_nonneg, metavar="S", help="first simulated time shown, s (default: run start)")
    rn.add_argument("--end", type=_nonneg, metavar="S", help="last simulated time shown, s (default: run end)")
    rn.add_argument("--no-overlay", action="store_true", help="no text (time, nu, regime) on the frames")
    rn.set_defaults(func=_cmd_render)


def _cmd_render(args: argparse.Namespace) -> int:
    from .. import figures, render
    from ..trajectory import Trajectory

    s = _settings(args)
    # Everything that can be refused is refused before a run is spent on it.
    out = Path(args.out)
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"--out must end in .mp4 or .gif (got {str(out)!r})")
    for flag, size in (("--width", args.width), ("--height", args.height)):
        if size > render.MAX_FRAME:
            raise ValueError(f"{flag} must be at most {render.MAX_FRAME} pixels (got {size})")
    if out.suffix.lower() == ".mp4" and (args.width % 2 or args.height % 2):
        raise ValueError(f"--width and --height must be even for MP4 (got {args.width}x{args.height})")
    if args.start is not None and args.end is not None and args.end < args.start:
        raise ValueError(f"--end must not be before --start (got --start {args.start:g} --end {args.end:g})")
    if not args.trajectory:
        _check_run(args, s)
    reason = render.unavailable_reason()
    if reason:
        raise cfg.Unavailable(reason)
    if args.trajectory:
        try:
            traj = Trajectory.load(args.trajectory)
        except OSError:
            raise  # missing or unreadable: its own message names the file
        except Exception as exc:  # a damaged or foreign file fails in many ways (zip, JSON, arrays)
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ValueError(
                f"--trajectory {args.trajectory!r} is not a readable sloshsim trajectory (.npz or .csv "
                f"written by sloshsim simulate): {first}"
            ) from None
        if traj.model is None:
            raise ValueError(f"{args.trajectory!r} does not record its model; cannot render it")
        if not math.isclose(traj.model.radius, s.radius, rel_tol=1e-9):
            raise ValueError(
                f"{args.trajectory!r} was made with a tank of radius {traj.model.radius:g} m; give "
                f"--radius {traj.model.radius:g} and the --fill-height it was made with "
                f"(got --radius {s.radius:g})"
            )
        tank = s.tank
    else:
        traj = cfg.simulate(s, progress=args.progress)
        tank = s.tank
    # The regime of the run's steady state, in words on the movie (None if the run is too short to tell).
    if args.no_overlay:
        label = regime = None
    else:
        summ = figures.summarize(traj)
        label, regime = summ["regime"], summ["regime_text"]
    info = render.write_movie(
        traj,
        out,
        tank=tank,
        fps=args.fps,
        width=args.width,
        height=args.height,
        speed=args.speed,
        start=args.start,
        end=args.end,
        overlay=not args.no_overlay,
        regime=regime,
        progress=args.progress,
    )
    _emit(
        args,
        {
            "movie": info.path,
            "frames": info.frames,
            "fps": info.fps,
            "speed": info.speed,
            "start_s": info.start,
            "end_s": info.end,
            "width": info.width,
            "height": info.height,
            "regime": label,
            "regime_text": regime,
        },
        f"wrote {info.path}: {info.frames} frames at {info.fps:g} fps, {info.width}x{info.height}, "
        f"t = {info.start:g}..{info.end:g} s, "
        + render.speed_text(info.speed)
        + (f"; run's regime {regime}" if regime else ""),
    )
    return 0
