"""The fits' compiled engine: building and loading ``_planar.c`` (beside this file).

A plain C library (no MuJoCo, no Python headers) called through :mod:`ctypes`.
Where it comes from, in order: the package (``pip install`` builds it, setup.py),
the cache directory of :mod:`sloshsim.analog._native` (``$SLOSHSIM_CACHE`` …),
or a build now into that cache with ``$CC`` (default ``cc``).  If none works,
:func:`kernel` is None, :func:`reason` says why, and
:class:`~sloshsim.calibrate._batch.PlanarBatch` runs its numpy loop (the same
arithmetic, about 100 times slower).  ``SLOSHSIM_NO_COMPILED`` forces that.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["SOURCE", "library_name", "build", "kernel", "reason"]

SOURCE = Path(__file__).with_name("_planar.c")

_state: dict[str, Any] = {"kernel": None, "tried": False, "reason": None}


def library_name() -> str:
    """``libsloshsim_planar-<source hash>.so``."""
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:10]
    ext = ".dylib" if sys.platform == "darwin" else (".dll" if sys.platform == "win32" else ".so")
    return f"libsloshsim_planar-{digest}{ext}"


def build(dest_dir: str | os.PathLike[str], *, cc: str | None = None) -> Path:
    """Compile the library into ``dest_dir`` (atomically); returns its path.  RuntimeError on failure."""
    dest = Path(dest_dir)
    dest.mkdir(parents=True, exist_ok=True)
    out = dest / library_name()
    cc = cc or os.environ.get("CC") or "cc"
    if shutil.which(cc) is None:
        raise RuntimeError(f"no C compiler ({cc!r} is not on PATH; set CC)")
    fd, tmp = tempfile.mkstemp(suffix=out.suffix, dir=dest)
    os.close(fd)
    # -O2 without -march: the same x86-64 baseline arithmetic on every machine (no FMA contraction)
    cmd = [cc, "-O2", "-shared", "-fPIC", "-std=c99", "-D_GNU_SOURCE", str(SOURCE), "-o", tmp, "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling {SOURCE.name} failed: {(proc.stderr or proc.stdout).strip()[:500]}")
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out


def _find() -> Path:
    from ..analog._native import _cache_dir

    name = library_name()
    packaged = Path(__file__).with_name(name)
    if packaged.is_file():
        return packaged
    cached = _cache_dir() / name
    if cached.is_file():
        return cached
    return build(cached.parent)


def kernel() -> Any:
    """The C function ``sloshsim_planar_dop853`` (ctypes), or None where it cannot be had."""
    if _state["tried"]:
        return _state["kernel"]
    _state["tried"] = True
    if os.environ.get("SLOSHSIM_NO_COMPILED"):
        _state["reason"] = "SLOSHSIM_NO_COMPILED is set"
        return None
    try:
        lib = ctypes.CDLL(str(_find()))
        fn = lib.sloshsim_planar_dop853
        dp = ctypes.POINTER(ctypes.c_double)
        fn.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_double, dp, dp, dp, ctypes.c_int, dp, dp, dp, dp, dp]
        fn.argtypes += [ctypes.c_int, dp, dp]
        fn.restype = None
        _state["kernel"] = fn
    except Exception as exc:  # any failure: the numpy loop serves
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        _state["reason"] = text
    return _state["kernel"]


def reason() -> str | None:
    """Why the compiled engine is not available (None if it is)."""
    kernel()
    return _state["reason"]
