"""Scalar motion functions for the engines' inner loops.

Engines evaluate the prescribed motion at every right-hand-side call (the
reference ODE) or every RK4 stage (the MuJoCo callback): numpy's per-call cost
on scalars is microseconds, plain ``math`` is a fraction of that.  Only the
harmonic excitation (the one sweeps and maps run) and standing still are
inlined; an excitation with a ``motion(t)`` method (a scalar form of its own,
as :class:`~sloshsim.Chirp` has) is called through it, and every other one
through its vectorized methods, so its formulas live in one place
(:mod:`sloshsim.excitation`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TypeAlias

from .excitation import Excitation, Harmonic, Prescribed, Still

__all__ = ["MotionFn", "scalar_motion"]

#: ``t -> (x, ẋ, ẍ)`` in plain floats.
MotionFn: TypeAlias = Callable[[float], tuple[float, float, float]]


def scalar_motion(excitation: Excitation) -> MotionFn:
    """``t -> (x, ẋ, ẍ)`` in plain floats for ``excitation``.

    A component that the excitation does not know (a Prescribed without
    displacement or velocity) is NaN.
    """
    if isinstance(excitation, Still):
        return lambda t: (0.0, 0.0, 0.0)
    if isinstance(excitation, Harmonic):
        y0, Om = excitation.amplitude, excitation.frequency
        cos, sin = math.cos, math.sin

        def harmonic(t: float) -> tuple[float, float, float]:
            c, s = cos(Om * t), sin(Om * t)
            return y0 * c, -y0 * Om * s, -y0 * Om * Om * c

        return harmonic
    if isinstance(excitation, Prescribed):
        acc, disp, vel = excitation.accel, excitation.disp, excitation.vel
        nan = math.nan

        def prescribed(t: float) -> tuple[float, float, float]:
            return (
                float(disp(t)) if disp is not None else nan,
                float(vel(t)) if vel is not None else nan,
                float(acc(t)),
            )

        return prescribed

    fast = getattr(excitation, "motion", None)
    if callable(fast):
        return fast  # the excitation's own scalar form (Chirp's)

    def generic(t: float) -> tuple[float, float, float]:
        return (float(excitation.displacement(t)), float(excitation.velocity(t)), float(excitation.acceleration(t)))

    return generic
