"""The GL context: MUJOCO_GL defaults to EGL on Linux, and mujoco.Renderer gets EGL even when mujoco came first."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

if sys.platform.startswith("linux"):
    # Only effective if mujoco has not been imported yet (it reads MUJOCO_GL
    # once, at import); _egl_context() below covers the other case.
    os.environ.setdefault("MUJOCO_GL", "egl")


def _egl_context_patch() -> contextlib.AbstractContextManager[None]:
    """Make mujoco.Renderer use EGL even if mujoco was imported before MUJOCO_GL was set.

    mujoco chooses its GL context class when first imported.  If that was
    before this module set MUJOCO_GL=egl (the user's script imported mujoco
    first, without MUJOCO_GL), headless Linux would get GLFW, which needs a
    display.  When no display exists and the user did not ask for a backend,
    swap in mujoco's EGL context for the Renderer's construction only.
    """
    from mujoco.rendering.classic import gl_context

    chosen = getattr(gl_context, "_MUJOCO_GL", None)
    if not sys.platform.startswith("linux") or chosen not in ("",) or os.environ.get("DISPLAY"):
        return contextlib.nullcontext()
    if os.environ.get("MUJOCO_GL", "egl").lower() != "egl":
        return contextlib.nullcontext()
    from mujoco.egl import GLContext as EGLContext

    @contextlib.contextmanager
    def patched() -> Iterator[None]:
        old = gl_context.GLContext
        gl_context.GLContext = EGLContext
        try:
            yield
        finally:
            gl_context.GLContext = old

    return patched()
