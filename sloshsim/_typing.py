"""Type aliases shared across sloshsim's annotations.

``FloatArray`` is a float64 array of any shape (the package's state vectors,
time grids and results); ``ArrayLike`` is anything numpy turns into one.
``Tank`` is the tank base class :class:`sloshsim.tank.Tank` (every tank kind
subclasses it).  It is imported on first use, not with this module: the tank
module imports this one, so the annotations can name ``Tank`` either under
``typing.TYPE_CHECKING`` or at run time without an import cycle.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np
import numpy.typing as npt

FloatArray: TypeAlias = npt.NDArray[np.float64]
ArrayLike: TypeAlias = npt.ArrayLike

if TYPE_CHECKING:
    from .tank import Tank as Tank


def __getattr__(name: str) -> Any:
    if name == "Tank":
        from .tank import Tank

        return Tank
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ArrayLike", "FloatArray", "Tank"]
