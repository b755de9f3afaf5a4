"""The command line: every subcommand on a small case, JSON output, one-line errors with exit 2."""

import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sloshsim import CylindricalTank, Trajectory, cli, config
from sloshsim._progress import bar, enabled

ROOT = Path(__file__).resolve().parents[1]
SUBCOMMANDS = ("demo", "params", "simulate", "response", "regimes", "render", "figures")


def run(capsys, *argv):
    """main() in this process: (exit status, stdout, stderr)."""
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys, *argv):
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


# -- help -----------------------------------------------------------------------------------


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_help_of_every_subcommand_shows_units_and_defaults(sub, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main([sub, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "--json" in text and "default" in text
    if sub != "figures":
        for flag in ("--radius", "--fill-height", "--alpha", "--C", "--gamma", "--order"):
            assert flag in text
        assert "radius a, m" in text and "liquid depth h, m" in text
    if sub in ("demo", "simulate", "render"):
        for flag in ("--amplitude", "--frequency", "--nu", "--duration") + (("--engine",) if sub != "demo" else ()):
            assert flag in text
        assert "Hz" in text and "run length, s" in text


@pytest.mark.parametrize("sub", ("demo", "params", "simulate", "render"))
def test_help_lists_frequency_and_nu_with_the_excitation(sub, capsys):
    with pytest.raises(SystemExit):
        cli.main([sub, "--help"])
    text = capsys.readouterr().out
    group = text[text.index("excitation y_T = y0 cos(Omega t):") :]
    group = group[: group.index("\n\n")]
    for flag in ("--amplitude M", "--frequency HZ", "--nu NU"):
        assert flag in group, group
    assert "Hz" in group and "not with --nu" in group


def test_python_m_sloshsim_runs_the_same_command():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run(
        [sys.executable, "-m", "sloshsim", "params", "--json"], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["tank"]["radius_m"] == 0.15


def test_a_closed_pipe_ends_quietly():
    # `sloshsim params --json | head -1`: the reader is gone before the output is written.
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "sloshsim", "params", "--json"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()
    try:
        err = proc.stderr.read().decode()
        proc.wait(timeout=120)
    finally:
        proc.stderr.close()
    assert err == "" and proc.returncode == 1


# -- params -------------------------------------------------------------------------------------


def test_params_json_matches_the_tank(capsys):
    r = run_json(capsys, "params", "--radius", "0.3", "--fill-height", "0.18", "--modes", "2")
    tank = CylindricalTank(0.3, 0.18)
    assert r["tank"]["liquid_mass_kg"] == pytest.approx(tank.liquid_mass)
    assert len(r["modes"]) == 2
    m1 = r["modes"][0]
    assert m1["omega_rad_s"] == pytest.approx(tank.omega(1))
    assert m1["frequency_hz"] == pytest.approx(tank.omega(1) / (2 * np.pi))
    assert m1["slosh_mass_kg"] == pytest.approx(tank.slosh_mass(1))
    assert m1["height_m"] == pytest.approx(tank.slosh_height(1))
    assert r["modes"][1]["epsilon"] == pytest.approx(5.331443, abs=1e-6)
    assert r["model"]["C"] == pytest.approx(tank.paraboloid_parameter)
    assert r["wave_factor"] == pytest.approx(tank.wave_factor)
    assert r["nonsloshing_mass_kg"] == pytest.approx(tank.nonsloshing_mass(1))
    # Default excitation y0/a = 0.005 at ν = 1.
    assert r["excitation"]["amplitude_m"] == pytest.approx(0.005 * 0.3)
    assert r["excitation"]["omega_rad_s"] == pytest.approx(tank.omega(1))


@pytest.mark.parametrize("amplitude", [None, 0.01])
def test_params_forcing_of_a_sphere_is_over_its_free_surface_radius(amplitude, capsys):
    # y0/a takes a, the free surface's radius (0.9165 m for a sphere of R = 1 m filled to
    # 1.4 m), not the sphere's R: --forcing gives y0 = forcing a, --amplitude y0/a = y0 / a.
    extra = [] if amplitude is None else ["--amplitude", str(amplitude)]
    r = run_json(capsys, "params", "--tank", "sphere", "--radius", "1", "--fill-height", "1.4", *extra)
    a = math.sqrt(1.0 - 0.4**2)
    assert r["tank"]["radius_m"] == pytest.approx(a, rel=1e-9)
    ex = r["excitation"]
    if amplitude is None:
        assert ex["forcing"] == pytest.approx(0.005)
        assert ex["amplitude_m"] == pytest.approx(0.005 * a)
    else:
        assert ex["amplitude_m"] == pytest.approx(amplitude)
        assert ex["forcing"] == pytest.approx(amplitude / a)


def test_params_text_and_frequency_in_hz(capsys):
    code, out, err = run(capsys, "params", "--frequency", "2.0", "--C", "2", "--alpha", "0.5")
    assert code == 0 and err == ""
    assert "C_s = 2 " in out and "alpha_s = 0.5" in out and "2 Hz" in out
    r = run_json(capsys, "params", "--frequency", "2.0")
    assert r["excitation"]["frequency_hz"] == pytest.approx(2.0)
    assert r["excitation"]["nu"] == pytest.approx(2 * np.pi * 2.0 / CylindricalTank(0.15, 0.3).omega(1))


# -- simulate -----------------------------------------------------------------------------------


@pytest.mark.parametrize("engine,suffix", [("reference", ".npz"), ("mujoco", ".csv")])
def test_simulate_writes_trajectory_and_plot(engine, suffix, tmp_path, capsys):
    out = tmp_path / f"run{suffix}"
    r = run_json(
        capsys,
        "simulate",
        "--engine",
        engine,
        "--duration",
        "3",
        "--nu",
        "0.9",
        "--amplitude",
        "0.0015",
        "--out",
        str(out),
    )
    assert Path(r["trajectory"]) == out and out.stat().st_size > 0
    assert Path(r["plot"]).stat().st_size > 0
    tr = Trajectory.load(out)
    assert tr.engine == engine and tr.t[-1] == pytest.approx(3.0)
    assert tr.excitation.amplitude == pytest.approx(0.0015)
    assert tr.excitation.frequency == pytest.approx(0.9 * tr.model.omega)
    assert r["summary"]["r_max"] == pytest.approx(np.max(tr.since(2.25).r), rel=1e-9)


def test_engines_agree_through_the_cli(tmp_path, capsys):
    a = run_json(
        capsys, "simulate", "--engine", "reference", "--duration", "2", "--out", str(tmp_path / "a.npz"), "--no-plot"
    )
    b = run_json(
        capsys, "simulate", "--engine", "mujoco", "--duration", "2", "--out", str(tmp_path / "b.npz"), "--no-plot"
    )
    assert a["plot"] is None
    ta, tb = Trajectory.load(a["trajectory"]), Trajectory.load(b["trajectory"])
    assert np.max(np.abs(ta.eta - np.interp(ta.t, tb.t, tb.eta))) < 1e-4 * np.max(np.abs(ta.eta))


def test_config_file_then_flags(tmp_path, capsys):
    cfgfile = tmp_path / "tank.toml"
    cfgfile.write_text(
        "[tank]\nradius = 0.5\nfill_height = 0.4\n[model]\nalpha = 0.5\ngamma = 0.02\n"
        '[excitation]\nnu = 1.05\n[run]\nengine = "reference"\n'
    )
    r = run_json(capsys, "params", "--config", str(cfgfile), "--fill-height", "0.6")
    assert r["tank"]["radius_m"] == 0.5 and r["tank"]["fill_height_m"] == 0.6  # flag wins over the file
    assert r["model"]["alpha"] == 0.5 and r["model"]["gamma"] == 0.02
    assert r["excitation"]["nu"] == pytest.approx(1.05)
    # A frequency flag replaces the file's nu (either spelling overrides the other).
    r = run_json(capsys, "params", "--config", str(cfgfile), "--frequency", "1.0")
    assert r["excitation"]["frequency_hz"] == pytest.approx(1.0)
    s = config.load(cfgfile)
    assert s.engine == "reference" and s.model.alpha == 0.5


# -- bad input: exit 2, one line, no traceback -----------------------------------------------


def _one_line_error(code, err, *needles):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], lines[0]


@pytest.mark.parametrize(
    "argv,needles",
    [
        (["simulate", "--radius", "-0.1"], ["--radius", "in [1e-06, 1e+06] m", "-0.1"]),
        (["params", "--fill-height", "abc"], ["--fill-height", "number", "abc"]),
        (["simulate", "--engine", "bullet"], ["--engine", "bullet", "mujoco", "reference"]),
        (["params", "--order", "0"], ["--order", "integer in [1, 20]", "(got '0')"]),
        (["params", "--gamma", "nan"], ["--gamma", ">= 0"]),
        (["simulate", "--nu", "1", "--frequency", "2"], ["--frequency", "--nu"]),
        (["regimes", "--nu-min", "1.1", "--nu-max", "0.9"], ["--nu-min", "--nu-max"]),
        (["simulate", "--out", "run.txt", "--duration", "1"], ["--out", ".npz or .csv"]),
        (["render", "--out", "movie.avi", "--duration", "1"], [".mp4 or .gif"]),
        (["figures", "--only", "8"], ["--only", "8"]),
        (["teleport"], ["teleport"]),
        (["simulate", "--pivot", "nan"], ["--pivot", "must be a finite number (in m) (got 'nan')"]),
        (["params", "--modes", "100000"], ["--modes", "integer in [1, 1000]", "100000"]),
        (["response", "--simulate", "5000"], ["--simulate", "integer in [0, 1000]", "5000"]),
        (["params", "--sweep-fill", "--levels", "100000"], ["--levels", "integer in [2, 10000]", "100000"]),
        (["regimes", "--forcing", *["0.01"] * 101], ["--forcing", "at most 100 amplitudes", "(got 101)"]),
    ],
)
def test_bad_flags_exit_2_with_one_line(argv, needles, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    _one_line_error(code, capsys.readouterr().err, *needles)
    assert not list(tmp_path.iterdir())  # nothing written


@pytest.mark.parametrize(
    "argv,needles",
    [
        # The figures use the paper's parameters: no settings to read.
        (["figures", "--config", "x.toml"], ["unrecognized arguments", "--config"]),
        # A sweep has its own frequency range.
        (["response", "--nu", "1.0"], ["--nu could match --nu-min, --nu-max"]),
        (["regimes", "--frequency", "2"], ["unrecognized arguments", "--frequency"]),
        # The demo runs both engines.
        (["demo", "--engine", "reference"], ["unrecognized arguments", "--engine"]),
        (["response", "--out", "curves.pdf"], ["--out", "folder", ".png"]),
    ],
)
def test_options_a_command_does_not_use_are_refused(argv, needles, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = cli.main(argv)
    except SystemExit as exc:
        code = exc.code
    _one_line_error(code, capsys.readouterr().err, *needles)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "argv", [["params", "--order", "1000"], ["params", "--radius", "1e300"], ["params", "--radius", "1e-300"]]
)
def test_numbers_out_of_floating_point_range_exit_2(argv, capsys):
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # a range of the flag's own (argparse)
        code = exc.code
    err = capsys.readouterr().err
    _one_line_error(code, err, argv[1])
    assert "error:" in err


def test_missing_config_file(capsys, tmp_path):
    code, out, err = run(capsys, "params", "--config", str(tmp_path / "nope.toml"))
    _one_line_error(code, err, "nope.toml", "does not exist")


@pytest.mark.parametrize(
    "text,needles",
    [
        ("[tank]\nradius = 0.2\nfilling = 0.1\n", ["unknown key 'filling'", "[tank]", "fill_height"]),
        ("[tanks]\nradius = 0.2\n", ["unknown table [tanks]", "[tank]"]),
        ("[tank]\nradius = -1.0\n", ["radius", "> 0", "-1.0"]),
        ('[run]\nengine = "ode"\n', ["engine", "'mujoco', 'reference'"]),
        ("[excitation]\nnu = 1.0\nfrequency = 2.0\n", ["frequency", "nu", "not both"]),
        ("[tank\nradius = 1\n", ["not valid TOML"]),
        ("radius = 0.2\n", ["'radius' must be in the table [tank]"]),
        ("tank = 3\n", ["'tank' must be in one of the tables"]),
    ],
)
def test_bad_config_files(text, needles, capsys, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    code, out, err = run(capsys, "params", "--config", str(f))
    _one_line_error(code, err, *needles)


def test_binary_config_file(capsys, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_bytes(b"\xff\xfe\x00radius")
    code, out, err = run(capsys, "params", "--config", str(f))
    _one_line_error(code, err, "bad.toml", "not valid TOML", "UTF-8")


def test_unavailable_part_is_a_one_line_error(capsys, tmp_path, monkeypatch):
    # As if sloshsim.analog were not installed.
    monkeypatch.setitem(sys.modules, "sloshsim.analog", None)
    code, out, err = run(capsys, "simulate", "--engine", "mujoco", "--duration", "1", "--out", str(tmp_path / "r.npz"))
    _one_line_error(code, err, "mujoco engine", "sloshsim.analog")
    assert not (tmp_path / "r.npz").exists()


def test_a_forcing_beyond_the_continuation_exits_1_with_one_line(capsys, tmp_path):
    # At y0/a = 0.5 no planar periodic orbit is found to start the branch from.
    code, out, err = run(capsys, "regimes", "--forcing", "0.5", "--points", "5", "--out", str(tmp_path / "maps"))
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "no periodic orbit" in lines[0] and "--forcing" in lines[0]
    assert not (tmp_path / "maps").exists()


def test_diverged_run_exits_1_and_leaves_no_file(capsys, tmp_path):
    out = tmp_path / "run.npz"
    code, _, err = run(
        capsys,
        "simulate",
        "--engine",
        "reference",
        "--amplitude",
        "0.05",
        "--nu",
        "1",
        "--gamma",
        "0",
        "--duration",
        "30",
        "--out",
        str(out),
    )
    assert code == 1
    assert "diverged" in err and len(err.strip().splitlines()) == 1
    assert not out.exists() and not list(tmp_path.iterdir())


# -- response, regimes, render, figures, demo -------------------------------------------------------


def test_response_json_and_files(tmp_path, capsys):
    from sloshsim import response

    r = run_json(
        capsys,
        "response",
        "--points",
        "11",
        "--nu-min",
        "0.9",
        "--nu-max",
        "1.1",
        "--amplitude",
        "0.0015",
        "--out",
        str(tmp_path),
    )
    assert Path(r["plot"]).stat().st_size > 0
    data = json.loads(Path(r["data"]).read_text())
    nu = np.array(data["curves"]["nu"])
    assert len(nu) == 11
    s = config.Settings(amplitude=0.0015)
    want = response.planar(s.model, nu, 0.01).select("in-phase")
    got = np.array([np.nan if x is None else x for x in data["curves"]["planar"]["in-phase"]])
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_response_out_may_name_the_png(tmp_path, capsys):
    r = run_json(
        capsys,
        "response",
        "--points",
        "5",
        "--nu-min",
        "0.9",
        "--nu-max",
        "1.1",
        "--out",
        str(tmp_path / "sub" / "curves.png"),
    )
    assert Path(r["plot"]) == tmp_path / "sub" / "curves.png" and Path(r["plot"]).stat().st_size > 0
    assert Path(r["data"]) == tmp_path / "sub" / "curves.json"
    assert len(json.loads(Path(r["data"]).read_text())["curves"]["nu"]) == 5


def test_regimes_json(tmp_path, capsys):
    r = run_json(
        capsys,
        "regimes",
        "--points",
        "9",
        "--nu-min",
        "0.95",
        "--nu-max",
        "1.05",
        "--forcing",
        "0.01",
        "--out",
        str(tmp_path),
    )
    assert Path(r["plot"]).stat().st_size > 0
    assert np.array(r["labels"]).shape == (1, 9)
    assert set(np.array(r["labels"]).ravel()) <= {"planar", "rotary", "planar+rotary", "erratic"}
    assert "rotary" in r["labels"][0]  # the default tank swirls near ν = 1 at y0/a = 0.01


@pytest.mark.render
def test_render_command_writes_a_movie(tmp_path, capsys):
    from sloshsim import render

    if render.unavailable_reason():
        pytest.skip(render.unavailable_reason())
    traj = tmp_path / "run.npz"
    run_json(capsys, "simulate", "--engine", "reference", "--duration", "2", "--out", str(traj), "--no-plot")
    r = run_json(
        capsys,
        "render",
        "--trajectory",
        str(traj),
        "--fps",
        "5",
        "--width",
        "64",
        "--height",
        "48",
        "--out",
        str(tmp_path / "m.mp4"),
    )
    assert r["frames"] == 11 and Path(r["movie"]).stat().st_size > 0
    assert r["regime"] is None and r["regime_text"] is None  # 2 s is too short to classify
    code, out, err = run(
        capsys,
        "render",
        "--trajectory",
        str(traj),
        "--fps",
        "5",
        "--width",
        "64",
        "--height",
        "48",
        "--speed",
        "0.25",
        "--end",
        "1",
        "--out",
        str(tmp_path / "m.gif"),
    )
    assert code == 0 and "21 frames" in out and "4x slow motion" in out
    assert (tmp_path / "m.gif").stat().st_size > 0


def test_render_refuses_a_trajectory_of_another_tank(tmp_path, capsys):
    traj = tmp_path / "run.npz"
    run_json(
        capsys,
        "simulate",
        "--engine",
        "reference",
        "--radius",
        "0.3",
        "--duration",
        "1",
        "--out",
        str(traj),
        "--no-plot",
    )
    code, out, err = run(capsys, "render", "--trajectory", str(traj), "--out", str(tmp_path / "m.mp4"))
    _one_line_error(code, err, "radius 0.3 m", "--radius 0.3", "got --radius 0.15")
    assert not (tmp_path / "m.mp4").exists()


@pytest.mark.parametrize(
    "argv,needles",
    [
        (["--width", "95"], ["--width and --height must be even", "95x360"]),
        (["--height", "100000"], ["--height must be at most 8192 pixels", "100000"]),
        (["--start", "3", "--end", "2"], ["--end must not be before --start"]),
    ],
)
def test_render_refuses_bad_movie_options_before_running(argv, needles, capsys, tmp_path, monkeypatch):
    from sloshsim import config as c

    def no_run(*a, **k):
        raise AssertionError("simulated before checking the options")

    monkeypatch.setattr(c, "simulate", no_run)
    code, out, err = run(capsys, "render", *argv, "--out", str(tmp_path / "m.mp4"))
    _one_line_error(code, err, *needles)


@pytest.mark.parametrize(
    "name,content", [("bad.npz", b"garbage"), ("bad.csv", b"# sloshsim {not json\n"), ("other.csv", b"t,x\n0,1\n")]
)
def test_render_refuses_a_file_that_is_not_a_trajectory(name, content, capsys, tmp_path):
    (tmp_path / name).write_bytes(content)
    code, out, err = run(capsys, "render", "--trajectory", str(tmp_path / name), "--out", str(tmp_path / "m.mp4"))
    _one_line_error(code, err, name)
    assert "trajectory" in err and not (tmp_path / "m.mp4").exists()


def test_render_without_egl_is_a_one_line_error(capsys, tmp_path, monkeypatch):
    from sloshsim import render

    monkeypatch.setattr(render, "unavailable_reason", lambda: "no OpenGL/EGL rendering available (test)")
    code, out, err = run(capsys, "render", "--duration", "1", "--out", str(tmp_path / "m.mp4"))
    _one_line_error(code, err, "no OpenGL/EGL rendering available (test)")
    assert not list(tmp_path.iterdir())


def test_figures_quick(tmp_path, capsys):
    r = run_json(capsys, "figures", "--only", "6", "--quick", "--out", str(tmp_path))
    assert list(r) == ["6"]
    assert Path(r["6"]["path"]).stat().st_size > 0
    assert (tmp_path / "figures.json").exists()


@pytest.mark.slow
def test_demo_short(tmp_path, capsys):
    r = run_json(capsys, "demo", "--duration", "20", "--out", str(tmp_path / "demo"))
    files = {k: Path(val) for k, val in r["files"].items()}
    for key in (
        "time_history",
        "trajectory_reference",
        "trajectory_mujoco",
        "response",
        "response_data",
        "regimes",
        "regimes_data",
        "summary",
    ):
        assert files[key].exists() and files[key].stat().st_size > 0, key
    assert r["agreement"]["relative_max_difference"] < 1e-4
    assert r["summary"]["reference"]["r_max"] == pytest.approx(r["summary"]["mujoco"]["r_max"], rel=1e-4)
    assert ("animation" in files) != ("animation" in r["skipped"])
    # Everything in the folder is listed, nothing else (no temporaries).
    assert sorted(f.name for f in (tmp_path / "demo").iterdir()) == sorted(f.name for f in files.values())
    assert json.loads(files["summary"].read_text())["settings"]["nu"] == 1.0


def test_demo_skips_missing_parts_with_one_line_notices(tmp_path, capsys, monkeypatch):
    # As if this machine had no EGL and the theory modules were not installed.
    from sloshsim import figures, render

    def missing(name):
        def fail(*a, **k):
            raise config.Unavailable(f"the {name} needs sloshsim.{name}, which this installation does not include")

        return fail

    monkeypatch.setattr(render, "unavailable_reason", lambda: "no OpenGL/EGL rendering available (test)")
    monkeypatch.setattr(figures._response, "response_figure", missing("response"))
    monkeypatch.setattr(figures._regimes, "regime_figure", missing("stability"))
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "demo", "--duration", "3")
    assert code == 0, err
    notices = [line for line in out.splitlines() if "skipped" in line]
    assert notices == [
        "response plot skipped: the response needs sloshsim.response, which this installation does not include",
        "regime map skipped: the stability needs sloshsim.stability, which this installation does not include",
        "animation skipped: no OpenGL/EGL rendering available (test)",
    ]
    assert "MuJoCo vs reference: max |dq|" in out
    written = sorted(f.name for f in (tmp_path / "sloshsim-demo").iterdir())
    assert written == ["summary.json", "time_history.png", "trajectory_mujoco.npz", "trajectory_reference.npz"]
    summary = json.loads((tmp_path / "sloshsim-demo" / "summary.json").read_text())
    assert set(summary["skipped"]) == {"response", "regimes", "animation"}


# -- progress bars ------------------------------------------------------------------------------------


class _TTY(io.StringIO):
    def isatty(self):
        return True


def test_progress_only_on_a_terminal(monkeypatch):
    assert not enabled(stream=io.StringIO())
    assert enabled(stream=_TTY())
    assert enabled(True, stream=io.StringIO()) and not enabled(False, stream=_TTY())
    tty = _TTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert list(bar(range(3), desc="work")) == [0, 1, 2]
    assert "work" in tty.getvalue()  # a bar was drawn
    piped = io.StringIO()
    monkeypatch.setattr(sys, "stderr", piped)
    assert list(bar(range(3), desc="work")) == [0, 1, 2]
    assert piped.getvalue() == ""


def test_command_on_a_terminal_shows_progress(tmp_path, capsys, monkeypatch):
    tty = _TTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert cli.main(["figures", "--only", "6", "--quick", "--out", str(tmp_path)]) == 0
    assert "Fig. 6 runs" in tty.getvalue() and "run/s" in tty.getvalue()


def test_interrupted_write_leaves_no_file(tmp_path, capsys, monkeypatch):
    # Ctrl-C while the trajectory is being written: neither the file nor its temporary remains.
    def interrupted(fh, **arrays):
        fh.write(b"PK\x03\x04 half an archive")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", interrupted)
    out = tmp_path / "run.npz"
    code, _, err = run(capsys, "simulate", "--engine", "reference", "--duration", "1", "--out", str(out))
    assert code == 130 and err.strip() == "sloshsim simulate: interrupted"
    assert not list(tmp_path.iterdir())


def test_piped_command_prints_no_progress(tmp_path, capsys):
    code, out, err = run(capsys, "figures", "--only", "6", "--quick", "--out", str(tmp_path))
    assert code == 0 and err == ""


def test_simulate_runs_the_total_liquid_system_in_either_engine(tmp_path):
    from sloshsim import LiquidModel, Trajectory

    args = [
        "simulate",
        "--modes",
        "2",
        "--pitch-amplitude",
        "0.02",
        "--pivot",
        "0.05",
        "--nu",
        "0.9",
        "--duration",
        "2",
    ]
    assert cli.main(args + ["--engine", "reference", "--out", str(tmp_path / "r.npz")]) == 0
    assert cli.main(args + ["--engine", "mujoco", "--out", str(tmp_path / "m.npz")]) == 0
    ref, mj = Trajectory.load(tmp_path / "r.npz"), Trajectory.load(tmp_path / "m.npz")
    assert isinstance(ref.model, LiquidModel) and ref.model.n_modes == 2
    assert ref.excitation.pitch.amplitude == 0.02 and ref.excitation.pivot == 0.05
    # The liquid's moment, from MuJoCo's sensors and from the reference's equations (measured 4e-10).
    assert np.max(np.abs(mj.moment[:, 0] - ref.moment[:, 0])) <= 4e-9 * np.max(np.abs(ref.moment[:, 0]))
    assert (tmp_path / "m.png").stat().st_size > 0
    with pytest.raises(SystemExit) as exc:
        cli.main(["simulate", "--modes", "0"])
    assert exc.value.code == 2


def test_top_level_help_and_every_command_help_print(capsys):
    for argv in (
        ["--help"],
        *(
            [c, "--help"]
            for c in ("demo", "params", "simulate", "response", "regimes", "render", "figures", "calibrate", "bode")
        ),
    ):
        with pytest.raises(SystemExit) as exc:
            cli.main(argv)
        assert exc.value.code == 0, argv
    assert "bode" in capsys.readouterr().out


def test_plan_plans_on_the_model_a_run_of_the_settings_simulates(tmp_path, capsys, monkeypatch):
    # Every model option of the settings reaches the planner, the sphere's damper of a
    # --config too (plan once built its LiquidModel by hand and dropped the damper).
    from sloshsim import LiquidModel, plan

    cfgfile = tmp_path / "tank.toml"
    cfgfile.write_text("[model]\nsphere_damping = 0.5\ngamma = 0.02\n")
    used = []
    predict = plan.predict

    def spy(model, move, **kw):
        used.append(model)
        return predict(model, move, **kw)

    monkeypatch.setattr(plan, "predict", spy)
    out = tmp_path / "move.csv"
    argv = ["--distance", "0.2", "--duration", "1", "--shaper", "zv", "--modes", "2", "--out", str(out)]
    r = run_json(capsys, "plan", "--config", str(cfgfile), *argv)
    (model,) = used
    assert isinstance(model, LiquidModel) and model.n_modes == 2
    assert model.sphere_damping == 0.5 and all(m.gamma == 0.02 for m in model.modes)
    assert model == config.load(cfgfile).replace(modes=2).system  # what `simulate` would run
    assert r["settings"]["sphere_damping"] == 0.5 and r["modes"] == 2
    assert json.loads(out.with_suffix(".json").read_text())["settings"]["sphere_damping"] == 0.5


# -- what cannot fit in memory, time or floating point is refused up front -----------------------


@pytest.mark.parametrize(
    "argv,needles",
    [
        (["simulate", "--duration", "1e9"], ["--duration must be at most", "(got 1e+09)"]),
        (["render", "--duration", "1e9"], ["--duration must be at most"]),
        (["demo", "--duration", "1e9"], ["--duration must be at most", "(got 1e+09)"]),
        (["response", "--points", "100000000"], ["--points", "integer in [2, 100000]", "100000000"]),
        (["regimes", "--points", "100000000"], ["--points", "integer in [2, 100000]"]),
        (["bode", "--points", "100000000"], ["--points", "integer in [2, 100000]"]),
        (["bode", "--modes", "100000"], ["--modes", "integer in [1, 1000]", "100000"]),
        (["plan", "--distance", "0.1", "--modes", "100000"], ["--modes", "integer in [1, 1000]"]),
        (["plan", "--distance", "0.1", "--rate", "1e9"], ["--rate", "<= 100000 Hz", "1e9"]),
        (
            ["plan", "--distance", "0.1", "--duration", "1e4", "--rate", "1e4"],
            ["--rate must be at most 99.99 Hz for a 1e+04 s move", "(got 10000)"],
        ),
        (["params", "--radius", "1e-300"], ["--radius", "[1e-06, 1e+06] m", "1e-300"]),
        (["params", "--radius", "1e300"], ["--radius", "[1e-06, 1e+06] m", "1e300"]),
        (["params", "--density", "1e300"], ["--density", "1e300"]),
        (["params", "--tank", "capsule", "--cylinder-length", "1e300"], ["--cylinder-length", "[0, 1e+06] m", "1e300"]),
        (["params", "--tank", "sphere", "--resolution", "100000"], ["--resolution", "integer in [4, 256]", "100000"]),
        (["simulate", "--modes", "1000"], ["--duration must be at most", "1000 modes", "(got 60)"]),
        (["response", "--simulate", "1", "--duration", "1e9"], ["--duration must be at most", "(got 1e+09)"]),
    ],
)
def test_what_cannot_fit_is_refused_naming_the_option(argv, needles, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    _one_line_error(code, capsys.readouterr().err, *needles)
    assert not list(tmp_path.iterdir())  # nothing written


@pytest.mark.parametrize(
    "command,text,needles",
    [
        ("render", "[model]\nmodes = 100000\n", ["modes (from --config", "integer in [1, 1000]", "(got 100000)"]),
        ("simulate", "[model]\nmodes = 100000\n", ["modes (from --config", "big.toml"]),
        ("params", "[tank]\nradius = 1e300\n", ["radius (from --config", "[1e-06, 1e+06] m", "(got 1e+300)"]),
        ("params", "[tank]\nfill_height = 1e-300\n", ["fill_height (from --config", "(got 1e-300)"]),
        ("simulate", "[run]\nduration = 1e9\n", ["duration (from --config", "big.toml", "must be at most"]),
    ],
)
def test_a_config_file_does_not_bypass_the_caps(command, text, needles, capsys, tmp_path):
    (tmp_path / "big.toml").write_text(text)
    code, out, err = run(capsys, command, "--config", str(tmp_path / "big.toml"), "--out", str(tmp_path / "x.npz"))
    _one_line_error(code, err, *needles)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.toml"]


def test_the_caps_leave_their_ends_usable(capsys):
    """The ends of the ranges are accepted and give finite parameters (the caps are not too tight)."""
    for radius, height in ((1e-6, 1e6), (1e6, 1e-6), (1e6, 1e6), (1e-6, 1e-6)):
        for density, gravity, order in ((1e6, 1e6, "20"), (1e-6, 1e-6, "20"), (1e6, 1e-6, "1"), (1e-6, 1e6, "2")):
            r = run_json(
                capsys,
                *("params", "--radius", f"{radius:g}", "--fill-height", f"{height:g}", "--order", order),
                *("--density", f"{density:g}", "--gravity", f"{gravity:g}"),
            )
            derived = [*r["tank"].values(), *r["model"].values(), *r["modes"][0].values()]
            assert all(math.isfinite(x) for x in derived if isinstance(x, float)), (radius, height, density, gravity)
            assert r["model"]["spring_constant"] > 0 and r["tank"]["lid_inertia_kg_m2"] > 0


# -- outputs that come as a set replace the previous run's together -------------------------------


def _no_space(*args, **kwargs):
    raise OSError(28, "No space left on device")


def _files(folder):
    """Every file and folder in ``folder`` (hidden ones too: a temporary left behind counts), with its bytes."""
    return {p.name: p.read_bytes() if p.is_file() else None for p in folder.iterdir()}


def test_plan_whose_plot_fails_keeps_the_previous_set(tmp_path, capsys, monkeypatch):
    from matplotlib.figure import Figure

    out = tmp_path / "plan.csv"
    argv = ["plan", "--distance", "0.2", "--duration", "1.5", "--shaper", "zv", "--out", str(out), "--plot"]
    assert cli.main([*argv, "--rate", "100"]) == 0
    before = _files(tmp_path)
    assert sorted(before) == ["plan.csv", "plan.json", "plan.png"]
    monkeypatch.setattr(Figure, "savefig", _no_space)
    capsys.readouterr()
    _one_line_error(cli.main([*argv, "--rate", "200"]), capsys.readouterr().err, "No space left on device")
    assert _files(tmp_path) == before  # not the new CSV beside the previous JSON


def test_bode_whose_json_fails_keeps_the_previous_set(tmp_path, capsys, monkeypatch):
    out = tmp_path / "bode.png"
    argv = ["bode", "--modes", "1", "--out", str(out)]
    assert cli.main([*argv, "--points", "20"]) == 0
    before = _files(tmp_path)
    assert sorted(before) == ["bode.csv", "bode.json", "bode.png"]
    monkeypatch.setattr(config, "jsonable", _no_space)
    capsys.readouterr()
    _one_line_error(cli.main([*argv, "--points", "30"]), capsys.readouterr().err, "No space left on device")
    assert _files(tmp_path) == before  # not a new PNG and CSV beside the previous JSON


def test_simulate_whose_plot_fails_keeps_the_previous_run(tmp_path, capsys, monkeypatch):
    from matplotlib.figure import Figure

    argv = ["simulate", "--engine", "reference", "--duration", "2", "--out", str(tmp_path / "run.npz")]
    assert cli.main([*argv, "--nu", "0.9"]) == 0
    before = _files(tmp_path)
    assert sorted(before) == ["run.npz", "run.png"]
    monkeypatch.setattr(Figure, "savefig", _no_space)
    capsys.readouterr()
    _one_line_error(cli.main([*argv, "--nu", "1.1"]), capsys.readouterr().err, "No space left on device")
    assert _files(tmp_path) == before  # not the new trajectory beside the previous plot


def test_response_whose_data_fails_keeps_the_previous_set(tmp_path, capsys, monkeypatch):
    from sloshsim.figures import _common as figures_common

    argv = ["response", "--points", "5", "--out", str(tmp_path / "curves")]
    assert cli.main([*argv, "--amplitude", "0.001"]) == 0
    before = _files(tmp_path / "curves")
    assert sorted(before) == ["response.json", "response.png"]
    monkeypatch.setattr(figures_common, "jsonable", _no_space)
    capsys.readouterr()
    _one_line_error(cli.main([*argv, "--amplitude", "0.002"]), capsys.readouterr().err, "No space left on device")
    assert _files(tmp_path / "curves") == before  # not the new plot beside the previous data


# -- the samples shipped with sloshsim --------------------------------------------------------


def test_calibrate_example_fits_the_shipped_sample(tmp_path, capsys):
    # `--example record` fits the installed sample (no checkout needed): the backbone of its
    # free decay finds the truth its header states (omega_s = 10.966359 rad/s, gamma_s = 0.006).
    from sloshsim import examples

    d = run_json(capsys, "calibrate", "--example", "record", "--backbone", "--C", "2", "--out", str(tmp_path / "o"))
    assert d["input"]["record"] == str(examples.path("record"))
    assert d["kind"] == "backbone"
    lo, hi = d["intervals_95"]["omega"]
    assert lo <= 10.966359 <= hi and hi - lo < 0.05
    assert d["params"]["gamma"] == pytest.approx(0.006, rel=0.1)
    assert (tmp_path / "o" / "calibration.json").exists()


@pytest.mark.parametrize("extra", (["x.csv"], ["--record", "x.csv"]), ids=("and a points file", "and a record"))
def test_calibrate_example_with_a_file_is_refused_in_one_line(extra, capsys):
    assert cli.main(["calibrate", "--example", "points", *extra]) == 2
    err = capsys.readouterr().err
    assert "--example points" in err and err.count("\n") == 1


def test_calibrate_help_points_to_the_samples_and_the_formats_not_the_readme(capsys):
    with pytest.raises(SystemExit):
        cli.main(["calibrate", "--help"])
    text = capsys.readouterr().out
    assert "--example" in text and "docs/calibration.md" in " ".join(text.split())
    assert "README" not in text


def test_the_samples_are_found_by_name():
    from sloshsim import examples

    found = examples.paths()
    assert set(found) == {"points", "record"}
    for name, path in found.items():
        assert path.is_absolute() and path.is_file() and path.name == f"{name}.csv"
        assert "SYNTHETIC" in path.read_text().splitlines()[0]
    with pytest.raises(ValueError, match=r"name must be one of 'points', 'record' \(got 'rocket'\)"):
        examples.path("rocket")


@pytest.mark.slow
def test_the_guides_swirl_is_steady_when_it_says_so():
    # docs/cli.md's "A swirl in real time": after 90 s the swirl has settled (regime rotary) and
    # the summary says "steady state"; after 60 s it is still growing out of the plane
    # (erratic by the classifier) and the summary must not call it steady.
    from sloshsim import BauerModel, CylindricalTank, Harmonic, figures, reference

    tank = CylindricalTank(0.15, 0.3)
    model = BauerModel.from_tank(tank, alpha=2 / 3, gamma=0.01)
    ex = Harmonic(0.0015, model.omega)
    settled = figures.summarize(reference.simulate(model, ex, 90.0, initial="swirl+"), tank=tank)
    assert settled["steady"] is True and settled["regime"] == "rotary"
    assert figures.summary_text(settled).startswith("steady state (t = 67.5")
    growing = figures.summarize(reference.simulate(model, ex, 60.0, initial="swirl+"), tank=tank)
    assert growing["steady"] is False and growing["envelope_change"] > 0.1  # 16 % measured
    assert figures.summary_text(growing).startswith("not yet steady (t = 45..60 s")
    assert "--duration 90 --start 80" in (ROOT / "docs" / "cli.md").read_text()


def test_a_flag_over_a_config_files_value_is_what_is_checked(capsys, tmp_path):
    # The file's modes = 100000 is overridden by --modes 1: the run goes ahead with the flag's value.
    (tmp_path / "big.toml").write_text("[model]\nmodes = 100000\n")
    r = run_json(capsys, "params", "--config", str(tmp_path / "big.toml"), "--modes", "1")
    assert len(r["modes"]) == 1


def test_bode_takes_modes_sphere_damping_and_pivot_from_a_config_file_and_flags_override(tmp_path, capsys):
    cfg_file = tmp_path / "run.toml"
    cfg_file.write_text("[model]\nmodes = 2\nsphere_damping = 0.05\n\n[excitation]\npivot = 0.1\n")
    common = ["bode", "--config", str(cfg_file), "--points", "20", "--motion", "pitch"]
    r = run_json(capsys, *common, "--out", str(tmp_path / "a.png"))
    assert len(r["modes_hz"]) == 2
    assert r["settings"]["modes"] == 2 and r["settings"]["sphere_damping"] == 0.05 and r["settings"]["pivot"] == 0.1
    # The file's values reach the model: the moment differs from the defaults' (3 modes, no c_s, pivot 0).
    d = run_json(capsys, "bode", "--points", "20", "--motion", "pitch", "--out", str(tmp_path / "d.png"))
    assert len(d["modes_hz"]) == 3 and d["moment"]["magnitude"] != r["moment"]["magnitude"]
    # Flags override the file.
    f = run_json(
        capsys, *common, "--modes", "3", "--sphere-damping", "0", "--pivot", "0", "--out", str(tmp_path / "f.png")
    )
    assert f["settings"]["modes"] == 3 and f["settings"]["sphere_damping"] == 0.0 and f["settings"]["pivot"] == 0.0
    assert f["moment"]["magnitude"] == d["moment"]["magnitude"]


def test_plan_tilts_about_the_pivot_of_its_flag_or_config_file(tmp_path, capsys):
    move = ["plan", "--distance", "0.2", "--duration", "1.5", "--tilt", "--rate", "100"]
    at_cg = run_json(capsys, *move, "--out", str(tmp_path / "a.csv"))
    above = run_json(capsys, *move, "--pivot", "0.1", "--out", str(tmp_path / "b.csv"))
    assert at_cg["settings"]["pivot"] == 0.0 and above["settings"]["pivot"] == 0.1
    # The pivot reaches the planner: another axis, another move (its peak wave differs).
    assert above["predicted"]["peak_wave_m"] != at_cg["predicted"]["peak_wave_m"]
    cfg_file = tmp_path / "plan.toml"
    cfg_file.write_text("[excitation]\npivot = 0.1\n")
    from_file = run_json(capsys, *move, "--config", str(cfg_file), "--out", str(tmp_path / "c.csv"))
    assert from_file["predicted"] == above["predicted"]
    # Without --tilt the pivot is refused on the command line (a file's is not used).
    code, _, err = run(capsys, "plan", "--distance", "0.2", "--duration", "1.5", "--pivot", "0.1", "--out", "x.csv")
    _one_line_error(code, err, "--pivot", "--tilt", "0.1")


def test_plan_takes_the_modes_of_a_config_file(tmp_path, capsys):
    cfg_file = tmp_path / "plan.toml"
    cfg_file.write_text("[model]\nmodes = 2\n")
    move = ["plan", "--distance", "0.2", "--duration", "1.5", "--rate", "100", "--config", str(cfg_file)]
    assert run_json(capsys, *move, "--out", str(tmp_path / "a.csv"))["modes"] == 2
    assert run_json(capsys, *move, "--modes", "1", "--out", str(tmp_path / "b.csv"))["modes"] == 1


def test_demo_replaces_its_folder_as_one_set(tmp_path, capsys, monkeypatch):
    from sloshsim import figures, render

    monkeypatch.setattr(render, "unavailable_reason", lambda: "no OpenGL/EGL rendering available (test)")
    monkeypatch.setattr(
        figures._regimes, "regime_figure", lambda *a, **k: (_ for _ in ()).throw(config.Unavailable("x"))
    )
    folder = tmp_path / "demo"
    folder.mkdir()
    (folder / "slosh.mp4").write_bytes(b"an earlier demo's movie")
    (folder / "notes.txt").write_text("the user's own file")
    code, _, err = run(capsys, "demo", "--duration", "3", "--out", str(folder))
    assert code == 0, err
    first = {f.name: f.read_bytes() for f in folder.iterdir()}
    # The earlier demo's movie, which this one did not make, is gone; the user's file stays.
    assert "slosh.mp4" not in first and first["notes.txt"] == b"the user's own file"
    assert {"summary.json", "time_history.png", "response.png", "trajectory_reference.npz"} <= set(first)
    summary = json.loads(first["summary.json"])
    assert all(Path(p).parent == folder for p in summary["files"].values())

    def fail(*a, **k):
        raise RuntimeError("the response failed (test)")

    monkeypatch.setattr(figures._response, "response_figure", fail)
    with pytest.raises(RuntimeError, match="the response failed"):
        cli.main(["demo", "--duration", "4", "--out", str(folder)])
    # Nothing of the failed run: the folder is the first run's, byte for byte, and no temporaries.
    assert {f.name: f.read_bytes() for f in folder.iterdir()} == first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo"]


def test_plan_without_plot_removes_the_plot_of_the_previous_move(tmp_path, capsys):
    out = tmp_path / "move.csv"
    argv = ["plan", "--distance", "0.2", "--duration", "1.5", "--shaper", "zv", "--rate", "100", "--out", str(out)]
    assert cli.main([*argv, "--plot"]) == 0
    assert (tmp_path / "move.png").is_file()
    assert cli.main(argv) == 0  # another move, no plot: the old plot would show the wrong move
    assert sorted(_files(tmp_path)) == ["move.csv", "move.json"]
    # A PNG of that name that no plan wrote (its JSON does not name it) stays.
    (tmp_path / "move.png").write_bytes(b"the user's own picture")
    assert cli.main(argv) == 0
    assert (tmp_path / "move.png").read_bytes() == b"the user's own picture"
