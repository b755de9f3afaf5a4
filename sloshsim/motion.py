"""Prescribed tank motion: lateral translation and pitch (the total liquid system, §2.1.4).

A :class:`TankMotion` combines two :class:`~sloshsim.Excitation` objects: the
lateral displacement y(t) of the tank (m, along the paper's y axis, MuJoCo Y)
and its pitch angle φ(t) (rad) about the axis normal to the excitation plane
(the paper's z axis, MuJoCo X).  Positive φ tilts the tank's top toward +y:
a point of the tank at height z above the pivot moves by +z φ along y, and in
the tank frame gravity gains the component +g sin φ along y.  This is the
paper's sign (its T has (ẏ + h_n φ̇) for a mass h_n above the c.g.); as a
right-handed rotation it is about MuJoCo's −X axis.

The pivot is the point of the tank about which it pitches: on the tank axis,
``pivot`` metres above the quiescent liquid's centre of gravity (default 0:
the c.g. itself).  y(t) is the lateral displacement of the pivot.

Every engine that takes an excitation takes a TankMotion, and every function
that took an excitation still does: a plain excitation is a lateral motion
(:func:`as_motion`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from . import _validate as v
from ._typing import ArrayLike, FloatArray
from .excitation import ArrayTimes, Excitation, Prescribed, Still, as_excitation, excitation_from_dict

__all__ = ["TankMotion", "as_motion", "PITCH_WARNING", "PitchWarning", "MAX_PIVOT"]

#: Largest pitch amplitude (rad) without a warning: 10°.  The model's pitch
#: parameters (I0, I_s, H_n) come from linear potential theory, which keeps
#: cos φ ≈ 1 and sin φ ≈ φ in the wall boundary conditions; at 10° those are off
#: by 1.5 % and 0.5 %.  The mechanical model itself is exact at any angle
#: (docs/total_system.md), the liquid it stands for is not.
PITCH_WARNING = math.radians(10.0)


#: Largest |pivot| (m): 10 km from the liquid's centre of gravity, far beyond any tank's
#: pitch axis; much farther, the lever arm turns a pitch into accelerations the integrators
#: cannot take (and pivot² into an overflow).
MAX_PIVOT = 1.0e4


class PitchWarning(UserWarning):
    """A pitch motion beyond the small-angle validity of the liquid model's parameters."""


def _check_twice_differentiable(name: str, ex: Excitation) -> None:
    if isinstance(ex, Prescribed) and (ex.disp is None or ex.vel is None):
        missing = [w for w, fn in (("displacement (disp)", ex.disp), ("velocity (vel)", ex.vel)) if fn is None]
        raise ValueError(
            f"{name} must give the angle, its rate and its acceleration: a Prescribed {name} "
            f"needs {' and '.join(missing)} besides the acceleration (got {ex.name!r} without them)"
        )


@dataclass(frozen=True)
class TankMotion:
    """Prescribed lateral and pitching motion of the tank.

    Parameters
    ----------
    lateral : Excitation or None
        Lateral displacement y(t) of the pivot, m (None: none).
    pitch : Excitation or None
        Pitch angle φ(t), rad, positive tilting the top toward +y (None: none).
        Any excitation serves (``Harmonic(amplitude_rad, frequency)``, ``Chirp``,
        ``Prescribed`` with ``disp`` and ``vel`` — the engines need φ, φ̇ and φ̈ —,
        ``Still``).
    pivot : float
        Height of the pitch axis above the quiescent liquid's centre of
        gravity, on the tank axis, m (within ±:data:`MAX_PIVOT`; default 0).

    Warns
    -----
    PitchWarning
        If the pitch amplitude that can be read off the excitation (``Harmonic``
        and ``Chirp`` amplitudes, a ``Prescribed`` one's ``amplitude`` attribute
        if it has one) exceeds :data:`PITCH_WARNING`.
    """

    if TYPE_CHECKING:
        # __post_init__ turns None into Still(): an instance's lateral and pitch are
        # Excitations while the constructor (this __init__, the generated one's
        # signature) takes None.
        lateral: Excitation = field(default_factory=Still)
        pitch: Excitation = field(default_factory=Still)

        def __init__(
            self, lateral: Excitation | None = None, pitch: Excitation | None = None, pivot: float = 0.0
        ) -> None: ...
    else:
        lateral: Excitation | None = None
        pitch: Excitation | None = None
    pivot: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "lateral", as_excitation(self.lateral, "lateral"))
        object.__setattr__(self, "pitch", as_excitation(self.pitch, "pitch"))
        object.__setattr__(self, "pivot", v.in_range("pivot", self.pivot, -MAX_PIVOT, MAX_PIVOT))
        _check_twice_differentiable("pitch", self.pitch)
        amp = getattr(self.pitch, "amplitude", None)
        if amp is not None and float(amp) > PITCH_WARNING:
            warnings.warn(
                f"pitch amplitude {float(amp):.4g} rad exceeds {PITCH_WARNING:.4g} rad (10°), the "
                f"small-angle validity of the liquid model's linear-theory parameters",
                PitchWarning,
                stacklevel=3,
            )

    @property
    def pitches(self) -> bool:
        """True unless the pitch is :class:`Still`."""
        return not isinstance(self.pitch, Still)

    @property
    def max_frequency(self) -> float:
        """Highest circular frequency of either component, rad/s."""
        return max(float(self.lateral.max_frequency or 0.0), float(self.pitch.max_frequency or 0.0))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Where either component's acceleration or one of its derivatives jumps, s."""
        return tuple(sorted({*self.lateral.breakpoints, *self.pitch.breakpoints}))

    # The lateral part reads like an excitation, so code written for one still works.
    @overload
    def displacement(self, t: float) -> float: ...
    @overload
    def displacement(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def displacement(self, t: ArrayLike) -> float | FloatArray: ...
    def displacement(self, t: ArrayLike) -> float | FloatArray:
        """Lateral displacement y(t) of the pivot, m."""
        return self.lateral.displacement(t)

    @overload
    def velocity(self, t: float) -> float: ...
    @overload
    def velocity(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def velocity(self, t: ArrayLike) -> float | FloatArray: ...
    def velocity(self, t: ArrayLike) -> float | FloatArray:
        """ẏ(t), m/s."""
        return self.lateral.velocity(t)

    @overload
    def acceleration(self, t: float) -> float: ...
    @overload
    def acceleration(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def acceleration(self, t: ArrayLike) -> float | FloatArray: ...
    def acceleration(self, t: ArrayLike) -> float | FloatArray:
        """ÿ(t), m/s²."""
        return self.lateral.acceleration(t)

    @overload
    def angle(self, t: float) -> float: ...
    @overload
    def angle(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def angle(self, t: ArrayLike) -> float | FloatArray: ...
    def angle(self, t: ArrayLike) -> float | FloatArray:
        """Pitch φ(t), rad."""
        return self.pitch.displacement(t)

    @overload
    def angular_velocity(self, t: float) -> float: ...
    @overload
    def angular_velocity(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def angular_velocity(self, t: ArrayLike) -> float | FloatArray: ...
    def angular_velocity(self, t: ArrayLike) -> float | FloatArray:
        """φ̇(t), rad/s."""
        return self.pitch.velocity(t)

    @overload
    def angular_acceleration(self, t: float) -> float: ...
    @overload
    def angular_acceleration(self, t: ArrayTimes) -> FloatArray: ...
    @overload
    def angular_acceleration(self, t: ArrayLike) -> float | FloatArray: ...
    def angular_acceleration(self, t: ArrayLike) -> float | FloatArray:
        """φ̈(t), rad/s²."""
        return self.pitch.acceleration(t)

    def sample(self, t: ArrayLike) -> FloatArray:
        """(y, ẏ, ÿ, φ, φ̇, φ̈) at the times ``t``, shape (len(t), 6)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ones = np.ones_like(t)
        cols = [
            self.lateral.displacement(t),
            self.lateral.velocity(t),
            self.lateral.acceleration(t),
            self.pitch.displacement(t),
            self.pitch.velocity(t),
            self.pitch.acceleration(t),
        ]
        return np.column_stack([np.asarray(c, dtype=float) * ones for c in cols])

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "TankMotion",
            "lateral": self.lateral.to_dict(),
            "pitch": self.pitch.to_dict(),
            "pivot": self.pivot,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> TankMotion | None:
        lateral = excitation_from_dict(d.get("lateral"))
        pitch = excitation_from_dict(d.get("pitch"))
        if lateral is None or pitch is None:
            return None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PitchWarning)
            return cls(lateral, pitch, d.get("pivot", 0.0))


def as_motion(motion: TankMotion | Excitation | None) -> TankMotion:
    """A :class:`TankMotion` from a TankMotion, an excitation (lateral only) or None (still)."""
    if isinstance(motion, TankMotion):
        return motion
    if motion is None or isinstance(motion, Excitation):
        return TankMotion(lateral=motion)
    raise ValueError(
        f"motion must be a TankMotion, an Excitation (Harmonic, Chirp, Prescribed, Still) or None "
        f"(got {type(motion).__name__})"
    )
