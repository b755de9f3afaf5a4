"""Sampled tank poses into the six excitations of a :class:`~sloshsim.rigid.RigidMotion`.

:func:`pose_excitations` checks sampled pivot positions and orientations (unit
quaternions in MuJoCo's (w, x, y, z) order, or rotation matrices), reads the
gimbal angles off each orientation (R = R_Z(roll) R_X(−pitch) R_Y(yaw)), unwraps
them, and smooths every component into a quintic spline whose value, rate and
acceleration are exact piecewise polynomials (:class:`PoseTable`, a
:class:`~sloshsim.excitation.PiecewiseTable` the compiled MuJoCo plugin runs).
:func:`joint_log_poses` gets such poses from a robot's joint log by MuJoCo's
forward kinematics.  :func:`excitation_to_dict` and :func:`excitation_from_dict`
save and rebuild a piecewise-polynomial :class:`~sloshsim.Prescribed`.  The
documentation is docs/rigid_motion_input.md.
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _validate as v
from ._typing import ArrayLike, FloatArray
from .excitation import Excitation, PiecewiseTable, Prescribed, Still
from .excitation import excitation_from_dict as _plain_from_dict
from .motion import PITCH_WARNING, PitchWarning

if TYPE_CHECKING:
    import mujoco
    from scipy.interpolate import UnivariateSpline

__all__ = [
    "PoseTable",
    "pose_excitations",
    "joint_log_poses",
    "gimbal_angles",
    "quaternion_matrices",
    "excitation_to_dict",
    "excitation_from_dict",
    "UNIT_TOL",
    "MAX_POSE_PITCH",
    "MIN_SAMPLES",
    "MAX_STEP",
    "MARGIN",
    "STILL",
]

#: How far a quaternion's norm (or a matrix's RᵀR from I, largest entry) may be from 1 (I):
#: 1e-5.  Logs store orientations as float32 (norm error ~1e-7) or with six decimals (≤ 1e-6);
#: anything farther is not a rotation written down with rounding but another quantity.
UNIT_TOL = 1e-5

#: Largest |pitch| (the gimbal's middle angle) a pose may have: 85°.  At ±90° roll and yaw
#: are undetermined (only their sum or difference is); near it their rates are 1/cos(pitch)
#: times the body's (11.5× at 85°), and so is every error of the sampled orientations in them.
MAX_POSE_PITCH = math.radians(85.0)

#: Fewest samples: a quintic spline needs six.
MIN_SAMPLES = 6

#: Largest change of a gimbal angle between consecutive samples, rad (π/2): unwrapping
#: (roll and yaw are read in (−π, π]) is unambiguous below π; a quarter turn per sample
#: is a log sampled far too slowly to smooth.
MAX_STEP = 0.5 * math.pi

#: The default σ is the 4th-difference estimate σ̂ times 1 + MARGIN/√n.  σ̂ scatters by
#: 1.6/√n of itself (measured: 16 % at n = 100, 6.5 % at 600, 2.6 % at 3000), and FITPACK's
#: s = n σ² below the true noise makes the spline follow it (at n = 600, σ̂ 7 % low put 103
#: knots where 15 do and raised the acceleration's error from 0.3 % to 140 %); 6.5/√n is four
#: of those scatters, while smoothing 1.26 times the noise (n = 600) costs the path little.
MARGIN = 6.5

#: A component whose every sample is within this of 0 (m or rad) does not move: it is
#: :class:`~sloshsim.Still` (a planar arm's x, yaw and roll, zero to rounding).
STILL = 1e-12

_COMPONENTS = ("x", "y", "z", "pitch", "yaw", "roll")


class PoseTable(PiecewiseTable):
    """A :class:`~sloshsim.excitation.PiecewiseTable` that is its own ``piecewise()`` (the plugin's form).

    A :class:`~sloshsim.Prescribed` whose three functions are these runs in the
    compiled MuJoCo plugin and is saved by :func:`excitation_to_dict`.
    """

    def piecewise(self) -> PiecewiseTable:
        return self

    def __repr__(self) -> str:
        return f"PoseTable({len(self.coefficients)} pieces on [{self.breaks[0]:.6g}, {self.breaks[-1]:.6g}] s)"

    def to_dict(self) -> dict[str, Any]:
        return {
            "breaks": list(self.breaks),
            "coefficients": [list(c) for c in self.coefficients],
            "before": self.before,
            "after": self.after,
            "closed": self.closed,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> PoseTable:
        return cls(
            tuple(float(b) for b in d["breaks"]),
            tuple(tuple(float(a) for a in c) for c in d["coefficients"]),
            float(d["before"]),
            float(d["after"]),
            bool(d["closed"]),
        )


def _shown(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _float_array(name: str, value: ArrayLike, what: str) -> FloatArray:
    v._numeric(name, value, what)
    return np.asarray(value, dtype=float)


def check_times(times: ArrayLike) -> FloatArray:
    """``times`` as a float array: 1-D, at least :data:`MIN_SAMPLES`, finite, strictly increasing."""
    t = _float_array("times", times, "a 1-D array of strictly increasing times in s")
    if t.ndim != 1:
        raise ValueError(f"times must be a 1-D array of strictly increasing times in s (got shape {t.shape})")
    if t.size < MIN_SAMPLES:
        raise ValueError(f"times must have at least {MIN_SAMPLES} samples, for a quintic spline (got {t.size})")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise ValueError(f"times must be finite, in s (got {float(t[bad[0]])!r} at sample {bad[0]})")
    step = np.diff(t)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"times must be strictly increasing (got {float(t[i])!r} then {float(t[i + 1])!r} s at samples "
            f"{i} and {i + 1})"
        )
    return t


def _check_finite(name: str, arr: FloatArray) -> None:
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        where = tuple(int(i) for i in bad[0])
        raise ValueError(f"{name} must be finite (got {float(arr[where])!r} at index {where})")


def quaternion_matrices(q: FloatArray) -> FloatArray:
    """Rotation matrices (n, 3, 3) of unit quaternions (n, 4), (w, x, y, z); q and −q give the same."""
    w, x, y, z = (q[:, i] for i in range(4))
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def as_rotations(orientations: ArrayLike, n: int) -> FloatArray:
    """Rotation matrices (n, 3, 3) from unit quaternions (n, 4) (w, x, y, z) or matrices (n, 3, 3).

    Quaternions are normalised and matrices made exactly orthogonal (the nearest
    rotation, by SVD) once they are within :data:`UNIT_TOL` of one.
    """
    what = "unit quaternions (n, 4) in (w, x, y, z) order or rotation matrices (n, 3, 3)"
    o = _float_array("orientations", orientations, what)
    if o.shape not in ((n, 4), (n, 3, 3)):
        raise ValueError(f"orientations must be {what}, one per time (n = {n}; got shape {o.shape})")
    _check_finite("orientations", o)
    if o.shape == (n, 4):
        norm = np.linalg.norm(o, axis=1)
        off = np.abs(norm - 1.0)
        i = int(np.argmax(off))
        if off[i] > UNIT_TOL:
            raise ValueError(
                f"orientations must be unit quaternions, |q| within {UNIT_TOL:g} of 1 "
                f"(got |q| = {norm[i]:.9g} at sample {i})"
            )
        return quaternion_matrices(o / norm[:, None])
    err = np.abs(np.einsum("nki,nkj->nij", o, o) - np.eye(3)).max(axis=(1, 2))
    i = int(np.argmax(err))
    if err[i] > UNIT_TOL:
        raise ValueError(
            f"orientations must be rotation matrices, RᵀR within {UNIT_TOL:g} of I "
            f"(got an entry {err[i]:.3g} off at sample {i})"
        )
    det = np.linalg.det(o)
    bad = np.flatnonzero(det < 0)
    if bad.size:
        raise ValueError(
            f"orientations must be rotation matrices, det R = +1 (got {det[bad[0]]:.6g} at sample "
            f"{bad[0]}: a reflection)"
        )
    u, _, vt = np.linalg.svd(o)
    return np.asarray(u @ vt, dtype=float)


def gimbal_angles(R: FloatArray, times: FloatArray | None = None) -> FloatArray:
    """(pitch, yaw, roll) (n, 3), rad, of rotations R (n, 3, 3) = R_Z(roll) R_X(−pitch) R_Y(yaw).

    The third row of R is (−cos φ sin χ, −sin φ, cos φ cos χ) and its second column
    (−sin ρ cos φ, cos ρ cos φ, −sin φ): φ = atan2(−R₂₁, hypot(R₂₀, R₂₂)),
    χ = atan2(−R₂₀, R₂₂), ρ = atan2(−R₀₁, R₁₁).  Roll and yaw are unwrapped along
    the samples (continuous, not confined to (−π, π]).  ValueError near the
    singularity (|pitch| > :data:`MAX_POSE_PITCH`) and for a change of more than
    :data:`MAX_STEP` between samples.
    """
    pitch = np.arctan2(-R[:, 2, 1], np.hypot(R[:, 2, 0], R[:, 2, 2]))
    t = np.arange(len(R), dtype=float) if times is None else times
    worst = int(np.argmax(np.abs(pitch)))
    if abs(pitch[worst]) > MAX_POSE_PITCH:
        raise ValueError(
            f"orientations: the gimbal's pitch (its middle angle) reaches {math.degrees(pitch[worst]):.4g}° "
            f"at sample {worst} (t = {t[worst]:.6g} s); poses need |pitch| <= "
            f"{math.degrees(MAX_POSE_PITCH):g}°, away from the singularity at ±90° where roll and yaw are "
            f"undetermined (R = R_Z(roll) R_X(−pitch) R_Y(yaw))"
        )
    yaw = np.unwrap(np.arctan2(-R[:, 2, 0], R[:, 2, 2]))
    roll = np.unwrap(np.arctan2(-R[:, 0, 1], R[:, 1, 1]))
    angles = np.column_stack([pitch, yaw, roll])
    steps = np.abs(np.diff(angles, axis=0))
    i, k = np.unravel_index(int(np.argmax(steps)), steps.shape)
    if steps[i, k] > MAX_STEP:
        raise ValueError(
            f"orientations: the {('pitch', 'yaw', 'roll')[k]} changes by {steps[i, k]:.4g} rad between samples "
            f"{i} and {i + 1} (t = {t[i]:.6g} to {t[i + 1]:.6g} s); poses must change by at most "
            f"{MAX_STEP:.4g} rad (a quarter turn) a sample: sample faster"
        )
    return angles


def _noise(smoothing: float | Sequence[float] | None) -> tuple[float | None, float | None]:
    """(σ of the positions, m; σ of the angles, rad) from ``smoothing`` (None: estimated)."""
    if smoothing is None:
        return None, None
    if np.ndim(smoothing) == 0:
        if v.nonnegative("smoothing", smoothing) != 0.0:
            raise ValueError(
                f"smoothing must be None (estimated), 0 (interpolate) or a pair (σ of the positions in m, "
                f"σ of the angles in rad), each >= 0 (got {smoothing!r}: one number has no units)"
            )
        return 0.0, 0.0
    pair = tuple(smoothing)  # type: ignore[arg-type]
    if len(pair) != 2:
        raise ValueError(
            f"smoothing must be None, 0 or a pair (σ of the positions in m, σ of the angles in rad) "
            f"(got {_shown(smoothing)})"
        )
    return v.nonnegative("smoothing[0] (position σ, m)", pair[0]), v.nonnegative("smoothing[1] (angle σ, rad)", pair[1])


def _tables(spline: UnivariateSpline, t0: float) -> tuple[PoseTable, PoseTable, PoseTable]:
    """(value, rate, acceleration) of a spline in t − t0 as tables in t, the end value held outside."""
    from scipy.interpolate import BSpline, PPoly

    def table(spl: UnivariateSpline, before: float, after: float) -> PoseTable:
        # FITPACK's full knot vector, coefficients and degree, as sloshsim/_measured.py reads them.
        t, c, k = spl._eval_args  # type: ignore[attr-defined]
        pp = PPoly.from_spline(BSpline(t, c, k))  # type: ignore[arg-type]
        x = np.asarray(pp.x, dtype=float)
        keep = np.flatnonzero(np.diff(x) > 0)  # the repeated end knots are pieces of zero length
        breaks = tuple(float(b) + t0 for b in np.append(x[keep], x[keep[-1] + 1]))
        coeffs = tuple(tuple(float(a) for a in pp.c[:, i]) for i in keep)
        return PoseTable(breaks, coeffs, before, after, closed=True)

    d0 = table(spline, 0.0, 0.0)
    # the end poses held outside, as the table itself gives them (no jump of an ulp at the ends)
    d0 = PoseTable(d0.breaks, d0.coefficients, d0(d0.breaks[0]), d0(d0.breaks[-1]), closed=True)
    return d0, table(spline.derivative(1), 0.0, 0.0), table(spline.derivative(2), 0.0, 0.0)


def _component(t: FloatArray, y: FloatArray, sigma: float | None, name: str, max_frequency: float) -> Prescribed:
    """One component's smoothing spline as a piecewise-polynomial Prescribed (times as given)."""
    # The record fit's spline (sloshsim/_measured.py): FITPACK's quintic smoothing spline,
    # s = n σ², σ estimated from the 4th differences unless given.
    from ._measured import _noise_estimate, tank_acceleration

    if sigma is None:
        sigma = _noise_estimate(y) * (1.0 + MARGIN / math.sqrt(y.size))
    fit = tank_acceleration(t, y, noise=sigma)
    disp, vel, acc = _tables(fit.spline, fit.t0)
    return Prescribed(
        acc,
        max_frequency=max_frequency,
        disp=disp,
        vel=vel,
        name=f"{name} from poses",
        breakpoints=(float(t[0]), float(t[-1])),
    )


def pose_excitations(
    times: ArrayLike,
    positions: ArrayLike,
    orientations: ArrayLike,
    *,
    smoothing: float | Sequence[float] | None = None,
    max_frequency: float = 0.0,
) -> dict[str, Excitation]:
    """The six components (x, y, z, pitch, yaw, roll) of sampled poses, each a smoothing spline.

    See :meth:`sloshsim.rigid.RigidMotion.from_poses` for the parameters.
    """
    t = check_times(times)
    n = t.size
    p = _float_array("positions", positions, "pivot positions (n, 3), m")
    if p.shape != (n, 3):
        raise ValueError(f"positions must be pivot positions (n, 3), m, one per time (n = {n}; got shape {p.shape})")
    _check_finite("positions", p)
    R = as_rotations(orientations, n)
    angles = gimbal_angles(R, t)
    for k, name in ((0, "pitch"), (1, "yaw")):
        peak = float(np.max(np.abs(angles[:, k])))
        if peak > PITCH_WARNING:
            warnings.warn(
                f"{name} reaches {peak:.4g} rad, beyond {PITCH_WARNING:.4g} rad (10°), the small-angle "
                f"validity of the liquid model's linear-theory parameters",
                PitchWarning,
                stacklevel=3,
            )
    sigma_p, sigma_a = _noise(smoothing)
    max_frequency = v.nonnegative("max_frequency", max_frequency)
    columns = np.column_stack([p, angles])
    return {
        name: Still()
        if np.all(np.abs(columns[:, k]) <= STILL)
        else _component(t, columns[:, k], sigma_p if k < 3 else sigma_a, name, max_frequency)
        for k, name in enumerate(_COMPONENTS)
    }


# ---------------------------------------------------------------------------------------------
# A robot's joint log


def _names(model: mujoco.MjModel, kind: Any, count: int) -> list[str]:
    import mujoco

    return [mujoco.mj_id2name(model, kind, i) or f"#{i}" for i in range(count)]


def _short(names: list[str], most: int = 10) -> str:
    if not names:
        return "none"
    shown = ", ".join(names[:most])
    return shown + (f", … ({len(names) - most} more)" if len(names) > most else "")


def load_robot(robot: object) -> tuple[mujoco.MjModel, str]:
    """(MjModel, "MJCF", "URDF" or "model") from an MjModel, an MjSpec, or the path of an MJCF
    (<mujoco>) or URDF (<robot>) file."""
    import mujoco

    if isinstance(robot, mujoco.MjModel):
        return robot, "model"
    if isinstance(robot, mujoco.MjSpec):
        return robot.compile(), "model"
    if not isinstance(robot, (str, Path)):
        raise ValueError(
            f"robot must be an MjModel, an MjSpec or the path of an MJCF or URDF file "
            f"(got {type(robot).__name__} {_shown(robot)})"
        )
    path = Path(robot)
    if not path.is_file():
        raise ValueError(f"robot must be the path of an MJCF or URDF file (got {str(path)!r}: no such file)")
    try:
        root = next(ET.iterparse(path, events=("start",)))[1].tag
    except (ET.ParseError, StopIteration, OSError) as e:
        raise ValueError(
            f"robot must be an MJCF (<mujoco>) or URDF (<robot>) file (got {str(path)!r}: not XML: {e})"
        ) from None
    if root not in ("mujoco", "robot"):
        raise ValueError(
            f"robot must be an MJCF (<mujoco>) or URDF (<robot>) file (got {str(path)!r}, whose root is <{root}>)"
        )
    kind = "MJCF" if root == "mujoco" else "URDF"
    try:
        return mujoco.MjModel.from_xml_path(str(path)), kind
    except ValueError as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ValueError(f"robot: MuJoCo cannot load the {kind} file {str(path)!r}: {first}") from None


def _frame(model: mujoco.MjModel, body_or_site: str, source: str = "model") -> tuple[str, int]:
    """("body" or "site", its id) of a name, "body:NAME" or "site:NAME"."""
    import mujoco

    if not isinstance(body_or_site, str):
        raise ValueError(f"body_or_site must be the name of a body or a site (got {_shown(body_or_site)})")
    kind, _, name = body_or_site.rpartition(":") if body_or_site.startswith(("body:", "site:")) else ("", "", "")
    name = name or body_or_site
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) if kind in ("", "body") else -1
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) if kind in ("", "site") else -1
    if body >= 0 and site >= 0:
        raise ValueError(
            f"body_or_site {body_or_site!r} names both a body and a site: say 'body:{name}' or 'site:{name}'"
        )
    if body >= 0:
        return "body", body
    if site >= 0:
        return "site", site
    bodies = _names(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody)
    sites = _names(model, mujoco.mjtObj.mjOBJ_SITE, model.nsite)
    hint = (
        "; MuJoCo merges a URDF's links on fixed joints into their parent unless the URDF has "
        '<mujoco><compiler fusestatic="false"/></mujoco>'
        if source == "URDF"
        else ""
    )
    raise ValueError(
        f"body_or_site must name a body or a site of the robot (got {body_or_site!r}; bodies: {_short(bodies)}; "
        f"sites: {_short(sites)}{hint})"
    )


def _offset(pos: ArrayLike | None, quat: ArrayLike | None) -> tuple[FloatArray, FloatArray]:
    o = np.zeros(3) if pos is None else _float_array("offset_pos", pos, "a position (3,) in the frame, m")
    if o.shape != (3,) or not np.all(np.isfinite(o)):
        raise ValueError(f"offset_pos must be a finite position (3,) in the frame, m (got {_shown(pos)})")
    if quat is None:
        return o, np.eye(3)
    q = _float_array("offset_quat", quat, "a unit quaternion (4,), (w, x, y, z)")
    if q.shape != (4,) or not np.all(np.isfinite(q)) or abs(float(np.linalg.norm(q)) - 1.0) > UNIT_TOL:
        raise ValueError(
            f"offset_quat must be a unit quaternion (4,) in (w, x, y, z) order, |q| within {UNIT_TOL:g} of 1 "
            f"(got {_shown(quat)})"
        )
    return o, quaternion_matrices(q[None, :] / np.linalg.norm(q))[0]


def joint_log_poses(
    robot: object,
    times: ArrayLike,
    q: ArrayLike,
    body_or_site: str,
    *,
    offset_pos: ArrayLike | None = None,
    offset_quat: ArrayLike | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(times, positions (n, 3), rotation matrices (n, 3, 3)) of the tank frame along a joint log.

    MuJoCo's forward kinematics (``mj_kinematics``) at each row of ``q`` (n, nq);
    the tank frame is the body's or site's frame moved by the fixed offset
    (``offset_pos`` in that frame, m; ``offset_quat`` its orientation in it).
    """
    import mujoco

    t = check_times(times)
    model, source = load_robot(robot)
    kind, ident = _frame(model, body_or_site, source)
    o_pos, o_rot = _offset(offset_pos, offset_quat)
    log = _float_array("q", q, f"a joint log (n, nq) = ({t.size}, {model.nq})")
    if log.ndim == 1 and model.nq == 1:
        log = log[:, None]
    if log.ndim != 2 or log.shape[0] != t.size or log.shape[1] != model.nq:
        raise ValueError(
            f"q must be a joint log (n, nq) = ({t.size}, {model.nq}): one row per time, one column per "
            f"qpos entry of the robot (got shape {log.shape})"
        )
    _check_finite("q", log)
    data = mujoco.MjData(model)
    pos = np.empty((t.size, 3))
    rot = np.empty((t.size, 3, 3))
    xpos, xmat = (data.xpos, data.xmat) if kind == "body" else (data.site_xpos, data.site_xmat)
    for i, row in enumerate(log):
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        pos[i] = xpos[ident]
        rot[i] = xmat[ident].reshape(3, 3)
    return t, pos + np.einsum("nij,j->ni", rot, o_pos), rot @ o_rot


# ---------------------------------------------------------------------------------------------
# Saving a piecewise-polynomial Prescribed


def _tables_of(ex: Excitation) -> tuple[PiecewiseTable, PiecewiseTable, PiecewiseTable] | None:
    if not isinstance(ex, Prescribed):
        return None
    getters = [getattr(f, "piecewise", None) for f in (ex.disp, ex.vel, ex.accel)]
    if not all(callable(g) for g in getters):
        return None
    tables = [g() for g in getters if callable(g)]
    if not all(isinstance(tb, PiecewiseTable) for tb in tables):
        return None
    return tables[0], tables[1], tables[2]


def excitation_to_dict(ex: Excitation) -> dict[str, Any]:
    """``ex.to_dict()``, with the tables of a piecewise-polynomial Prescribed (a pose spline's,
    a planned path's, a measured record's) under ``"piecewise"`` so that it can be rebuilt."""
    d = ex.to_dict()
    tables = _tables_of(ex)
    if tables is not None:
        d["breakpoints"] = list(ex.breakpoints)
        d["piecewise"] = {
            key: PoseTable.to_dict(tb)  # type: ignore[arg-type]
            for key, tb in zip(("disp", "vel", "accel"), tables)
        }
    return d


def excitation_from_dict(d: Mapping[str, Any] | None) -> Excitation | None:
    """Rebuild what :func:`excitation_to_dict` wrote (None: a Prescribed without its tables)."""
    if d and d.get("type") == "Prescribed" and "piecewise" in d:
        tb = {key: PoseTable.from_dict(d["piecewise"][key]) for key in ("disp", "vel", "accel")}
        return Prescribed(
            tb["accel"],
            max_frequency=float(d.get("max_frequency", 0.0)),
            disp=tb["disp"],
            vel=tb["vel"],
            name=str(d.get("name", "prescribed")),
            breakpoints=tuple(d.get("breakpoints", ())),
        )
    return _plain_from_dict(d)
