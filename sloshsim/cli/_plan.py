"""``sloshsim plan``: a rest-to-rest move of the tank (library: :mod:`sloshsim.plan`)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from .. import config as cfg
from ._common import (
    MAX_PATH_SAMPLES,
    MAX_RATE,
    Subparsers,
    _common,
    _down,
    _emit,
    _modes,
    _number,
    _pos,
    _settings,
)


def add_plan(sub: Subparsers) -> None:
    """The ``plan`` subcommand: the tank and model options, the move's."""
    pl = sub.add_parser(
        "plan",
        help="a move that leaves the liquid still (optimised or shaped): the path as CSV, the predicted slosh as JSON",
        parents=[
            _common(
                excitation=False,
                run=False,
                out_help="the path (.csv); the prediction goes beside it as .json",
                out_default="sloshsim-plan.csv",
            )
        ],
        description="Plan a rest-to-rest move of the tank over --distance: the shortest (or the "
        "one of --duration) that leaves the slosh modes at rest on the nonlinear model within the "
        "bounds (sloshsim.plan.rest_to_rest), or with --shaper a minimum-jerk move convolved with "
        "an input shaper (docs/planning.md). Writes t_s, y_m, v_m_s, a_m_s2 at --rate and the "
        "peak and residual wall wave heights of an engine's run.",
    )
    g = pl.add_argument_group("move")
    g.add_argument("--distance", type=_pos, required=True, metavar="M", help="length of the move, m (required)")
    g.add_argument(
        "--duration",
        type=_pos,
        metavar="S",
        help="duration, s (default: the shortest within the bounds; with --shaper, of the move shaped)",
    )
    g.add_argument("--max-velocity", type=_pos, metavar="M_S", help="bound on |rate|, m/s (default none)")
    g.add_argument(
        "--max-acceleration", type=_pos, metavar="M_S2", help="bound on |acceleration|, m/s^2 (default none)"
    )
    g.add_argument(
        "--max-wave", type=_pos, metavar="M", help="bound on the wall wave during the move, m (default none)"
    )
    g.add_argument(
        "--residual",
        type=_pos,
        metavar="M",
        help="bound on the wall wave after the move, m (default: every mode at rest)",
    )
    g.add_argument("--tilt", action="store_true", help="also plan the tank's pitch (tilting into the acceleration)")
    g.add_argument(
        "--lift", type=_number("finite", "m"), metavar="M", help="also move up by this much, m (a move in space)"
    )
    g.add_argument(
        "--turn",
        type=_number("finite", "rad"),
        metavar="RAD",
        help="also turn the tank about its own axis by this angle, rad (planned from rest to rest)",
    )
    g.add_argument(
        "--lean", action="store_true", help="lean the tank into the apparent gravity (pitch and yaw in closed form)"
    )
    g.add_argument(
        "--pivot",
        type=_number("finite", "m"),
        metavar="M",
        help="with --tilt: the pitch axis's height above the quiescent c.g., m (default 0, or the --config file's)",
    )
    g.add_argument("--shaper", choices=("zv", "zvd", "ei"), help="shape a minimum-jerk move instead of optimising")
    g.add_argument(
        "--insensitivity", type=_pos, metavar="V", help="tolerable vibration of the EI shaper, fraction (default 0.05)"
    )
    g.add_argument("--modes", type=_modes, help="slosh modes brought to rest (default 1, or the --config file's)")
    g.add_argument(
        "--engine",
        choices=cfg.ENGINES,
        default="reference",
        help="engine whose run gives the predicted slosh (default reference)",
    )
    g.add_argument(
        "--rate",
        type=_number("positive", "Hz", high=MAX_RATE),
        default=1000.0,
        metavar="HZ",
        help="CSV samples per second (default 1000)",
    )
    g.add_argument("--plot", action="store_true", help="also write the path and its wave height beside --out as .png")
    pl.set_defaults(func=_cmd_plan)


def _check_samples(args: argparse.Namespace, duration: float) -> None:
    """Refuse a path at --rate over ``duration`` beyond :data:`MAX_PATH_SAMPLES` samples, naming --rate."""
    if math.ceil(duration * args.rate) + 1 > MAX_PATH_SAMPLES:  # the CSV's rows: both ends sampled
        raise ValueError(
            f"--rate must be at most {_down((MAX_PATH_SAMPLES - 1) / duration):.4g} Hz for a {duration:.4g} s move "
            f"(got {args.rate:g}): the CSV holds at most {MAX_PATH_SAMPLES} samples"
        )


def _cmd_plan(args: argparse.Namespace) -> int:
    from .. import plan
    from .._io import atomic_set

    out = Path(args.out)
    if out.suffix.lower() != ".csv":
        raise ValueError(f"--out must end in .csv (got {args.out!r}); the prediction goes beside it as .json")
    if args.duration is not None:  # the move is at least this long: refused before it is planned
        _check_samples(args, args.duration)
    s = _settings(args)
    # The model a run of these settings simulates (--modes is s.modes): every model
    # option of the settings, the sphere's damper of a --config too, reaches the planner.
    model = s.system
    rigid = args.lift is not None or args.turn is not None or args.lean
    if args.pivot is not None and not (args.tilt or rigid):
        raise ValueError(
            f"--pivot is the axis of the tilt, the turn and the lean: give it with --tilt, --lift, --turn or "
            f"--lean (got --pivot {args.pivot:g})"
        )
    if args.shaper:
        if args.tilt or rigid or args.max_wave is not None or args.residual is not None:
            raise ValueError(
                "--shaper shapes a minimum-jerk move: --tilt, --lift, --turn, --lean, --max-wave and --residual "
                "are the optimizer's (leave out --shaper for them)"
            )
        base = (
            args.duration
            if args.duration is not None
            else plan.shortest_min_jerk(
                args.distance, max_velocity=args.max_velocity, max_acceleration=args.max_acceleration
            )
        )
        if not base:
            raise ValueError(
                "--shaper needs --duration (of the minimum-jerk move it shapes) or --max-velocity / "
                "--max-acceleration (its shortest within them)"
            )
        _check_samples(args, base)
        sh = plan.shaper(model, args.shaper, insensitivity=args.insensitivity)
        move = plan.predict(model, sh.apply(plan.min_jerk(args.distance, base)), engine=args.engine, tank=s.tank)
    else:
        if args.insensitivity is not None:
            raise ValueError("--insensitivity is the EI shaper's: give it with --shaper ei")
        move = plan.rest_to_rest(
            model,
            [args.distance, 0.0, args.lift] if args.lift is not None else args.distance,
            duration=args.duration,
            max_wave=args.max_wave,
            residual=args.residual,
            tilt=args.tilt,
            turn=args.turn,
            lean=args.lean,
            pivot=s.pivot if args.tilt or rigid else 0.0,
            engine=args.engine,
            tank=s.tank,
            max_velocity=args.max_velocity,
            max_acceleration=args.max_acceleration,
        )
    _check_samples(args, move.duration)  # a shaper lengthens the move, the optimizer chooses its duration
    t = np.linspace(0.0, move.duration, int(math.ceil(move.duration * args.rate)) + 1)
    names, values = move.columns(t)
    json_path = out.with_suffix(".json")
    p = move.predicted
    path = move.path
    if path is None:  # every planner's move has its path
        raise RuntimeError(f"the {move.method} move has no path")
    shaper = getattr(move, "shaper", None)
    result = {
        "settings": s.to_dict(),
        "modes": s.modes,
        "method": move.method,
        "distance_m": args.distance,
        "duration_s": move.duration,
        "peak_velocity_m_s": path.peak_velocity,
        "peak_acceleration_m_s2": path.peak_acceleration,
        "predicted": p,
        "csv": out,
        "shaper": shaper.to_dict() if shaper is not None else None,
        "planner": getattr(move, "info", {}) or None,
    }
    plot = out.with_suffix(".png") if args.plot else None
    result["plot"] = plot
    stale = None if plot else _previous_plot(json_path)
    # The path, its prediction and its plot are one set: all replace the previous run's, or none.
    with atomic_set(out, json_path, *([plot] if plot else [])) as tmps:
        np.savetxt(tmps[0], values, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
        if plot:
            move.plot(tmps[2])
        tmps[1].write_text(json.dumps(cfg.jsonable(result), indent=2, allow_nan=False) + "\n")
    if stale is not None:  # the previous run's plot, of another move: not left beside this one
        stale.unlink(missing_ok=True)
    _emit(
        args,
        {**result, "json": json_path},
        f"{move.method} move over {args.distance:g} m in {move.duration:.4g} s (peak rate "
        f"{path.peak_velocity:.4g} m/s, acceleration {path.peak_acceleration:.4g} m/s^2); "
        f"{p['engine']} engine: peak wave {p['peak_wave_m'] * 1000:.4g} mm, residual "
        f"{p['residual_wave_m'] * 1000:.4g} mm; wrote {out} and {json_path}" + (f" and {plot}" if plot else ""),
    )
    return 0


def _previous_plot(json_path: Path) -> Path | None:
    """The plot a previous ``plan --plot`` wrote beside ``json_path``, as its JSON names it, if it is there."""
    try:
        previous = json.loads(json_path.read_text()).get("plot")
    except (OSError, ValueError, AttributeError):
        return None
    png = json_path.with_suffix(".png")
    return png if isinstance(previous, str) and Path(previous) == png and png.is_file() else None
