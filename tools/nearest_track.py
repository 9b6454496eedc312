"""Nearest-pose matching: how ``ppsfda track`` followed a mode before certified steps.

Every row is solved whole (:func:`ppsfda_fast.api.batch.solve_batch`); then, step by step,
the real modes of step ``k - 1`` are matched to those of step ``k`` by the distance of their
poses ``B`` (nearest pairs first; the tracked mode is compared through a linear
prediction from its last two steps).  Nothing proves that the mode matched is the
continuation: with coarse steps past two modes that come close, it can jump branch.  It
stays as the baseline of ``ppsfda bench`` and the cross-check of the tests
(``tests/runtime/test_certified_track.py``), never in the runtime.
"""

from __future__ import annotations

import numpy as np

from ppsfda_fast.api.batch import BatchResult, solve_batch
from ppsfda_fast.model.mechanism import Mechanism


def _match(dist: np.ndarray, row: int) -> int | None:
    """The column matched with ``row`` when rows and columns of ``dist`` are paired
    greedily, nearest pairs first; None when ``row`` is left over (more rows than columns)."""
    used_rows, used_cols = set(), set()
    for flat in np.argsort(dist, axis=None):
        i, j = divmod(int(flat), dist.shape[1])
        if i in used_rows or j in used_cols:
            continue
        if i == row:
            return j
        used_rows.add(i)
        used_cols.add(j)
        if len(used_cols) == dist.shape[1]:
            return None
    return None


def _prediction(B: np.ndarray, inputs: np.ndarray, slots: list[int], k: int) -> np.ndarray:
    """The tracked pose extrapolated to step ``k`` from steps ``k - 1`` and ``k - 2``,
    scaled by the lengths of the input steps."""
    last = B[k - 1, slots[k - 1]]
    if k < 2:
        return last
    before = np.linalg.norm(inputs[k - 1] - inputs[k - 2])
    ratio = np.linalg.norm(inputs[k] - inputs[k - 1]) / before if before > 0 else 0.0
    return last + ratio * (last - B[k - 2, slots[k - 2]])


def follow(result: BatchResult, inputs: np.ndarray, first: int) -> list[int]:
    """The matched mode's slot at each step from slot ``first`` of step 0 on, until it is
    lost (the number of slots is then the step where it is lost)."""
    n = len(inputs)
    slots = [first]
    for k in range(1, n):
        previous, current = int(result.n_real[k - 1]), int(result.n_real[k])
        rows = result.B[k - 1, :previous].copy()
        rows[slots[k - 1]] = _prediction(result.B, inputs, slots, k)
        dist = np.linalg.norm(rows[:, None] - result.B[k, None, :current], axis=(-2, -1))
        slot = _match(dist, slots[k - 1]) if current else None
        if slot is None:
            return slots
        slots.append(slot)
    return slots


def nearest_track(mech: Mechanism, inputs: np.ndarray, start_index: int = 0) -> tuple[BatchResult, list[int]]:
    """Every row of ``inputs`` solved, and the slots of mode ``start_index`` of row 0 matched
    row to row (:func:`follow`)."""
    result = solve_batch(mech, inputs)
    return result, follow(result, np.asarray(inputs, dtype=float), start_index)
