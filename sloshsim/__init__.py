"""sloshsim: H. F. Bauer's (1966) nonlinear mechanical model of propellant sloshing.

A slosh mass point on a paraboloid fixed in the tank, with a nonlinear radial
spring and damping, beside a rigid nonsloshing mass; simulated in MuJoCo and
checked against an independent scipy ODE of the paper's equations (2.12–2.13).
"""

from . import dynamics, reference
from .errors import SloshDivergence
from .excitation import Chirp, Excitation, Harmonic, Prescribed, Still
from .model import BauerModel, kappa
from .tank import CylindricalTank, bessel_roots
from .trajectory import Trajectory

__version__ = "0.1.0"

__all__ = [
    "BauerModel",
    "Chirp",
    "CylindricalTank",
    "Excitation",
    "Harmonic",
    "Prescribed",
    "SloshDivergence",
    "Still",
    "Trajectory",
    "bessel_roots",
    "dynamics",
    "kappa",
    "reference",
]
