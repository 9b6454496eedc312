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
other zero within ``r_unique = (1 + sqrt(1 - 2h)) / (K L)`` (Kantorovich's theorem; Ortega
and Rheinboldt, *Iterative Solution of Nonlinear Equations in Several Variables*, 12.6).
It holds with any upper bounds ``K``, ``beta`` and ``h >= K L beta``: the test below
computes such bounds, rounding included ("Rounding").

From these balls a row is decided without tolerances:

- two candidates are distinct zeros when their balls of existence are disjoint, the
  same zero when one's existence ball lies in the other's uniqueness ball;
- 8 distinct verified zeros are all the solutions (Bezout: three quadrics have at most
  8 isolated ones), so none is missed and none is at infinity;
- a zero is real when its mirror image ``conj x`` (a zero too: the equations are real)
  falls in its own uniqueness ball, and not real when ``|Im x| > r_exist``.

Rows this cannot decide (a double zero, a fold, a degree drop) go to the exact path
(:mod:`ppsfda_fast.engine.certify`).  ``f``, ``J`` and the bounds of their rounding
(``f_error``, ``jac_error``) are generated (``generated/distance_equations``, from
``derive/model/distance_equations.py``, which fixes the order of their operations counted
below); this module and the C path keep only the iteration and the proof.  The same test runs in ``src/libppsfda/ppsfda.c``
(``kantorovich_bound``, ``classify``, ``distinct_all``, ``collect``).

Rounding.  The theorem needs *exact* bounds, from computed ``f``, ``J`` and ``Y ~ J^-1``.
The model is ``fl(a op b) = (a op b)(1 + theta)``, ``|theta| <= u = EPS / 2``, and ``n``
roundings compound to ``gamma_n = n u / (1 - n u)`` (Higham, *Accuracy and Stability of
Numerical Algorithms*, Lemma 3.1; no underflow: the problem is of unit size).

- ``||I - Y J(x)|| <= ||I - Y J|| + ||Y|| ||J - J(x)||``, with ``J(x)`` the exact Jacobian.
- The computed Jacobian's own entries: ``J_ki = 2 sum_c diff_c u_ic``, with
  ``diff_c = (Q_ic + x_i u_ic) - (Q_jc + x_j u_jc)`` (real and imaginary parts apart: a
  complex times a real is two real products).  ``diff_c`` carries 3 roundings, its
  product with ``u_ic`` one, the sum of three two: ``|J_ki - J_ki(x)| <= 2 gamma_6
  sum_c (|Q_ic| + |Q_jc| + |x_i| |u_ic| + |x_j| |u_jc|) |u_ic| <= 2 gamma_6 span_k``
  (``|x|`` taken as ``|Re x| + |Im x|``; ``|u_ic| <= 1``, ``sum_c u_ic^2 = 1``,
  ``sum_c |u_jc u_ic| <= 1``), with ``span_k = |Q_i|_1 + |Q_j|_1 + |x_i| + |x_j|``.  Two
  entries a row: ``||J - J(x)|| <= 4 gamma_6 span <= 12.0001 EPS span``;
  ``JACOBIAN_ROUNDING`` (24) doubles it, which covers ``|u_i| = 1`` only to rounding and
  the term's own evaluation.  (Without it a problem far from the origin with short sides,
  where ``span >> ||J||``, passes with ``delta`` below ``||I - Y J(x)||``.)
- The computed ``f_k = sum_c diff_c^2 - d_k^2``: ``diff_c`` 3 roundings, a complex square
  (``a^2 - b^2``, ``2 a b``) doubles them and adds 2, the sum of three 2, ``- d_k^2`` 2: at
  most 11 a term, so ``|f_k - f_k(x)| <= gamma_11 (sum_c |diff_c|_abs^2 + d_k^2) <= 5.6 EPS
  (span_k^2 + d_k^2)`` (Minkowski: ``(sum_c |diff_c|_abs^2)^(1/2) <= span_k``);
  ``EQUATION_ROUNDING`` (16) covers it and the term's own evaluation.  An error of
  ``q_error`` in each coordinate of ``Q`` moves ``f_k`` by at most ``4 |diff_k|_1 q_error``
  and a row of ``J`` by ``8 sqrt(3) q_error <= 16 q_error`` (the derivatives, in the
  derivation).  ``tests/runtime/test_generated_equations.py`` checks both bounds against
  exact rationals.
- The rounding of ``I - Y J`` (an inner product of 3 complex terms per entry, Higham's
  ``gamma_5 (|I| + |Y| |J|)``) is at most ``3 gamma_5 ||Y|| ||J|| <= 8 EPS ||Y|| ||J||``
  where it matters (``||Y|| ||J|| >= ||Y J|| >= 1 - delta > 1/2``); that of ``Y f`` at
  most ``gamma_4 ||Y|| max |f| <= 4 EPS ||Y|| max |f|``.
- The computed bounds themselves.  A value computed from exact upper bounds by ``n``
  sums, products and quotients of nonnegative numbers is within a factor ``(1 +- u)^n``
  of its formula's exact value; times ``UP = 1 + BOUND_ROUNDINGS EPS`` (one more rounding)
  it is an upper bound whenever ``n < BOUND_ROUNDINGS``, since
  ``(1 + 2 (n + 1) u) (1 - u)^(n + 1) >= 1``; times ``DOWN`` a lower bound.  Counted
  (``BOUND_ROUNDINGS = 8``): ``||Y||``, ``||J||`` 3 each (``|Re| + |Im|``, two sums);
  ``delta`` 6 (the row sums of ``I - Y J``, then three sums, the terms' products); ``1 -
  delta`` 1; ``K`` 1; ``noise`` 6; ``beta`` 3; ``h = K L beta`` 2; ``sqrt(1 - 2h)`` 2 (a
  difference, then a square root, which halves a relative error); ``r_exist`` 2;
  ``r_unique`` 3; a zero's being another's (:func:`same`) 3 (a difference, ``|Re| + |Im|``,
  a sum).  Rounding is monotone (``a <= b`` implies ``fl(a) <= fl(b)``), so a comparison of
  two values each rounded once from its exact value needs no margin: the realness test's
  ``2 |Im x| + r_exist < r_unique`` (``|Im x|`` is exact), and :func:`disjoint`'s gap (the
  largest of correctly rounded differences, one rounding of the exact largest) against the
  sum of two radii.

A zero is reported at the Newton point ``x - Y f`` of the point ``x`` where its test passed
with the step at the level of rounding (:func:`refine`), as the C core does; the proof is
about ``x`` and its radii.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ppsfda_fast.engine.equations import distance_equations, flat, lines, side_vectors
from ppsfda_fast.generated import distance_equations as generated
from ppsfda_fast.generated.contracts import BOUND_ROUNDINGS, H_MAX, INVERSE_DEFECT_MAX, LIPSCHITZ, NEWTON_STEPS
from ppsfda_fast.model.kinematics import cross

EPS = float(np.finfo(float).eps)
#: a computed upper bound times UP (a lower bound times DOWN) bounds the exact value of its
#: formula (see the module's "Rounding" section)
UP = 1 + BOUND_ROUNDINGS * EPS
DOWN = 1 - BOUND_ROUNDINGS * EPS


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


class Bound(NamedTuple):
    """Kantorovich's test at one point per entry (K,): the verdict, the two radii, the
    Newton step ``Y f`` (K, 3), the part ``noise`` of ``beta`` that is rounding, and the
    bounds ``||Y||``, ``delta >= ||I - Y J||``, ``K >= ||J^-1||``, ``beta >= ||J^-1 f||``
    and ``h = K L beta`` (rounded up)."""

    verified: np.ndarray
    r_exist: np.ndarray
    r_unique: np.ndarray
    step: np.ndarray
    noise: np.ndarray
    norm_y: np.ndarray
    delta: np.ndarray
    K: np.ndarray
    beta: np.ndarray
    h: np.ndarray


def equations_at(
    Q: np.ndarray, u: np.ndarray, d: np.ndarray, x: np.ndarray, q_error: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The computed ``f`` (K, 3) and ``J`` (K, 3, 3) of the distance equations at ``x``, and
    bounds (K,) on ``max_k |f_k - f_k(x)|`` and ``||J - J(x)||`` against the exact values
    for the lines of ``Q`` (each coordinate known to ``q_error``)."""
    diff = side_vectors(Q, u, d, x)
    f, jac = distance_equations(Q, u, d, x, diff)
    # the rounding of f and J (the module's "Rounding") and their perturbation by an error of
    # q_error in each coordinate of Q: generated, from derive/model/distance_equations.py
    named, abs_t = lines(Q, u, d), [upper(x[..., i]) for i in range(3)]
    f_error = generated.f_error(*flat(upper(diff)), *abs_t, q_error, **named)
    jac_error = generated.jac_error(*abs_t, q_error, **named)
    return f, jac, np.max(f_error, axis=0), np.max(jac_error, axis=0)


def bound(x: np.ndarray, f: np.ndarray, jac: np.ndarray, f_error: np.ndarray, jac_error: np.ndarray) -> Bound:
    """Kantorovich's test at points ``x`` (K, 3) of any system whose Jacobian is ``LIPSCHITZ``-
    Lipschitz, from its computed ``f`` (K, 3) and ``J`` (K, 3, 3) there, known to within
    ``f_error`` and ``jac_error`` (K,) (infinity norms).  Every bound is rounded up (the
    module's "Rounding")."""
    Y = _inverse(jac)
    norm_y = upper(Y).sum(axis=-1).max(axis=-1) * UP
    norm_j = upper(jac).sum(axis=-1).max(axis=-1) * UP
    # ||I - Y J(x)|| <= ||I - Y J|| (computed, its rounding 8 EPS ||Y|| ||J||) + ||Y|| ||J - J(x)||
    defect = upper(np.eye(3) - Y @ jac).sum(axis=-1).max(axis=-1)
    delta = (defect + 8 * EPS * norm_y * norm_j + norm_y * jac_error) * UP
    rest = (1 - delta) * DOWN  # <= 1 - delta
    K = norm_y / rest * UP  # ||J^-1|| <= ||(Y J)^-1|| ||Y|| <= ||Y|| / (1 - delta)
    step = np.einsum("kij,kj->ki", Y, f)
    # ||J^-1 f(x)|| <= (||Y f|| + ||Y|| |f - f(x)|) / (1 - delta); 4 EPS ||Y|| |f| the rounding of Y f
    noise = (norm_y * (f_error + 4 * EPS * upper(f).max(axis=-1)) / rest + 4 * EPS * upper(x).max(axis=-1)) * UP
    beta = (upper(step).max(axis=-1) / rest + noise) * UP
    h = K * LIPSCHITZ * beta * UP
    verified = (delta < INVERSE_DEFECT_MAX) & (h <= H_MAX) & np.isfinite(h)
    root = np.sqrt(np.maximum(1 - 2 * h, 0.0)) * DOWN  # <= sqrt(1 - 2h)
    r_exist = np.where(verified, 2 * beta / (1 + root) * UP, np.inf)  # (1 - root) / (K L), without cancellation
    r_unique = np.where(verified, (1 + root) / (K * LIPSCHITZ) * DOWN, 0.0)
    return Bound(verified, r_exist, r_unique, step, noise, norm_y, delta, K, beta, h)


def verify(Q: np.ndarray, u: np.ndarray, d: np.ndarray, x: np.ndarray, q_error: np.ndarray) -> Bound:
    """Kantorovich's test at ``x`` (K, 3) for the distance equations of ``Q, u, d``."""
    return bound(x, *equations_at(Q, u, d, x, q_error))


class Refined(NamedTuple):
    """:func:`refine`'s result, per candidate (K, ...)."""

    x: np.ndarray  # the points tested last: the verdict and the radii are about them
    newton: np.ndarray  # their Newton points: what is reported of a zero
    verified: np.ndarray
    precise: np.ndarray  # passed with the step at the level of rounding (not only at the last test)
    r_exist: np.ndarray
    r_unique: np.ndarray


def refine(Q: np.ndarray, u: np.ndarray, d: np.ndarray, x: np.ndarray, q_error: np.ndarray) -> Refined:
    """Newton steps from candidates ``x`` (K, 3), complex, of problems ``Q, u`` (K, 3, 3),
    ``d`` (K, 3), until Kantorovich's test passes with the step at the level of rounding
    (precise; at most ``NEWTON_STEPS`` tests after a first plain step).  ``q_error`` (K,)
    bounds the error of each coordinate of ``Q`` (the rounding of the preconditioning), so
    a verified zero is one of the problem as given, not only of its rounded image."""
    x = np.array(x, dtype=complex, copy=True)
    k = x.shape[0]
    ok, precise, r_exist, r_unique = np.zeros(k, dtype=bool), np.zeros(k, dtype=bool), np.full(k, np.inf), np.zeros(k)
    f, jac = distance_equations(Q, u, d, x)  # a first plain step: a root of the octic is never final
    dx = np.einsum("kij,kj->ki", _inverse(jac), f)
    x = np.where(np.isfinite(dx).all(axis=-1, keepdims=True), x - dx, x)
    newton = x.copy()
    active = np.arange(k)
    for step in range(1, NEWTON_STEPS + 1):
        if not active.size:
            break
        b = verify(Q[active], u[active], d[active], x[active], q_error[active])
        ok[active], r_exist[active], r_unique[active] = b.verified, b.r_exist, b.r_unique
        size = upper(b.step).max(axis=-1)
        finite = np.isfinite(size)
        newton[active] = np.where(finite[:, None], x[active] - b.step, x[active])
        precise[active] = b.verified & (size <= b.noise)
        done = precise[active] | ~finite | (step == NEWTON_STEPS)
        ok[active[~finite]] = False
        move = ~done
        x[active[move]] = newton[active[move]]
        active = active[move]
    return Refined(x, newton, ok, precise, r_exist, r_unique)


def classify(x: np.ndarray, r_exist: np.ndarray, r_unique: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(real, decided)`` of verified zeros ``x`` (..., 3): real when ``conj x`` lies in
    the uniqueness ball, not real when ``|Im x| > r_exist``."""
    im = np.abs(x.imag).max(axis=-1)
    real = 2 * im + r_exist < r_unique  # one rounding against a float: no margin (the module's "Rounding")
    return real, real | (im > r_exist)


def same(x: np.ndarray, r_exist: np.ndarray, y: np.ndarray, r_unique: np.ndarray) -> np.ndarray:
    """Whether the zero in the existence ball of ``x`` (..., 3) is the one of ``y``: it lies in
    ``y``'s uniqueness ball (``||x - y|| + r_exist < r_unique``, rounded up)."""
    return (upper(x - y).max(axis=-1) + r_exist) * UP < r_unique


def disjoint(x: np.ndarray, r_x: np.ndarray, y: np.ndarray, r_y: np.ndarray) -> np.ndarray:
    """Whether the existence balls of ``x`` and ``y`` (..., 3) are disjoint: ``||x - y||``
    (bounded below by the largest ``|Re|`` or ``|Im|``) exceeds the sum of the radii."""
    return lower(x - y).max(axis=-1) > r_x + r_y  # each side one rounding of its exact value: no margin


def distinct(x: np.ndarray, r_exist: np.ndarray) -> np.ndarray:
    """Rows (N, M) of zeros ``x`` (N, M, 3) whose existence balls are pairwise disjoint."""
    apart = disjoint(x[:, :, None, :], r_exist[:, :, None], x[:, None, :, :], r_exist[:, None, :])
    apart = apart | np.eye(x.shape[1], dtype=bool)
    return np.all(apart, axis=(1, 2))
