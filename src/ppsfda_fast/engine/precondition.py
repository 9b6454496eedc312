"""Preconditioning: every problem moved to the platform's neighbourhood and to unit size.

A problem is three lines ``B_i = P_i + t_i u_i`` and the sides ``d``.  Where the lines'
points ``P_i`` lie far from where the platform can be (long rails, a base much wider
than the platform), the octic of Eq. 37 is expanded about a far origin: its roots are
large and clustered, and rounding spreads them.  So, before any octic is formed:

1. ``v``, the point nearest the three lines in the least-squares sense, solves
   ``(3 I - sum u_i u_i^T + lam I) v = sum (I - u_i u_i^T) P_i + lam c``; the small
   ``lam`` (relative to the matrix, toward the centroid ``c`` of the ``P_i``) keeps
   ``v`` finite when the axes are nearly parallel, where it is ill-defined.
2. Each line's origin moves along its axis to the foot of ``v``:
   ``s_i = (v - P_i) . u_i``, and the problem is translated by ``-v``  (``v`` and ``s_i``
   rounded to 30 bits below their size: any origin serves, and short ones keep the
   exact problem of :mod:`ppsfda_fast.engine.certify` as short as the user's):
   ``Q_i = P_i + s_i u_i - v``.  The distances are unchanged, the new travels are
   ``tau_i = t_i - s_i``.
3. The problem is divided by the power of two nearest its size ``max(d, |Q|)`` (exact in
   binary): the octic's coefficients span ``size^8``.

The powers of two (the grid's step, the factor) come from each size's own exponent and
mantissa (``frexp``), never from a rounded ``log2``, so no ``libm`` decides them, and the C
core, which reads them from the same double's bits, gets the same ones.

The answer maps back to the user's parametrisation as ``t_i = factor tau_i + s_i``.
The same steps run in ``src/libppsfda/ppsfda.c`` (``precondition``), with the same powers of
two, but ``v`` solved there by the adjugate (``numpy.linalg.solve`` here), so its last bits,
and at times the origins on the grid, differ (nearly parallel axes: there ``v`` is
ill-conditioned): any origin serves, and each engine proves its zeros of the problem as
given (the preconditioning's rounding is in their bounds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ppsfda_fast.generated.contracts import CENTROID_WEIGHT, GRID_BITS, SQRT2_ABOVE, TINY


@dataclass(frozen=True)
class Preconditioned:
    """Problems near the origin and in unit size, and the map back."""

    Q: np.ndarray  # (N, 3, 3) points of the lines nearest v, relative to v, in unit size
    u: np.ndarray  # (N, 3, 3) unit directions, as given
    d: np.ndarray  # (N, 3) sides in unit size
    shift: np.ndarray  # (N, 3) s_i: t_i = factor tau_i + s_i
    factor: np.ndarray  # (N,) the power of two the problem was divided by
    origin: np.ndarray  # (N, 3) v, the point the problem was translated to the origin

    def t2_back(self, roots: np.ndarray) -> np.ndarray:
        """Roots in ``t2`` (N, 8) in the user's parametrisation."""
        return roots * self.factor[:, None] + self.shift[:, 1, None]


def nearest_point(P: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The regularised least-squares point ``v`` (N, 3) nearest the lines ``P_i + t u_i``."""
    eye = np.eye(3)
    projectors = eye - u[..., :, None] * u[..., None, :]  # (N, 3, 3, 3): I - u_i u_i^T
    lam = CENTROID_WEIGHT * 6.0
    M = projectors.sum(axis=-3) + lam * eye
    rhs = np.einsum("nicd,nid->nc", projectors, P) + lam * P.mean(axis=-2)
    return np.linalg.solve(M, rhs[..., None])[..., 0]


def on_grid(x: np.ndarray, size: np.ndarray) -> np.ndarray:
    """``x`` (N, k) rounded to a multiple of the power of two ``2^-GRID_BITS`` times each
    row's ``size`` (N,): any origin serves, and one with few bits keeps the exact
    rationals of the preconditioned problem as short as the user's own (a shift of
    ``1e-300`` beside ``1`` would give every coordinate a 1000-bit denominator)."""
    size = np.maximum(size, TINY)
    step = _power_of_two(size, _exponent(size) - GRID_BITS)[:, None]
    return np.round(x / step) * step


def _exponent(size: np.ndarray) -> np.ndarray:
    """``floor(log2(size))``, exactly: ``e`` of ``size = m 2^e``, ``1 <= m < 2`` (``frexp``),
    for a positive ``size``; no logarithm is rounded, so no ``libm`` decides it."""
    return np.frexp(size)[1] - 1


def _power_of_two(size: np.ndarray, exponent: np.ndarray) -> np.ndarray:
    """``2^exponent``, exact; ``size`` itself where it is not finite (inf or NaN, as the
    power of its logarithm would be)."""
    with np.errstate(over="ignore"):
        return np.where(np.isfinite(size), np.ldexp(1.0, exponent), size)


def nearest_power(size: np.ndarray) -> np.ndarray:
    """The power of two nearest ``size`` in the logarithm, ``2^round(log2 size)``, exactly:
    with ``size = m 2^e``, ``1 <= m < 2``, the exponent is ``e + (m > sqrt 2)``, and a double
    ``m`` is above ``sqrt 2`` exactly when ``m >= SQRT2_ABOVE`` (the nearest double to
    ``sqrt 2`` lies above it)."""
    size = np.maximum(size, TINY)
    mantissa, exponent = np.frexp(size)  # size = mantissa 2^exponent, 1/2 <= mantissa < 1
    return _power_of_two(size, exponent - 1 + (2.0 * mantissa >= SQRT2_ABOVE))


def precondition(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> Preconditioned:
    """``P``, ``u`` (N, 3, 3), ``d`` (N, 3) moved near the origin and to unit size."""
    v = nearest_point(P, u)
    v = on_grid(v, np.maximum(np.abs(v).max(axis=-1), np.abs(d).max(axis=-1)))
    shift = np.einsum("nic,nic->ni", v[:, None, :] - P, u)
    shift = on_grid(shift, np.maximum(np.abs(shift).max(axis=-1), np.abs(d).max(axis=-1)))
    Q = P + shift[..., None] * u - v[:, None, :]
    size = np.maximum(np.abs(d).max(axis=-1), np.abs(Q).max(axis=(-2, -1)))
    factor = nearest_power(size)
    return Preconditioned(Q=Q / factor[:, None, None], u=u, d=d / factor[:, None], shift=shift, factor=factor, origin=v)
