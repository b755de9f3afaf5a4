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
from ._common import _figure, _legend_right, _save, _write_json, _written

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

    from ..model import BauerModel
    from ..stability import RegimeMap

#: The colour of each regime (the values of :class:`sloshsim.stability.Regime`), in the legend's order.
_REGIME_COLORS = {"planar": "#9ecae1", "planar+rotary": "#c7b3e6", "rotary": "#fdae6b", "erratic": "#e34a33"}


@overload
def plot_regime_map(
    rmap: RegimeMap,
    path: str | os.PathLike[str] | None = None,
    *,
    ax: None = None,
    mark: tuple[float, float] | None = None,
) -> Figure: ...
@overload
def plot_regime_map(
    rmap: RegimeMap,
    path: str | os.PathLike[str] | None = None,
    *,
    ax: tuple[Axes, Axes],
    mark: tuple[float, float] | None = None,
) -> Figure | SubFigure: ...
def plot_regime_map(
    rmap: RegimeMap,
    path: str | os.PathLike[str] | None = None,
    *,
    ax: tuple[Axes, Axes] | None = None,
    mark: tuple[float, float] | None = None,
) -> Figure | SubFigure:
    """Fig. 7-style figure of a regime map: the map in (ν, y0/a) and the response curves.

    Left: the regime of every grid point, the band edges (where the regime changes,
    located by continuation between the grid points) as black bars: two close bars
    with no colour between them are a band narrower than the grid's step.  Right:
    max |q| of every branch against ν, one colour per y0/a; stable planar branches
    solid, stable rotary dashed, unstable parts dotted.
    Both legends stand outside the axes.  :meth:`sloshsim.RegimeMap.plot` draws this.

    Parameters
    ----------
    rmap : RegimeMap
    path : str or path-like, optional
        Also write the figure there (PNG), atomically.
    ax : (Axes, Axes), optional
        Draw the map and the curves into these instead of a new figure.
    mark : (float, float), optional
        (ν, y0/a) of one point to star on the map (the nearest row), e.g. a run's.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the axes (a SubFigure if ``ax`` lie in one).
    """
    import matplotlib
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig: Figure | SubFigure
    if ax is None:
        fig = _figure(12.0, 4.8)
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
    handles: list[Any] = [Patch(color=c, label=lab) for c, lab in zip(colors, order)]
    # The edges are located by continuation, between grid points: a band narrower than the
    # grid's step shows as two close edges with no colour of its own between them.
    edge_label = "band edge (by continuation: a pair\nwith no colour between is a narrow band)"
    for i in range(nf):
        for e in rmap.edges[i]:
            (edge,) = a1.plot([e.nu, e.nu], [i - 0.5, i + 0.5], "k-", lw=1.0)
            if not any(h.get_label() == edge_label for h in handles):
                edge.set_label(edge_label)
                handles.append(edge)
    if mark is not None:
        i = int(np.argmin(np.abs(np.asarray(rmap.forcing) - mark[1])))
        (star,) = a1.plot([mark[0]], [i], "*", ms=14, mfc="gold", mec="k", label="this run")
        handles.append(star)
    a1.set_yticks(range(nf), [f"{f:g}" for f in rmap.forcing])
    a1.set_xlabel("frequency ratio ν = Ω/ω_s")
    a1.set_ylabel("excitation amplitude y0/a")
    a1.set_title("stable steady motions", fontsize=10)
    # below the axes: inside, it would hide part of the map
    a1.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.16),
        ncol=3,
        fontsize=8,
        frameon=False,
    )
    cyc = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    for i in range(nf):
        col = cyc[i % len(cyc)]
        first = True
        for br in rmap.branches[i]:
            planar = br.kind == BranchKind.PLANAR
            y = br.max_eta if planar else br.max_r
            st = br.stable
            for mask, ls, lw in ((st, "-" if planar else "--", 1.8 if planar else 1.2), (~st, ":", 0.9)):
                yy = np.where(mask | np.r_[mask[1:], False] | np.r_[False, mask[:-1]], y, np.nan)
                a2.plot(
                    br.nu,
                    yy,
                    ls,
                    color=col,
                    lw=lw,
                    label=f"y0/a = {rmap.forcing[i]:g}" if first else None,
                )
                first = False
    a2.set_xlim(float(nu.min()), float(nu.max()))
    a2.set_xlabel("frequency ratio ν = Ω/ω_s")
    a2.set_ylabel("max r_s/a over a period")
    a2.set_title("branches of steady motion", fontsize=10)
    kinds = [
        Line2D([], [], color="0.3", ls="-", lw=1.8, label="planar, stable"),
        Line2D([], [], color="0.3", ls="--", lw=1.2, label="rotary, stable"),
        Line2D([], [], color="0.3", ls=":", lw=0.9, label="unstable"),
    ]
    _legend_right(a2, a2.get_legend_handles_labels()[0] + kinds)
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
    fig = plot_regime_map(rm, mark=mark)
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
