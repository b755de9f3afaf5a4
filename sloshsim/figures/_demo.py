"""The README's first command (``sloshsim demo``): one tank near resonance, end to end."""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import atomic_set
from ..config import Settings, Unavailable, simulate
from . import _regimes, _response
from ._common import _write_json
from ._run import compare, plot_trajectory, summarize, summary_text

if TYPE_CHECKING:
    from ..trajectory import Trajectory

# -- the demo -----------------------------------------------------------------------------


def demo(
    settings: Settings,
    out: str | os.PathLike[str],
    *,
    animate: bool = True,
    progress: bool | None = None,
    log: Callable[[str], object] | None = print,
) -> dict[str, Any]:
    """The README's first command: one tank near resonance, end to end.

    Runs ``settings`` in the reference ODE and in MuJoCo (when available) on
    the same output times, and writes into the folder ``out``:
    ``time_history.png`` (both engines overlaid), ``trajectory_<engine>.npz``,
    ``response.png`` and ``.json`` (harmonic-balance curves with the runs'
    amplitudes), ``regimes.png`` and ``.json`` (regime map with the run
    marked), ``slosh.mp4`` (the run's last 8 s in real time, its regime in
    the overlay), ``frame.png`` (its last frame) and ``summary.json``.  A part
    whose module is missing, or the animation where
    no EGL/OpenGL is available, is skipped with a one-line notice through
    ``log``.

    The files are one set: written into a temporary folder beside ``out`` and
    moved into it together at the end, so that a run that fails or is
    interrupted leaves the previous demo's files as they were; a file of an
    earlier demo that this one does not write (the movie of a run with
    animation, say) is removed, so that the folder holds one demo's files.

    Returns
    -------
    dict
        Everything printed, as numbers, and the paths written.
    """
    final = Path(out)
    final.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
    try:
        result = _demo(settings, work, animate=animate, progress=progress, log=log or (lambda *a, **k: None))
        files: dict[str, Path] = result["files"]
        for key, path in files.items():
            files[key] = final / Path(path).name
        result["out"] = final
        _write_json(result, work / "summary.json")
        names = sorted(p.name for p in work.iterdir())
        with atomic_set(*(final / n for n in names)) as temps:
            for name, tmp in zip(names, temps, strict=True):
                os.replace(work / name, tmp)
        for name in DEMO_FILES:  # what an earlier demo wrote and this one did not
            stale = final / name
            if name not in names and stale.is_file():
                stale.unlink()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if log:
        log(
            f"wrote {', '.join(sorted(Path(p).name for p in result['files'].values()))} to {final}/ "
            f"in {result['elapsed_s']:.0f} s"
        )
    return result


#: Every file a demo may write (the names :func:`demo` replaces as one set).
DEMO_FILES = (
    "time_history.png",
    "trajectory_reference.npz",
    "trajectory_mujoco.npz",
    "response.png",
    "response.json",
    "regimes.png",
    "regimes.json",
    "slosh.mp4",
    "frame.png",
    "summary.json",
)


def _demo(
    settings: Settings,
    out: Path,
    *,
    animate: bool,
    progress: bool | None,
    log: Callable[[str], object],
) -> dict[str, Any]:
    """The demo's runs and files, written into ``out`` (a private folder); its result."""
    t_start = time.perf_counter()
    tank, model = settings.tank, settings.model
    files: dict[str, Path] = {}
    skipped: dict[str, str] = {}
    result: dict[str, Any] = {"settings": settings.to_dict(), "files": files, "skipped": skipped}
    log(
        f"tank a = {tank.radius:g} m, h = {tank.fill_height:g} m: f1 = {tank.frequency_hz(1):.4g} Hz, "
        f"m_s = {model.mass:.3g} kg of {tank.liquid_mass:.3g} kg, C_s = {model.C:.3g}, alpha_s = {model.alpha:.3g}, "
        f"gamma_s = {model.gamma:g}"
    )
    log(
        f"excitation y0 = {1000 * settings.y0:.3g} mm (y0/a = {settings.f:.3g}) at nu = {settings.ratio:.4g} "
        f"({settings.excitation.frequency / (2 * math.pi):.4g} Hz), {settings.duration:g} s, start "
        f"{settings.initial!r}"
    )

    runs: dict[str, Trajectory] = {}
    t0 = time.perf_counter()
    ref = simulate(settings, engine="reference", progress=progress)
    runs["reference"] = ref
    log(f"reference ODE (scipy DOP853): {time.perf_counter() - t0:.2f} s")
    try:
        t0 = time.perf_counter()
        runs["mujoco"] = simulate(settings, engine="mujoco", t_eval=ref.t, progress=progress)
        log(f"MuJoCo analog: {time.perf_counter() - t0:.2f} s")
    except Unavailable as exc:
        skipped["mujoco"] = str(exc)
        log(f"MuJoCo run skipped: {exc}")

    result["summary"] = {name: summarize(tr, tank=tank) for name, tr in runs.items()}
    for name, summ in result["summary"].items():
        log(f"{name}: " + summary_text(summ))
    if "mujoco" in runs:
        agree = compare(ref, runs["mujoco"])
        result["agreement"] = agree
        early = (
            ""
            if agree["diverge_1pct_at_s"] is None
            else f"; they part by 1 % of the amplitude at t = {agree['diverge_1pct_at_s']:.3g} s"
        )
        log(
            f"MuJoCo vs reference: max |dq| = {agree['max_difference']:.2e} a "
            f"({1000 * agree['max_difference'] * tank.radius:.3g} mm, "
            f"{100 * agree['relative_max_difference']:.2g} % of the amplitude) at t = "
            f"{agree['max_difference_at_s']:.3g} s{early}"
        )

    for name, tr in runs.items():
        files[f"trajectory_{name}"] = tr.save(out / f"trajectory_{name}.npz")
    others = [tr for name, tr in runs.items() if name != "reference"]
    main_run = runs.get("mujoco", ref)
    files["time_history"] = out / "time_history.png"
    plot_trajectory(ref, files["time_history"], tank=tank, others=others)

    # The two theory plots are looked up on their modules when called, so that replacing
    # sloshsim.figures._response.response_figure or _regimes.regime_figure reaches the demo.
    try:
        res = _response.response_figure(
            model,
            settings.f,
            np.linspace(0.85, 1.15, 601),
            out,
            tank=tank,
            points=[(settings.ratio, result["summary"][n], n) for n in runs],
            progress=progress,
            name="response",
        )
        files["response"] = res["plot"]
        files["response_data"] = res["data"]
    except Unavailable as exc:
        skipped["response"] = str(exc)
        log(f"response plot skipped: {exc}")
    try:
        forcings = sorted({settings.f, 0.5 * settings.f, 2 * settings.f})
        res = _regimes.regime_figure(
            model,
            forcings,
            np.linspace(0.9, 1.1, 41),
            out,
            progress=progress,
            name="regimes",
            mark=(settings.ratio, settings.f),
            workers=min(2, os.cpu_count() or 1),
        )
        files["regimes"] = res["plot"]
        files["regimes_data"] = res["data"]
    except Unavailable as exc:
        skipped["regimes"] = str(exc)
        log(f"regime map skipped: {exc}")

    if animate:
        from .. import render

        reason = render.unavailable_reason()
        if reason:
            skipped["animation"] = reason
            log(f"animation skipped: {reason}")
        else:
            end = float(main_run.t[-1])
            regime = result["summary"]["mujoco" if "mujoco" in runs else "reference"]["regime_text"]
            info = render.write_movie(
                main_run,
                out / "slosh.mp4",
                tank=tank,
                start=max(0.0, end - 8.0),
                end=end,
                fps=20,
                width=480,
                height=360,
                regime=regime,
                progress=progress,
            )
            files["animation"] = info.path
            files["animation_frame"] = render.write_frame(
                main_run, out / "frame.png", tank=tank, time=end, width=480, height=360, regime=regime
            )
            log(f"animation: {info.frames} frames at {info.fps:g} fps, t = {info.start:g}..{info.end:g} s, real time")
    result["elapsed_s"] = time.perf_counter() - t_start
    files["summary"] = out / "summary.json"
    return result
