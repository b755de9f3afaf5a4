"""Atomic file output: a killed run never leaves a half-written file under its final name.

* :func:`atomic_path`: one file, written beside its target and renamed onto it;
* :func:`atomic_set`: files that belong together (a plan's CSV and JSON, a Bode
  plot and its data), written into a temporary folder and moved into place
  together: either every target holds the new file, or every target keeps what
  it held before.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_set"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _replace(tmp: str | os.PathLike[str], path: Path) -> None:
    """``os.replace(tmp, path)``; a failure names ``path`` (the temporary name means nothing to a user)."""
    try:
        os.replace(tmp, path)
    except OSError as exc:
        raise type(exc)(exc.errno, f"cannot write {str(path)!r}: {exc.strerror or exc}") from None


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    The temporary file keeps ``path``'s suffix (or ``suffix``) so that writers
    that choose a format by extension (numpy, matplotlib, imageio) still work.
    On any exception the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=suffix or path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        os.chmod(tmp, 0o666 & ~_umask())
        _replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_set(*paths: str | os.PathLike[str]) -> Iterator[tuple[Path, ...]]:
    """Yield temporary paths for ``paths``; on success move them all into place, or none.

    The temporary paths have the targets' names in a private folder beside each
    target's folder (one per folder the targets are in), so that writers
    choosing a format by extension still work, and every move is a rename on
    the target's own file system (a set may span several).  The caller writes
    every one of them.  On success each target is replaced in turn; if a
    replacement fails (or the process is interrupted), the targets already
    replaced get their previous content back (or are removed if they did not
    exist), and the error names the target that could not be written.  On any
    exception in the body nothing is moved, and the folders made for the
    targets are removed again (those still empty).  The temporary folders are
    always removed.

    Parameters
    ----------
    *paths : path-like
        The targets, with distinct names.

    Yields
    ------
    tuple of Path
        One temporary path per target, in order.
    """
    targets = tuple(Path(p) for p in paths)
    if len({t.name for t in targets}) != len(targets):
        raise ValueError(f"paths must have distinct names (got {[str(t) for t in targets]})")
    if not targets:
        raise ValueError("paths must name at least one file")
    # The folders made for the targets go again if nothing is moved into them.
    made = [d for t in targets for d in (t.parent, *t.parent.parents) if not d.exists()]
    for t in targets:
        t.parent.mkdir(parents=True, exist_ok=True)
    folders: dict[Path, Path] = {}
    try:
        for t in targets:
            if t.parent not in folders:
                folders[t.parent] = Path(tempfile.mkdtemp(prefix=f".{t.stem}.", dir=t.parent))
        temps = tuple(folders[t.parent] / t.name for t in targets)
        yield temps
        for tmp, target in zip(temps, targets, strict=True):
            if not tmp.exists():
                raise FileNotFoundError(f"{str(target)!r} was not written")
            os.chmod(tmp, 0o666 & ~_umask())
        _commit(temps, targets)
    except BaseException:
        for folder in folders.values():
            shutil.rmtree(folder, ignore_errors=True)
        for d in sorted(set(made), key=lambda d: len(d.parts), reverse=True):
            with contextlib.suppress(OSError):  # only if empty: what another writer put there stays
                d.rmdir()
        raise
    finally:
        for folder in folders.values():
            shutil.rmtree(folder, ignore_errors=True)


def _commit(temps: tuple[Path, ...], targets: tuple[Path, ...]) -> None:
    """Replace every target by its temporary file; on any failure undo the replacements done.

    A target's previous content is kept beside its temporary file (the same file system).
    """
    backups: list[tuple[Path, Path | None]] = []  # (target, its previous content or None), in the order done
    try:
        for i, (tmp, target) in enumerate(zip(temps, targets, strict=True)):
            old: Path | None = None
            if target.exists():
                old = tmp.parent / f".previous.{i}"
                try:
                    os.link(target, old)
                except OSError:  # no hard links here: a copy keeps the previous content as well
                    shutil.copy2(target, old)
            _replace(tmp, target)
            backups.append((target, old))
    except BaseException:
        for target, old in reversed(backups):
            with contextlib.suppress(OSError):
                if old is None:
                    os.unlink(target)
                else:
                    os.replace(old, target)
        raise
