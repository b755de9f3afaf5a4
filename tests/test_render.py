"""Offscreen rendering: the surface follows the slosh mass, frames are real pictures, movies are complete."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sloshsim import BauerModel, CylindricalTank, Harmonic, reference, render
from sloshsim.render import FrameState, TankScene, View

pytestmark = pytest.mark.render

TANK = CylindricalTank(0.15, 0.3)
MODEL = BauerModel.from_tank(TANK, gamma=0.01)


@pytest.fixture(scope="module")
def egl():
    reason = render.unavailable_reason()
    if reason:
        pytest.skip(reason)


@pytest.fixture(scope="module")
def run():
    """A short planar run with visible sloshing (ν = 0.95, y0/a = 0.01)."""
    return reference.simulate(MODEL, Harmonic.from_ratio(MODEL, 0.95, 0.01), 4.0)


# -- data: the surface shape ------------------------------------------------------------------


def test_drawn_surface_moves_the_liquid_as_the_slosh_mass_does():
    # The surface drawn in tank-frame (X, Y) shifts the liquid's centre of gravity by the
    # slosh mass's moment, ρ ∬ (X, Y) x̄ dA = m_s a (ζ, η): ζ along MuJoCo X, η along Y.
    x, w = np.polynomial.legendre.leggauss(40)
    r, wr = 0.5 * TANK.radius * (x + 1), 0.5 * TANK.radius * w
    th = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    R, TH = np.meshgrid(r, th, indexing="ij")
    W = (wr * r)[:, None] * (2 * np.pi / 64)
    X, Y = R * np.cos(TH), R * np.sin(TH)
    for eta, zeta in [(0.2, 0.0), (0.0, -0.15), (0.1, 0.07)]:
        el = render.surface_elevation(TANK, eta, zeta, X, Y)
        moment = TANK.density * np.array([np.sum(W * X * el), np.sum(W * Y * el)])
        np.testing.assert_allclose(
            moment,
            TANK.slosh_mass(1) * TANK.radius * np.array([zeta, eta]),
            rtol=0,
            atol=1e-13 * TANK.slosh_mass(1) * TANK.radius,
        )  # measured 3e-16
    assert np.all(render.surface_elevation(TANK, 0.0, 0.0, X, Y) == 0.0)


def test_wall_wave_height_is_eq_2_7_of_the_mass_displacement():
    q = 0.2
    wall = render.surface_elevation(TANK, q, 0.0, 0.0, TANK.radius)  # at θ = 0 on the wall
    assert wall == pytest.approx(TANK.displacement_to_wave(q * TANK.radius), rel=1e-12)
    assert wall > 0  # high on the side of the mass
    assert render.surface_elevation(TANK, q, 0.0, 0.0, -TANK.radius) == pytest.approx(-wall)


@pytest.mark.parametrize("theta_s", np.deg2rad([0, 40, 90, 160, 225, 300]))
def test_highest_surface_vertex_is_at_the_mass_azimuth(theta_s, egl):
    with TankScene(TANK, width=32, height=24, parts=("surface",)) as sc:
        s = FrameState(eta=0.2 * np.cos(theta_s), zeta=0.2 * np.sin(theta_s))
        V = sc.surface_vertices(s)
    k = int(np.argmax(V[:, 2]))
    az = np.arctan2(V[k, 0], V[k, 1])  # X = ζ side, Y = η side
    assert np.hypot(V[k, 0], V[k, 1]) == pytest.approx(TANK.radius)
    assert abs(np.angle(np.exp(1j * (az - theta_s)))) <= np.pi / 64 + 1e-9  # one mesh sector


def test_frame_times_give_real_time_or_slow_motion():
    t = render.frame_times(2.0, 4.0, fps=10, speed=1.0)
    assert len(t) == 21 and t[0] == 2.0 and t[-1] == pytest.approx(4.0)
    slow = render.frame_times(2.0, 4.0, fps=10, speed=0.5)  # half speed: twice the frames
    assert len(slow) == 41
    np.testing.assert_allclose(np.diff(slow), 0.05)
    with pytest.raises(ValueError, match="fps"):
        render.frame_times(0, 1, fps=0)
    with pytest.raises(ValueError, match="end"):
        render.frame_times(2, 1, fps=10)


def test_state_at_interpolates_and_refuses_times_outside(run):
    s = render.state_at(run, 1.234)
    assert s.eta == pytest.approx(np.interp(1.234, run.t, run.eta))
    assert s.tank == pytest.approx(Harmonic.from_ratio(MODEL, 0.95, 0.01).displacement(1.234), rel=1e-3)
    with pytest.raises(ValueError, match="time must lie in the run"):
        render.state_at(run, 99.0)


# -- pixels -----------------------------------------------------------------------------------


def test_frame_is_not_blank_and_shows_the_tank(run, egl):
    img = render.render_frame(run, 3.0, tank=TANK, width=160, height=120, overlay=False)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 20  # a picture, not a flat colour
    with TankScene(TANK, width=160, height=120, parts=("floor",)) as sc:
        empty = sc.render(render.state_at(run, 3.0))
    # Tank, liquid and mass change a large part of the picture.
    assert np.mean(np.any(img != empty, axis=-1)) > 0.15
    blue = (img[..., 2].astype(int) - img[..., 0].astype(int)) > 40
    assert blue.mean() > 0.05  # the liquid is there


@pytest.mark.parametrize("theta_s", np.deg2rad([0, 90, 200, 315]))
def test_rendered_surface_is_nearest_to_a_top_camera_on_the_mass_side(theta_s, egl):
    # Depth seen from straight above: the surface's high side is nearest.
    # Top view: MuJoCo X to the right, Y up in the picture.
    with TankScene(TANK, width=96, height=96, parts=("surface",), view=View.top()) as sc:
        s = FrameState(eta=0.25 * np.cos(theta_s), zeta=0.25 * np.sin(theta_s))
        depth = sc.render(s, depth=True)
    hit = depth > 0
    assert hit.mean() > 0.1
    near = hit & (depth <= np.quantile(depth[hit], 0.05))
    rows, cols = np.nonzero(near)
    cy, cx = np.nonzero(hit)
    dx = cols.mean() - cx.mean()
    dy = -(rows.mean() - cy.mean())
    az = np.arctan2(dx, dy)  # angle from Y toward X
    assert abs(np.angle(np.exp(1j * (az - theta_s)))) < np.deg2rad(12)


def _image_azimuth(mask):
    """Azimuth of a mask's centroid about the picture's centre, from up toward right (clockwise on screen)."""
    rows, cols = np.nonzero(mask)
    h, w = mask.shape
    return np.arctan2(cols.mean() - (w - 1) / 2, -(rows.mean() - (h - 1) / 2))


@pytest.mark.parametrize("initial", ["swirl+", "swirl-"])
def test_a_rendered_swirl_turns_the_way_its_label_says(initial, egl):
    # A settled swirl (the free circular orbit at its own rate; a 1e-7 forcing only gives
    # the classifier its period), labelled as the render command and the demo label
    # their movies, drawn from straight above over one period.
    from sloshsim import figures

    model = MODEL.replace(gamma=0.0)
    r = 0.2
    nu = np.sqrt(1 + model.alpha * r * r)
    ex = Harmonic.from_ratio(model, nu, 1e-7)
    sense = 1 if initial == "swirl+" else -1
    traj = reference.simulate(model, ex, 22 * ex.period, initial=[r, 0.0, 0.0, sense * r * nu * model.omega])
    label = figures.summarize(traj)["regime_text"]
    assert label in ("rotary, clockwise seen from above", "rotary, counter-clockwise seen from above")
    times = traj.t[-1] - ex.period * np.linspace(1.0, 0.0, 13)
    mass_az, crest_az = [], []
    with (
        TankScene(TANK, width=96, height=96, parts=("mass",), view=View.top()) as sc,
        TankScene(TANK, width=96, height=96, parts=(), view=View.top()) as empty,
        TankScene(TANK, width=96, height=96, parts=("surface",), view=View.top()) as surf,
    ):
        background = empty.render(FrameState(0.0, 0.0)).astype(int)
        for t in times:
            s = render.state_at(traj, t)
            drawn = np.any(np.abs(sc.render(s).astype(int) - background) > 30, axis=-1)  # the mass
            mass_az.append(_image_azimuth(drawn))
            depth = surf.render(s, depth=True)
            crest_az.append(_image_azimuth(depth <= np.quantile(depth, 0.05)))  # the high side, nearest
            # The picture is the tank seen from above, not mirrored: the mass appears at its
            # azimuth from Y (up) toward X (right), and the surface's high side, under it, is nearest.
            theta_s = np.arctan2(s.zeta, s.eta)
            for az in (mass_az[-1], crest_az[-1]):
                assert abs(np.angle(np.exp(1j * (az - theta_s)))) < np.deg2rad(12)
    for az in (mass_az, crest_az):
        turn = np.diff(np.unwrap(az))
        # Angles from up toward right grow clockwise on the screen: one turn per period.
        assert np.all(np.sign(turn) == np.sign(turn[0]))
        assert abs(np.sum(turn)) == pytest.approx(2 * np.pi, rel=0.05)
        seen = "clockwise" if turn[0] > 0 else "counter-clockwise"
        assert label == f"rotary, {seen} seen from above"
    # The words are on the movie's frames.
    text = render._overlay_text(traj, render.state_at(traj, times[0]), label, None)
    assert f"regime: {label}" in text.splitlines()


def test_tank_moves_with_the_excitation(egl):
    with TankScene(TANK, width=32, height=24) as sc:
        sc.render(FrameState(0.0, 0.0, tank=0.01))
        import mujoco

        gid = mujoco.mj_name2id(sc.model, mujoco.mjtObj.mjOBJ_GEOM, "wall")
        y_plus = sc.data.geom_xpos[gid, 1]
        sc.render(FrameState(0.0, 0.0, tank=-0.02))
        y_minus = sc.data.geom_xpos[gid, 1]
    assert y_plus == pytest.approx(0.01) and y_minus == pytest.approx(-0.02)


def _read_movie(path):
    import imageio.v2 as imageio

    path = Path(path)
    if path.suffix == ".mp4":
        # Decode with the packaged ffmpeg binary ourselves: imageio's ffmpeg reader leaves
        # the subprocess's pipes open when ffmpeg has already exited (a ResourceWarning).
        import imageio_ffmpeg

        info = subprocess.run(
            [
                imageio_ffmpeg.get_ffmpeg_exe(),
                "-v",
                "error",
                "-i",
                str(path),
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgb24",
                "-",
            ],
            capture_output=True,
            check=True,
        )
        meta = imageio_ffmpeg.read_frames(str(path))
        try:
            w, h = next(meta)["size"]
        finally:
            meta.close()
        return np.frombuffer(info.stdout, np.uint8).reshape(-1, h, w, 3)
    with imageio.get_reader(path) as reader:
        return np.stack([frame for frame in reader])


def test_mp4_frame_count_matches(tmp_path, run, egl):
    info = render.write_movie(run, tmp_path / "run.mp4", tank=TANK, fps=10, width=96, height=72, start=1.0, end=3.0)
    assert info.frames == len(render.frame_times(1.0, 3.0, 10)) == 21
    frames = _read_movie(tmp_path / "run.mp4")
    assert frames.shape == (21, 72, 96, 3)
    assert frames.std() > 10
    # The liquid moves: half a forcing period later (0.3 s, 3 frames at 10 fps) the picture differs.
    moved = np.mean(np.any(np.abs(frames[0].astype(int) - frames[3].astype(int)) > 24, axis=-1))
    assert moved > 0.01
    assert not list(tmp_path.glob(".run.*"))  # no temporary file left behind
    # Played at the stored rate, the 2 s of run last 2.1 s of movie (21 frames of 0.1 s): real time.
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(tmp_path / "run.mp4"))
    try:
        meta = next(gen)
    finally:
        gen.close()
    assert meta["fps"] == pytest.approx(10.0)
    assert meta["duration"] == pytest.approx(2.1, abs=0.05)


def test_gif_and_slow_motion(tmp_path, run, egl):
    info = render.write_movie(
        run, tmp_path / "run.gif", tank=TANK, fps=5, width=64, height=48, start=0.0, end=1.0, speed=0.5
    )
    assert info.frames == 11 and info.speed == 0.5
    assert _read_movie(tmp_path / "run.gif").shape[0] == 11


def test_gif_frame_delay_gives_the_stated_speed(tmp_path, run, egl):
    # GIF delays are whole hundredths of a second: 15 fps is stored as 7/100 s per frame (14.29 fps),
    # and the frames are sampled for that rate, so one movie second still shows one simulated second.
    from PIL import Image

    info = render.write_movie(run, tmp_path / "run.gif", tank=TANK, fps=15, width=32, height=24, start=0.0, end=1.0)
    assert info.fps == pytest.approx(100 / 7)
    assert info.frames == len(render.frame_times(0.0, 1.0, 100 / 7)) == 15
    with Image.open(tmp_path / "run.gif") as im:
        assert im.n_frames == 15
        delays = []
        for k in range(im.n_frames):
            im.seek(k)
            delays.append(im.info["duration"])
    assert delays == [70] * 15
    # Each frame advances the run by the 0.07 s it is shown for: real time.
    np.testing.assert_allclose(np.diff(render.frame_times(info.start, 1.0, info.fps, info.speed)), 0.07)


def test_movie_input_errors(tmp_path, run):
    with pytest.raises(ValueError, match=r"\.mp4 or \.gif"):
        render.write_movie(run, tmp_path / "run.avi", tank=TANK)
    with pytest.raises(ValueError, match="fill_height"):
        render.write_movie(run, tmp_path / "run.mp4")
    with pytest.raises(ValueError, match="even"):
        render.write_movie(run, tmp_path / "run.mp4", tank=TANK, width=95, height=72)
    with pytest.raises(ValueError, match="parts"):
        TankScene(TANK, parts=("surface", "foam"))
    with pytest.raises(ValueError, match=r"width must be an integer in \[16, 8192\] \(got 100000\)"):
        TankScene(TANK, width=100000, height=96)


def test_renders_when_mujoco_was_imported_before_egl_was_chosen(tmp_path, egl):
    # A script that imports mujoco first (MUJOCO_GL unset, no display) still renders.
    env = {k: val for k, val in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "PYOPENGL_PLATFORM")}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1])
    code = (
        "import mujoco\n"
        "from sloshsim import CylindricalTank\n"
        "from sloshsim.render import TankScene, FrameState\n"
        "with TankScene(CylindricalTank(0.1, 0.1), width=32, height=24) as s:\n"
        "    img = s.render(FrameState(0.1, 0.0))\n"
        "print(img.std() > 5)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "True"


def test_overlay_states_time_nu_regime_and_slow_motion(run):
    s = render.state_at(run, 1.5)
    text = render._overlay_text(run, s, "rotary", 60.0, 0.25)
    lines = text.splitlines()
    assert lines[0] == "t =   1.50 s  (4x slow motion)"
    assert lines[1] == "nu = 0.950, y0/a = 0.01"
    assert "regime: rotary" in lines and "tank motion (arrow) x60" in lines
    assert render._overlay_text(run, s, None, None, 1.0) == "t =   1.50 s\nnu = 0.950, y0/a = 0.01"


@pytest.mark.parametrize("tank", [TANK, CylindricalTank(0.4, 0.15)], ids=["default", "wide"])
def test_overlay_text_stands_beside_the_tank_not_over_its_lid(run, egl, tank):
    kw = {"tank": tank, "width": 480, "height": 360}
    shown = render.render_frame(run, 3.0, regime="rotary (swirl), steady", **kw)
    bare = render.render_frame(run, 3.0, overlay=False, **kw)
    with TankScene(tank, width=480, height=360, parts=("floor",)) as sc:
        empty = sc.render(render.state_at(run, 3.0))
    text = np.any(shown != bare, axis=-1)  # the text and its box
    drawn = np.any(bare != empty, axis=-1)  # the tank, the liquid, the arrow
    assert text.mean() > 0.02
    assert not (text & drawn).any(), int((text & drawn).sum())


def test_movies_use_the_packaged_ffmpeg_not_the_system_one():
    import imageio_ffmpeg

    if os.environ.get("IMAGEIO_FFMPEG_EXE"):
        pytest.skip("IMAGEIO_FFMPEG_EXE chooses the ffmpeg binary explicitly")
    exe = Path(imageio_ffmpeg.get_ffmpeg_exe()).resolve()
    assert exe.is_relative_to(Path(imageio_ffmpeg.__file__).resolve().parent), exe


def _debian_egl_installed() -> bool:
    import shutil

    if not shutil.which("dpkg"):
        return False
    pkgs = ("libegl1", "libegl-mesa0", "libgl1-mesa-dri")
    return all(subprocess.run(["dpkg", "-s", p], capture_output=True).returncode == 0 for p in pkgs)


@pytest.mark.skipif(not _debian_egl_installed(), reason="the README's EGL packages are not installed here")
def test_rendering_is_available_where_the_readme_packages_are_installed():
    # With the packages the README names (and .ci/run installs), the render tests must run,
    # not skip: a defect of the scene surfaces as an error instead of "no OpenGL".
    assert render.unavailable_reason() is None


# -- the total liquid system: every mode's surface, a pitching tank ---------------------------------


def test_the_surface_of_several_modes_moves_the_liquid_as_their_masses_do():
    # Each mode's shape, scaled by eq. (2.7) of that mode, shifts the liquid's c.g. by its slosh
    # mass's moment: ρ ∬ (X, Y) x̄ dA = Σ_n m_n a (ζ_n, η_n) (ties K_n, J1(ε_n r/a) and m_n together).
    x, w = np.polynomial.legendre.leggauss(80)
    r, wr = 0.5 * TANK.radius * (x + 1), 0.5 * TANK.radius * w
    th = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    R, TH = np.meshgrid(r, th, indexing="ij")
    W = (wr * r)[:, None] * (2 * np.pi / 64)
    X, Y = R * np.sin(TH), R * np.cos(TH)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = rng.normal(scale=0.1, size=(3, 2))
        el = render.surface_elevation(TANK, *q[0], X, Y, higher=[tuple(row) for row in q[1:]])
        moment = TANK.density * np.array([np.sum(W * X * el), np.sum(W * Y * el)])
        want = TANK.radius * np.sum(TANK.slosh_mass(np.arange(1, 4))[:, None] * q[:, ::-1], axis=0)
        np.testing.assert_allclose(moment, want, rtol=0, atol=1e-12 * TANK.liquid_mass * TANK.radius)


def _axis_columns(img):
    """Mean pixel column of the dark tank axis in the upper and the lower half of a side view."""
    dark = np.all(img < 170, axis=-1)  # the axis is grey on a pale sky
    rows, cols = np.nonzero(dark)
    mid = img.shape[0] // 2
    return cols[rows < mid].mean(), cols[rows >= mid].mean()


def test_a_pitched_tank_tilts_its_top_toward_plus_y(egl):
    # Side view across the excitation axis; which screen side is +Y is read off a shifted tank.
    view = View(azimuth=0.0, elevation=0.0)
    with TankScene(TANK, width=160, height=160, view=view, parts=("axis",)) as sc:
        up0, low0 = _axis_columns(sc.render(FrameState(0.0, 0.0)))
        up_s, low_s = _axis_columns(sc.render(FrameState(0.0, 0.0, tank=0.3 * TANK.radius)))
        plus_y = np.sign(low_s - low0)
        assert plus_y != 0 and np.sign(up_s - up0) == plus_y
        up, low = _axis_columns(sc.render(FrameState(0.0, 0.0, pitch=0.3)))
        assert np.sign(up - low) == plus_y  # positive pitch: the top leans toward +Y
        up, low = _axis_columns(sc.render(FrameState(0.0, 0.0, pitch=-0.3)))
        assert np.sign(up - low) == -plus_y


def test_a_pitching_run_of_three_modes_renders(egl, tmp_path):
    from sloshsim import LiquidModel, TankMotion, total

    liquid = LiquidModel.from_tank(TANK, n_modes=3)
    mo = TankMotion(lateral=Harmonic(0.002, 0.9 * liquid.omega), pitch=Harmonic(0.05, 1.8 * liquid.omega))
    run = total.simulate(liquid, mo, 1.5)
    assert render.state_at(run, 1.0).higher and len(render.state_at(run, 1.0).modes) == 3
    img = render.render_frame(run, 1.0, width=96, height=72)  # the liquid model knows its tank
    assert img.shape == (72, 96, 3) and img.std() > 5
    info = render.write_movie(run, tmp_path / "pitch.gif", width=64, height=48, fps=10, start=1.0)
    assert info.frames >= 5 and info.path.stat().st_size > 0


def test_a_rigid_run_is_drawn_in_its_whole_pose(egl):
    # A tank that translates in 3-D and turns about every axis is drawn as its pose says: the
    # scene's tank body is at the pivot's place with the gimbal's rotation, the slosh masses in
    # it (a tank drawn from y and pitch alone would stand still here).
    from sloshsim import LiquidModel, RigidMotion
    from sloshsim.rigid import rotation_matrix

    liquid = LiquidModel.from_tank(TANK, n_modes=1)
    mo = RigidMotion(
        x=Harmonic(0.02, 5.0), z=Harmonic(0.01, 3.0), roll=Harmonic(0.5, 2.0), yaw=Harmonic(0.05, 4.0), pivot=0.1
    )
    run = reference.simulate(liquid, mo, 1.0)
    assert run.moves_in_3d
    state = render.state_at(run, 0.3)
    np.testing.assert_allclose(state.pose, [np.interp(0.3, run.t, run.pose[:, k]) for k in range(6)], rtol=1e-15)
    with TankScene(TANK, width=96, height=72, pivot=mo.pivot) as sc:
        rest = sc.render(FrameState(0.0, 0.0))
        img = sc.render(state)
        body = sc._tank_body
        np.testing.assert_allclose(sc.data.xmat[body].reshape(3, 3), rotation_matrix(*state.pose[3:]), atol=1e-15)
        # The pivot (the hinges' anchor) moved by (x, y, z).
        anchor = sc.model.jnt_pos[sc.model.joint("tank_roll").id]
        pivot = sc.data.xpos[body] + sc.data.xmat[body].reshape(3, 3) @ anchor
        sc.render(FrameState(0.0, 0.0))
        pivot0 = sc.data.xpos[body] + sc.data.xmat[body].reshape(3, 3) @ anchor
        np.testing.assert_allclose(pivot - pivot0, state.pose[:3], atol=1e-15)
    assert img.shape == rest.shape and np.any(img != rest)
    # A run along y that pitches keeps today's fields (no pose).
    assert render.state_at(reference.simulate(liquid, Harmonic(0.001, 5.0), 0.5), 0.2).pose == ()
