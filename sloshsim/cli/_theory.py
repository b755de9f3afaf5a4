"""The theory's subcommands: ``response``, ``regimes``, ``figures`` and ``bode``.

``response`` and ``regimes`` sweep the frequency ratio (:func:`_sweep_options`) and
draw with :mod:`sloshsim.figures`, ``figures`` makes the paper's, and ``bode`` plots
the linearized total system of :mod:`sloshsim.lti`.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import config as cfg
from ._common import (
    _D,
    MAX_FORCINGS,
    MAX_MODES,
    MAX_OVERLAID_RUNS,
    Subparsers,
    _check_run,
    _common,
    _emit,
    _fmt,
    _integer_at_least,
    _modes,
    _nonneg,
    _number,
    _points,
    _pos,
    _settings,
)

if TYPE_CHECKING:
    from .._typing import FloatArray


def _sweep_options(p: argparse.ArgumentParser, points: int) -> None:
    g = p.add_argument_group("frequency sweep")
    g.add_argument("--nu-min", type=_pos, default=0.8, help="lowest Omega/omega_s (default 0.8)")
    g.add_argument("--nu-max", type=_pos, default=1.2, help="highest Omega/omega_s (default 1.2)")
    g.add_argument("--points", type=_points, default=points, help=f"number of frequencies (default {points})")


def _nu_grid(args: argparse.Namespace) -> FloatArray:
    return np.linspace(args.nu_min, args.nu_max, args.points)


def _plot_target(out: str, name: str) -> tuple[Path, str]:
    """--out of response/regimes: a folder (``<name>.png``/``.json`` in it) or a ``.png`` file (data beside it)."""
    path = Path(out)
    if path.suffix.lower() == ".png":
        return path.parent, path.stem
    if path.suffix and not path.is_dir():
        raise ValueError(f"--out must be a folder or end in .png (got {out!r})")
    return path, name


@contextlib.contextmanager
def _as_set(folder: Path, name: str) -> Iterator[Path]:
    """A temporary folder for ``<name>.png`` and ``<name>.json``, moved into ``folder`` together (or not at all)."""
    from .._io import atomic_set

    with atomic_set(folder / f"{name}.png", folder / f"{name}.json") as (png, _):
        yield png.parent


def add_response(sub: Subparsers) -> None:
    """The ``response`` subcommand: the shared options without a run, the sweep, overlaid runs."""
    rs = sub.add_parser(
        "response",
        help="frequency-response curves (planar, nonplanar, backbones, linear, pendulum): plot and data",
        parents=[
            _common(
                run=False,
                frequency=False,
                out_help="output folder (response.png and "
                "response.json in it), or a .png file (data beside it as .json)",
                out_default="sloshsim-response",
            )
        ],
        description="Harmonic-balance response of the slosh mass over a sweep of nu at one "
        "excitation amplitude: planar branches, nonplanar (rotary) solutions along and across the "
        "excitation, planar and rotary backbones, linear theory and the spherical pendulum; "
        "optionally with time-domain runs overlaid.",
    )
    # Nonplanar branches are born and end at folds: a fine grid draws them whole (and costs little).
    _sweep_options(rs, 401)
    rs.add_argument(
        "--simulate",
        type=_integer_at_least(0, MAX_OVERLAID_RUNS),
        default=0,
        metavar="N",
        help=f"also overlay N time-domain reference runs, at most {MAX_OVERLAID_RUNS} (default 0)",
    )
    rs.add_argument(
        "--duration", type=_pos, metavar="S", help=f"length of each overlaid run, s (default {_fmt(_D.duration)})"
    )
    rs.set_defaults(func=_cmd_response)


def _cmd_response(args: argparse.Namespace) -> int:
    from .. import figures

    s = _settings(args)
    folder, name = _plot_target(args.out, "response")
    if args.simulate:
        # The overlaid runs are of the first mode's slosh mass, the fastest at --nu-max.
        _check_run(args, s.replace(nu=args.nu_max, modes=1, pitch_amplitude=0.0, pivot=0.0))
    with _as_set(folder, name) as tmp_folder:
        res = figures.response_figure(
            s.model,
            s.f,
            _nu_grid(args),
            tmp_folder,
            tank=s.tank,
            name=name,
            simulate_points=args.simulate,
            duration=s.duration,
            progress=args.progress,
        )
    res.update(plot=folder / f"{name}.png", data=folder / f"{name}.json")
    _emit(args, res, f"wrote {res['plot']} and {res['data']}")
    return 0


def add_regimes(sub: Subparsers) -> None:
    """The ``regimes`` subcommand: the shared options without a run, the sweep, the amplitudes."""
    rg = sub.add_parser(
        "regimes",
        help="regime map (planar / erratic / rotary) over amplitudes and frequencies",
        parents=[
            _common(
                run=False,
                frequency=False,
                out_help="output folder (regimes.png and regimes.json in it), or a .png file (data beside it as .json)",
                out_default="sloshsim-regimes",
            )
        ],
        description="Which steady motions are stable (planar, rotary, both, or neither: erratic) "
        "over a sweep of nu, for one or more excitation amplitudes, from continuation of the exact "
        "periodic orbits and their Floquet multipliers; with every band edge in the JSON.",
    )
    _sweep_options(rg, 81)
    rg.add_argument(
        "--forcing",
        type=_pos,
        nargs="+",
        metavar="Y0_A",
        help=f"excitation amplitudes y0/a, nondimensional, at most {MAX_FORCINGS} of them "
        f"(default: --amplitude / radius)",
    )
    rg.set_defaults(func=_cmd_regimes)


def _cmd_regimes(args: argparse.Namespace) -> int:
    from .. import figures

    s = _settings(args)
    if args.forcing and len(args.forcing) > MAX_FORCINGS:
        raise ValueError(
            f"--forcing takes at most {MAX_FORCINGS} amplitudes, each a continuation over the sweep "
            f"(got {len(args.forcing)})"
        )
    forcings = [s.f] if not args.forcing else args.forcing
    folder, name = _plot_target(args.out, "regimes")
    with _as_set(folder, name) as tmp_folder:
        res = figures.regime_figure(s.model, forcings, _nu_grid(args), tmp_folder, name=name, progress=args.progress)
    res.update(plot=folder / f"{name}.png", data=folder / f"{name}.json")
    _emit(args, res, f"wrote {res['plot']} and {res['data']}")
    return 0


def add_figures(sub: Subparsers) -> None:
    """The ``figures`` subcommand: no tank or model options (the paper's), which figures."""
    fg = sub.add_parser(
        "figures",
        help="the paper's Figs. 3-7 as PNG into a folder",
        parents=[_common(physics=False, config=False, out_help="output folder", out_default="sloshsim-figures")],
        description="Figs. 3-7 of Bauer (1966) with overlaid time-domain simulation points. "
        "The paper's parameters are used (C_s = 2, alpha_s = 1/2 ... 2/3), so there are no tank, "
        "model or --config options; each caption states the values the paper leaves open "
        "(tank a = 0.15 m, h = 0.3 m, y0/a = 0.01, gamma_s = 0.01).",
    )
    fg.add_argument(
        "--only", nargs="+", choices=("3", "4", "5", "6", "7"), help="make only these figures (default: all five)"
    )
    fg.add_argument("--quick", action="store_true", help="fewer points (for a fast look)")
    fg.set_defaults(func=_cmd_figures)


def _cmd_figures(args: argparse.Namespace) -> int:
    from .. import figures

    res = figures.make_all(Path(args.out), which=args.only, quick=args.quick, progress=args.progress)
    lines = [f"{k}: {val['path']}" for k, val in res.items()]
    _emit(args, res, "\n".join(lines))
    return 0


#: Slosh modes of a Bode plot unless set (a run's default is 1).
BODE_MODES = 3


def add_bode(sub: Subparsers) -> None:
    """The ``bode`` subcommand: the tank and model options, the linear model's own."""
    bd = sub.add_parser(
        "bode",
        help="Bode plot of the liquid's force and moment (linear model), PNG + CSV + JSON",
        parents=[
            _common(
                excitation=False,
                run=False,
                out_help="the plot (.png); the values go beside it as .csv and .json",
                out_default="sloshsim-bode.png",
            )
        ],
        description="The linearized total liquid system (sloshsim.linearize): the lateral force "
        "and the pitch moment on the tank per unit lateral displacement or pitch angle, against "
        "frequency, with the slosh modes marked (docs/control.md).",
    )
    bd.add_argument(
        "--modes", type=_modes, help=f"slosh modes, 1 to {MAX_MODES} (default {BODE_MODES}, or the --config file's)"
    )
    bd.add_argument("--motion", choices=("lateral", "pitch"), default="lateral", help="input motion (default lateral)")
    bd.add_argument(
        "--pivot",
        type=_number("finite", "m"),
        help="pitch axis height above the quiescent c.g., m (default 0, or the --config file's)",
    )
    bd.add_argument("--sphere-damping", type=_nonneg, help="c_s, N m s (default 0, or the --config file's)")
    bd.add_argument("--f-min", type=_pos, metavar="HZ", help="lowest frequency, Hz (default 0.1 f_1)")
    bd.add_argument("--f-max", type=_pos, metavar="HZ", help="highest frequency, Hz (default 1.5 f_N)")
    bd.add_argument("--points", type=_points, default=400, help="frequencies (default 400)")
    bd.set_defaults(func=_cmd_bode)


def _cmd_bode(args: argparse.Namespace) -> int:
    from .. import lti
    from .._io import atomic_set
    from ..liquid import LiquidModel

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"--out must end in .png (got {args.out!r}); the values go beside it as .csv and .json")
    # Its defaults differ from a run's in the modes only; a --config file's modes, sphere
    # damping and pivot count, and the flags override them.
    s = _settings(args, _D.replace(modes=BODE_MODES))
    liquid = LiquidModel.from_tank(
        s.tank,
        n_modes=s.modes,
        alpha=s.alpha,
        gamma=s.gamma,
        order=s.order,
        C=[s.C] + [None] * (s.modes - 1),
        sphere_damping=s.sphere_damping,
    )
    f1 = liquid.omega / (2 * math.pi)
    f_min = args.f_min if args.f_min is not None else 0.1 * f1
    f_max = args.f_max if args.f_max is not None else 1.5 * float(liquid.frequencies[-1]) / (2 * math.pi)
    if not f_min < f_max:
        raise ValueError(f"--f-min must be below --f-max (got {f_min:g} >= {f_max:g} Hz)")
    f = np.geomspace(f_min, f_max, args.points)
    data = lti.bode_data(liquid, f, motion=args.motion, pivot=s.pivot)
    fig = lti.bode_figure(
        data,
        title=f"a = {s.radius:g} m, h = {s.fill_height:g} m, {s.modes} modes: "
        f"{args.motion} motion (pivot {s.pivot:g} m above the c.g.)",
    )
    csv_path, json_path = out.with_suffix(".csv"), out.with_suffix(".json")
    cols = [f] + [
        np.asarray(data[o][k]) for o in ("force", "moment") for k in ("magnitude", "phase_deg", "real", "imag")
    ]
    header = "frequency_hz," + ",".join(
        f"{o}_{k}" for o in ("force", "moment") for k in ("magnitude", "phase_deg", "real", "imag")
    )
    result = {**data, "settings": s.to_dict(), "plot": out, "csv": csv_path}
    # The plot and its values are one set: all three replace the previous run's, or none.
    with atomic_set(out, csv_path, json_path) as (tmp_png, tmp_csv, tmp_json):
        fig.savefig(tmp_png, dpi=100, format="png")
        np.savetxt(tmp_csv, np.column_stack(cols), delimiter=",", header=header, comments="", fmt="%.17g")
        tmp_json.write_text(json.dumps(cfg.jsonable(result), indent=2, allow_nan=False) + "\n")
    modes = ", ".join(f"{x:.4g}" for x in data["modes_hz"])
    _emit(
        args,
        {**result, "json": json_path},
        f"slosh modes at {modes} Hz; {args.points} frequencies "
        f"{f_min:.4g}-{f_max:.4g} Hz; wrote {out}, {csv_path} and {json_path}",
    )
    return 0
