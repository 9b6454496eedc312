"""Steps 3 and 5 of :mod:`ppsfda_fast.engine.modes`: Newton starts from both branches of
``t1`` (``f1``) and of ``t3`` (``f2``) at every root ``t2`` of the octic, and the pass over
every branch combination for the rows the first pass leaves in doubt (clusters: modes
that share one ``t2``)."""

from __future__ import annotations

import numpy as np

from ppsfda_fast.engine import invariants, kantorovich
from ppsfda_fast.generated.contracts import DEGREE


def branch_starts(t2: np.ndarray, inv: np.ndarray) -> np.ndarray:
    """Every ``(t1, t2, t3)`` (K, M, 4, 3) from both roots of ``f1`` in ``t1`` and of ``f2`` in
    ``t3`` at the roots ``t2`` (K, M), complex; ``inv`` (15, K).  Roots of each quadratic
    ``n x^2 + b x + c`` by the stable pair ``q / n``, ``c / q``."""
    args = inv[:, :, None]

    def pair(n: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        r = np.sqrt(b * b - 4 * n * c + 0j)
        q = -(b + np.where((np.conj(b) * r).real >= 0, r, -r)) / 2
        return np.stack([q / n, np.where(q != 0, c / np.where(q != 0, q, 1), q)], axis=-1)

    t1 = pair(*invariants.conic1(t2, args))
    t3 = pair(*invariants.conic2(t2, args))
    t1c = np.repeat(t1, 2, axis=-1)  # combinations (t1 a, t3 b): a = k // 2, b = k % 2
    t3c = np.tile(t3, 2)
    return np.stack([t1c, np.broadcast_to(t2[..., None], t1c.shape), t3c], axis=-1)


def best_start(starts: np.ndarray, inv: np.ndarray) -> np.ndarray:
    """Of the four combinations (K, M, 4, 3), the one with the smallest ``|f3|`` (K, M, 3)."""
    f3 = invariants.conic3(starts[..., 2], starts[..., 0], inv[:, :, None, None])
    size = kantorovich.upper(f3)
    k = np.argmin(np.where(np.isfinite(size), size, np.inf), axis=-1)
    return np.take_along_axis(starts, k[..., None, None], axis=-2)[..., 0, :]


def refined(Q: np.ndarray, u: np.ndarray, d: np.ndarray, starts: np.ndarray, q_error: np.ndarray):
    """:func:`ppsfda_fast.engine.kantorovich.refine` on ``M`` starts (K, M, 3) of each of ``K`` problems,
    its fields shaped (K, M, ...)."""
    k, m = starts.shape[:2]
    rep = np.repeat(np.arange(k), m)
    out = kantorovich.refine(Q[rep], u[rep], d[rep], starts.reshape(-1, 3), q_error[rep])
    return kantorovich.Refined(*(a.reshape(k, m, *a.shape[1:]) for a in out))


def every_branch(
    Q: np.ndarray, u: np.ndarray, d: np.ndarray, starts: np.ndarray, q_error: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
    """Step 5: Newton from all four combinations at every root (``starts`` (K, 8, 4, 3)) of
    ``K`` problems; per problem its 8 distinct verified zeros, their classes and their
    starts, or None when they are not 8 or not all classified (the zeros at their Newton
    points, proved at the points tested: :func:`ppsfda_fast.engine.kantorovich.refine`)."""
    every = starts.reshape(starts.shape[0], -1, 3)
    r = refined(Q, u, d, every, q_error)
    out: list[tuple[np.ndarray, np.ndarray, np.ndarray] | None] = []
    for i in range(every.shape[0]):
        kept = collect(r.x[i], r.verified[i], r.r_exist[i], r.r_unique[i])
        if kept is None:
            out.append(None)
            continue
        real, classified = kantorovich.classify(r.x[i, kept], r.r_exist[i, kept], r.r_unique[i, kept])
        out.append((r.newton[i, kept], real, every[i, kept]) if classified.all() else None)
    return out


def collect(x: np.ndarray, ok: np.ndarray, r_exist: np.ndarray, r_unique: np.ndarray) -> np.ndarray | None:
    """Indices of ``DEGREE`` distinct verified zeros among candidates ``x`` (M, 3), or None."""
    kept: list[int] = []
    for k in np.argsort(np.where(ok, r_exist, np.inf)):
        if not ok[k]:
            break
        if kantorovich.same(x[k], r_exist[k], x[kept], r_unique[kept]).any():
            continue  # the zero of an earlier candidate
        if not kantorovich.disjoint(x[k], r_exist[k], x[kept], r_exist[kept]).all():
            return None  # neither the same zero nor proved distinct
        kept.append(int(k))
    return np.array(kept) if len(kept) == DEGREE else None
