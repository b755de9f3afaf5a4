"""Progress bars for long work: shown on a terminal, silent when output is piped.

Everything that loops for a while (sweeps, maps, renders, figures) takes a
``progress`` argument and wraps its loop with :func:`bar`.  ``progress=None``
(the default) means "show a bar if standard error is a terminal", so a user
at a shell sees one and a script, a pipe, CI or a test sees nothing.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from types import TracebackType
from typing import IO, Generic, Literal, Never, Protocol, Self, TypeVar, overload

__all__ = ["bar", "enabled", "ProgressBar"]

_T = TypeVar("_T")
_T_co = TypeVar("_T_co", covariant=True)


class ProgressBar(Protocol[_T_co]):
    """What :func:`bar` returns, a tqdm bar or its silent stand-in: the calls sloshsim makes of it."""

    def __iter__(self) -> Iterator[_T_co]: ...

    def update(self, n: float = 1) -> object: ...

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None: ...

    def set_description(self, desc: str | None = None, refresh: bool = True) -> None: ...

    def close(self) -> None: ...

    def __enter__(self) -> Self: ...

    def __exit__(
        self, exc_type: type[BaseException] | None, exc_value: BaseException | None, traceback: TracebackType | None, /
    ) -> Literal[False] | None: ...


def enabled(progress: bool | None = None, stream: IO[str] | None = None) -> bool:
    """Whether to show a bar: ``progress`` if it is a bool, else ``stream`` is a TTY."""
    if progress is not None:
        return bool(progress)
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except ValueError:  # a closed stream
        return False


@overload
def bar(
    iterable: Iterable[_T],
    *,
    total: float | None = None,
    desc: str = "",
    unit: str = "it",
    progress: bool | None = None,
    leave: bool = False,
) -> ProgressBar[_T]: ...
@overload
def bar(
    iterable: None = None,
    *,
    total: float | None = None,
    desc: str = "",
    unit: str = "it",
    progress: bool | None = None,
    leave: bool = False,
) -> ProgressBar[Never]: ...
def bar(
    iterable: Iterable[_T] | None = None,
    *,
    total: float | None = None,
    desc: str = "",
    unit: str = "it",
    progress: bool | None = None,
    leave: bool = False,
) -> ProgressBar[_T] | ProgressBar[Never]:
    """A tqdm bar over ``iterable`` (or a manual one with ``total``), or a silent stand-in.

    The silent stand-in supports the same calls used in sloshsim (iteration,
    ``update``, ``set_postfix_str``, ``close``, context manager), so callers never
    branch on whether a bar is shown.
    """
    if not enabled(progress):
        return _Silent(iterable)
    from tqdm import tqdm

    return tqdm(iterable, total=total, desc=desc, unit=unit, leave=leave, file=sys.stderr, dynamic_ncols=True)


class _Silent(Generic[_T]):
    def __init__(self, iterable: Iterable[_T] | None = None) -> None:
        self._it = iterable

    def __iter__(self) -> Iterator[_T]:
        return iter(self._it if self._it is not None else ())

    def update(self, n: float = 1) -> None:
        pass

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None:
        pass

    def set_description(self, desc: str | None = None, refresh: bool = True) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> Literal[False]:
        return False
