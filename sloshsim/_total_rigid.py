"""The reference engine of the total liquid system under any rigid motion (docs/rigid_motion.md).

:mod:`sloshsim.total` hands a :class:`~sloshsim.RigidMotion` here when it moves more
than y and pitch (or the model's ``general_motion`` asks for it).  The equations are
the generated :mod:`sloshsim._rigid_eqs` (derived in :mod:`sloshsim._derivation_rigid`),
written in the tank frame with the drive (f, Ω, Ω̇): the pivot's specific force, the
body's angular velocity and acceleration.  The state is (η_n, ζ_n, η̇_n, ζ̇_n) per mode,
then, if I_s > 0, the sphere's orientation relative to the tank as a unit quaternion
(w, x, y, z; sphere frame → tank frame) and its angular velocity relative to the tank
in its own frame, ω_r (the ball joint's qpos and qvel in MuJoCo).

The sphere is the body MuJoCo builds (``analog/_spec.py``): inertia
J_s = diag(I_s, I_s, J_z) in its own frame, J_z = :func:`sphere_axial_inertia`,
centred at the c.g., and the isotropic damper −c_s ω_r:

    J_s ẇ + w × J_s w = −c_s ω_r,   w = Qᵀ Ω + ω_r,   Q̇ = Q [ω_r]×,
    so  ω̇_r = ẇ − Qᵀ Ω̇ + ω_r × (Qᵀ Ω).

m0 is a point mass at (0, 0, H0) and a rigid body of inertia J0 = diag(I0, I0, 0) in
the tank frame: its moment on the tank is −(J0 Ω̇ + Ω × J0 Ω).  The sphere's moment
on the tank is its damper's, +c_s Q ω_r.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np

from . import _rigid_eqs as eqs
from ._typing import ArrayLike, FloatArray
from .dynamics import energy as mode_energy
from .rigid import AXES, RigidMotion

if TYPE_CHECKING:
    from .model import BauerModel, LiquidModel

__all__ = [
    "SPHERE_TOKEN",
    "sphere_axial_inertia",
    "state_size",
    "sphere_slice",
    "drive",
    "drive_arrays",
    "make_rhs",
    "mode_accelerations",
    "reactions",
    "fields",
]

#: The least axial inertia of the sphere, relative to m a² (MuJoCo's token inertia, ``analog._spec.TOKEN``).
SPHERE_TOKEN = 1e-9

_Params: TypeAlias = tuple[float, float, float, float, float, float, float, int, float]
#: (fx, fy, fz, Ωx, Ωy, Ωz, Ω̇x, Ω̇y, Ω̇z), tank frame.
_Drive: TypeAlias = tuple[float, float, float, float, float, float, float, float, float]


def _params(mode: BauerModel, pivot: float) -> _Params:
    return (mode.radius, mode.C, mode.height, pivot, mode.omega, mode.alpha, mode.gamma, mode.order, mode.gravity)


def sphere_axial_inertia(liquid: LiquidModel) -> float:
    """The sphere's inertia about the tank axis, kg m², as MuJoCo's body has it.

    min(polar_inertia, 2 I_s) (one body's inertias must satisfy A + B ≥ C), but at least
    c_s / ω_max, ω_max the fastest of the modes (ω_n √(1 + α_n)) and of c_s / I_s: the
    damper then turns the sphere about the axis no faster than the model's fastest rate,
    and an explicit step that resolves the modes resolves it (a ``polar_inertia`` of 0,
    the default of a model built by hand, would leave the token 1e-9 m a² and c_s / J
    some 1e8 /s: MuJoCo blows up, the reference engine crawls).  Lateral motion and pitch
    never turn the sphere about the axis, so the floor shows only under roll or yaw, where
    the sphere's axial moment is then c_s times its relative rate, below c_s / ω_max · Ω̇.
    At least :data:`SPHERE_TOKEN` m a² when c_s = 0.
    """
    token = SPHERE_TOKEN * liquid.mass * liquid.radius**2
    floor = 0.0
    if liquid.sphere_damping > 0.0 and liquid.sphere_inertia > 0.0:
        w = max(m.omega * math.sqrt(1.0 + max(m.alpha, 0.0)) for m in liquid.modes)
        w = max(w, liquid.sphere_damping / liquid.sphere_inertia)
        floor = liquid.sphere_damping / w
    return max(min(liquid.polar_inertia, 2.0 * liquid.sphere_inertia), floor, token)


def state_size(liquid: LiquidModel) -> int:
    """4 per mode, plus 7 for the sphere (quaternion, relative rate) when I_s > 0."""
    return 4 * liquid.n_modes + (7 if liquid.sphere_inertia > 0.0 else 0)


def sphere_slice(liquid: LiquidModel) -> slice:
    """Where the sphere's 7 numbers sit in the state."""
    return slice(4 * liquid.n_modes, 4 * liquid.n_modes + 7)


# -- the drive --------------------------------------------------------------------------------------
def _rot(axis: int, sign: float, a: float) -> tuple[tuple[float, ...], ...]:
    c, s = math.cos(a), sign * math.sin(a)
    if axis == 0:
        return ((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c))
    if axis == 1:
        return ((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c))
    return ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))


def _mat(A: Sequence[Sequence[float]], B: Sequence[Sequence[float]]) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)) for i in range(3))


def _tmul(A: Sequence[Sequence[float]], v: Sequence[float]) -> list[float]:
    """Aᵀ v."""
    return [A[0][i] * v[0] + A[1][i] * v[1] + A[2][i] * v[2] for i in range(3)]


def _cross(a: Sequence[float], b: Sequence[float]) -> list[float]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


#: The gimbal in the order of rigid.GIMBAL: (index in AXES, axis, sign): roll about +Z, pitch about −X, yaw about +Y.
_CHAIN = ((AXES.index("roll"), 2, 1.0), (AXES.index("pitch"), 0, -1.0), (AXES.index("yaw"), 1, 1.0))


def drive(motion: RigidMotion, gravity: float) -> Callable[[float], _Drive]:
    """``t -> (f, Ω, Ω̇)`` in plain floats (tank frame): :meth:`RigidMotion.body_kinematics`, scalar."""
    comps = motion.scalar_components()

    def at(t: float) -> _Drive:
        vals = [c(t) for c in comps]
        R: tuple[tuple[float, ...], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
        W = [0.0, 0.0, 0.0]
        Wd = [0.0, 0.0, 0.0]
        for k, axis, sign in _CHAIN:
            a, ad, add = vals[k]
            Rk = _rot(axis, sign, a)
            W_in = _tmul(Rk, W)
            Wd = _tmul(Rk, Wd)
            ex = [0.0, 0.0, 0.0]
            ex[axis] = sign
            ew = _cross(ex, W_in)
            Wd = [Wd[i] - ad * ew[i] + add * ex[i] for i in range(3)]
            W = [W_in[i] + ad * ex[i] for i in range(3)]
            R = _mat(R, Rk)
        f = _tmul(R, [vals[0][2], vals[1][2], vals[2][2] + gravity])
        return (f[0], f[1], f[2], W[0], W[1], W[2], Wd[0], Wd[1], Wd[2])

    return at


_Columns: TypeAlias = tuple[
    FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray
]


def _drive_columns(motion: RigidMotion, t: ArrayLike, gravity: float) -> _Columns:
    f, W, Wd = drive_arrays(motion, t, gravity)
    return (f[:, 0], f[:, 1], f[:, 2], W[:, 0], W[:, 1], W[:, 2], Wd[:, 0], Wd[:, 1], Wd[:, 2])


def drive_arrays(motion: RigidMotion, t: ArrayLike, gravity: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """f, Ω, Ω̇ (n, 3 each), tank frame, at the samples ``t``."""
    k = motion.body_kinematics(np.atleast_1d(np.asarray(t, dtype=float)), gravity=gravity)
    return k["specific_force"], k["omega"], k["omega_dot"]


# -- the sphere -------------------------------------------------------------------------------------
def _quat_matrix(q: Sequence[float]) -> tuple[tuple[float, ...], ...]:
    """The rotation of the unit quaternion q/|q| (w, x, y, z)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w, x, y, z = (c / n for c in q)
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )


def _sphere_rates(
    q: Sequence[float], wr: Sequence[float], W: Sequence[float], Wd: Sequence[float], J: Sequence[float], cs: float
) -> list[float]:
    """(q̇ (4), ω̇_r (3)) of the sphere."""
    Q = _quat_matrix(q)
    QW = _tmul(Q, W)
    w = [QW[i] + wr[i] for i in range(3)]
    Jw = [J[i] * w[i] for i in range(3)]
    gyro = _cross(w, Jw)
    wdot = [(-cs * wr[i] - gyro[i]) / J[i] for i in range(3)]
    QWd = _tmul(Q, Wd)
    rot = _cross(wr, QW)
    wrdot = [wdot[i] - QWd[i] + rot[i] for i in range(3)]
    qw, qx, qy, qz = q
    ox, oy, oz = wr
    qdot = [
        0.5 * (-qx * ox - qy * oy - qz * oz),
        0.5 * (qw * ox + qy * oz - qz * oy),
        0.5 * (qw * oy + qz * ox - qx * oz),
        0.5 * (qw * oz + qx * oy - qy * ox),
    ]
    return qdot + wrdot


def _relative_rate_tank(states: FloatArray, liquid: LiquidModel) -> FloatArray:
    """(n, 3) the sphere's angular velocity relative to the tank, tank frame (X', Y', Z')."""
    sl = states[:, sphere_slice(liquid)]
    return np.array([_tmul(list(zip(*_quat_matrix(s[:4]))), s[4:]) for s in sl]).reshape(len(states), 3)


# -- the equations ----------------------------------------------------------------------------------
def make_rhs(liquid: LiquidModel, motion: RigidMotion) -> Callable[[float, Sequence[float] | FloatArray], list[float]]:
    """``f(t, s)`` for :func:`scipy.integrate.solve_ivp` (scalar arithmetic per mode)."""
    params = [_params(m, motion.pivot) for m in liquid.modes]
    at = drive(motion, liquid.gravity)
    slosh_rhs = eqs.slosh_rhs
    N = liquid.n_modes
    sphere = liquid.sphere_inertia > 0.0
    J = (liquid.sphere_inertia, liquid.sphere_inertia, sphere_axial_inertia(liquid)) if sphere else (1.0,) * 3
    cs = liquid.sphere_damping
    drags = [m.drag for m in liquid.modes]
    size = state_size(liquid)

    def rhs(t: float, s: Sequence[float] | FloatArray) -> list[float]:
        d = at(t)
        out = [0.0] * size
        for n in range(N):
            i = 4 * n
            eta, zeta, de, dz = s[i], s[i + 1], s[i + 2], s[i + 3]
            pr = params[n]
            g1, g2 = slosh_rhs(*pr, eta, zeta, de, dz, *d)
            c2 = pr[1] * pr[1]
            proj = c2 * (eta * g1 + zeta * g2) / (1.0 + c2 * (eta * eta + zeta * zeta))
            out[i] = de
            out[i + 1] = dz
            out[i + 2] = g1 - proj * eta
            out[i + 3] = g2 - proj * zeta
            if drags[n]:
                qv = eta * de + zeta * dz
                dw = drags[n] * math.sqrt(de * de + dz * dz + c2 * qv * qv)
                out[i + 2] -= dw * de
                out[i + 3] -= dw * dz
        if sphere:
            j = 4 * N
            out[j:] = _sphere_rates(list(s[j : j + 4]), list(s[j + 4 : j + 7]), d[3:6], d[6:9], J, cs)
        return out

    return rhs


def _split(states: FloatArray, n: int) -> tuple[FloatArray, ...]:
    return tuple(states[:, 4 * n + k] for k in range(4))


def mode_qdd(
    mode: BauerModel, eta: FloatArray, zeta: FloatArray, de: FloatArray, dz: FloatArray, g1: FloatArray, g2: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """One mode's q̈ = M⁻¹ G − δ W q̇ from its G (vectorized; either drive's equations give G).

    M = I + C² q qᵀ inverted by Sherman–Morrison; W = √(|q̇|² + C² (q·q̇)²) its speed
    relative to the paraboloid, the drag skipped for δ = 0.
    """
    c2 = mode.C * mode.C
    proj = c2 * (eta * g1 + zeta * g2) / (1.0 + c2 * (eta * eta + zeta * zeta))
    q1, q2 = g1 - proj * eta, g2 - proj * zeta
    if mode.drag:
        qv = eta * de + zeta * dz
        dw = mode.drag * np.sqrt(de * de + dz * dz + c2 * qv * qv)
        q1, q2 = q1 - dw * de, q2 - dw * dz
    return q1, q2


def mode_fields(
    liquid: LiquidModel, states: FloatArray, mode_vertical: FloatArray | None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Every mode's (n, N, 4) states, their (n, N) rises (unless given) and the modes' energy (n,)."""
    N = liquid.n_modes
    modes = states[:, : 4 * N].reshape(len(states), N, 4)
    if mode_vertical is None:
        mode_vertical = np.column_stack(
            [0.5 * m.C * m.radius * np.sum(modes[:, n, :2] ** 2, axis=1) for n, m in enumerate(liquid.modes)]
        )
    e = sum(m.mass * m.radius**2 * mode_energy(m, modes[:, n]) for n, m in enumerate(liquid.modes))
    return modes, mode_vertical, np.asarray(e, dtype=float)


def mode_accelerations(liquid: LiquidModel, motion: RigidMotion, t: ArrayLike, states: ArrayLike) -> FloatArray:
    """(n, N, 2) q̈ of every mode at the samples ``t`` (n,) for ``states`` (n, :func:`state_size`)."""
    states = np.asarray(states, dtype=float)
    d = _drive_columns(motion, t, liquid.gravity)
    out = np.empty((len(states), liquid.n_modes, 2))
    for n, m in enumerate(liquid.modes):
        eta, zeta, de, dz = _split(states, n)
        g1, g2 = eqs.slosh_rhs(*_params(m, motion.pivot), eta, zeta, de, dz, *d)
        out[:, n, 0], out[:, n, 1] = mode_qdd(m, eta, zeta, de, dz, g1, g2)
    return out


def _columns(v: FloatArray) -> FloatArray:
    """A tank-frame (X', Y', Z') moment vector in the Trajectory's columns (pitch, yaw, roll)."""
    return np.column_stack([-v[:, 0], v[:, 1], v[:, 2]])


def reactions(
    liquid: LiquidModel, motion: RigidMotion, t: ArrayLike, states: ArrayLike, qdd: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """Force (n, 3) and moment about the pivot (n, 3) of the liquid on the tank (Trajectory's columns)."""
    states = np.asarray(states, dtype=float)
    if qdd is None:
        qdd = mode_accelerations(liquid, motion, t, states)
    d = _drive_columns(motion, t, liquid.gravity)
    f, W, Wd = drive_arrays(motion, t, liquid.gravity)
    zero = np.zeros(len(states))
    force = np.zeros((len(states), 3))
    moment = np.zeros((len(states), 3))
    for n, m in enumerate(liquid.modes):
        eta, zeta, de, dz = _split(states, n)
        r = eqs.reactions(*_params(m, motion.pivot), eta, zeta, de, dz, *d, qdd[:, n, 0], qdd[:, n, 1])
        force += m.mass * np.column_stack(r[:3])
        moment += m.mass * np.column_stack(r[3:])
    if liquid.rigid_mass > 0.0:
        # m0: a mass point held at (0, 0, H0), the kinematics of a slosh mass at rest on a flat paraboloid.
        rigid: _Params = (liquid.radius, 0.0, liquid.rigid_height, motion.pivot, 1.0, 0.0, 0.0, 2, liquid.gravity)
        r = eqs.reactions(*rigid, zero, zero, zero, zero, *d, zero, zero)
        force += liquid.rigid_mass * np.column_stack(r[:3])
        moment += liquid.rigid_mass * np.column_stack(r[3:])
    J0 = np.array([liquid.rigid_inertia, liquid.rigid_inertia, 0.0])
    moment -= _columns(J0 * Wd + np.cross(W, J0 * W))
    if liquid.sphere_inertia > 0.0:
        moment += _columns(liquid.sphere_damping * _relative_rate_tank(states, liquid))
    return force, moment


def fields(
    liquid: LiquidModel,
    motion: RigidMotion,
    t: ArrayLike,
    states: ArrayLike,
    *,
    force: FloatArray | None = None,
    moment: FloatArray | None = None,
    mode_vertical: FloatArray | None = None,
) -> dict[str, Any]:
    """The :class:`~sloshsim.Trajectory` fields from states (n, :func:`state_size`); force, moment
    and rises from the equations unless given (an engine reports its own)."""
    t = np.asarray(t, dtype=float)
    states = np.asarray(states, dtype=float).reshape(len(t), state_size(liquid))
    N = liquid.n_modes
    if force is None or moment is None:
        fo, mo = reactions(liquid, motion, t, states)
        force = fo if force is None else force
        moment = mo if moment is None else moment
    modes, mode_vertical, e = mode_fields(liquid, states, mode_vertical)
    if liquid.sphere_inertia > 0.0:
        wr = states[:, 4 * N + 4 : 4 * N + 7]
        J = np.array([liquid.sphere_inertia, liquid.sphere_inertia, sphere_axial_inertia(liquid)])
        e = e + 0.5 * np.sum(J * wr * wr, axis=1)
        rates = _columns(_relative_rate_tank(states, liquid))
    else:
        rates = np.zeros((len(t), 3))
    sample = motion.sample(t)
    pose = sample[:, 0::3]  # (x, y, z, pitch, yaw, roll)
    return {
        "t": t,
        "eta": modes[:, 0, 0],
        "zeta": modes[:, 0, 1],
        "eta_dot": modes[:, 0, 2],
        "zeta_dot": modes[:, 0, 3],
        "vertical": mode_vertical[:, 0],
        "force": force,
        "energy": e,
        "tank": pose[:, 1],
        "moment": moment,
        "pitch": pose[:, 3],
        "modes": modes,
        "mode_vertical": mode_vertical,
        "sphere_rate": rates[:, 0],
        "sphere_rates": rates,
        "pose": pose,
    }
