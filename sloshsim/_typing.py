"""Type aliases shared across sloshsim's annotations.

``FloatArray`` is a float64 array of any shape (the package's state vectors,
time grids and results); ``ArrayLike`` is anything numpy turns into one.
``Tank`` is either tank geometry the package accepts; it is defined for the type
checker only (import it under ``typing.TYPE_CHECKING``), so that this module does
not import the tank modules at run time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, TypeAlias

import numpy as np
import numpy.typing as npt

FloatArray: TypeAlias = npt.NDArray[np.float64]
ArrayLike: TypeAlias = npt.ArrayLike

if TYPE_CHECKING:
    from .axisym import AxisymmetricTank
    from .tank import CylindricalTank

    Tank: TypeAlias = CylindricalTank | AxisymmetricTank

__all__ = ["ArrayLike", "FloatArray"]
