"""First-order kinematics of a pose: the Jacobians of the distance equations and the
distance to a singular configuration.

Limb ``i`` puts ``B_i = A_i + x_i m_i + q_i f_i``: ``x_i`` is the actuated joint (``l_i``
or ``t_i``) moving along ``m_i``, ``q_i`` the passive one along ``f_i`` (``m = w``,
``f = z`` when ``l`` is actuated, the other way round when ``t`` is).  The constraints
are the distance equations of the sides ``k = (i, j)`` (Eqs. 23, 29, 30)

    F_k = |B_i - B_j|^2 - d_k^2 = 0,

so that, with ``e_k = B_i - B_j``,

    dF_k / dq_n = 2 e_k . (delta_ni f_i - delta_nj f_j)     (the passive Jacobian Jq)
    dF_k / dx_n = 2 e_k . (delta_ni m_i - delta_nj m_j)     (the input Jacobian Jx)

and along the solutions ``dq / dx = -Jq^-1 Jx`` (the velocity map).  ``Jq`` is singular
exactly where two assembly modes merge (a fold of the forward kinematics, where the
octic has a double root that is one pose); its smallest singular value, in the units
of length of the mechanism, is the distance to that singularity, and its condition
number the same without units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ppsfda_fast.generated.contracts import SIDES
from ppsfda_fast.model.mechanism import Mechanism


@dataclass(frozen=True)
class Jacobians:
    """The first-order kinematics of poses (leading axes ``...``); NaN where a pose is NaN."""

    passive: np.ndarray  # (..., 3, 3) dF_k / dq_n: the side k's row, the passive joint n's column
    inputs: np.ndarray  # (..., 3, 3) dF_k / dx_n
    velocity: np.ndarray  # (..., 3, 3) dq_i / dx_n = -(Jq^-1 Jx)
    sigma_min: np.ndarray  # (...,) smallest singular value of Jq (a length): 0 at a singular pose
    condition: np.ndarray  # (...,) sigma_max / sigma_min of Jq (inf at a singular pose)


def _rows(e: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """``2 e_k . (delta_ni a_i - delta_nj a_j)`` (..., 3, 3) for the side vectors ``e`` (..., 3, 3)
    and the joint axes ``a`` (3, 3)."""
    jac = np.zeros(e.shape)
    for k, (i, j) in enumerate(SIDES):
        jac[..., k, i] = 2 * e[..., k, :] @ axes[i]
        jac[..., k, j] = -2 * e[..., k, :] @ axes[j]
    return jac


#: a pose of a row proved singular whose computed ``sigma_min / sigma_max`` is at most this is
#: the multiple mode: a double root's pose is known in floats to about ``sqrt(eps)`` only
SINGULAR_POSE_RTOL = 2.0**-26


def jacobians(mech: Mechanism, B: np.ndarray, singular: np.ndarray | bool | None = None) -> Jacobians:
    """The Jacobians of the poses ``B`` (..., 3, 3) (rows ``B1, B2, B3``) of ``mech``.

    Everything comes from the singular values of ``Jq`` (never its inverse, which does not
    exist at a singular pose): the velocity map is ``-V diag(1 / sigma) U^T Jx``, NaN where
    ``Jq`` is singular to rounding (``sigma_min <= eps sigma_max``).  ``singular`` (broadcast
    to ``B.shape[:-2]``) marks the poses of rows with a mode proved to be a multiple
    solution: there the pose whose ``Jq`` is singular to :data:`SINGULAR_POSE_RTOL` is that
    mode, with ``sigma_min = 0``, ``condition = inf`` and a NaN velocity."""
    w, z = mech.axes()
    moving, fixed = (w, z) if mech.actuated == "l" else (z, w)
    B = np.asarray(B, dtype=float)
    e = np.stack([B[..., i, :] - B[..., j, :] for i, j in SIDES], axis=-2)
    jq, jx = _rows(e, fixed), _rows(e, moving)
    finite = np.isfinite(jq).all(axis=(-2, -1)) & np.isfinite(jx).all(axis=(-2, -1))
    left, sigma, right = np.linalg.svd(np.where(finite[..., None, None], jq, np.eye(3)))
    top, low = sigma[..., 0], sigma[..., -1]
    low, condition = _extremes(top, low, finite, singular)
    invertible = finite & (low > np.finfo(float).eps * top)
    with np.errstate(divide="ignore", invalid="ignore"):
        scaled = np.swapaxes(left, -1, -2) @ np.where(finite[..., None, None], jx, 0.0) / sigma[..., :, None]
        velocity = np.where(invertible[..., None, None], -(np.swapaxes(right, -1, -2) @ scaled), np.nan)
    return Jacobians(
        passive=jq, inputs=jx, velocity=velocity, sigma_min=np.where(finite, low, np.nan), condition=condition
    )


def _extremes(
    top: np.ndarray, low: np.ndarray, finite: np.ndarray, singular: np.ndarray | bool | None
) -> tuple[np.ndarray, np.ndarray]:
    """``(sigma_min, condition)`` from the largest and smallest singular values of ``Jq``,
    0 and inf at the poses of rows proved singular (:func:`jacobians`); NaN where not ``finite``."""
    proved = np.zeros(finite.shape, dtype=bool) if singular is None else np.broadcast_to(singular, finite.shape)
    low = np.where(finite & proved & (low <= SINGULAR_POSE_RTOL * top), 0.0, low)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(finite, low, np.nan), np.where(finite, top / low, np.nan)


#: :func:`conditioning` takes the closed form where ``sigma_max^2 / (sigma_mid sigma_min)``
#: of ``Jq`` (the determinant's condition, at least the condition number) is below this and
#: Newton's last steps moved the squared singular values by at most
#: :data:`CLOSED_FORM_SETTLED` relative (its relative error is then about ``1e4 eps``), the
#: SVD elsewhere
CLOSED_FORM_COND, CLOSED_FORM_SETTLED = 1e4, 2.0**-40
#: Newton steps on the cubic of :func:`conditioning`
CLOSED_FORM_STEPS = 6


def conditioning(
    mech: Mechanism, B: np.ndarray, singular: np.ndarray | bool | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(sigma_min, condition)`` of :func:`jacobians` (the same arguments), at a fraction of
    its cost.  The squared singular values of ``Jq`` are the roots of
    ``c(lambda) = lambda^3 - r lambda^2 + q lambda - p`` (``r = |Jq|_F^2``,
    ``q = |adj Jq|_F^2``, ``p = det(Jq)^2``).  Newton's method on ``c`` from ``p / q``
    (``<= lambda_min``) rises monotonically to the smallest root (``c`` is increasing and
    concave below it), and from the trigonometric formula for the eigenvalues of
    ``Jq^T Jq`` it reaches the largest; each then holds to about ``eps`` times the
    condition of ``p`` (``sigma_max^2 / (sigma_mid sigma_min)``).  Where that is
    :data:`CLOSED_FORM_COND` or more, the last step moved a root by more than
    :data:`CLOSED_FORM_SETTLED` relative (two roots close: slow convergence) or anything is
    not finite, the SVD's values are taken."""
    w, z = mech.axes()
    fixed = z if mech.actuated == "l" else w
    B = np.asarray(B, dtype=float)
    jq = _rows(np.stack([B[..., i, :] - B[..., j, :] for i, j in SIDES], axis=-2), fixed)
    finite = np.isfinite(jq).all(axis=(-2, -1))
    return _extremes(*singular_extremes(np.where(finite[..., None, None], jq, np.eye(3))), finite, singular)


def singular_extremes(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The largest and smallest singular values of the finite matrices ``m`` (..., 3, 3):
    the closed form of :func:`conditioning` where it is settled, the SVD elsewhere."""
    with np.errstate(all="ignore"):
        top2, low2, easy = _squared_extremes(m)
        top, low = np.sqrt(top2), np.sqrt(low2)
    hard = ~easy
    if hard.any():
        sigma = np.linalg.svd(m[hard], compute_uv=False)
        top[hard], low[hard] = sigma[..., 0], sigma[..., -1]
    return top, low


def _squared_extremes(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The largest and smallest eigenvalues of ``m^T m`` (``m``: (..., 3, 3)) by the closed
    form of :func:`conditioning`, and where they are taken (its conditions met)."""
    flat = np.moveaxis(m.reshape(*m.shape[:-2], 9), -1, 0).copy()  # each entry contiguous
    e = [[flat[3 * a + b] for b in range(3)] for a in range(3)]
    g = [[e[0][a] * e[0][b] + e[1][a] * e[1][b] + e[2][a] * e[2][b] for b in range(3)] for a in range(3)]
    r = g[0][0] + g[1][1] + g[2][2]
    minors = [
        e[(a + 1) % 3][(b + 1) % 3] * e[(a + 2) % 3][(b + 2) % 3]
        - e[(a + 1) % 3][(b + 2) % 3] * e[(a + 2) % 3][(b + 1) % 3]
        for a in range(3)
        for b in range(3)
    ]
    det = e[0][0] * minors[0] + e[0][1] * minors[1] + e[0][2] * minors[2]
    q, p = sum(x * x for x in minors), det * det
    mean = r / 3.0
    k = [[g[a][b] - mean if a == b else g[a][b] for b in range(3)] for a in range(3)]
    spread = np.sqrt(
        (k[0][0] ** 2 + k[1][1] ** 2 + k[2][2] ** 2 + 2.0 * (g[0][1] ** 2 + g[0][2] ** 2 + g[1][2] ** 2)) / 6.0
    )
    det_k = (
        k[0][0] * (k[1][1] * k[2][2] - k[1][2] ** 2)
        - k[0][1] * (k[0][1] * k[2][2] - k[1][2] * k[0][2])
        + k[0][2] * (k[0][1] * k[1][2] - k[1][1] * k[0][2])
    )
    top = mean + 2.0 * spread * np.cos(np.arccos(np.clip(det_k / (2.0 * spread**3), -1.0, 1.0)) / 3.0)
    low = p / q
    for _ in range(CLOSED_FORM_STEPS):
        moves = [(((x - r) * x + q) * x - p) / ((3.0 * x - 2.0 * r) * x + q) for x in (top, low)]
        top, low = top - moves[0], low - moves[1]
    settled = (np.abs(moves[0]) <= CLOSED_FORM_SETTLED * top) & (np.abs(moves[1]) <= CLOSED_FORM_SETTLED * low)
    return top, low, settled & (top**3 < CLOSED_FORM_COND**2 * p)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis (``numpy.cross`` costs more on small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _unit(v: np.ndarray) -> np.ndarray:
    """``v / |v|`` over the last axis, ``v`` first divided by its largest entry: no square
    underflows or overflows at any length scale (NaN for a zero vector)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        v = v / np.max(np.abs(v), axis=-1, keepdims=True)
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def platform_frames(B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (axes as columns, (..., 3, 3)) and positions (..., 3) of the platform
    frames on ``B1, B2, B3`` (rows of ``B``, (..., 3, 3)); the same at every length scale."""
    x = _unit(B[..., 1, :] - B[..., 0, :])
    z = _unit(cross(x, _unit(B[..., 2, :] - B[..., 0, :])))
    return np.stack([x, cross(z, x), z], axis=-1), B[..., 0, :].copy()
