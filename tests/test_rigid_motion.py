"""Building a RigidMotion from sampled poses and from a robot's joint log, and its bad input.

The reference motion has a harmonic on every component (pivot amplitudes 3–8 cm,
angles 0.08–0.5 rad, 1.2–3 rad/s), sampled at 100 Hz for 6 s: the ωh = 0.03 of
those samples puts the default smoothing's σ̂ (4th differences, ∝ A (ωh)⁴) near
1e-7 of each amplitude, and each derivative of the spline loses about an order
of magnitude more, which is what was measured (max over 0.5–5.5 s, relative to
the peak: position 1.9e-7, velocity 1.7e-6, acceleration 2.0e-5, Ω 1.5e-6, Ω̇
3.5e-5; over the whole record, where the spline's free ends count, the
acceleration 9e-4).  The tolerances are five times those, and a convergence test
checks that halving the step shrinks the error (so it is the sampling's, not a
mistake's).
"""

from __future__ import annotations

import json
import math
import warnings

import mujoco
import numpy as np
import pytest

from sloshsim import Harmonic, PitchWarning, Prescribed, RigidMotion, Still
from sloshsim._poses import MAX_POSE_PITCH, UNIT_TOL, quaternion_matrices
from sloshsim.analog._config import piecewise_tables
from sloshsim.assets import mjcf_path

KEYS = ("position", "velocity", "acceleration", "omega", "omega_dot")
#: Relative to each quantity's peak, inside 0.5–5.5 s (the module docstring: 5× measured).
INTERIOR = {"position": 1e-6, "velocity": 1e-5, "acceleration": 1e-4, "omega": 1e-5, "omega_dot": 2e-4}


def reference() -> RigidMotion:
    return RigidMotion(
        x=Harmonic(0.05, 2.0),
        y=Harmonic(0.08, 3.0),
        z=Harmonic(0.03, 1.5),
        pitch=Harmonic(0.1, 2.5),
        yaw=Harmonic(0.08, 1.7),
        roll=Harmonic(0.5, 1.2),
        pivot=0.1,
    )


def matrix_quaternions(R: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of rotation matrices, through MuJoCo."""
    out = np.empty((len(R), 4))
    for i, r in enumerate(R):
        mujoco.mju_mat2Quat(out[i], r.ravel())
    return out


def errors(a: RigidMotion, b: RigidMotion, t: np.ndarray) -> dict[str, float]:
    ka, kb = a.body_kinematics(t), b.body_kinematics(t)
    return {k: float(np.abs(ka[k] - kb[k]).max() / np.abs(ka[k]).max()) for k in KEYS}


def sampled(motion: RigidMotion, dt: float, duration: float = 6.0):
    t = np.arange(0.0, duration + 0.5 * dt, dt)
    k = motion.body_kinematics(t)
    return t, k["position"], k["R"]


def test_poses_of_a_known_motion_give_back_its_rates_and_accelerations():
    ref = reference()
    t, p, R = sampled(ref, 0.01)
    q = matrix_quaternions(R)
    fit = RigidMotion.from_poses(t, p, q, pivot=0.1)
    err = errors(ref, fit, np.linspace(0.5, 5.5, 2001))
    assert all(err[k] < INTERIOR[k] for k in KEYS), err
    whole = errors(ref, fit, np.linspace(0.0, 6.0, 2001))
    assert whole["acceleration"] < 5e-3 and whole["omega_dot"] < 5e-3, whole
    # the angles themselves, and at the samples the poses given
    tt = np.linspace(0.5, 5.5, 501)
    for name in ("pitch", "yaw", "roll"):
        exact = getattr(ref, name).displacement(tt)
        assert np.abs(getattr(fit, name).displacement(tt) - exact).max() < 1e-6 * np.abs(exact).max()
    assert np.abs(fit.rotation(t) - R).max() < 1e-6
    assert fit.pivot == 0.1 and fit.moving == ("x", "y", "z", "pitch", "yaw", "roll")


def test_the_error_is_the_sampling_s_halving_the_step_shrinks_it():
    ref = reference()
    coarse = RigidMotion.from_poses(*sampled(ref, 0.02))
    fine = RigidMotion.from_poses(*sampled(ref, 0.01))
    tt = np.linspace(0.5, 5.5, 2001)
    e2, e1 = errors(ref, coarse, tt), errors(ref, fine, tt)
    assert all(e1[k] < 0.5 * e2[k] for k in KEYS), (e2, e1)


def test_a_quaternion_sign_flip_between_samples_is_the_same_rotation():
    ref = reference()
    t, p, R = sampled(ref, 0.01)
    q = matrix_quaternions(R)
    flipped = q.copy()
    flipped[1::2] *= -1.0
    flipped[100:140] *= -1.0
    a = RigidMotion.from_poses(t, p, q)
    b = RigidMotion.from_poses(t, p, flipped)
    tt = np.linspace(0.0, 6.0, 301)
    np.testing.assert_array_equal(a.sample(tt), b.sample(tt))
    np.testing.assert_allclose(quaternion_matrices(q), R, atol=1e-14)


def test_roll_past_half_a_turn_is_unwrapped():
    ref = RigidMotion(roll=Harmonic(4.0, 1.0), pitch=Harmonic(0.05, 2.0))
    t, p, R = sampled(ref, 0.01)
    fit = RigidMotion.from_poses(t, p, R)
    tt = np.linspace(0.5, 5.5, 501)
    # roll passes ±π four times; read in (−π, π] at the first sample (4 rad is read as 4 − 2π),
    # it then continues without a jump: off by that one turn throughout
    off = fit.roll.displacement(tt) - ref.roll.displacement(tt)
    assert np.abs(off + 2.0 * math.pi).max() < 1e-5


def test_noisy_poses_are_smoothed_by_default():
    # 0.1 mm and 0.1 mrad of white noise: the estimated σ (with its margin) leaves about 1.5 %
    # of the peak acceleration (four seeds measured 0.9–1.7 %; the true σ given, 0.3–7.9 %).
    ref = reference()
    t, p, R = sampled(ref, 0.01)
    rng = np.random.default_rng(1)
    p = p + 1e-4 * rng.standard_normal(p.shape)
    rv = 1e-4 * rng.standard_normal((len(t), 3))
    angle = np.linalg.norm(rv, axis=1)
    axis = rv / angle[:, None]
    noise = quaternion_matrices(np.column_stack([np.cos(angle / 2), axis * np.sin(angle / 2)[:, None]]))
    fit = RigidMotion.from_poses(t, p, noise @ R)
    err = errors(ref, fit, np.linspace(0.5, 5.5, 2001))
    assert err["acceleration"] < 0.05 and err["omega_dot"] < 0.05, err
    assert err["position"] < 5e-3, err


def test_each_component_is_a_table_the_compiled_plugin_runs():
    fit = RigidMotion.from_poses(*sampled(reference(), 0.01))
    tt = np.linspace(-1.0, 7.0, 97)
    for name in ("x", "y", "z", "pitch", "yaw", "roll"):
        ex = fit.component(name)
        assert isinstance(ex, Prescribed) and ex.breakpoints == (0.0, 6.0)
        tables = piecewise_tables(ex)
        assert tables is not None
        x, v, a = tables
        assert [x(s) for s in tt] == list(ex.displacement(tt))
        # outside the samples the end pose is held, at rest
        assert x(-1.0) == x(0.0) and x(7.0) == x(6.0) and v(-1.0) == v(7.0) == a(7.0) == 0.0


def test_round_trip_through_json():
    fit = RigidMotion.from_poses(*sampled(reference(), 0.02), pivot=-0.05, max_frequency=3.0)
    back = RigidMotion.from_dict(json.loads(json.dumps(fit.to_dict())))
    assert back is not None
    tt = np.linspace(-0.5, 6.5, 301)
    np.testing.assert_array_equal(back.sample(tt), fit.sample(tt))
    assert back == fit
    assert back.pivot == -0.05 and back.breakpoints == fit.breakpoints and back.max_frequency == 3.0
    plain = RigidMotion.from_dict(reference().to_dict())
    assert plain == reference()
    own = RigidMotion(y=Prescribed(lambda t: 0.0, disp=lambda t: 0.0, vel=lambda t: 0.0))
    assert RigidMotion.from_dict(own.to_dict()) is None


def test_repr_is_a_short_summary():
    fit = RigidMotion.from_poses(*sampled(RigidMotion(y=Harmonic(0.05, 2.0), roll=Harmonic(0.2, 1.0)), 0.01))
    text = repr(fit)
    assert len(text) < 600 and "from poses" in text and "pieces" in text
    assert (
        repr(RigidMotion(y=Harmonic(0.05, 2.0))) == "RigidMotion(y=Harmonic(amplitude=0.05, frequency=2.0), pivot=0.0)"
    )
    assert repr(RigidMotion()) == "RigidMotion(pivot=0.0)"


def test_the_gimbal_singularity_is_refused_by_name():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PitchWarning)
        ref = RigidMotion(pitch=Harmonic(math.radians(88.0), 1.0))
        t, p, R = sampled(ref, 0.01)
        with pytest.raises(ValueError, match=r"pitch \(its middle angle\) reaches 88° at sample 0 .*85°"):
            RigidMotion.from_poses(t, p, R)
        # just inside the limit it is taken, with the small-angle warning
        ok = RigidMotion(pitch=Harmonic(MAX_POSE_PITCH - 1e-3, 1.0))
        t, p, R = sampled(ok, 0.01)
    with pytest.warns(PitchWarning, match="pitch reaches"):
        RigidMotion.from_poses(t, p, R)


# ---------------------------------------------------------------------------------------------
# A robot's joint log

ARM = mjcf_path("arm.xml")


#: The arm's joint log: (base, shoulder, elbow, wrist) = MEAN + AMP sin(W t), rad; the base turns the
#: whole arm about the vertical by up to ±0.5 rad, the three pitch hinges move and tilt the hand.
MEAN = np.array([0.2, 0.6, -1.4, 0.8])
AMP = np.array([0.5, 0.3, 0.4, 0.25])
W = np.array([1.1, 1.3, 2.1, 1.7])


def arm_log(t: np.ndarray) -> np.ndarray:
    """Smooth joint trajectories of the arm (base, shoulder, elbow, wrist), rad."""
    return MEAN + AMP * np.sin(np.outer(t, W))


def fk(model: mujoco.MjModel, q: np.ndarray, site: str) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    ident = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    pos, rot = np.empty((len(q), 3)), np.empty((len(q), 3, 3))
    for i, row in enumerate(q):
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        pos[i], rot[i] = data.site_xpos[ident], data.site_xmat[ident].reshape(3, 3)
    return pos, rot


@pytest.mark.parametrize("turning", [True, False], ids=["base turning", "base still"])
def test_a_joint_log_of_the_arm_follows_mujocos_kinematics_at_and_between_the_samples(turning):
    # 100 Hz of joint trajectories at up to 2.1 rad/s: at the samples and between them the
    # spline of the mount's pose is within 2e-7 m and 2e-7 (rotation matrix entries) of
    # MuJoCo's FK of the exact joint angles (measured, the ends included: 3.2e-8 m and 3.3e-8
    # with the base turning, 2.5e-8 m and 3.3e-8 with it still), and its angular velocity within
    # 1e-5 rad/s of MuJoCo's (mj_objectVelocity).  The roll is the base angle and the pitch the
    # hand's tilt to 2e-7 rad (measured 2.6e-9 and 3.7e-8).
    t = np.arange(0.0, 5.0 + 1e-9, 0.01)
    mean = MEAN if turning else MEAN * [0, 1, 1, 1]
    amp = AMP if turning else AMP * [0, 1, 1, 1]

    def log(tt):
        return mean + amp * np.sin(np.outer(tt, W))

    with pytest.warns(PitchWarning):  # the hand tilts by up to 0.55 rad in the log
        fit = RigidMotion.from_joint_log(ARM, t, log(t), "mount", pivot=-0.03)
    if turning:
        # the base turns the arm about the vertical: the pivot moves in 3-D, the tank rolls about
        # its axis by the base angle and pitches by the hand's tilt; it never yaws
        assert fit.moving == ("x", "y", "z", "pitch", "roll") and isinstance(fit.yaw, Still)
        tt = np.linspace(0.5, 4.5, 401)
        q = log(tt)
        np.testing.assert_allclose(fit.roll.displacement(tt), q[:, 0], atol=2e-7)
        np.testing.assert_allclose(fit.pitch.displacement(tt), -q[:, 1:].sum(axis=1), atol=2e-7)
    else:
        assert fit.moving == ("y", "z", "pitch")
    assert fit.pivot == -0.03
    model = mujoco.MjModel.from_xml_path(str(ARM))
    for tt in (t, np.linspace(0.5, 4.5, 1601), np.linspace(0.0, 5.0, 2001)):
        pos, rot = fk(model, log(tt), "mount")
        k = fit.body_kinematics(tt)
        assert np.abs(k["position"] - pos).max() < 2e-7
        assert np.abs(k["R"] - rot).max() < 2e-7
    tt = np.linspace(0.5, 4.5, 81)
    data = mujoco.MjData(model)
    mount = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "mount")
    omega = fit.body_kinematics(tt)["omega"]
    for i, (q, dq) in enumerate(zip(log(tt), amp * W * np.cos(np.outer(tt, W)))):
        data.qpos[:], data.qvel[:] = q, dq
        mujoco.mj_forward(model, data)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, mount, vel, 1)
        assert np.abs(omega[i] - vel[:3]).max() < 1e-5


def test_a_body_with_an_offset_is_the_site_at_that_offset():
    t = np.arange(0.0, 2.0 + 1e-9, 0.01)
    q = arm_log(t)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PitchWarning)
        site = RigidMotion.from_joint_log(ARM, t, q, "mount")
        body = RigidMotion.from_joint_log(ARM, t, q, "tool", offset_pos=(0.0, 0.03, 0.016), offset_quat=(1, 0, 0, 0))
        turned = RigidMotion.from_joint_log(ARM, t, q, "body:tool", offset_quat=(math.cos(0.1), 0, 0, math.sin(0.1)))
    tt = np.linspace(0.0, 2.0, 201)
    np.testing.assert_allclose(body.sample(tt), site.sample(tt), atol=1e-9)
    # an offset turned 0.2 rad about the frame's z axis: R = R_mount R_Z(0.2) (to the spline's 1e-6)
    c, s = math.cos(0.2), math.sin(0.2)
    np.testing.assert_allclose(
        turned.rotation(tt), site.rotation(tt) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), atol=1e-6
    )


URDF = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="upper"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="hand"><inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="upper"/><child link="hand"/><origin xyz="0.4 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
</robot>
"""


def test_a_urdf_loads_and_its_link_carries_the_tank(tmp_path):
    path = tmp_path / "two_link.urdf"
    path.write_text(URDF)
    t = np.arange(0.0, 3.0 + 1e-9, 0.01)
    q = np.column_stack([0.8 * np.sin(1.1 * t), 0.1 * np.sin(1.9 * t)])
    fit = RigidMotion.from_joint_log(path, t, q, "hand")
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    hand = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "hand")
    tt = np.linspace(0.5, 2.5, 41)
    k = fit.body_kinematics(tt)
    for i, s in enumerate(tt):
        data.qpos[:] = [0.8 * math.sin(1.1 * s), 0.1 * math.sin(1.9 * s)]
        mujoco.mj_kinematics(model, data)
        assert np.abs(k["position"][i] - data.xpos[hand]).max() < 1e-6
        assert np.abs(k["R"][i] - data.xmat[hand].reshape(3, 3)).max() < 1e-6
    # the base joint turns about the vertical: that is the tank's roll
    np.testing.assert_allclose(fit.roll.displacement(tt), 0.8 * np.sin(1.1 * tt), atol=1e-6)


# ---------------------------------------------------------------------------------------------
# Bad input: one line naming the parameter, the value and the valid range


def _poses(n: int = 20):
    t = np.linspace(0.0, 1.0, n)
    p = np.zeros((n, 3))
    q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    return t, p, q


def _bad_poses():
    t, p, q = _poses()
    off = q.copy()
    off[3] *= 1.0 + 3 * UNIT_TOL
    back = t.copy()
    back[5] = back[4]
    nan_p = p.copy()
    nan_p[2, 1] = np.nan
    nan_t = t.copy()
    nan_t[7] = np.nan
    mirror = np.tile(np.diag([1.0, 1.0, -1.0]), (len(t), 1, 1))
    skew = np.tile(np.eye(3), (len(t), 1, 1))
    skew[4, 0, 1] = 0.01
    jump = np.tile([1.0, 0.0, 0.0, 0.0], (len(t), 1))
    jump[10:] = [math.cos(1.0), 0.0, 0.0, math.sin(1.0)]  # roll jumps by 2 rad
    return [
        (
            (t, p, off),
            {},
            r"orientations must be unit quaternions, \|q\| within 1e-05 of 1 \(got \|q\| = 1.00003 at sample 3\)",
        ),
        ((back, p, q), {}, r"times must be strictly increasing \(got 0.21\d* then 0.21\d* s at samples 4 and 5\)"),
        ((t[:5], p[:5], q[:5]), {}, r"times must have at least 6 samples, for a quintic spline \(got 5\)"),
        (
            (t, p[:, :2], q),
            {},
            r"positions must be pivot positions \(n, 3\), m, one per time \(n = 20; got shape \(20, 2\)\)",
        ),
        ((t, p, q[:-1]), {}, r"orientations must be unit quaternions \(n, 4\) .* \(n = 20; got shape \(19, 4\)\)"),
        ((t, p, q[:, :3]), {}, r"orientations must be .*got shape \(20, 3\)"),
        ((t, nan_p, q), {}, r"positions must be finite \(got nan at index \(2, 1\)\)"),
        ((nan_t, p, q), {}, r"times must be finite, in s \(got nan at sample 7\)"),
        (
            (t, p, mirror),
            {},
            r"orientations must be rotation matrices, det R = \+1 \(got -1 at sample 0: a reflection\)",
        ),
        (
            (t, p, skew),
            {},
            r"orientations must be rotation matrices, RᵀR within 1e-05 of I \(got an entry 0.01 off at sample 4\)",
        ),
        ((t, p, jump), {}, r"the roll changes by 2 rad between samples 9 and 10 .* at most 1.571 rad"),
        ((t.reshape(4, 5), p, q), {}, r"times must be a 1-D array .*got shape \(4, 5\)"),
        ((["a"] * 20, p, q), {}, r"times must be a 1-D array of strictly increasing times in s \(got \['a'"),
        (
            (t, p, q),
            {"smoothing": 1e-3},
            r"smoothing must be None \(estimated\), 0 \(interpolate\) or a pair .*got 0.001",
        ),
        (
            (t, p, q),
            {"smoothing": (1e-3, -1.0)},
            r"smoothing\[1\] \(angle σ, rad\) must be a finite number >= 0 \(got -1.0\)",
        ),
        ((t, p, q), {"pivot": 2e4}, r"pivot must be a finite number in \[-10000, 10000\] \(got 20000.0\)"),
    ]


@pytest.mark.parametrize(("args", "kw", "message"), _bad_poses())
def test_bad_poses_are_refused_in_one_line(args, kw, message):
    with pytest.raises(ValueError, match=message) as info:
        RigidMotion.from_poses(*args, **kw)
    assert "\n" not in str(info.value)


def test_a_quaternion_just_within_the_tolerance_is_taken():
    t, p, q = _poses()
    q[3] *= 1.0 + 0.9 * UNIT_TOL
    fit = RigidMotion.from_poses(t, p, q)
    assert np.abs(fit.rotation(t) - np.eye(3)).max() < 1e-12


def _bad_logs(tmp_path):
    t = np.linspace(0.0, 1.0, 20)
    q = arm_log(t)
    text = tmp_path / "notes.xml"
    text.write_text("<scene><thing/></scene>")
    garbage = tmp_path / "robot.urdf"
    garbage.write_text("this is not xml")
    return [
        ((ARM, t, q[:, :2], "mount"), {}, r"q must be a joint log \(n, nq\) = \(20, 4\): .*\(got shape \(20, 2\)\)"),
        ((ARM, t, q[:-1], "mount"), {}, r"q must be a joint log \(n, nq\) = \(20, 4\).*\(got shape \(19, 4\)\)"),
        (
            (ARM, t, q, "cup"),
            {},
            r"body_or_site must name a body or a site of the robot \(got 'cup'; bodies: world, turret, upper_arm, "
            r"forearm, hand, tool; sites: ft, mount\)$",
        ),
        (
            (text, t, q, "mount"),
            {},
            r"robot must be an MJCF \(<mujoco>\) or URDF \(<robot>\) file \(got '.*notes.xml', whose root is <scene>\)",
        ),
        (
            (garbage, t, q, "mount"),
            {},
            r"robot must be an MJCF \(<mujoco>\) or URDF \(<robot>\) file \(got '.*robot.urdf': not XML",
        ),
        (
            (tmp_path / "missing.xml", t, q, "mount"),
            {},
            r"robot must be the path of an MJCF or URDF file \(got '.*missing.xml': no such file\)",
        ),
        (
            (42, t, q, "mount"),
            {},
            r"robot must be an MjModel, an MjSpec or the path of an MJCF or URDF file \(got int 42\)",
        ),
        ((ARM, t, q, "mount"), {"offset_quat": (1.0, 0.1, 0.0, 0.0)}, r"offset_quat must be a unit quaternion \(4,\)"),
        (
            (ARM, t, q, "mount"),
            {"offset_pos": (0.0, 0.1)},
            r"offset_pos must be a finite position \(3,\) in the frame, m \(got \(0.0, 0.1\)\)",
        ),
    ]


def test_bad_joint_logs_are_refused_in_one_line(tmp_path):
    nan_q = arm_log(np.linspace(0.0, 1.0, 20))
    nan_q[4, 2] = np.nan
    cases = _bad_logs(tmp_path) + [
        ((ARM, np.linspace(0.0, 1.0, 20), nan_q, "mount"), {}, r"q must be finite \(got nan at index \(4, 2\)\)")
    ]
    for args, kw, message in cases:
        with pytest.raises(ValueError, match=message) as info:
            RigidMotion.from_joint_log(*args, **kw)
        assert "\n" not in str(info.value), str(info.value)


def test_a_robot_may_be_an_mjmodel_or_a_spec():
    # the arm held straight out: the mount stands at (0, 0.40 + 0.35 + 0.04 + 0.03, 0.55 + 0.016),
    # upright; a component that stays at 0 is Still, one that stays elsewhere holds its value
    t = np.linspace(0.0, 1.0, 40)
    q = np.zeros((40, 4))
    for robot in (mujoco.MjModel.from_xml_path(str(ARM)), mujoco.MjSpec.from_file(str(ARM))):
        fit = RigidMotion.from_joint_log(robot, t, q, "mount")
        assert fit.moving == ("y", "z") and isinstance(fit.x, Still) and isinstance(fit.roll, Still)
        np.testing.assert_allclose(fit.y.displacement([-1.0, 0.3, 2.0]), 0.82, atol=1e-12)
        np.testing.assert_allclose(fit.z.displacement([0.0, 0.7]), 0.566, atol=1e-12)
        np.testing.assert_allclose(fit.z.acceleration([0.0, 0.7]), 0.0, atol=1e-9)


def test_a_urdf_link_on_a_fixed_joint_needs_fusestatic_off(tmp_path):
    # MuJoCo merges a URDF's fixed-jointed links into their parent: the error says how to keep them
    cup = (
        '<link name="cup"><inertial><mass value="0.1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" '
        'ixz="0" iyz="0"/></inertial></link><joint name="f" type="fixed"><parent link="hand"/>'
        '<child link="cup"/><origin xyz="0.1 0 0"/></joint></robot>'
    )
    fused, kept = tmp_path / "fused.urdf", tmp_path / "kept.urdf"
    fused.write_text(URDF.replace("</robot>", cup))
    kept.write_text(
        URDF.replace("</robot>", cup).replace(
            '<robot name="two_link">', '<robot name="two_link"><mujoco><compiler fusestatic="false"/></mujoco>'
        )
    )
    t = np.arange(0.0, 1.0 + 1e-9, 0.01)
    q = np.column_stack([0.5 * np.sin(2.0 * t), 0.05 * np.sin(3.0 * t)])
    with pytest.raises(ValueError, match=r"got 'cup'; bodies: world, upper, hand; .*fusestatic=\"false\""):
        RigidMotion.from_joint_log(fused, t, q, "cup")
    a = RigidMotion.from_joint_log(kept, t, q, "cup")
    b = RigidMotion.from_joint_log(fused, t, q, "hand", offset_pos=(0.1, 0.0, 0.0))
    tt = np.linspace(0.0, 1.0, 51)
    np.testing.assert_allclose(a.sample(tt), b.sample(tt), atol=1e-9)


def test_the_compiled_plugin_runs_a_pose_spline_as_the_python_callback_and_the_reference_do():
    # y and pitch from poses (a TankMotion of two splines): the plugin evaluates the tables in C;
    # measured 2e-14 from the Python callback and 2.6e-8 from the reference engine (peak 4.7)
    import sloshsim
    from sloshsim import analog
    from sloshsim.analog import _native

    if not _native.available():
        pytest.skip(_native.reason())
    model = sloshsim.BauerModel.from_tank(sloshsim.CylindricalTank(radius=0.15, fill_height=0.3), gamma=0.01)
    w = 0.9 * model.omega
    truth = RigidMotion(y=Harmonic(0.004, w), pitch=Harmonic(0.02, w))
    t = np.arange(0.0, 3.0 + 1e-9, 0.005)
    k = truth.body_kinematics(t)
    motion = RigidMotion.from_poses(t, k["position"], k["R"], max_frequency=w).as_tank_motion()
    assert motion is not None
    te = np.linspace(0.0, 2.0, 201)
    compiled = analog.simulate(model, motion, 2.0, t_eval=te, callback="compiled", initial="rest")
    python = analog.simulate(model, motion, 2.0, t_eval=te, callback="python", initial="rest")
    ref = sloshsim.reference.simulate(model, motion, 2.0, t_eval=te, initial="rest")
    scale = np.abs(ref.state).max()
    assert np.abs(compiled.state - python.state).max() < 1e-10 * scale
    assert np.abs(compiled.state - ref.state).max() < 1e-6 * scale


def test_from_dict_refuses_another_type_and_unknown_keys():
    m = RigidMotion(x=Harmonic(0.01, 2.0), roll=Harmonic(0.1, 1.0))
    assert RigidMotion.from_dict(m.to_dict()) == m
    with pytest.raises(ValueError, match="must have type 'RigidMotion' \\(got 'TankMotion'\\)"):
        RigidMotion.from_dict({"type": "TankMotion", "lateral": {"type": "Still"}})
    with pytest.raises(ValueError, match="got also lateral"):
        RigidMotion.from_dict({**m.to_dict(), "lateral": {"type": "Still"}})
