"""Every plot reads at a glance: it draws what its legend names, names what it draws, and fits its canvas.

Per figure: each legend entry is an artist present in the figure with that label
(or a named stand-in, e.g. a regime's colour patch), every labelled artist is in
a legend, nothing drawn lies outside the canvas (``fig.get_tightbbox`` within the
figure), and no legend covers a plotted data point.  Small data, Agg canvas; the
calibration fits and the regime map are stand-ins with the attributes the plots
read, so the tests need no fitting or continuation.
"""

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from sloshsim import BauerModel, CylindricalTank, Harmonic, axisym, figures, lti, plan, reference
from sloshsim.continuation import BranchKind
from sloshsim.liquid import LiquidModel

TANK = CylindricalTank(0.15, 0.3)
MODEL = BauerModel.from_tank(TANK, gamma=0.01)


def _legends(fig):
    out = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return out + list(fig.legends)


def _labelled(fig):
    """Every artist a reader could look for in a legend: lines, collections, patches, containers with a label."""
    found = []
    for ax in fig.axes:
        for a in [*ax.lines, *ax.collections, *ax.patches, *ax.containers]:
            lab = a.get_label()
            if lab and not lab.startswith("_"):
                found.append((lab, a))
    return found


def check_layout(fig, *, stand_ins=(), outside=False):
    """The checks of every figure; ``stand_ins``: legend entries drawn as proxies, ``outside``: legends off the axes."""
    assert isinstance(fig, Figure)
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    # Nothing outside the canvas (a clipped title, a legend off the edge).
    tight, page = fig.get_tightbbox(renderer), fig.bbox_inches
    tol = 0.02  # inches
    assert tight.x0 >= page.x0 - tol and tight.y0 >= page.y0 - tol, (tight, page)
    assert tight.x1 <= page.x1 + tol and tight.y1 <= page.y1 + tol, (tight, page)
    legends = _legends(fig)
    assert legends, "a figure without a legend"
    entries = [t.get_text() for leg in legends for t in leg.get_texts()]
    assert all(entries), entries
    labelled = _labelled(fig)
    names = {lab for lab, _ in labelled}
    # Every legend entry is drawn (or is a declared stand-in), and every labelled artist is in a legend.
    for e in entries:
        assert e in names or e in stand_ins, (e, sorted(names))
    for lab, artist in labelled:
        assert lab in entries, (lab, entries)
        if isinstance(artist, Line2D):
            assert np.isfinite(np.asarray(artist.get_ydata(), dtype=float)).any(), lab
    # No legend covers a data point of any line (inside an axes' visible area).
    for leg in legends:
        box = leg.get_window_extent(renderer)
        for ax in fig.axes:
            frame = ax.get_window_extent(renderer)
            if outside and leg.axes is ax:
                assert not box.overlaps(frame), "a legend placed inside its axes"
            for line in ax.lines:
                xy = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
                xy = xy[np.isfinite(xy).all(axis=1)]
                seen = (xy[:, 0] >= frame.x0) & (xy[:, 0] <= frame.x1) & (xy[:, 1] >= frame.y0) & (xy[:, 1] <= frame.y1)
                hidden = seen & (xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1)
                assert not hidden.any(), (line.get_label(), [t.get_text() for t in leg.get_texts()][:3])
    return entries


def _run(duration, **kw):
    return reference.simulate(MODEL, Harmonic.from_ratio(MODEL, 1.0, 0.01), duration, initial="swirl+", **kw)


# -- one run ------------------------------------------------------------------------------


def test_short_run_draws_its_curves_and_the_tank_in_the_legend():
    a = _run(3.0)
    fig = figures.plot_trajectory(a, others=[_run(3.0, t_eval=a.t)])
    entries = check_layout(fig, outside=True)
    assert "tank y_T, mm (right axis)" in entries
    assert {"η (reference)", "ζ (reference)", "|q| (reference)"} <= set(entries)
    # the tank's trace is drawn below the slosh curves (its axes behind, the curves' axes see-through)
    top = fig.axes[0]
    twin = next(ax for ax in fig.axes if ax is not top and ax.get_shared_x_axes().joined(ax, top) and ax.lines)
    assert top.get_zorder() > twin.get_zorder() and not top.patch.get_visible()


def test_long_run_gets_its_envelope_and_a_zoom_on_the_last_periods():
    a = _run(20.0)  # 35 periods
    fig = figures.plot_trajectory(a)
    check_layout(fig, outside=True)
    period = 2 * np.pi / a.excitation.frequency
    assert fig.axes[0].get_title().startswith("whole run") and fig.axes[1].get_title() == "last 4 periods"
    zoom = fig.axes[1]
    lo, hi = zoom.get_xlim()
    assert hi == pytest.approx(a.t[-1]) and hi - lo == pytest.approx(4 * period)
    # the whole run as its envelope: one point per whole period, max above min
    env = fig.axes[0].lines[:2]
    assert len(env[0].get_xdata()) == int((a.t[-1] - a.t[0]) / period)
    assert np.all(env[0].get_ydata() >= env[1].get_ydata())
    assert np.max(env[0].get_ydata()) == pytest.approx(np.max(a.eta[a.t < a.t[0] + len(env[0].get_xdata()) * period]))
    # zoom=0: the run as it is, one column
    flat = a.plot(zoom=0)  # Trajectory.plot passes it on
    check_layout(flat, outside=True)
    assert len(flat.axes[0].lines[0].get_xdata()) == len(a.t)
    with pytest.raises(ValueError, match="zoom"):
        figures.plot_trajectory(a, zoom=-1.0)


# -- theory ---------------------------------------------------------------------------------


def _response_fig(tmp_path, monkeypatch):
    saved = {}
    from sloshsim.figures import _response

    def keep(fig, path, dpi=100):
        saved["fig"] = fig
        return path

    monkeypatch.setattr(_response, "_save", keep)
    monkeypatch.setattr(_response, "_write_json", lambda obj, path: path)
    s = figures.summarize(_run(3.0))
    figures.response_figure(MODEL, 0.01, np.linspace(0.85, 1.15, 121), tmp_path, points=[(1.0, s, "run")])
    return saved["fig"]


def test_response_figure_layout(tmp_path, monkeypatch):
    fig = _response_fig(tmp_path, monkeypatch)
    entries = check_layout(fig, outside=True)
    assert {"planar (harmonic balance)", "linear theory", "|η| max, run", "|ζ| max, run"} <= set(entries)
    assert "planar (harmonic balance), middle (unstable)" in entries


def _fake_regime_map():
    nu = np.linspace(0.9, 1.1, 21)
    labels = np.array(
        [["planar"] * 8 + ["rotary"] * 5 + ["planar"] * 8, ["planar"] * 6 + ["erratic"] * 9 + ["planar"] * 6]
    )
    edge = lambda x: SimpleNamespace(nu=x, below="planar", above="rotary")  # noqa: E731
    x = np.linspace(0.9, 1.1, 50)
    br = lambda kind, y, st: SimpleNamespace(kind=kind, nu=x, max_eta=y, max_r=y, stable=st)  # noqa: E731
    rows = tuple(
        (
            br(BranchKind.PLANAR, 0.1 + f / (1 + 100 * (x - 1) ** 2), x < 0.97),
            br(BranchKind.ROTARY_POSITIVE, 0.2 + 0 * x, (x > 0.95) & (x < 1.0)),
        )
        for f in (0.1, 0.2)
    )
    return SimpleNamespace(
        forcing=np.array([0.005, 0.01]),
        nu=nu,
        labels=labels,
        edges=((edge(0.985), edge(1.045)), (edge(0.965),)),
        branches=rows,
    )


def test_regime_map_layout_explains_edges_line_styles_and_the_mark():
    fig = figures.plot_regime_map(_fake_regime_map(), mark=(1.0, 0.01))
    entries = check_layout(fig, stand_ins={"planar", "planar+rotary", "rotary", "erratic"} | _KINDS, outside=True)
    assert {"this run", "y0/a = 0.005", "y0/a = 0.01"} <= set(entries)
    assert any(e.startswith("band edge (by continuation") for e in entries)
    assert _KINDS <= set(entries)
    # planar and rotary branches differ by more than their width
    a2 = fig.axes[1]
    styles = {(ln.get_linestyle(), ln.get_linewidth()) for ln in a2.lines}
    assert ("-", 1.8) in styles and ("--", 1.2) in styles and (":", 0.9) in styles


def test_paper_fig7_lies_within_its_canvas(tmp_path, monkeypatch):
    from sloshsim.figures import _paper

    saved = {}

    def keep(fig, path, dpi=100):
        saved["fig"] = fig
        return path

    monkeypatch.setattr(_paper, "_save", keep)
    _paper.figure7(tmp_path, quick=True)
    fig = saved["fig"]
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    tight, page = fig.get_tightbbox(fig.canvas.get_renderer()), fig.bbox_inches
    assert page.x0 - 0.02 <= tight.x0 and tight.x1 <= page.x1 + 0.02, (tight, page)
    assert page.y0 - 0.02 <= tight.y0 and tight.y1 <= page.y1 + 0.02, (tight, page)
    entries = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(e.startswith("band edge") for e in entries) and any(e.startswith("simulation: ") for e in entries)


_KINDS = {"planar, stable", "rotary, stable", "unstable"}


def test_bode_has_labelled_ticks_on_every_log_axis():
    liq = LiquidModel.from_tank(TANK, n_modes=2)
    fig = figures.bode_figure(lti.bode_data(liq, np.geomspace(0.2, 5.0, 60)))
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    tight = fig.get_tightbbox(fig.canvas.get_renderer())
    assert tight.x0 >= -0.02 and tight.x1 <= fig.bbox_inches.x1 + 0.02 and tight.y1 <= fig.bbox_inches.y1 + 0.02
    for k, ax in enumerate(fig.axes):  # magnitude above phase; the frequency labelled on the bottom row
        for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            if axis.get_scale() != "log" or (axis is ax.xaxis and k < 2):
                continue
            shown = [t for t, v in zip(axis.get_ticklabels(), axis.get_ticklocs()) if lo <= v <= hi and t.get_text()]
            assert len(shown) >= 3, (ax.get_title(), [t.get_text() for t in shown])
    # the modes numbered above the magnitude plots, at their frequencies: off the resonance peaks
    renderer = fig.canvas.get_renderer()
    data = lti.bode_data(liq, np.geomspace(0.2, 5.0, 60))
    for ax in fig.axes[:2]:
        (top,) = ax.child_axes
        shown = [t for t in top.xaxis.get_ticklabels() if t.get_text()]
        assert [t.get_text() for t in shown] == ["1", "2"] and all(t.get_fontsize() >= 9 for t in shown)
        np.testing.assert_allclose(top.get_xticks(), data["modes_hz"])
        frame = ax.get_window_extent(renderer)
        assert all(t.get_window_extent(renderer).y0 >= frame.y1 for t in shown)
    assert not [t for ax in fig.axes for t in ax.texts]  # no label drawn over the curves


# -- calibration, planning, tanks ---------------------------------------------------------


def _fake_record_fit():
    t = np.linspace(0.0, 10.0, 801)
    y = 0.003 * np.sin(2 * np.pi * 1.7 * t) * (t < 3)
    data = {"force": 5 * np.sin(11 * t) * np.exp(-0.1 * t), "wave": 0.02 * np.sin(11 * t) * np.exp(-0.1 * t)}
    pred = {k: 0.97 * v for k, v in data.items()}
    return SimpleNamespace(
        t=t,
        displacement=y,
        acceleration=-((2 * np.pi * 1.7) ** 2) * y,
        streams=("force", "wave"),
        data=data,
        prediction=pred,
        mask=t > 0.5,
        window=(0.5, 10.0),
        params={
            "gamma": 0.0044427,
            "alpha": 0.55,
            "C": 1.8,
            "omega": 10.97,
            "force_offset": 0.25,
            "wave_offset": 0.0015,
        },
        names=("gamma", "alpha", "C", "omega", "force_offset", "wave_offset"),
    )


def test_record_fit_title_fits_and_each_residual_has_its_panel():
    fig = figures.plot_record_fit(_fake_record_fit())
    entries = check_layout(fig, outside=True)
    assert "force: residual / data RMS" in entries and "wave: residual / data RMS" in entries
    panels = [ax for ax in fig.axes if any(ln.get_label().endswith("residual / data RMS") for ln in ax.lines)]
    assert len(panels) == 2  # one each: drawn together, the wave's hid the force's
    assert "\n" in fig.get_suptitle()  # the long parameter list is wrapped, not clipped


def _fake_response_fit():
    nu = np.array([0.9, 0.95, 0.98, 1.0, 1.02, 1.05, 1.1])
    kind = np.array(["planar", "planar", "rotary", "rotary", "rotary", "planar", "planar"])
    return SimpleNamespace(
        forcing=np.full(7, 0.004),
        nu=nu,
        model=MODEL,
        unit_scale=TANK.radius,
        amplitude_kind="wave_m",
        kind=kind,
        amplitude=0.002 + 0.02 * np.exp(-((nu - 1) ** 2) / 0.002),
        cross=np.where(kind == "rotary", 0.02, np.nan),
        exact=None,
        regime=kind,
        params={"alpha": 0.57, "C": 1.95, "gamma": 0.0057},
        names=("alpha", "C", "gamma"),
    )


def test_response_fit_names_every_kind_of_point():
    entries = check_layout(figures.plot_response_fit(_fake_response_fit()), outside=True)
    assert {"measured, planar (in-plane)", "measured, out-of-plane", "observed regime: rotary"} <= set(entries)
    assert "harmonic balance, stable planar" in entries


def _fake_backbone_fit():
    amp = np.linspace(0.03, 0.2, 12)
    return SimpleNamespace(
        measured=SimpleNamespace(
            amplitude=amp,
            omega=MODEL.omega * (1 - 0.6 * amp**2),
            amplitude_se=0.002 + 0 * amp,
            omega_se=0.002 * MODEL.omega + 0 * amp,
        ),
        model=MODEL,
        start_model=BauerModel.from_tank(TANK, alpha=0.3, gamma=0.01),
        damping=0.006 + 0.0005 * np.cos(9 * amp),
        damping_se=0.0004 + 0.004 * (amp < 0.06),
        damping_slope=-0.006,
        params={"omega": MODEL.omega, "alpha": MODEL.alpha, "gamma": 0.006},
        names=("omega", "alpha", "gamma"),
    )


def test_backbone_fit_legends_stand_clear_of_the_error_bars():
    check_layout(figures.plot_backbone_fit(_fake_backbone_fit()), outside=True)


def test_planned_move_names_its_wave_and_residual():
    mv = plan.min_jerk_move(0.3, 1.0).predict(MODEL)
    entries = check_layout(mv.plot())
    assert "residual after the move" in entries and any(e.startswith("wall wave (") for e in entries)


def test_fill_sweep_one_legend_per_panel():
    sw = axisym.fill_sweep(TANK, [0.1, 0.2, 0.3], n_modes=2)
    fig = sw.plot()
    entries = check_layout(fig)
    assert "$I_0$ (right axis)" in entries and "$C_1 = a\\omega_1^2/g$" in entries
    assert sum(ax.get_legend() is not None for ax in fig.axes) == 4


def test_a_plot_given_a_path_writes_it_and_returns_the_same_figure(tmp_path):
    sw = axisym.fill_sweep(TANK, [0.2, 0.3], n_modes=1)
    p = tmp_path / "sweep.png"
    fig = sw.plot(p)
    assert isinstance(fig, Figure) and p.stat().st_size > 10_000
    assert not [q for q in tmp_path.iterdir() if q != p]  # written atomically: no temporary left
    assert isinstance(figures.plot_regime_map(_fake_regime_map()), Figure)


def _plots():
    from sloshsim import RegimeMap, Trajectory, calibrate
    from sloshsim.axisym import FillSweep

    methods = [Trajectory, RegimeMap, FillSweep, calibrate.ResponseFit, calibrate.BackboneFit, calibrate.RecordFit]
    methods += [plan.Move, plan.TiltedMove, plan.PlanarMove, plan.Comparison]
    functions = [getattr(figures, n) for n in figures.__all__ if n.startswith("plot_")]
    return [(f"{c.__name__}.plot", c.plot, 1) for c in methods] + [
        (f.__name__, f, 1) for f in [*functions, figures.bode_figure, lti.bode_figure]
    ]


@pytest.mark.parametrize(("name", "plot", "skip"), _plots(), ids=[p[0] for p in _plots()])
def test_every_plot_returns_its_figure_and_takes_an_optional_path_next(name, plot, skip):
    # The one convention (docs/getting_started.md, "Plots"): plot(obj, path=None, ...) -> Figure.
    import inspect

    sig = inspect.signature(plot)
    params = list(sig.parameters.values())[skip:]
    assert params and params[0].name == "path" and params[0].default is None, (name, str(sig))
    assert params[0].kind is inspect.Parameter.POSITIONAL_OR_KEYWORD, (name, str(sig))
    assert "Figure" in str(sig.return_annotation), (name, str(sig))


def test_check_layout_catches_a_legend_over_the_data_and_an_unnamed_curve():
    # The check itself: a legend drawn over a line's points fails it.
    fig = Figure(figsize=(4, 3), layout="constrained")
    ax = fig.subplots()
    ax.plot(np.linspace(0, 1, 200), np.full(200, 0.98), label="near the top")
    ax.plot([0, 1], [0, 1], label="diagonal")
    ax.legend(loc="upper left")
    with pytest.raises(AssertionError):
        check_layout(fig)
    fig = Figure(figsize=(4, 3), layout="constrained")
    fig.subplots().plot([0, 1], [0, 1], label="not in a legend")
    fig.axes[0].plot([0, 1], [1, 0], label="in one")
    fig.axes[0].legend(handles=fig.axes[0].lines[1:])
    with pytest.raises(AssertionError, match="not in a legend"):
        check_layout(fig)


def test_a_rigid_run_is_drawn_in_the_tank_axes_with_its_pose_force_and_moment():
    from sloshsim import RigidMotion, TankMotion

    liquid = LiquidModel.from_tank(TANK, n_modes=2, gamma=0.01, sphere_damping=0.05)
    w = liquid.first.omega
    mo = RigidMotion(
        x=Harmonic(0.002, 0.9 * w), z=Harmonic(0.001, 1.8 * w), yaw=Harmonic(0.02, 0.9 * w), roll=Harmonic(0.3, 0.4 * w)
    )
    run = reference.simulate(liquid, mo, 3.0)
    fig = figures.plot_trajectory(run)
    entries = check_layout(fig, outside=True)
    rows = [ax for ax in fig.axes if ax.get_ylabel()]
    labels = [ax.get_ylabel() for ax in rows]
    assert len(rows) == 7 and len(fig.axes) == 7  # no twin: the pose has rows of its own
    assert "tank Y′" in labels[0] and "tank X′" in labels[1] and not any("excitation" in lab for lab in labels)
    assert not any("y_T" in e for e in entries)
    assert "rigid motion of x, z, yaw, roll" in fig.texts[0].get_text()

    def drawn(ax):
        return {line.get_label(): np.asarray(line.get_ydata()) for line in ax.lines}

    # Only the moving components of the pose, translations in mm.
    position, angles, force, moment = (drawn(ax) for ax in rows[3:])
    assert list(position) == ["x (reference)", "z (reference)"]
    assert np.array_equal(position["x (reference)"], 1000 * run.pose[:, 0])
    assert np.array_equal(position["z (reference)"], 1000 * run.pose[:, 2])
    assert list(angles) == ["yaw (reference)", "roll (reference)"]
    assert np.array_equal(angles["roll (reference)"], run.pose[:, 5])
    # All three force columns, the vertical without the liquid's weight; the moment's three.
    weight = liquid.mass * liquid.gravity
    assert np.array_equal(force["F_Y′ (reference)"], run.force[:, 0])
    assert np.array_equal(force["F_X′ (reference)"], run.force[:, 1])
    assert np.array_equal(force["F_Z′ + m g (reference)"], run.force[:, 2] + weight)
    assert np.max(np.abs(force["F_Z′ + m g (reference)"])) < 0.1 * weight  # the weight is gone
    for j, name in enumerate(("M_pitch", "M_yaw", "M_roll")):
        assert np.array_equal(moment[f"{name} (reference)"], run.moment[:, j])
    with pytest.raises(ValueError, match="ax must hold 7 axes"):
        figures.plot_trajectory(run, ax=fig.axes[:4])
    # A run of y and pitch only keeps the planar plot: along the excitation, y_T, one force row.
    planar = reference.simulate(liquid, TankMotion(Harmonic(0.002, 0.9 * w), Harmonic(0.01, 0.9 * w)), 1.0)
    flat = figures.plot_trajectory(planar)
    assert "along excitation" in flat.axes[0].get_ylabel() and "tank y_T, mm (right axis)" in check_layout(flat)
    assert len([ax for ax in flat.axes if ax.get_ylabel()]) == 5  # η, ζ, |q|, liquid, and the y_T twin
