"""``sloshsim demo``: the default tank near resonance in both engines, with every plot.

:data:`_DEMO` is the demo's settings (``scripts/make_figures.py`` takes the README's
swirl frame from them).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .. import config as cfg
from ._common import Subparsers, _check_run, _common, _settings

#: The demo's defaults: y0/a = 0.01 at resonance, 90 s from a swirl seed.
_DEMO = cfg.Settings(forcing=0.01, nu=1.0, duration=90.0, initial="swirl+")


def add_demo(sub: Subparsers) -> None:
    """The ``demo`` subcommand: the shared options with the demo's defaults and no ``--engine``."""
    d = sub.add_parser(
        "demo",
        help="the default tank near resonance: both engines, plots, regime map, animation",
        parents=[_common(defaults=_DEMO, engine=False, out_help="output folder", out_default="sloshsim-demo")],
        description="Simulate a default tank (a = 0.15 m, h = 0.3 m, y0/a = 0.01, nu = 1, 90 s, swirl seed) in "
        "MuJoCo and in the reference ODE, print their agreement, and write a time history, a "
        "response plot, a regime map and a short animation into the output folder.",
    )
    d.add_argument("--no-animation", action="store_true", help="skip the animation")
    d.set_defaults(func=_cmd_demo)


def _cmd_demo(args: argparse.Namespace) -> int:
    from .. import figures

    s = _settings(args, base=_DEMO)
    _check_run(args, s)
    res = figures.demo(
        s, Path(args.out), animate=not args.no_animation, progress=args.progress, log=None if args.json else print
    )
    if args.json:
        print(json.dumps(cfg.jsonable(res), indent=2, allow_nan=False))
    return 0
