"""Regime maps (:func:`sloshsim.stability.regime_map`) row by row, as data and as a plot."""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validate as v
from .._io import atomic_path
from .._progress import bar
from .._typing import ArrayLike
from ..config import Unavailable, require
from ._common import _write_json

if TYPE_CHECKING:
    from ..model import BauerModel
    from ..stability import RegimeMap

#: Why a row (y0/a) of regime_map_rows was dropped: the first line of its error.
_DROPPED: dict[float, str] = {}


def dropped_reason(dropped: Iterable[float]) -> str:
    """Why the rows ``dropped`` (y0/a) of :func:`regime_map_rows` were left out, one clause per row."""
    return "; ".join(_DROPPED.get(float(f), "continuation failed") for f in dropped)


def regime_map_rows(
    model: BauerModel,
    forcings: ArrayLike,
    nu: ArrayLike,
    *,
    progress: bool | None = None,
    desc: str = "regime map",
    workers: int = 1,
) -> tuple[RegimeMap, list[float]]:
    """:func:`sloshsim.stability.regime_map`, one amplitude at a time, keeping the rows that succeed.

    With ``workers`` > 1 the rows are first computed together in that many
    processes.  A branch that cannot be continued at one amplitude
    (``ContinuationError``) should not cost the whole map: that row is left
    out and its y0/a returned in ``dropped``.  Raises the first error if no
    row succeeds.

    Returns
    -------
    (RegimeMap, dropped) with ``dropped`` a list of y0/a.
    """
    stability = require("stability", "the regime map")
    forcings = np.atleast_1d(np.asarray(forcings, dtype=float))
    workers = v.integer_at_least("workers", workers, 1)
    if workers > 1 and len(forcings) > 1:
        try:
            with bar(total=1, desc=desc, unit="map", progress=progress) as b:
                rm = stability.regime_map(model, forcings, nu, workers=workers)
                b.update(1)
            return rm, []
        except (RuntimeError, ArithmeticError):
            pass  # find out row by row which amplitude fails
    rows: list[RegimeMap] = []
    dropped: list[float] = []
    first_error: RuntimeError | ArithmeticError | None = None
    for f in bar(forcings, desc=desc, unit="amplitude", progress=progress):
        try:
            rows.append(stability.regime_map(model, [float(f)], nu))
        except (RuntimeError, ArithmeticError) as exc:  # ContinuationError is a RuntimeError
            if isinstance(exc, Unavailable):
                raise
            dropped.append(float(f))
            _DROPPED[float(f)] = str(exc).splitlines()[0]
            first_error = first_error or exc
    if not rows:
        if first_error is None:  # no amplitudes at all
            raise ValueError("forcings must hold at least one amplitude y0/a (got none)")
        raise first_error
    if len(rows) == 1:
        return rows[0], dropped

    def cat(name: str) -> tuple[Any, ...]:
        return tuple(x for r in rows for x in getattr(r, name))

    rm = stability.RegimeMap(
        model=model,
        forcing=np.concatenate([r.forcing for r in rows]),
        nu=rows[0].nu,
        labels=np.vstack([r.labels for r in rows]),
        planar_stable=cat("planar_stable"),
        rotary_stable=cat("rotary_stable"),
        edges=cat("edges"),
        branches=cat("branches"),
        elapsed=sum(r.elapsed for r in rows),
    )
    return rm, dropped


def regime_figure(
    model: BauerModel,
    forcings: ArrayLike,
    nu: ArrayLike,
    out: str | os.PathLike[str],
    *,
    progress: bool | None = None,
    name: str = "regimes",
    mark: tuple[float, float] | None = None,
    workers: int = 1,
) -> dict[str, Any]:
    """Regime map (:func:`sloshsim.stability.regime_map`) as PNG and JSON in ``out``.

    ``mark`` = (ν, y0/a) puts a star on one point (the demo's run).  Rows
    whose branches cannot be continued are left out (``dropped``; see
    :func:`regime_map_rows`); ``workers`` processes share the rows.

    Returns
    -------
    dict with ``plot``, ``data``, ``forcing``, ``nu``, ``labels`` (n_f, n_nu)
    and ``bands`` (per forcing: [(ν_lo, ν_hi, label), …]).
    """
    out = Path(out)
    rm, dropped = regime_map_rows(model, forcings, nu, progress=progress, workers=workers)
    fig = rm.plot()
    if mark is not None:
        from matplotlib.lines import Line2D

        a1 = fig.axes[0]
        i = int(np.argmin(np.abs(rm.forcing - mark[1])))
        a1.plot([mark[0]], [i], "*", ms=14, mfc="gold", mec="k")
        # Keep the map's own legend (what each colour means) and add the star to it.
        old = a1.get_legend()
        handles = (
            list(getattr(old, "legend_handles", None) or getattr(old, "legendHandles", None) or [])
            if old is not None
            else []
        )
        labels = [t.get_text() for t in old.get_texts()] if old is not None else []
        star = Line2D([], [], ls="none", marker="*", ms=12, mfc="gold", mec="k")
        a1.legend(handles + [star], labels + ["this run"], fontsize=8, loc="upper left")
    path = out / f"{name}.png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    import matplotlib.pyplot as plt

    plt.close(fig)
    result = {
        "forcing": rm.forcing,
        "nu": rm.nu,
        "labels": rm.labels,
        "dropped": dropped,
        "bands": [rm.bands(i) for i in range(len(rm.forcing))],
        "edges": [
            [{"nu": e.nu, "below": e.below, "above": e.above} for e in rm.edges[i]] for i in range(len(rm.forcing))
        ],
    }
    data = _write_json(result, out / f"{name}.json")
    return {"plot": path, "data": data, **result}
