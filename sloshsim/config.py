"""Run settings: tank, slosh model, excitation and run options, from defaults, TOML and flags.

A :class:`Settings` holds every number a command needs, in the units a user
types (m, Hz, s).  It is built in three layers, later ones winning: the
defaults below, a TOML file (:func:`load`), and command-line flags
(:meth:`Settings.replace`).  The TOML file has four tables whose keys are the
field names below::

    [tank]
    radius = 0.15          # m
    fill_height = 0.3      # m
    density = 1000.0       # kg/m^3
    gravity = 9.81         # m/s^2
    shape = "cylinder"     # or "sphere", "capsule", "cone" (sloshsim params only;
                           # radius is then the sphere's, the capsule's or the cone's base)
    cylinder_length = 0.3  # capsule: length of the cylindrical part, m (omit: 2 x radius)
    dome_ratio = 1.0       # capsule: dome height / radius (1: hemispherical)
    half_angle = 30.0      # cone: half-angle, degrees
    apex = "down"          # cone: "down" (a funnel) or "up" (standing on its base)
    resolution = 32        # finite elements across the free surface (not the cylinder)

    [model]
    alpha = 0.6667         # nondimensional spring constant
    C = 2.0                # paraboloid parameter (omit: eps1 tanh(eps1 h/a))
    gamma = 0.01           # damping ratio
    order = 2              # spring order p (force ~ r^(2p-1))
    modes = 1              # slosh modes: more than 1 (or a pitching tank) is the total liquid system
    sphere_damping = 0.0   # c_s of the total system's sphere, N m s

    [excitation]
    amplitude = 0.00075    # m (omit: forcing * a, the free-surface radius)
    nu = 1.0               # or: frequency = 1.75  (Hz), not both
    pitch_amplitude = 0.0  # rad: the tank also pitches, phi = pitch_amplitude cos(pitch_nu omega_s t)
    pitch_nu = 1.0         # (omit: nu)
    pivot = 0.0            # m above the quiescent liquid's c.g.: the pitch axis

    [run]
    duration = 60.0        # s
    engine = "mujoco"      # or "reference"
    initial = "perturbed"  # or "rest", "swirl+", "swirl-"

A key that is not listed here is an error (a misspelt key silently ignored
would run a different case than the user meant).
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, fields
from functools import cached_property
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Literal, TypeAlias, get_args

from . import _validate as v
from .axisym import DEFAULT_RESOLUTION, AxisymmetricTank, TankOptions
from .excitation import Harmonic
from .model import BauerModel
from .reference import PRESETS
from .tank import CylindricalTank

if TYPE_CHECKING:
    from ._typing import ArrayLike
    from .liquid import LiquidModel
    from .motion import TankMotion
    from .reference import Initial, Preset
    from .trajectory import Trajectory

__all__ = [
    "Settings",
    "load",
    "simulate",
    "require",
    "Unavailable",
    "jsonable",
    "ENGINES",
    "SHAPES",
    "TABLES",
    "DEFAULT_FORCING",
    "ConfigError",
]

#: One of :data:`ENGINES`.
Engine: TypeAlias = Literal["mujoco", "reference"]
ENGINES: tuple[Engine, ...] = get_args(Engine)

#: Tank shapes: the closed-form cylinder and the finite-element shapes of sloshsim.axisym.
#: One of :data:`SHAPES`.
Shape: TypeAlias = Literal["cylinder", "sphere", "capsule", "cone"]
SHAPES: tuple[Shape, ...] = get_args(Shape)

#: y0/a used when no amplitude is given: small enough for Bauer's weakly
#: nonlinear regime, large enough for the swirl to appear near resonance.
DEFAULT_FORCING = 0.005

#: Which table of the TOML file each field belongs to.
TABLES = {
    "tank": (
        "radius",
        "fill_height",
        "density",
        "gravity",
        "shape",
        "cylinder_length",
        "dome_ratio",
        "half_angle",
        "apex",
        "resolution",
    ),
    "model": ("alpha", "C", "gamma", "order", "modes", "sphere_damping"),
    "excitation": ("amplitude", "frequency", "nu", "forcing", "pitch_amplitude", "pitch_nu", "pivot"),
    "run": ("duration", "engine", "initial"),
}


class ConfigError(ValueError):
    """A configuration file that cannot be used (missing, not TOML, unknown key)."""


@dataclass(frozen=True)
class Settings:
    """Everything a command needs, in user units.

    Parameters
    ----------
    radius, fill_height : float
        Tank radius a and liquid depth h, m (> 0).
    density : float
        Liquid density, kg/m³ (> 0).
    gravity : float
        Longitudinal acceleration g, m/s² (> 0).
    alpha : float
        α_s, nondimensional spring constant (>= 0).
    C : float or None
        Paraboloid parameter C_s (>= 0); None: ε1 tanh(ε1 h/a).
    gamma : float
        Damping ratio γ_s (>= 0).
    order : int
        Spring order p (>= 1).
    amplitude : float or None
        Excitation amplitude y0, m (>= 0); None: ``forcing`` × a, the free-surface radius (``radius`` for a cylinder).
    forcing : float
        y0/a used when ``amplitude`` is None (>= 0).
    frequency : float or None
        Excitation frequency, Hz (> 0).  Exactly one of ``frequency`` and
        ``nu`` may be given; with neither, ν = 1.
    nu : float or None
        Excitation frequency ratio Ω/ω_s (> 0).
    duration : float
        Run length, s (> 0).
    engine : str
        ``"mujoco"`` or ``"reference"``.
    initial : str
        Start state preset of :func:`sloshsim.reference.initial_state`.
    shape : str
        One of :data:`SHAPES`: ``"cylinder"`` (closed forms, radius = the
        cylinder's) or an :class:`~sloshsim.AxisymmetricTank` shape, whose
        radius is the sphere's, the capsule's or the cone's base radius.
    cylinder_length : float or None
        Capsule: length of the cylindrical part, m (>= 0); None: 2 × radius.
    dome_ratio : float
        Capsule: dome height / radius (> 0; 1 is hemispherical).
    half_angle : float
        Cone: half-angle, degrees, in (0, 90).
    apex : str
        Cone: ``"down"`` (a funnel) or ``"up"`` (standing on its base).
    resolution : int
        Finite elements across the free surface of a non-cylinder shape (>= 4).
    modes : int
        Slosh modes (>= 1).  More than one, or a pitching tank, runs the total
        liquid system (:class:`~sloshsim.LiquidModel`: the modes, m0 with I0,
        the sphere); ``alpha``, ``gamma`` and ``order`` apply to every mode,
        ``C`` to the first (the others take ε_n tanh(ε_n h/a)).
    sphere_damping : float
        c_s of the total system's sphere, N m s (>= 0).
    pitch_amplitude : float
        Pitch amplitude Φ of φ = Φ cos(ν_φ ω_s t), rad (>= 0; 0: no pitch).
    pitch_nu : float or None
        ν_φ (> 0); None: the lateral ν.
    pivot : float
        Height of the pitch axis above the quiescent c.g., m.
    """

    radius: float = 0.15
    fill_height: float = 0.3
    density: float = 1000.0
    gravity: float = 9.81
    alpha: float = 2.0 / 3.0
    C: float | None = None
    gamma: float = 0.01
    order: int = 2
    amplitude: float | None = None
    forcing: float = DEFAULT_FORCING
    frequency: float | None = None
    nu: float | None = None
    duration: float = 60.0
    engine: Engine = "mujoco"
    initial: Preset = "perturbed"
    shape: Shape = "cylinder"
    cylinder_length: float | None = None
    dome_ratio: float = 1.0
    half_angle: float = 30.0
    apex: Literal["down", "up"] = "down"
    resolution: int = DEFAULT_RESOLUTION
    modes: int = 1
    sphere_damping: float = 0.0
    pitch_amplitude: float = 0.0
    pitch_nu: float | None = None
    pivot: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("radius", "fill_height", "density", "gravity", "duration"):
            set_(self, name, v.positive(name, getattr(self, name)))
        for name in ("alpha", "gamma", "forcing"):
            set_(self, name, v.nonnegative(name, getattr(self, name)))
        set_(self, "order", v.integer_at_least("order", self.order, 1))
        if self.C is not None:
            set_(self, "C", v.nonnegative("C", self.C))
        if self.amplitude is not None:
            set_(self, "amplitude", v.nonnegative("amplitude", self.amplitude))
        if self.frequency is not None:
            set_(self, "frequency", v.positive("frequency", self.frequency))
        if self.nu is not None:
            set_(self, "nu", v.positive("nu", self.nu))
        if self.frequency is not None and self.nu is not None:
            raise ValueError(
                f"give either frequency (Hz) or nu (Omega/omega_s), not both "
                f"(got frequency={self.frequency:g}, nu={self.nu:g})"
            )
        v.choice("engine", self.engine, ENGINES)
        v.choice("initial", self.initial, PRESETS)
        v.choice("shape", self.shape, SHAPES)
        v.choice("apex", self.apex, ("down", "up"))
        set_(self, "dome_ratio", v.positive("dome_ratio", self.dome_ratio))
        set_(self, "half_angle", v.in_range("half_angle", self.half_angle, 0.0, 90.0, closed=False))
        set_(self, "resolution", v.integer_at_least("resolution", self.resolution, 4))
        if self.cylinder_length is not None:
            set_(self, "cylinder_length", v.nonnegative("cylinder_length", self.cylinder_length))
        set_(self, "modes", v.integer_at_least("modes", self.modes, 1))
        set_(self, "sphere_damping", v.nonnegative("sphere_damping", self.sphere_damping))
        set_(self, "pitch_amplitude", v.nonnegative("pitch_amplitude", self.pitch_amplitude))
        if self.pitch_nu is not None:
            set_(self, "pitch_nu", v.positive("pitch_nu", self.pitch_nu))
        set_(self, "pivot", v.finite("pivot", self.pivot))

    def replace(self, **changes: Any) -> Settings:
        """A copy with the changes that are not None (validated again).

        Giving ``frequency`` clears a ``nu`` from an earlier layer and vice
        versa, so a flag overrides a config file whichever spelling each uses.
        """
        changes = {k: val for k, val in changes.items() if val is not None}
        if "frequency" in changes and "nu" not in changes:
            changes["nu"] = None
        if "nu" in changes and "frequency" not in changes:
            changes["frequency"] = None
        # replace() cannot set a field back to None through the filter above.
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw.update(changes)
        return Settings(**kw)

    # -- the library objects ------------------------------------------------------
    @cached_property
    def tank(self) -> CylindricalTank | AxisymmetricTank:
        if self.shape == "cylinder":
            return CylindricalTank(self.radius, self.fill_height, density=self.density, gravity=self.gravity)
        kw: TankOptions = {"density": self.density, "gravity": self.gravity, "resolution": self.resolution}
        if self.shape == "sphere":
            return AxisymmetricTank.sphere(self.radius, self.fill_height, **kw)
        if self.shape == "capsule":
            length = 2.0 * self.radius if self.cylinder_length is None else self.cylinder_length
            return AxisymmetricTank.capsule(self.radius, length, self.dome_ratio, self.fill_height, **kw)
        return AxisymmetricTank.cone(self.radius, self.half_angle, self.fill_height, apex=self.apex, **kw)

    @property
    def model(self) -> BauerModel:
        """The first mode's slosh mass (what the theory commands use)."""
        return BauerModel.from_tank(self.tank, alpha=self.alpha, gamma=self.gamma, order=self.order, C=self.C)

    @property
    def total(self) -> bool:
        """True if a run needs the total liquid system (several modes, or pitch)."""
        return self.modes > 1 or self.pitch_amplitude > 0.0 or self.pivot != 0.0

    @property
    def system(self) -> BauerModel | LiquidModel:
        """What a run simulates: :attr:`model`, or the total liquid system (:attr:`total`)."""
        if not self.total:
            return self.model
        from .liquid import LiquidModel

        return LiquidModel.from_tank(
            self.tank,
            n_modes=self.modes,
            alpha=self.alpha,
            gamma=self.gamma,
            order=self.order,
            C=[self.C] + [None] * (self.modes - 1),
            sphere_damping=self.sphere_damping,
        )

    @property
    def motion(self) -> Harmonic | TankMotion:
        """What a run's tank does: :attr:`excitation`, and the pitch if any (a TankMotion)."""
        if not self.total:
            return self.excitation
        from .motion import TankMotion

        pitch = None
        if self.pitch_amplitude > 0.0:
            nu = self.ratio if self.pitch_nu is None else self.pitch_nu
            pitch = Harmonic(self.pitch_amplitude, nu * self.tank.omega(1))
        return TankMotion(lateral=self.excitation, pitch=pitch, pivot=self.pivot)

    @property
    def y0(self) -> float:
        """Excitation amplitude, m."""
        return self.forcing * self.tank.radius if self.amplitude is None else self.amplitude

    @property
    def f(self) -> float:
        """y0/a, a the free-surface radius (the shape's radius R only for a cylinder)."""
        return self.y0 / self.tank.radius

    @property
    def ratio(self) -> float:
        """ν = Ω/ω_s."""
        if self.frequency is not None:
            return 2.0 * math.pi * self.frequency / self.tank.omega(1)
        return 1.0 if self.nu is None else self.nu

    @property
    def excitation(self) -> Harmonic:
        """y_T = y0 cos Ωt."""
        return Harmonic(self.y0, self.ratio * self.tank.omega(1))

    def to_dict(self) -> dict[str, Any]:
        """The fields as given, plus the resolved excitation (y0 in m, y0/a, ν, Hz)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["resolved"] = {
            "amplitude_m": self.y0,
            "forcing": self.f,
            "nu": self.ratio,
            "frequency_hz": self.excitation.frequency / (2.0 * math.pi),
        }
        return d


def load(path: str | os.PathLike[str], base: Settings | None = None) -> Settings:
    """``base`` (default :class:`Settings`) overridden by the TOML file at ``path``.

    Raises
    ------
    ConfigError
        If the file is missing or unreadable, is not TOML, has a table or key
        not listed in :data:`TABLES`, or a value of the wrong kind.
    """
    base = Settings() if base is None else base
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise ConfigError(f"config file {str(path)!r} is a directory, not a TOML file") from None
    except OSError as exc:
        raise ConfigError(f"config file {str(path)!r} cannot be read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {str(path)!r} is not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"config file {str(path)!r} is not valid TOML: TOML is UTF-8 text, but byte "
            f"{exc.start} is {exc.object[exc.start : exc.start + 1]!r}"
        ) from None
    changes: dict[str, Any] = {}
    for table, body in data.items():
        if not isinstance(body, dict):
            home = [t for t, keys in TABLES.items() if table in keys]
            where = (
                f"in the table [{home[0]}]"
                if home
                else "in one of the tables " + ", ".join("[" + t + "]" for t in TABLES)
            )
            raise ConfigError(f"config file {str(path)!r}: key {table!r} must be {where}, not at the top level")
        if table not in TABLES:
            raise ConfigError(
                f"config file {str(path)!r}: unknown table [{table}]; "
                f"allowed tables: {', '.join('[' + t + ']' for t in TABLES)}"
            )
        for key, value in body.items():
            if key not in TABLES[table]:
                raise ConfigError(
                    f"config file {str(path)!r}: unknown key {key!r} in [{table}]; "
                    f"allowed keys: {', '.join(TABLES[table])}"
                )
            changes[key] = value
    if "frequency" in changes and "nu" in changes:
        raise ConfigError(f"config file {str(path)!r}: give either frequency (Hz) or nu in [excitation], not both")
    try:
        return base.replace(**changes)
    except ValueError as exc:
        raise ConfigError(f"config file {str(path)!r}: {exc}") from None


# -- what this installation offers ----------------------------------------------


class Unavailable(RuntimeError):
    """A part of sloshsim that a command needs is not in this installation."""


def require(module: str, purpose: str) -> ModuleType:
    """Import ``sloshsim.<module>`` or raise :class:`Unavailable` naming ``purpose``.

    Only the absence of that very module is turned into :class:`Unavailable`;
    an import error inside it is a bug and propagates unchanged.
    """
    import importlib

    name = f"sloshsim.{module}"
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name == name:
            raise Unavailable(f"{purpose} needs {name}, which this installation of sloshsim does not include") from None
        raise


def simulate(
    settings: Settings,
    *,
    engine: Engine | None = None,
    duration: float | None = None,
    t_eval: ArrayLike | None = None,
    initial: Initial = None,
    progress: bool | None = False,
) -> Trajectory:
    """One run of ``settings`` with ``engine`` (default ``settings.engine``).

    Parameters
    ----------
    settings : Settings
    engine : {"mujoco", "reference"}, optional
    duration : float, optional
        s; default ``settings.duration``.
    t_eval : (n,) array, optional
        Output times, s; default: the engine's own sampling.
    initial : str or sequence of 4 floats, optional
        Start state; default ``settings.initial``.
    progress : bool or None
        Show a (one-step) bar while the run lasts; None: only on a terminal.

    Returns
    -------
    Trajectory
    """
    engine = v.choice("engine", settings.engine if engine is None else engine, ENGINES)
    duration = settings.duration if duration is None else v.positive("duration", duration)
    initial = settings.initial if initial is None else initial
    model, excitation = settings.system, settings.motion
    from . import engines
    from ._progress import bar

    # The engine's module, imported through require: a missing part is one clear line.
    require(engines.ENGINES[engine].split(":")[0].removeprefix("sloshsim."), f"the {engine} engine")
    run = engines.lookup(engine)

    # The engines integrate in one call, so the bar only says a run is going on.
    with bar(total=1, desc=f"{engine} run, {duration:g} s", unit="run", progress=progress) as b:
        traj = run(model, excitation, duration, initial=initial, t_eval=t_eval)
        b.update(1)
    return traj


def jsonable(x: object) -> object:
    """``x`` with numpy scalars and arrays, paths and enums made JSON-ready; NaN and ±inf become None."""
    import enum
    from pathlib import PurePath

    import numpy as np

    if isinstance(x, dict):
        return {str(k): jsonable(val) for k, val in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(val) for val in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, enum.Enum):
        return jsonable(x.value)
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, PurePath):
        return str(x)
    return x
