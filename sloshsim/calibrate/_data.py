"""Reading and checking calibration data: response points and time records.

Both kinds come as a CSV file (path) or as a mapping of column name → 1-D array.
Every problem is one ``ValueError`` line naming the source, the row and the
column, so that a user can open the file at the right place.  Rows are counted
as data rows (1 = the first row after the header) and the file's line number is
given beside it.

File formats (units in the column names; ``#`` starts a comment line):

points — one row per measured steady response
    ``y0_m`` *or* ``forcing``           excitation amplitude y0 (m) or y0/a
    ``frequency_hz`` *or* ``nu``        excitation frequency Ω/2π (Hz) or Ω/ω_s
    ``wave_m`` *or* ``mass_m``          in-plane amplitude: wall wave x̄_w (m) on
    *or* ``cg_m``                       the excitation axis, slosh-mass
                                        displacement (m) along it, or the whole
                                        liquid's centre-of-mass displacement (m)
    ``wave_cross_m`` / ``mass_cross_m`` optional out-of-plane amplitude (m),
    / ``cg_cross_m``                    the same kind as the in-plane one
    ``regime``                          optional: planar, rotary, erratic or empty

record — one row per sample
    ``t_s``       time (s), strictly increasing
    ``y_m``       tank displacement y_T along the excitation (m)
    ``force_N``   lateral liquid force on the tank along y (N)      } at least
    ``wave_m``    wall wave elevation at θ = 0, on the +y wall (m)  } one of
    ``cg_m``      lateral displacement of the whole liquid's centre } them
                  of mass relative to the tank, along y (m)
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from .._typing import ArrayLike, FloatArray

__all__ = ["Points", "Record", "read_points", "read_record", "REGIMES", "PointsSource", "RecordSource"]

#: A column of a mapping: a 1-D array or sequence (None or NaN marks an empty cell).
_Column: TypeAlias = ArrayLike | Sequence[object]
#: Where a table comes from: the path of a CSV file, or a mapping of column name to column.
_TableSource: TypeAlias = str | Path | Mapping[str, _Column]
#: What :func:`read_points` reads (a :class:`Points` is returned as it is).
PointsSource: TypeAlias = "_TableSource | Points"
#: What :func:`read_record` reads (a :class:`Record` is returned as it is).
RecordSource: TypeAlias = "_TableSource | Record"

#: Regime labels a point may carry (the values of :class:`sloshsim.stability.Regime`
#: that an experiment can observe: "planar+rotary" is a property of a model, an
#: experiment sees one of the two).
REGIMES = ("planar", "rotary", "erratic")

_ALTERNATIVES_POINTS = (("y0_m", "forcing"), ("frequency_hz", "nu"), ("wave_m", "mass_m", "cg_m"))
_CROSS = {"wave_m": "wave_cross_m", "mass_m": "mass_cross_m", "cg_m": "cg_cross_m"}
_POINT_COLUMNS = ("y0_m", "forcing", "frequency_hz", "nu") + tuple(_CROSS) + tuple(_CROSS.values()) + ("regime",)
_RECORD_COLUMNS = ("t_s", "y_m", "force_N", "wave_m", "cg_m")
#: The sensor streams of a record, in their order, and their columns.
STREAM_COLUMNS = {"force": "force_N", "wave": "wave_m", "cg": "cg_m"}


@dataclass(frozen=True, eq=False)
class Points:
    """Measured steady responses, as read (units of the source's columns).

    Arrays of shape (n,).

    Attributes
    ----------
    excitation : y0 in m (``excitation_kind == "y0_m"``) or y0/a (``"forcing"``).
    frequency : Ω/2π in Hz (``frequency_kind == "frequency_hz"``) or ν = Ω/ω_s (``"nu"``).
    amplitude : in-plane amplitude, m (wall wave, slosh mass or liquid c.g., ``amplitude_kind``);
        NaN where only the regime was observed.
    cross : out-of-plane amplitude, m, or None when the source has no such column
        (NaN in rows that leave it empty).
    regime : object array of "planar", "rotary", "erratic" or "" (not observed).
    source : str, what the points came from (for messages).
    """

    excitation: FloatArray
    excitation_kind: str
    frequency: FloatArray
    frequency_kind: str
    amplitude: FloatArray
    amplitude_kind: str
    cross: FloatArray | None
    regime: npt.NDArray[np.object_]
    source: str

    def __len__(self) -> int:
        return len(self.frequency)


@dataclass(frozen=True, eq=False)
class Record:
    """A time record: tank displacement and the sensor streams, arrays of shape (n,).

    Attributes
    ----------
    t : s, strictly increasing.
    y : tank displacement y_T, m.
    force : lateral liquid force on the tank F_y, N, or None.
    wave : wall wave elevation at θ = 0, m, or None.
    source : str, for messages.
    cg : lateral displacement of the liquid's centre of mass relative to the tank, m, or None.
    """

    t: FloatArray
    y: FloatArray
    force: FloatArray | None
    wave: FloatArray | None
    source: str
    cg: FloatArray | None = None

    def __len__(self) -> int:
        return len(self.t)

    @property
    def streams(self) -> tuple[str, ...]:
        """The sensor streams present, of ("force", "wave", "cg")."""
        return tuple(name for name in STREAM_COLUMNS if getattr(self, name) is not None)


# -- low-level table reading -------------------------------------------------------------


class _Table:
    """Columns of strings with, per row, its line number in the file (None for a mapping).

    A file's cells are strings; a mapping's are whatever its arrays hold (numbers,
    strings, None), which is why a cell is typed ``Any``.
    """

    def __init__(
        self,
        source: str,
        header: list[str],
        rows: list[list[Any]],
        lines: list[int] | None,
        header_line: int | None = None,
    ) -> None:
        self.source = source
        # "header (line k)" in a file, "columns" for a mapping: where a missing column is missing.
        self.head = f"header (line {header_line})" if header_line is not None else "columns"
        self.header = header
        self.rows = rows
        self.lines = lines

    def where(self, i: int, column: str) -> str:
        line = f" (line {self.lines[i]})" if self.lines is not None else ""
        return f"{self.source}: row {i + 1}{line}, column {column!r}"

    def has(self, name: str) -> bool:
        return name in self.header

    def strings(self, name: str) -> list[Any]:
        j = self.header.index(name)
        return [row[j] for row in self.rows]

    def numbers(
        self, name: str, *, allow_empty: bool = False, low: float | None = None, strict: bool = False, unit: str = ""
    ) -> FloatArray:
        """Column ``name`` as floats; empty cells → NaN when allowed; each checked against ``low``."""
        out = np.empty(len(self.rows))
        u = f" {unit}" if unit else ""
        for i, text in enumerate(self.strings(name)):
            text = text.strip() if isinstance(text, str) else text
            # A mapping marks an empty cell by None or NaN, a file by nothing between commas.
            empty = (
                text is None
                or (isinstance(text, str) and text == "")
                or (isinstance(text, (float, np.floating)) and math.isnan(text))
            )
            if empty:
                if allow_empty:
                    out[i] = math.nan
                    continue
                raise ValueError(f"{self.where(i, name)}: empty cell; a number{u} is required")
            try:
                x = float(text)
            except (TypeError, ValueError):
                raise ValueError(f"{self.where(i, name)}: {text!r} is not a number") from None
            if not math.isfinite(x):
                raise ValueError(f"{self.where(i, name)}: {text!r} is not a finite number")
            if low is not None and (x <= low if strict else x < low):
                rel = ">" if strict else ">="
                raise ValueError(f"{self.where(i, name)}: {x:g}{u} must be {rel} {low:g}")
            out[i] = x
        return out


def _source_name(data: object) -> str:
    return repr(str(data)) if isinstance(data, (str, Path)) else "the mapping"


def _read_table(data: _TableSource, known: tuple[str, ...], what: str) -> _Table:
    if isinstance(data, Mapping):
        return _mapping_table(data, known, what)
    if not isinstance(data, (str, Path)):
        raise ValueError(
            f"{what} must be the path of a CSV file or a mapping of column name to array (got {type(data).__name__})"
        )
    path = Path(data)
    name = repr(str(path))
    try:
        # utf-8-sig: a spreadsheet's CSV often starts with a byte-order mark.
        with open(path, newline="", encoding="utf-8-sig") as fh:
            lines = fh.read().splitlines()
    except FileNotFoundError:
        raise ValueError(f"{what} file {name} does not exist") from None
    except IsADirectoryError:
        raise ValueError(f"{what} file {name} is a directory, not a CSV file") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{what} file {name} is not UTF-8 text (byte {exc.start})") from None
    header: list[str] | None = None
    rows: list[list[Any]] = []
    numbers: list[int] = []
    for k, raw in enumerate(lines, start=1):
        if not raw.strip() or raw.lstrip().startswith("#"):
            continue
        cells = next(csv.reader([raw]))
        if header is None:
            header = [c.strip() for c in cells]
            header_line = k
            continue
        if len(cells) != len(header):
            raise ValueError(
                f"{name}: row {len(rows) + 1} (line {k}) has {len(cells)} cells, the header "
                f"(line {header_line}) names {len(header)} columns"
            )
        rows.append(cells)
        numbers.append(k)
    if header is None:
        raise ValueError(f"{what} file {name} has no header line (expected columns such as {', '.join(known)})")
    unknown = [c for c in header if c not in known]
    if unknown:
        raise ValueError(
            f"{name}: header (line {header_line}) has unknown column {unknown[0]!r}; known columns: {', '.join(known)}"
        )
    dup = [c for c in header if header.count(c) > 1]
    if dup:
        raise ValueError(f"{name}: header (line {header_line}) names column {dup[0]!r} twice")
    if not rows:
        raise ValueError(f"{what} file {name} has a header but no data rows")
    return _Table(name, header, rows, numbers, header_line)


def _mapping_table(data: Mapping[str, _Column], known: tuple[str, ...], what: str) -> _Table:
    unknown = [str(c) for c in data if c not in known]
    if unknown:
        raise ValueError(f"{what} mapping has unknown column {unknown[0]!r}; known columns: {', '.join(known)}")
    header = list(data)
    cols: list[list[Any]] = []
    n: int | None = None
    for name in header:
        col = data[name]
        arr = np.asarray(col, dtype=object)
        if arr.ndim != 1:
            raise ValueError(f"{what} mapping: column {name!r} must be 1-D (got shape {arr.shape})")
        if n is None:
            n = len(arr)
        elif len(arr) != n:
            raise ValueError(f"{what} mapping: column {name!r} has {len(arr)} rows, column {header[0]!r} has {n}")
        cols.append(list(arr))
    if not n:
        raise ValueError(f"{what} mapping has no rows")
    rows = [list(r) for r in zip(*cols)]
    return _Table("the mapping", header, rows, None)


def _one_of(table: _Table, names: tuple[str, ...], what: str) -> str:
    present = [c for c in names if table.has(c)]
    if len(present) > 1:
        raise ValueError(f"{table.source}: {table.head} has both {present[0]!r} and {present[1]!r}; give one {what}")
    if not present:
        raise ValueError(
            f"{table.source}: {table.head} is missing column {' or '.join(map(repr, names))} ({what}); "
            f"it has {', '.join(table.header)}"
        )
    return present[0]


# -- points -------------------------------------------------------------------------------


def read_points(points: PointsSource) -> Points:
    """Read and check response points from a CSV path or a mapping of arrays.

    Parameters
    ----------
    points : str, Path, Points or Mapping
        See the module docstring (and the README) for the columns and units.

    Returns
    -------
    Points

    Raises
    ------
    ValueError
        One line naming the row and column of the first problem: a missing or
        unknown column, a non-numeric or empty cell, a negative amplitude or
        frequency, an unknown regime, a row with neither amplitude nor regime.
    """
    if isinstance(points, Points):
        return points
    table = _read_table(points, _POINT_COLUMNS, "points")
    ex_kind = _one_of(table, _ALTERNATIVES_POINTS[0], "excitation amplitude: y0 in m or y0/a")
    fr_kind = _one_of(table, _ALTERNATIVES_POINTS[1], "frequency: Hz or Omega/omega_s")
    amp_kind = _one_of(
        table, _ALTERNATIVES_POINTS[2], "in-plane amplitude: wall wave, slosh mass or liquid centre of mass, m"
    )
    cross_name = _CROSS[amp_kind]
    for other in (c for k, c in _CROSS.items() if k != amp_kind):
        if table.has(other):
            raise ValueError(
                f"{table.source}: column {other!r} does not match the in-plane {amp_kind!r}; use {cross_name!r}"
            )
    excitation = table.numbers(ex_kind, low=0.0, strict=True, unit="m" if ex_kind == "y0_m" else "")
    frequency = table.numbers(fr_kind, low=0.0, strict=True, unit="Hz" if fr_kind == "frequency_hz" else "")
    amplitude = table.numbers(amp_kind, allow_empty=True, low=0.0, unit="m")
    cross = table.numbers(cross_name, allow_empty=True, low=0.0, unit="m") if table.has(cross_name) else None
    regime = np.full(len(table.rows), "", dtype=object)
    if table.has("regime"):
        for i, text in enumerate(table.strings("regime")):
            blank = text is None or (isinstance(text, (float, np.floating)) and math.isnan(text))
            label = "" if blank else str(text).strip().lower()
            if label and label not in REGIMES:
                raise ValueError(
                    f"{table.where(i, 'regime')}: {text!r} is not a regime; use one of "
                    f"{', '.join(REGIMES)} or leave it empty"
                )
            regime[i] = label
    for i in range(len(table.rows)):
        if math.isnan(amplitude[i]) and not regime[i]:
            raise ValueError(
                f"{table.where(i, amp_kind)}: empty cell; give the amplitude, or the regime when only that was observed"
            )
        if cross is not None and not math.isnan(cross[i]) and math.isnan(amplitude[i]):
            raise ValueError(f"{table.where(i, amp_kind)}: empty cell, but {cross_name!r} is given")
    return Points(
        excitation=excitation,
        excitation_kind=ex_kind,
        frequency=frequency,
        frequency_kind=fr_kind,
        amplitude=amplitude,
        amplitude_kind=amp_kind,
        cross=cross,
        regime=regime,
        source=table.source,
    )


# -- records ------------------------------------------------------------------------------


def read_record(record: RecordSource) -> Record:
    """Read and check a time record from a CSV path or a mapping of arrays.

    Parameters
    ----------
    record : str, Path, Record or Mapping
        Columns ``t_s``, ``y_m`` and at least one of ``force_N``, ``wave_m``, ``cg_m``.

    Returns
    -------
    Record

    Raises
    ------
    ValueError
        One line naming the row and column of the first problem: a missing or
        unknown column, a non-numeric or empty cell, a time not after the
        previous one, fewer than 10 samples.
    """
    if isinstance(record, Record):
        return record
    table = _read_table(record, _RECORD_COLUMNS, "record")
    for name in ("t_s", "y_m"):
        if not table.has(name):
            raise ValueError(
                f"{table.source}: {table.head} is missing column {name!r}; it has {', '.join(table.header)}"
            )
    if not any(table.has(c) for c in STREAM_COLUMNS.values()):
        raise ValueError(
            f"{table.source}: {table.head} is missing column 'force_N' or 'wave_m' or 'cg_m' (a sensor stream); "
            f"it has {', '.join(table.header)}"
        )
    t = table.numbers("t_s", unit="s")
    for i in range(1, len(t)):
        if not t[i] > t[i - 1]:
            raise ValueError(
                f"{table.where(i, 't_s')}: time {t[i]:g} s is not after the previous row's "
                f"{t[i - 1]:g} s (times must increase strictly)"
            )
    y = table.numbers("y_m", unit="m")
    force = table.numbers("force_N", unit="N") if table.has("force_N") else None
    wave = table.numbers("wave_m", unit="m") if table.has("wave_m") else None
    cg = table.numbers("cg_m", unit="m") if table.has("cg_m") else None
    if len(t) < 10:
        raise ValueError(f"{table.source}: {len(t)} rows; a record needs at least 10 samples")
    return Record(t=t, y=y, force=force, wave=wave, source=table.source, cg=cg)


def write_csv(
    path: str | os.PathLike[str], columns: Mapping[str, Sequence[Any] | np.ndarray], comments: Sequence[str]
) -> Path:
    """Write ``columns`` (name → array) as CSV after ``# `` comment lines, atomically."""
    from .._io import atomic_path

    path = Path(path)
    names = list(columns)
    n = len(next(iter(columns.values())))
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            for line in comments:
                fh.write(f"# {line}\n" if line else "#\n")
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(names)
            for i in range(n):
                row: list[str] = []
                for name in names:
                    x = columns[name][i]
                    if isinstance(x, str):
                        row.append(x)
                    elif x is None or (isinstance(x, float) and math.isnan(x)):
                        row.append("")
                    else:
                        row.append(f"{float(x):.9g}")
                w.writerow(row)
    return path
