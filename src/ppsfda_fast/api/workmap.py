"""Workspace maps: the number of real assembly modes over a grid of two inputs, and the
singularity curves where it changes.

The count changes where two real modes merge and leave (or enter) the real modes: there
the passive Jacobian is singular (:mod:`ppsfda_fast.model.kinematics`).  Every grid edge
whose two ends have different counts is bisected (``BISECTION_STEPS`` halvings, all
edges at once through the batch solver) to the point where the count changes, so the
curves are found to far below the grid's resolution; within each grid cell the points
on its edges are joined into segments (marching squares), which draws the curves
smooth at any grid.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ppsfda_fast.api.batch import iter_batch
from ppsfda_fast.errors import InputError, cut, shown
from ppsfda_fast.generated.contracts import BISECTION_STEPS, DEGENERATE_UNSOLVED
from ppsfda_fast.model.mechanism import Mechanism


@dataclass(frozen=True)
class WorkMap:
    """``counts[i, j]``: real modes at ``x[i]``, ``y[j]`` (inputs ``names[0]``, ``names[1]``),
    the third input ``fixed_name`` at ``fixed``; -1 where a row is not solved (a degenerate
    octic, or undecided)."""

    mechanism: str
    names: tuple[str, str]
    x: np.ndarray
    y: np.ndarray
    fixed_name: str
    fixed: float
    counts: np.ndarray
    boundary: np.ndarray  # (K, 2) points (x, y) of the singularity curves, one per grid edge crossed
    segments: np.ndarray  # (S, 2, 2) the curves, joined within the grid cells
    length_unit: str = ""


#: grid points along one axis of a map, at most
MAX_POINTS = 4001


def parse_range(text: str, name: str) -> np.ndarray:
    """``"A:B:N"``: ``N >= 2`` values from ``A`` to ``B`` inclusive (``A != B``)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(f"{name}: expected a range A:B:N (e.g. 0:15:151), got {shown(text)}")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise InputError(f"{name}: A and B of A:B:N must be numbers, got {shown(text)}") from None
    try:
        count = int(parts[2])
    except ValueError:
        raise InputError(f"{name}: N of A:B:N must be an integer, got {shown(parts[2])}") from None
    if not (np.isfinite(low) and np.isfinite(high)):
        raise InputError(f"{name}: A and B of A:B:N must be finite, got {shown(text)}")
    if not 2 <= count <= MAX_POINTS:
        raise InputError(f"{name}: N of A:B:N must be from 2 to {MAX_POINTS}, got {cut(parts[2].strip())}")
    if low == high:
        raise InputError(f"{name}: A and B of A:B:N must differ, got {shown(text)}")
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
    counts = _counts(mech, grid.reshape(-1, 3), progress, 0.5).reshape(len(x), len(y))
    edges, points = _crossings(mech, grid, counts, progress)
    names = (f"{mech.actuated}{axes[0] + 1}", f"{mech.actuated}{axes[1] + 1}")
    return WorkMap(
        mechanism=mech.name,
        names=names,
        x=np.asarray(x, float),
        y=np.asarray(y, float),
        fixed_name=f"{mech.actuated}{third + 1}",
        fixed=float(fixed),
        counts=counts,
        boundary=points[:, list(axes)],
        segments=_segments(edges, points[:, list(axes)], counts.shape),
        length_unit=mech.length_unit,
    )


def _counts(mech: Mechanism, rows: np.ndarray, progress: Callable[[float], None] | None, share: float) -> np.ndarray:
    """Real modes at each row of inputs; -1 where the row is not solved: a degenerate octic
    (roots at infinity are solved), or a row the exact path left undecided."""
    counts = np.empty(len(rows), int)
    for done, part in iter_batch(mech, rows):
        unsolved = np.isin(part.degenerate, DEGENERATE_UNSOLVED) | part.undecided
        counts[done] = np.where(unsolved, -1, part.n_real)
        if progress is not None:
            progress(share * done.stop / len(rows))
    return counts


def _crossings(
    mech: Mechanism, grid: np.ndarray, counts: np.ndarray, progress: Callable[[float], None] | None
) -> tuple[np.ndarray, np.ndarray]:
    """The grid edges (E, 2, 2) (their two ends' indices) whose counts differ, and on each
    the point (E, 3) of inputs where the count changes, by bisection."""
    ends = []
    for axis in (0, 1):
        a = counts[:-1, :] if axis == 0 else counts[:, :-1]
        b = counts[1:, :] if axis == 0 else counts[:, 1:]
        i, j = np.nonzero((a != b) & (a >= 0) & (b >= 0))
        step = np.array([1, 0]) if axis == 0 else np.array([0, 1])
        first = np.stack([i, j], axis=-1)
        ends.append(np.stack([first, first + step], axis=1))
    edges = np.concatenate(ends) if ends else np.empty((0, 2, 2), int)
    lo, hi = grid[edges[:, 0, 0], edges[:, 0, 1]], grid[edges[:, 1, 0], edges[:, 1, 1]]
    c_lo = counts[edges[:, 0, 0], edges[:, 0, 1]]
    for k in range(BISECTION_STEPS if len(edges) else 0):
        mid = (lo + hi) / 2
        same = _counts(mech, mid, None, 1.0) == c_lo
        lo, hi = np.where(same[:, None], mid, lo), np.where(same[:, None], hi, mid)
        if progress is not None:
            progress(0.5 + 0.5 * (k + 1) / BISECTION_STEPS)
    return edges, (lo + hi) / 2


def _segments(edges: np.ndarray, points: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Marching squares: in each grid cell the crossing points on its edges, joined in
    pairs (two crossings: one segment; four: two, each corner's pair)."""
    cells: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for e, ((i0, j0), (i1, _)) in enumerate(edges):
        horizontal = i1 != i0  # an edge along the first axis bounds the cells below and above it
        for cell in ((i0, j0 - 1), (i0, j0)) if horizontal else ((i0 - 1, j0), (i0, j0)):
            if 0 <= cell[0] < shape[0] - 1 and 0 <= cell[1] < shape[1] - 1:
                side = (0 if cell[1] == j0 else 2) if horizontal else (3 if cell[0] == i0 else 1)
                cells.setdefault(cell, []).append((side, e))
    segments = []
    for crossings in cells.values():
        crossings.sort()  # sides in order bottom 0, right 1, top 2, left 3
        pairs = [(0, 1)] if len(crossings) == 2 else [(0, 3), (1, 2)] if len(crossings) == 4 else []
        segments += [(points[crossings[a][1]], points[crossings[b][1]]) for a, b in pairs]
    return np.array(segments, dtype=float).reshape(-1, 2, 2)


def save_npz(wm: WorkMap, path: str | Path) -> None:
    """The numbers: one array per grid axis under its input's name (e.g. ``l1``, ``l2``),
    ``counts`` (``counts[i, j]`` at ``l1[i]``, ``l2[j]``), ``axes`` (the two names),
    the fixed input under its name, and ``mechanism``.  Written at ``path`` exactly, whatever
    its suffix (NumPy would add ``.npz`` to a name without it)."""
    arrays: dict[str, Any] = {
        wm.names[0]: wm.x,
        wm.names[1]: wm.y,
        wm.fixed_name: np.array(wm.fixed),
        "counts": wm.counts,
        "boundary": wm.boundary,
        "segments": wm.segments,
        "axes": np.array(wm.names),
        "mechanism": np.array(wm.mechanism),
    }
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)
