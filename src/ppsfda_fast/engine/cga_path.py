"""The generated CGA octic and back substitution on the paper's base (paper Sec. 4).

The paper base (docs/mechanism-format.md): all ``A_i = 0``, ``z_i = e_i``, limb frames
``x_i = e_(i+1)``, ``y_i = e_(i+2)``, with ``l`` actuated.  The coefficients of
Eq. 37 and the back substitution of Sec. 4.6 come from
``ppsfda_fast.generated.cga_octic``.  Arrays have a leading batch axis ``N``.
"""

from __future__ import annotations

import numpy as np

from ppsfda_fast.errors import InputError
from ppsfda_fast.generated import cga_octic as generated
from ppsfda_fast.generated.contracts import CGA_PARAMETERS, PAPER_BASE_TOL
from ppsfda_fast.model.mechanism import Mechanism

_CYCLIC_FRAMES = np.array([[np.eye(3)[(k + j) % 3] for j in (1, 2, 0)] for k in range(3)])


def is_paper_base(mech: Mechanism, tol: float = PAPER_BASE_TOL) -> bool:
    """Whether ``mech`` sits on the paper's base, frames included, with ``l`` actuated."""
    return bool(
        mech.actuated == "l" and np.abs(mech.A).max() <= tol and np.abs(mech.frames - _CYCLIC_FRAMES).max() <= tol
    )


#: ``cga``: the generated CGA octic (paper base only); ``universal``: the invariant octic;
#: ``auto``: the CGA octic where it applies
METHODS = ("auto", "cga", "universal")


def uses_cga(mech: Mechanism, method: str) -> bool:
    """Whether ``method`` asks for the CGA octic and ``mech`` allows it (the paper base)."""
    if method not in METHODS:
        raise InputError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    on_paper_base = is_paper_base(mech)
    if method == "cga" and not on_paper_base:
        raise InputError("method: 'cga' needs the paper base (A = 0, z_i = e_i, cyclic frames, l actuated)")
    return on_paper_base and method != "universal"


def parameters_from_lines(Q: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The generated functions' design arguments (12, N), in the order of the contracts'
    ``CGA_PARAMETERS`` (``d_i``, ``cos gamma_i``, ``sin gamma_i``, ``l_i``), of lines on the paper
    base's axes ``u_i = e_i`` through the points ``Q`` (N, 3, 3), translated anywhere: line
    ``i`` meets the plane ``x_i = 0`` at ``l_i (cos gamma_i x_i + sin gamma_i y_i)`` with
    ``x_i = e_(i+1)``, ``y_i = e_(i+2)`` (so a preconditioned paper-base problem is a
    paper-base problem with new ``l``, ``gamma``)."""
    x = np.stack([Q[:, k, (k + 1) % 3] for k in range(3)])  # l_i cos gamma_i
    y = np.stack([Q[:, k, (k + 2) % 3] for k in range(3)])  # l_i sin gamma_i
    length = np.hypot(x, y)
    safe = np.where(length > 0, length, 1.0)
    c, s = np.where(length > 0, x / safe, 1.0), np.where(length > 0, y / safe, 0.0)
    values: dict[str, np.ndarray] = {}
    for i in range(3):
        values |= {f"d{i + 1}": d[:, i], f"c{i + 1}": c[i], f"s{i + 1}": s[i], f"l{i + 1}": length[i]}
    return np.array([values[name] for name in CGA_PARAMETERS])


def named(params: np.ndarray) -> dict[str, np.ndarray]:
    """The design arguments (12, ...) by name: the generated functions' keyword arguments."""
    return dict(zip(CGA_PARAMETERS, params, strict=True))


def coefficients(params: np.ndarray) -> np.ndarray:
    """``a0..a8`` of Eq. 37 per row, shape (N, 9)."""
    return np.asarray(generated.coefficients(**named(params)), dtype=float).T


def back_substitute(t2: np.ndarray, params: np.ndarray, tol: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(t1, t2, t3)`` for real roots ``t2`` (K,), and whether they are real.

    ``k3 = +-sqrt(q(t2))`` (Eq. 28) takes the sign that satisfies Eq. 35 unsquared;
    then ``B3`` (Eq. 27) and ``B1`` (Eq. 33).  ``B3`` is real when ``q >= 0``, to the
    tolerance ``tol`` on ``|Im t3| = sqrt(-q) / |s3|``.  ``params`` is (12, K).  NaN
    where ``B1``'s normalisation vanishes (``l2 s2 = l3 c3``)."""
    p = named(params)
    q = generated.k3_squared(t2, **p)
    real = q >= -((tol * p["s3"]) ** 2)
    k = np.sqrt(np.maximum(q, 0.0))
    a1, a2, a3 = generated.eq35(t2, **p)
    k3 = np.where(np.abs(a1 * k * k + a2 * k + a3) <= np.abs(a1 * k * k - a2 * k + a3), k, -k)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = generated.point_b1(t2, k3, **p)[0]
        t3 = generated.point_b3(t2, k3, **p)[2]
    # on the paper base t_i is coordinate i of B_i (B_i = P_i + t_i e_i)
    return np.stack([t1, t2, t3], axis=-1), real
