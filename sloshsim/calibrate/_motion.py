"""The tank's measured motion of the record and backbone fits (the spline lives in :mod:`sloshsim._measured`)."""

from __future__ import annotations

from .._measured import MOVES, MeasuredMotion, _noise_estimate, tank_acceleration

__all__ = ["MeasuredMotion", "tank_acceleration", "MOVES", "_noise_estimate"]
