"""The one place that finds sloshsim's MJCF files.

An installed copy carries the repository's top-level ``mjcf/`` folder as the
package ``sloshsim.mjcf`` (pyproject maps one onto the other); a source tree
has it beside the package.  Everything that loads a model file goes through
:func:`mjcf_path` / :func:`load_spec`, so both layouts work.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import mujoco

__all__ = ["mjcf_path", "mjcf_text", "load_spec", "packaged_file", "TANK_XML", "ROCKET_XML"]

#: The tank with one slosh mass (see the comments in the file).
TANK_XML = "tank.xml"
#: An example vehicle for :func:`sloshsim.analog.build_many`: a free body ``hull``.
ROCKET_XML = "rocket.xml"


def packaged_file(package: str, name: str) -> Path | None:
    """The file ``name`` of the installed data package ``package``, if there is one."""
    try:
        root = importlib.resources.files(package)
    except (ModuleNotFoundError, TypeError):
        return None
    candidate = root.joinpath(name)
    if not candidate.is_file():
        return None
    # MuJoCo and the CSV readers open files by path; an installed package is a
    # real directory, and as_file() returns that path itself (it would extract
    # from a zip otherwise).
    with importlib.resources.as_file(candidate) as path:
        return Path(path) if Path(path).is_file() else None


def _installed(name: str) -> Path | None:
    """The file from the installed package ``sloshsim.mjcf``, if there is one."""
    return packaged_file("sloshsim.mjcf", name)


def _source_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "mjcf"


def mjcf_path(name: str = TANK_XML) -> Path:
    """Absolute path of the MJCF file ``name`` (e.g. ``"tank.xml"``).

    Raises
    ------
    ValueError
        If no such file is shipped with sloshsim.
    """
    if not isinstance(name, str) or not name or Path(name).name != name:
        raise ValueError(f"name must be a plain MJCF file name such as 'tank.xml' (got {name!r})")
    found = _installed(name)
    if found is not None:
        return found
    candidate = _source_dir() / name
    if candidate.is_file():
        return candidate
    raise ValueError(
        f"name must be an MJCF file shipped with sloshsim (got {name!r}; looked in the package "
        f"sloshsim.mjcf and in {str(_source_dir())!r})"
    )


def mjcf_text(name: str = TANK_XML) -> str:
    """The XML text of the MJCF file ``name``."""
    return mjcf_path(name).read_text(encoding="utf-8")


def load_spec(name: str = TANK_XML) -> mujoco.MjSpec:
    """A fresh :class:`mujoco.MjSpec` parsed from the MJCF file ``name`` (not compiled)."""
    import mujoco

    return mujoco.MjSpec.from_string(mjcf_text(name))
