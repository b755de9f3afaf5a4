"""``sloshsim calibrate``: the slosh model fitted to measurements (library: :mod:`sloshsim.calibrate`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict

from .. import config as cfg
from ..tank import CylindricalTank
from ._common import Subparsers, _common, _emit, _number, _settings

if TYPE_CHECKING:
    from ..calibrate import BackboneFit, RecordFit, ResponseFit


def add_calibrate(sub: Subparsers) -> None:
    """The ``calibrate`` subcommand: the tank and model options (the fit's start), the data and the fit's options."""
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
        description="Fit the slosh model to measurements: response "
        "points (harmonic balance, regimes as band-edge penalties, checked by exact periodic "
        "orbits), a time record of tank displacement and force, wall wave and/or liquid centre of mass "
        "(reference-engine simulations of the whole record), or with --backbone the free decay's frequency and "
        "damping against amplitude. The tank and model options give the start. To try it, "
        "--example points or --example record fits a sample file shipped with sloshsim (its path: "
        "sloshsim.examples.path(name); its header states the columns and the truth it was made "
        "from); the file formats are in docs/calibration.md.",
    )
    cb.add_argument(
        "points",
        nargs="?",
        metavar="POINTS_CSV",
        help="response points: y0_m|forcing, frequency_hz|nu, wave_m|mass_m|cg_m[, *_cross_m][, regime]",
    )
    cb.add_argument("--record", metavar="RECORD_CSV", help="a time record: t_s, y_m and any of force_N, wave_m, cg_m")
    cb.add_argument(
        "--example",
        choices=("points", "record"),
        help="fit a sample shipped with sloshsim instead of a file: 'points' (steady response points) "
        "or 'record' (a shake and its free decay); synthetic, the truth in the file's header "
        "(path: sloshsim.examples.path(name))",
    )
    cb.add_argument("--backbone", action="store_true", help="fit the free decay's backbone instead (with --record)")
    cb.add_argument(
        "--fit",
        nargs="+",
        metavar="NAME",
        help="parameters to free (default: alpha C gamma for points, gamma for a record, omega alpha "
        "for a backbone); of alpha, C, gamma, omega, drag (the quadratic damping; response points and "
        "records), and for a record delay (s), rigid_mass (kg)",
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
    from .. import calibrate
    from .._io import atomic_path

    if args.example is not None:
        from .. import examples

        if args.points is not None or args.record is not None:
            raise ValueError(f"--example {args.example} fits a sample file: give it without a points file or --record")
        if args.example == "points":
            args.points = str(examples.path("points"))
        else:
            args.record = str(examples.path("record"))
    if (args.points is None) == (args.record is None):
        raise ValueError(
            "give a points file (response points), --record FILE (a time record) or --example points|record, "
            "one of them" + (" (got both)" if args.points is not None else "")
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
