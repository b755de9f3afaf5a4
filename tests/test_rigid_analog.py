"""The MuJoCo analog under any RigidMotion: the tank's pose, the two passive engines, an independent ODE.

The tank carried by slides along X, Y, Z and the gimbal's hinges (roll about +Z,
pitch about −X, yaw about +Y, through the pivot), each driven exactly
(sloshsim/analog/_rigid.py).  The independent check is written here in the tank
frame, Newton's law for each slosh mass point with the inertial forces of the
moving frame, f = Rᵀ(p̈ + g e_Z) and Ω, Ω̇ from :meth:`RigidMotion.body_kinematics`:

    d̈ = −f − 2Ω×ḋ − Ω̇×ρ̃ − Ω×(Ω×ρ̃) + (spring + damping)/m + (constraint),

ρ̃ = (0, 0, H) + d − (0, 0, z_P) from the pivot, d = (x, y, κ(x² + y²)) on the
paraboloid, the constraint force normal to it (projected out with the tangent
basis J = ∂d/∂(x, y): JᵀJ ü = Jᵀ(… − (0, 0, 2κ|u̇|²)), JᵀJ = I + C² q qᵀ); m0 a
rigid body at H0 with inertia diag(I0, I0, 0); the sphere a rigid body on a ball
joint, inertia diag(I_s, I_s, J_z) in its own frame, damped by −c_s ω_rel.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sloshsim import CylindricalTank, Harmonic, LiquidModel, TankMotion, analog, dynamics
from sloshsim.analog import _spec
from sloshsim.excitation import Chirp, Still
from sloshsim.rigid import RigidMotion, rotation_matrix

TANK = CylindricalTank(radius=0.15, fill_height=0.3)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def _six(w: float, pivot: float = 0.04, scale: float = 1.0) -> RigidMotion:
    """Every component moving, at frequencies off the modes' resonances."""
    a = TANK.radius
    return RigidMotion(
        x=Harmonic(scale * 0.004 * a, 0.83 * w),
        y=Harmonic(scale * 0.005 * a, 0.91 * w),
        z=Harmonic(scale * 0.01 * a, 1.37 * w),
        pitch=Harmonic(scale * 0.015, 0.77 * w),
        yaw=Harmonic(scale * 0.012, 1.13 * w),
        roll=Chirp(scale * 0.2, 0.3 * w, 0.6 * w, 4.0),
        pivot=pivot,
    )


# -- the tank's joints and pose --------------------------------------------------------------------


def test_joints_follow_the_gimbal_order_and_a_tank_motion_keeps_todays_joints():
    liquid = LiquidModel.from_tank(TANK, n_modes=2)
    w = liquid.first.omega
    sim = analog.build(liquid, _six(w), tank=TANK, callback="python")
    m = sim.model
    tank = m.body("tank").id
    joints = [m.joint(j).name for j in range(m.njnt) if m.jnt_bodyid[j] == tank]
    assert joints == ["tank_slide_x", "tank_slide", "tank_slide_z", "tank_roll", "tank_pitch", "tank_yaw"]
    # Only the moving components get a joint.
    sim = analog.build(liquid, RigidMotion(x=Harmonic(0.001, w), roll=Harmonic(0.1, w)), tank=TANK)
    m = sim.model
    assert [m.joint(j).name for j in range(m.njnt) if m.jnt_bodyid[j] == m.body("tank").id] == [
        "tank_slide_x",
        "tank_roll",
    ]
    # A RigidMotion of y and pitch is a TankMotion: today's joints and today's run, to the bit.
    mo = TankMotion(Harmonic(0.001, w), Harmonic(0.02, w), pivot=0.03)
    rm = RigidMotion(y=mo.lateral, pitch=mo.pitch, pivot=0.03)
    a = analog.build(liquid, mo, tank=TANK).run(1.0)
    b = analog.build(liquid, rm, tank=TANK).run(1.0)
    for name in ("modes", "force", "moment", "sphere_rate", "energy"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize("callback", ["python", "compiled"])
def test_tank_pose_is_the_rigid_motion(callback):
    liquid = LiquidModel.from_tank(TANK, n_modes=1, sphere_damping=0.02)
    w = liquid.first.omega
    mo = _six(w, pivot=0.07, scale=8.0)  # large angles: 0.12 rad pitch, 0.1 yaw, 1.6 rad roll
    sim = analog.build(liquid, mo, tank=TANK, callback=callback)
    m, d = sim.model, sim.data
    site = m.site("pivot").id
    tank = m.body("tank").id
    mujoco.mj_resetData(m, d)
    mujoco.mj_kinematics(m, d)
    rest = d.site_xpos[site].copy()  # the pivot at rest: 0.15 + 0.07 m above the bottom's centre
    assert rest == pytest.approx([0.0, 0.0, TANK.cg_height + 0.07], abs=1e-15)
    names = ["tank_slide_x", "tank_slide", "tank_slide_z", "tank_pitch", "tank_yaw", "tank_roll"]
    adr = [int(m.joint(n).qposadr[0]) for n in names]

    def observe(m, d):
        return np.concatenate([d.time * np.ones(1), d.qpos[adr], d.site_xpos[site], d.xmat[tank]])

    t = np.linspace(0.0, 3.0, 97)
    sim.run_all(3.0, t_eval=t, observe=observe)
    ob = sim.observed
    assert np.array_equal(ob[:, 0], t)
    q, pos, xmat = ob[:, 1:7], ob[:, 7:10], ob[:, 10:19].reshape(-1, 3, 3)
    # How MuJoCo composes the joints of one body: the pose is exactly the gimbal of its own
    # coordinates (round-off), the pivot the rest position plus the slides.
    # Measured 5.6e-16 and 1.7e-16.
    assert np.max(np.abs(xmat - rotation_matrix(q[:, 3], q[:, 4], q[:, 5]))) <= 2e-15
    assert np.max(np.abs(pos - rest - q[:, :3])) <= 1e-15
    # And the coordinates are the motion's to RK4's truncation on the exact drive rows
    # (halving the step divides it by 16): measured 7.0e-12 m (z, of 12 mm), 8.3e-11 rad (roll,
    # of 1.6 rad), xmat 8.3e-11.
    s = mo.sample(t)
    want = s[:, [0, 3, 6, 9, 12, 15]]
    assert np.max(np.abs(q[:, :3] - want[:, :3])) <= 2e-11
    assert np.max(np.abs(q[:, 3:] - want[:, 3:])) <= 3e-10
    assert np.max(np.abs(xmat - mo.rotation(t))) <= 3e-10


# -- the two passive engines --------------------------------------------------------------------------


def test_python_callback_equals_compiled_plugin_under_six_components():
    liquid = LiquidModel.from_tank(TANK, n_modes=3, gamma=0.01, sphere_damping=0.05)
    w = liquid.first.omega
    mo = _six(w)
    duration = 10 * 2 * math.pi / w
    t = np.linspace(0.0, duration, 401)
    runs = {}
    for cb in ("python", "compiled"):
        sim = analog.build(liquid, mo, tank=TANK, callback=cb)
        assert sim.callback == cb
        runs[cb] = sim.run(duration, t_eval=t)
    py, c = runs["python"], runs["compiled"]
    assert np.max(np.abs(py.eta)) > 0.01
    # Measured: modes 1e-15, force 4e-16 of the weight, moment 1e-14.
    assert _rel(c.modes, py.modes) <= 1e-12
    assert _rel(c.force, py.force) <= 1e-12
    assert _rel(c.moment, py.moment) <= 1e-12
    assert _rel(c.sphere_rate, py.sphere_rate) <= 1e-12


# -- against an independent ODE --------------------------------------------------------------------


def _quat_mat(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


class _TankFrameODE:
    """The liquid of ``liquid`` in the tank frame under ``motion`` (see the module docstring).

    State: per mode (x, y, ẋ, ẏ) of the mass from its vertex (tank X', Y'), then the
    sphere's quaternion relative to the tank and its relative angular velocity in its
    own frame (when it has one).
    """

    def __init__(self, liquid: LiquidModel, motion: RigidMotion) -> None:
        self.liquid, self.motion = liquid, motion
        self.zp = motion.pivot
        self.sphere = liquid.sphere_inertia > 0.0
        self.J = np.array([liquid.sphere_inertia, liquid.sphere_inertia, _spec.sphere_polar(liquid)])

    def kinematics(self, t):
        k = self.motion.body_kinematics(np.array([t]), gravity=self.liquid.gravity)
        return k["specific_force"][0], k["omega"][0], k["omega_dot"][0]

    def mode(self, bm, u, du, f, W, Wd):
        """(ü, d, ḋ, d̈, ρ̃) of one mass."""
        kap = bm.curvature
        x, y = u
        r2 = x * x + y * y
        d = np.array([x, y, kap * r2])
        J = np.array([[1.0, 0.0], [0.0, 1.0], [2 * kap * x, 2 * kap * y]])
        dd = J @ du
        rho = np.array([0.0, 0.0, bm.height - self.zp]) + d
        s = bm.correction_stiffness + bm.spring_constant * r2 ** (bm.order - 1)
        F = np.array([-s * x, -s * y, 0.0]) - bm.damping_coefficient * dd
        acc = -f - 2 * np.cross(W, dd) - np.cross(Wd, rho) - np.cross(W, np.cross(W, rho)) + F / bm.mass
        curv = np.array([0.0, 0.0, 2 * kap * (du @ du)])
        uu = np.linalg.solve(J.T @ J, J.T @ (acc - curv))
        return uu, d, dd, J @ uu + curv, rho

    def sphere_rates(self, qr, wr, W, Wd):
        Q = _quat_mat(qr)
        ws = wr + Q.T @ W
        J = self.J
        dws = (-np.cross(ws, J * ws) - self.liquid.sphere_damping * wr) / J
        dwr = dws - (Q.T @ Wd - np.cross(wr, Q.T @ W))
        w, x, y, z = qr
        a, b, c = wr
        dq = 0.5 * np.array(
            [-x * a - y * b - z * c, w * a + y * c - z * b, w * b + z * a - x * c, w * c + x * b - y * a]
        )
        return dq, dwr, Q

    def rhs(self, t, s):
        f, W, Wd = self.kinematics(t)
        out = np.zeros_like(s)
        for n, bm in enumerate(self.liquid.modes):
            u, du = s[4 * n : 4 * n + 2], s[4 * n + 2 : 4 * n + 4]
            out[4 * n : 4 * n + 2] = du
            out[4 * n + 2 : 4 * n + 4] = self.mode(bm, u, du, f, W, Wd)[0]
        if self.sphere:
            k = 4 * self.liquid.n_modes
            dq, dwr, _Q = self.sphere_rates(s[k : k + 4], s[k + 4 : k + 7], W, Wd)
            out[k : k + 4], out[k + 4 : k + 7] = dq, dwr
        return out

    def initial(self):
        """The analog's default start (liquid.initial_state(None): the ζ = 1e-6 seed), the sphere at rest."""
        liq = self.liquid
        s = np.zeros(4 * liq.n_modes + (7 if self.sphere else 0))
        q = liq.initial_state(None)
        for n in range(liq.n_modes):
            eta, zeta, de, dz = q[4 * n : 4 * n + 4]
            s[4 * n : 4 * n + 4] = liq.radius * np.array([zeta, eta, dz, de])
        if self.sphere:
            s[4 * liq.n_modes] = 1.0
        return s

    def reactions(self, t, s):
        """Force (Y', X', Z') and moment (pitch, yaw, roll) of the liquid on the tank, and ψ̇."""
        liq, zp, tok = self.liquid, self.zp, _spec.TOKEN
        f, W, Wd = self.kinematics(t)

        def carried(mass, rho):  # a point mass fixed in the tank
            return -mass * (f + np.cross(Wd, rho) + np.cross(W, np.cross(W, rho)))

        F = np.zeros(3)
        M = np.zeros(3)
        for n, bm in enumerate(liq.modes):
            u, du = s[4 * n : 4 * n + 2], s[4 * n + 2 : 4 * n + 4]
            _uu, _d, dd, ddd, rho = self.mode(bm, u, du, f, W, Wd)
            Fn = -bm.mass * (f + ddd + 2 * np.cross(W, dd) + np.cross(Wd, rho) + np.cross(W, np.cross(W, rho)))
            F += Fn
            M += np.cross(rho, Fn)
            M -= tok * bm.mass * liq.radius**2 * Wd  # the mass body's token (isotropic) inertia
        rho0 = np.array([0.0, 0.0, liq.rigid_height - zp])
        F0 = carried(max(liq.rigid_mass, tok * liq.mass), rho0)
        F += F0
        I0 = np.array([liq.rigid_inertia, liq.rigid_inertia, 0.0])
        M += np.cross(rho0, F0) - (I0 * Wd + np.cross(W, I0 * W))
        rate = 0.0
        if self.sphere:
            k = 4 * liq.n_modes
            qr, wr = s[k : k + 4], s[k + 4 : k + 7]
            Q = _quat_mat(qr)
            rhoG = np.array([0.0, 0.0, -zp])
            Fs = carried(tok * liq.mass, rhoG)
            F += Fs
            M += np.cross(rhoG, Fs) + liq.sphere_damping * (Q @ wr)
            rate = -(Q @ wr)[0]
        return np.array([F[1], F[0], F[2]]), np.array([-M[0], M[1], M[2]]), rate

    def run(self, t_eval):
        sol = solve_ivp(
            self.rhs, (0.0, t_eval[-1]), self.initial(), method="DOP853", t_eval=t_eval, rtol=1e-12, atol=1e-14
        )
        assert sol.success
        S = sol.y.T
        out = [self.reactions(t, s) for t, s in zip(t_eval, S)]
        force = np.array([o[0] for o in out])
        moment = np.array([o[1] for o in out])
        rate = np.array([o[2] for o in out])
        N = self.liquid.n_modes
        a = self.liquid.radius
        # The sphere's kinetic energy relative to the tank, ½ ω_relᵀ J ω_rel.
        self.sphere_kinetic = (
            0.5 * np.sum(self.J * S[:, 4 * N + 4 : 4 * N + 7] ** 2, axis=1) if self.sphere else np.zeros(len(S))
        )
        modes = np.stack([S[:, 4 * n : 4 * n + 4][:, [1, 0, 3, 2]] / a for n in range(N)], axis=1)
        return modes, force, moment, rate


@pytest.mark.slow
def test_one_slosh_mass_matches_a_tank_frame_ode():
    """A LiquidModel of one mode, no m0 (a token) and no sphere, C = 1.8, nonlinear amplitude."""
    from sloshsim import BauerModel

    bm = BauerModel.from_tank(TANK, alpha=2 / 3, gamma=0.01, C=1.8)
    liquid = LiquidModel.from_bauer(bm)
    w = bm.omega
    mo = _six(w, pivot=0.05, scale=2.0)
    duration = 20 * 2 * math.pi / w
    t = np.linspace(0.0, duration, 401)
    modes, force, moment, _rate = _TankFrameODE(liquid, mo).run(t)
    assert np.max(np.abs(modes[:, 0, :2])) > 0.1
    for callback in ("python", "compiled"):
        mj = analog.simulate(liquid, mo, duration, t_eval=t, callback=callback)
        assert mj.excitation is mo
        # Measured (either callback): modes 4.7e-9; force 9.4e-10 of its largest component
        # (each column 5e-9 of its own largest), moment 4.8e-9.
        assert _rel(mj.modes, modes) <= 2e-8
        assert _rel(mj.force, force) <= 4e-9
        for k in range(3):
            assert _rel(mj.force[:, k], force[:, k]) <= 2e-8
            assert _rel(mj.moment[:, k], moment[:, k]) <= 2e-8
        # The BauerModel itself: its slosh mass's force from the mass's own sensor.
        mb = analog.simulate(bm, mo, duration, t_eval=t, callback=callback)
        assert _rel(mb.modes, modes) <= 2e-8
        assert _rel(mb.force, force) <= 4e-9


@pytest.mark.slow
def test_three_modes_m0_and_sphere_under_six_components_match_a_tank_frame_ode():
    liquid = LiquidModel.from_tank(TANK, n_modes=3, gamma=0.01, C=[1.8, None, None], sphere_damping=0.05)
    w = liquid.first.omega
    mo = _six(w, pivot=0.03, scale=2.0)
    duration = 20 * 2 * math.pi / w
    t = np.linspace(0.0, duration, 401)
    ode = _TankFrameODE(liquid, mo)
    modes, force, moment, rate = ode.run(t)
    assert np.max(np.abs(modes[:, 0, :2])) > 0.1
    energy = ode.sphere_kinetic + sum(
        bm.mass * bm.radius**2 * dynamics.energy(bm, modes[:, n]) for n, bm in enumerate(liquid.modes)
    )
    assert np.max(ode.sphere_kinetic) > 1e-3 * np.max(energy)
    # The compiled plugin (the Python callback equals it to 1e-12: the test above).
    mj = analog.simulate(liquid, mo, duration, t_eval=t, tank=TANK, callback="compiled")
    # Measured: modes 1.7e-9; force 2.4e-11 of the weight (each column 3.3e-10 of its own
    # largest); moment 9.6e-10 (each column); sphere rate 1.4e-10.
    assert _rel(mj.modes, modes) <= 1e-8
    assert _rel(mj.force, force) <= 2e-10
    for k in range(3):
        assert _rel(mj.force[:, k], force[:, k]) <= 3e-9
        assert _rel(mj.moment[:, k], moment[:, k]) <= 1e-8
    assert _rel(mj.sphere_rate, rate) <= 2e-9
    # The energy, the sphere's whole relative kinetic energy in it (93 % of the largest here, the
    # tank rolling under the sphere): measured 6.3e-10.
    assert _rel(mj.energy, energy) <= 5e-9


def test_a_still_rigid_motion_component_and_bad_input():
    liquid = LiquidModel.from_tank(TANK, n_modes=1)
    w = liquid.first.omega
    sim = analog.build(liquid, RigidMotion(z=Harmonic(0.001, w), yaw=Still()), tank=TANK)
    names = [sim.model.joint(j).name for j in range(sim.model.njnt)]
    assert "tank_slide_z" in names and "tank_yaw" not in names and "tank_slide" not in names
    with pytest.raises(ValueError, match="excitation must be None"):
        _spec.Mount(liquid, "a_", excitation=RigidMotion(x=Harmonic(0.001, w)), target="hull")


def test_a_python_function_component_runs_on_the_python_callback_only():
    from sloshsim.excitation import Prescribed

    liquid = LiquidModel.from_tank(TANK, n_modes=1)
    w = liquid.first.omega
    own = Prescribed(
        accel=lambda t: -1e-3 * w * w * np.cos(w * t),
        disp=lambda t: 1e-3 * np.cos(w * t),
        vel=lambda t: -1e-3 * w * np.sin(w * t),
    )
    mo = RigidMotion(x=own, yaw=Harmonic(0.01, w))
    assert analog.build(liquid, mo, tank=TANK, callback="auto").callback == "python"
    with pytest.raises(ValueError, match="x Prescribed"):
        analog.build(liquid, mo, tank=TANK, callback="compiled")
    # The same motion as a harmonic: the two callbacks agree.
    hm = RigidMotion(x=Harmonic(1e-3, w), yaw=Harmonic(0.01, w))
    a = analog.simulate(liquid, mo, 1.0, tank=TANK)
    b = analog.simulate(liquid, hm, 1.0, tank=TANK, callback="compiled")
    assert _rel(a.force, b.force) <= 1e-12
    assert _rel(a.moment, b.moment) <= 1e-12


def test_a_rigid_tank_beside_a_tank_motion_in_one_model_runs_as_alone():
    liquid = LiquidModel.from_tank(TANK, n_modes=2, gamma=0.01, sphere_damping=0.05)
    w = liquid.first.omega
    mo = _six(w)
    tm = TankMotion(Harmonic(0.001, 0.9 * w), Harmonic(0.01, 0.9 * w), pivot=0.02)
    t = np.linspace(0.0, 2.0, 101)
    mounts = [
        analog.Mount(liquid, "a_", excitation=mo, tank=TANK),
        analog.Mount(liquid, "b_", excitation=tm, tank=TANK, pos=(1.0, 0.0, 0.0)),
    ]
    out = analog.build_many(mounts).run_all(2.0, t_eval=t)
    alone = analog.simulate(liquid, mo, 2.0, t_eval=t, tank=TANK)
    assert out["a_"].excitation is mo
    # Measured: equal to the bit (the trees decouple), the TankMotion's moment to 1.3e-14.
    assert _rel(out["a_"].force, alone.force) <= 1e-14
    assert _rel(out["a_"].moment, alone.moment) <= 1e-14
    other = analog.simulate(liquid, tm, 2.0, t_eval=t, tank=TANK)
    assert _rel(out["b_"].force, other.force) <= 1e-14
    assert _rel(out["b_"].moment, other.moment) <= 1e-13


def _with_tokens(ref, mo: RigidMotion, liquid: LiquidModel):
    """The reference's force and moment with the token inertias MuJoCo's bodies carry (_spec.TOKEN).

    1e-9 m_n a² on every slosh body and a 1e-9 m mass at the sphere: under roll the liquid's
    moment about the axis is small, and they are 1.5e-8 of it; added to the reference's,
    exactly as the tank-frame ODE above has them (which, without them, is the reference's
    to 2e-11).
    """
    k = mo.body_kinematics(ref.t, gravity=liquid.gravity)
    f, W, Wd = k["specific_force"], k["omega"], k["omega_dot"]
    tok = _spec.TOKEN
    rho = np.array([0.0, 0.0, -mo.pivot])
    Fs = -tok * liquid.mass * (f + np.cross(Wd, rho) + np.cross(W, np.cross(W, rho)))
    M = np.cross(rho, Fs) - tok * liquid.radius**2 * sum(bm.mass for bm in liquid.modes) * Wd
    return ref.force + Fs[:, [1, 0, 2]], ref.moment + np.column_stack([-M[:, 0], M[:, 1], M[:, 2]])


def _engines_agree(
    liquid: LiquidModel, mo: RigidMotion, duration: float, *, modes: float, sphere: float, force: float, moment: float
) -> None:
    """MuJoCo's compiled run against the reference's (token inertias added) within the bounds given."""
    from sloshsim import reference

    ref = reference.simulate(liquid, mo, duration, rtol=1e-12, atol=1e-14)
    mj = analog.simulate(liquid, mo, duration, t_eval=ref.t, tank=TANK, callback="compiled")
    f_ref, m_ref = _with_tokens(ref, mo, liquid)
    assert _rel(mj.modes, ref.modes) <= modes
    assert _rel(mj.sphere_rate, ref.sphere_rate) <= sphere
    for col in range(3):
        assert _rel(mj.force[:, col], f_ref[:, col]) <= force
        assert _rel(mj.moment[:, col], m_ref[:, col]) <= moment


@pytest.mark.slow
def test_three_modes_under_six_components_match_the_reference_engine():
    liquid = LiquidModel.from_tank(TANK, n_modes=3, gamma=0.01, C=[1.8, None, None], sphere_damping=0.05)
    w = liquid.first.omega
    # Measured (at the reference's own samples, branch rigid-reference at 3243655): modes 1.4e-9,
    # sphere rate 8.5e-11; force columns 1.9e-10, 2.7e-10, 1.9e-11; moment columns (pitch, yaw,
    # roll) 3.7e-10, 7.6e-10, 3.0e-10 (the roll 1.5e-8 without the tokens).
    _engines_agree(
        liquid, _six(w, pivot=0.03, scale=2.0), 20 * 2 * math.pi / w, modes=1e-8, sphere=5e-10, force=2e-9, moment=5e-9
    )


@pytest.mark.slow
def test_a_robot_joint_log_through_the_mjcf_arm_matches_the_reference_engine():
    # The example arm (mjcf/arm.xml: a base hinge about the vertical, three pitch hinges) moves
    # its four joints; MuJoCo's forward kinematics of the log at 50 Hz, smoothed, is the glass's
    # motion (x, y, z, pitch and roll move), prescribed alike to both engines.
    from sloshsim.assets import mjcf_path

    liquid = LiquidModel.from_tank(TANK, n_modes=3, gamma=0.01, C=[1.8, None, None], sphere_damping=0.05)
    w = liquid.first.omega
    duration = 20 * 2 * math.pi / w
    t = np.arange(0.0, duration + 0.5, 0.02)
    q = np.array([0.2, 0.6, -1.4, 0.8]) + np.array([0.25, 0.03, 0.04, 0.03]) * np.sin(
        np.outer(t, w * np.array([0.31, 0.47, 0.53, 0.61]))
    )
    mo = RigidMotion.from_joint_log(mjcf_path("arm.xml"), t, q, "mount", pivot=-0.05, offset_pos=(0, 0, 0.15))
    assert mo.moving == ("x", "y", "z", "pitch", "roll")
    # Measured: modes 8.4e-10 (of a peak 0.20), sphere rate 9.5e-11; force columns 9.8e-11,
    # 2.0e-10, 2.0e-11; moment columns 1.1e-10, 2.2e-10, 3.2e-11.
    _engines_agree(liquid, mo, duration, modes=5e-9, sphere=5e-10, force=2e-9, moment=2e-9)


def test_a_pose_spline_in_all_six_components_runs_in_the_plugin_as_in_the_python_callback():
    from sloshsim.analog._config import MotionConfig, MotionKind

    liquid = LiquidModel.from_tank(TANK, n_modes=2, gamma=0.01, sphere_damping=0.05)
    w = liquid.first.omega
    truth = _six(w)
    ts = np.arange(0.0, 3.0 + 1e-9, 0.005)
    k = truth.body_kinematics(ts)
    mo = RigidMotion.from_poses(ts, k["position"], k["R"], max_frequency=2 * w)
    assert mo.moving == ("x", "y", "z", "pitch", "yaw", "roll")
    assert all(MotionConfig.of(mo.component(c)).kind == MotionKind.PIECEWISE for c in mo.moving)
    t = np.linspace(0.0, 2.0, 201)
    c = analog.simulate(liquid, mo, 2.0, t_eval=t, tank=TANK, callback="compiled")
    p = analog.simulate(liquid, mo, 2.0, t_eval=t, tank=TANK, callback="python")
    # Measured 8e-16 (modes), 5e-16 (force), 6e-16 (moment): six drives on the plugin's tables.
    assert _rel(c.modes, p.modes) <= 1e-12
    assert _rel(c.force, p.force) <= 1e-12
    assert _rel(c.moment, p.moment) <= 1e-12


@pytest.mark.parametrize(
    "motion",
    [
        TankMotion(Harmonic(1e-3, 4.0), Harmonic(0.02, 4.0)),
        RigidMotion(roll=Harmonic(0.3, 4.0), pitch=Harmonic(0.02, 4.0), x=Harmonic(1e-3, 5.0)),
    ],
    ids=["pitch", "roll"],
)
def test_a_damped_sphere_without_polar_inertia_runs_alike_in_both_engines(motion):
    # polar_inertia 0 (a hand-built model's default) left the sphere the token axial inertia
    # 1e-9 m a², its damper c_s/J ≈ 1e8 /s: MuJoCo blew up and reset (and the run went on from
    # the reset), the reference crawled.  The axial inertia's floor c_s/ω_max keeps both in step.
    from sloshsim import reference
    from sloshsim._total_rigid import sphere_axial_inertia

    liquid = LiquidModel.from_tank(TANK, n_modes=1, sphere_damping=0.05).replace(polar_inertia=0.0)
    J = sphere_axial_inertia(liquid)
    assert J == pytest.approx(0.05 / (liquid.first.omega * math.sqrt(1 + liquid.first.alpha)), rel=1e-12)
    assert _spec.sphere_polar(liquid) == J
    duration = 2.0
    ref = reference.simulate(liquid, motion, duration, rtol=1e-12, atol=1e-14)
    mj = analog.simulate(liquid, motion, duration, t_eval=ref.t, tank=TANK)
    # Measured: modes 2.3e-9 and 2.4e-9, sphere rate 7e-11 and 9e-11, the axial moment under
    # roll 5.1e-10 with the bodies' token inertias added to the reference (3.2e-8 without).
    assert _rel(mj.modes, ref.modes) <= 1e-8
    assert _rel(mj.sphere_rate, ref.sphere_rate) <= 5e-10
    if isinstance(motion, RigidMotion):
        force, moment = _with_tokens(ref, motion, liquid)
        assert _rel(mj.moment[:, 2], moment[:, 2]) <= 5e-9  # about the axis: the sphere's damper (5.1e-10)


@pytest.mark.parametrize("callback", ["compiled", "python"])
def test_a_state_mujoco_resets_ends_the_run_as_a_divergence(callback):
    # MuJoCo replaces a huge velocity by the model's rest state (mj_checkVel) and warns: a run
    # that went on from there would return a trajectory of the reset, not of the physics.
    from sloshsim import SloshDivergence

    liquid = LiquidModel.from_tank(TANK, n_modes=1)
    sim = analog.build(liquid, Harmonic(1e-3, 4.0), tank=TANK, callback=callback)

    def spin(m, d):
        d.qvel[:] = 1e11

    with pytest.raises(SloshDivergence, match="huge position, velocity or acceleration"):
        sim.run_all(0.5, prepare=spin)


# -- a batch of rigid motions -----------------------------------------------------------------------


def test_a_batch_of_rigid_and_tank_motions_is_its_members_run_one_by_one():
    liquid = LiquidModel.from_tank(TANK, n_modes=2, gamma=0.01, sphere_damping=0.05)
    w = liquid.first.omega
    a = TANK.radius
    ts = np.arange(0.0, 1.5 + 1e-9, 0.005)
    k = _six(1.1 * w, scale=0.5).body_kinematics(ts)
    members = [
        _six(w),
        RigidMotion(x=Harmonic(0.005 * a, 0.95 * w), roll=Harmonic(0.3, 0.5 * w), pivot=0.04),
        RigidMotion.from_poses(ts, k["position"], k["R"], pivot=0.04, max_frequency=2 * w),  # six tables
        TankMotion(Harmonic(0.004 * a, 0.9 * w), Harmonic(0.01, 0.9 * w), pivot=0.04),
        TankMotion(pivot=0.04),  # still
    ]
    starts = ["perturbed", "rest", "swirl+", "perturbed", [0.05, 0.0, 0.0, 0.0]]
    batch = analog.simulate_batch(liquid, members, 1.5, initial=starts, tank=TANK, threads=2)
    assert [tr.moves_in_3d for tr in batch] == [True, True, True, False, False]
    ones = [
        analog.simulate(liquid, mo, 1.5, t_eval=tr.t, tank=TANK, timestep=tr.meta["timestep"], initial=start)
        for mo, start, tr in zip(members, starts, batch)
    ]
    names = ("modes", "force", "moment", "sphere_rate", "energy")
    for tr, one in zip(batch, ones):
        assert type(tr.excitation) is type(one.excitation)
        assert np.array_equal(tr.t, one.t)
        if tr.moves_in_3d:
            assert np.array_equal(tr.pose, one.pose)
    # The members that move all six components run on their own model: to the bit.
    for j in (0, 2):
        for name in (*names, "sphere_rates"):
            assert np.array_equal(getattr(batch[j], name), getattr(ones[j], name)), (j, name)
    # The others run with still joints in the mass matrix that their own model has not: round-off,
    # measured at most 1.5e-15 of each quantity's largest value in the batch (the pitching
    # TankMotion's moment).
    for name in names:
        scale = max(float(np.max(np.abs(getattr(one, name)))) for one in ones)
        worst = max(float(np.max(np.abs(getattr(tr, name) - getattr(one, name)))) for tr, one in zip(batch, ones))
        assert worst <= 1e-14 * scale, name
    assert float(np.max(np.abs(batch[1].sphere_rates - ones[1].sphere_rates))) <= 1e-14
    assert np.max(np.abs(batch[0].eta)) > 1e-3 and np.max(np.abs(batch[2].eta)) > 1e-3


def test_a_batch_refuses_a_rigid_member_it_cannot_run_naming_it():
    from sloshsim.excitation import Prescribed

    liquid = LiquidModel.from_tank(TANK, n_modes=1)
    w = liquid.first.omega
    own = Prescribed(accel=lambda t: 0.0 * t, disp=lambda t: 0.0 * t, vel=lambda t: 0.0 * t)
    good = RigidMotion(x=Harmonic(1e-3, w), pivot=0.02)
    with pytest.raises(ValueError, match=r"excitations\[1\] must be Harmonic, Chirp or Still .* \(its yaw motion"):
        analog.simulate_batch(liquid, [good, RigidMotion(yaw=own, pivot=0.02)], 1.0, tank=TANK)
    with pytest.raises(ValueError, match=r"share one pivot .*\[0\.0, 0\.02\]"):
        analog.simulate_batch(liquid, [good, RigidMotion(roll=Harmonic(0.1, w))], 1.0, tank=TANK)
    with pytest.raises(ValueError, match=r"excitations\[0\] must be an Excitation, a TankMotion, a RigidMotion"):
        analog.simulate_batch(liquid, ["x"], 1.0, tank=TANK)


def test_a_rigid_batch_split_over_an_executor_is_the_same_batch():
    from concurrent.futures import ThreadPoolExecutor

    liquid = LiquidModel.from_tank(TANK, n_modes=1, sphere_damping=0.05)
    w = liquid.first.omega
    members = [
        TankMotion(Harmonic(0.001, 0.9 * w), pivot=0.02),
        RigidMotion(z=Harmonic(0.001, 1.3 * w), yaw=Harmonic(0.01, 0.8 * w), pivot=0.02),
        TankMotion(Harmonic(0.001, 1.1 * w), Harmonic(0.01, w), pivot=0.02),
    ]
    here = analog.simulate_batch(liquid, members, 1.0, tank=TANK, initial="perturbed")
    with ThreadPoolExecutor(2) as pool:
        there = analog.simulate_batch(liquid, members, 1.0, tank=TANK, initial="perturbed", executor=pool, chunks=2)
    # The last chunk holds a TankMotion alone; it runs on the whole batch's model all the same.
    for a, b in zip(here, there):
        assert np.array_equal(a.modes, b.modes)
        assert np.array_equal(a.moment, b.moment)
