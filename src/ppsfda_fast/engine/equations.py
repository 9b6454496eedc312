"""Newton's method on the three distance equations (inverse kinematics).

With ``B_i = P_i + t_i u_i`` the constraints are
``f_k(t) = |B_i - B_j|^2 - d_k^2 = 0`` for the sides ``(i, j) = (1, 2), (2, 3), (3, 1)``
(paper Eqs. 23, 29, 30).  A few Newton steps from a root of the octic bring every
pose to the distances at machine precision, whatever the octic's conditioning.
``P``, ``u`` have shape (..., 3, 3), ``d`` and ``t`` (..., 3).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ppsfda_fast.generated import distance_equations as generated
from ppsfda_fast.generated.contracts import DISTANCE_LINES, POLISH_STEPS
from ppsfda_fast.model.kinematics import cross


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...c,...c->...", a, b)


def lines(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> dict[str, np.ndarray]:
    """The lines ``P``, ``u`` (..., 3, 3) and sides ``d`` (..., 3) by name (``DISTANCE_LINES``:
    ``q12`` is ``P[..., 0, 1]``): the keyword arguments of ``generated.distance_equations``."""
    arrays = {"q": P, "u": u, "d": d}
    out = {}
    for name in DISTANCE_LINES:
        index: tuple[Any, ...] = (Ellipsis, *(int(c) - 1 for c in name[1:]))
        out[name] = arrays[name[0]][index]
    return out


def unflatten(out: np.ndarray) -> np.ndarray:
    """A generated function's 9 outputs (9, ...) as matrices (..., 3, 3), row by row."""
    out = np.moveaxis(np.asarray(out), 0, -1)
    return out.reshape(*out.shape[:-1], 3, 3)


def flat(m: np.ndarray) -> list[np.ndarray]:
    """Matrices (..., 3, 3) as the 9 arguments of a generated function, row by row."""
    return [m[..., k, c] for k in range(3) for c in range(3)]


def side_vectors(P: np.ndarray, u: np.ndarray, d: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``B_i - B_j`` (..., 3, 3) of the sides ``k = (i, j)`` at travels ``t`` (..., 3)."""
    return unflatten(generated.side_vectors(t[..., 0], t[..., 1], t[..., 2], **lines(P, u, d)))


def distance_equations(
    P: np.ndarray, u: np.ndarray, d: np.ndarray, t: np.ndarray, diff: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``f(t)`` (..., 3) and its Jacobian (..., 3, 3); row ``k`` has entries in columns ``i, j`` only.
    ``diff``: the side vectors at ``t`` (:func:`side_vectors`), when the caller has them."""
    named = lines(P, u, d)
    if diff is None:
        diff = side_vectors(P, u, d, t)
    sides = flat(diff)
    f = np.moveaxis(np.asarray(generated.values(*sides, **named)), 0, -1)
    return f, unflatten(generated.jacobian(*sides, **named))


def _newton_step(jac: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``J^-1 f`` by the adjugate (rows' cross products); NaN where ``det J = 0``."""
    r0, r1, r2 = jac[..., 0, :], jac[..., 1, :], jac[..., 2, :]
    c12, c20, c01 = cross(r1, r2), cross(r2, r0), cross(r0, r1)
    det = _dot(r0, c12)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (f[..., 0, None] * c12 + f[..., 1, None] * c20 + f[..., 2, None] * c01) / det[..., None]


def _side_error(f: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``max_k | |B_i - B_j| - d_k |`` from ``f_k = |B_i - B_j|^2 - d_k^2``."""
    return np.max(np.abs(f) / (np.sqrt(np.maximum(f + d**2, 0.0)) + d), axis=-1)


def side_error(P: np.ndarray, u: np.ndarray, d: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``max_k | |B_i - B_j| - d_k |`` at travels ``t`` (..., 3)."""
    return _side_error(distance_equations(P, u, d, t)[0], d)


def polish_travels(
    P: np.ndarray, u: np.ndarray, d: np.ndarray, t: np.ndarray, steps: int = POLISH_STEPS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Newton steps from travels ``t`` (K, 3) on problems ``P, u`` (K, 3, 3), ``d`` (K, 3).

    A step is kept only where it lowers the largest ``|f_k|``; an entry stops when
    a step no longer helps (a singular Jacobian keeps ``t`` as it is), so entries
    near a singular configuration take more steps than the rest.  Returns the
    travels and the side residuals ``max | |B_i - B_j| - d_k |`` before and after."""
    t = np.array(t, dtype=float, copy=True)
    f, jac = distance_equations(P, u, d, t)
    before = _side_error(f, d)
    size = np.max(np.abs(f), axis=-1)
    active = np.arange(t.shape[0])
    for _ in range(steps):
        if not active.size:
            break
        trial = t[active] - _newton_step(jac[active], f[active])
        with np.errstate(invalid="ignore", over="ignore"):  # a singular Jacobian's step is NaN: rejected below
            f_trial, jac_trial = distance_equations(P[active], u[active], d[active], trial)
            size_trial = np.max(np.abs(f_trial), axis=-1)
        better = size_trial < size[active]  # False where the step is NaN
        kept = active[better]
        t[kept], f[kept], jac[kept], size[kept] = trial[better], f_trial[better], jac_trial[better], size_trial[better]
        active = kept
    return t, before, _side_error(f, d)
