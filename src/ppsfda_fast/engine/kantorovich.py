"""Zeros of the distance equations verified in floating point (Kantorovich's theorem).

The octic in ``t2`` (Eq. 37) is a projection: several modes may share one ``t2``, and
its roots are only as good as its conditioning.  So every candidate is refined and
judged in the full space ``(t1, t2, t3)`` of the three distance equations
``f_k = |B_i - B_j|^2 - d_k^2`` (Eqs. 23, 29, 30), over the complex numbers.

For a candidate ``x`` with ``K >= ||J(x)^-1||`` and ``beta >= ||J(x)^-1 f(x)||``
(infinity norms, rounding of ``f`` included), and ``L = 8``, a Lipschitz constant of
``J`` (each row of ``J`` holds ``2 (B_i - B_j) . u_i`` and ``-2 (B_i - B_j) . u_j``, whose
derivatives are bounded by ``4 (1 + |u_i . u_j|) <= 8``): if ``h = K L beta <= 1/2`` the
equations have a zero within ``r_exist = (1 - sqrt(1 - 2h)) / (K L)`` of ``x``, and no
other zero within ``r_unique = (1 + sqrt(1 - 2h)) / (K L)``.

From these balls a row is decided without tolerances:

- two candidates are distinct zeros when their balls of existence are disjoint, the
  same zero when one's existence ball lies in the other's uniqueness ball;
- 8 distinct verified zeros are all the solutions (Bezout: three quadrics have at most
  8 isolated ones), so none is missed and none is at infinity;
- a zero is real when its mirror image ``conj x`` (a zero too: the equations are real)
  falls in its own uniqueness ball, and not real when ``|Im x| > r_exist``.

Rows this cannot decide (a double zero, a fold, a degree drop) go to the exact path
(:mod:`ppsfda_fast.engine.certify`).  The same test runs in ``src/fastmodes/fastmodes.c``.
"""

from __future__ import annotations

import numpy as np

from ppsfda_fast.engine.equations import distance_equations, side_vectors
from ppsfda_fast.generated.contracts import H_MAX, INVERSE_DEFECT_MAX, LIPSCHITZ, NEWTON_STEPS
from ppsfda_fast.model.kinematics import cross

EPS = float(np.finfo(float).eps)


def upper(z: np.ndarray) -> np.ndarray:
    """``|Re z| + |Im z| >= |z|``: a bound without ``hypot`` (the C path's too)."""
    return np.abs(z.real) + np.abs(z.imag)


def lower(z: np.ndarray) -> np.ndarray:
    """``max(|Re z|, |Im z|) <= |z|``."""
    return np.maximum(np.abs(z.real), np.abs(z.imag))


def _inverse(jac: np.ndarray) -> np.ndarray:
    """``J^-1`` (..., 3, 3) by the adjugate; inf/NaN where ``det J = 0``."""
    r0, r1, r2 = jac[..., 0, :], jac[..., 1, :], jac[..., 2, :]
    adj = np.stack([cross(r1, r2), cross(r2, r0), cross(r0, r1)], axis=-1)  # columns
    det = np.einsum("...c,...c->...", r0, adj[..., :, 0])
    return adj / det[..., None, None]


def _test(
    Q: np.ndarray, u: np.ndarray, d: np.ndarray, x: np.ndarray, q_error: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Kantorovich's test at ``x``: ``(verified, r_exist, r_unique, newton_step, noise)``,
    with ``noise`` the part of ``beta`` that is rounding."""
    diff = side_vectors(Q, u, x)
    f, jac = distance_equations(Q, u, d, x, diff)
    # rounding of f_k (diff from |Q| + |x| per coordinate, its square, d_k^2), and the
    # perturbation of f_k by an error of q_error in each coordinate of Q_i and Q_j
    reach = np.abs(Q).sum(axis=-1) + upper(x)  # (K, 3): a bound on each |B_i| (1-norm)
    span = reach[..., [0, 1, 2]] + reach[..., [1, 2, 0]]
    f_error = 16 * EPS * (span**2 + d**2) + 4 * upper(diff).sum(axis=-1) * q_error[..., None]
    Y = _inverse(jac)
    eye = np.eye(3)
    # ||J^-1|| <= ||Y|| / (1 - delta) with delta >= ||I - Y J||, rounding of the product included
    norm_y = upper(Y).sum(axis=-1).max(axis=-1)
    norm_j = upper(jac).sum(axis=-1).max(axis=-1)
    # ... and the perturbation of J by an error of q_error in Q (each entry 2 (B_i - B_j) . u
    # moves by at most 4 sqrt(3) q_error; two entries a row)
    delta = upper(eye - Y @ jac).sum(axis=-1).max(axis=-1) + 8 * EPS * norm_y * norm_j + 16 * norm_y * q_error
    K = norm_y / (1 - delta)
    step = np.einsum("kij,kj->ki", Y, f)
    size = upper(step).max(axis=-1)
    noise = norm_y * (f_error.max(axis=-1) + 4 * EPS * upper(f).max(axis=-1)) / (1 - delta) + 4 * EPS * upper(x).max(
        axis=-1
    )
    beta = (size / (1 - delta) + noise) * (1 + 8 * EPS)
    h = K * LIPSCHITZ * beta
    verified = (delta < INVERSE_DEFECT_MAX) & (h <= H_MAX) & np.isfinite(h)
    root = np.sqrt(np.maximum(1 - 2 * h, 0.0))
    r_exist = np.where(verified, 2 * beta / (1 + root), np.inf)  # (1 - root) / (K L), without cancellation
    r_unique = np.where(verified, (1 + root) / (K * LIPSCHITZ), 0.0)
    return verified, r_exist, r_unique, step, noise


def refine(
    Q: np.ndarray, u: np.ndarray, d: np.ndarray, x: np.ndarray, q_error: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Newton steps from candidates ``x`` (K, 3), complex, of problems ``Q, u`` (K, 3, 3),
    ``d`` (K, 3), until Kantorovich's test passes with the step at the level of
    rounding (at most ``NEWTON_STEPS``); ``(x, verified, r_exist, r_unique)`` at the
    final points.  ``q_error`` (K,) bounds the error of each coordinate of ``Q`` (the
    rounding of the preconditioning), so a verified zero is one of the problem as
    given, not only of its rounded image."""
    x = np.array(x, dtype=complex, copy=True)
    k = x.shape[0]
    ok, r_exist, r_unique = np.zeros(k, dtype=bool), np.full(k, np.inf), np.zeros(k)
    f, jac = distance_equations(Q, u, d, x)  # a first plain step: a root of the octic is never final
    dx = np.einsum("kij,kj->ki", _inverse(jac), f)
    x = np.where(np.isfinite(dx).all(axis=-1, keepdims=True), x - dx, x)
    active = np.arange(k)
    for step in range(1, NEWTON_STEPS + 1):
        if not active.size:
            break
        a_ok, a_re, a_ru, dx, noise = _test(Q[active], u[active], d[active], x[active], q_error[active])
        ok[active], r_exist[active], r_unique[active] = a_ok, a_re, a_ru
        size = upper(dx).max(axis=-1)
        done = (a_ok & (size <= noise)) | ~np.isfinite(size) | (step == NEWTON_STEPS)
        ok[active[~np.isfinite(size)]] = False
        move = ~done
        x[active[move]] -= dx[move]
        active = active[move]
    return x, ok, r_exist, r_unique


def classify(x: np.ndarray, r_exist: np.ndarray, r_unique: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(real, decided)`` of verified zeros ``x`` (..., 3): real when ``conj x`` lies in
    the uniqueness ball, not real when ``|Im x| > r_exist``."""
    im = np.abs(x.imag).max(axis=-1)
    real = 2 * im + r_exist < r_unique
    return real, real | (im > r_exist)


def distinct(x: np.ndarray, r_exist: np.ndarray) -> np.ndarray:
    """Rows (N, M) of zeros ``x`` (N, M, 3) whose existence balls are pairwise disjoint."""
    gap = lower(x[:, :, None, :] - x[:, None, :, :]).max(axis=-1)
    apart = gap > r_exist[:, :, None] + r_exist[:, None, :]
    apart |= np.eye(x.shape[1], dtype=bool)
    return apart.all(axis=(1, 2))
