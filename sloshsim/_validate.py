"""Input checks shared by every public constructor and function.

Each check raises ``ValueError`` whose message names the parameter, the value
given and the valid range, so that a user (or the command line, which prints
the message as its one-line error) can see at once what to change.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import TypeVar

import numpy as np

from ._typing import ArrayLike, FloatArray

__all__ = [
    "finite",
    "positive",
    "nonnegative",
    "integer_at_least",
    "integer_in",
    "in_range",
    "choice",
    "boolean",
    "positive_array",
]

_S = TypeVar("_S", bound=str)
_C = TypeVar("_C")


def _as_float(name: str, value: object, range_text: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise ValueError(f"{name} must be a real number {range_text} (got {value!r})")
    return float(value)


def finite(name: str, value: object) -> float:
    """Return ``value`` as a float; it must be a finite real number."""
    v = _as_float(name, value, "(finite)")
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite real number (got {value!r})")
    return v


def positive(name: str, value: object) -> float:
    """Return ``value`` as a float; it must be finite and > 0."""
    v = _as_float(name, value, "> 0")
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a finite number > 0 (got {value!r})")
    return v


def nonnegative(name: str, value: object) -> float:
    """Return ``value`` as a float; it must be finite and >= 0."""
    v = _as_float(name, value, ">= 0")
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"{name} must be a finite number >= 0 (got {value!r})")
    return v


def in_range(name: str, value: object, low: float, high: float, *, closed: bool = True) -> float:
    """Return ``value`` as a float; it must lie in [low, high] (or (low, high))."""
    br = ("[", "]") if closed else ("(", ")")
    text = f"in {br[0]}{low:g}, {high:g}{br[1]}"
    v = _as_float(name, value, text)
    ok = (low <= v <= high) if closed else (low < v < high)
    if not (math.isfinite(v) and ok):
        raise ValueError(f"{name} must be a finite number {text} (got {value!r})")
    return v


def integer_at_least(name: str, value: object, low: int) -> int:
    """Return ``value`` as an int; it must be an integer >= ``low``."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an integer >= {low} (got {value!r})")
    if isinstance(value, (numbers.Integral, np.integer)):
        v = int(value)
    elif isinstance(value, (numbers.Real, np.floating)) and math.isfinite(float(value)) and float(value).is_integer():
        # typeshed's numbers.Real declares no __int__ (its __trunc__ returns an Integral); float,
        # the numpy floats and Fraction, the Reals that get here, all convert with int().
        v = int(value)  # type: ignore[arg-type]
    else:
        raise ValueError(f"{name} must be an integer >= {low} (got {value!r})")
    if v < low:
        raise ValueError(f"{name} must be an integer >= {low} (got {value!r})")
    return v


def integer_in(name: str, value: object, low: int, high: int) -> int:
    """Return ``value`` as an int; it must be an integer in [low, high]."""
    text = f"an integer in [{low}, {high}]"
    try:
        n = integer_at_least(name, value, low)
    except ValueError:
        raise ValueError(f"{name} must be {text} (got {value!r})") from None
    if n > high:
        raise ValueError(f"{name} must be {text} (got {value!r})")
    return n


def instance(name: str, value: object, cls: type[_C], what: str | None = None) -> _C:
    """Return ``value``; it must be a ``cls`` (``what`` says so in the error; default "a <cls>")."""
    if not isinstance(value, cls):
        raise ValueError(f"{name} must be {what or 'a ' + cls.__name__} (got {type(value).__name__})")
    return value


def boolean(name: str, value: object) -> bool:
    """Return ``value`` as a bool; it must be True or False (not a string or a number, whose
    truth would be taken silently: ``"no"`` is true)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False (got {value!r})")
    return bool(value)


def choice(name: str, value: _S, allowed: Iterable[str]) -> _S:
    """Return ``value``; it must be one of ``allowed``."""
    options = tuple(allowed)
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, options))} (got {value!r})")
    return value


def _numeric(name: str, value: object, what: str) -> None:
    """ValueError unless ``value`` is real numbers (a scalar or nested sequences/arrays of them):
    not text, which ``np.asarray(..., dtype=float)`` would quietly parse, nor booleans."""
    raw = np.asarray(value, dtype=object) if not isinstance(value, np.ndarray) else value
    if raw.dtype.kind in "iuf":
        return
    flat = raw.ravel() if raw.dtype.kind == "O" else None
    if flat is not None and all(
        isinstance(x, (numbers.Real, np.floating, np.integer)) and not isinstance(x, (bool, np.bool_)) for x in flat
    ):
        return
    shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
    raise ValueError(f"{name} must be {what} (got {shown})")


def positive_array(name: str, value: ArrayLike) -> FloatArray:
    """Return ``value`` as a 1-D float array (a scalar becomes one element); every entry finite and > 0."""
    _numeric(name, value, "a finite number > 0 or a 1-D array of them")
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a finite number > 0 or a 1-D array of them (got shape {np.shape(value)})")
    bad = ~np.isfinite(arr) | (arr <= 0)
    if np.any(bad):
        got = f"{float(arr[bad][0])!r}" + (f" among {arr.size} values" if np.ndim(value) else "")
        raise ValueError(f"{name} must be a finite number > 0 or a 1-D array of them (got {got})")
    return arr
