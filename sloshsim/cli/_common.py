"""What every subcommand shares: argument types, option groups, the settings and the output.

* argument types (:func:`_number`, :func:`_integer_at_least`) whose messages name
  the flag's rule and the text given;
* :class:`_Parser`, argparse with a one-line error;
* :func:`_common`, the shared options as a parent parser: tank, slosh model,
  excitation, total system, run, input and output, each a group in ``--help``;
* :func:`_settings`, the :class:`~sloshsim.config.Settings` of the parsed
  flags (defaults, then ``--config``, then the flags), and :func:`_emit`, which
  prints a result as JSON or as text.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Mapping
from typing import Any, Literal, NoReturn, TypeAlias

from .. import config as cfg

#: The defaults of every command but the demo.
_D = cfg.Settings()


# -- argument types: the message names the flag (argparse prefixes it) ------------


def _number(kind: Literal["positive", "nonnegative", "finite"], unit: str = "") -> Callable[[str], float]:
    u = f" {unit}" if unit else ""

    def conv(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number{u} (got {text!r})") from None
        ok = math.isfinite(x) and (x > 0 if kind == "positive" else x >= 0 if kind == "nonnegative" else True)
        if not ok:
            rel = {"positive": f" > 0{u}", "nonnegative": f" >= 0{u}", "finite": f" (in {unit})" if unit else ""}[kind]
            raise argparse.ArgumentTypeError(f"must be a finite number{rel} (got {text!r})")
        return x

    conv.__name__ = f"{kind} number"
    return conv


def _integer_at_least(low: int, high: int | None = None) -> Callable[[str], int]:
    valid = f">= {low}" if high is None else f"in [{low}, {high}]"

    def conv(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer {valid} (got {text!r})") from None
        if n < low or (high is not None and n > high):
            raise argparse.ArgumentTypeError(f"must be an integer {valid} (got {text!r})")
        return n

    conv.__name__ = "integer"
    return conv


_pos = _number("positive")
#: The most modes a command takes (1000 take seconds; the series converge long before).
MAX_MODES = 1000
_nonneg = _number("nonnegative")


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block): what is wrong and what is allowed."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _fmt(x: object) -> str:
    return "none" if x is None else f"{x:g}" if isinstance(x, float) else str(x)


def _common(
    *,
    physics: bool = True,
    excitation: bool = True,
    frequency: bool = True,
    run: bool = True,
    engine: bool = True,
    config: bool = True,
    defaults: cfg.Settings = _D,
    out_help: str | None = None,
    out_default: str | None = None,
) -> _Parser:
    """The shared options as a parent parser.

    ``frequency`` False leaves out --frequency/--nu (a sweep has its own range);
    ``engine`` False leaves out --engine (the demo runs both);
    ``config`` False leaves out --config (the paper's figures take no settings).
    """
    p = _Parser(add_help=False)  # the subcommands' parser class, which argparse's stubs ask of their parents
    if physics:
        _physics(p, defaults)
    else:
        excitation = run = False
    _excitation_run(p, defaults, excitation, frequency, run, engine)
    _io(p, out_help, out_default, config)
    return p


def _physics(p: argparse.ArgumentParser, defaults: cfg.Settings) -> None:
    g = p.add_argument_group("tank")
    g.add_argument("--radius", type=_pos, metavar="M", help=f"tank radius a, m (default {_fmt(defaults.radius)})")
    g.add_argument(
        "--fill-height", type=_pos, metavar="M", help=f"liquid depth h, m (default {_fmt(defaults.fill_height)})"
    )
    g.add_argument(
        "--density", type=_pos, metavar="KG_M3", help=f"liquid density, kg/m^3 (default {_fmt(defaults.density)})"
    )
    g.add_argument(
        "--gravity",
        type=_pos,
        metavar="M_S2",
        help=f"longitudinal acceleration g, m/s^2 (default {_fmt(defaults.gravity)})",
    )
    g = p.add_argument_group("slosh model")
    g.add_argument(
        "--alpha", type=_nonneg, help=f"spring constant alpha_s, nondimensional (default {defaults.alpha:.4g})"
    )
    g.add_argument(
        "--C", type=_nonneg, dest="C", help="paraboloid parameter C_s, nondimensional (default eps1 tanh(eps1 h/a))"
    )
    g.add_argument("--gamma", type=_nonneg, help=f"damping ratio gamma_s (default {_fmt(defaults.gamma)})")
    g.add_argument(
        "--order", type=_integer_at_least(1), help=f"spring order p, force ~ r^(2p-1) (default {defaults.order}: cubic)"
    )


def _excitation_run(
    p: argparse.ArgumentParser,
    defaults: cfg.Settings,
    excitation: bool,
    frequency: bool,
    run: bool,
    engine: bool = True,
) -> None:
    if excitation:
        g = p.add_argument_group("excitation y_T = y0 cos(Omega t)")
        g.add_argument(
            "--amplitude",
            type=_nonneg,
            metavar="M",
            help=f"y0, m (default {_fmt(defaults.forcing)} x a, the free-surface radius)",
        )
        if frequency:
            # Not an argparse mutually exclusive group: nested in an argument
            # group, its options would be listed outside it in --help.
            # main() refuses both together.
            g.add_argument(
                "--frequency", type=_pos, metavar="HZ", help="Omega/2pi, Hz (default: from --nu); not with --nu"
            )
            g.add_argument(
                "--nu",
                type=_pos,
                help=f"Omega/omega_s, nondimensional (default {_fmt(defaults.nu if defaults.nu else 1.0)})",
            )
    if excitation and run:
        g = p.add_argument_group("total liquid system (several modes, pitch; docs/total_system.md)")
        g.add_argument(
            "--modes",
            type=_integer_at_least(1, MAX_MODES),
            help=f"slosh modes; more than 1, or a pitch, runs the total system (default {defaults.modes})",
        )
        g.add_argument(
            "--pitch-amplitude",
            type=_nonneg,
            metavar="RAD",
            help="pitch phi = amplitude cos(pitch_nu omega_s t), rad (default 0: none)",
        )
        g.add_argument("--pitch-nu", type=_pos, help="pitch frequency ratio (default: the lateral nu)")
        g.add_argument(
            "--pivot", type=_number("finite", "m"), help="pitch axis height above the quiescent c.g., m (default 0)"
        )
        g.add_argument(
            "--sphere-damping",
            type=_nonneg,
            metavar="NMS",
            help="damper c_s of the total system's sphere, N m s (default 0)",
        )
    if run:
        g = p.add_argument_group("run")
        g.add_argument("--duration", type=_pos, metavar="S", help=f"run length, s (default {_fmt(defaults.duration)})")
        if engine:
            g.add_argument("--engine", choices=cfg.ENGINES, help=f"simulator (default {defaults.engine})")
        g.add_argument("--initial", choices=cfg.PRESETS, help=f"start state preset (default {defaults.initial})")


def _io(p: argparse.ArgumentParser, out_help: str | None, out_default: str | None, config: bool = True) -> None:
    g = p.add_argument_group("input and output")
    if config:
        g.add_argument(
            "--config",
            metavar="TOML",
            help="read tank, model, excitation and run settings from a TOML "
            "file (tables [tank] [model] [excitation] [run]; flags override it)",
        )
    if out_help:
        g.add_argument("--out", metavar="PATH", default=out_default, help=f"{out_help} (default {out_default})")
    g.add_argument("--json", action="store_true", help="print the result as JSON on standard output")
    g.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="show progress bars (default: only when standard error is a terminal)",
    )


def _settings(args: argparse.Namespace, base: cfg.Settings = _D) -> cfg.Settings:
    s = base
    if getattr(args, "config", None):
        s = cfg.load(args.config, s)
    keys: tuple[str, ...] = (
        "radius",
        "fill_height",
        "density",
        "gravity",
        "alpha",
        "C",
        "gamma",
        "order",
        "amplitude",
        "frequency",
        "nu",
        "duration",
        "engine",
        "initial",
        "shape",
        "cylinder_length",
        "dome_ratio",
        "half_angle",
        "apex",
        "resolution",
        "modes",
        "sphere_damping",
        "pitch_amplitude",
        "pitch_nu",
        "pivot",
    )
    if getattr(args, "command", None) == "bode":
        keys = tuple(k for k in keys if k not in ("modes", "sphere_damping", "pivot"))  # its own options
    s = s.replace(**{k: getattr(args, k, None) for k in keys})
    if s.shape != "cylinder" and getattr(args, "command", "params") not in ("params", "bode"):
        raise ValueError(
            f"tank shape {s.shape!r} is for 'sloshsim params' only; {args.command} simulates the "
            f'cylinder (set shape = "cylinder" in [tank] or leave it out)'
        )
    return s


def _emit(args: argparse.Namespace, result: Mapping[str, Any], text: str) -> None:
    if args.json:
        print(json.dumps(cfg.jsonable(result), indent=2, allow_nan=False))
    else:
        print(text)


#: What :func:`sloshsim.cli.build_parser` hands each module's ``add_<command>``.
Subparsers: TypeAlias = "argparse._SubParsersAction[_Parser]"
