"""The one interface every engine shares: a model and a motion in, a Trajectory out.

An engine is a function ``simulate(model, motion, duration, *, initial=None,
t_eval=None, **options) -> Trajectory``.  Engines are registered by name
(``"reference"``, ``"mujoco"``) and model kind (``model.kind``: ``"bauer"``,
``"liquid"``, ``"pendulum"``, or a user's comparison model), so that
:func:`sloshsim.reference.simulate` and :func:`sloshsim.analog.simulate` find the
implementation for a model without knowing its type, and a new model plugs in
by registering its own engines::

    sloshsim.engines.register("reference", "mymodel", my_reference_simulate)

The modules that implement engines register them when they are imported
(``sloshsim`` imports them all; MuJoCo engines import MuJoCo only when run).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeAlias

if TYPE_CHECKING:
    from .excitation import Excitation
    from .motion import TankMotion
    from .trajectory import Trajectory

__all__ = ["register", "lookup", "simulate", "registered", "ENGINES"]

#: Engine names.
ENGINES = ("reference", "mujoco")

#: An engine: ``simulate(model, motion, duration, *, initial=None, t_eval=None, **options)``.
SimulateFn: TypeAlias = "Callable[..., Trajectory]"

_registry: dict[tuple[str, str], SimulateFn | str] = {}


def _kind(model: object) -> str | None:
    kind = getattr(model, "kind", None)
    return kind if isinstance(kind, str) else None


def register(engine: str, kind: str, simulate: SimulateFn | str) -> None:
    """Make ``simulate`` the ``engine`` engine of models whose ``kind`` is ``kind``.

    ``simulate`` may be a callable or a string ``"module:function"`` imported on
    first use (so that registering a MuJoCo engine does not import MuJoCo).
    A later registration replaces an earlier one.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(map(repr, ENGINES))} (got {engine!r})")
    if not isinstance(kind, str) or not kind:
        raise ValueError(f"kind must be a non-empty string (got {kind!r})")
    if not (callable(simulate) or (isinstance(simulate, str) and ":" in simulate)):
        raise ValueError(f"simulate must be callable or 'module:function' (got {simulate!r})")
    _registry[(engine, kind)] = simulate


def registered(engine: str | None = None) -> list[tuple[str, str]]:
    """(engine, kind) pairs registered, sorted."""
    return sorted(key for key in _registry if engine is None or key[0] == engine)


def lookup(engine: str, model: object) -> SimulateFn:
    """The ``engine`` simulate function for ``model``; ValueError if none is registered."""
    kind = _kind(model)
    fn = None if kind is None else _registry.get((engine, kind))
    if fn is None or kind is None:
        kinds = sorted(k for e, k in _registry if e == engine)
        raise ValueError(
            f"model must be one with a registered {engine} engine, of kind {', '.join(kinds)} "
            f"(got {type(model).__name__}" + (f" of kind {kind!r})" if kind else ")")
        )
    if isinstance(fn, str):
        module, name = fn.split(":")
        found: SimulateFn = getattr(importlib.import_module(module), name)
        _registry[(engine, kind)] = found
        return found
    return fn


def simulate(
    engine: str,
    model: object,
    motion: Excitation | TankMotion | None = None,
    duration: float | None = None,
    **options: Any,
) -> Trajectory:
    """Run ``model`` under ``motion`` for ``duration`` s with the named engine."""
    return lookup(engine, model)(model, motion, duration, **options)


# The MuJoCo analog registers itself when imported; until then these names import it.
register("mujoco", "bauer", "sloshsim.analog:_simulate_slosh")
register("mujoco", "liquid", "sloshsim.analog:_simulate_slosh")
