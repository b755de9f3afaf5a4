"""Bauer's slosh analog as a MuJoCo model (MODEL.md §2–§4; derivation in docs/analog.md).

The tank of ``mjcf/tank.xml`` carries the slosh mass on three slide joints
(tank frame: X = paper z, Y = paper y, Z = the rise).  What MJCF cannot say is
added in MuJoCo's passive stage by a callback (served through
:mod:`sloshsim._passive`), at every RK4 stage:

* the paraboloid z = (C/2a)(x² + y²) as an exact bilateral constraint: its
  Lagrange multiplier is solved from MuJoCo's own mass matrix (``mj_solveM``),
  bias forces (``mj_rne``, recomputed because ``qfrc_bias`` is stale in the
  passive stage) and all applied forces, with Baumgarte stabilization;
* the radial spring k_s r^(2p−1) toward the axis, plus the linear correction
  spring m_s(ω_s² − gC/a) of MODEL.md §3 where C ≠ aω_s²/g;
* damping −c̄_s v_rel on all three components of the velocity relative to the
  paraboloid (the joint velocities);
* in the prescribed mode, the tank's slide joint made to follow y_T(t) by a
  second exact constraint evaluated at the stage time ``d.time``; its
  multiplier is the force that drives the tank.

Public entry points: :func:`build` / :func:`simulate` (one tank, prescribed
motion, returns a :class:`~sloshsim.Trajectory` like ``sloshsim.reference``),
and :func:`build_many` (several tanks in one model, each either prescribed or
riding on a user's vehicle MJCF at a named body or site).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from . import _passive
from . import _validate as v
from .assets import load_spec
from .errors import SloshDivergence
from .excitation import Chirp, Excitation, Harmonic, Prescribed, Still, as_excitation
from .model import BauerModel
from .reference import assemble, check_t_eval, default_t_eval, initial_state
from .tank import CylindricalTank, bessel_roots

__all__ = [
    "STEPS_PER_PERIOD",
    "MAX_PERIOD_FRACTION",
    "BAUMGARTE",
    "INTEGRATORS",
    "default_timestep",
    "Mount",
    "RunRecord",
    "Simulation",
    "MultiSimulation",
    "build",
    "build_many",
    "simulate",
    "register_engine",
]

#: Default-timestep rule: RK4 steps per period of the fastest motion in the run
#: (see :func:`default_timestep`).  400 keeps the RK4 phase error over 40
#: forcing periods near 1e-8 of the amplitude (docs/analog.md).
STEPS_PER_PERIOD = 400
#: A timestep longer than this fraction of the natural period is refused.
MAX_PERIOD_FRACTION = 1.0 / 20.0
#: Baumgarte rate over the fastest frequency of the run, β/ω_max: the paraboloid's
#: drift decays as (1 + βt) e^(−βt).  Gentle on purpose: RK4's intermediate stages
#: leave the manifold slightly, and a stiff β amplifies that (docs/analog.md).
#: At the default step β·Δt ≈ 0.01, where the residual is smallest.
BAUMGARTE = 0.6
#: Integrators accepted by :func:`build` (the callback's forces are explicit in all).
INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")

_ENGINES: dict = {}


def register_engine(kind: str, *, builder=None, simulator=None) -> None:
    """Let a comparison model (``model.kind == kind``) supply its own MuJoCo engine.

    :func:`build` hands a model whose ``kind`` is not ``"bauer"`` to
    ``builder(model, excitation, timestep=..., integrator=...)``, which must
    return an object with ``model``, ``data`` and ``run(duration, *,
    t_eval=None, initial=None)`` like :class:`Simulation`; :func:`simulate`
    uses ``simulator(model, excitation, duration, t_eval=..., initial=...,
    timestep=...)`` if given, else the builder.  The spherical pendulum
    (``sloshsim.pendulum``, kind ``"pendulum"``) is wired in by default
    through its ``simulate_mujoco`` (its ball-joint engine needs no callback).
    """
    if not isinstance(kind, str) or not kind or kind == "bauer":
        raise ValueError(f"kind must be a non-empty string other than 'bauer' (got {kind!r})")
    if builder is None and simulator is None:
        raise ValueError("builder or simulator must be given (got neither)")
    for name, fn in (("builder", builder), ("simulator", simulator)):
        if fn is not None and not callable(fn):
            raise ValueError(f"{name} must be callable (got {fn!r})")
    _ENGINES[kind] = (builder, simulator)


def _pendulum_simulator(model, excitation, duration, *, t_eval=None, initial=None, timestep=None):
    from . import pendulum

    kwargs = {}
    if timestep is not None:
        # Its rule is steps per shortest period; convert the longest step to it.
        fastest = max(model.omega, float(getattr(excitation, "max_frequency", 0.0) or 0.0))
        kwargs["steps_per_period"] = max(20, math.ceil(2.0 * math.pi / fastest / v.positive("timestep", timestep)))
    return pendulum.simulate_mujoco(model, excitation, duration, initial=initial, t_eval=t_eval, **kwargs)


def _foreign_engine(model):
    """(builder, simulator) for a non-Bauer model, None for a BauerModel."""
    if isinstance(model, BauerModel):
        return None
    kind = getattr(model, "kind", None)
    if kind == "pendulum" and kind not in _ENGINES:
        return (None, _pendulum_simulator)
    if kind in _ENGINES:
        return _ENGINES[kind]
    raise ValueError(f"model must be a BauerModel or a model with a registered MuJoCo engine "
                     f"(got {type(model).__name__}" + (f" of kind {kind!r})" if kind else ")"))


# -- the default-timestep rule ----------------------------------------------------------------

def _fastest(model: BauerModel, excitation: Excitation) -> float:
    # The hardening spring raises the frequency of large motions: at r = a the
    # rotary backbone gives ν² = 1 + α (MODEL.md §5), so that is the bound used.
    w = model.omega * math.sqrt(1.0 + model.alpha)
    return max(w, float(getattr(excitation, "max_frequency", 0.0) or 0.0))


def default_timestep(model: BauerModel, excitation=None) -> float:
    """Default RK4 step, s: 2π / (STEPS_PER_PERIOD · ω_max).

    ω_max = max(ω_s √(1 + α), Ω_max): the natural frequency raised to the
    hardening spring's bound at r = a, or the excitation's highest frequency
    if that is higher.  The actual steps are this or shorter, so that every
    output sample falls on a step (see :meth:`Simulation.run`).
    """
    if not isinstance(model, BauerModel):
        raise ValueError(f"model must be a BauerModel (got {type(model).__name__})")
    return 2.0 * math.pi / (STEPS_PER_PERIOD * _fastest(model, as_excitation(excitation)))


def _check_timestep(models, timestep, excitations) -> float:
    if timestep is None:
        return min(default_timestep(m, e) for m, e in zip(models, excitations))
    timestep = v.positive("timestep", timestep)
    limit = min(m.natural_period for m in models) * MAX_PERIOD_FRACTION
    if timestep > limit:
        raise ValueError(f"timestep must be in (0, {limit:.6g}] s, at most 1/20 of the natural period "
                         f"(got {timestep!r} s)")
    return timestep


# -- scalar tank motion, evaluated at every RK4 stage ----------------------------------------

def _motion_function(excitation: Excitation):
    """``t -> (y_T, ẏ_T, ÿ_T)`` in plain floats (math, not numpy: it runs 4× a step).

    A component that the excitation does not know (a Prescribed without
    displacement or velocity) is NaN; the callback then leaves that Baumgarte
    term out.
    """
    if isinstance(excitation, Still):
        return lambda t: (0.0, 0.0, 0.0)
    if isinstance(excitation, Harmonic):
        y0, Om = excitation.amplitude, excitation.frequency
        cos, sin = math.cos, math.sin

        def harmonic(t):
            c, s = cos(Om * t), sin(Om * t)
            return y0 * c, -y0 * Om * s, -y0 * Om * Om * c

        return harmonic
    if isinstance(excitation, Chirp):
        y0, w0, rate = excitation.amplitude, excitation.start_frequency, excitation.rate
        cos, sin = math.cos, math.sin

        def chirp(t):
            w = w0 + rate * t
            ph = w0 * t + 0.5 * rate * t * t
            c, s = cos(ph), sin(ph)
            return y0 * c, -y0 * w * s, -y0 * (w * w * c + rate * s)

        return chirp
    if isinstance(excitation, Prescribed):
        acc = excitation.accel
        disp = excitation.disp
        vel = excitation.vel
        nan = math.nan

        def prescribed(t):
            return (float(disp(t)) if disp is not None else nan,
                    float(vel(t)) if vel is not None else nan,
                    float(acc(t)))

        return prescribed

    def generic(t):
        return (float(excitation.displacement(t)), float(excitation.velocity(t)),
                float(excitation.acceleration(t)))

    return generic


# -- the passive-stage handler ----------------------------------------------------------------

class _Handler:
    """Adds the slosh forces and constraint multipliers of every tank of one model.

    Holds no reference to the MjModel (so that the model can be collected and
    its registration dropped).  All buffers are allocated here, once; the
    per-call work is scalar arithmetic on Python floats, a handful of numpy
    calls on length-nv vectors, one ``mj_rne`` and one ``mj_solveM``.

    Constraint rows (k of them): one paraboloid row per tank,
    G = (−2κx, −2κy, 1) on the tank's (x, y, z) dofs, and one row e_T per
    prescribed tank.  With f = every non-constraint force (passive, applied,
    actuator, external, minus bias) the multipliers solve
    (G M⁻¹ Gᵀ) λ = b − G M⁻¹ f, b being the constraint's velocity-product
    term.  The Baumgarte correction −2βφ̇ − β²φ of each paraboloid is then
    applied as a force s along that tank's rise joint alone: RK4's intermediate stages leave the manifold by a little, and
    a correction along the constraint normal would feed β² times that error
    into the lateral motion (docs/analog.md).  One ``mj_solveM`` on the k rows
    of G, one unit row e_z per tank and f gives everything; no dense nv×nv
    matrix is formed.
    """

    def __init__(self, nv: int, nu: int, tanks: list, drives: list, beta: float, external: bool,
                 blocks: list | None = None):
        self.k = k = len(tanks) + len(drives)
        nt = len(tanks)
        R = np.zeros((k + nt + 1, nv))  # rows: G (k), e_z of each tank (nt), then f
        Y = np.zeros_like(R)
        GY = np.zeros((k, k + nt + 1))
        stab = [0.0] * k  # Baumgarte targets of the paraboloid rows, 0 for drive rows
        bias = np.zeros(nv)
        for t in tanks:
            # The three slide joints of a tank are consecutive (declared so in tank.xml).
            if not (t[1] == t[0] + 1 and t[2] == t[0] + 2 and t[4] == t[3] + 1 and t[5] == t[3] + 2):
                raise ValueError("the slosh joints slosh_x, slosh_y, slosh_z must be consecutive")
            R[t[6], t[5]] = 1.0
            R[k + t[6], t[5]] = 1.0
        for dr in drives:
            R[dr[2], dr[1]] = 1.0
        self.lam = lam = [0.0] * k
        b = [0.0] * k
        blocks = [list(blk) for blk in blocks] if blocks is not None else [list(range(k))]
        G = R[:k]
        f = R[k + nt]
        YT = Y.T
        b2 = beta * beta
        work = [None] * len(tanks)
        tanks = tuple(tanks)
        drives = tuple(drives)
        rne = mujoco.mj_rne
        solveM = mujoco.mj_solveM
        fwd_actuation = mujoco.mj_fwdActuation
        apply_ft = mujoco.mj_applyFT
        subtract, add, dot = np.subtract, np.add, np.dot
        solve, asarray, flatnonzero, np_any = np.linalg.solve, np.asarray, np.flatnonzero, np.any

        def handler(m, d):
            qpos = d.qpos
            qvel = d.qvel
            qfrc = d.qfrc_passive
            for n, (px, py, pz, ix, iy, iz, row, kap, ks, pm1, kc, c) in enumerate(tanks):
                x, y, z = qpos[px:px + 3].tolist()
                vx, vy, vz = qvel[ix:ix + 3].tolist()
                q0, q1, q2 = qfrc[ix:ix + 3].tolist()
                r2 = x * x + y * y
                # Radial spring k_s r^(2p-1) plus the linear correction spring
                # m_s(ω² − gC/a) of MODEL.md §3 (zero when C = aω²/g), both horizontal
                # toward the axis; damping −c̄ v_rel on all three relative velocities.
                s = kc + (ks * r2**pm1 if pm1 else ks)
                w0 = q0 - s * x - c * vx
                w1 = q1 - s * y - c * vy
                w2 = q2 - c * vz
                qfrc[ix:ix + 3] = (w0, w1, w2)
                gx = -2.0 * kap * x
                gy = -2.0 * kap * y
                G[row, ix] = gx
                G[row, iy] = gy
                work[n] = (w0, w1, w2, gx, gy)
                # φ = z − κr²;  φ̈ = G q̈ − 2κ|v_h|²: exact rows ask φ̈ = 0, and the
                # Baumgarte part −2βφ̇ − β²φ is added along the rise (see above).
                phi = z - kap * r2
                phid = vz + gx * vx + gy * vy
                b[row] = 2.0 * kap * (vx * vx + vy * vy)
                stab[row] = -2.0 * beta * phid - b2 * phi
            if drives:
                t = d.time
                for pT, iT, row, motion in drives:
                    # The prescribed motion at this RK4 stage's own time.
                    yT, vT, aT = motion(t)
                    rhs = aT
                    if vT == vT:  # not NaN
                        rhs -= 2.0 * beta * (qvel.item(iT) - vT)
                    if yT == yT:
                        rhs -= b2 * (qpos.item(pT) - yT)
                    b[row] = rhs
            # qfrc_bias is stale in the passive stage: recompute it.
            rne(m, d, 0, bias)
            subtract(qfrc, bias, out=f)
            add(f, d.qfrc_applied, out=f)
            if nu:
                # Actuator forces come after the passive stage; compute them now (idempotent).
                fwd_actuation(m, d)
                add(f, d.qfrc_actuator, out=f)
            if external:
                xfrc = d.xfrc_applied
                if xfrc.any():
                    xipos = d.xipos
                    for body in flatnonzero(np_any(xfrc, axis=1)).tolist():
                        apply_ft(m, d, xfrc[body, :3], xfrc[body, 3:], xipos[body], body, f)
            solveM(m, d, Y, R)
            dot(G, YT, out=GY)
            g = GY.tolist()
            # Rows of different kinematic trees do not couple (G M⁻¹ Gᵀ is block
            # diagonal): solve each block, in closed form up to 2×2.
            for blk in blocks:
                if len(blk) == 1:
                    i = blk[0]
                    lam[i] = (b[i] - g[i][-1]) / g[i][i]
                elif len(blk) == 2:
                    i, j = blk
                    gi, gj = g[i], g[j]
                    r0 = b[i] - gi[-1]
                    r1 = b[j] - gj[-1]
                    a00, a01, a10, a11 = gi[i], gi[j], gj[i], gj[j]
                    det = a00 * a11 - a01 * a10
                    lam[i] = (r0 * a11 - a01 * r1) / det
                    lam[j] = (a00 * r1 - a10 * r0) / det
                else:
                    sub = np.ix_(blk, blk)
                    rhs = [b[i] - g[i][-1] for i in blk]
                    for i, val in zip(blk, solve(GY[sub], asarray(rhs)).tolist()):
                        lam[i] = val
            # Baumgarte force along each rise joint, s = target / (G M⁻¹ e_z).  Exact for
            # tanks on the world (e_z couples to nothing else); on a vehicle s also nudges
            # the vehicle and the other rows by an amount of the order of the residual.
            sz = [stab[tk[6]] / g[tk[6]][k + n] for n, tk in enumerate(tanks)]
            for n, tk in enumerate(tanks):
                w0, w1, w2, gx, gy = work[n]
                lr = lam[tk[6]]
                ix = tk[3]
                qfrc[ix:ix + 3] = (w0 + lr * gx, w1 + lr * gy, w2 + lr + sz[n])
            for pT, iT, row, motion in drives:
                qfrc[iT] += lam[row]

        self.__call__ = handler
        self.call = handler


def _single_tank_handler(tank: tuple, drive: tuple, beta: float, general: _Handler):
    """The handler of :func:`build`'s own model: one prescribed tank, dofs (T, x, y, z) = 0..3.

    Same equations as :class:`_Handler`, specialised for speed (it is what
    the benchmark measures).  The model's mass matrix couples only the tank
    slide with the mass's Y joint (both along Y); x and z are alone (checked
    when the model is built, see :func:`_block_pattern`), so M⁻¹ has the same
    pattern.  One ``mj_solveM`` on the unit rows e_T, e_y and the bias gives
    the needed entries of MuJoCo's M⁻¹ and M⁻¹·bias; the rest — M⁻¹ f, the 2×2
    system for the multipliers of the paraboloid row G1 = (0, −2κx, −2κy, 1)
    and the drive row G2 = (1, 0, 0, 0), and the Baumgarte force along the
    rise — is scalar arithmetic on Python floats.

    Cartesian forces (``xfrc_applied``: the viewer's perturbations, a user's
    push on a body) are rare and costly to map; while any is set, the stage is
    handed to ``general``, which maps them with ``mj_applyFT``, and its
    multipliers are copied.  The check costs a fraction of a microsecond.
    """
    _px, _py, _pz, _ix, _iy, _iz, _row, kap, ks, pm1, kc, c = tank
    _pT, _iT, _drow, motion = drive
    R = np.zeros((5, 4))
    R[:4] = np.eye(4)  # constant rows: M⁻¹ e_j, j = T, x, y, z
    bias = R[4]        # mj_rne writes the bias forces straight into the last row
    Y = np.zeros((5, 4))
    b2 = beta * beta
    lam = [0.0, 0.0]  # (paraboloid, drive) = rows (0, 1) as in _Handler
    rne = mujoco.mj_rne
    solveM = mujoco.mj_solveM
    count_nonzero = np.count_nonzero
    general_call, general_lam = general.call, general.lam

    def handler(m, d):
        if count_nonzero(d.xfrc_applied):
            general_call(m, d)
            lam[0], lam[1] = general_lam  # the same rows: (paraboloid, drive)
            return
        qfrc = d.qfrc_passive
        yT_, x, y, z = d.qpos.tolist()
        vT_, vx, vy, vz = d.qvel.tolist()
        q0, q1, q2, q3 = qfrc.tolist()
        p0, p1, p2, p3 = d.qfrc_applied.tolist()
        yT, vT, aT = motion(d.time)
        # Radial spring k_s r^(2p-1) and the linear correction spring m_s(ω² − gC/a)
        # of MODEL.md §3 (nonzero whenever C ≠ aω²/g), horizontal toward the axis;
        # damping −c̄ v_rel on all three relative velocities.
        r2 = x * x + y * y
        s = kc + (ks * r2**pm1 if pm1 else ks)
        fx = -s * x - c * vx
        fy = -s * y - c * vy
        fz = -c * vz
        gx = -2.0 * kap * x
        gy = -2.0 * kap * y
        b1 = 2.0 * kap * (vx * vx + vy * vy)
        b_stab = -2.0 * beta * (vz + gx * vx + gy * vy) - b2 * (z - kap * r2)
        b2_ = aT
        if vT == vT:
            b2_ -= 2.0 * beta * (vT_ - vT)
        if yT == yT:
            b2_ -= b2 * (yT_ - yT)
        # qfrc_bias is stale in the passive stage: recompute it.
        rne(m, d, 0, bias)
        solveM(m, d, Y, R)
        (sTT, _, sTy, _), (_, sxx, _, _), (_, _, syy, _), (_, _, _, szz), (u0, u1, u2, u3) = Y.tolist()
        # w = M⁻¹ f with f = passive + applied + spring/damping − bias.
        F0 = q0 + p0
        F2 = q2 + p2 + fy
        w0 = sTT * F0 + sTy * F2 - u0
        w1 = sxx * (q1 + p1 + fx) - u1
        w2 = sTy * F0 + syy * F2 - u2
        w3 = szz * (q3 + p3 + fz) - u3
        # h = M⁻¹ G1ᵀ; A = [[G1 h, h_T], [h_T, sTT]].
        h0 = sTy * gy
        a11 = gx * gx * sxx + gy * gy * syy + szz
        r1 = b1 - (gx * w1 + gy * w2 + w3)
        r2_ = b2_ - w0
        det = a11 * sTT - h0 * h0
        l1 = (r1 * sTT - h0 * r2_) / det
        l2 = (a11 * r2_ - h0 * r1) / det
        # Baumgarte correction along the rise only: a force s on z; G1 M⁻¹ e_z = szz and
        # G2 M⁻¹ e_z = 0, so the drive row is untouched.
        s_z = b_stab / szz
        lam[0] = l1
        lam[1] = l2
        qfrc[:] = (q0 + l2, q1 + fx + l1 * gx, q2 + fy + l1 * gy, q3 + fz + l1 + s_z)

    return handler, lam


def _block_pattern(mjm: mujoco.MjModel) -> bool:
    """True if M couples only dofs 0 (tank) and 2 (mass Y), as :func:`_single_tank_handler` assumes."""
    d = mujoco.MjData(mjm)
    mujoco.mj_forward(mjm, d)
    M = np.zeros((mjm.nv, mjm.nv))
    mujoco.mj_fullM(mjm, d, M)  # once, at build time
    mask = np.ones((4, 4), bool)
    mask[[0, 0, 2, 2], [0, 2, 0, 2]] = False
    mask[1, 1] = mask[3, 3] = False
    return bool(np.all(M[mask] == 0.0))


# -- building the MuJoCo model -----------------------------------------------------------------

@dataclass(frozen=True)
class Mount:
    """One tank to place in a combined model (see :func:`build_many`).

    Parameters
    ----------
    model : BauerModel
        The slosh mass of this tank.
    prefix : str
        Prefix of every element name of this tank (``prefix + "slosh_x"``, …);
        must be unique in the model.
    excitation : Excitation or None
        Prescribed lateral motion y_T(t) of this tank (its own slide joint on
        the world).  Must be None when ``target`` is given.
    target : str or None
        Name of a body or site of the vehicle the tank rides on (free mode:
        the tank is welded to it and moves with it).  None: the tank stands
        on the world (prescribed mode).
    pos : (3,) floats
        Offset of the tank's bottom centre from the target's (or the world's)
        origin, m, in that frame (MuJoCo axes).
    tank : CylindricalTank or None
        If given, sets the drawn liquid depth, the paraboloid vertex height
        h/2 + H1 and the nonsloshing mass m0 carried rigidly by the tank body.
    tank_mass : float or None
        Mass of the tank body, kg (> 0), overriding m0; default m0 if
        ``tank`` is given, else the slosh mass.
    """

    model: BauerModel
    prefix: str
    excitation: Excitation | None = None
    target: str | None = None
    pos: tuple = (0.0, 0.0, 0.0)
    tank: CylindricalTank | None = None
    tank_mass: float | None = None

    def __post_init__(self):
        if not isinstance(self.model, BauerModel):
            raise ValueError(f"model must be a BauerModel (got {type(self.model).__name__})")
        if not isinstance(self.prefix, str):
            raise ValueError(f"prefix must be a string (got {self.prefix!r})")
        if self.excitation is not None:
            as_excitation(self.excitation)
        if self.target is not None:
            if not isinstance(self.target, str) or not self.target:
                raise ValueError(f"target must be a body or site name (got {self.target!r})")
            if self.excitation is not None:
                raise ValueError(f"excitation must be None for a tank riding on target {self.target!r} "
                                 f"(its motion is the vehicle's)")
        pos = np.asarray(self.pos, dtype=float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"pos must be 3 finite numbers, m (got {self.pos!r})")
        object.__setattr__(self, "pos", tuple(float(p) for p in pos))
        if self.tank is not None and not isinstance(self.tank, CylindricalTank):
            raise ValueError(f"tank must be a CylindricalTank or None (got {type(self.tank).__name__})")
        if self.tank_mass is not None:
            object.__setattr__(self, "tank_mass", v.positive("tank_mass", self.tank_mass))

    @property
    def free(self) -> bool:
        return self.target is not None


def _geometry(model: BauerModel, tank: CylindricalTank | None, tank_mass: float | None):
    """(depth h, vertex height h/2 + H1, rigid-mass height, tank body mass), for drawing and mass."""
    a = model.radius
    eps = float(bessel_roots(1)[0])
    if tank is None:
        # Depth that gives ω_s in a cylinder of radius a (deep tank if none does).
        x = model.omega**2 * a / (model.gravity * eps)
        h = a * math.atanh(x) / eps if x < 0.999 else 2.0 * a
        h1 = h / 2.0 - 2.0 * a / eps * math.tanh(eps * h / (2.0 * a))
        return h, h / 2.0 + h1, h / 2.0, tank_mass if tank_mass is not None else model.mass
    h = tank.fill_height
    m0 = tank.nonsloshing_mass(1)
    return h, h / 2.0 + float(tank.slosh_height(1)), h / 2.0 + tank.nonsloshing_height(1), \
        tank_mass if tank_mass is not None else m0


def _tank_spec(mount: Mount) -> mujoco.MjSpec:
    """The tank MJCF set to ``mount``'s dimensions and masses."""
    model = mount.model
    spec = load_spec()
    a = model.radius
    h, z_vertex, z_rigid, m_tank = _geometry(model, mount.tank, mount.tank_mass)
    liquid = spec.geom("liquid")
    liquid.size = [a, h / 2.0, 0.0]
    liquid.pos = [0.0, 0.0, h / 2.0]
    rigid = spec.geom("rigid_mass")
    rigid.pos = [0.0, 0.0, z_rigid]
    rigid.size = [0.08 * a, 0.0, 0.0]
    rigid.mass = m_tank
    for name in ("vertex", "spring_anchor"):
        spec.site(name).pos = [0.0, 0.0, z_vertex]
    spec.site("vertex").size = [0.03 * a, 0.0, 0.0]
    spec.site("spring_anchor").size = [0.02 * a, 0.0, 0.0]
    spec.body("slosh").pos = [0.0, 0.0, z_vertex]
    ball = spec.geom("slosh_mass")
    ball.mass = model.mass
    ball.size = [0.06 * a, 0.0, 0.0]
    spec.body("tank").pos = list(mount.pos)
    # The file's lower limit on the rise only props the mass up when the file is
    # viewed alone; with the exact constraint it must not exist (a limit at z = 0
    # would be active at rest and add solver forces).
    spec.joint("slosh_z").limited = mujoco.mjtLimited.mjLIMITED_FALSE
    if mount.free:
        spec.delete(spec.joint("tank_slide"))
    return spec


def _copy_options(src, dst) -> None:
    # Attaching a spec whose <option> differs from the parent's makes MuJoCo warn;
    # the parent's options are the ones kept anyway.
    for name in ("timestep", "integrator", "gravity", "wind", "magnetic", "density", "viscosity",
                 "impratio", "tolerance", "ls_tolerance", "noslip_tolerance", "ccd_tolerance",
                 "iterations", "ls_iterations", "noslip_iterations", "ccd_iterations", "cone",
                 "jacobian", "solver", "disableflags", "enableflags", "disableactuator",
                 "o_margin", "o_solref", "o_solimp", "o_friction", "sdf_iterations", "sdf_initpoints",
                 "sleep_tolerance"):
        with contextlib.suppress(AttributeError, TypeError):
            setattr(dst.option, name, getattr(src.option, name))


def _vehicle_spec(vehicle) -> mujoco.MjSpec:
    if vehicle is None:
        return mujoco.MjSpec()
    if isinstance(vehicle, mujoco.MjSpec):
        return vehicle.copy()
    if isinstance(vehicle, Path) or (isinstance(vehicle, str) and not vehicle.lstrip().startswith("<")):
        path = Path(vehicle)
        if not path.is_file():
            raise ValueError(f"vehicle must be an MJCF file, an XML string or a mujoco.MjSpec "
                             f"(no file {str(path)!r})")
        return mujoco.MjSpec.from_file(str(path))
    if isinstance(vehicle, str):
        return mujoco.MjSpec.from_string(vehicle)
    raise ValueError(f"vehicle must be an MJCF file, an XML string or a mujoco.MjSpec "
                     f"(got {type(vehicle).__name__})")


def _names(spec: mujoco.MjSpec) -> set:
    elements = (list(spec.bodies) + list(spec.joints) + list(spec.geoms) + list(spec.sites)
                + list(spec.sensors) + list(spec.actuators))
    return {el.name for el in elements if el.name}


def _find_target(spec: mujoco.MjSpec, name: str):
    body = spec.body(name)
    if body is not None:
        return body.add_frame()
    site = spec.site(name)
    if site is not None:
        return site
    bodies = [b.name for b in spec.bodies if b.name and b.name != "world"]
    sites = [st.name for st in spec.sites if st.name]
    raise ValueError(f"target must name a body or site of the vehicle (got {name!r}; bodies {bodies}, "
                     f"sites {sites})")


@dataclass(frozen=True)
class _TankIndex:
    """Addresses of one tank's elements in the compiled model, looked up by name."""

    prefix: str
    px: int
    py: int
    pz: int
    ix: int
    iy: int
    iz: int
    pT: int | None
    iT: int | None
    sensor: int
    constraint_row: int
    drive_row: int | None


def _index(mjm: mujoco.MjModel, mount: Mount, row: int, drive_row: int | None) -> _TankIndex:
    p = mount.prefix

    def joint(name):
        j = mjm.joint(p + name)
        return int(j.qposadr[0]), int(j.dofadr[0])

    px, ix = joint("slosh_x")
    py, iy = joint("slosh_y")
    pz, iz = joint("slosh_z")
    pT = iT = None
    if not mount.free:
        pT, iT = joint("tank_slide")
    sensor = int(mjm.sensor(p + "slosh_force").adr[0])
    return _TankIndex(p, px, py, pz, ix, iy, iz, pT, iT, sensor, row, drive_row)


_INTEGRATOR_ENUM = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}


@dataclass(frozen=True)
class RunRecord:
    """What MuJoCo reports about one tank beyond the Trajectory, at the same times.

    Attributes
    ----------
    t : (n,) s.
    drive_force : (n,) force on the tank's slide joint that makes it follow
        y_T(t), N (the multiplier of the drive constraint); NaN for a tank
        riding on a vehicle.
    constraint_residual : (n,) z − (C/2a)(x² + y²), m (MuJoCo's own joints).
    multiplier : (n,) the paraboloid constraint's multiplier, N (the force
        along its gradient (−2κx, −2κy, 1)).
    """

    t: np.ndarray
    drive_force: np.ndarray
    constraint_residual: np.ndarray
    multiplier: np.ndarray


class MultiSimulation:
    """A compiled MuJoCo model with one or more slosh tanks (see :func:`build_many`).

    Attributes
    ----------
    model : mujoco.MjModel
    data : mujoco.MjData
    mounts : tuple of Mount
    timestep : float
        Longest step, s; runs shorten it so output samples fall on steps.
    records : dict
        After :meth:`run`: prefix → :class:`RunRecord`.
    """

    def __init__(self, mounts, *, vehicle=None, timestep=None, integrator="RK4"):
        mounts = tuple(mounts)
        if not mounts:
            raise ValueError("mounts must hold at least one Mount (got none)")
        for mt in mounts:
            if not isinstance(mt, Mount):
                raise ValueError(f"mounts must be Mount objects (got {type(mt).__name__})")
        prefixes = [mt.prefix for mt in mounts]
        dup = sorted({p for p in prefixes if prefixes.count(p) > 1})
        if dup:
            where = [n for n, p in enumerate(prefixes) if p == dup[0]]
            raise ValueError(f"prefix must be unique per tank, each used by one mount only (got {dup[0]!r} "
                             f"for mounts {where}; prefixes {prefixes})")
        if vehicle is None and any(mt.free for mt in mounts):
            raise ValueError("vehicle must be given for a Mount with a target (got vehicle=None)")
        v.choice("integrator", integrator, INTEGRATORS)
        self.mounts = mounts
        self.excitations = tuple(as_excitation(mt.excitation) for mt in mounts)
        self.timestep = _check_timestep([mt.model for mt in mounts], timestep, self.excitations)
        self.integrator = integrator

        single = vehicle is None and len(mounts) == 1 and mounts[0].prefix == ""
        if not single:
            empty = [n for n, mt in enumerate(mounts) if not mt.prefix]
            if empty:
                raise ValueError(f"prefix must be non-empty for a tank in a combined model (mount {empty[0]} has '')")
        parent = _tank_spec(mounts[0]) if single else _vehicle_spec(vehicle)
        if vehicle is None:
            g = {mt.model.gravity for mt in mounts}
            if len(g) > 1:
                raise ValueError(f"gravity must be the same for every tank of one model (got {sorted(g)})")
            parent.option.gravity = [0.0, 0.0, -g.pop()]
        parent.option.timestep = self.timestep
        parent.option.integrator = _INTEGRATOR_ENUM[integrator]
        existing = _names(parent)
        for mt in () if single else mounts:
            child = _tank_spec(mt)
            clash = sorted(existing & {mt.prefix + name for name in _names(child)})
            if clash:
                raise ValueError(f"prefix must make the tank's names unique: {mt.prefix!r} gives {clash[0]!r}, "
                                 f"which the vehicle already has")
            _copy_options(parent, child)
            holder = parent.worldbody.add_frame() if mt.target is None else _find_target(parent, mt.target)
            holder.attach_body(child.body("tank"), mt.prefix, "")
        self.model = _passive.compile_spec(parent)
        self.data = mujoco.MjData(self.model)
        self._build_handler()

    # -- set-up ---------------------------------------------------------------------------------
    def _build_handler(self):
        mjm = self.model
        tanks, drives, index = [], [], []
        n_tanks = len(self.mounts)
        row_drive = n_tanks
        for n, mt in enumerate(self.mounts):
            dr = None
            if not mt.free:
                dr = row_drive
                row_drive += 1
            ix = _index(mjm, mt, n, dr)
            index.append(ix)
            bm = mt.model
            tanks.append((ix.px, ix.py, ix.pz, ix.ix, ix.iy, ix.iz, n, bm.curvature, bm.spring_constant,
                          bm.order - 1, bm.correction_stiffness, bm.damping_coefficient))
            if dr is not None:
                drives.append((ix.pT, ix.iT, dr, _motion_function(self.excitations[n])))
        self.index = tuple(index)
        beta = BAUMGARTE * max(_fastest(mt.model, ex) for mt, ex in zip(self.mounts, self.excitations))
        # Constraint rows grouped by kinematic tree: rows in different trees are
        # decoupled in G M⁻¹ Gᵀ (the mass matrix is block diagonal by tree).
        row_tree = {}
        for n, ix in enumerate(index):
            tree = int(mjm.body_rootid[mjm.dof_bodyid[ix.ix]])
            row_tree[ix.constraint_row] = tree
            if ix.drive_row is not None:
                row_tree[ix.drive_row] = tree
        blocks = {}
        for row in sorted(row_tree):
            blocks.setdefault(row_tree[row], []).append(row)
        generic = _Handler(mjm.nv, mjm.nu, tanks, drives, beta, external=True, blocks=list(blocks.values()))
        t0 = tanks[0]
        if (n_tanks == 1 and drives and mjm.nv == 4 and mjm.nq == 4 and mjm.nu == 0
                and t0[:6] == (1, 2, 3, 1, 2, 3) and drives[0][:2] == (0, 0) and _block_pattern(mjm)):
            call, lam = _single_tank_handler(t0, drives[0], beta, generic)
        else:
            call, lam = generic.call, generic.lam
        self._call = call
        self._lam = lam
        _passive.register(mjm, call)
        self.records = {}

    @contextlib.contextmanager
    def installed(self):
        """Install the passive callback for manual stepping (``mujoco.mj_step`` inside the block).

        Do not compile models inside the block except through
        ``sloshsim._passive.compile_spec``: MuJoCo refuses to compile while a
        Python callback is installed.
        """
        with _passive.installed():
            yield self

    def step(self, nstep: int = 1) -> None:
        """Advance ``nstep`` steps of the current timestep with the callback installed."""
        nstep = v.integer_at_least("nstep", nstep, 1)
        with _passive.installed():
            mujoco.mj_step(self.model, self.data, nstep)

    # -- state ----------------------------------------------------------------------------------
    def reset(self, initial=None) -> None:
        """Reset MuJoCo's data and put each slosh mass at ``initial`` (one spec or a dict by prefix).

        ``initial`` takes the presets and 4-vectors of
        :func:`sloshsim.reference.initial_state`.  A prescribed tank starts at
        y_T(0), ẏ_T(0) (0 where the excitation does not give them).
        """
        m, d = self.model, self.data
        if isinstance(initial, dict):
            unknown = sorted(set(initial) - {mt.prefix for mt in self.mounts})
            if unknown:
                raise ValueError(f"initial must be keyed by tank prefixes {[mt.prefix for mt in self.mounts]} "
                                 f"(got unknown {unknown})")
        mujoco.mj_resetData(m, d)
        m.opt.timestep = self.timestep
        for mt, ix, ex in zip(self.mounts, self.index, self.excitations):
            spec = initial.get(mt.prefix) if isinstance(initial, dict) else initial
            s = initial_state(mt.model, spec)
            a = mt.model.radius
            eta, zeta, de, dz = (float(x) for x in s)
            d.qpos[ix.px] = a * zeta
            d.qpos[ix.py] = a * eta
            d.qpos[ix.pz] = 0.5 * mt.model.C * a * (eta * eta + zeta * zeta)
            d.qvel[ix.ix] = a * dz
            d.qvel[ix.iy] = a * de
            d.qvel[ix.iz] = mt.model.C * a * (eta * de + zeta * dz)
            if ix.pT is not None:
                yT, vT, _ = _motion_function(ex)(0.0)
                d.qpos[ix.pT] = yT if math.isfinite(yT) else 0.0
                d.qvel[ix.iT] = vT if math.isfinite(vT) else 0.0

    def _sample(self, buf, i):
        d = self.data
        qpos, qvel, sens = d.qpos, d.qvel, d.sensordata
        lam = self._lam
        for n, (mt, ix) in enumerate(zip(self.mounts, self.index)):
            a = mt.model.radius
            x, y, z = qpos[ix.px], qpos[ix.py], qpos[ix.pz]
            b = buf[n]
            b["state"][i] = (y / a, x / a, qvel[ix.iy] / a, qvel[ix.ix] / a)
            b["vertical"][i] = z
            fs = sens[ix.sensor:ix.sensor + 3]
            # The sensor gives the force of the tank on the mass; the Trajectory wants
            # the force of the mass on the tank, columns (paper y, paper z, up).
            b["force"][i] = (-fs[1], -fs[0], -fs[2])
            b["residual"][i] = z - mt.model.curvature * (x * x + y * y)
            b["multiplier"][i] = lam[ix.constraint_row]
            b["drive"][i] = lam[ix.drive_row] if ix.drive_row is not None else np.nan

    def _trajectories(self, t, buf, n_done, meta):
        out = {}
        for n, (mt, ex) in enumerate(zip(self.mounts, self.excitations)):
            b = buf[n]
            sl = slice(0, n_done)
            tr = assemble(mt.model, ex if not mt.free else Still(), t[sl], b["state"][sl], engine="mujoco",
                          vertical=b["vertical"][sl], force=b["force"][sl], meta=dict(meta, prefix=mt.prefix))
            out[mt.prefix] = tr
            self.records[mt.prefix] = RunRecord(t=t[sl].copy(), drive_force=b["drive"][sl].copy(),
                                                constraint_residual=b["residual"][sl].copy(),
                                                multiplier=b["multiplier"][sl].copy())
        return out

    def _divergence(self, i):
        """Reason the state at sample i is outside the model's domain, or None."""
        d = self.data
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > self._badqacc:
            return "MuJoCo reported a non-finite acceleration (it resets the state then)"
        for mt, ix in zip(self.mounts, self.index):
            x, y = d.qpos[ix.px], d.qpos[ix.py]
            vals = (x, y, d.qpos[ix.pz], d.qvel[ix.ix], d.qvel[ix.iy], d.qvel[ix.iz])
            if not all(math.isfinite(float(q)) for q in vals):
                return f"non-finite state of tank {mt.prefix!r}"
            if x * x + y * y > mt.model.radius**2:
                return f"the slosh mass of tank {mt.prefix!r} passed the tank wall (|r| > a)"
        return None

    def run_all(self, duration: float, *, t_eval=None, initial=None) -> dict:
        """Run from t = 0 to ``duration``; returns prefix → :class:`~sloshsim.Trajectory`.

        Parameters
        ----------
        duration : float
            s (> 0).
        t_eval : (n,) array, optional
            Output times in [0, duration], strictly increasing; default 50 per
            shortest period (as the reference).  MuJoCo steps exactly onto each
            sample: an interval Δ between samples is covered by ⌈Δ/timestep⌉
            equal steps, so no output is interpolated.
        initial : str, 4 floats, dict, optional
            Start of every slosh mass (or a dict prefix → start), as
            :func:`sloshsim.reference.initial_state`.

        Raises
        ------
        SloshDivergence
            Non-finite state or a mass beyond the wall; the trajectory up to the
            last good sample (of the first tank) is attached, and
            :attr:`records` and the exception's ``trajectories`` hold all tanks.
        """
        duration = v.positive("duration", duration)
        if t_eval is None:
            fastest = max(range(len(self.mounts)),
                          key=lambda n: _fastest(self.mounts[n].model, self.excitations[n]))
            t_eval = default_t_eval(self.mounts[fastest].model, self.excitations[fastest], duration)
        else:
            t_eval = check_t_eval(t_eval, 0.0, duration)
        self.reset(initial)
        m, d = self.model, self.data
        n = len(t_eval)
        buf = [{"state": np.empty((n, 4)), "vertical": np.empty(n), "force": np.empty((n, 3)),
                "residual": np.empty(n), "multiplier": np.empty(n), "drive": np.empty(n)}
               for _ in self.mounts]
        self._badqacc = d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
        dt_max = self.timestep
        meta = {"timestep": dt_max, "integrator": self.integrator}
        t_prev = 0.0
        done = 0
        reason = None
        try:
            with _passive.installed():
                for i, ti in enumerate(t_eval):
                    gap = ti - t_prev
                    if gap > 0.0:
                        nstep = max(1, math.ceil(gap / dt_max * (1.0 - 1e-12)))
                        m.opt.timestep = gap / nstep
                        mujoco.mj_step(m, d, nstep)
                        # Land exactly on the sample (the sum of nstep steps rounds).
                        d.time = float(ti)
                    t_prev = float(ti)
                    # Sensors and multipliers of the sampled state itself.
                    mujoco.mj_forward(m, d)
                    reason = self._divergence(i)
                    if reason is not None:
                        break
                    self._sample(buf, i)
                    done = i + 1
        finally:
            m.opt.timestep = dt_max
        trajectories = self._trajectories(t_eval, buf, done, meta)
        if reason is not None:
            first = trajectories[self.mounts[0].prefix]
            err = SloshDivergence(reason, float(t_eval[done] if done < n else t_eval[-1]), first)
            err.trajectories = trajectories
            raise err
        return trajectories


class Simulation(MultiSimulation):
    """One tank with prescribed lateral motion: :func:`build`'s result.

    Attributes
    ----------
    model : mujoco.MjModel
        Compiled model; elements named as in ``mjcf/tank.xml`` (no prefix).
    data : mujoco.MjData
    bauer : BauerModel
    excitation : Excitation
    timestep : float
        Longest RK4 step, s.
    record : RunRecord or None
        After :meth:`run`: drive force, constraint residual and multiplier.

    Notes
    -----
    The multipliers take in ``qfrc_applied`` and ``xfrc_applied`` (such as the
    viewer's mouse perturbations): while a Cartesian force is set, the
    specialised callback of this model hands the stage to the general one.
    Divergence (non-finite state, the mass beyond the wall) is detected at the
    output samples.
    """

    def __init__(self, model: BauerModel, excitation=None, *, timestep=None, integrator="RK4", tank=None,
                 tank_mass=None):
        if not isinstance(model, BauerModel):
            raise ValueError(f"model must be a BauerModel (got {type(model).__name__})")
        excitation = as_excitation(excitation)
        super().__init__([Mount(model, "", excitation=excitation, tank=tank, tank_mass=tank_mass)],
                         timestep=timestep, integrator=integrator)
        self.bauer = model
        self.excitation = excitation

    @property
    def record(self) -> RunRecord | None:
        return self.records.get("")

    def run(self, duration: float, *, t_eval=None, initial=None):
        """Run from t = 0 to ``duration`` (s); returns a :class:`~sloshsim.Trajectory` (engine "mujoco").

        Same arguments and output times as :func:`sloshsim.reference.simulate`
        (see :meth:`MultiSimulation.run_all`).  ``vertical`` is MuJoCo's Z joint,
        ``force`` its force sensor (negated: the mass on the tank).
        """
        return self.run_all(duration, t_eval=t_eval, initial=initial)[""]


def build(model, excitation=None, *, timestep=None, integrator="RK4", tank=None, tank_mass=None):
    """Compile the MuJoCo analog of one slosh mass in a tank moving by ``excitation``.

    Parameters
    ----------
    model : BauerModel
        (A comparison model with a registered engine is handed to it; see
        :func:`register_engine`.)
    excitation : Excitation or None
        Prescribed tank displacement y_T(t) along MuJoCo Y (None: standing still).
    timestep : float, optional
        Longest step, s; default :func:`default_timestep`, 2π / (400 ω_max)
        with ω_max = max(ω_s √(1 + α), Ω_max).  Over 1/20 of the natural
        period: ValueError.
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}
        MuJoCo integrator; the accuracy figures hold for RK4.
    tank : CylindricalTank, optional
        Draws the liquid depth and puts the nonsloshing mass on the tank body.
    tank_mass : float, optional
        Tank body mass, kg (it changes the drive force only).

    Returns
    -------
    Simulation
    """
    foreign = _foreign_engine(model)
    if foreign is not None:
        builder = foreign[0]
        if builder is None:
            raise ValueError(f"model of kind {model.kind!r} has a one-call MuJoCo engine only: "
                             f"use sloshsim.analog.simulate")
        return builder(model, excitation, timestep=timestep, integrator=integrator)
    return Simulation(model, excitation, timestep=timestep, integrator=integrator, tank=tank, tank_mass=tank_mass)


def build_many(mounts, *, vehicle=None, timestep=None, integrator="RK4") -> MultiSimulation:
    """Several tanks in one MuJoCo model, prescribed or riding on a vehicle.

    Parameters
    ----------
    mounts : sequence of Mount
        One per tank; prefixes must be unique.
    vehicle : str, pathlib.Path or mujoco.MjSpec, optional
        The user's model (an MJCF file, an XML string, or a spec, which is
        copied); mounts with a ``target`` are attached to its body or site of
        that name.  Its options (gravity, …) are kept, except the timestep and
        integrator, which are set as in :func:`build`.
    timestep, integrator
        As :func:`build`; the default timestep is the shortest over the tanks.

    Returns
    -------
    MultiSimulation
        ``run_all`` gives prefix → Trajectory.

    Notes
    -----
    The paraboloid multipliers account for passive, applied (``qfrc_applied``,
    ``xfrc_applied``) and actuator forces and for the vehicle's own dynamics
    through MuJoCo's mass matrix.  Forces of MuJoCo's constraint solver
    (contacts, equalities, limits of the vehicle) are computed after the
    passive stage, so the multiplier cannot see them: while they act, the
    constraint is held by the Baumgarte terms alone.
    """
    return MultiSimulation(mounts, vehicle=vehicle, timestep=timestep, integrator=integrator)


def simulate(model, excitation=None, duration: float = None, *, t_eval=None, initial=None, timestep=None,
             integrator="RK4", tank=None):
    """One-call form: ``build(model, excitation, ...).run(duration, ...)``.

    Returns
    -------
    Trajectory
        engine ``"mujoco"``; comparable sample by sample with
        :func:`sloshsim.reference.simulate` for the same ``t_eval``.
    """
    if duration is None:
        raise ValueError("duration must be given, a finite number > 0 (s)")
    duration = v.positive("duration", duration)
    foreign = _foreign_engine(model)
    if foreign is not None:
        builder, simulator = foreign
        if simulator is not None:
            return simulator(model, excitation, duration, t_eval=t_eval, initial=initial, timestep=timestep)
        return builder(model, excitation, timestep=timestep, integrator=integrator).run(
            duration, t_eval=t_eval, initial=initial)
    sim = Simulation(model, excitation, timestep=timestep, integrator=integrator, tank=tank)
    return sim.run(duration, t_eval=t_eval, initial=initial)
