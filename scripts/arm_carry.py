"""A robot arm carries a glass of water: the liquid's force and moment at the wrist, during and after the move.

    python scripts/arm_carry.py                     # plot + JSON into ./arm-carry/
    python scripts/arm_carry.py --render            # and a movie, arm-carry/arm_carry.mp4
    python scripts/arm_carry.py --distance 0.4 --move-time 0.6 --modes 2
    python scripts/arm_carry.py --plan              # also along the planned path: with and without
    python scripts/arm_carry.py --turn 60 --lift 0.1  # out, 60° round the vertical and 0.1 m up

The arm of ``mjcf/arm.xml`` (a base hinge about the vertical, then three hinges in
the vertical plane of the reach) carries a cylindrical glass (radius 5 cm, 10 cm
of water by default) on its tool flange, behind a wrist force/torque sensor.  The
glass is sloshsim's total liquid system (``LiquidModel``: the slosh modes, the
nonsloshing mass with its inertia, the sphere) riding on the arm
(``analog.build_many``, free mode).  A computed-torque controller on the four
joints makes the glass follow a minimum-jerk rest-to-rest move of ``--distance``
m outward along the arm's reach in ``--move-time`` s, upright, while the base
turns by ``--turn`` degrees (the glass turns with it about its own axis) and the
glass rises by ``--lift`` m, each on the same minimum-jerk timing; then it holds
the glass still while the liquid sloshes on.

The arm's joint log is recorded (``arm_log.npz``, with the wrist sensor, the
payload's momentum and the glass's pose) and the same liquid is run in the
reference engine under it (``RigidMotion.from_joint_log``) and along the planned
path: the ride against the reference, agreeing to the spline of the log (60°, 0.1 m:
1.4e-6 of the peak slosh), and the planned path's difference, the arm's tracking.
A sloshsim whose reference engine does not take a RigidMotion says so instead.

Printed and plotted: the glass's path, the wrist sensor's force and moment (the
flange, glass and liquid), the liquid's own force (the glass's y, x and up) and
moment (pitch, yaw, roll) on the glass (sloshsim's sensors at the liquid's c.g.),
the slosh of each mode, and the residual sloshing after the move as a wall wave
height.  What a naive "rigid payload" model would predict
(the liquid frozen: m a and no slosh) is shown beside it: the difference is the
sloshing.

With ``--plan`` the glass is carried twice, along the minimum-jerk path and along
the move ``sloshsim.plan.rest_to_rest`` plans for this glass's liquid (every mode,
the same distance and duration, on the nonlinear model); the plot and the JSON
compare the wrist force and torque and the waves of both.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import sloshsim  # noqa: E402
from sloshsim import analog, assets  # noqa: E402
from sloshsim._io import atomic_path  # noqa: E402

# Geometry of mjcf/arm.xml (its comment), m.  The three pitch hinges move the hand in the turret's
# vertical plane; a point of that plane is (R, Z): R along the turret's Y (the world's Y with the
# base at 0), Z up.
JOINTS = ("base", "shoulder", "elbow", "wrist")
SHOULDER = np.array([0.0, 0.55])  # (R, Z) of the shoulder hinge, on the base axis
L1, L2 = 0.40, 0.35  # upper arm, forearm
MOUNT = np.array([0.07, 0.016])  # the tank mount from the wrist hinge, hand upright
START = np.array([0.22, 0.45])  # the glass's bottom centre at the start, (R, Z); the base at 0

# The columns of the observed rows (``observe`` in ``run``).
OBS_FORCE, OBS_TORQUE, OBS_POS = slice(0, 3), slice(3, 6), slice(6, 9)  # payload on the hand, world axes
OBS_FORCE_TOOL, OBS_TORQUE_TOOL = slice(9, 12), slice(12, 15)  # the same in the tool's (glass's) axes
OBS_AXIS, OBS_Q, OBS_MOMENTUM = slice(15, 18), slice(18, 22), slice(22, 25)  # tank axis, joints, p of payload


def min_jerk(t, T, D):
    """(s, ṡ, s̈) of the minimum-jerk rest-to-rest move over D in T (held outside [0, T])."""
    tau = np.clip(np.asarray(t, float) / T, 0.0, 1.0)
    inside = (np.asarray(t) > 0) & (np.asarray(t) < T)
    s = D * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    ds = np.where(inside, D / T * (30 * tau**2 - 60 * tau**3 + 30 * tau**4), 0.0)
    dds = np.where(inside, D / T**2 * (60 * tau - 180 * tau**2 + 120 * tau**3), 0.0)
    return s, ds, dds


def ik(p, turn=0.0):
    """Joint angles (base, shoulder, elbow, wrist) that put the mount at p = (R, Z), hand upright.

    ``turn``: the base angle, rad (about +Z, counter-clockwise seen from above); the turret's plane
    then points along (−sin turn, cos turn, 0), and the glass is turned by it about its axis.
    """
    w = np.asarray(p, float) - MOUNT - SHOULDER
    d2 = w @ w
    c2 = (d2 - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    if not -1.0 < c2 < 1.0:
        raise ValueError(
            f"the glass's path must stay within the arm's reach (got a point {np.hypot(*w):.3f} m "
            f"from the shoulder; the arm reaches {abs(L1 - L2):.2f} to {L1 + L2:.2f} m)"
        )
    q2 = -math.acos(c2)  # elbow up
    q1 = math.atan2(w[1], w[0]) - math.atan2(L2 * math.sin(q2), L1 + L2 * math.cos(q2))
    return np.array([float(turn), q1, q2, -(q1 + q2)])


def profile(args, t):
    """(s, ṡ, s̈) of the glass's move along R, t s after its start: the planned path (--plan) or minimum jerk."""
    path = getattr(args, "path", None)
    if path is None:
        return min_jerk(t, args.move_time, args.distance)
    return path.displacement(t), path.velocity(t), path.acceleration(t)


def glass_path(args, t):
    """The glass's planned (turn, R, Z) t s after the move's start, with rates and accelerations.

    Each is a minimum-jerk move over --move-time (R the planned path with --plan): the base turns
    by --turn degrees, R grows by --distance, Z by --lift.  Returns three (3, ...) arrays.
    """
    r, dr, ddr = profile(args, t)
    s, ds, dds = min_jerk(t, args.move_time, 1.0)
    turn, lift = math.radians(getattr(args, "turn", 0.0)), getattr(args, "lift", 0.0)
    x = np.array([turn * s, START[0] + r, START[1] + lift * s])
    v = np.array([turn * ds, dr, lift * ds])
    a = np.array([turn * dds, ddr, lift * dds])
    return x, v, a


def glass_acceleration(args, t):
    """The mount's planned acceleration (n, 3) in the glass's own axes (its X, Y, Z; gravity excluded).

    The glass turns with the base (θ) about its vertical axis; with the radius R along its Y,
    a = (R̈ − R θ̇²) ŷ − (2 Ṙ θ̇ + R θ̈) x̂ + Z̈ ẑ (x̂ = R_Z(θ) X is −∂ŷ/∂θ).
    """
    (th, r, _), (dth, dr, _), (ddth, ddr, ddz) = glass_path(args, np.asarray(t, float))
    return np.column_stack([-(2 * dr * dth + r * ddth), ddr - r * dth**2, ddz])


def joint_plan(t, args, start_time, h=1e-5):
    """Planned joint angles, rates and accelerations at time t (the path's IK, differentiated)."""

    def q_at(tt):
        (th, r, z), _, _ = glass_path(args, tt - start_time)
        return ik((float(r), float(z)), float(th))

    q0, qp, qm = q_at(t), q_at(t + h), q_at(t - h)
    return q0, (qp - qm) / (2 * h), (qp - 2 * q0 + qm) / (h * h)


def build(args):
    tank = sloshsim.CylindricalTank(radius=args.radius, fill_height=args.fill_height)
    liquid = sloshsim.LiquidModel.from_tank(
        tank, n_modes=args.modes, gamma=args.gamma, sphere_damping=args.sphere_damping
    )
    mount = analog.Mount(liquid, "glass_", target="mount", tank=tank, tank_mass=args.glass_mass)
    sim = analog.build_many([mount], vehicle=assets.mjcf_path("arm.xml"))
    return tank, liquid, sim


def controller_for(sim, args):
    m = sim.model
    dofs = [int(m.joint(n).dofadr[0]) for n in JOINTS]
    qadr = [int(m.joint(n).qposadr[0]) for n in JOINTS]
    acts = [int(m.actuator(n).id) for n in JOINTS]
    wc = args.bandwidth
    kp, kd = wc * wc, 2.0 * wc
    M = np.zeros((m.nv, m.nv))

    def control(model, data):
        # Computed torque on the arm's own dynamics (MuJoCo's mass matrix and bias forces,
        # which carry the liquid's weight but know nothing of its sloshing: that stays a
        # disturbance, as on a real arm).
        mujoco.mj_forward(model, data)
        qd, vd, ad = joint_plan(data.time, args, args.wait)
        e = qd - data.qpos[qadr]
        de = vd - data.qvel[dofs]
        mujoco.mj_fullM(model, data, M)
        Maa = M[np.ix_(dofs, dofs)]
        data.ctrl[acts] = Maa @ (ad + kp * e + kd * de) + data.qfrc_bias[dofs]

    def start_state(model, data):
        data.qpos[qadr] = ik(START)
        data.qvel[dofs] = 0.0
        control(model, data)  # holding still from the first sample on

    return control, start_state


def run(args):
    tank, liquid, sim = build(args)
    m = sim.model
    control, start_state = controller_for(sim, args)
    fs = m.sensor("wrist_force").adr[0]
    ts = m.sensor("wrist_torque").adr[0]
    tool = m.body("tool").id
    tank_body = m.body("glass_tank").id
    qadr = [int(m.joint(n).qposadr[0]) for n in JOINTS]
    carried = float(m.body_subtreemass[tool])

    def observe(model, data):
        # The wrist sensor reads what the hand exerts on the tool (tool frame): negate for
        # the payload's force and moment on the hand, in world axes and in the tool's.  Also
        # the tank's axis (its tilt), the joint log, and the linear momentum of everything the
        # sensor carries (the flange, the glass, the liquid: the tool's subtree).
        R = data.xmat[tool].reshape(3, 3)
        f, tq = -data.sensordata[fs : fs + 3], -data.sensordata[ts : ts + 3]
        mujoco.mj_subtreeVel(model, data)
        return np.concatenate(
            [
                R @ f,
                R @ tq,
                data.xpos[tank_body],
                f,
                tq,
                data.xmat[tank_body].reshape(3, 3)[:, 2],
                data.qpos[qadr],
                carried * data.subtree_linvel[tool],
            ]
        )

    duration = args.wait + args.move_time + args.settle
    fastest = max(mo.omega for mo in liquid.modes)
    n = int(math.ceil(duration * fastest / (2 * math.pi) * 40)) + 1
    t_eval = np.linspace(0.0, duration, n)
    t0 = time.perf_counter()
    # The liquid at rest, the arm at the start point's joint angles.
    out = sim.run_all(duration, t_eval=t_eval, initial="rest", controller=control, observe=observe, prepare=start_state)
    wall = time.perf_counter() - t0
    traj = out["glass_"]
    return tank, liquid, sim, traj, sim.observed, wall


def summarize(args, tank, liquid, traj, observed, wall):
    t = traj.t
    moving = (t >= args.wait) & (t <= args.wait + args.move_time)
    after = t > args.wait + args.move_time + 0.2
    wave = np.array([float(tank.displacement_to_wave(tank.radius * r)) for r in traj.r])
    pos = observed[:, OBS_POS]
    q = observed[:, OBS_Q]
    rigid = liquid.mass + args.glass_mass
    acc = glass_acceleration(args, t - args.wait)
    horizontal = np.hypot(acc[:, 0], acc[:, 1])
    wrist = observed[:, OBS_FORCE]
    wrist_h = np.hypot(wrist[:, 0], wrist[:, 1])
    tilt = np.arccos(np.clip(observed[:, OBS_AXIS][:, 2], -1.0, 1.0))
    # the liquid's force without its weight (up), its moment, in the glass's axes (y, x, up)
    dynamic = traj.force + np.array([0.0, 0.0, liquid.mass * 9.81])
    summary = {
        "glass": {
            "radius_m": tank.radius,
            "fill_height_m": tank.fill_height,
            "liquid_kg": tank.liquid_mass,
            "modes": liquid.n_modes,
            "first_mode_Hz": float(tank.frequency_hz(1)),
        },
        "move": {
            "distance_m": args.distance,
            "turn_deg": args.turn,
            "lift_m": args.lift,
            "time_s": args.move_time,
            "peak_acceleration_m_s2": float(np.max(np.linalg.norm(acc, axis=1))),
            "travelled_m": float(np.hypot(*pos[-1, :2]) - np.hypot(*pos[0, :2])),
            "turned_deg": float(math.degrees(q[-1, 0] - q[0, 0])),
            "lifted_m": float(pos[-1, 2] - pos[0, 2]),
            "straight_line_m": float(np.linalg.norm(pos[-1] - pos[0])),
            "max_tilt_mrad": float(np.max(tilt) * 1000.0),
        },
        "during_move": {
            "peak_liquid_force_N": float(np.max(np.abs(traj.force[moving, 0]))),
            "peak_liquid_force_yxup_N": [float(np.max(np.abs(dynamic[moving, k]))) for k in range(3)],
            "peak_liquid_pitch_moment_Nm": float(np.max(np.abs(traj.moment[moving, 0]))),
            "peak_liquid_moment_pitch_yaw_roll_Nm": [float(np.max(np.abs(traj.moment[moving, k]))) for k in range(3)],
            "peak_wrist_force_lateral_N": float(np.max(np.abs(wrist[moving, 1]))),
            "peak_wrist_force_horizontal_N": float(np.max(wrist_h[moving])),
            "peak_rigid_payload_force_N": float(np.max(rigid * horizontal[moving])),
            "peak_wave_height_m": float(np.max(np.abs(wave[moving]))),
        },
        "after_move": {
            "residual_wave_height_m": float(np.max(np.abs(wave[after]))) if after.any() else None,
            "residual_liquid_force_N": float(np.max(np.abs(traj.force[after, 0]))) if after.any() else None,
            "residual_wrist_force_lateral_N": float(np.max(np.abs(wrist[after, 1]))) if after.any() else None,
            "residual_wrist_force_horizontal_N": float(np.max(wrist_h[after])) if after.any() else None,
        },
        "simulation": {"engine": traj.engine, "samples": len(t), "wall_time_s": wall},
    }
    return summary


def plot(args, tank, liquid, traj, observed, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = traj.t
    fig, ax = plt.subplots(5, 1, sharex=True, figsize=(8.5, 11), constrained_layout=True)
    acc = glass_acceleration(args, t - args.wait)
    rigid = liquid.mass + args.glass_mass
    for a in ax:
        a.axvspan(args.wait, args.wait + args.move_time, color="0.92", zorder=0)
    pos = observed[:, OBS_POS] - observed[0, OBS_POS]
    for k, name in enumerate("xyz"):
        ax[0].plot(t, pos[:, k], lw=1.2, label=f"glass {name}")
    ax[0].set_ylabel("glass position\n(from the start), m")
    ax[0].legend(fontsize=8, loc="upper left")
    if args.turn:
        turn = ax[0].twinx()
        turn.plot(t, np.degrees(observed[:, OBS_Q][:, 0]), color="k", lw=0.9, ls=":")
        turn.set_ylabel("base turn, ° (dotted)")
    moved = f"{args.distance} m out"
    if args.turn:
        moved += f", {args.turn:g}° round"
    if args.lift:
        moved += f", {args.lift} m up"
    ax[0].set_title(
        f"a {tank.radius * 100:.0f} cm glass, {tank.fill_height * 100:.0f} cm of water, carried "
        f"{moved} in {args.move_time} s ({liquid.n_modes} slosh modes)"
    )
    # Forces in the glass's own axes (it turns with the base): its y (the reach), x, up.
    wrist = observed[:, OBS_FORCE_TOOL]
    for k, (col, name, color) in enumerate(((1, "y", "C0"), (0, "x", "C1"))):
        ax[1].plot(t, wrist[:, col], color=color, lw=1.2, label=f"wrist sensor {name} (flange, glass, liquid)")
        ax[1].plot(t, traj.force[:, k], color=color, lw=0.9, alpha=0.6, label=f"liquid on the glass {name}")
        ax[1].plot(t, -rigid * acc[:, col], color=color, ls="--", lw=0.8, label=f"rigid payload {name} (no slosh)")
    ax[1].set_ylabel("horizontal force, N\n(glass axes)")
    ax[1].legend(fontsize=7, loc="upper right", ncol=2)
    carried = wrist[0, 2]
    ax[2].plot(t, wrist[:, 2] - carried, lw=1.2, label="wrist sensor, less its reading at rest")
    ax[2].plot(t, traj.force[:, 2] + liquid.mass * 9.81, lw=1.2, label="liquid on the glass, less its weight")
    ax[2].plot(t, -rigid * acc[:, 2], "k--", lw=0.8, label="rigid payload (no slosh)")
    ax[2].set_ylabel("vertical force, N")
    ax[2].legend(fontsize=7, loc="upper right")
    ax[3].plot(t, -observed[:, OBS_TORQUE_TOOL][:, 0], lw=1.2, label="wrist sensor pitch, at the flange")
    for k, name in enumerate(("pitch", "yaw", "roll")):
        ax[3].plot(t, traj.moment[:, k], lw=1.0, label=f"liquid {name}, about the pivot")
    ax[3].set_ylabel("moment, N m\n(pitch tilts the top toward +y)")
    ax[3].legend(fontsize=7, loc="upper right", ncol=2)
    for n in range(liquid.n_modes):
        ax[4].plot(t, traj.modes[:, n, 0], lw=1.0, label=f"mode {n + 1} η")
    if args.turn:
        ax[4].plot(t, traj.modes[:, 0, 1], lw=1.0, ls="--", label="mode 1 ζ")
    ax[4].set_ylabel("slosh η_n = y_n / a")
    ax[4].set_xlabel("time, s (grey: the move)")
    ax[4].legend(fontsize=8, loc="upper right")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def save_arm_log(path, sim, traj, observed):
    """The arm's record of the run: its joint log and wrist sensor, the payload's momentum, the glass's pose.

    The wrist sensor at a sample reads the state with the torques of the step just taken (the
    controller holds them over each step, so the payload's acceleration jumps at every step):
    the momentum's differenced rate, the mean of both sides of those jumps, differs from it by
    a term first order in the step (0.55 % of the dynamic force at the default step;
    tests/test_arm_carry.py).
    """
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(
                fh,
                t=traj.t,
                joints=np.array(JOINTS),
                q=observed[:, OBS_Q],
                wrist_force=observed[:, OBS_FORCE],
                wrist_torque=observed[:, OBS_TORQUE],
                payload_momentum=observed[:, OBS_MOMENTUM],
                payload_mass=float(sim.model.body_subtreemass[sim.model.body("tool").id]),
                glass_position=observed[:, OBS_POS],
                glass_axis=observed[:, OBS_AXIS],
            )


def reference_check(args, liquid, tank, traj, observed):
    """The same liquid in the reference engine under the arm's logged motion (its joint log).

    The joint log goes through ``RigidMotion.from_joint_log`` (MuJoCo's kinematics of
    mjcf/arm.xml, smoothing splines) to the tank's motion, pivoting at the quiescent liquid's
    c.g. (``cg_height`` above the mount, the tank's bottom centre), where the MuJoCo mount's
    liquid sensors are, so that both engines give the moment about the same point.  The MuJoCo
    ride is the truth of what the arm did, the controller's tracking errors included: what
    limits the agreement is the spline of the log, sampled at the run's output rate (at twice
    the rate the slosh difference falls 16-fold and the force's 2.5-fold; the force and moment
    follow the spline's acceleration at once, the slosh integrates it), and the engines' own
    errors.  The reference is also run along the planned path (its poses sampled and splined
    alike): that difference is the controller's tracking.
    Returns (summary, None) or (None, the reason there is no comparison).
    """
    t = traj.t
    q = observed[:, OBS_Q]
    cg = (0.0, 0.0, tank.cg_height)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sloshsim.PitchWarning)
        motion = sloshsim.RigidMotion.from_joint_log(assets.mjcf_path("arm.xml"), t, q, "mount", offset_pos=cg)
        (th, r, z), _, _ = glass_path(args, t - args.wait)
        position = np.column_stack([-r * np.sin(th), r * np.cos(th), z + tank.cg_height])
        quat = np.column_stack([np.cos(th / 2), 0 * th, 0 * th, np.sin(th / 2)])  # R_Z(θ): upright, turned
        planned = sloshsim.RigidMotion.from_poses(t, position, quat)
    if not _reference_takes_rigid(liquid, motion):
        return None, "the reference engine does not take RigidMotion yet"
    t0 = time.perf_counter()
    ref = sloshsim.reference.simulate(liquid, motion, float(t[-1]), t_eval=t, initial="rest")
    wall = time.perf_counter() - t0
    asked = sloshsim.reference.simulate(liquid, planned, float(t[-1]), t_eval=t, initial="rest")
    modes = traj.modes[:, :, :2]
    scale = float(np.max(np.abs(modes)))

    def wave_of(run):
        return np.array([float(tank.displacement_to_wave(tank.radius * r)) for r in run.r])

    wave = wave_of(traj)
    dynamic = traj.force + np.array([0.0, 0.0, liquid.mass * 9.81])
    return {
        "peak_slosh": scale,
        "max_slosh_difference": float(np.max(np.abs(ref.modes[:, :, :2] - modes))),
        "relative": float(np.max(np.abs(ref.modes[:, :, :2] - modes))) / scale if scale else 0.0,
        "peak_wave_m": float(np.max(np.abs(wave))),
        "max_wave_difference_m": float(np.max(np.abs(wave - wave_of(ref)))),
        "peak_liquid_force_N": float(np.max(np.abs(dynamic))),
        "max_force_difference_N": float(np.max(np.abs(ref.force - traj.force))),
        "peak_liquid_moment_Nm": float(np.max(np.abs(traj.moment))),
        "max_moment_difference_Nm": float(np.max(np.abs(ref.moment - traj.moment))),
        "planned_path_relative": float(np.max(np.abs(asked.modes[:, :, :2] - modes))) / scale if scale else 0.0,
        "planned_path_wave_difference_m": float(np.max(np.abs(wave - wave_of(asked)))),
        "reference_wall_time_s": wall,
        "motion": repr(motion),
    }, None


def _reference_takes_rigid(liquid, motion):
    """Whether this sloshsim's reference engine runs a LiquidModel under a RigidMotion."""
    try:
        liquid.prepare(motion)
    except ValueError as exc:
        if "RigidMotion" in str(exc):
            return False
        raise
    return True


def plan_for(args, tank, liquid):
    """The move sloshsim.plan plans for this glass: every mode at rest, the same distance and duration."""
    from sloshsim import plan

    move = plan.rest_to_rest(liquid, args.distance, duration=args.move_time, tank=tank)
    tt = np.linspace(0.0, move.duration, 2001)
    y = move.path.displacement(tt)
    ik(START + np.array([float(np.min(y)), 0.0]))
    ik(START + np.array([float(np.max(y)), 0.0]))
    return move


def plot_compare(args, tank, liquid, runs, path):
    """Minimum jerk against the planned path: glass position, wrist force and torque, wall wave."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(4, 1, sharex=True, figsize=(8.5, 9.5), constrained_layout=True)
    for a in ax:
        a.axvspan(args.wait, args.wait + args.move_time, color="0.92", zorder=0)
    for (label, traj, observed, acc), color in zip(runs, ("C0", "C3")):
        t = traj.t
        wave = np.array([float(tank.displacement_to_wave(tank.radius * r)) for r in traj.r])
        ax[0].plot(t, observed[:, 7] - observed[0, 7], color=color, lw=1.2, label=label)
        ax[1].plot(t, observed[:, 1], color=color, lw=1.2, label=f"wrist sensor, {label}")
        ax[1].plot(
            t, -(liquid.mass + args.glass_mass) * acc, color=color, ls="--", lw=0.8, label=f"rigid payload, {label}"
        )
        ax[2].plot(t, -observed[:, 3], color=color, lw=1.2, label=label)
        ax[3].plot(t, wave * 1000.0, color=color, lw=1.1, label=label)
    ax[0].set_ylabel("glass position y, m")
    ax[0].legend(fontsize=8, loc="lower right")
    ax[0].set_title(
        f"a {tank.radius * 100:.0f} cm glass, {tank.fill_height * 100:.0f} cm of water, carried "
        f"{args.distance} m in {args.move_time} s ({liquid.n_modes} modes): minimum jerk, planned"
    )
    ax[1].set_ylabel("lateral force on the hand, N")
    ax[1].legend(fontsize=7, loc="upper right", ncol=2)
    ax[2].set_ylabel("wrist pitch torque, N m\n(tilting the top toward +y)")
    ax[2].legend(fontsize=8, loc="upper right")
    ax[3].set_ylabel("wall wave (mode 1), mm")
    ax[3].set_xlabel("time, s (grey: the move)")
    ax[3].legend(fontsize=8, loc="upper right")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def movie(args, tank, liquid, sim, traj, path):
    """The arm's own scene with the liquid drawn on the glass (sloshsim.render.draw_liquid)."""
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")
    import imageio.v2 as imageio

    from sloshsim import render

    reason = render.unavailable_reason()
    if reason:
        print(f"no movie: {reason}")
        return None
    m, d = sim.model, sim.data
    width, height = 640, 480
    m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
    m.vis.global_.offheight = max(m.vis.global_.offheight, height)
    # The tank file's static liquid cylinder would hide the moving surface.
    m.geom_rgba[m.geom("glass_liquid").id, 3] = 0.0
    tank_body = m.body("glass_tank").id
    cam = mujoco.MjvCamera()
    cam.azimuth, cam.elevation, cam.distance = 150.0, -20.0, 0.95
    cam.lookat[:] = [0.0, 0.45, 0.5]
    if args.turn or args.lift:  # the whole path in view: its two ends' midpoint, from farther away
        (th, r, z), _, _ = glass_path(args, np.array([0.0, args.move_time]))
        ends = np.column_stack([-r * np.sin(th), r * np.cos(th), z])
        cam.lookat[:] = 0.5 * (ends[0] + ends[1])
        cam.distance = 0.95 + float(np.linalg.norm(ends[1] - ends[0]))
    fps = 30
    frames = render.frame_times(0.0, float(traj.t[-1]), fps, args.speed)
    # Replay the recorded run: the arm's joints from the observed glass pose would lose the
    # arm's own state, so the run is repeated with the same controller and sampled at the frames.
    control, start_state = controller_for(sim, args)
    sim.reset("rest")
    start_state(m, d)
    with atomic_path(path) as tmp:
        writer = imageio.get_writer(
            tmp,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            quality=6,
            macro_block_size=1,
            pixelformat="yuv420p",
            ffmpeg_log_level="error",
        )
        try:
            with render._egl_context_patch():
                renderer = mujoco.Renderer(m, height, width, max_geom=4000)
            with sim.installed():
                for tf in frames:
                    while d.time < tf - 1e-12:
                        m.opt.timestep = min(sim.timestep, tf - d.time)
                        control(m, d)
                        mujoco.mj_step(m, d)
                    mujoco.mj_forward(m, d)
                    renderer.update_scene(d, camera=cam)
                    state = render.state_at(traj, min(max(tf, traj.t[0]), traj.t[-1]))
                    render.draw_liquid(renderer.scene, tank, state, d.xpos[tank_body], d.xmat[tank_body], model=liquid)
                    writer.append_data(renderer.render())
            renderer.close()
        finally:
            writer.close()
            m.opt.timestep = sim.timestep
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radius", type=float, default=0.05, help="glass radius, m (default 0.05)")
    ap.add_argument("--fill-height", type=float, default=0.10, help="water depth, m (default 0.10)")
    ap.add_argument("--modes", type=int, default=3, help="slosh modes (default 3)")
    ap.add_argument("--gamma", type=float, default=0.01, help="damping ratio of every mode (default 0.01)")
    ap.add_argument("--sphere-damping", type=float, default=0.0, help="c_s, N m s (default 0)")
    ap.add_argument("--glass-mass", type=float, default=0.15, help="the empty glass, kg (default 0.15)")
    ap.add_argument("--distance", type=float, default=0.5, help="length of the move, m (default 0.5)")
    ap.add_argument(
        "--turn",
        type=float,
        default=0.0,
        help="base rotation during the move, degrees (+: counter-clockwise from above)",
    )
    ap.add_argument("--lift", type=float, default=0.0, help="rise of the glass during the move, m (default 0)")
    ap.add_argument("--move-time", type=float, default=0.8, help="duration of the move, s (default 0.8)")
    ap.add_argument("--wait", type=float, default=0.2, help="still time before the move, s (default 0.2)")
    ap.add_argument("--settle", type=float, default=2.0, help="time after the move, s (default 2.0)")
    ap.add_argument("--bandwidth", type=float, default=60.0, help="controller bandwidth, rad/s (default 60)")
    ap.add_argument("--out", type=Path, default=Path("arm-carry"), help="output folder (default ./arm-carry)")
    ap.add_argument("--render", action="store_true", help="also write arm_carry.mp4")
    ap.add_argument("--speed", type=float, default=0.5, help="movie speed, simulated s per movie s (default 0.5)")
    ap.add_argument(
        "--plan", action="store_true", help="also carry it along the planned path (sloshsim.plan) and compare"
    )
    args = ap.parse_args(argv)
    args.path = None
    try:
        for name in ("radius", "fill_height", "distance", "move_time", "settle", "bandwidth", "glass_mass", "speed"):
            sloshsim._validate.positive(name.replace("_", "-"), getattr(args, name))
        sloshsim._validate.nonnegative("wait", args.wait)
        sloshsim._validate.finite("turn", args.turn)
        sloshsim._validate.finite("lift", args.lift)
        if args.plan and (args.turn or args.lift):
            raise ValueError("--plan plans the move along the reach only: it takes no --turn or --lift")
        for s in np.linspace(0.0, 1.0, 21):  # the reach along the path (R and Z are linear in s)
            ik(START + s * np.array([args.distance, args.lift]))
        tank, liquid, sim, traj, observed, wall = run(args)
        if args.plan:
            planned = plan_for(args, tank, liquid)
            args.path = planned.path
            _, _, _, traj_p, observed_p, wall_p = run(args)
            args.path = None
    except (ValueError, sloshsim.SloshDivergence) as exc:
        print(f"arm_carry: {exc}", file=sys.stderr)
        return 2
    if args.plan:
        return compare(args, tank, liquid, planned, (traj, observed, wall), (traj_p, observed_p, wall_p))
    summary = summarize(args, tank, liquid, traj, observed, wall)
    check, why_not = reference_check(args, liquid, tank, traj, observed)
    summary["reference_under_the_joint_log"] = check if check is not None else {"not_run": why_not}
    args.out.mkdir(parents=True, exist_ok=True)
    with atomic_path(args.out / "arm_carry.json") as tmp:
        Path(tmp).write_text(json.dumps(summary, indent=2), encoding="utf-8")
    traj.save(args.out / "glass.npz")
    save_arm_log(args.out / "arm_log.npz", sim, traj, observed)
    plot(args, tank, liquid, traj, observed, args.out / "arm_carry.png")
    dm, am = summary["during_move"], summary["after_move"]
    mv = summary["move"]
    print(
        f"glass: {tank.liquid_mass:.3f} kg of water, first mode {summary['glass']['first_mode_Hz']:.2f} Hz; "
        f"move {args.distance} m out, {args.turn:g}° round, {args.lift} m up in {args.move_time} s "
        f"(peak {mv['peak_acceleration_m_s2']:.2f} m/s²)"
    )
    if args.turn or args.lift:
        print(
            f"the arm: out {mv['travelled_m']:.4f} m, base turned {mv['turned_deg']:.3f}°, lifted "
            f"{mv['lifted_m']:.4f} m ({mv['straight_line_m']:.3f} m in a straight line); the glass tilted "
            f"at most {mv['max_tilt_mrad']:.2f} mrad"
        )
    fy, fx, fu = dm["peak_liquid_force_yxup_N"]
    mp, my, mr = dm["peak_liquid_moment_pitch_yaw_roll_Nm"]
    print(
        f"during the move: liquid force up to {fy:.3f} N along the glass's y, {fx:.3f} N along its x, "
        f"{fu:.3f} N up beyond its weight (a rigid payload: {dm['peak_rigid_payload_force_N']:.3f} N with the "
        f"glass); wrist sensor {dm['peak_wrist_force_horizontal_N']:.3f} N horizontal; liquid moment "
        f"pitch {mp:.4f}, yaw {my:.4f}, roll {mr:.2e} N m; waves up to {dm['peak_wave_height_m'] * 1000:.1f} mm"
    )
    if am["residual_wave_height_m"] is not None:
        print(
            f"after the move: waves of {am['residual_wave_height_m'] * 1000:.1f} mm, the liquid still pushes "
            f"{am['residual_liquid_force_N']:.3f} N (wrist {am['residual_wrist_force_horizontal_N']:.3f} N)"
        )
    if check is None:
        print(f"reference engine under the arm's joint log: not run, {why_not}")
    else:
        print(
            f"reference engine under the arm's joint log (RigidMotion.from_joint_log): the slosh η, ζ of every "
            f"mode agree to {check['max_slosh_difference']:.2e} of a peak {check['peak_slosh']:.3f} "
            f"({check['relative']:.1e}), the wall wave to {check['max_wave_difference_m'] * 1e6:.2f} µm of "
            f"{check['peak_wave_m'] * 1000:.1f} mm, the liquid's force to {check['max_force_difference_N']:.1e} N "
            f"of {check['peak_liquid_force_N']:.2f} and its moment about the c.g. to "
            f"{check['max_moment_difference_Nm']:.1e} N m of {check['peak_liquid_moment_Nm']:.3f} "
            f"({check['reference_wall_time_s']:.1f} s); "
            "what limits it is the spline of the log"
        )
        print(
            f"  along the planned path instead of the log: {check['planned_path_relative']:.1e} of the peak slosh, "
            f"{check['planned_path_wave_difference_m'] * 1000:.2f} mm of wave: the controller's tracking"
        )
    print(
        f"{len(traj.t)} samples in {wall:.1f} s; wrote {args.out}/arm_carry.png, arm_carry.json, glass.npz, arm_log.npz"
    )
    if args.render:
        path = movie(args, tank, liquid, sim, traj, args.out / "arm_carry.mp4")
        if path:
            print(f"wrote {path}")
    return 0


def compare(args, tank, liquid, planned, plain, with_plan) -> int:
    """--plan: both runs summarized, plotted and written side by side."""
    s0 = summarize(args, tank, liquid, *plain)
    args.path = planned.path
    s1 = summarize(args, tank, liquid, *with_plan)
    _, _, acc1 = profile(args, with_plan[0].t - args.wait)
    args.path = None
    _, _, acc0 = profile(args, plain[0].t - args.wait)
    summary = {
        "minimum_jerk": s0,
        "planned": s1,
        "planner": {"predicted": planned.predicted, "info": planned.info},
    }
    args.out.mkdir(parents=True, exist_ok=True)
    with atomic_path(args.out / "arm_carry.json") as tmp:
        Path(tmp).write_text(json.dumps(summary, indent=2, default=float), encoding="utf-8")
    plain[0].save(args.out / "glass.npz")
    with_plan[0].save(args.out / "glass_planned.npz")
    runs = [("minimum jerk", plain[0], plain[1], acc0), ("planned", with_plan[0], with_plan[1], acc1)]
    plot_compare(args, tank, liquid, runs, args.out / "arm_carry.png")
    print(
        f"glass: {tank.liquid_mass:.3f} kg of water, first mode {s0['glass']['first_mode_Hz']:.2f} Hz; "
        f"move {args.distance} m in {args.move_time} s, {liquid.n_modes} modes planned in "
        f"{planned.info['planning_time_s']:.2f} s"
    )
    print(f"{'':<14}{'peak accel':>11}{'wrist force':>13}{'peak wave':>11}{'resid wave':>12}{'resid wrist':>13}")
    print(f"{'':<14}{'m/s²':>11}{'N (move)':>13}{'mm':>11}{'mm':>12}{'N':>13}")
    for name, sm in (("minimum jerk", s0), ("planned", s1)):
        dm, am = sm["during_move"], sm["after_move"]
        print(
            f"{name:<14}{sm['move']['peak_acceleration_m_s2']:11.3f}{dm['peak_wrist_force_lateral_N']:13.3f}"
            f"{dm['peak_wave_height_m'] * 1000:11.2f}{(am['residual_wave_height_m'] or 0) * 1000:12.3f}"
            f"{(am['residual_wrist_force_lateral_N'] or 0):13.4f}"
        )
    print(f"wrote {args.out}/arm_carry.png, arm_carry.json, glass.npz, glass_planned.npz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
