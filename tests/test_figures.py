"""The paper's figures and the plots: files are written, and the numbers drawn are the library's numbers."""

import json

import numpy as np
import pytest

from sloshsim import BauerModel, CylindricalTank, Harmonic, figures, linear, reference, response, stability
from sloshsim.pendulum import PendulumModel


@pytest.fixture(scope="module")
def figs(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    return out, figures.make_all(out, quick=True)


def test_every_figure_file_is_written(figs):
    out, res = figs
    assert sorted(res) == ["3", "4", "5", "6", "7"]
    for key, r in res.items():
        assert r["path"].exists() and r["path"].stat().st_size > 10_000, key
        assert r["path"].parent == out
        assert r["caption"]
    saved = json.loads((out / "figures.json").read_text())
    assert sorted(saved) == sorted(res)
    assert not list(out.glob(".*"))  # no temporary files left


def test_every_figure_is_labelled_and_shows_simulation_points(figs):
    _, res = figs
    for key, r in res.items():
        assert r["text"]["title"].startswith(f"Fig. {key} "), (key, r["text"])
        main = r["text"]["axes"][0]
        assert main["xlabel"] == "frequency ratio ν = Ω/ω_s", key
        assert main["ylabel"], key
        legend = [entry for ax in r["text"]["axes"] for entry in ax["legend"]]
        assert any(entry.startswith("simulat") or "simulation" in entry for entry in legend), (key, legend)
        if key != "7":
            assert main["secondary_ylabel"] == "wall wave amplitude x̄_w/a", key
    legend = lambda key: res[key]["text"]["axes"][0]["legend"]  # noqa: E731
    assert any("linear theory" in e for e in legend("3")) and any("pendulum" in e for e in legend("3"))
    assert any("nonplanar" in e for e in legend("4")) and any("nonplanar" in e for e in legend("5"))
    assert any("fifth-order" in e for e in legend("6")) and any("pendulum" in e for e in legend("6"))
    assert {"planar", "rotary", "erratic"} <= set(legend("7"))


def test_captions_state_the_unstated_parameters(figs):
    _, res = figs
    for key in ("3", "4", "5"):
        cap = res[key]["caption"]
        assert "y0/a = 0.01" in cap and "a = 0.15 m" in cap and "not stated" in cap
    assert "α (2/3) is not stated" in res["6"]["caption"]
    assert "γ = 0.01" in res["7"]["caption"]


def test_paper_parameters():
    m = figures.paper_model()
    assert m.C == 2.0 and m.alpha == pytest.approx(2 / 3) and m.order == 2


def _finite(a):
    return np.array([np.nan if x is None else x for x in a], dtype=float)


def test_fig3_curves_are_the_response_api(figs):
    _, res = figs
    d = res["3"]["curves"]
    model = figures.paper_model()
    nu = d["nu"]
    pr = response.planar(model, nu, figures.PAPER_FORCING)
    for lab in ("in-phase", "out-of-phase", "middle"):
        np.testing.assert_array_equal(d["planar"][lab], pr.select(lab))
    np.testing.assert_array_equal(d["linear"], linear.spring_mass_response(model, nu, figures.PAPER_FORCING).amplitude)
    pp = response.planar(PendulumModel.from_bauer(model), nu, figures.PAPER_FORCING)
    np.testing.assert_array_equal(d["pendulum"]["in-phase"], pp.select("in-phase"))


def test_fig3_simulation_points_lie_on_a_planar_branch(figs):
    _, res = figs
    model = figures.paper_model()
    assert len(res["3"]["points"]) >= 2
    for p in res["3"]["points"]:
        amps = np.abs(response.planar(model, [p["nu"]], figures.PAPER_FORCING).amplitude[0])
        amps = amps[np.isfinite(amps)]
        # Harmonic balance is an approximation; away from the fold it is within a few percent.
        assert np.min(np.abs(amps - p["eta"])) < 0.03 * p["eta"], p


def test_fig4_5_curves_and_rotary_points_agree_with_nonplanar_response(figs):
    _, res = figs
    model = figures.paper_model()
    for key, comp, field in (("4", "eta", "nonplanar_eta"), ("5", "zeta", "nonplanar_zeta")):
        d = res[key]["curves"]
        npr = response.nonplanar(model, d["nu"], figures.PAPER_FORCING)
        want = np.hypot(npr.A, npr.B) if comp == "eta" else np.hypot(npr.D, npr.E)
        np.testing.assert_allclose(d[field], want, rtol=1e-10, equal_nan=True)
        rotary = [p for p in res[key]["points"] if p["regime"] == "rotary"]
        assert rotary, res[key]["points"]
        for p in rotary:
            sol = response.nonplanar(model, [p["nu"]], figures.PAPER_FORCING)
            hb = (np.hypot(sol.A, sol.B) if comp == "eta" else np.hypot(sol.D, sol.E))[0]
            hb = hb[np.isfinite(hb)]
            assert np.min(np.abs(hb - p[comp])) < 0.05 * p[comp], (p, hb)


def test_fig4_5_exact_orbits_are_the_stability_api_and_steady_swirls_lie_where_they_are_stable(figs):
    from sloshsim.continuation import BranchKind

    _, res = figs
    rm = stability.regime_map(figures.paper_model(), [figures.PAPER_FORCING], np.linspace(0.9, 1.1, 41))
    (branch,) = [b for b in rm.branches[0] if b.kind == BranchKind.ROTARY_POSITIVE]
    stable = branch.stable_intervals()
    assert stable
    for key in ("4", "5"):
        ex = res[key]["exact"]
        np.testing.assert_array_equal(ex["nu"], branch.nu)
        np.testing.assert_array_equal(ex["max_eta"], branch.max_eta)
        np.testing.assert_array_equal(ex["max_zeta"], branch.max_zeta)
        np.testing.assert_array_equal(ex["stable"], branch.stable)
        for p in res[key]["points"]:
            inside = any(lo <= p["nu"] <= hi for lo, hi in stable)
            if p["regime"] == "rotary":
                assert inside, (p, stable)
        assert "exact orbits" in res[key]["caption"]


def test_fig6_backbones_are_the_api_and_simulated_swirls_turn_at_their_rate(figs):
    _, res = figs
    r6 = res["6"]
    amp = r6["amplitude"]
    np.testing.assert_array_equal(
        r6["curves"]["cubic spring, α = 2/3"], response.backbone(figures.paper_model(gamma=0.0), amp, "rotary")
    )
    np.testing.assert_array_equal(
        r6["curves"]["fifth-order spring, α = 2/3"],
        response.backbone(figures.paper_model(gamma=0.0, order=3), amp, "rotary"),
    )
    pm = PendulumModel.from_bauer(figures.paper_model(gamma=0.0))
    np.testing.assert_array_equal(
        r6["curves"]["spherical pendulum (exact)"], response.backbone(pm, amp, "rotary", exact=True)
    )
    assert len(r6["points"]) == 4
    for p in r6["points"]:
        want = np.interp(p["r"], amp, r6["curves"][p["curve"]])
        # The rotary backbone is exact for Bauer's model and for the conical pendulum.
        assert p["nu"] == pytest.approx(want, rel=2e-4), p
        assert p["r_mean"] == pytest.approx(p["r"], rel=1e-3)  # the swirl stays circular
    # The paper's point: the pendulum hardens more than the cubic spring.
    assert np.all(r6["curves"]["spherical pendulum (exact)"][1:] > r6["curves"]["cubic spring, α = 2/3"][1:])


def test_fig7_labels_are_the_stability_api(figs):
    _, res = figs
    r7 = res["7"]
    rm = stability.regime_map(figures.paper_model(), r7["forcing"], r7["nu"])
    np.testing.assert_array_equal(r7["labels"], rm.labels)
    assert {p["map"] for p in r7["points"]} <= {"planar", "rotary", "planar+rotary", "erratic"}
    for p in r7["points"]:
        i = int(np.argmin(np.abs(rm.forcing - p["forcing"])))
        assert p["map"] == rm.label_at(i, p["nu"])


def test_a_failing_row_is_dropped_not_fatal(monkeypatch):
    from sloshsim.continuation import ContinuationError

    def fake(model, forcing, nu, **kw):
        f = float(np.atleast_1d(forcing)[0])
        if len(np.atleast_1d(forcing)) > 1 or f == 0.02:
            raise ContinuationError(f"corrector failed at f = {f}", 1.0, None)
        n = len(nu)
        return stability.RegimeMap(
            model=model,
            forcing=np.array([f]),
            nu=np.asarray(nu),
            labels=np.full((1, n), "planar" if f < 0.01 else "rotary"),
            planar_stable=(((0.0, 2.0),),),
            rotary_stable=((),),
            edges=((),),
            branches=((),),
            elapsed=0.0,
        )

    monkeypatch.setattr(stability, "regime_map", fake)
    model = figures.paper_model()
    nu = np.linspace(0.95, 1.05, 5)
    rm, dropped = figures.regime_map_rows(model, [0.005, 0.02, 0.01], nu, workers=2)
    assert dropped == [0.02]
    np.testing.assert_array_equal(rm.forcing, [0.005, 0.01])
    np.testing.assert_array_equal(rm.labels, [["planar"] * 5, ["rotary"] * 5])
    assert "f = 0.02" in figures.dropped_reason(dropped)
    with pytest.raises(ContinuationError):
        figures.regime_map_rows(model, [0.02], nu)


def test_response_figure_data_and_points(tmp_path):
    tank = CylindricalTank(0.15, 0.3)
    model = BauerModel.from_tank(tank, gamma=0.01)
    nu = np.linspace(0.9, 1.1, 21)
    res = figures.response_figure(model, 0.01, nu, tmp_path, tank=tank, simulate_points=1, duration=5.0)
    assert res["plot"].stat().st_size > 0
    saved = json.loads(res["data"].read_text())
    np.testing.assert_allclose(
        _finite(saved["curves"]["planar"]["out-of-phase"]),
        response.planar(model, nu, 0.01).select("out-of-phase"),
        rtol=1e-12,
    )
    np.testing.assert_allclose(
        saved["curves"]["backbone_rotary"], response.backbone(model, saved["curves"]["backbone_amplitude"], "rotary")
    )
    assert [p["nu"] for p in saved["points"]] == [pytest.approx(1.0)]


def test_summary_of_planar_and_swirling_runs():
    tank = CylindricalTank(0.15, 0.3)
    model = BauerModel.from_tank(tank, gamma=0.01)
    planar = reference.simulate(model, Harmonic.from_ratio(model, 0.9, 0.01), 20.0, initial="rest")
    s = figures.summarize(planar, tank=tank)
    assert s["zeta_amplitude"] == 0.0 and s["swirl_fraction"] == 0.0
    assert s["wall_wave_m"] == pytest.approx(tank.displacement_to_wave(s["r_max"] * tank.radius))
    assert s["regime"] == "planar" and s["regime_text"] == "planar"
    # 20 s from rest still carries the start's free oscillation (a beat, 25 % of |q| max over the
    # last quarter): not steady; after 60 s it has died out (1 %): steady, and the line says so.
    assert s["steady"] is False and s["envelope_change"] > 0.1
    assert figures.summary_text(s).startswith("not yet steady (t = 15")
    assert "..20 s: the envelope changes by 25 % of |q| max)" in figures.summary_text(s)
    settled = figures.summarize(reference.simulate(model, planar.excitation, 60.0, initial="rest"))
    assert settled["steady"] is True and settled["envelope_change"] < 0.02
    assert figures.summary_text(settled).startswith("steady state (t = 45")
    # Less than two periods: no envelope to judge.
    short = figures.summarize(reference.simulate(model, planar.excitation, 1.0, initial="rest"))
    assert short["steady"] is None and short["envelope_change"] is None
    assert figures.summary_text(short).startswith("last quarter (t = ")
    swirl = reference.simulate(
        model, None, 5.0, initial=[0.2, 0.0, 0.0, 0.2 * model.omega * np.sqrt(1 + model.alpha * 0.04)]
    )
    s = figures.summarize(swirl)
    assert s["swirl_fraction"] == pytest.approx(1.0, abs=1e-3)  # clockwise seen from above, circular
    # A free swirl decays (gamma_s = 0.01): its last quarter is not a steady state, and the line says so.
    assert s["steady"] is False and s["envelope_change"] > 0.02
    assert figures.summary_text(s).startswith("not yet steady")


def test_compare_finds_no_difference_with_itself_and_a_shift():
    tank = CylindricalTank(0.15, 0.3)
    model = BauerModel.from_tank(tank, gamma=0.01)
    a = reference.simulate(model, Harmonic.from_ratio(model, 0.95, 0.01), 5.0)
    assert figures.compare(a, a)["max_difference"] == 0.0
    b = reference.simulate(model, Harmonic.from_ratio(model, 0.95, 0.0101), 5.0, t_eval=a.t)
    c = figures.compare(a, b)
    assert 0 < c["relative_max_difference"] < 0.05
    assert c["max_difference"] == pytest.approx(np.max(np.hypot(a.eta - b.eta, a.zeta - b.zeta)))


def test_time_history_plot(tmp_path):
    tank = CylindricalTank(0.15, 0.3)
    model = BauerModel.from_tank(tank, gamma=0.01)
    a = reference.simulate(model, Harmonic.from_ratio(model, 0.95, 0.01), 3.0)
    p = tmp_path / "th.png"
    figures.plot_trajectory(a, p, others=[a])
    assert p.stat().st_size > 10_000


# -- drawing the nonplanar branches ----------------------------------------------------------


def test_tracks_follow_a_branch_when_the_column_order_changes():
    # Branch a exists everywhere; branch b appears below it halfway, so column 0
    # (solutions sorted by amplitude) jumps from a to b.
    nu = np.linspace(0.0, 1.0, 11)
    a = 0.2 + 0.01 * np.arange(11)
    b = np.where(np.arange(11) >= 5, 0.05 + 0.002 * np.arange(11), np.nan)
    eta = np.full((11, 2), np.nan)
    for i in range(11):
        vals = sorted(x for x in (a[i], b[i]) if np.isfinite(x))
        eta[i, : len(vals)] = vals
    tracks, bridges = figures.nonplanar_tracks(nu, eta, np.zeros_like(eta))
    assert len(tracks) == 2 and not bridges
    ta = max(tracks, key=len)
    np.testing.assert_array_equal(ta[:, 0], nu)
    np.testing.assert_allclose(ta[:, 1], a)
    assert sum(len(t) for t in tracks) == np.isfinite(eta).sum()


def test_tracks_meeting_at_a_fold_are_bridged():
    # Upper and lower halves of a fold x = 1 - (y - 0.3)^2 / 0.01, sampled in x.
    nu = np.linspace(0.9, 1.005, 22)
    half = np.sqrt(np.clip(0.01 * (1.0 - nu), 0, None))
    ok = nu <= 1.0
    eta = np.column_stack([np.where(ok, 0.3 - half, np.nan), np.where(ok, 0.3 + half, np.nan)])
    tracks, bridges = figures.nonplanar_tracks(nu, eta, eta)
    assert len(tracks) == 2 and len(bridges) == 1
    (b0, b1) = bridges[0]
    assert b0[0] == b1[0] == nu[ok][-1]  # both ends are the last frequency with solutions
    assert {round(b0[1], 12), round(b1[1], 12)} == {round(eta[ok][-1, 0], 12), round(eta[ok][-1, 1], 12)}


def test_paper_rotary_branch_is_drawn_as_one_curve_closed_at_its_fold():
    model = figures.paper_model()
    nu = np.linspace(0.9, 1.1, 801)
    npr = response.nonplanar(model, nu, figures.PAPER_FORCING)
    eta, zeta = np.hypot(npr.A, npr.B), np.hypot(npr.D, npr.E)
    tracks, bridges = figures.nonplanar_tracks(nu, eta, zeta)
    assert sum(len(t) for t in tracks) == np.isfinite(eta).sum()
    for t in tracks:  # no jumps along a curve
        assert np.all(np.hypot(np.diff(t[:, 1]), np.diff(t[:, 2])) <= 0.05)
    # The upper rotary branch runs from where it leaves the planar branch (ν ≈ 0.91) to its fold (ν ≈ 1.02).
    longest = max(tracks, key=len)
    assert longest[0, 0] < 0.915 and longest[-1, 0] > 1.02
    # Where it folds back (ν ≈ 1.0225) it meets the lower branch: a bridge there joins nearly equal
    # amplitudes.  The lower branch is born at a fold of its own near ν = 1.019.
    fold = [b for b in bridges if 1.021 < b[0, 0] < 1.03]
    assert len(fold) == 1 and np.hypot(*(fold[0][0, 1:] - fold[0][1, 1:])) < 0.02
    assert len(bridges) == 2 and 1.0185 < min(b[0, 0] for b in bridges) < 1.0195
