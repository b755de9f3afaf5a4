"""What every subcommand shares: argument types, option groups, the settings and the output.

* argument types (:func:`_number`, :func:`_integer_at_least`) whose messages name
  the flag's range and the text given, and the caps of what fits in memory, time
  and floating point (``MAX_*``, :data:`SIZES`; :data:`_RANGED` holds them for the
  values of a ``--config`` file too, :func:`_check_run` refuses a run too long);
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
from collections.abc import Mapping
from typing import Any, Literal, NoReturn, TypeAlias

from .. import config as cfg
from ..axisym import MAX_RESOLUTION

#: The defaults of every command but the demo.
_D = cfg.Settings()


# -- argument types: the message names the flag (argparse prefixes it) ------------


class _Rule:
    """An argument type: a number within a range; the message names the range and the text given.

    Called with a flag's text it returns the number or raises the
    ``ArgumentTypeError`` that argparse prefixes with the flag; :meth:`refusal`
    says the same of a value read from a ``--config`` file.
    """

    def __init__(
        self,
        kind: Literal["positive", "nonnegative", "finite"],
        unit: str = "",
        *,
        low: float | None = None,
        high: float | None = None,
    ) -> None:
        self.kind, self.low, self.high = kind, low, high
        self.__name__ = f"{kind} number"
        u = f" {unit}" if unit else ""
        self.number = f"a number{u}"
        if low is not None and high is not None:
            self.text = f"a finite number in [{low:g}, {high:g}]{u}"
        elif kind == "finite":
            self.text = f"a finite number (in {unit})" if unit else "a finite number"
        else:
            top = f" and <= {high:g}" if high is not None else ""
            self.text = f"a finite number {'> 0' if kind == 'positive' else '>= 0'}{top}{u}"

    def accepts(self, x: float) -> bool:
        """True if ``x`` is within the range."""
        ok = math.isfinite(x) and (x > 0 if self.kind == "positive" else x >= 0 if self.kind == "nonnegative" else True)
        return ok and (self.low is None or x >= self.low) and (self.high is None or x <= self.high)

    def parse(self, text: str) -> float:
        return float(text)

    def __call__(self, text: str) -> float:
        try:
            x = self.parse(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {self.number} (got {text!r})") from None
        if not self.accepts(x):
            raise argparse.ArgumentTypeError(f"must be {self.text} (got {text!r})")
        return x

    def refusal(self, name: str, value: float) -> str | None:
        """The one-line message for ``value`` of ``name`` outside the range, else None."""
        return None if self.accepts(value) else f"{name} must be {self.text} (got {_fmt(value)})"


class _IntegerRule(_Rule):
    """An argument type: an integer in [low, high] (or >= low)."""

    def __init__(self, low: int, high: int | None = None) -> None:
        super().__init__("finite", low=low, high=high)
        self.__name__ = "integer"
        self.text = self.number = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"

    def parse(self, text: str) -> int:
        return int(text)

    def __call__(self, text: str) -> int:
        return int(super().__call__(text))


def _number(
    kind: Literal["positive", "nonnegative", "finite"],
    unit: str = "",
    *,
    low: float | None = None,
    high: float | None = None,
) -> _Rule:
    return _Rule(kind, unit, low=low, high=high)


def _integer_at_least(low: int, high: int | None = None) -> _IntegerRule:
    return _IntegerRule(low, high)


#: The most modes a command takes (1000 take seconds; the series converge long before).
MAX_MODES = 1000
#: The most frequencies of a sweep or a Bode plot (each one is a solve; a fine grid is 1000).
MAX_POINTS = 100_000
#: The highest sampling rate of a planned path, Hz (a servo loop runs at 1-10 kHz).
MAX_RATE = 100_000.0
#: The most samples a planned path's CSV holds (1000 s at 1 kHz, some 60 MB of text).
MAX_PATH_SAMPLES = 1_000_000
#: The most numbers a run keeps (samples x values per sample): some 160 MB in each copy
#: the integrator and the Trajectory make; hours of the default tank, seconds of 1000 modes.
MAX_RUN_VALUES = 20_000_000
#: The most time-domain runs a response figure overlays (each one a run of --duration).
MAX_OVERLAID_RUNS = 1000
#: The most fill levels of a fill sweep (each one a tank's parameters; finite elements for a tank
#: of revolution at its --resolution).
MAX_LEVELS = 10_000
#: The most excitation amplitudes of one regime map (each one a continuation over the sweep).
MAX_FORCINGS = 100
#: The highest spring order p (force ~ r^(2p-1)): its stiffness scales as a^(2-2p), which for
#: p beyond some 25 leaves floating point at the ends of :data:`SIZES`.
MAX_ORDER = 20
#: Lengths (m), densities (kg/m^3) and accelerations (m/s^2) the command line takes: twelve
#: decades about the everyday, within which the derived masses, inertias and stiffnesses
#: stay far inside floating point.
SIZES = (1e-6, 1e6)

_pos = _number("positive")
_nonneg = _number("nonnegative")
_modes = _integer_at_least(1, MAX_MODES)
_points = _integer_at_least(2, MAX_POINTS)

#: The settings whose flags have a range, with the flag's type: a ``--config`` file's value
#: meets the same range (:func:`_settings`).
_RANGED: dict[str, _Rule] = {
    "radius": _number("positive", "m", low=SIZES[0], high=SIZES[1]),
    "fill_height": _number("positive", "m", low=SIZES[0], high=SIZES[1]),
    "density": _number("positive", "kg/m^3", low=SIZES[0], high=SIZES[1]),
    "gravity": _number("positive", "m/s^2", low=SIZES[0], high=SIZES[1]),
    "cylinder_length": _number("nonnegative", "m", low=0.0, high=SIZES[1]),
    "order": _integer_at_least(1, MAX_ORDER),
    "modes": _modes,
    "resolution": _integer_at_least(4, MAX_RESOLUTION),
}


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
    g.add_argument(
        "--radius", type=_RANGED["radius"], metavar="M", help=f"tank radius a, m (default {_fmt(defaults.radius)})"
    )
    g.add_argument(
        "--fill-height",
        type=_RANGED["fill_height"],
        metavar="M",
        help=f"liquid depth h, m (default {_fmt(defaults.fill_height)})",
    )
    g.add_argument(
        "--density",
        type=_RANGED["density"],
        metavar="KG_M3",
        help=f"liquid density, kg/m^3 (default {_fmt(defaults.density)})",
    )
    g.add_argument(
        "--gravity",
        type=_RANGED["gravity"],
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
        "--order", type=_RANGED["order"], help=f"spring order p, force ~ r^(2p-1) (default {defaults.order}: cubic)"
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
            type=_modes,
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
        # The file's values meet the ranges of the flags they stand for (those a flag overrides are not used).
        for key, rule in _RANGED.items():
            if getattr(args, key, None) is not None:
                continue
            value = getattr(s, key)
            msg = None if value is None else rule.refusal(f"{key} (from --config {args.config!r})", value)
            if msg:
                raise ValueError(msg)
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
    s = s.replace(**{k: getattr(args, k, None) for k in keys})
    if s.shape != "cylinder" and getattr(args, "command", "params") not in ("params", "bode"):
        raise ValueError(
            f"tank shape {s.shape!r} is for 'sloshsim params' only; {args.command} simulates the "
            f'cylinder (set shape = "cylinder" in [tank] or leave it out)'
        )
    return s


def _down(x: float, digits: int = 4) -> float:
    """``x`` rounded down to ``digits`` significant digits (a bound printed is a bound kept)."""
    if x <= 0 or not math.isfinite(x):
        return x
    unit = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return math.floor(x / unit) * unit


def _check_run(args: argparse.Namespace, s: cfg.Settings, duration: float | None = None) -> None:
    """Refuse a run of ``s`` (over ``duration``, default ``s.duration``) that cannot fit in memory.

    A run keeps 50 samples per shortest period (the fastest mode's or the
    motion's), each of the state and the Trajectory's fields: more than
    :data:`MAX_RUN_VALUES` numbers is refused, naming --duration (or the
    --config file that gave it) and the longest run that fits.
    """
    from .._integrate import default_spacing

    duration = s.duration if duration is None else duration
    model, motion = s.system, s.motion
    # The integrator's state, and the Trajectory's: t, the mass's 6 coordinates and rates, the
    # force (3), the moment (3), the energy, the tank, the pitch and each mode's 4.
    per_sample = model.state_size + 15 + 4 * model.n_modes
    dt = default_spacing(model, motion)
    if (math.ceil(duration / dt) + 1) * per_sample <= MAX_RUN_VALUES:
        return
    longest = _down(MAX_RUN_VALUES // per_sample - 1) * dt
    name = "--duration"
    if getattr(args, "duration", None) is None and getattr(args, "config", None):
        name = f"duration (from --config {args.config!r})"
    raise ValueError(
        f"{name} must be at most {longest:.4g} s for this run (got {duration:g}): it keeps a sample every "
        f"{dt:.3g} s (50 per shortest period) of {per_sample} numbers ({model.n_modes} mode"
        f"{'s' if model.n_modes > 1 else ''}), at most {MAX_RUN_VALUES:.0e} numbers"
    )


def _emit(args: argparse.Namespace, result: Mapping[str, Any], text: str) -> None:
    if args.json:
        print(json.dumps(cfg.jsonable(result), indent=2, allow_nan=False))
    else:
        print(text)


#: What :func:`sloshsim.cli.build_parser` hands each module's ``add_<command>``.
Subparsers: TypeAlias = "argparse._SubParsersAction[_Parser]"
