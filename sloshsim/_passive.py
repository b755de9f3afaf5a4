"""Owner of MuJoCo's one process-wide passive-force callback (``mjcb_passive``).

MuJoCo keeps a single global pointer for the passive callback, and two facts
shape how sloshsim uses it:

* compiling any model while a Python callback is installed fails, so the
  callback cannot simply stay installed: other code in the process (renderers,
  comparison models, the user's own) compiles models at any time;
* the callback is global, so it must serve every slosh model alive in the
  process and leave every other model exactly as it would be without sloshsim.

Hence: handlers are *registered* per compiled model (keyed by the address of
its ``mjModel``, removed when the model is garbage-collected), and the
dispatcher is *installed* only inside :func:`installed` — a re-entrant
context that restores whatever callback was there before, including None.
Models without a handler are passed to that previous callback (if any), so a
user's own callback keeps working for their models.  :func:`compile_spec`
compiles with no callback installed, even inside :func:`installed`.
Exceptions raised by a handler propagate out of ``mj_step`` unchanged.

Single-threaded use only: the installed state is process-wide.
"""

from __future__ import annotations

import contextlib
import weakref
from collections.abc import Callable, Iterator
from typing import TypeAlias

import mujoco

__all__ = ["register", "unregister", "is_registered", "installed", "is_installed", "compile_spec"]

#: A passive callback: ``handler(m, d)`` adds to ``d.qfrc_passive``.
PassiveCallback: TypeAlias = Callable[[mujoco.MjModel, mujoco.MjData], None]

_handlers: dict[int, PassiveCallback] = {}
_depth = 0
_saved: PassiveCallback | None = None  # the callback that was installed before ours


def _dispatch(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    handler = _handlers.get(m._address)
    if handler is not None:
        handler(m, d)
    elif _saved is not None:
        _saved(m, d)


def register(model: mujoco.MjModel, handler: PassiveCallback) -> None:
    """Call ``handler(m, d)`` from the passive stage of every step of ``model``.

    ``handler`` must *add* to ``d.qfrc_passive``.  It is dropped automatically
    when ``model`` is garbage-collected (so a later model at the same address
    is never served by a stale handler).
    """
    if not isinstance(model, mujoco.MjModel):
        raise ValueError(f"model must be a mujoco.MjModel (got {type(model).__name__})")
    if not callable(handler):
        raise ValueError(f"handler must be callable (got {handler!r})")
    address = model._address
    _handlers[address] = handler
    weakref.finalize(model, _forget, address, handler)


def _forget(address: int, handler: PassiveCallback) -> None:
    if _handlers.get(address) is handler:
        del _handlers[address]


def unregister(model: mujoco.MjModel) -> None:
    """Stop serving ``model`` (no error if it was not registered)."""
    _handlers.pop(model._address, None)


def is_registered(model: mujoco.MjModel) -> bool:
    return model._address in _handlers


def is_installed() -> bool:
    """True inside :func:`installed`."""
    return _depth > 0


@contextlib.contextmanager
def installed() -> Iterator[None]:
    """Install the dispatcher for the duration of the block (re-entrant).

    On exit — normal or by an exception — the callback that was installed
    before the outermost entry is put back.
    """
    global _depth, _saved
    if _depth == 0:
        previous = mujoco.get_mjcb_passive()
        _saved = previous
        mujoco.set_mjcb_passive(_dispatch)
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0:
            previous, _saved = _saved, None
            mujoco.set_mjcb_passive(previous)


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """``spec.compile()`` with no Python passive callback installed (MuJoCo raises otherwise)."""
    current = mujoco.get_mjcb_passive()
    if current is None:
        return spec.compile()
    mujoco.set_mjcb_passive(None)
    try:
        return spec.compile()
    finally:
        mujoco.set_mjcb_passive(current)
