"""One run: its steady-state numbers and regime, its time history as a plot, the agreement of two runs."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NotRequired, Protocol, TypedDict, overload, runtime_checkable

import numpy as np

from ..config import Unavailable, require
from ._common import _figure, _legend_right, _suptitle, _written

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

    from .._typing import FloatArray, Tank
    from ..regimes import Classification
    from ..trajectory import Trajectory


@runtime_checkable
class _Tone(Protocol):
    """A single-frequency excitation (``Harmonic`` and the like): what a title reports."""

    @property
    def frequency(self) -> float: ...
    @property
    def amplitude(self) -> float: ...


class RunSummary(TypedDict):
    """What :func:`summarize` returns (a dict with these keys)."""

    t_from_s: float
    t_to_s: float
    r_max: float
    eta_amplitude: float
    zeta_amplitude: float
    angular_momentum: float
    swirl_fraction: float
    wall_wave_m: NotRequired[float]
    regime: str | None
    regime_text: str | None
    envelope_change: NotRequired[float | None]
    steady: NotRequired[bool | None]


class Agreement(TypedDict):
    """What :func:`compare` returns (a dict with these keys)."""

    max_difference: float
    max_difference_at_s: float
    relative_max_difference: float
    rms_difference: float
    diverge_1pct_at_s: float | None
    r_max: list[float]


# -- one run ------------------------------------------------------------------------


def _steady(traj: Trajectory, fraction: float = 0.25) -> Trajectory:
    """The last ``fraction`` of the run (at least the last natural period)."""
    t = traj.t
    span = t[-1] - t[0]
    period = traj.model.natural_period if traj.model is not None else 0.0
    t_start = t[-1] - max(fraction * span, min(period, span))
    return traj.since(t_start)


#: The envelope of a steady run changes by at most this fraction of |q| max over its last quarter.
STEADY_TOL = 0.02


def _envelope_change(s: Trajectory) -> float | None:
    """How much the envelopes of |η| and |ζ| change over ``s``, as a fraction of its |q| max.

    The envelope is the largest |η| (|ζ|) in each period of the motion (the
    excitation's, else the natural one); the change is its range over the
    periods, the larger of the two.  None if ``s`` holds fewer than two periods.
    """
    period = getattr(s.excitation, "period", None)
    if not isinstance(period, float) or not period > 0:
        period = s.model.natural_period if s.model is not None else 0.0
    n = int((s.t[-1] - s.t[0]) // period) if period > 0 else 0
    if n < 2:
        return None
    r_max = float(np.max(np.hypot(s.eta, s.zeta)))
    if r_max == 0.0:
        return 0.0
    k = np.minimum(((s.t - s.t[0]) // period).astype(int), n - 1)  # the last partial period joins the one before
    change = 0.0
    for x in (np.abs(s.eta), np.abs(s.zeta)):
        env = np.array([np.max(x[k == j]) for j in range(n) if np.any(k == j)])
        change = max(change, float(np.ptp(env)) / r_max)
    return change


def summarize(traj: Trajectory, *, tank: Tank | None = None) -> RunSummary:
    """Steady-state numbers of a run (its last quarter).

    Returns a dict: ``r_max`` (|q| max, r/a), ``eta_amplitude`` and
    ``zeta_amplitude`` (max |η|, max |ζ|), ``wall_wave_m`` (wall wave amplitude
    for r_max by eq. 2.7, if ``tank`` is given), ``angular_momentum`` (mean of
    η ζ̇ − ζ η̇, 1/s: ≠ 0 means swirl, its sign the direction), ``swirl_fraction``
    (that mean over the mean of |q||q̇|: ±1 for a circular swirl, 0 for planar motion),
    ``regime`` (the label of :func:`sloshsim.regimes.classify` when available) and
    ``regime_text`` (the same in words, with a swirl's sense: what a movie's overlay says),
    ``envelope_change`` (the range of the per-period peaks of |η| and |ζ| over
    that quarter, a fraction of |q| max; None if it holds fewer than two
    periods) and ``steady`` (that change at most :data:`STEADY_TOL`; None if unknown).
    """
    s = _steady(traj)
    r_max = float(np.max(s.r))
    angular_momentum = float(np.mean(s.angular_momentum))
    # Mean of |q||q̇| sin(angle between q and q̇) over mean |q||q̇|: ±1 for a
    # circular swirl whatever its rate or decay, 0 for motion along a line.
    norm = float(np.mean(s.r * np.hypot(s.eta_dot, s.zeta_dot)))
    swirl_fraction = angular_momentum / norm if norm > 0 else 0.0
    c = _classification(traj)
    regime = c.label if c is not None else None
    regime_text = c.description if c is not None else None
    t_from, t_to = float(s.t[0]), float(s.t[-1])
    eta_amplitude, zeta_amplitude = float(np.max(np.abs(s.eta))), float(np.max(np.abs(s.zeta)))
    change = _envelope_change(s)
    steady = None if change is None else bool(change <= STEADY_TOL)
    # Two literals so that the keys keep their order (the wall wave before the regime).
    if tank is None:
        return {
            "t_from_s": t_from,
            "t_to_s": t_to,
            "r_max": r_max,
            "eta_amplitude": eta_amplitude,
            "zeta_amplitude": zeta_amplitude,
            "angular_momentum": angular_momentum,
            "swirl_fraction": swirl_fraction,
            "regime": regime,
            "regime_text": regime_text,
            "envelope_change": change,
            "steady": steady,
        }
    return {
        "t_from_s": t_from,
        "t_to_s": t_to,
        "r_max": r_max,
        "eta_amplitude": eta_amplitude,
        "zeta_amplitude": zeta_amplitude,
        "angular_momentum": angular_momentum,
        "swirl_fraction": swirl_fraction,
        "wall_wave_m": float(tank.displacement_to_wave(r_max * traj.radius)),
        "regime": regime,
        "regime_text": regime_text,
        "envelope_change": change,
        "steady": steady,
    }


def _classification(traj: Trajectory) -> Classification | None:
    """The regime of the run's last 20 forcing periods, or None (no classifier, too short a run)."""
    try:
        regimes = require("regimes", "the regime of a run")
    except Unavailable:
        return None
    try:
        return regimes.classify(traj)
    except ValueError:  # shorter than the classifier's window, or not a harmonic excitation
        return None


def _classify(traj: Trajectory) -> str | None:
    """The regime label of the run's last 20 forcing periods, or None."""
    c = _classification(traj)
    return c.label if c is not None else None


def summary_text(summ: RunSummary) -> str:
    """One line of a :func:`summarize` result, as the CLI prints it."""
    span = f"t = {summ['t_from_s']:.4g}..{summ['t_to_s']:.4g} s"
    change = summ.get("envelope_change")
    if summ.get("steady"):
        head = f"steady state ({span})"
    elif change is None:
        head = f"last quarter ({span}; too short to tell whether steady)"
    else:
        head = f"not yet steady ({span}: the envelope changes by {100 * change:.2g} % of |q| max)"
    s = (
        f"{head}: |q| max {summ['r_max']:.4g} a, "
        f"|eta| {summ['eta_amplitude']:.4g}, |zeta| {summ['zeta_amplitude']:.4g}, "
        f"swirl {summ['swirl_fraction']:+.3f}"
    )
    if "wall_wave_m" in summ:
        s += f", wall wave {1000 * summ['wall_wave_m']:.3g} mm"
    if summ.get("regime") is not None:
        s += f", regime {summ['regime']}"
    return s


def _period(traj: Trajectory) -> float | None:
    """The forcing period of the run (its natural period if unforced), s, or None."""
    lateral = getattr(traj.excitation, "lateral", traj.excitation)
    if isinstance(lateral, _Tone) and lateral.frequency:
        return float(2 * np.pi / lateral.frequency)
    m = traj.model
    return float(m.natural_period) if m is not None else None


def _envelope(t: FloatArray, y: FloatArray, period: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The max and min of ``y`` over each period of ``t``: (time of each period's middle, min, max)."""
    n = int(np.floor((t[-1] - t[0]) / period + 1e-9))  # whole periods only: a last part period is left out
    keep = t < t[0] + n * period
    t, y = t[keep], y[keep]
    k = np.floor((t - t[0]) / period).astype(int)
    starts = np.r_[0, np.nonzero(np.diff(k))[0] + 1]
    lo, hi = np.minimum.reduceat(y, starts), np.maximum.reduceat(y, starts)
    mid = t[0] + (k[starts] + 0.5) * period
    return mid, lo, hi


#: The rows of a rigid run's plot after |q|: (name, y-axis label); the pose's rows only where it moves.
_RIGID_ROWS = {
    "position": "pivot from rest, mm\n(world X, Y, Z)",
    "angles": "tank angles, rad",
    "force": "liquid force on\ntank, N (tank axes)",
    "moment": "liquid moment\nabout pivot, N m",
}
#: The pose's columns (sloshsim.rigid.AXES) by row.
_POSE_COLUMNS = {"position": ((0, "x"), (1, "y"), (2, "z")), "angles": ((3, "pitch"), (4, "yaw"), (5, "roll"))}


def _rows(traj: Trajectory) -> list[str]:
    """The rows of ``traj``'s plot by name: η, ζ, |q|, then what the run has besides.

    A planar run (a TankMotion: :attr:`~sloshsim.Trajectory.moves_in_3d` is False) of
    the total liquid system adds one row, "liquid" (F_y and the pitch moment).  A rigid
    run adds the pivot's moving translations ("position"), the moving angles ("angles"),
    and, with a moment (every rigid run has one), the force and the moment in all three
    axes.
    """
    rows = ["eta", "zeta", "r"]
    if not traj.moves_in_3d:
        return rows + (["liquid"] if traj.moment is not None else [])
    for name, cols in _POSE_COLUMNS.items():
        if any(np.any(traj.pose[:, c] != 0.0) for c, _ in cols):
            rows.append(name)
    return rows + (["force", "moment"] if traj.moment is not None else [])


def _weight(traj: Trajectory) -> float | None:
    """m g of the run's liquid (its vertical force on a tank at rest is −m g), or None without a model."""
    m = traj.model
    mass, g = getattr(m, "mass", None), getattr(m, "gravity", None)
    return float(mass) * float(g) if isinstance(mass, float) and isinstance(g, float) else None


#: A run longer than this many periods gets a zoom on its last ones (``zoom=None``).
_ZOOM_AFTER = 12
#: How many of the last periods the zoom shows by default.
_ZOOM_PERIODS = 4.0


@overload
def plot_trajectory(
    traj: Trajectory,
    path: str | os.PathLike[str] | None = None,
    *,
    tank: Tank | None = None,
    others: Sequence[Trajectory] = (),
    title: str | None = None,
    ax: None = None,
    zoom: float | None = None,
) -> Figure: ...
@overload
def plot_trajectory(
    traj: Trajectory,
    path: str | os.PathLike[str] | None = None,
    *,
    tank: Tank | None = None,
    others: Sequence[Trajectory] = (),
    title: str | None = None,
    ax: Sequence[Axes],
    zoom: float | None = None,
) -> Figure | SubFigure: ...
def plot_trajectory(
    traj: Trajectory,
    path: str | os.PathLike[str] | None = None,
    *,
    tank: Tank | None = None,
    others: Sequence[Trajectory] = (),
    title: str | None = None,
    ax: Sequence[Axes] | None = None,
    zoom: float | None = None,
) -> Figure | SubFigure:
    """Time history of η, ζ and |q| (and the tank's motion); ``others`` are overlaid runs.

    A run of the total liquid system (several modes, pitch) also gets the liquid's
    lateral force and pitch moment on the tank.  A run of a
    :class:`~sloshsim.RigidMotion` that moves beyond y and pitch
    (:attr:`~sloshsim.Trajectory.moves_in_3d`) is drawn in the tank's axes: η along
    the tank's Y′ (the paper's y), ζ along its X′ (the paper's z); then the pivot's
    translations and the tank's angles that move (the pose, in place of y_T), and
    the liquid's force (F_Y′, F_X′ and F_Z′ + m g: the vertical without the weight
    of the tank at rest) and moment about the pivot (pitch, yaw, roll) in all three
    axes.  A long run (more than 12 forcing
    periods) is drawn twice: the whole run as its envelope (max and min over each
    period) and, on the right, its last periods as they are.  The legends stand
    right of the axes, outside the data.  :meth:`sloshsim.Trajectory.plot` draws this.

    Parameters
    ----------
    traj : Trajectory
    path : str or path-like, optional
        Also write the figure there (PNG), atomically.
    tank : tank, optional
        Not drawn; accepted for the callers that pass the run's tank.
    others : sequence of Trajectory
        Runs overlaid on ``traj`` (dashed, dotted, …), labelled by their engine.
    title : str, optional
        Default: the model's parameters and the excitation.
    ax : sequence of Axes, optional
        Draw into these (3, or 4 for a run with a moment: a LiquidModel's; a rigid run: 3, one per
        moving part of the pose, and 2 for force and moment) instead of a new figure (no zoom then).
    zoom : float, optional
        How many of the last forcing periods (natural periods if unforced) the zoom shows;
        0: no zoom, the whole run as it is.  Default: 4 for a run longer than 12 periods, else none.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the axes (a SubFigure if ``ax`` lie in one).
    """
    m = traj.model
    names = _rows(traj)
    rigid = traj.moves_in_3d
    rows = len(names)
    weight = _weight(traj) if rigid else None
    period = _period(traj)
    span = float(traj.t[-1] - traj.t[0])
    if zoom is None:
        zoom = _ZOOM_PERIODS if (ax is None and period is not None and span > _ZOOM_AFTER * period) else 0.0
    elif not (np.isfinite(zoom) and zoom >= 0):
        raise ValueError(f"zoom must be a number of periods >= 0 (got {zoom!r})")
    zoomed = bool(zoom) and period is not None and ax is None and zoom * period < span and span > 2 * period
    fig: Figure | SubFigure
    if ax is None:
        fig = _figure(12.0 if zoomed else 10.0, {3: 6.5, 4: 8.0}.get(rows, 1.6 * rows + 1.6))
        if zoomed:
            grid = fig.subplots(rows, 2, sharex="col", width_ratios=[2.6, 1.4])
            for r in range(rows):
                grid[r, 1].sharey(grid[r, 0])
            full, near = list(grid[:, 0]), list(grid[:, 1])
        else:
            full = near = list(np.atleast_1d(fig.subplots(rows, 1, sharex=True)))
    else:
        full = near = list(np.atleast_1d(np.asarray(ax, dtype=object)))
        if len(full) != rows:
            raise ValueError(f"ax must hold {rows} axes for this run (got {len(full)})")
        fig = full[0].figure
    runs = [traj, *others]
    styles = ["-", "--", ":", "-."]

    def series(tr: Trajectory) -> list[list[tuple[FloatArray, str]]]:
        out = [[(tr.eta, "η")], [(tr.zeta, "ζ")], [(tr.r, "|q|")]]
        for name in names[3:]:
            if name == "liquid":
                out.append([(tr.force[:, 0], "F_y, N"), (tr.moment[:, 0], "M_z, N m")])
            elif name in _POSE_COLUMNS:
                moving = [(c, n) for c, n in _POSE_COLUMNS[name] if np.any(traj.pose[:, c] != 0.0)]
                scale = 1000.0 if name == "position" else 1.0
                out.append([(scale * tr.pose[:, c], n) for c, n in moving])
            elif name == "force":
                fz = (tr.force[:, 2] + weight, "F_Z′ + m g") if weight is not None else (tr.force[:, 2], "F_Z′")
                out.append([(tr.force[:, 0], "F_Y′"), (tr.force[:, 1], "F_X′"), fz])
            else:
                out.append([(tr.moment[:, j], n) for j, n in enumerate(("M_pitch", "M_yaw", "M_roll"))])
        return out

    for k, tr in enumerate(runs):
        ls = styles[k % len(styles)]
        lw = 1.0 if k == 0 else 0.9
        for row, curves in enumerate(series(tr)):
            for j, (y, name) in enumerate(curves):
                color = f"C{(k * len(curves) + j) % 10}"
                label = f"{name} ({tr.engine})"
                if zoomed:
                    assert period is not None
                    mid, lo, hi = _envelope(tr.t, y, period)
                    full[row].plot(mid, hi, ls, color=color, lw=lw)
                    full[row].plot(mid, lo, ls, color=color, lw=lw)
                    t0 = float(tr.t[-1]) - zoom * period
                    sel = tr.t >= t0
                    near[row].plot(tr.t[sel], y[sel], ls, color=color, lw=lw, label=label)
                else:
                    full[row].plot(tr.t, y, ls, color=color, lw=lw, label=label)
    if rigid:
        ylabels = ["η = y_s/a\n(along tank Y′)", "ζ = z_s/a\n(along tank X′)", "|q| = r_s/a"]
        ylabels += [_RIGID_ROWS[name] for name in names[3:]]
    else:
        ylabels = ["η = y_s/a\n(along excitation)", "ζ = z_s/a\n(perpendicular)", "|q| = r_s/a", "liquid on tank"]
    for row in range(rows):
        full[row].set_ylabel(ylabels[row])
    full[-1].set_xlabel("time t, s")
    if zoomed:
        near[-1].set_xlabel("time t, s")
        full[0].set_title("whole run: max and min over each period", fontsize=9)
        near[0].set_title(f"last {zoom:g} periods", fontsize=9)
    extra: list[Any] = []
    if not rigid and np.any(traj.tank != 0):  # a rigid run's pose has rows of its own
        twins: list[Axes] = []
        for a in dict.fromkeys([full[0], near[0]]):  # once per column
            tw = a.twinx()
            if zoomed and a is near[0]:
                tw.sharey(twins[0])  # the whole run's scale, its tick labels repeated
                sel = traj.t >= float(traj.t[-1]) - zoom * (period or 0.0)
                (line,) = tw.plot(traj.t[sel], 1000 * traj.tank[sel], color="0.65", lw=0.7)
                line.set_label("tank y_T, mm (right axis)")
            elif zoomed:  # the whole run: the tank's envelope too
                mid, lo, hi = _envelope(traj.t, 1000 * traj.tank, period or 1.0)
                tw.plot(mid, lo, color="0.65", lw=0.9)
                (line,) = tw.plot(mid, hi, color="0.65", lw=0.9)
                tw.set_ylabel("tank y_T, mm", color="0.45")
            else:
                (line,) = tw.plot(traj.t, 1000 * traj.tank, color="0.65", lw=0.7, label="tank y_T, mm (right axis)")
                tw.set_ylabel("tank y_T, mm", color="0.45")
            twins.append(tw)
            a.set_zorder(tw.get_zorder() + 1)  # the slosh curves and the legend above the tank's trace
            a.patch.set_visible(False)
            if a is near[0]:
                extra = [line]
            else:
                line.set_label("_tank")  # in the legend once, through the right column's line
    if zoomed:
        assert period is not None
        near[0].set_xlim(float(traj.t[-1]) - zoom * period, float(traj.t[-1]))
    # right of a twin's tick labels (and of its axis label: the one column only), in the axes' widths
    clear = 1.02 if not extra else 1.14 if zoomed else 1.1
    for row, a in enumerate(near):
        handles = a.get_legend_handles_labels()[0] + (extra if row == 0 else [])
        _legend_right(a, handles, bbox_to_anchor=(clear if row == 0 else 1.02, 1.0))
    for a in [*full, *near]:
        a.grid(alpha=0.3)
    if title is None:
        ex = traj.excitation
        # the model's own summary (a run loaded without its model: the engine's name)
        title = m.summary if m is not None else f"{traj.engine} run"
        lateral = getattr(ex, "lateral", ex)
        if isinstance(lateral, _Tone) and lateral.frequency and m is not None:
            title += f", y0/a = {lateral.amplitude / m.radius:.3g}, ν = {lateral.frequency / m.omega:.4g}"
        pitch = getattr(ex, "pitch", None)
        if isinstance(pitch, _Tone) and pitch.frequency:
            title += f", pitch {pitch.amplitude:.3g} rad"
        moving = getattr(ex, "moving", None)
        if rigid and isinstance(moving, tuple):
            title += f", rigid motion of {', '.join(moving)}"
    _suptitle(fig, title)
    return _written(fig, path)


def compare(a: Trajectory, b: Trajectory) -> Agreement:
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
