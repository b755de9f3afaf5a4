"""The engines by name: one literal table, as scipy's ``METHODS`` of ``solve_ivp``.

An engine is a function ``simulate(model, motion, duration, *, initial=None,
t_eval=None, **options) -> Trajectory``:

* ``"reference"``: :func:`sloshsim.reference.simulate`, the scipy driver of any
  :class:`~sloshsim.system.System` (a user's own model included);
* ``"mujoco"``: :func:`sloshsim.analog.simulate`, the MuJoCo analog of the model
  kinds it has a builder for (``bauer``, ``liquid``, ``pendulum``, and any kind a
  user adds with :func:`sloshsim.analog.register_engine`).

The table names modules, so that choosing the reference engine never imports MuJoCo.
Everything that runs "the engine the user chose" (config, the planner, sweeps,
calibration) goes through :func:`simulate`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeAlias

from . import _validate as v

if TYPE_CHECKING:
    from .excitation import Excitation
    from .motion import TankMotion
    from .trajectory import Trajectory

__all__ = ["ENGINES", "lookup", "simulate", "check"]

#: An engine: ``simulate(model, motion, duration, *, initial=None, t_eval=None, **options)``.
SimulateFn: TypeAlias = "Callable[..., Trajectory]"

#: Engine name → its simulate function, as ``"module:function"``.
ENGINES: dict[str, str] = {
    "reference": "sloshsim.reference:simulate",
    "mujoco": "sloshsim.analog:simulate",
}


def check(engine: str) -> str:
    """``engine`` if it names an engine of :data:`ENGINES`, else a ValueError naming the choices."""
    return v.choice("engine", engine, tuple(ENGINES))


def lookup(engine: str) -> SimulateFn:
    """The simulate function of the named engine."""
    module, name = ENGINES[check(engine)].split(":")
    found: SimulateFn = getattr(importlib.import_module(module), name)
    return found


def simulate(
    engine: str,
    model: object,
    motion: Excitation | TankMotion | None = None,
    duration: float | None = None,
    **options: Any,
) -> Trajectory:
    """Run ``model`` under ``motion`` for ``duration`` s with the named engine."""
    return lookup(engine)(model, motion, duration, **options)
