"""Prescribed lateral tank motion y_T(t) along the excitation axis (paper's y).

Every excitation gives the tank displacement, velocity and acceleration at any
time (scalar or array), in m, m/s and m/s².  The slosh mass feels the inertial
force −m_s ÿ_T in the tank frame (MODEL.md §2).  Engines call only
:meth:`Excitation.acceleration`; the other two are for plots, renders and the
force reported on the tank.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import _validate as v

__all__ = ["Excitation", "Harmonic", "Chirp", "Prescribed", "Still", "as_excitation"]


class Excitation:
    """Base class.  To write a new excitation:

    1. implement ``displacement(t)``, ``velocity(t)`` and ``acceleration(t)``,
       each vectorized over ``t`` (s) and returning floats for scalar ``t``;
    2. set ``max_frequency`` (rad/s), the highest circular frequency it
       contains: engines use it to choose output sampling;
    3. implement ``to_dict()`` returning a JSON-able dict with a ``"type"`` key
       so that a saved trajectory can name the excitation it came from.
    """

    max_frequency: float = 0.0

    def displacement(self, t):  # pragma: no cover - interface
        raise NotImplementedError

    def velocity(self, t):  # pragma: no cover - interface
        raise NotImplementedError

    def acceleration(self, t):  # pragma: no cover - interface
        raise NotImplementedError

    def to_dict(self) -> dict:  # pragma: no cover - interface
        raise NotImplementedError


def _out(x):
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x


@dataclass(frozen=True)
class Still(Excitation):
    """No tank motion."""

    @property
    def max_frequency(self) -> float:
        return 0.0

    def displacement(self, t):
        return _out(np.zeros_like(np.asarray(t, dtype=float)))

    velocity = displacement
    acceleration = displacement

    def to_dict(self) -> dict:
        return {"type": "Still"}


@dataclass(frozen=True)
class Harmonic(Excitation):
    """y_T(t) = y0 cos Ωt.

    Parameters
    ----------
    amplitude : float
        y0, m (>= 0).
    frequency : float
        Ω, rad/s (> 0).  Use :meth:`from_hz` or :meth:`from_ratio` for Hz or ν.
    """

    amplitude: float
    frequency: float

    def __post_init__(self):
        object.__setattr__(self, "amplitude", v.nonnegative("amplitude", self.amplitude))
        object.__setattr__(self, "frequency", v.positive("frequency", self.frequency))

    @classmethod
    def from_hz(cls, amplitude: float, hz: float) -> "Harmonic":
        return cls(amplitude, 2.0 * math.pi * v.positive("frequency (Hz)", hz))

    @classmethod
    def from_ratio(cls, model, nu: float, forcing: float) -> "Harmonic":
        """ν = Ω/ω_s and f = y0/a for ``model``."""
        nu = v.positive("nu", nu)
        forcing = v.nonnegative("forcing", forcing)
        return cls(forcing * model.radius, nu * model.omega)

    @property
    def max_frequency(self) -> float:
        return self.frequency

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.frequency

    def displacement(self, t):
        return _out(self.amplitude * np.cos(self.frequency * np.asarray(t, dtype=float)))

    def velocity(self, t):
        return _out(-self.amplitude * self.frequency * np.sin(self.frequency * np.asarray(t, dtype=float)))

    def acceleration(self, t):
        return _out(-self.amplitude * self.frequency**2 * np.cos(self.frequency * np.asarray(t, dtype=float)))

    def to_dict(self) -> dict:
        return {"type": "Harmonic", "amplitude": self.amplitude, "frequency": self.frequency}


@dataclass(frozen=True)
class Chirp(Excitation):
    """Linear frequency sweep y_T(t) = y0 cos φ(t), φ = Ω0 t + ½ (Ω1 − Ω0) t² / T.

    The instantaneous frequency φ'(t) runs from ``start_frequency`` Ω0 at t = 0
    to ``end_frequency`` Ω1 at t = ``sweep_time`` T (rad/s) and continues
    linearly after it.  A down-sweep has Ω1 < Ω0.
    """

    amplitude: float
    start_frequency: float
    end_frequency: float
    sweep_time: float

    def __post_init__(self):
        object.__setattr__(self, "amplitude", v.nonnegative("amplitude", self.amplitude))
        object.__setattr__(self, "start_frequency", v.positive("start_frequency", self.start_frequency))
        object.__setattr__(self, "end_frequency", v.positive("end_frequency", self.end_frequency))
        object.__setattr__(self, "sweep_time", v.positive("sweep_time", self.sweep_time))

    @property
    def rate(self) -> float:
        """dΩ/dt, rad/s²."""
        return (self.end_frequency - self.start_frequency) / self.sweep_time

    @property
    def max_frequency(self) -> float:
        return max(self.start_frequency, self.end_frequency)

    def instantaneous_frequency(self, t):
        return _out(self.start_frequency + self.rate * np.asarray(t, dtype=float))

    def _phase(self, t):
        t = np.asarray(t, dtype=float)
        return self.start_frequency * t + 0.5 * self.rate * t**2

    def displacement(self, t):
        return _out(self.amplitude * np.cos(self._phase(t)))

    def velocity(self, t):
        w = self.start_frequency + self.rate * np.asarray(t, dtype=float)
        return _out(-self.amplitude * w * np.sin(self._phase(t)))

    def acceleration(self, t):
        t = np.asarray(t, dtype=float)
        w = self.start_frequency + self.rate * t
        ph = self._phase(t)
        return _out(-self.amplitude * (w**2 * np.cos(ph) + self.rate * np.sin(ph)))

    def to_dict(self) -> dict:
        return {
            "type": "Chirp",
            "amplitude": self.amplitude,
            "start_frequency": self.start_frequency,
            "end_frequency": self.end_frequency,
            "sweep_time": self.sweep_time,
        }


@dataclass(frozen=True)
class Prescribed(Excitation):
    """A user-given tank acceleration ÿ_T(t) (m/s²), optionally with y_T and ẏ_T.

    ``acceleration`` must accept a float time and return a float; arrays are
    handled by looping when the function is not vectorized.  ``max_frequency``
    (rad/s) sets output sampling; displacement and velocity are reported as NaN
    when not given.
    """

    accel: Callable[[float], float]
    max_frequency: float = 0.0
    disp: Callable[[float], float] | None = None
    vel: Callable[[float], float] | None = None
    name: str = field(default="prescribed")

    def __post_init__(self):
        if not callable(self.accel):
            raise ValueError(f"acceleration must be callable (got {self.accel!r})")
        object.__setattr__(self, "max_frequency", v.nonnegative("max_frequency", self.max_frequency))

    @staticmethod
    def _eval(fn, t):
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            return float(fn(float(t)))
        return np.array([float(fn(float(ti))) for ti in t.ravel()]).reshape(t.shape)

    def acceleration(self, t):
        return self._eval(self.accel, t)

    def displacement(self, t):
        if self.disp is None:
            return _out(np.full(np.shape(t), np.nan))
        return self._eval(self.disp, t)

    def velocity(self, t):
        if self.vel is None:
            return _out(np.full(np.shape(t), np.nan))
        return self._eval(self.vel, t)

    def to_dict(self) -> dict:
        return {"type": "Prescribed", "name": self.name, "max_frequency": self.max_frequency}


def as_excitation(excitation) -> Excitation:
    """``None`` means no tank motion; anything else must be an :class:`Excitation`."""
    if excitation is None:
        return Still()
    if not isinstance(excitation, Excitation):
        raise ValueError(
            f"excitation must be an Excitation (Harmonic, Chirp, Prescribed, Still) or None "
            f"(got {type(excitation).__name__})"
        )
    return excitation


def excitation_from_dict(d: dict | None) -> Excitation | None:
    """Rebuild a saved excitation; a Prescribed one cannot be rebuilt (None)."""
    if not d:
        return None
    kind = d.get("type")
    args = {k: val for k, val in d.items() if k != "type"}
    if kind == "Harmonic":
        return Harmonic(**args)
    if kind == "Chirp":
        return Chirp(**args)
    if kind == "Still":
        return Still()
    return None
