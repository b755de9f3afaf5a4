"""The ``sloshsim`` command line: parse flags, call the library, print.

Every subcommand takes the same spelling of the common options (``--radius``,
``--fill-height``, ``--alpha``, ``--C``, ``--gamma``, ``--order``,
``--amplitude``, ``--frequency`` / ``--nu``, ``--duration``, ``--engine``,
``--out``, ``--config``, ``--json``).  Values come from the defaults of
:class:`sloshsim.config.Settings`, then the TOML file of ``--config``, then the
flags.  Bad input ends with exit status 2 and one line on standard error.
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
import json  # noqa: E402
import math  # noqa: E402
from collections.abc import Callable, Mapping, Sequence  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import TYPE_CHECKING, Any, Literal, NoReturn, TypedDict  # noqa: E402

import numpy as np  # noqa: E402

from . import config as cfg  # noqa: E402
from .axisym import AxisymmetricTank  # noqa: E402
from .continuation import ContinuationError  # noqa: E402
from .errors import SloshDivergence  # noqa: E402
from .periodic import ShootingError  # noqa: E402
from .tank import CylindricalTank  # noqa: E402

if TYPE_CHECKING:
    from ._typing import FloatArray
    from .calibrate import BackboneFit, RecordFit, ResponseFit

__all__ = ["main", "build_parser"]

_D = cfg.Settings()
_DEMO = cfg.Settings(forcing=0.01, nu=1.0, duration=90.0, initial="swirl+")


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


# -- params -----------------------------------------------------------------------


def _params_text(r: Mapping[str, Any]) -> str:
    t, m, e = r["tank"], r["model"], r["excitation"]
    fe = t["shape"] != "cylinder"
    lines = [
        (
            f"tank: {t['profile']} filled to h = {t['fill_height_m']:g} m, free-surface radius a = {t['radius_m']:.5g} m"
            f" (h/a = {t['depth_ratio']:.4g}), liquid mass {t['liquid_mass_kg']:.4g} kg"
            if fe
            else f"tank: radius a = {t['radius_m']:g} m, fill height h = {t['fill_height_m']:g} m (h/a = {t['depth_ratio']:.4g}), "
            f"liquid mass {t['liquid_mass_kg']:.4g} kg"
        ),
        (
            "modes (linear theory, P2 finite elements, docs/axisymmetric.md):"
            if fe
            else "modes (linear theory, MODEL.md section 6):"
        ),
        "  n   eps_n     omega_n rad/s   f_n Hz    m_n/m     m_n kg     H_n m      L_n m",
    ]
    for md in r["modes"]:
        eps = "     -  " if md["epsilon"] is None else f"{md['epsilon']:8.5f}"
        lines.append(
            f"  {md['n']}  {eps}  {md['omega_rad_s']:12.5g}  {md['frequency_hz']:9.5g}  "
            f"{md['mass_ratio']:8.5f}  {md['slosh_mass_kg']:9.4g}  {md['height_m']:9.4g}  "
            f"{md['pendulum_length_m']:9.4g}"
        )
    lines += [
        f"nonsloshing mass m0 = {r['nonsloshing_mass_kg']:.4g} kg at H0 = {r['nonsloshing_height_m']:.4g} m "
        f"(first mode only)",
        f"slosh model: m_s = {m['mass_kg']:.4g} kg, omega_s = {m['omega_rad_s']:.5g} rad/s "
        f"({m['frequency_hz']:.5g} Hz), C_s = {m['C']:.4g} (default {m['C_default']:.4g}), "
        f"alpha_s = {m['alpha']:.4g}, gamma_s = {m['gamma']:.4g}, p = {m['order']}",
        f"  spring k_s = {m['spring_constant']:.4g} N/m^{2 * m['order'] - 1}, damping c_s = "
        f"{m['damping_coefficient']:.4g} N s/m, correction spring {m['correction_stiffness_N_m']:.4g} N/m",
        f"wave height: r_s = {r['wave_factor']:.5g} x (wall wave amplitude); wall wave = "
        f"{1 / r['wave_factor']:.5g} x r_s",
        f"excitation: y0 = {e['amplitude_m']:.4g} m (y0/a = {e['forcing']:.4g}), nu = {e['nu']:.5g}, "
        f"{e['frequency_hz']:.5g} Hz ({e['omega_rad_s']:.5g} rad/s)",
    ]
    return "\n".join(lines)


def params_dict(s: cfg.Settings, n_modes: int = 3) -> dict[str, Any]:
    """Every derived parameter of ``s`` (used by ``params`` and ``demo``)."""
    tank, model = s.tank, s.model
    n = np.arange(1, n_modes + 1)
    modes = [
        {
            "n": int(k),
            "epsilon": tank.epsilon(int(k)) if isinstance(tank, CylindricalTank) else None,
            "omega_rad_s": tank.omega(int(k)),
            "frequency_hz": tank.frequency_hz(int(k)),
            "period_s": tank.period(int(k)),
            "mass_ratio": tank.mass_ratio(int(k)),
            "slosh_mass_kg": tank.slosh_mass(int(k)),
            "height_m": tank.slosh_height(int(k)),
            "pendulum_length_m": tank.pendulum_length(int(k)),
        }
        for k in n
    ]
    ex = s.excitation
    return {
        "tank": {
            "shape": s.shape,
            "profile": repr(tank.profile) if isinstance(tank, AxisymmetricTank) else "cylinder",
            "radius_m": tank.radius,
            "fill_height_m": tank.fill_height,
            "depth_ratio": tank.fill_height / tank.radius,
            "density_kg_m3": tank.density,
            "gravity_m_s2": tank.gravity,
            "liquid_mass_kg": tank.liquid_mass,
            "cg_height_m": tank.cg_height,
            "lid_inertia_kg_m2": tank.lid_inertia,
            "rigid_inertia_kg_m2": tank.rigid_inertia(1),
            "sphere_inertia_kg_m2": tank.sphere_inertia,
        },
        "modes": modes,
        "nonsloshing_mass_kg": tank.nonsloshing_mass(1),
        "nonsloshing_height_m": tank.nonsloshing_height(1),
        "model": {
            "mass_kg": model.mass,
            "omega_rad_s": model.omega,
            "frequency_hz": model.omega / (2 * math.pi),
            "C": model.C,
            "C_default": tank.paraboloid_parameter,
            "alpha": model.alpha,
            "gamma": model.gamma,
            "order": model.order,
            "kappa": model.kappa,
            "spring_constant": model.spring_constant,
            "damping_coefficient": model.damping_coefficient,
            "gravity_stiffness_N_m": model.gravity_stiffness,
            # Round-off of ω² − gC/a for the default C is not a spring.
            "correction_stiffness_N_m": (
                0.0
                if abs(model.correction_stiffness) < 1e-9 * model.mass * model.omega**2
                else model.correction_stiffness
            ),
            "curvature_per_m": model.curvature,
        },
        "wave_factor": tank.wave_factor,
        "excitation": {
            "amplitude_m": ex.amplitude,
            "forcing": s.f,
            "nu": s.ratio,
            "omega_rad_s": ex.frequency,
            "frequency_hz": ex.frequency / (2 * math.pi),
        },
    }


def _cmd_params(args: argparse.Namespace) -> int:
    s = _settings(args)
    if args.sweep_fill:
        return _fill_sweep(args, s)
    r = params_dict(s, args.modes)
    _emit(args, r, _params_text(r))
    return 0


def _fill_sweep(args: argparse.Namespace, s: cfg.Settings) -> int:
    from .axisym import fill_sweep

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"--out must end in .png (got {str(out)!r})")
    from ._progress import bar

    with bar(total=1, desc=f"fill sweep, {args.levels} levels", unit="sweep", progress=args.progress) as b:
        sw = fill_sweep(s.tank, args.levels, n_modes=args.modes)
        b.update(1)
    plot = sw.plot(out)
    result = {**sw.to_dict(), "plot": plot}
    lines = [
        f"{result['tank']}: linear parameters as the fill level drops ({sw.n_modes}-mode model); plot {plot}",
        "    h m      a m     m kg   f1 Hz   m1/m    H1 m     m0/m    H0 m     C1     I0 kg m2   Is kg m2",
    ]
    for k in range(len(sw.fill_height)):
        lines.append(
            f"{sw.fill_height[k]:8.4g} {sw.radius[k]:8.4g} {sw.liquid_mass[k]:8.4g} "
            f"{sw.omega[k, 0] / (2 * math.pi):7.4g} {sw.slosh_mass[k, 0] / sw.liquid_mass[k]:6.4f} "
            f"{sw.slosh_height[k, 0]:8.4g} {sw.nonsloshing_mass[k] / sw.liquid_mass[k]:6.4f} "
            f"{sw.nonsloshing_height[k]:8.4g} {sw.paraboloid_parameter[k]:6.4f} "
            f"{sw.rigid_inertia[k]:10.4g} {sw.sphere_inertia[k]:10.4g}"
        )
    _emit(args, result, "\n".join(lines))
    return 0


# -- simulate -----------------------------------------------------------------------


def _cmd_simulate(args: argparse.Namespace) -> int:
    from . import figures

    s = _settings(args)
    out = Path(args.out)
    if out.suffix.lower() not in (".npz", ".csv"):
        raise ValueError(f"--out must end in .npz or .csv (got {str(out)!r})")
    traj = cfg.simulate(s, progress=args.progress)
    traj.save(out)
    plot = None
    if not args.no_plot:
        plot = figures.plot_trajectory(traj, out.with_suffix(".png"), tank=s.tank)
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


# -- render ---------------------------------------------------------------------------


def _cmd_render(args: argparse.Namespace) -> int:
    from . import figures, render
    from .trajectory import Trajectory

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


# -- response / regimes / figures / demo (library: sloshsim.figures) -------------------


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


def _cmd_response(args: argparse.Namespace) -> int:
    from . import figures

    s = _settings(args)
    folder, name = _plot_target(args.out, "response")
    res = figures.response_figure(
        s.model,
        s.f,
        _nu_grid(args),
        folder,
        tank=s.tank,
        name=name,
        simulate_points=args.simulate,
        duration=s.duration,
        progress=args.progress,
    )
    _emit(args, res, f"wrote {res['plot']} and {res['data']}")
    return 0


def _cmd_regimes(args: argparse.Namespace) -> int:
    from . import figures

    s = _settings(args)
    forcings = [s.f] if not args.forcing else args.forcing
    folder, name = _plot_target(args.out, "regimes")
    res = figures.regime_figure(s.model, forcings, _nu_grid(args), folder, name=name, progress=args.progress)
    _emit(args, res, f"wrote {res['plot']} and {res['data']}")
    return 0


def _cmd_figures(args: argparse.Namespace) -> int:
    from . import figures

    res = figures.make_all(Path(args.out), which=args.only, quick=args.quick, progress=args.progress)
    lines = [f"{k}: {val['path']}" for k, val in res.items()]
    _emit(args, res, "\n".join(lines))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from . import figures

    s = _settings(args, base=_DEMO)
    res = figures.demo(
        s, Path(args.out), animate=not args.no_animation, progress=args.progress, log=None if args.json else print
    )
    if args.json:
        print(json.dumps(cfg.jsonable(res), indent=2, allow_nan=False))
    return 0


# -- calibrate (library: sloshsim.calibrate) ---------------------------------------------


class _FitOptions(TypedDict, total=False):
    """The options the calibrate command gives every fit (``**`` into each, so that the call is checked)."""

    tank: CylindricalTank
    #: Parameter names as typed after --fit; the fit checks them.
    fit: tuple[Any, ...]


def _cylinder(s: cfg.Settings) -> CylindricalTank:
    """The tank of ``s``, a cylinder (:func:`_settings` refuses other shapes for every command but params and bode)."""
    tank = s.tank
    if not isinstance(tank, CylindricalTank):
        raise ValueError(f"this command simulates the cylinder (got tank shape {s.shape!r})")
    return tank


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from . import calibrate
    from ._io import atomic_path

    if (args.points is None) == (args.record is None):
        raise ValueError(
            "give a points file (response points) or --record FILE (a time record), one of them"
            + (" (got both)" if args.points is not None else "")
        )
    if args.backbone and args.record is None:
        raise ValueError("--backbone reads a free decay: it needs --record FILE")
    if args.window is not None and args.record is None:
        raise ValueError("--window picks a span of a record: it needs --record FILE")
    out = Path(args.out)
    if out.suffix.lower() == ".json":
        folder, stem = out.parent, out.stem
    elif out.suffix and not out.is_dir():
        raise ValueError(f"--out must be a folder or end in .json (got {args.out!r})")
    else:
        folder, stem = out, "calibration"
    s = _settings(args)
    kw: _FitOptions = {"tank": _cylinder(s)}
    if args.fit:
        kw["fit"] = tuple(args.fit)
    res: ResponseFit | BackboneFit | RecordFit
    if args.points is not None:
        res = calibrate.fit_response(args.points, s.model, check=not args.no_check, **kw)
        source = {"points": args.points}
    elif args.backbone:
        res = calibrate.fit_backbone(args.record, s.model, window=args.window, signal=args.signal, **kw)
        source = {"record": args.record, "backbone": True}
    else:
        res = calibrate.fit_record(args.record, s.model, window=args.window, **kw)
        source = {"record": args.record}
    data_path, plot_path = folder / f"{stem}.json", folder / f"{stem}.png"
    result = {"input": source, "settings": s.to_dict(), **res.to_dict(), "plot": plot_path}
    fig = res.plot()
    with atomic_path(plot_path) as tmp:
        fig.savefig(tmp, dpi=100)
    text = json.dumps(cfg.jsonable({**result, "data": data_path}), indent=2, allow_nan=False)
    with atomic_path(data_path) as tmp:
        tmp.write_text(text + "\n")
    _emit(args, {**result, "data": data_path}, res.summary() + f"\nwrote {data_path} and {plot_path}")
    return 0


def _cmd_bode(args: argparse.Namespace) -> int:
    from . import lti
    from ._io import atomic_path
    from .liquid import LiquidModel

    s = _settings(args)
    liquid = LiquidModel.from_tank(
        s.tank,
        n_modes=args.modes,
        alpha=s.alpha,
        gamma=s.gamma,
        order=s.order,
        C=[s.C] + [None] * (args.modes - 1),
        sphere_damping=args.sphere_damping,
    )
    f1 = liquid.omega / (2 * math.pi)
    f_min = args.f_min if args.f_min is not None else 0.1 * f1
    f_max = args.f_max if args.f_max is not None else 1.5 * float(liquid.frequencies[-1]) / (2 * math.pi)
    if not f_min < f_max:
        raise ValueError(f"--f-min must be below --f-max (got {f_min:g} >= {f_max:g} Hz)")
    f = np.geomspace(f_min, f_max, args.points)
    data = lti.bode_data(liquid, f, motion=args.motion, pivot=args.pivot)
    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"--out must end in .png (got {args.out!r}); the values go beside it as .csv and .json")
    fig = lti.bode_figure(
        data,
        title=f"a = {s.radius:g} m, h = {s.fill_height:g} m, {args.modes} modes: "
        f"{args.motion} motion (pivot {args.pivot:g} m above the c.g.)",
    )
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    csv_path, json_path = out.with_suffix(".csv"), out.with_suffix(".json")
    cols = [f] + [
        np.asarray(data[o][k]) for o in ("force", "moment") for k in ("magnitude", "phase_deg", "real", "imag")
    ]
    header = "frequency_hz," + ",".join(
        f"{o}_{k}" for o in ("force", "moment") for k in ("magnitude", "phase_deg", "real", "imag")
    )
    with atomic_path(csv_path) as tmp:
        np.savetxt(tmp, np.column_stack(cols), delimiter=",", header=header, comments="", fmt="%.17g")
    result = {**data, "settings": s.to_dict(), "plot": out, "csv": csv_path}
    with atomic_path(json_path) as tmp:
        Path(tmp).write_text(json.dumps(cfg.jsonable(result), indent=2, allow_nan=False) + "\n")
    modes = ", ".join(f"{x:.4g}" for x in data["modes_hz"])
    _emit(
        args,
        {**result, "json": json_path},
        f"slosh modes at {modes} Hz; {args.points} frequencies "
        f"{f_min:.4g}-{f_max:.4g} Hz; wrote {out}, {csv_path} and {json_path}",
    )
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    from . import plan
    from ._io import atomic_path
    from .liquid import LiquidModel

    out = Path(args.out)
    if out.suffix.lower() != ".csv":
        raise ValueError(f"--out must end in .csv (got {args.out!r}); the prediction goes beside it as .json")
    s = _settings(args)
    model = (
        s.model
        if args.modes == 1
        else LiquidModel.from_tank(
            s.tank, n_modes=args.modes, alpha=s.alpha, gamma=s.gamma, order=s.order, C=[s.C] + [None] * (args.modes - 1)
        )
    )
    if args.shaper:
        if args.tilt or args.max_wave is not None or args.residual is not None:
            raise ValueError(
                "--shaper shapes a minimum-jerk move: --tilt, --max-wave and --residual are the "
                "optimizer's (leave out --shaper for them)"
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
        sh = plan.shaper(model, args.shaper, insensitivity=args.insensitivity)
        move = plan.predict(model, sh.apply(plan.min_jerk(args.distance, base)), engine=args.engine, tank=s.tank)
    else:
        if args.insensitivity is not None:
            raise ValueError("--insensitivity is the EI shaper's: give it with --shaper ei")
        move = plan.rest_to_rest(
            model,
            args.distance,
            duration=args.duration,
            max_wave=args.max_wave,
            residual=args.residual,
            tilt=args.tilt,
            engine=args.engine,
            tank=s.tank,
            max_velocity=args.max_velocity,
            max_acceleration=args.max_acceleration,
        )
    t = np.linspace(0.0, move.duration, int(math.ceil(move.duration * args.rate)) + 1)
    names, values = move.columns(t)
    with atomic_path(out) as tmp:
        np.savetxt(tmp, values, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    json_path = out.with_suffix(".json")
    p = move.predicted
    path = move.path
    if path is None:  # every planner's move has its path
        raise RuntimeError(f"the {move.method} move has no path")
    shaper = getattr(move, "shaper", None)
    result = {
        "settings": s.to_dict(),
        "modes": args.modes,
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
    plot = None
    if args.plot:
        plot = out.with_suffix(".png")
        move.plot(plot)
    result["plot"] = plot
    with atomic_path(json_path) as tmp:
        Path(tmp).write_text(json.dumps(cfg.jsonable(result), indent=2, allow_nan=False) + "\n")
    _emit(
        args,
        {**result, "json": json_path},
        f"{move.method} move over {args.distance:g} m in {move.duration:.4g} s (peak rate "
        f"{path.peak_velocity:.4g} m/s, acceleration {path.peak_acceleration:.4g} m/s^2); "
        f"{p['engine']} engine: peak wave {p['peak_wave_m'] * 1000:.4g} mm, residual "
        f"{p['residual_wave_m'] * 1000:.4g} mm; wrote {out} and {json_path}" + (f" and {plot}" if plot else ""),
    )
    return 0


# -- the parser ---------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The ``sloshsim`` argument parser with its subcommands (each sets ``func``)."""
    from . import __version__

    p = _Parser(
        prog="sloshsim",
        description="Bauer's (1966) nonlinear mechanical slosh model: MuJoCo "
        "simulation, reference ODE, harmonic-balance theory, stability, rendering.",
    )
    p.add_argument("--version", action="version", version=f"sloshsim {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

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

    pp = sub.add_parser(
        "params",
        help="tank geometry in, every derived parameter out",
        parents=[_common(run=False)],
        description="Linear-theory modes, slosh masses and heights, C_s, frequencies in rad/s "
        "and Hz, the wave-height conversion factor and the slosh model's parameters.",
    )
    pp.add_argument(
        "--modes", type=_integer_at_least(1, MAX_MODES), default=3, help="number of modes listed (default 3)"
    )
    g = pp.add_argument_group("tank shape (params only; radius is the sphere's, the capsule's or the cone's base)")
    g.add_argument(
        "--tank",
        dest="shape",
        choices=cfg.SHAPES,
        help="cylinder (closed forms, the default) or a shape solved by finite elements",
    )
    g.add_argument(
        "--cylinder-length",
        type=_nonneg,
        metavar="M",
        help="capsule: length of the cylindrical part, m (default 2 x radius)",
    )
    g.add_argument("--dome-ratio", type=_pos, help="capsule: dome height / radius (default 1: hemispherical)")
    g.add_argument("--half-angle", type=_pos, metavar="DEG", help="cone: half-angle, degrees (default 30)")
    g.add_argument("--apex", choices=("down", "up"), help="cone: apex down (a funnel, the default) or up")
    g.add_argument(
        "--resolution",
        type=_integer_at_least(4),
        help="finite elements across the free surface (default 32: 1e-4 on the cylinder's modes 1-3)",
    )
    g.add_argument(
        "--sweep-fill",
        action="store_true",
        help="the parameters at --levels fill heights from --fill-height down to 1/levels of it: "
        "a table (or --json) and a plot (--out)",
    )
    g.add_argument("--levels", type=_integer_at_least(2), default=50, help="fill levels of --sweep-fill (default 50)")
    g.add_argument(
        "--out",
        default="sloshsim-fill-sweep.png",
        metavar="PATH",
        help="plot of --sweep-fill, .png (default sloshsim-fill-sweep.png)",
    )
    pp.set_defaults(func=_cmd_params)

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
        type=_integer_at_least(0),
        default=0,
        metavar="N",
        help="also overlay N time-domain reference runs (default 0)",
    )
    rs.add_argument(
        "--duration", type=_pos, metavar="S", help=f"length of each overlaid run, s (default {_fmt(_D.duration)})"
    )
    rs.set_defaults(func=_cmd_response)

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
        help="excitation amplitudes y0/a, nondimensional (default: --amplitude / radius)",
    )
    rg.set_defaults(func=_cmd_regimes)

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

    cb = sub.add_parser(
        "calibrate",
        help="fit alpha_s, C_s, gamma_s (omega_s) to response points or a time "
        "record: parameters, 95 %% intervals, JSON and a plot",
        parents=[
            _common(
                excitation=False,
                run=False,
                out_help="output folder (calibration.json "
                "and calibration.png in it), or a .json file (plot beside it as .png)",
                out_default="sloshsim-calibration",
            )
        ],
        description="Fit the slosh model to measurements (file formats in the README): response "
        "points (harmonic balance, regimes as band-edge penalties, checked by exact periodic "
        "orbits), a time record of tank displacement and force and/or wall wave (reference-engine "
        "simulations of the whole record), or with --backbone the free decay's frequency and "
        "damping against amplitude. The tank and model options give the start.",
    )
    cb.add_argument(
        "points",
        nargs="?",
        metavar="POINTS_CSV",
        help="response points: y0_m|forcing, frequency_hz|nu, wave_m|mass_m[, *_cross_m][, regime]",
    )
    cb.add_argument("--record", metavar="RECORD_CSV", help="a time record: t_s, y_m, force_N and/or wave_m")
    cb.add_argument("--backbone", action="store_true", help="fit the free decay's backbone instead (with --record)")
    cb.add_argument(
        "--fit",
        nargs="+",
        metavar="NAME",
        help="parameters to free (default: alpha C gamma for points, gamma for a record, omega alpha "
        "for a backbone); of alpha, C, gamma, omega, and for a record delay (s), rigid_mass (kg)",
    )
    cb.add_argument(
        "--window",
        nargs=2,
        type=_number("finite", "s"),
        metavar=("T0", "T1"),
        help="span of the record whose residuals count, s (default: all; backbone: after the move)",
    )
    cb.add_argument(
        "--signal",
        choices=("auto", "wave", "force"),
        default="auto",
        help="stream a backbone is read from (default auto: the wave if recorded)",
    )
    cb.add_argument(
        "--no-check",
        action="store_true",
        help="points: skip the check by exact periodic orbits and the exact regime map",
    )
    cb.set_defaults(func=_cmd_calibrate)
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
    bd.add_argument("--modes", type=_integer_at_least(1), default=3, help="slosh modes (default 3)")
    bd.add_argument("--motion", choices=("lateral", "pitch"), default="lateral", help="input motion (default lateral)")
    bd.add_argument(
        "--pivot",
        type=_number("finite", "m"),
        default=0.0,
        help="pitch axis height above the quiescent c.g., m (default 0)",
    )
    bd.add_argument("--sphere-damping", type=_nonneg, default=0.0, help="c_s, N m s (default 0)")
    bd.add_argument("--f-min", type=_pos, metavar="HZ", help="lowest frequency, Hz (default 0.1 f_1)")
    bd.add_argument("--f-max", type=_pos, metavar="HZ", help="highest frequency, Hz (default 1.5 f_N)")
    bd.add_argument("--points", type=_integer_at_least(2), default=400, help="frequencies (default 400)")
    bd.set_defaults(func=_cmd_bode)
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
    g.add_argument("--shaper", choices=("zv", "zvd", "ei"), help="shape a minimum-jerk move instead of optimising")
    g.add_argument(
        "--insensitivity", type=_pos, metavar="V", help="tolerable vibration of the EI shaper, fraction (default 0.05)"
    )
    g.add_argument("--modes", type=_integer_at_least(1), default=1, help="slosh modes brought to rest (default 1)")
    g.add_argument(
        "--engine",
        choices=cfg.ENGINES,
        default="reference",
        help="engine whose run gives the predicted slosh (default reference)",
    )
    g.add_argument("--rate", type=_pos, default=1000.0, metavar="HZ", help="CSV samples per second (default 1000)")
    g.add_argument("--plot", action="store_true", help="also write the path and its wave height beside --out as .png")
    pl.set_defaults(func=_cmd_plan)
    return p


def _sweep_options(p: argparse.ArgumentParser, points: int) -> None:
    g = p.add_argument_group("frequency sweep")
    g.add_argument("--nu-min", type=_pos, default=0.8, help="lowest Omega/omega_s (default 0.8)")
    g.add_argument("--nu-max", type=_pos, default=1.2, help="highest Omega/omega_s (default 1.2)")
    g.add_argument(
        "--points", type=_integer_at_least(2), default=points, help=f"number of frequencies (default {points})"
    )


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
