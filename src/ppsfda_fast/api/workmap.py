"""Workspace maps: the number of real assembly modes over a grid of two inputs.

The count changes where two real modes meet and leave (or enter) the real modes,
on the singularity curves; the heat map draws them at the grid's resolution, as the
boundaries of the regions with at least ``c`` real modes for each count ``c`` present.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ppsfda_fast.api.batch import iter_batch
from ppsfda_fast.errors import InputError
from ppsfda_fast.generated.contracts import DEGENERATE_UNSOLVED
from ppsfda_fast.model.mechanism import Mechanism
from ppsfda_fast.viz.plot import Picture, new_figure, save_png

#: size of the map picture, inches
MAP_INCHES = (7.0, 5.6)


@dataclass(frozen=True)
class WorkMap:
    """``counts[i, j]``: real modes at ``x[i]``, ``y[j]`` (inputs ``names[0]``, ``names[1]``),
    the third input ``fixed_name`` at ``fixed``; -1 where the octic is degenerate."""

    mechanism: str
    names: tuple[str, str]
    x: np.ndarray
    y: np.ndarray
    fixed_name: str
    fixed: float
    counts: np.ndarray


#: grid points along one axis of a map, at most
MAX_POINTS = 4001


def parse_range(text: str, name: str) -> np.ndarray:
    """``"A:B:N"``: ``N >= 2`` values from ``A`` to ``B`` inclusive (``A != B``)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(f"{name}: expected a range A:B:N (e.g. 0:15:151), got {text!r}")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise InputError(f"{name}: A and B of A:B:N must be numbers, got {text!r}") from None
    try:
        count = int(parts[2])
    except ValueError:
        raise InputError(f"{name}: N of A:B:N must be an integer, got {parts[2]!r}") from None
    if not (np.isfinite(low) and np.isfinite(high)):
        raise InputError(f"{name}: A and B of A:B:N must be finite, got {text!r}")
    if not 2 <= count <= MAX_POINTS:
        raise InputError(f"{name}: N of A:B:N must be from 2 to {MAX_POINTS}, got {count}")
    if low == high:
        raise InputError(f"{name}: A and B of A:B:N must differ, got {text!r}")
    return np.linspace(low, high, count)


def count_map(
    mech: Mechanism,
    axes: tuple[int, int],
    x: np.ndarray,
    y: np.ndarray,
    fixed: float,
    progress: Callable[[float], None] | None = None,
) -> WorkMap:
    """Real modes over the grid ``x`` (input ``axes[0]``, 0-based limb) by ``y`` (input
    ``axes[1]``), the third input at ``fixed``; solved chunk by chunk.
    ``progress`` is called with the fraction of the grid done."""
    if len(set(axes)) != 2 or not set(axes) <= {0, 1, 2}:
        raise InputError(f"axes: two different limbs out of 0, 1, 2, got {axes}")
    third = ({0, 1, 2} - set(axes)).pop()
    grid = np.empty((len(x), len(y), 3))
    grid[..., axes[0]], grid[..., axes[1]] = np.meshgrid(x, y, indexing="ij")
    grid[..., third] = fixed
    rows = grid.reshape(-1, 3)
    counts = np.empty(len(rows), int)
    for done, part in iter_batch(mech, rows):
        # code 1 (roots at infinity) is solved; only unsolvable rows are marked -1
        counts[done] = np.where(np.isin(part.degenerate, DEGENERATE_UNSOLVED), -1, part.n_real)
        if progress is not None:
            progress(done.stop / len(rows))
    names = (f"{mech.actuated}{axes[0] + 1}", f"{mech.actuated}{axes[1] + 1}")
    return WorkMap(
        mechanism=mech.name,
        names=names,
        x=np.asarray(x, float),
        y=np.asarray(y, float),
        fixed_name=f"{mech.actuated}{third + 1}",
        fixed=float(fixed),
        counts=counts.reshape(len(x), len(y)),
    )


def save_npz(wm: WorkMap, path: str | Path) -> None:
    """The numbers: one array per grid axis under its input's name (e.g. ``l1``, ``l2``),
    ``counts`` (``counts[i, j]`` at ``l1[i]``, ``l2[j]``), ``axes`` (the two names),
    the fixed input under its name, and ``mechanism``."""
    arrays: dict[str, Any] = {
        wm.names[0]: wm.x,
        wm.names[1]: wm.y,
        wm.fixed_name: np.array(wm.fixed),
        "counts": wm.counts,
        "axes": np.array(wm.names),
        "mechanism": np.array(wm.mechanism),
    }
    np.savez(path, **arrays)


def render_map(wm: WorkMap, out: str | Path) -> Picture:
    """The heat map of ``counts`` with the curves where the count changes, as PNG."""
    fig = new_figure(*MAP_INCHES)  # first: it says so when matplotlib is missing
    from matplotlib import colormaps
    from matplotlib.colors import BoundaryNorm, ListedColormap

    ax = fig.add_subplot()
    values = np.unique(wm.counts)  # -1 (degenerate octic, grey), then counts out of 0..8
    colors = ["0.6" if v < 0 else colormaps["viridis"](v / 8) for v in values]
    edges = np.concatenate([[values[0] - 0.5], (values[:-1] + values[1:]) / 2, [values[-1] + 0.5]])
    mesh = ax.pcolormesh(
        wm.x, wm.y, wm.counts.T, cmap=ListedColormap(colors), norm=BoundaryNorm(edges, len(values)), shading="nearest"
    )
    for c in values[values >= 0][1:]:
        ax.contour(wm.x, wm.y, (wm.counts >= c).T.astype(float), levels=[0.5], colors="k", linewidths=1.2)
    bar = fig.colorbar(mesh, ax=ax, ticks=values)
    bar.set_label("real assembly modes" + (" (-1: degenerate octic)" if values[0] < 0 else ""))
    ax.set_xlabel(wm.names[0])
    ax.set_ylabel(wm.names[1])
    ax.set_title(
        f"{wm.mechanism}: real assembly modes, {wm.fixed_name} = {wm.fixed:g}\n"
        f"(black: singularity curves, where the count changes)",
        fontsize=10,
    )
    return save_png(fig, out)
