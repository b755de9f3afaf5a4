"""Plots: time histories, response curves, regime maps, the demo and Bauer's Figs. 3–7.

Everything here draws with :class:`matplotlib.figure.Figure` directly (no
pyplot), so it works headless and never touches a user's interactive backend.
Every plot is written atomically (:func:`sloshsim._io.atomic_path`) and every
function that makes a plot also returns the numbers it drew, so tests check
data, not pixels.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from . import _validate as v
from ._io import atomic_path
from ._progress import bar
from .config import Settings, Unavailable, require, simulate

__all__ = [
    "plot_trajectory",
    "summarize",
    "summary_text",
    "compare",
    "demo",
]


def _figure(w=7.0, h=4.5):
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), dpi=100, layout="constrained")


def _save(fig, path, dpi=100) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    return path


def _write_json(obj, path) -> Path:
    from .cli import _jsonable

    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n")
    return path


# -- one run ------------------------------------------------------------------------

def _steady(traj, fraction=0.25):
    """The last ``fraction`` of the run (at least the last natural period)."""
    t = traj.t
    span = t[-1] - t[0]
    period = traj.model.natural_period if traj.model is not None else 0.0
    t_start = t[-1] - max(fraction * span, min(period, span))
    return traj.since(t_start)


def summarize(traj, *, tank=None) -> dict:
    """Steady-state numbers of a run (its last quarter).

    Returns a dict: ``r_max`` (|q| max, r/a), ``eta_amplitude`` and
    ``zeta_amplitude`` (max |η|, max |ζ|), ``wall_wave_m`` (wall wave amplitude
    for r_max by eq. 2.7, if ``tank`` is given), ``angular_momentum`` (mean of
    η ζ̇ − ζ η̇, 1/s: ≠ 0 means swirl, its sign the direction), ``swirl_fraction``
    (that mean over r_max² ω_s: ≈ ±1 for a circular swirl, 0 for planar motion),
    and ``regime`` (from :func:`sloshsim.regimes.classify` when available).
    """
    s = _steady(traj)
    r_max = float(np.max(s.r))
    out = {
        "t_from_s": float(s.t[0]),
        "t_to_s": float(s.t[-1]),
        "r_max": r_max,
        "eta_amplitude": float(np.max(np.abs(s.eta))),
        "zeta_amplitude": float(np.max(np.abs(s.zeta))),
        "angular_momentum": float(np.mean(s.angular_momentum)),
    }
    w = traj.model.omega if traj.model is not None else 1.0
    out["swirl_fraction"] = out["angular_momentum"] / (r_max**2 * w) if r_max > 0 else 0.0
    if tank is not None:
        out["wall_wave_m"] = float(tank.displacement_to_wave(r_max * traj.radius))
    out["regime"] = _classify(traj)
    return out


def _classify(traj):
    try:
        regimes = require("regimes", "the regime of a run")
    except Unavailable:
        return None
    label = regimes.classify(traj)
    return getattr(label, "value", getattr(label, "name", label)) if not isinstance(label, str) else label


def summary_text(summ: dict) -> str:
    s = (f"steady state (t = {summ['t_from_s']:.4g}..{summ['t_to_s']:.4g} s): |q| max {summ['r_max']:.4g} a, "
         f"|eta| {summ['eta_amplitude']:.4g}, |zeta| {summ['zeta_amplitude']:.4g}, "
         f"swirl {summ['swirl_fraction']:+.3f}")
    if "wall_wave_m" in summ:
        s += f", wall wave {1000 * summ['wall_wave_m']:.3g} mm"
    if summ.get("regime") is not None:
        s += f", regime {summ['regime']}"
    return s


def plot_trajectory(traj, path, *, tank=None, others=(), title=None) -> Path:
    """Time history of η, ζ and |q| (and the tank's motion) as PNG; ``others`` are overlaid runs."""
    fig = _figure(8.0, 6.0)
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    runs = [traj, *others]
    styles = ["-", "--", ":", "-."]
    for k, tr in enumerate(runs):
        ls = styles[k % len(styles)]
        lw = 1.0 if k == 0 else 0.9
        ax1.plot(tr.t, tr.eta, ls, lw=lw, label=f"η ({tr.engine})")
        ax2.plot(tr.t, tr.zeta, ls, lw=lw, label=f"ζ ({tr.engine})")
        ax3.plot(tr.t, tr.r, ls, lw=lw, label=f"|q| ({tr.engine})")
    ax1.set_ylabel("η = y_s/a\n(along excitation)")
    ax2.set_ylabel("ζ = z_s/a\n(perpendicular)")
    ax3.set_ylabel("|q| = r_s/a")
    ax3.set_xlabel("time t, s")
    if np.any(traj.tank != 0):
        ax1b = ax1.twinx()
        ax1b.plot(traj.t, 1000 * traj.tank, color="0.6", lw=0.6)
        ax1b.set_ylabel("tank y_T, mm", color="0.5")
    for ax in (ax1, ax2, ax3):
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    if title is None:
        m, ex = traj.model, traj.excitation
        title = f"a = {m.radius:g} m, α = {m.alpha:.3g}, C = {m.C:.3g}, γ = {m.gamma:g}"
        if ex is not None and getattr(ex, "frequency", None):
            title += f", y0/a = {ex.amplitude / m.radius:.3g}, ν = {ex.frequency / m.omega:.4g}"
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def compare(a, b) -> dict:
    """Agreement of two runs on the same times: max |Δq| (in units of a) and where it is reached.

    ``b`` is interpolated onto ``a.t`` when the times differ.  Also returns the
    steady amplitude of each run, and the time after which |Δq| first exceeds
    1 % of the larger run's amplitude (None if never): near an instability
    two correct engines agree up to a point, then the exponential growth of
    a 1e-10 difference shows.
    """
    t = a.t
    if len(b.t) == len(t) and np.allclose(b.t, t, rtol=0, atol=1e-9):
        eb, zb = b.eta, b.zeta
    else:
        eb, zb = np.interp(t, b.t, b.eta), np.interp(t, b.t, b.zeta)
    d = np.hypot(a.eta - eb, a.zeta - zb)
    scale = max(float(np.max(a.r)), 1e-300)
    over = np.nonzero(d > 0.01 * scale)[0]
    k = int(np.argmax(d))
    return {
        "max_difference": float(d[k]),
        "max_difference_at_s": float(t[k]),
        "relative_max_difference": float(d[k] / scale),
        "rms_difference": float(np.sqrt(np.mean(d**2))),
        "diverge_1pct_at_s": float(t[over[0]]) if over.size else None,
        "r_max": [float(np.max(_steady(a).r)), float(np.max(_steady(b).r))],
    }


# -- the demo -----------------------------------------------------------------------------

def demo(settings: Settings, out, *, animate: bool = True, progress=None, log=print) -> dict:
    """The README's first command: one tank near resonance, end to end.

    Runs ``settings`` in the reference ODE and in MuJoCo (when available) on
    the same output times, and writes into the folder ``out``:
    ``time_history.png`` (both engines overlaid), ``trajectory_<engine>.npz``,
    ``response.png`` (harmonic-balance curves with the runs' amplitudes),
    ``regimes.png`` (regime map), ``slosh.mp4`` (the run's last part) and
    ``summary.json``.  A part whose module is missing, or the animation where
    no EGL/OpenGL is available, is skipped with a one-line notice through
    ``log``.

    Returns
    -------
    dict
        Everything printed, as numbers, and the paths written.
    """
    log = log or (lambda *a, **k: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    tank, model = settings.tank, settings.model
    result = {"settings": settings.to_dict(), "files": {}, "skipped": {}}
    log(f"tank a = {tank.radius:g} m, h = {tank.fill_height:g} m: f1 = {tank.frequency_hz(1):.4g} Hz, "
        f"m_s = {model.mass:.3g} kg of {tank.liquid_mass:.3g} kg, C_s = {model.C:.3g}, alpha_s = {model.alpha:.3g}, "
        f"gamma_s = {model.gamma:g}")
    log(f"excitation y0 = {1000 * settings.y0:.3g} mm (y0/a = {settings.f:.3g}) at nu = {settings.ratio:.4g} "
        f"({settings.excitation.frequency / (2 * math.pi):.4g} Hz), {settings.duration:g} s, start "
        f"{settings.initial!r}")

    runs = {}
    t0 = time.perf_counter()
    ref = simulate(settings, engine="reference")
    runs["reference"] = ref
    log(f"reference ODE (scipy DOP853): {time.perf_counter() - t0:.2f} s")
    try:
        t0 = time.perf_counter()
        runs["mujoco"] = simulate(settings, engine="mujoco", t_eval=ref.t)
        log(f"MuJoCo analog: {time.perf_counter() - t0:.2f} s")
    except Unavailable as exc:
        result["skipped"]["mujoco"] = str(exc)
        log(f"MuJoCo run skipped: {exc}")

    result["summary"] = {name: summarize(tr, tank=tank) for name, tr in runs.items()}
    for name, summ in result["summary"].items():
        log(f"{name}: " + summary_text(summ))
    if "mujoco" in runs:
        agree = compare(ref, runs["mujoco"])
        result["agreement"] = agree
        early = "" if agree["diverge_1pct_at_s"] is None else \
            f"; they part by 1 % of the amplitude at t = {agree['diverge_1pct_at_s']:.3g} s"
        log(f"MuJoCo vs reference: max |dq| = {agree['max_difference']:.2e} a "
            f"({1000 * agree['max_difference'] * tank.radius:.3g} mm, "
            f"{100 * agree['relative_max_difference']:.2g} % of the amplitude) at t = "
            f"{agree['max_difference_at_s']:.3g} s{early}")

    for name, tr in runs.items():
        result["files"][f"trajectory_{name}"] = tr.save(out / f"trajectory_{name}.npz")
    others = [tr for name, tr in runs.items() if name != "reference"]
    main_run = runs.get("mujoco", ref)
    result["files"]["time_history"] = plot_trajectory(ref, out / "time_history.png", tank=tank, others=others)

    try:
        res = response_figure(model, settings.f, np.linspace(0.85, 1.15, 121), out, tank=tank,
                              points=[(settings.ratio, result["summary"][n], n) for n in runs],
                              progress=progress, name="response")
        result["files"]["response"] = res["plot"]
    except Unavailable as exc:
        result["skipped"]["response"] = str(exc)
        log(f"response plot skipped: {exc}")
    try:
        forcings = sorted({settings.f, 0.5 * settings.f, 2 * settings.f})
        res = regime_figure(model, forcings, np.linspace(0.9, 1.1, 41), out, progress=progress,
                            name="regimes", mark=(settings.ratio, settings.f))
        result["files"]["regimes"] = res["plot"]
    except Unavailable as exc:
        result["skipped"]["regimes"] = str(exc)
        log(f"regime map skipped: {exc}")

    if animate:
        from . import render

        reason = render.unavailable_reason()
        if reason:
            result["skipped"]["animation"] = reason
            log(f"animation skipped: {reason}")
        else:
            end = float(main_run.t[-1])
            info = render.write_movie(main_run, out / "slosh.mp4", tank=tank, start=max(0.0, end - 8.0), end=end,
                                      fps=20, width=480, height=360, progress=progress)
            result["files"]["animation"] = info.path
            result["files"]["animation_frame"] = render.write_frame(
                main_run, out / "frame.png", tank=tank, time=end, width=480, height=360)
    result["elapsed_s"] = time.perf_counter() - t_start
    result["files"]["summary"] = out / "summary.json"
    _write_json(result, out / "summary.json")
    log(f"wrote {', '.join(sorted(str(Path(p).name) for p in result['files'].values()))} to {out}/ "
        f"in {result['elapsed_s']:.0f} s")
    return result


# -- response and regimes (need sloshsim.response / sloshsim.stability) ------------------

def response_figure(*args, **kwargs):  # replaced below once sloshsim.response is wired in
    raise Unavailable("the response plot needs sloshsim.response, which this installation of sloshsim "
                      "does not include")


def regime_figure(*args, **kwargs):  # replaced below once sloshsim.stability is wired in
    raise Unavailable("the regime map needs sloshsim.stability, which this installation of sloshsim "
                      "does not include")


def make_all(*args, **kwargs):
    raise Unavailable("the paper's figures need sloshsim.response and sloshsim.stability, which this "
                      "installation of sloshsim does not include")
