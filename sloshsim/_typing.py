"""Type aliases shared across sloshsim's annotations.

``FloatArray`` is a float64 array of any shape (the package's state vectors,
time grids and results); ``ArrayLike`` is anything numpy turns into one.
``Tank`` is the tank base class :class:`sloshsim.tank.Tank` (every tank kind
subclasses it), for annotations only: the tank module imports this one, so
modules name ``Tank`` from here under ``typing.TYPE_CHECKING`` and use
:class:`sloshsim.tank.Tank` itself at run time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, TypeAlias

import numpy as np
import numpy.typing as npt

FloatArray: TypeAlias = npt.NDArray[np.float64]
ArrayLike: TypeAlias = npt.ArrayLike

if TYPE_CHECKING:
    from .tank import Tank as Tank


__all__ = ["ArrayLike", "FloatArray"]
