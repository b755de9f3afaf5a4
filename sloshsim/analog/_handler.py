"""The passive-stage physics of the analog (docs/analog.md §2–§3): a Python callback.

Per slosh mass: the radial spring k r^(2p−1) and the linear correction spring
m(ω² − gC/a) toward the axis, damping −(c + c_d |v_rel|) v_rel on its three
relative velocities (viscous and quadratic), and its paraboloid z = κ(x² + y²) (κ = C/2a) as an exact bilateral
constraint.  Per prescribed tank: drive rows that make its slide follow y(t)
and its hinge φ(t), evaluated at the stage time ``d.time``.  With f every
non-constraint force (passive, applied, actuator, external, minus the bias
recomputed by ``mj_rne``), the multipliers solve (G M⁻¹ Gᵀ) λ = b − G M⁻¹ f.
Baumgarte's correction −2βφ̇ − β²φ of each paraboloid is then applied as a
force s along that mass's rise joint, with the drive rows kept exact: the
second system [G M⁻¹ E, G M⁻¹ G_dᵀ] (s, Δλ_d) = (stab, 0) (E the rise joints'
unit rows).  One ``mj_solveM`` on the rows of G, E and f gives every product.
"""

from __future__ import annotations

from math import sqrt

import mujoco
import numpy as np

from .._motionfn import scalar_motion
from .._passive import PassiveCallback
from ._config import PassiveConfig

__all__ = ["Handler", "single_tank_handler", "block_pattern"]


class Handler:
    """Adds the slosh forces and constraint multipliers of every tank of one model.

    Parameters
    ----------
    nv, nu : the model's sizes.
    config : the rows (:class:`~sloshsim.analog._config.PassiveConfig`).  Each
        drive's coordinate follows ``scalar_motion(excitation)(t)`` = (x, ẋ, ẍ)
        (NaN components are left out of its Baumgarte terms).

    Holds no reference to the MjModel (so that the model can be collected and
    its registration dropped).  Buffers are allocated once.
    """

    def __init__(self, nv: int, nu: int, config: PassiveConfig) -> None:
        n_p = len(config.masses)
        self.k = k = config.rows
        beta = config.beta
        R = np.zeros((k + n_p + 1, nv))  # rows: G (k), e_z of each mass (n_p), then f
        Y = np.zeros_like(R)
        GY = np.zeros((k, k + n_p + 1))
        bias = np.zeros(nv)
        for n, mc in enumerate(config.masses):
            if mc.row != n:
                raise ValueError("paraboloid rows must come first, in the order of the masses")
            R[mc.row, mc.dofadr + 2] = 1.0
            R[k + n, mc.dofadr + 2] = 1.0
        for dc in config.drives:
            R[dc.row, dc.dofadr] = 1.0
        self.lam: list[float] = [0.0] * k
        lam = self.lam
        b = [0.0] * k
        stab = [0.0] * k
        row_blocks = [sorted(blk) for blk in config.blocks] if config.blocks else [list(range(k))]
        # Per block: its rows, and the unknowns of the Baumgarte stage (e_z columns of its
        # paraboloid rows, drive rows), in the same order as the rows.
        plans = []
        for blk in row_blocks:
            cols = [k + r if r < n_p else r for r in blk]
            plans.append((blk, cols, np.ix_(blk, blk), np.ix_(blk, cols)))
        G = R[:k]
        f = R[k + n_p]
        YT = Y.T
        b2 = beta * beta
        # Per mass, set by each call before it is read: (w0, w1, w2, gx, gy).
        work: list[tuple[float, float, float, float, float]] = [(0.0, 0.0, 0.0, 0.0, 0.0)] * n_p
        # The records' fields as flat tuples, for the loops below (unpacking beats attribute access).
        masses = tuple(
            (mc.qposadr, mc.dofadr, mc.row, mc.curvature, mc.spring, mc.exponent, mc.correction, mc.damping, mc.drag)
            for mc in config.masses
        )
        drives = tuple((dc.qposadr, dc.dofadr, dc.row, scalar_motion(dc.excitation)) for dc in config.drives)
        rne = mujoco.mj_rne
        solveM = mujoco.mj_solveM
        fwd_actuation = mujoco.mj_fwdActuation
        apply_ft = mujoco.mj_applyFT
        subtract, add, dot = np.subtract, np.add, np.dot
        solve, asarray, flatnonzero, np_any = np.linalg.solve, np.asarray, np.flatnonzero, np.any
        zeros_drive = [0.0] * k

        def handler(m: mujoco.MjModel, d: mujoco.MjData) -> None:
            qpos = d.qpos
            qvel = d.qvel
            qfrc = d.qfrc_passive
            for n, (qx, dx, row, kap, ks, pm1, kc, c, cd) in enumerate(masses):
                x, y, z = qpos[qx : qx + 3].tolist()
                vx, vy, vz = qvel[dx : dx + 3].tolist()
                q0, q1, q2 = qfrc[dx : dx + 3].tolist()
                r2 = x * x + y * y
                # Radial spring k_s r^(2p-1) plus the linear correction spring m(ω² − gC/a) of
                # docs/model.md §3 (zero when C = aω²/g), both horizontal toward the axis; damping
                # −c̄ v_rel on all three relative velocities, and the drag −c_d |v_rel| v_rel
                # (c_d = m δ/a) with it: c̄ + c_d |v_rel| (skipped when c_d = 0).
                if cd:
                    c = c + cd * sqrt(vx * vx + vy * vy + vz * vz)
                s = kc + (ks * r2**pm1 if pm1 else ks)
                w0 = q0 - s * x - c * vx
                w1 = q1 - s * y - c * vy
                w2 = q2 - c * vz
                qfrc[dx : dx + 3] = (w0, w1, w2)
                gx = -2.0 * kap * x
                gy = -2.0 * kap * y
                G[row, dx] = gx
                G[row, dx + 1] = gy
                work[n] = (w0, w1, w2, gx, gy)
                # φ = z − κr²;  φ̈ = G q̈ − 2κ|v_h|²: the exact rows ask φ̈ = 0, the Baumgarte
                # part −2βφ̇ − β²φ goes along the rise (module docstring).
                phi = z - kap * r2
                phid = vz + gx * vx + gy * vy
                b[row] = 2.0 * kap * (vx * vx + vy * vy)
                stab[row] = -2.0 * beta * phid - b2 * phi
            if drives:
                t = d.time
                for qa, dof, row, motion in drives:
                    # The prescribed coordinate at this RK4 stage's own time.
                    xT, vT, aT = motion(t)
                    rhs = aT
                    if vT == vT:  # not NaN
                        rhs -= 2.0 * beta * (qvel.item(dof) - vT)
                    if xT == xT:
                        rhs -= b2 * (qpos.item(qa) - xT)
                    b[row] = rhs
            # qfrc_bias is stale in the passive stage: recompute it.
            rne(m, d, 0, bias)
            subtract(qfrc, bias, out=f)
            add(f, d.qfrc_applied, out=f)
            if nu:
                # Actuator forces come after the passive stage; compute them now (idempotent).
                fwd_actuation(m, d)
                add(f, d.qfrc_actuator, out=f)
            xfrc = d.xfrc_applied
            if xfrc.any():
                xipos = d.xipos
                for body in flatnonzero(np_any(xfrc, axis=1)).tolist():
                    apply_ft(m, d, xfrc[body, :3], xfrc[body, 3:], xipos[body], body, f)
            solveM(m, d, Y, R)
            dot(G, YT, out=GY)
            g = GY.tolist()
            extra = zeros_drive[:]  # Baumgarte unknowns: s per paraboloid row, Δλ per drive row
            # Rows of different kinematic trees do not couple (G M⁻¹ Gᵀ is block diagonal):
            # solve each block, in closed form up to 2×2.
            for blk, cols, sub, sub2 in plans:
                if len(blk) == 1:
                    i = blk[0]
                    lam[i] = (b[i] - g[i][-1]) / g[i][i]
                    extra[i] = stab[i] / g[i][cols[0]]
                elif len(blk) == 2:
                    i, j = blk
                    gi, gj = g[i], g[j]
                    r0 = b[i] - gi[-1]
                    r1 = b[j] - gj[-1]
                    a00, a01, a10, a11 = gi[i], gi[j], gj[i], gj[j]
                    det = a00 * a11 - a01 * a10
                    lam[i] = (r0 * a11 - a01 * r1) / det
                    lam[j] = (a00 * r1 - a10 * r0) / det
                    ci, cj = cols
                    a00, a01, a10, a11 = gi[ci], gi[cj], gj[ci], gj[cj]
                    s0, s1 = stab[i], stab[j]
                    det = a00 * a11 - a01 * a10
                    extra[i] = (s0 * a11 - a01 * s1) / det
                    extra[j] = (a00 * s1 - a10 * s0) / det
                else:
                    rhs_blk = [b[i] - g[i][-1] for i in blk]
                    for i, val in zip(blk, solve(GY[sub], asarray(rhs_blk)).tolist()):
                        lam[i] = val
                    for i, val in zip(blk, solve(GY[sub2], asarray([stab[i] for i in blk])).tolist()):
                        extra[i] = val
            for n, (_qx, dx, row, *_rest) in enumerate(masses):
                w0, w1, w2, gx, gy = work[n]
                lr = lam[row]
                qfrc[dx : dx + 3] = (w0 + lr * gx, w1 + lr * gy, w2 + lr + extra[row])
            for _q, dof, row, _m in drives:
                lam[row] += extra[row]
                qfrc[dof] += lam[row]

        self.call: PassiveCallback = handler


def single_tank_handler(config: PassiveConfig, general: Handler) -> tuple[PassiveCallback, list[float]]:
    """The handler of :func:`~sloshsim.analog.build`'s translating one-mass model, dofs (T, x, y, z) = 0..3.

    Same equations as :class:`Handler`, specialised for speed (it is what the
    benchmark measures).  The model's mass matrix couples only the tank slide
    with the mass's Y joint (both along Y); x and z are alone (checked when the
    model is built, see :func:`block_pattern`), so M⁻¹ has the same pattern.
    One ``mj_solveM`` on the unit rows e_T, e_x, e_y, e_z and the bias gives the
    needed entries of MuJoCo's M⁻¹ and M⁻¹·bias; the rest — M⁻¹ f, the 2×2
    system for the multipliers of the paraboloid row G1 = (0, −2κx, −2κy, 1)
    and the drive row G2 = (1, 0, 0, 0), and the Baumgarte force along the
    rise — is scalar arithmetic on Python floats.

    Cartesian forces (``xfrc_applied``: the viewer's perturbations, a user's
    push on a body) are rare and costly to map; while any is set, the stage is
    handed to ``general``, which maps them with ``mj_applyFT``, and its
    multipliers are copied.  The check costs a fraction of a microsecond.
    """
    (mass,) = config.masses
    (drive,) = config.drives
    kap, ks, pm1, kc, c0, cd = (
        mass.curvature,
        mass.spring,
        mass.exponent,
        mass.correction,
        mass.damping,
        mass.drag,
    )
    motion = scalar_motion(drive.excitation)
    beta = config.beta
    R = np.zeros((5, 4))
    R[:4] = np.eye(4)  # constant rows: M⁻¹ e_j, j = T, x, y, z
    bias = R[4]  # mj_rne writes the bias forces straight into the last row
    Y = np.zeros((5, 4))
    b2 = beta * beta
    lam = [0.0, 0.0]  # (paraboloid, drive) = rows (0, 1) as in Handler
    rne = mujoco.mj_rne
    solveM = mujoco.mj_solveM
    count_nonzero = np.count_nonzero
    general_call, general_lam = general.call, general.lam

    def handler(m: mujoco.MjModel, d: mujoco.MjData) -> None:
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
        # of docs/model.md §3 (nonzero whenever C ≠ aω²/g), horizontal toward the axis;
        # damping −(c̄ + c_d |v_rel|) v_rel on all three relative velocities (c_d: the drag).
        c = c0 + cd * sqrt(vx * vx + vy * vy + vz * vz) if cd else c0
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


def block_pattern(mjm: mujoco.MjModel) -> bool:
    """True if M couples only dofs 0 (tank) and 2 (mass Y), as :func:`single_tank_handler` assumes."""
    d = mujoco.MjData(mjm)
    mujoco.mj_forward(mjm, d)
    M = np.zeros((mjm.nv, mjm.nv))
    mujoco.mj_fullM(mjm, d, M)  # once, at build time
    mask = np.ones((4, 4), bool)
    mask[[0, 0, 2, 2], [0, 2, 0, 2]] = False
    mask[1, 1] = mask[3, 3] = False
    return bool(np.all(M[mask] == 0.0))
