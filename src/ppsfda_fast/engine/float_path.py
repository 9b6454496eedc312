"""Steps 2 to 5 of :mod:`ppsfda_fast.engine.modes`, in floating point: the octic's roots, a
Newton start at each, Kantorovich's test on the 8 zeros, and every branch for the rows in
doubt.  Rows it cannot decide are left to the exact path."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ppsfda_fast.engine import cga_path, invariants, kantorovich
from ppsfda_fast.engine.branches import best_start, branch_starts, every_branch, refined
from ppsfda_fast.engine.precondition import Preconditioned
from ppsfda_fast.engine.roots import batched_roots
from ppsfda_fast.generated.contracts import DEGREE, PATH_BRANCHES, PATH_DIRECT


@dataclass
class Zeros:
    """Verified zeros of the rows the floating-point path decided."""

    rows: np.ndarray  # (K,) indices into the batch
    x: np.ndarray  # (K, 8, 3) complex zeros in the preconditioned problem (Newton points of the proved ones)
    real: np.ndarray  # (K, 8) bool
    start: np.ndarray  # (K, 8, 3) the back-substituted start of each zero
    path: np.ndarray  # (K,) PATH_DIRECT or PATH_BRANCHES


def octic_roots(pre: Preconditioned, rows: np.ndarray, cga: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Roots (K, 8) in ``t2`` of the preconditioned rows whose octic has degree 8 in floating
    point, those rows, and the rows whose coefficients are not finite."""
    Q, d = pre.Q[rows], pre.d[rows]
    if cga:
        params = cga_path.parameters_from_lines(Q, d)
        coefficients = cga_path.coefficients(params)
    else:
        coefficients = invariants.coefficients(invariants.invariants(Q, pre.u[rows], d))
    finite = np.isfinite(coefficients).all(axis=-1)
    full = finite & (coefficients[:, DEGREE] != 0)
    roots = batched_roots(coefficients[full])
    if cga:  # the CGA octic's t2 is B2's second coordinate: the line's point has Q2[1] ~ 0 there
        roots = roots - Q[full, 1, 1, None]
    return roots, rows[full], rows[~finite]


def coordinate_error(pre: Preconditioned, rows: np.ndarray) -> np.ndarray:
    """A bound (K,) on the error of each coordinate of the preconditioned lines ``pre.Q``
    of ``rows``: the rounding of ``P + s u - v``, so that verified zeros are the user's."""
    Q = pre.Q[rows]
    return (
        8
        * kantorovich.EPS
        * (
            np.abs(pre.origin[rows]).max(axis=-1)
            + np.abs(pre.shift[rows]).max(axis=-1)
            + np.abs(Q).max(axis=(-2, -1)) * pre.factor[rows]
        )
        / pre.factor[rows]
    )


def float_path(pre: Preconditioned, rows: np.ndarray, cga: bool) -> tuple[Zeros, np.ndarray]:
    """The rows decided in floating point, and the rows with non-finite coefficients."""
    roots, rows, not_finite = octic_roots(pre, rows, cga)
    Q, u, d = pre.Q[rows], pre.u[rows], pre.d[rows]
    inv = invariants.invariants(Q, u, d)
    q_error = coordinate_error(pre, rows)
    k, m = roots.shape
    starts = branch_starts(roots, inv)  # (K, 8, 4, 3)
    first = best_start(starts, inv)
    r = refined(Q, u, d, first, q_error)  # proved at r.x, reported at r.newton
    real, classified = kantorovich.classify(r.x, r.r_exist, r.r_unique)
    decided = r.verified.all(axis=1) & kantorovich.distinct(r.x, r.r_exist) & classified.all(axis=1) & (m == DEGREE)
    newton = r.newton
    path = np.full(k, PATH_DIRECT, dtype=np.int8)
    start = first.copy()
    again = np.flatnonzero(~decided)
    if again.size:
        for row, found in zip(again, every_branch(Q[again], u[again], d[again], starts[again], q_error[again])):
            if found is not None:
                newton[row], real[row], start[row] = found
                decided[row], path[row] = True, PATH_BRANCHES
    keep = np.flatnonzero(decided)
    zeros = Zeros(rows=rows[keep], x=newton[keep], real=real[keep], start=start[keep], path=path[keep])
    return zeros, not_finite
