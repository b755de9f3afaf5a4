"""``sloshsim params``: the tank's derived parameters (and ``--sweep-fill``, over its fill levels).

:func:`params_dict` is the one list of every derived parameter (``--json`` prints it,
the text is made from it).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import config as cfg
from ..axisym import AxisymmetricTank
from ..tank import CylindricalTank
from ._common import _RANGED, MAX_LEVELS, Subparsers, _common, _emit, _integer_at_least, _modes, _pos, _settings


def add_params(sub: Subparsers) -> None:
    """The ``params`` subcommand: the shared options without a run, the modes listed, the tank's shape."""
    pp = sub.add_parser(
        "params",
        help="tank geometry in, every derived parameter out",
        parents=[_common(run=False)],
        description="Linear-theory modes, slosh masses and heights, C_s, frequencies in rad/s "
        "and Hz, the wave-height conversion factor and the slosh model's parameters.",
    )
    pp.add_argument("--modes", type=_modes, default=3, help="number of modes listed (default 3)")
    g = pp.add_argument_group("tank shape (params only; radius is the sphere's, the capsule's or the cone's base)")
    g.add_argument(
        "--tank",
        dest="shape",
        choices=cfg.SHAPES,
        help="cylinder (closed forms, the default) or a shape solved by finite elements",
    )
    g.add_argument(
        "--cylinder-length",
        type=_RANGED["cylinder_length"],
        metavar="M",
        help="capsule: length of the cylindrical part, m (default 2 x radius)",
    )
    g.add_argument("--dome-ratio", type=_pos, help="capsule: dome height / radius (default 1: hemispherical)")
    g.add_argument("--half-angle", type=_pos, metavar="DEG", help="cone: half-angle, degrees (default 30)")
    g.add_argument("--apex", choices=("down", "up"), help="cone: apex down (a funnel, the default) or up")
    g.add_argument(
        "--resolution",
        type=_RANGED["resolution"],
        help="finite elements across the free surface (default 32: 1e-4 on the cylinder's modes 1-3)",
    )
    g.add_argument(
        "--sweep-fill",
        action="store_true",
        help="the parameters at --levels fill heights from --fill-height down to 1/levels of it: "
        "a table (or --json) and a plot (--out)",
    )
    g.add_argument(
        "--levels",
        type=_integer_at_least(2, MAX_LEVELS),
        default=50,
        help=f"fill levels of --sweep-fill, 2 to {MAX_LEVELS} (default 50)",
    )
    g.add_argument(
        "--out",
        default="sloshsim-fill-sweep.png",
        metavar="PATH",
        help="plot of --sweep-fill, .png (default sloshsim-fill-sweep.png)",
    )
    pp.set_defaults(func=_cmd_params)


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
            else "modes (linear theory, docs/model.md section 6):"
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
    """Every derived parameter of ``s``: what ``sloshsim params`` prints (``--json``: as is)."""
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
    from ..axisym import fill_sweep

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"--out must end in .png (got {str(out)!r})")
    from .._progress import bar

    with bar(total=1, desc=f"fill sweep, {args.levels} levels", unit="sweep", progress=args.progress) as b:
        sw = fill_sweep(s.tank, args.levels, n_modes=args.modes)
        b.update(1)
    sw.plot(out)
    result = {**sw.to_dict(), "plot": out}
    lines = [
        f"{result['tank']}: linear parameters as the fill level drops ({sw.n_modes}-mode model); plot {out}",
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
