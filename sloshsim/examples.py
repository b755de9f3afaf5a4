"""The sample measurement files that come with sloshsim.

``points.csv`` (steady response points) and ``record.csv`` (a time record of a
shake and its free decay) are synthetic: made by sloshsim from known parameters
plus noise (``scripts/make_calibration_samples.py``; the truth is in each
file's header).  An installed copy carries the repository's ``examples/``
folder as the package ``sloshsim.samples``; a source tree has it beside the
package.  :func:`path` finds a file in either::

    from sloshsim import calibrate, examples

    fit = calibrate.fit_response(examples.path("points"), tank)

and ``sloshsim calibrate --example points`` (or ``record``) fits one from the
command line.
"""

from __future__ import annotations

from pathlib import Path

from .assets import packaged_file

__all__ = ["NAMES", "path", "paths"]

#: The samples, by name: the file each is.
NAMES: dict[str, str] = {"points": "points.csv", "record": "record.csv"}


def _source_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "examples"


def path(name: str) -> Path:
    """Absolute path of the sample ``name``.

    Parameters
    ----------
    name : {"points", "record"}
        ``"points"``: steady response points (for :func:`sloshsim.calibrate.fit_response`);
        ``"record"``: a time record (:func:`sloshsim.calibrate.fit_record`,
        :func:`sloshsim.calibrate.fit_backbone`).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        ``name`` is not a sample's name, or the file is missing from the installation.
    """
    if not isinstance(name, str) or name not in NAMES:
        raise ValueError(f"name must be one of {', '.join(map(repr, NAMES))} (got {name!r})")
    found = packaged_file("sloshsim.samples", NAMES[name])
    if found is not None:
        return found
    candidate = _source_dir() / NAMES[name]
    if candidate.is_file():
        return candidate
    raise ValueError(
        f"name must be a sample shipped with sloshsim (got {name!r}: {NAMES[name]!r} is neither in the "
        f"package sloshsim.samples nor in {str(_source_dir())!r})"
    )


def paths() -> dict[str, Path]:
    """Every sample's path, by name (see :func:`path`)."""
    return {name: path(name) for name in NAMES}
