"""Regime maps (:func:`sloshsim.stability.regime_map`): the map's plot, and the map row by row as data and plot."""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from .. import _validate as v
from .._progress import bar
from .._typing import ArrayLike
from ..config import Unavailable, require
from ..continuation import BranchKind
from ._common import _figure, _save, _write_json, _written

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

    from ..model import BauerModel
    from ..stability import RegimeMap

#: The colour of each regime (the values of :class:`sloshsim.stability.Regime`), in the legend's order.
_REGIME_COLORS = {"planar": "#9ecae1", "planar+rotary": "#c7b3e6", "rotary": "#fdae6b", "erratic": "#e34a33"}


@overload
def plot_regime_map(rmap: RegimeMap, path: str | os.PathLike[str] | None = None, *, ax: None = None) -> Figure: ...
@overload
def plot_regime_map(
    rmap: RegimeMap, path: str | os.PathLike[str] | None = None, *, ax: tuple[Axes, Axes]
) -> Figure | SubFigure: ...
def plot_regime_map(
    rmap: RegimeMap, path: str | os.PathLike[str] | None = None, *, ax: tuple[Axes, Axes] | None = None
) -> Figure | SubFigure:
    """Fig. 7-style figure of a regime map: the map in (ν, y0/a) and the response curves.

    Left: the regime of every grid point, band edges as markers.  Right:
    max |q| of every branch against ν, stable parts solid, unstable dotted.
    :meth:`sloshsim.RegimeMap.plot` draws this.

    Parameters
    ----------
    rmap : RegimeMap
    path : str or path-like, optional
        Also write the figure there (PNG), atomically.
    ax : (Axes, Axes), optional
        Draw the map and the curves into these instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the axes (a SubFigure if ``ax`` lie in one).
    """
    import matplotlib
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    fig: Figure | SubFigure
    if ax is None:
        fig = _figure(11.0, 4.5)
        a1, a2 = fig.subplots(1, 2)
    else:
        a1, a2 = ax
        fig = a1.figure
    order, colors = list(_REGIME_COLORS), list(_REGIME_COLORS.values())
    code = np.vectorize(order.index)(rmap.labels)
    nf = len(rmap.forcing)
    yedge = np.arange(nf + 1) - 0.5
    nu = rmap.nu
    xedge = np.concatenate(
        [
            [nu[0] - 0.5 * (nu[1] - nu[0]) if len(nu) > 1 else nu[0] - 0.005],
            0.5 * (nu[1:] + nu[:-1]),
            [nu[-1] + 0.5 * (nu[-1] - nu[-2]) if len(nu) > 1 else nu[0] + 0.005],
        ]
    )
    a1.pcolormesh(xedge, yedge, code, cmap=ListedColormap(colors), vmin=-0.5, vmax=3.5, shading="flat")
    for i in range(nf):
        for e in rmap.edges[i]:
            a1.plot([e.nu, e.nu], [i - 0.5, i + 0.5], "k-", lw=0.8)
    a1.set_yticks(range(nf), [f"{f:g}" for f in rmap.forcing])
    a1.set_xlabel("frequency ratio ν = Ω/ω_s")
    a1.set_ylabel("excitation amplitude y0/a")
    a1.set_title("stable steady motions")
    # below the axes: inside, it would hide part of the map
    a1.legend(
        handles=[Patch(color=c, label=l) for c, l in zip(colors, order)],
        loc="upper center",
        bbox_to_anchor=(0.5, -0.14),
        ncol=4,
        fontsize=8,
        frameon=False,
    )
    cyc = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    for i in range(nf):
        col = cyc[i % len(cyc)]
        for br in rmap.branches[i]:
            y = br.max_eta if br.kind == BranchKind.PLANAR else br.max_r
            st = br.stable
            for mask, ls in ((st, "-"), (~st, ":")):
                yy = np.where(mask | np.r_[mask[1:], False] | np.r_[False, mask[:-1]], y, np.nan)
                a2.plot(
                    br.nu,
                    yy,
                    ls,
                    color=col,
                    lw=1.3 if br.kind == BranchKind.PLANAR else 1.0,
                    label=f"y0/a = {rmap.forcing[i]:g}" if (ls == "-" and br.kind == BranchKind.PLANAR) else None,
                )
    a2.set_xlim(float(nu.min()), float(nu.max()))
    a2.set_xlabel("frequency ratio ν = Ω/ω_s")
    a2.set_ylabel("max r_s/a over a period")
    a2.set_title("planar (thick) and rotary branches; dotted: unstable")
    a2.legend(fontsize=8)
    return _written(fig, path)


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
    fig = plot_regime_map(rm)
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
    path = _save(fig, out / f"{name}.png")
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
