"""The generated universal octic: any base, either actuated joint.

``B_i = P_i + t_i u_i`` for the passive joints ``t_i`` (the paper's ``t_i`` when
``l`` is actuated, the ``l_i`` when ``t`` is).  The invariants of the three sides
feed ``ppsfda_fast.generated.universal_octic``: the octic in ``t2``, then ``t3`` from
``f2`` and ``t1`` from ``f1`` (both branches; :mod:`ppsfda_fast.engine.modes` picks them).
Arrays have a leading batch axis ``N``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ppsfda_fast.generated import universal_octic as generated
from ppsfda_fast.generated.contracts import SIDES, UNIVERSAL_INVARIANTS


def invariants(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The invariants ``c_k, p_k, q_k, e_k`` of the sides ``(1,2), (2,3), (3,1)`` and ``n_i``
    of the axes, stacked (15, ...) in the order of the contracts' ``UNIVERSAL_INVARIANTS``,
    for ``P``, ``u`` (..., 3, 3) and ``d`` (..., 3).  Plain products and sums: object arrays
    of exact rationals work too (:mod:`ppsfda_fast.engine.certify`)."""
    values = {}
    for k, (i, j) in enumerate(SIDES, 1):
        diff = P[..., i, :] - P[..., j, :]
        values[f"c{k}"] = (u[..., i, :] * u[..., j, :]).sum(axis=-1)
        values[f"p{k}"] = (u[..., i, :] * diff).sum(axis=-1)
        values[f"q{k}"] = (u[..., j, :] * diff).sum(axis=-1)
        values[f"e{k}"] = (diff * diff).sum(axis=-1) - d[..., k - 1] * d[..., k - 1]
    for i in range(3):
        values[f"n{i + 1}"] = (u[..., i, :] * u[..., i, :]).sum(axis=-1)
    return np.array([values[name] for name in UNIVERSAL_INVARIANTS])


def named(inv: Sequence[Any] | np.ndarray) -> dict[str, Any]:
    """The invariants (15, ...) by name: the generated functions' keyword arguments."""
    return dict(zip(UNIVERSAL_INVARIANTS, inv, strict=True))


def octic(inv: Sequence[Any] | np.ndarray) -> Any:
    """``a0..a8`` of the universal octic (9, ...), in whatever number type ``inv`` holds."""
    return generated.coefficients(**named(inv))


def coefficients(inv: np.ndarray) -> np.ndarray:
    """``a0..a8`` of the universal octic per row, shape (N, 9)."""
    return np.asarray(octic(inv), dtype=np.float64).T


def conic1(t2: Any, inv: Sequence[Any] | np.ndarray) -> Any:
    """``(n1, a, b)``: ``f1 = n1 t1^2 + a t1 + b`` at ``t2``."""
    return generated.conic1_in_t1(t2, **named(inv))


def conic2(t2: Any, inv: Sequence[Any] | np.ndarray) -> Any:
    """``(n3, b, c)``: ``f2 = n3 t3^2 + b t3 + c`` at ``t2``."""
    return generated.conic2_in_t3(t2, **named(inv))


def conic3(t3: Any, t1: Any, inv: Sequence[Any] | np.ndarray) -> Any:
    """``f3(t3, t1)``."""
    return generated.conic3(t3, t1, **named(inv))
