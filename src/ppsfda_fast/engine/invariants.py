"""The generated universal octic: any base, either actuated joint.

``B_i = P_i + t_i u_i`` for the passive joints ``t_i`` (the paper's ``t_i`` when
``l`` is actuated, the ``l_i`` when ``t`` is).  The invariants of the three sides
feed ``ppsfda_fast.generated.universal_octic``: the octic in ``t2``, then ``t3`` from
``f2`` and ``t1`` from ``f1`` (both branches; :mod:`ppsfda_fast.engine.modes` picks them).
Arrays have a leading batch axis ``N``.
"""

from __future__ import annotations

import numpy as np

from ppsfda_fast.generated import universal_octic as generated
from ppsfda_fast.engine.equations import SIDES


def invariants(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``(c1, c2, c3, p1, p2, p3, q1, q2, q3, e1, e2, e3, n1, n2, n3)`` of the sides
    ``(1,2), (2,3), (3,1)`` and the axes, shape (15, ...), for ``P``, ``u`` (..., 3, 3) and
    ``d`` (..., 3).  Plain products and sums: object arrays of exact rationals work too
    (:mod:`ppsfda_fast.engine.certify`)."""
    c, p, q, e = [], [], [], []
    for k, (i, j) in enumerate(SIDES):
        diff = P[..., i, :] - P[..., j, :]
        c.append((u[..., i, :] * u[..., j, :]).sum(axis=-1))
        p.append((u[..., i, :] * diff).sum(axis=-1))
        q.append((u[..., j, :] * diff).sum(axis=-1))
        e.append((diff * diff).sum(axis=-1) - d[..., k] * d[..., k])
    n = [(u[..., i, :] * u[..., i, :]).sum(axis=-1) for i in range(3)]
    return np.array([*c, *p, *q, *e, *n])


def coefficients(inv: np.ndarray) -> np.ndarray:
    """``a0..a8`` of the universal octic per row, shape (N, 9)."""
    return np.asarray(generated.octic_coefficients(*inv), dtype=float).T
