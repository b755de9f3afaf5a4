"""What every plot here shares: a headless figure, atomic writes of PNG and JSON, the labels a reader sees."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar, cast

from .._io import atomic_path
from ..config import jsonable

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, FigureBase

#: A Figure, or a SubFigure when a plot draws into axes it is given.
_F = TypeVar("_F", bound="FigureBase")


def _figure(w: float = 7.0, h: float = 4.5) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), dpi=100, layout="constrained")


def _save(fig: FigureBase, path: str | os.PathLike[str], dpi: float = 100) -> Path:
    """Write ``fig`` (a SubFigure: the figure that holds it) to ``path`` atomically, its format by the suffix."""
    path = Path(path)
    root = cast("Figure", fig.figure)  # a Figure's .figure is itself, a SubFigure's its top figure
    with atomic_path(path) as tmp:
        root.savefig(tmp, dpi=dpi)
    return path


def _written(fig: _F, path: str | os.PathLike[str] | None, dpi: float = 100) -> _F:
    """``fig``, first written to ``path`` if one is given: every ``plot(path=None, ...)`` ends here."""
    if path is not None:
        _save(fig, path, dpi)
    return fig


def _describe(fig: Figure) -> dict[str, Any]:
    """What a reader sees: the figure's title and, per axes, its title, axis labels (a wave-height
    axis too) and legend entries.

    Kept with every figure's data, so tests can check that a figure is
    labelled without looking at its pixels.
    """
    sup = getattr(fig, "_suptitle", None)
    out = []
    for ax in fig.axes:
        leg = ax.get_legend()
        right = [c.get_ylabel() for c in getattr(ax, "child_axes", []) if c.get_ylabel()]
        out.append(
            {
                "title": ax.get_title(),
                "xlabel": ax.get_xlabel(),
                "ylabel": ax.get_ylabel(),
                "secondary_ylabel": right[0] if right else "",
                "legend": [t.get_text() for t in leg.get_texts()] if leg is not None else [],
            }
        )
    title = sup.get_text() if sup is not None and sup.get_text() else (out[0]["title"] if out else "")
    return {"title": title, "axes": out}


def _write_json(obj: object, path: str | os.PathLike[str]) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n")
    return path


def _bounded(ax: Axes, top: float) -> None:
    ax.set_ylim(0.0, top)
    ax.grid(alpha=0.3)


def _suptitle(fig: FigureBase, text: str, fontsize: float = 10) -> None:
    """``text`` as the figure's title, wrapped to the figure's width (a long title would be clipped)."""
    import textwrap

    root = cast("Figure", fig.figure)
    bbox = getattr(fig, "bbox", root.bbox)  # a SubFigure's part of its figure
    width_in = float(root.get_size_inches()[0]) * (bbox.width / root.bbox.width if root.bbox.width else 1.0)
    # An average character of DejaVu Sans is about 0.55 em wide; keep a margin.
    chars = max(20, int(0.9 * width_in * 72 / (0.55 * fontsize)))
    lines: list[str] = []
    for clause in text.split(", "):  # break between clauses ("k = v"), words only in a clause too long
        if lines and len(lines[-1]) + 2 + len(clause) <= chars:
            lines[-1] += ", " + clause
        else:
            if lines:
                lines[-1] += ","
            lines.extend(textwrap.wrap(clause, chars, break_on_hyphens=False) or [""])
    fig.suptitle("\n".join(lines), fontsize=fontsize)


def _legend_right(ax: Axes, handles: list[Any] | None = None, **kw: Any) -> None:
    """A legend to the right of ``ax``, outside it: it never hides the data (constrained layout makes room)."""
    opts: dict[str, Any] = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "fontsize": 8, "borderaxespad": 0.0}
    opts.update(kw)
    if handles is None:
        ax.legend(**opts)
    else:
        ax.legend(handles=handles, **opts)
