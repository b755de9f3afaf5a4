"""The compiled passive physics: building and loading the ``sloshsim.passive`` engine plugin.

``sloshsim_passive.c`` (beside this file) is a MuJoCo engine plugin with the
passive capability (docs/analog.md §8).  It is compiled against the headers
that the installed ``mujoco`` wheel ships (``mujoco/include``) and linked to
its ``libmujoco``; no Python headers are needed.  The library's name carries
the MuJoCo version it was built for, so a wheel of another version is never
loaded into a mismatching MuJoCo.

Where the library comes from, in order:

1. the package itself — ``pip install`` builds it (setup.py's build step);
2. a cache directory (``$SLOSHSIM_CACHE``, else ``$XDG_CACHE_HOME/sloshsim``, else
   ``~/.cache/sloshsim``), where an earlier run built it;
3. a build now into that cache, with the C compiler ``$CC`` (default ``cc``).

If none works, :func:`available` is False, :func:`reason` says why in one line,
and sloshsim uses the Python callback, saying so once (a :class:`UserWarning`).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypedDict

import numpy as np

__all__ = [
    "PLUGIN",
    "SOURCE",
    "library_name",
    "build",
    "find",
    "load",
    "available",
    "reason",
    "warn_once",
    "sampled_run",
    "motion_at",
]

#: The plugin's registered name.
PLUGIN = "sloshsim.passive"
#: The C source.
SOURCE = Path(__file__).with_name("sloshsim_passive.c")


class _State(TypedDict):
    loaded: bool | None  # None until the first load()
    reason: str | None
    warned: bool
    path: Path | None  # the library loaded


_state: _State = {"loaded": None, "reason": None, "warned": False, "path": None}
_run_fn: list[Any] = []  # the library's sloshsim_run, once looked up
_motion_fn: list[Any] = []  # its sloshsim_motion_at


def _mujoco_paths() -> tuple[Path, Path | None, int]:
    import mujoco

    root = Path(mujoco.__file__).resolve().parent
    libs = sorted(root.glob("libmujoco.so*")) + sorted(root.glob("libmujoco*.dylib")) + sorted(root.glob("mujoco*.dll"))
    return root / "include", (libs[0] if libs else None), int(mujoco.mj_version())


def library_name(version: int | None = None) -> str:
    """``libsloshsim_passive-<mujoco version>-<source hash>.so``."""
    if version is None:
        version = _mujoco_paths()[2]
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:10]
    ext = ".dylib" if sys.platform == "darwin" else (".dll" if sys.platform == "win32" else ".so")
    return f"libsloshsim_passive-{version}-{digest}{ext}"


def build(
    dest_dir: str | os.PathLike[str],
    *,
    include_dir: str | os.PathLike[str] | None = None,
    libmujoco: str | os.PathLike[str] | None = None,
    version: int | None = None,
    cc: str | None = None,
    packaged: bool = False,
) -> Path:
    """Compile the plugin into ``dest_dir`` (atomically); returns the library's path.

    ``include_dir``, ``libmujoco`` and ``version`` default to the installed
    ``mujoco`` wheel's.  ``packaged``: the library goes into sloshsim's package
    (install time), so it finds libmujoco relative to itself, in the
    site-packages that holds both; otherwise (the cache) at the absolute path of
    the ``mujoco`` it was built against.  Raises RuntimeError with the compiler's
    message on failure.
    """
    if include_dir is None or libmujoco is None or version is None:
        inc, lib, ver = _mujoco_paths()
        include_dir = include_dir or inc
        libmujoco = libmujoco or lib
        version = version or ver
    if libmujoco is None:
        raise RuntimeError("the mujoco wheel has no libmujoco to link against")
    dest_dir = Path(dest_dir)
    dest_dir.mkdir(parents=True, exist_ok=True)
    out = dest_dir / library_name(version)
    cc = cc or os.environ.get("CC") or "cc"
    if shutil.which(cc) is None:
        raise RuntimeError(f"no C compiler ({cc!r} is not on PATH; set CC)")
    libdir = Path(libmujoco).parent
    fd, tmp = tempfile.mkstemp(suffix=out.suffix, dir=dest_dir)
    os.close(fd)
    cmd = [
        cc,
        "-O2",
        "-shared",
        "-fPIC",
        "-std=c99",
        "-D_GNU_SOURCE",
        f"-I{include_dir}",
        str(SOURCE),
        "-o",
        tmp,
        str(libmujoco),
        "-lm",
    ]
    if sys.platform.startswith("linux"):
        # Packaged: the library sits in site-packages/sloshsim/analog, libmujoco in
        # site-packages/mujoco.  (MuJoCo's Python module has it loaded anyway by the time
        # the plugin is, and the soname matches.)
        cmd += ["-Wl,-rpath,$ORIGIN/../../mujoco" if packaged else f"-Wl,-rpath,{libdir}"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling the plugin failed: {(proc.stderr or proc.stdout).strip()[:500]}")
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out


def _cache_dir() -> Path:
    if os.environ.get("SLOSHSIM_CACHE"):
        return Path(os.environ["SLOSHSIM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "sloshsim"


def find(*, build_if_missing: bool = True) -> Path:
    """The library for the installed MuJoCo: packaged, cached, or built now into the cache."""
    name = library_name()
    packaged = Path(__file__).with_name(name)
    if packaged.is_file():
        return packaged
    cached = _cache_dir() / name
    if cached.is_file():
        return cached
    if not build_if_missing:
        raise RuntimeError(f"no compiled plugin {name} (not packaged, not in {cached.parent})")
    return build(cached.parent)


def load() -> bool:
    """Register the plugin with MuJoCo (once per process); False if it cannot be had here."""
    loaded = _state["loaded"]
    if loaded is not None:
        return loaded
    if os.environ.get("SLOSHSIM_NO_COMPILED"):
        _state["reason"] = "SLOSHSIM_NO_COMPILED is set"
        _state["loaded"] = False
        return False
    try:
        import mujoco

        path = find()
        mujoco.mj_loadPluginLibrary(str(path))
        _check_registered()
        _state["loaded"] = True
        _state["path"] = path
    except Exception as exc:  # any failure means: use the Python callback
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        _state["reason"] = text
        _state["loaded"] = False
        return False
    return True


def _check_registered() -> None:
    import mujoco

    spec = mujoco.MjSpec.from_string(f"""<mujoco><extension><plugin plugin="{PLUGIN}"/></extension>
      <worldbody><body><joint type="slide"/><geom size="0.1"/></body></worldbody></mujoco>""")
    spec.compile()  # fails unless the plugin is registered


def available() -> bool:
    """True if the compiled physics can be used in this process."""
    return load()


def reason() -> str | None:
    """Why the compiled physics is not available (None if it is)."""
    load()
    return _state["reason"]


def warn_once() -> None:
    """Say once per process that the Python callback is used instead, and why."""
    if not _state["warned"] and not available():
        _state["warned"] = True
        warnings.warn(
            f"sloshsim: the compiled passive physics is not available ({reason()}); using the Python callback",
            UserWarning,
            stacklevel=3,
        )


def _runner() -> Any:
    """The library's ``sloshsim_run`` through ctypes (the library MuJoCo loaded, so one copy)."""
    if not _run_fn:
        path = _state["path"]
        if not load() or path is None:
            raise RuntimeError(f"the compiled passive physics is not available here: {reason()}")
        fn = ctypes.CDLL(str(path)).sloshsim_run
        dp, ip, i = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int), ctypes.c_int
        vp = ctypes.c_void_p
        fn.argtypes = [vp, vp, i, dp, ctypes.c_double, i, i, ip, dp, i, i, dp, dp, dp, dp, ip, ip, i, ip, dp, dp]
        fn.restype = i
        _run_fn.append(fn)
    return _run_fn[0]


def _ptr(a: np.ndarray[Any, Any], kind: Any) -> Any:
    return a.ctypes.data_as(ctypes.POINTER(kind))


def sampled_run(
    model: Any,
    data: Any,
    t_eval: np.ndarray[Any, Any],
    dt_max: float,
    badqacc: int,
    walls: list[tuple[int, float]],
    lam_adr: int,
    out: dict[str, np.ndarray[Any, Any]],
    bodies: Sequence[int] = (),
) -> tuple[int, int, int]:
    """Step ``data`` through the samples ``t_eval`` in C, with no Python between them.

    The loop of :meth:`sloshsim.analog.MultiSimulation.run_all` (the same steps,
    the same arithmetic: bit-identical), for a model whose passive physics is
    the plugin's.  ``walls``: (qpos address of a slosh mass's x joint, a²) per
    mass; ``out``: C-contiguous float arrays "qpos", "qvel", "sens", "lam" of
    one row per sample, filled up to the returned count, and with ``bodies``
    (body ids) also "xpos", (n, len(bodies), 3), and "xmat", (n, len(bodies),
    9): their poses at the samples.  Returns (good
    samples, reason, which): reason 0 none, 1 MuJoCo's bad-acceleration
    warning, 2 a non-finite state, 3 the wall of mass ``which``.
    """
    fn = _runner()
    t = np.ascontiguousarray(t_eval, dtype=float)
    adr = np.array([w[0] for w in walls] or [0], dtype=np.intc)
    r2 = np.array([w[1] for w in walls] or [0.0], dtype=float)
    ids = np.array(list(bodies) or [0], dtype=np.intc)
    nb = len(bodies)
    if nb and not (np.all(ids >= 0) and np.all(ids < model.nbody)):
        raise ValueError(f"bodies must be body ids of the model (got {list(bodies)})")
    sizes = {"xpos": (nb, 3), "xmat": (nb, 9)}
    for key in ("qpos", "qvel", "sens", "lam", *(sizes if nb else ())):
        arr = out[key]
        if arr.dtype != np.float64 or not arr.flags.c_contiguous or len(arr) < len(t):
            raise ValueError(f"out[{key!r}] must be a C-contiguous float array of one row per sample")
        if key in sizes and arr.shape[1:] != sizes[key]:
            raise ValueError(f"out[{key!r}] must be of shape (n, {', '.join(map(str, sizes[key]))})")
    dummy = np.zeros(1)
    xpos = out["xpos"] if nb else dummy
    xmat = out["xmat"] if nb else dummy
    why, which = ctypes.c_int(0), ctypes.c_int(-1)
    done = fn(
        model._address,
        data._address,
        len(t),
        _ptr(t, ctypes.c_double),
        float(dt_max),
        int(badqacc),
        len(walls),
        _ptr(adr, ctypes.c_int),
        _ptr(r2, ctypes.c_double),
        int(lam_adr),
        out["lam"].shape[1],
        _ptr(out["qpos"], ctypes.c_double),
        _ptr(out["qvel"], ctypes.c_double),
        _ptr(out["sens"], ctypes.c_double),
        _ptr(out["lam"], ctypes.c_double),
        ctypes.byref(why),
        ctypes.byref(which),
        nb,
        _ptr(ids, ctypes.c_int),
        _ptr(xpos, ctypes.c_double),
        _ptr(xmat, ctypes.c_double),
    )
    return int(done), why.value, which.value


def motion_at(model: Any, data: Any, drive: int, t: float, instance: int = 0) -> tuple[float, float, float]:
    """(x, ẋ, ẍ) of drive ``drive``'s motion at ``t`` as the plugin computes it at a step.

    What the compiled physics prescribes (the motion in ``data``'s plugin state,
    the instance's tables): tests hold it equal, to the bit, to
    :func:`sloshsim._motionfn.scalar_motion`, the Python callback's.
    """
    if not _motion_fn:
        _runner()  # loads the library
        fn = ctypes.CDLL(str(_state["path"])).sloshsim_motion_at
        fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_double]
        fn.argtypes += [ctypes.POINTER(ctypes.c_double)]
        fn.restype = ctypes.c_int
        _motion_fn.append(fn)
    out = (ctypes.c_double * 3)()
    if _motion_fn[0](model._address, data._address, int(instance), int(drive), float(t), out) != 0:
        raise ValueError(f"no drive {drive} in plugin instance {instance} of this model")
    return out[0], out[1], out[2]
