"""The one result type every engine returns."""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias, cast, overload

import numpy as np
import numpy.typing as npt

from ._io import atomic_path
from ._typing import FloatArray
from .excitation import excitation_from_dict
from .system import System

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

    from ._typing import ArrayLike
    from .excitation import Excitation
    from .liquid import LiquidModel
    from .model import BauerModel
    from .motion import TankMotion
    from .pendulum import PendulumModel
    from .rigid import RigidMotion

#: The models a run comes from (any :class:`~sloshsim.system.System`; these are the built-in ones).
TrajectoryModel: TypeAlias = "BauerModel | LiquidModel | PendulumModel"

__all__ = ["Trajectory"]

_ARRAYS = ("t", "eta", "zeta", "eta_dot", "zeta_dot", "vertical", "force", "energy", "tank")
#: Arrays of the total liquid system; a run of one slosh mass fills them from the others.
_EXTRA = ("moment", "pitch", "modes", "mode_vertical", "sphere_rate", "sphere_rates", "pose")
_CSV_COLUMNS = (
    ("t", "t_s"),
    ("eta", "eta"),
    ("zeta", "zeta"),
    ("eta_dot", "eta_dot_per_s"),
    ("zeta_dot", "zeta_dot_per_s"),
    ("y", "y_m"),
    ("z", "z_m"),
    ("vertical", "vertical_m"),
    ("force", ("force_y_N", "force_z_N", "force_up_N")),
    ("energy", "energy_J"),
    ("tank", "tank_y_m"),
    ("moment", ("moment_pitch_Nm", "moment_yaw_Nm", "moment_roll_Nm")),
    ("pitch", "pitch_rad"),
    ("sphere_rate", "sphere_rate_per_s"),
    # Written only for a run that moves beyond y and pitch (:attr:`Trajectory.moves_in_3d`).
    ("pose", ("pose_x_m", "pose_y_m", "pose_z_m", "pose_pitch_rad", "pose_yaw_rad", "pose_roll_rad")),
    ("sphere_rates", ("sphere_rate_pitch_per_s", "sphere_rate_yaw_per_s", "sphere_rate_roll_per_s")),
)
#: The CSV columns of a run that moves in three dimensions only.
_CSV_3D = ("pose", "sphere_rates")
_MODE_COLUMNS = ("eta", "zeta", "eta_dot_per_s", "zeta_dot_per_s", "vertical_m")


def _moment_of(rho: FloatArray, force: FloatArray) -> FloatArray:
    """(n, 3) moment (pitch, yaw, roll) of ``force`` (columns y, z, up) applied at ``rho``
    (columns X', Y', Z' of the tank frame, from the pivot): the conventions of Trajectory.moment."""
    X, Y, Z = rho[:, 0], rho[:, 1], rho[:, 2]
    fy, fz, fu = force[:, 0], force[:, 1], force[:, 2]
    # ρ × F with F = (F_X', F_Y', F_Z') = (fz, fy, fu); pitch is about −X'.
    return np.column_stack([-(Y * fu - Z * fy), Z * fz - X * fu, X * fy - Y * fz])


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A simulated run, sampled at times ``t``.

    Arrays of length n = len(t) unless stated; N = number of modes.

    Attributes
    ----------
    t : (n,) s.
    eta, zeta : (n,) slosh-mass displacement / a along the excitation (paper's y)
        and perpendicular to it (paper's z), tank frame — of the first mode.
    eta_dot, zeta_dot : (n,) their rates, 1/s.
    vertical : (n,) rise of the first mode's mass above its rest point, m,
        from the engine's own state (MuJoCo: its vertical joint; reference:
        the constraint).
    force : (n, 3) force of the liquid on the tank, N, tank frame, columns
        (y, z, up).  For a single slosh mass it is the mass's:
        −m_s(ÿ_T + a η̈), −m_s a ζ̈, −m_s (z̈_rise + g); for the total liquid
        system (:class:`~sloshsim.LiquidModel`) that of every mass, m0 and the
        sphere.  The last column includes the weight (−m g at rest, untilted).
    energy : (n,) relative energy of the slosh masses, ½ m_n |v_rel|² plus the
        potentials of docs/model.md §4 in the untilted tank frame, and of the
        sphere, ½ I_s ψ̇², J.
    tank : (n,) tank (pivot) lateral displacement y, m.
    moment : (n, 3) moment of the liquid on the tank about the pivot, N m, tank
        frame, columns (pitch, yaw, roll): the component about the pitch axis
        in the sense of positive pitch φ (tilting the top toward +y; the paper's
        M_z, −Q_φ), about the y axis in the sense tilting the top toward +z,
        and about the tank axis (counter-clockwise seen from above).  M·ω is
        the power the liquid delivers to the tank.
    pitch : (n,) tank pitch angle φ, rad.
    modes : (n, N, 4) every mode's (η, ζ, η̇, ζ̇); ``modes[:, 0]`` is
        (eta, zeta, eta_dot, zeta_dot).
    mode_vertical : (n, N) every mode's rise, m.
    sphere_rate : (n,) the sphere's rotation rate relative to the tank about
        the pitch axis, ψ̇, rad/s (0 without a sphere).
    sphere_rates : (n, 3) the sphere's angular velocity relative to the tank,
        rad/s, tank frame, in the columns of ``moment`` (pitch, yaw, roll);
        column 0 is ``sphere_rate`` (a run in y and pitch has only that one).
    pose : (n, 6) the tank's six components (x, y, z of the pivot, m; pitch,
        yaw, roll, rad) in the order of :data:`sloshsim.rigid.AXES`
        (docs/rigid_motion.md); a run in y and pitch has only ``tank`` and
        ``pitch`` there.  Saved in NPZ files, rebuilt from ``tank``, ``pitch``
        and ``sphere_rate`` from CSV.
    model, excitation : what the run came from (excitation: an Excitation or
        a :class:`~sloshsim.TankMotion`).
    engine : ``"reference"`` or ``"mujoco"`` (or a comparison model's engine).
    """

    t: FloatArray
    eta: FloatArray
    zeta: FloatArray
    eta_dot: FloatArray
    zeta_dot: FloatArray
    vertical: FloatArray
    force: FloatArray
    energy: FloatArray
    tank: FloatArray
    model: TrajectoryModel | None = None
    excitation: Excitation | TankMotion | RigidMotion | None = None
    engine: str = "reference"
    meta: dict[str, Any] = field(default_factory=dict)
    if TYPE_CHECKING:
        # What the type checker sees.  The total liquid system's arrays are always arrays
        # once constructed (None, their default, is filled in by __post_init__ from the
        # arrays above), and the constructor -- the dataclass's generated __init__, whose
        # signature is spelled out here -- takes anything np.asarray converts, and None.
        moment: FloatArray = field(init=False)
        pitch: FloatArray = field(init=False)
        modes: FloatArray = field(init=False)
        mode_vertical: FloatArray = field(init=False)
        sphere_rate: FloatArray = field(init=False)
        sphere_rates: FloatArray = field(init=False)
        pose: FloatArray = field(init=False)

        def __init__(
            self,
            t: ArrayLike,
            eta: ArrayLike,
            zeta: ArrayLike,
            eta_dot: ArrayLike,
            zeta_dot: ArrayLike,
            vertical: ArrayLike,
            force: ArrayLike,
            energy: ArrayLike,
            tank: ArrayLike,
            model: TrajectoryModel | None = None,
            excitation: Excitation | TankMotion | RigidMotion | None = None,
            engine: str = "reference",
            meta: dict[str, Any] = ...,
            moment: ArrayLike | None = None,
            pitch: ArrayLike | None = None,
            modes: ArrayLike | None = None,
            mode_vertical: ArrayLike | None = None,
            sphere_rate: ArrayLike | None = None,
            sphere_rates: ArrayLike | None = None,
            pose: ArrayLike | None = None,
        ) -> None: ...

    else:  # the fields of the run-time dataclass
        moment: FloatArray | None = None
        pitch: FloatArray | None = None
        modes: FloatArray | None = None
        mode_vertical: FloatArray | None = None
        sphere_rate: FloatArray | None = None
        sphere_rates: FloatArray | None = None
        pose: FloatArray | None = None

    def __post_init__(self) -> None:
        n = np.shape(self.t)[0] if np.ndim(self.t) == 1 else -1
        if n < 0:
            raise ValueError(f"t must be a 1-D array (got shape {np.shape(self.t)})")
        set_ = object.__setattr__
        for name in _ARRAYS:
            arr = np.asarray(getattr(self, name), dtype=float)
            want: tuple[int, ...] = (n, 3) if name == "force" else (n,)
            if arr.shape != want:
                raise ValueError(f"{name} must have shape {want} (got {arr.shape})")
            arr.setflags(write=False)
            set_(self, name, arr)
        if self.modes is None:
            set_(self, "modes", np.stack([self.eta, self.zeta, self.eta_dot, self.zeta_dot], axis=-1)[:, None, :])
        if self.mode_vertical is None:
            set_(self, "mode_vertical", self.vertical[:, None])
        if self.pitch is None:
            set_(self, "pitch", np.zeros(n))
        if self.sphere_rate is None:
            set_(self, "sphere_rate", np.zeros(n))
        if self.sphere_rates is None:
            rate = np.asarray(self.sphere_rate, dtype=float)
            set_(self, "sphere_rates", np.column_stack([rate, np.zeros_like(rate), np.zeros_like(rate)]))
        if self.pose is None:
            pose = np.zeros((n, 6))
            pose[:, 1] = self.tank
            pose[:, 3] = np.asarray(self.pitch, dtype=float)
            set_(self, "pose", pose)
        if self.moment is None:
            height = float(getattr(self.model, "height", 0.0) or 0.0)
            rho = np.column_stack(
                [
                    self.radius * self.zeta if self.model is not None else 0.0 * self.t,
                    self.radius * self.eta if self.model is not None else 0.0 * self.t,
                    height + self.vertical,
                ]
            )
            set_(self, "moment", _moment_of(rho, self.force))
        n_modes = np.shape(self.modes)[1] if np.ndim(self.modes) == 3 else -1
        for name in _EXTRA:
            arr = np.asarray(getattr(self, name), dtype=float)
            want = {
                "moment": (n, 3),
                "modes": (n, max(n_modes, 1), 4),
                "mode_vertical": (n, max(n_modes, 1)),
                "sphere_rates": (n, 3),
                "pose": (n, 6),
            }.get(name, (n,))
            if arr.shape != want:
                raise ValueError(f"{name} must have shape {want} (got {arr.shape})")
            arr.setflags(write=False)
            set_(self, name, arr)

    @property
    def n_modes(self) -> int:
        """N, the number of slosh masses."""
        return int(self.modes.shape[1])

    # -- derived views -----------------------------------------------------------
    @property
    def radius(self) -> float:
        if self.model is None:
            raise AttributeError("radius: this trajectory has no model (the tank radius is the model's)")
        return float(self.model.radius)

    @property
    def y(self) -> np.ndarray:
        """Lateral displacement along the excitation, m (a η)."""
        return self.radius * self.eta

    @property
    def z(self) -> np.ndarray:
        """Lateral displacement perpendicular to the excitation, m (a ζ)."""
        return self.radius * self.zeta

    @property
    def r(self) -> np.ndarray:
        """|q| = r/a."""
        return np.hypot(self.eta, self.zeta)

    @property
    def azimuth(self) -> np.ndarray:
        """θ_s = atan2(ζ, η), rad, measured from the excitation axis."""
        return np.arctan2(self.zeta, self.eta)

    @property
    def angular_momentum(self) -> np.ndarray:
        """η ζ̇ − ζ η̇ (1/s): positive for a clockwise swirl seen from above.

        With η = Y/a, ζ = X/a and Z up (docs/model.md §2) the mass's angular momentum
        about the upward tank axis is m_s a² (ζ η̇ − η ζ̇), −m_s a² times this;
        about the paper's x axis, which points down, it is +m_s a² times this.
        """
        return self.eta * self.zeta_dot - self.zeta * self.eta_dot

    @property
    def state(self) -> np.ndarray:
        """(n, 4) array of (η, ζ, η̇, ζ̇)."""
        return np.stack([self.eta, self.zeta, self.eta_dot, self.zeta_dot], axis=-1)

    def __len__(self) -> int:
        return len(self.t)

    def since(self, t_start: float) -> Trajectory:
        """The part of the run with t >= ``t_start``."""
        return self._take(self.t >= t_start)

    def _take(self, mask: npt.NDArray[np.bool_]) -> Trajectory:
        kw = {name: getattr(self, name)[mask] for name in _ARRAYS + _EXTRA}
        return Trajectory(**kw, model=self.model, excitation=self.excitation, engine=self.engine, meta=dict(self.meta))

    def compare(self, other: Trajectory) -> dict[str, float]:
        """Largest differences to ``other`` sampled at the same times.

        Returns a dict with ``eta`` and ``zeta`` (max |Δ|, nondimensional),
        ``relative`` (the larger of the two over max |η| of ``self``; over 1 if
        η ≡ 0), ``force`` (max |Δ| over all components, N), ``force_relative``
        (that over the largest lateral force of ``self``; for a run without
        lateral force, over its largest vertical force, the weight m_s g at
        rest) and ``vertical`` (m).
        """
        if len(self.t) != len(other.t) or np.max(np.abs(self.t - other.t), initial=0.0) > 1e-9 * max(
            1.0, abs(self.t[-1])
        ):
            raise ValueError("trajectories must be sampled at the same times to be compared")
        d_eta = float(np.max(np.abs(self.eta - other.eta)))
        d_zeta = float(np.max(np.abs(self.zeta - other.zeta)))
        scale = float(np.max(np.abs(self.eta))) or 1.0
        d_force = float(np.max(np.abs(self.force - other.force)))
        f_scale = float(np.max(np.abs(self.force[:, :2]))) or float(np.max(np.abs(self.force[:, 2]))) or 1.0
        return {
            "eta": d_eta,
            "zeta": d_zeta,
            "relative": max(d_eta, d_zeta) / scale,
            "force": d_force,
            "force_relative": d_force / f_scale,
            "vertical": float(np.max(np.abs(self.vertical - other.vertical))),
        }

    @overload
    def plot(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        ax: None = None,
        title: str | None = None,
        zoom: float | None = None,
    ) -> Figure: ...
    @overload
    def plot(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        ax: Sequence[Axes],
        title: str | None = None,
        zoom: float | None = None,
    ) -> Figure | SubFigure: ...
    def plot(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        ax: Sequence[Axes] | None = None,
        title: str | None = None,
        zoom: float | None = None,
    ) -> Figure | SubFigure:
        """Time histories of η, ζ and |q| (a total liquid system's force and moment too); the matplotlib Figure.

        ``path``: also write it there (PNG), atomically.  ``ax``: draw into these axes
        (3, or 4 for a run of a LiquidModel).  ``zoom``: how many of the last periods a
        long run's second column shows (default 4 beyond 12 periods, the whole run as
        its envelope beside it; 0: the run as it is).  Drawn by
        :func:`sloshsim.figures.plot_trajectory`.
        """
        from . import figures

        return figures.plot_trajectory(self, path, ax=ax, title=title, zoom=zoom)

    # -- persistence ------------------------------------------------------------------
    def _metadata(self) -> dict[str, Any]:
        to_dict = getattr(self.model, "to_dict", None)
        ex_dict = getattr(self.excitation, "to_dict", None)
        return {
            "format": "sloshsim-trajectory/1",
            "engine": self.engine,
            "model": to_dict() if to_dict else None,
            "excitation": ex_dict() if ex_dict else None,
            "meta": self.meta,
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write to ``path`` (``.npz`` or ``.csv``), atomically; returns the path.

        A CSV has a plain header row of column names (``t_s``, ``eta``, ...;
        ``pose_x_m`` … ``pose_roll_rad`` and ``sphere_rate_pitch_per_s`` …
        ``sphere_rate_roll_per_s`` for a run that moves beyond y and pitch;
        ``mode2_eta``, ... for the further modes), then one comment line
        ``# sloshsim {...}`` with the metadata as JSON (model, excitation,
        engine), then the rows: ``pandas.read_csv(path, comment="#")``,
        ``numpy.genfromtxt(path, delimiter=",", names=True, comments="#")`` and
        a ``csv.DictReader`` over the lines that do not start with ``#`` all find
        the columns.  :meth:`load` reads it back exactly (and the first layout,
        metadata first and the names in a comment, as well).
        """
        path = Path(path)
        fmt = path.suffix.lower()
        if fmt not in (".npz", ".csv"):
            raise ValueError(f"path must end in .npz or .csv (got {str(path)!r})")
        meta = json.dumps(self._metadata())
        with atomic_path(path) as tmp:
            if fmt == ".npz":
                with open(tmp, "wb") as fh:
                    np.savez(fh, metadata=np.array(meta), **{k: getattr(self, k) for k in _ARRAYS + _EXTRA})
            else:
                cols: list[FloatArray] = []
                header: list[str] = []
                for attr, label in _CSV_COLUMNS:
                    if attr in _CSV_3D and not self.moves_in_3d:
                        continue  # y and pitch: tank_y_m, pitch_rad and sphere_rate_per_s say it all
                    arr = getattr(self, attr)
                    if isinstance(label, tuple):  # a (n, k) array: one column per name
                        cols.extend(arr.T)
                        header.extend(label)
                    else:
                        cols.append(arr)
                        header.append(label)
                for k in range(1, self.n_modes):
                    cols.extend(self.modes[:, k].T)
                    cols.append(self.mode_vertical[:, k])
                    header.extend(f"mode{k + 1}_{label}" for label in _MODE_COLUMNS)
                # A plain header row first (what csv readers, pandas and numpy.genfromtxt(names=True)
                # take as the column names), then the metadata as a comment line they skip.
                np.savetxt(
                    tmp,
                    np.column_stack(cols),
                    delimiter=",",
                    fmt="%.17g",
                    header=",".join(header) + "\n" + _CSV_META + meta,
                    comments="",
                )
        return path

    @property
    def moves_in_3d(self) -> bool:
        """True if the pose or the sphere's rates have a component beyond y, pitch and the pitch rate."""
        return bool(np.any(self.pose[:, [0, 2, 4, 5]]) or np.any(self.sphere_rates[:, 1:]))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trajectory:
        """Read a trajectory written by :meth:`save`.

        Raises
        ------
        OSError
            If the file cannot be opened (missing, unreadable).
        ValueError
            If it is not a whole sloshsim trajectory (truncated, damaged, of another
            format, a calibration record): the message names the file and what is wrong.
        """
        path = Path(path)
        fmt = path.suffix.lower()
        if fmt not in (".npz", ".csv"):
            raise ValueError(f"path must end in .npz or .csv (got {str(path)!r})")
        reader = _read_npz if fmt == ".npz" else _read_csv
        try:
            meta, arrays = reader(path)
        except _NotATrajectory as exc:
            raise ValueError(f"{str(path)!r} is not a readable sloshsim trajectory: {exc}") from None
        except (FileNotFoundError, IsADirectoryError, PermissionError):
            raise
        except Exception as exc:  # a damaged file fails in many ways (zip, zlib, pickle, EOF, arrays)
            raise ValueError(f"{str(path)!r} is not a readable sloshsim trajectory: {_first_line(exc)}") from None
        try:
            return cls(
                **arrays,
                model=model_from_dict(meta.get("model")),
                excitation=_excitation_from_dict(meta.get("excitation")),
                engine=str(meta.get("engine", "reference")),
                meta=meta.get("meta") or {},
            )
        except Exception as exc:
            raise ValueError(f"{str(path)!r} is not a readable sloshsim trajectory: {_first_line(exc)}") from None


#: The comment line of a trajectory CSV that carries its metadata (JSON after it).
_CSV_META = "# sloshsim "
_FORMAT = "sloshsim-trajectory/"


class _NotATrajectory(Exception):
    """What is wrong with a file :meth:`Trajectory.load` was given (its message says)."""


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text.splitlines()[0]}" if text else type(exc).__name__


def _metadata_of(text: str, where: str) -> dict[str, Any]:
    try:
        meta = json.loads(text)
    except json.JSONDecodeError as exc:
        raise _NotATrajectory(f"its metadata ({where}) is not valid JSON ({exc.msg} at character {exc.pos})") from None
    if not isinstance(meta, dict) or not str(meta.get("format", "")).startswith(_FORMAT):
        raise _NotATrajectory(f"its metadata ({where}) does not name the format {_FORMAT}N")
    return meta


def _read_npz(path: Path) -> tuple[dict[str, Any], dict[str, FloatArray]]:
    # The file is opened here, not by np.load, which leaks its handle when the archive is damaged.
    with open(path, "rb") as fh:
        if not fh.read(1):
            raise _NotATrajectory("the file is empty")
        fh.seek(0)
        try:
            z = np.load(fh, allow_pickle=False)
        except (zipfile.BadZipFile, EOFError, ValueError, OSError) as exc:
            raise _NotATrajectory(f"not a whole NPZ archive (truncated or damaged? {_first_line(exc)})") from None
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise _NotATrajectory("a single NumPy array, not an NPZ archive of a trajectory")
        with z:
            if "metadata" not in z.files:
                held = ", ".join(z.files) or "nothing"
                raise _NotATrajectory(f"the NPZ archive has no 'metadata' entry (it holds {held})")
            missing = [k for k in _ARRAYS if k not in z.files]
            if missing:
                raise _NotATrajectory(f"the NPZ archive lacks the arrays {', '.join(missing)}")
            try:
                text = str(z["metadata"])
                arrays = {k: z[k] for k in _ARRAYS + _EXTRA if k in z.files}
            except (zipfile.BadZipFile, EOFError, ValueError, OSError, zlib.error) as exc:
                raise _NotATrajectory(
                    f"an array of the NPZ archive cannot be read (truncated or damaged? {_first_line(exc)})"
                ) from None
    return _metadata_of(text, "the 'metadata' entry"), arrays


def _read_csv(path: Path) -> tuple[dict[str, Any], dict[str, FloatArray]]:
    with open(path) as fh:
        first = fh.readline()
        second = fh.readline()
        header = first
        while header.startswith("#"):  # the first row that is not a comment: a record's header
            header = fh.readline()
    if not first:
        raise _NotATrajectory("the file is empty")
    meta_start = _CSV_META + "{"
    if first.startswith(meta_start):  # the first layout: metadata, then the labels in a comment
        meta_line, labels_line, body_from = first, second[1:], 2
    elif second.startswith(meta_start):  # a plain header row, then the metadata
        meta_line, labels_line, body_from = second, first, 2
    elif {"t_s", "y_m"} <= set(_split(header)) and {"force_N", "wave_m"} & set(_split(header)):
        raise _NotATrajectory(
            "it is a calibration record (time, tank motion, force, wave), not a trajectory: read it "
            "with sloshsim.calibrate.read_record or sloshsim calibrate --record"
        )
    else:
        raise _NotATrajectory(
            "it has neither a sloshsim metadata line ('# sloshsim {...}') nor a header row followed by one"
        )
    meta = _metadata_of(meta_line[len(_CSV_META) :], "the '# sloshsim' line")
    labels = _split(labels_line)
    if len(set(labels)) != len(labels) or not all(labels):
        raise _NotATrajectory(f"its header row is not a list of distinct column names ({labels_line.strip()[:80]!r})")
    needed = [lab for attr, label in _CSV_COLUMNS if attr not in _EXTRA for lab in _names(label)]
    missing = [lab for lab in needed if lab not in labels]
    if missing:
        raise _NotATrajectory(f"its header row lacks the columns {', '.join(missing)}")
    try:
        data = np.loadtxt(path, delimiter=",", comments="#", ndmin=2, skiprows=body_from)
    except ValueError as exc:
        raise _NotATrajectory(
            f"its rows are not {len(labels)} numbers each (cut mid-row? {_first_line(exc)})"
        ) from None
    if data.size and data.shape[1] != len(labels):
        raise _NotATrajectory(f"its rows have {data.shape[1]} columns, its header row {len(labels)}")
    if not data.size:
        data = np.zeros((0, len(labels)))
    col = {lab: data[:, i] for i, lab in enumerate(labels)}
    arrays: dict[str, FloatArray] = {}
    for attr, label in _CSV_COLUMNS:
        if attr in ("y", "z"):
            continue
        names = _names(label)
        if attr in _EXTRA and any(lab not in col for lab in names):
            continue  # written before the total liquid system existed
        arrays[attr] = np.column_stack([col[lab] for lab in names]) if isinstance(label, tuple) else col[label]
    k = 2
    extra_modes: list[FloatArray] = []
    extra_rise: list[FloatArray] = []
    while f"mode{k}_eta" in col:
        names_k = [f"mode{k}_{lab}" for lab in _MODE_COLUMNS]
        missing = [lab for lab in names_k if lab not in col]
        if missing:
            raise _NotATrajectory(f"its header row lacks the columns {', '.join(missing)}")
        extra_modes.append(np.column_stack([col[lab] for lab in names_k[:4]]))
        extra_rise.append(col[names_k[4]])
        k += 1
    if extra_modes:
        first_mode = np.column_stack([arrays[a] for a in ("eta", "zeta", "eta_dot", "zeta_dot")])
        arrays["modes"] = np.stack([first_mode] + extra_modes, axis=1)
        arrays["mode_vertical"] = np.column_stack([arrays["vertical"]] + extra_rise)
    return meta, arrays


def _split(row: str) -> list[str]:
    return [cell.strip() for cell in row.strip().split(",")]


def _names(label: str | tuple[str, ...]) -> tuple[str, ...]:
    return label if isinstance(label, tuple) else (label,)


def _model_classes() -> dict[str, type[System]]:
    """Every :class:`~sloshsim.system.System` class defined so far, by class name."""
    found: dict[str, type[System]] = {}
    todo = list(System.__subclasses__())
    while todo:
        cls = todo.pop()
        found.setdefault(cls.__name__, cls)
        todo.extend(cls.__subclasses__())
    return found


def model_from_dict(d: Mapping[str, Any] | None) -> TrajectoryModel | None:
    """Rebuild a saved model by its ``type``: the name of a System class (with a ``from_dict``
    classmethod, else its keywords); None for a type not defined in this process."""
    if not d:
        return None
    cls = _model_classes().get(str(d.get("type")))
    if cls is None:
        return None
    from_dict = getattr(cls, "from_dict", None)
    if callable(from_dict):
        return cast("TrajectoryModel", from_dict(d))
    return cast("TrajectoryModel", cls(**{k: v for k, v in d.items() if k != "type"}))


def _excitation_from_dict(d: Mapping[str, Any] | None) -> Excitation | TankMotion | RigidMotion | None:
    if d and d.get("type") == "TankMotion":
        from .motion import TankMotion

        return TankMotion.from_dict(d)
    if d and d.get("type") == "RigidMotion":
        from .rigid import RigidMotion

        return RigidMotion.from_dict(d)
    return excitation_from_dict(d)
