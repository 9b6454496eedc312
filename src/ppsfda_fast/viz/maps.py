"""The picture of a workspace map (:mod:`ppsfda_fast.api.workmap`): the mode count as a
heat map and the singularity curves on it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from ppsfda_fast.api.workmap import WorkMap
from ppsfda_fast.errors import printable
from ppsfda_fast.viz.plot import Picture, new_figure, save_png

#: size of the map picture, inches
MAP_INCHES = (7.0, 5.6)


def _axis_label(name: str, unit: str) -> str:
    return f"{name} ({printable(unit)})" if unit else f"{name} (length unit of the mechanism file)"


def can_render() -> bool:
    """Whether the picture can be drawn: matplotlib is importable (the ``[plot]`` extra);
    without it ``ppsfda map`` still writes the numbers."""
    try:
        return importlib.util.find_spec("matplotlib") is not None
    except ValueError:  # a module without a spec (its import failed half way)
        return False


def render_map(wm: WorkMap, out: str | Path) -> Picture:
    """The heat map of ``counts`` with the singularity curves (where two real modes
    merge, found by bisection along the grid's edges), as PNG."""
    fig = new_figure(*MAP_INCHES)  # first: it says so when matplotlib is missing
    from matplotlib import colormaps
    from matplotlib.collections import LineCollection
    from matplotlib.colors import BoundaryNorm, ListedColormap

    ax = fig.add_subplot()
    values = np.unique(wm.counts)  # -1 (degenerate octic, grey), then counts out of 0..8
    colors = ["0.6" if v < 0 else colormaps["viridis"](v / 8) for v in values]
    edges = np.concatenate([[values[0] - 0.5], (values[:-1] + values[1:]) / 2, [values[-1] + 0.5]])
    mesh = ax.pcolormesh(
        wm.x, wm.y, wm.counts.T, cmap=ListedColormap(colors), norm=BoundaryNorm(edges, len(values)), shading="nearest"
    )
    ax.add_collection(LineCollection(list(wm.segments), colors="k", linewidths=1.2))
    lone = wm.boundary  # points too: a cell with an odd number of crossings draws no segment
    ax.plot(lone[:, 0], lone[:, 1], ",", color="k")
    ax.set_xlim(wm.x.min(), wm.x.max())
    ax.set_ylim(wm.y.min(), wm.y.max())
    bar = fig.colorbar(mesh, ax=ax, ticks=values)
    bar.set_label("real assembly modes" + (" (-1: not solved: degenerate or undecided)" if values[0] < 0 else ""))
    ax.set_xlabel(_axis_label(wm.names[0], wm.length_unit))
    ax.set_ylabel(_axis_label(wm.names[1], wm.length_unit))
    ax.set_title(
        f"{printable(wm.mechanism)}: real assembly modes, {wm.fixed_name} = {wm.fixed:g}\n"
        f"(black: singularity curves, where two real modes merge)",
        fontsize=10,
    )
    return save_png(fig, out)
