"""Root finding for the octic in ``t2`` (paper Eq. 37), many rows at once.

Companion eigenvalues, batched: what ``numpy.roots`` does for one polynomial.  The
roots only start Newton in the full space (:mod:`ppsfda_fast.engine.kantorovich`); a row whose
degree is in doubt is decided exactly (:mod:`ppsfda_fast.engine.certify`).
"""

from __future__ import annotations

import numpy as np


def batched_roots(coefficients: np.ndarray, degree: np.ndarray | None = None) -> np.ndarray:
    """Roots of many octics (N, 9) at once: eigenvalues of their companion matrices
    (what ``numpy.roots`` does for one).  A row of lower ``degree`` has its missing
    roots at infinity (``inf``)."""
    a = np.asarray(coefficients, dtype=float)
    n, top = a.shape[0], a.shape[1] - 1
    degree = np.full(n, top) if degree is None else degree
    roots = np.full((n, top), np.inf + 0j)
    for size in np.unique(degree[degree > 0]):
        rows = np.flatnonzero(degree == size)
        companion = np.zeros((rows.size, size, size))
        companion[:, 0, :] = -a[rows, size - 1 :: -1] / a[rows, size, None]
        companion[:, np.arange(1, size), np.arange(size - 1)] = 1.0
        roots[rows, :size] = np.linalg.eigvals(companion)
    return roots
