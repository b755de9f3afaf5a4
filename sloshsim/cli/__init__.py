"""The ``sloshsim`` command line: parse flags, call the library, print.

Every subcommand takes the same spelling of the common options (``--radius``,
``--fill-height``, ``--alpha``, ``--C``, ``--gamma``, ``--order``,
``--amplitude``, ``--frequency`` / ``--nu``, ``--duration``, ``--engine``,
``--out``, ``--config``, ``--json``).  Values come from the defaults of
:class:`sloshsim.config.Settings`, then the TOML file of ``--config``, then the
flags.  Bad input ends with exit status 2 and one line on standard error.

Each subcommand's arguments sit beside its handler, one private module per
subcommand or small group: ``_demo``, ``_params``, ``_simulate`` (simulate,
render), ``_theory`` (response, regimes, figures, bode), ``_calibrate`` and
``_plan``; ``_common`` holds what they share (argument types, option groups,
the settings, the output).  A module's ``add_<command>(sub)`` adds the
subcommand's parser and sets its handler ``_cmd_<command>``; the handlers import
the heavy modules (MuJoCo, matplotlib, the fits) themselves, so that
``sloshsim --help`` stays quick.  A new subcommand is one such pair, listed in
:data:`_COMMANDS`.
"""

from __future__ import annotations

import os
import sys

# MuJoCo picks its OpenGL backend when it is first imported; headless Linux
# needs EGL.  Set it before anything below can import mujoco (the package
# __init__ may already have done so; setdefault keeps a user's own choice).
if sys.platform.startswith("linux"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import contextlib  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402

from .. import config as cfg  # noqa: E402
from ..continuation import ContinuationError  # noqa: E402
from ..errors import SloshDivergence  # noqa: E402
from ..periodic import ShootingError  # noqa: E402
from . import _calibrate, _demo, _params, _plan, _simulate, _theory  # noqa: E402
from ._common import Subparsers, _Parser  # noqa: E402
from ._demo import _DEMO as _DEMO  # noqa: E402  (scripts/make_figures.py takes the demo's settings)
from ._params import params_dict  # noqa: E402

__all__ = ["main", "build_parser", "params_dict"]

#: The subcommands in the order ``sloshsim --help`` lists them.
_COMMANDS: tuple[Callable[[Subparsers], None], ...] = (
    _demo.add_demo,
    _params.add_params,
    _simulate.add_simulate,
    _theory.add_response,
    _theory.add_regimes,
    _simulate.add_render,
    _theory.add_figures,
    _calibrate.add_calibrate,
    _theory.add_bode,
    _plan.add_plan,
)


def build_parser() -> argparse.ArgumentParser:
    """The ``sloshsim`` argument parser with its subcommands (each sets ``func``)."""
    from .. import __version__

    p = _Parser(
        prog="sloshsim",
        description="Bauer's (1966) nonlinear mechanical slosh model: MuJoCo "
        "simulation, reference ODE, harmonic-balance theory, stability, rendering.",
    )
    p.add_argument("--version", action="version", version=f"sloshsim {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for add in _COMMANDS:
        add(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 run failed, 2 bad input/unavailable)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = f"sloshsim {args.command}"
    if getattr(args, "nu_min", None) is not None and args.nu_min >= args.nu_max:
        print(
            f"{prog}: error: --nu-min must be below --nu-max (got {args.nu_min:g} >= {args.nu_max:g})", file=sys.stderr
        )
        return 2
    if getattr(args, "frequency", None) is not None and getattr(args, "nu", None) is not None:
        print(
            f"{prog}: error: give either --frequency (Hz) or --nu (Omega/omega_s), not both "
            f"(got --frequency {args.frequency:g} --nu {args.nu:g})",
            file=sys.stderr,
        )
        return 2
    try:
        return args.func(args)
    except cfg.Unavailable as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader of our output went away (`sloshsim params --json | head`):
        # stop quietly, and keep the interpreter's final flush from failing again.
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (ValueError, OSError) as exc:
        msg = str(exc) if not isinstance(exc, OSError) or not exc.filename else f"{exc.strerror}: {exc.filename!r}"
        print(f"{prog}: error: {msg}", file=sys.stderr)
        return 2
    except ArithmeticError as exc:  # e.g. a radius of 1e-300 or a spring order of 1000
        print(
            f"{prog}: error: the numbers are out of range for floating point ({type(exc).__name__}: {exc}); "
            f"choose tank sizes, amplitudes and orders of ordinary magnitude",
            file=sys.stderr,
        )
        return 2
    except SloshDivergence as exc:
        print(f"{prog}: error: {exc} (try a smaller --amplitude or a larger --gamma)", file=sys.stderr)
        return 1
    except (ContinuationError, ShootingError) as exc:  # the theory found no periodic orbit to follow
        print(
            f"{prog}: error: {exc} (periodic orbits are followed up to moderate forcing: try a smaller "
            f"--forcing or --amplitude, or a larger --gamma)",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
