"""sloshsim: H. F. Bauer's (1966) nonlinear mechanical model of propellant sloshing.

A slosh mass point on a paraboloid fixed in the tank, with a nonlinear radial
spring and damping, beside a rigid nonsloshing mass; simulated in MuJoCo and
checked against an independent scipy ODE of the paper's equations (2.12–2.13).

Modules, by subject:

* parameters — :class:`CylindricalTank`, :class:`AxisymmetricTank` (any tank of
  revolution, by finite elements), :class:`BauerModel`, the excitations
  (:class:`Harmonic`, :class:`Chirp`, :class:`Prescribed`, :class:`Still`);
* engines — :mod:`sloshsim.reference` (scipy ODE) and :mod:`sloshsim.analog`
  (MuJoCo), both returning a :class:`Trajectory`; :mod:`sloshsim.pendulum`, the
  spherical-pendulum comparison model, runs in both;
* theory — :mod:`sloshsim.response` (harmonic balance, backbones, exact periodic
  orbits), :mod:`sloshsim.linear` (potential-flow free surface),
  :mod:`sloshsim.stability` (Floquet, Mathieu, regime map),
  :mod:`sloshsim.continuation` (branches), :mod:`sloshsim.regimes` (labels of
  simulations);
* output — :mod:`sloshsim.render` (EGL animations), :mod:`sloshsim.figures` (the
  paper's figures), :mod:`sloshsim.cli` (the ``sloshsim`` command);
* calibration — :mod:`sloshsim.calibrate` (α_s, C_s, γ_s, ω_s from measured
  responses and records, with confidence intervals), imported on first use;
* motion planning — :mod:`sloshsim.plan` (input shapers, optimised rest-to-rest
  moves on the nonlinear model).

The theory modules depend on numpy and scipy only and are imported with the
package; ``analog``, ``render``, ``figures``, ``config`` and ``cli`` load MuJoCo or
matplotlib and are imported on first use (``sloshsim.analog`` works after
``import sloshsim``).
"""

import importlib
from types import ModuleType
from typing import TYPE_CHECKING

from . import (
    axisym,
    continuation,
    dynamics,
    engines,
    linear,
    lti,
    pendulum,
    periodic,
    plan,
    potential,
    reference,
    regimes,
    response,
    stability,
    sweep,
    total,
)
from .axisym import AxisymmetricTank
from .continuation import ContinuationError
from .errors import SloshDivergence
from .excitation import Chirp, Excitation, Harmonic, Prescribed, Still
from .liquid import LiquidModel
from .lti import frequency_response, linearize
from .model import BauerModel, kappa
from .motion import PitchWarning, TankMotion
from .pendulum import PendulumModel
from .periodic import PeriodicOrbit, ShootingError
from .rectangular import RectangularTank
from .regimes import classify
from .rigid import RigidMotion
from .stability import Floquet, Regime, RegimeMap, floquet, regime_map
from .tank import CylindricalTank, Tank, bessel_roots
from .trajectory import Trajectory

try:  # the one place the version lives is pyproject.toml; read it back from the metadata
    from importlib.metadata import PackageNotFoundError as _NotFound
    from importlib.metadata import version as _version

    __version__ = _version("sloshsim")
except _NotFound:  # a source tree on sys.path without an install
    __version__ = "0+unknown"

_LAZY = ("analog", "calibrate", "render", "figures", "config", "cli")

if TYPE_CHECKING:  # a type checker sees the lazy modules' own types (sloshsim.analog.simulate, ...)
    from . import analog as analog
    from . import calibrate as calibrate
    from . import cli as cli
    from . import config as config
    from . import figures as figures
    from . import render as render


def __getattr__(name: str) -> ModuleType:
    if name in _LAZY:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'sloshsim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "AxisymmetricTank",
    "BauerModel",
    "Chirp",
    "ContinuationError",
    "CylindricalTank",
    "Excitation",
    "Floquet",
    "Harmonic",
    "LiquidModel",
    "PendulumModel",
    "PeriodicOrbit",
    "PitchWarning",
    "Prescribed",
    "RectangularTank",
    "Regime",
    "RegimeMap",
    "RigidMotion",
    "ShootingError",
    "SloshDivergence",
    "Still",
    "Tank",
    "TankMotion",
    "Trajectory",
    "analog",
    "axisym",
    "bessel_roots",
    "calibrate",
    "classify",
    "continuation",
    "dynamics",
    "engines",
    "floquet",
    "frequency_response",
    "kappa",
    "linear",
    "linearize",
    "lti",
    "pendulum",
    "periodic",
    "plan",
    "potential",
    "reference",
    "regime_map",
    "regimes",
    "render",
    "response",
    "stability",
    "sweep",
    "total",
]
