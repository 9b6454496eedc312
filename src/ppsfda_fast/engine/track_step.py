"""One certified step of tracking: the mode at inputs ``x0`` continued to ``x1``, proved.

The problem.  Along the step the lines move as ``P(s) = P0 + s (P1 - P0)``, ``s`` in
[0, 1] (``P0``, ``P1``: the lines at ``x0`` and ``x1``; the actuated joint's travel is
affine in the inputs, so these are the lines of ``x(s) = x0 + s (x1 - x0)``), with the
directions ``u`` fixed.  The distance equations (Eqs. 23, 29, 30) are
``F_k(t, s) = |v_k|^2 - d_k^2`` with the side vectors
``v_k = Q_k(s) + t_i u_i - t_j u_j``, ``Q_k(s) = P_i(s) - P_j(s)``, for the sides
``k = (i, j)`` of ``SIDES``: quadrics in ``t``, and ``Q_k`` is affine in ``s``.

Krawczyk's test over an interval of ``s``.  On a sub-interval ``S = [s_m - h, s_m + h]``
take the predicted path ``x~(s) = c + (s - s_m) v`` (``c`` near the zero at ``s_m``, ``v``
near the tangent there: :func:`_sub_interval` takes the tangent line at ``s_a``) and the
boxes ``X(s) = x~(s) + [-rho, rho]``.  With ``sigma = s - s_m`` the side vectors on the
path are exactly ``v_k0 + sigma w_k`` (``w_k = dQ_k + v_i u_i - v_j u_j``), so

- ``F(x~(s), s) = g0 + sigma g1 + sigma^2 g2`` with ``g0_k = |v_k0|^2 - d_k^2``,
  ``g1_k = 2 v_k0 . w_k``, ``g2_k = |w_k|^2``;
- ``J(x~(s) + y, s) = J0 + sigma Jw + Jy(y)``, affine in ``sigma`` and ``y``, where row
  ``k`` of ``Jy(y)`` holds ``+-2 (y_i u_i - y_j u_j) . u_col`` in its columns ``i, j``.

For ``C ~ J0^-1`` (any matrix: it plays no part in the proof) Krawczyk's operator
``K(X(s), s) = x~(s) - C F(x~(s), s) + (I - C J(X(s), s)) (X(s) - x~(s))`` lies, for every
``s`` in ``S`` at once, in ``x~(s) + [-k, k]`` with
``k_a = |C g0|_a + h |C g1|_a + h^2 |C g2|_a + sum_b M_ab rho_b`` and
``M = |I - C J0| + h |C Jw| + |C| |Jy|(rho)`` (:func:`_interval_terms`, :func:`_k_bound`).
If ``k < rho`` (the strict interior) then for every ``s`` in ``S`` the box ``X(s)``
holds exactly one zero and ``J`` is regular on it (Krawczyk; Moore, Kearfott and Cloud,
*Introduction to Interval Analysis*, Thm 8.2).  Since ``J`` is regular along it, that zero
moves continuously with ``s`` (the implicit function theorem), and it is the unique zero of
each box: one path through ``S``, with no other branch in reach.

Chaining.  The step keeps an enclosure ``E_a = z_a + [-r_a, r_a]`` of the followed zero at
``s_a`` (given at ``s = 0``: the caller's proved pose).  A sub-interval from ``s_a`` counts
only if ``E_a`` lies in its box at ``s_a`` (so the zero it holds there is the followed one)
and, at its end ``s_b``, the box of a point test at ``s_b`` around the Newton point ``z_b``
(:func:`_point_enclosure`) lies in ``X(s_b)``: that gives ``E_b``.  So the zero reported at
``s = 1`` is the continuation of the zero given at ``s = 0``.

Rounding.  The predictions (tangents, Newton steps, ``C``) are plain doubles and play no
part in the proof.  Every quantity of the proof is a midpoint computed in doubles with a
radius that bounds its distance from the exact value, by an a-priori bound (Higham,
*Accuracy and Stability of Numerical Algorithms*, 2nd ed., Lemma 3.1 and Sec. 3.1; the form
of Rump's interval products), not by a ball per operation:

- (R1) In round-to-nearest, ``fl(x op y) = (x op y)(1 + delta)``, ``|delta| <= u = 2^-53``,
  for a normal result; ``2 x``, ``-x``, ``|x|``, ``0 x`` and ``1 x`` are exact.
- (R2) A midpoint ``m`` is an expression of sums and products of doubles; expanded, the
  exact value is ``e = sum_t p_t`` (``p_t`` a product of leaves) and ``fl(e) = sum_t p_t
  prod (1 + delta)`` over the roundings on ``p_t``'s path to the result, ``k_t`` of them,
  so ``|m - e| <= sum_t gamma_{k_t} |p_t|``, ``gamma_k = k u / (1 - k u)`` (Lemma 3.1).
- (R3) The twin ``sum_t |p_t|`` is bounded from the doubles at hand: where ``|p_t|`` is
  taken from a value computed with ``j_t`` roundings of nonnegative terms (a product
  ``fl(a b)``: 1; ``fl(a^2 + b^2)``: 2 or 3), ``|p_t| <= value / (1 - u)^{j_t}``, and
  ``gamma_k / (1 - u)^j <= gamma_{k + j}`` (as ``(1 - k u)(1 - u)^j >= 1 - (k + j) u``).
  So ``|m - e| <= G T`` with ``T`` the twin of those values, whenever ``k_t + j_t <= 8``
  on every term: ``G = TRACK_GAMMA = 2^-50 (1 + 2^-49) >= gamma_8``.  The counts are in
  each function's docstring; the largest is 7 (:func:`_square`).
- (R4) A radius is an expression of nonnegative numbers (input radii, ``G``, the
  twin's values) by sums and products, with at most 6 roundings on any path; ``up()``
  makes its computed value an upper bound of its exact value (:mod:`ppsfda_fast.engine.balls`,
  "Rounding": ``BALL_UP``).  Products of radii (``r^2``, ``r (|n| + q)``) are terms of it.
- (R5) Underflow adds at most ``2^-1075`` to a product (a sum that underflows is exact),
  in the midpoints and in the twins; at most 12 products lie behind any ``up()``, whose
  ``BALL_ETA`` covers them (balls, "Rounding").  Overflow gives an infinite or NaN radius
  or midpoint, which reaches ``k`` (every bound includes ``|m|``), and the strict test
  ``k < rho`` fails on it.
- (R6) The exact zeros: ``J``'s entry of row ``k`` in the column of the limb not on side
  ``k`` is 0 for every ``x`` and ``s``; it is carried as ``0 +- 0`` and left out of the sums
  (:func:`_column_magnitude`), which changes neither the exact value nor the rounded one.
  The Segment's ``Q_k(0)`` and ``dQ_k`` are balls of :mod:`ppsfda_fast.engine.balls` (``q0r``,
  ``dqr``), of the exact sides of the lines ``P0``, ``P1`` given as doubles; ``s_m``,
  ``h``, ``c``, ``v``, ``u``, ``d`` and ``C`` are doubles taken as exact.

Units.  The distance equations are homogeneous: ``F(t, s)`` of the lines ``2^-e P`` and
sides ``2^-e d`` is ``2^-2e F(2^e t, s)``, so a zero ``t'`` of the scaled problem is the zero
``2^e t'`` of the given one, and a proof for the one is a proof for the other.  Where the
largest magnitude of the lines and sides is ``2^e`` with ``|e| > TRACK_SCALE_FREE``, the
step runs in those scaled units (:func:`segment`; exact, or the step runs unscaled), so the
adjugate's ``M^3`` does not overflow at 1e120 and ``BALL_ETA`` does not swamp the residuals
at 1e-120; the start and the result cross the units by :func:`_rescale` (exact, or the
radius is widened to cover the rounding).  Within the band nothing is scaled: the same bits
as unscaled.

Tubes (:func:`tick`: :func:`tube`, :func:`in_tube`).  A smooth trajectory's rows move far
less than one sub-interval can prove, so a tick proves a tube ahead of the mode once and
the later ticks inside it continue with that proof and their own point tests.  The
tube is the segment of lines ``P(x_a)`` to ``P(x_b)`` (``x_b = x_a + dx``) with each
``Q_k(0)`` widened by ``eps`` (``q0r + eps``), proved over all of ``[0, 1]`` at once by
the test above: for every ``s`` and every perturbation ``E_k`` of the sides with
``|E_k| <= eps``, the box ``X(s)`` holds exactly one zero of the lines
``Q_k(s) + E_k``, ``J`` regular there, so that zero is continuous in ``(s, E)``
(Krawczyk with interval parameters; the implicit function theorem).  A row of lines
``P`` belongs to the tube at ``s`` (any ``s`` of ``[0, 1]``: a projection, a prediction)
when its sides' balls lie within ``eps`` of ``Q_k(0) + s dQ_k``; then so does every point
of the straight path of lines from the row before it (at ``s'``, in the tube or its
start ``x_a``, ``s' = 0``, ``E = 0``), since along it ``s`` and ``E`` move affinely and
the bounds are convex.  The row's point test (its own lines) gives an enclosure; inside
``X(s)`` it holds the tube's zero there, which is the continuation along the path of the
row before it's.  The tube's start is linked as a sub-interval's: the enclosure of the
row ``x_a`` inside ``X(0)``.

Sub-intervals grow on success (``H`` doubles) and halve on failure, with dyadic ends, so
every ``s``, ``s_m`` and ``h`` is exact (``s >= 0``); below ``2^-TRACK_MIN_LEVEL``, or
after ``TRACK_MAX_SUBSTEPS`` proved sub-intervals (a bound on one step's work: a tick of a
controller), the step stops and says where.  The same step runs in ``src/libppsfda/track.c``
(``ppsfda_track_step``), operation for operation, so both give the same bits.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ppsfda_fast.engine.balls import Ball, add, contains_zero, dot3, exact, mag, mul, sub, up
from ppsfda_fast.generated.contracts import (
    NEWTON_AHEAD,
    NEWTON_SETTLED,
    SIDES,
    TRACK_GAMMA,
    TRACK_MAX_SUBSTEPS,
    TRACK_MIN_LEVEL,
    TRACK_NEWTON_STEPS,
    TRACK_SCALE_FREE,
    TRACK_TUBE_ROWS,
    TRACK_TUBE_WIDTH,
)

Vec = list[float]
Mat = list[list[float]]

#: Higham's gamma_8 or more (the module's "Rounding", R3)
G = TRACK_GAMMA
#: the smallest sub-interval of s a step tries
MIN_STEP = 2.0**-TRACK_MIN_LEVEL


@dataclass(frozen=True)
class Segment:
    """The lines of one step: ``P(s) = P0 + s (P1 - P0)`` along the fixed directions ``u``."""

    q0m: Mat  # Q_k(0) = P0_i - P0_j, rounded
    q0r: Mat  # its rounding: |Q_k(0) - q0m| <= q0r
    dqm: Mat  # dQ_k = Q_k(1) - Q_k(0), rounded from q0m and the rounded Q_k(1)
    dqr: Mat  # |dQ_k - dqm| <= dqr
    q1: Mat  # Q_k(1), rounded: the predictions at s = 1 use the end's own lines
    u: Mat
    d: Vec
    uu: Mat  # upper bounds of |u_a . u_b|
    scale: int = 0  # e: the fields above are of the lines 2^-e P and sides 2^-e d (the module's "Units")


def _ldexp(x: float, e: int) -> float:
    """``x 2^e`` rounded, infinite where it overflows (C's ``ldexp``)."""
    try:
        return math.ldexp(x, e)
    except OverflowError:
        return math.copysign(math.inf, x)


def _scale_exponent(values: Vec) -> int:
    """The ``e`` of the module's "Units" for the lines and sides ``values``: 0 while their
    largest magnitude ``2^e`` (``frexp``) has ``|e| <= TRACK_SCALE_FREE``, or is not finite
    and positive, or when a value scaled by ``2^-e`` would not be exact (it would fall
    subnormal); else ``e``."""
    top = 0.0
    for x in values:
        top = max(top, abs(x))
    if not 0.0 < top <= sys.float_info.max:
        return 0
    e = math.frexp(top)[1]
    if abs(e) <= TRACK_SCALE_FREE or any(math.ldexp(math.ldexp(x, -e), e) != x for x in values):
        return 0
    return e


def _rescale(t: Vec, r: float, e: int) -> tuple[Vec, float]:
    """``t`` and ``r`` times ``2^e``: a zero within ``r`` of ``t`` (infinity norm) is, times
    ``2^e``, within the radius returned of the point returned.  Exact, unless a result is
    subnormal or overflows: then each rounding of ``t`` is at most ``2^-1075`` (or infinite),
    ``r``'s too, and the radius is the next double up, at least ``2^-1074`` more."""
    if e == 0:
        return t, r
    out, radius = [_ldexp(x, e) for x in t], _ldexp(r, e)
    exact = all(_ldexp(y, -e) == x for x, y in zip(t, out)) and _ldexp(radius, -e) == r
    return out, radius if exact else math.nextafter(radius, math.inf)


def segment(P0: np.ndarray, P1: np.ndarray, u: np.ndarray, d: np.ndarray) -> Segment:
    """The step from the lines ``P0`` to ``P1`` (3, 3) along ``u`` (3, 3), sides ``d`` (3,),
    in the units of the module's "Units" (``scale``)."""
    p0, p1 = np.asarray(P0, float).tolist(), np.asarray(P1, float).tolist()
    uf, df = np.asarray(u, float).tolist(), np.asarray(d, float).tolist()
    e = _scale_exponent([x for row in p0 for x in row] + [x for row in p1 for x in row] + df)
    if e != 0:
        p0, p1 = ([[math.ldexp(x, -e) for x in row] for row in p] for p in (p0, p1))
        df = [math.ldexp(x, -e) for x in df]
    q0m, q0r, dqm, dqr, q1 = [], [], [], [], []
    for i, j in SIDES:
        a = [sub(exact(p0[i][c]), exact(p0[j][c])) for c in range(3)]
        b = [sub(exact(p1[i][c]), exact(p1[j][c])) for c in range(3)]
        dq = [sub(b[c], a[c]) for c in range(3)]
        q0m.append([x[0] for x in a])
        q0r.append([x[1] for x in a])
        dqm.append([x[0] for x in dq])
        dqr.append([x[1] for x in dq])
        q1.append([x[0] for x in b])
    uu = [[_dot_bound(uf[p], uf[q]) for q in range(3)] for p in range(3)]
    return Segment(q0m, q0r, dqm, dqr, q1, uf, df, uu, e)


def _dot_bound(a: Vec, b: Vec) -> float:
    """An upper bound of ``|a . b|`` (doubles ``a``, ``b``): ``|fl(a . b)| + G sum |p_c|``
    with ``p_c = fl(a_c b_c)``.  The sum ``(p_0 + p_1) + p_2`` has ``k <= 3`` roundings a
    term (R2) and the twin's values ``|p_c|`` one each (``j = 1``, R3): ``k + j <= 4``.  The
    radius has at most 4 roundings a path (R4)."""
    p = [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
    return up(abs((p[0] + p[1]) + p[2]) + G * ((abs(p[0]) + abs(p[1])) + abs(p[2])))


@dataclass(frozen=True)
class StepOutcome:
    """What one certified step gives.

    ``continued``: the zero at ``s = 1`` is proved to be the continuation of the one given;
    then ``t`` is its Newton point and ``radius`` bounds ``|t - zero|`` (infinity norm).
    Otherwise ``t``, ``radius`` and ``s`` are the last proved enclosure, at ``s`` < 1,
    and ``singular`` says whether the Jacobian's enclosure over one of the boxes tried from
    there (its determinant's ball) contains 0, as at a fold."""

    continued: bool
    t: Vec
    radius: float
    s: float
    substeps: int
    singular: bool


# -- the predictions: plain doubles, no part of the proof ------------------------------------


def _lines_at(seg: Segment, s: float) -> Mat:
    if s == 1.0:
        return seg.q1
    return [[seg.q0m[k][c] + s * seg.dqm[k][c] for c in range(3)] for k in range(3)]


def _sides(seg: Segment, q: Mat, t: Vec) -> Mat:
    u = seg.u
    return [[q[k][c] + t[i] * u[i][c] - t[j] * u[j][c] for c in range(3)] for k, (i, j) in enumerate(SIDES)]


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _jacobian(seg: Segment, v: Mat) -> Mat:
    jac = [[0.0, 0.0, 0.0] for _ in range(3)]
    for k, (i, j) in enumerate(SIDES):
        jac[k][i] = 2.0 * _dot(v[k], seg.u[i])
        jac[k][j] = -2.0 * _dot(v[k], seg.u[j])
    return jac


def _inverse(m: Mat) -> Mat | None:
    """``m^-1`` of a matrix of the Jacobian's cyclic sparsity, or None when ``det`` is 0 or
    not finite, or an entry of the inverse is not finite.  Every matrix given here has it:
    :func:`_jacobian`'s and the midpoints of :func:`_jacobian_rows` have row ``k`` (the side
    ``(k, k + 1)`` of ``SIDES``) in the columns ``k``, ``k + 1`` only, and an exact ``0.0`` in
    column ``k + 2`` (R6).  So each cofactor is one product and ``det = a0 a1 a2 + b0 b1 b2``
    (``a_k = m_kk``, ``b_k = m_k,k+1``), as ``adjugate_r`` of ``src/libppsfda/axes.h`` and
    ``inverse_c`` of ``src/libppsfda/ppsfda.c``; the adjugate times one reciprocal of ``det``.  It makes
    predictions only (Newton, tangents, ``C``): no part of the proof."""
    adj = [[0.0, 0.0, 0.0] for _ in range(3)]
    for i in range(3):
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        adj[i][i] = m[i1][i1] * m[i2][i2]
        adj[i1][i] = m[i1][i2] * m[i2][i]
        adj[i2][i] = -(m[i1][i1] * m[i2][i])
    det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0]
    if not (det != 0.0 and math.isfinite(det)):
        return None
    scale = 1.0 / det
    inv = [[adj[r][c] * scale for c in range(3)] for r in range(3)]
    return inv if all(math.isfinite(x) for row in inv for x in row) else None


def _times(m: Mat, x: Vec) -> Vec:
    return [_dot(m[r], x) for r in range(3)]


def _newton(seg: Segment, t: Vec, s: float, steps: int) -> tuple[Vec, Mat] | None:
    """At most ``steps`` (>= 1) Newton steps at ``s`` from ``t``; they stop after a step below
    ``NEWTON_SETTLED`` relative (the next could only move ``t`` by rounding), or one whose
    next would be (``NEWTON_AHEAD``: the equations are quadratic).  The point, and
    the ``J^-1`` of the last step (at the point before it: a preconditioner for a point test
    there, :func:`_sub_interval`)."""
    q = _lines_at(seg, s)
    inv: Mat | None = None
    for _ in range(steps):
        v = _sides(seg, q, t)
        inv = _inverse(_jacobian(seg, v))
        if inv is None:
            return None
        f = [_dot(v[k], v[k]) - seg.d[k] * seg.d[k] for k in range(3)]
        dx = _times(inv, f)
        t = [t[a] - dx[a] for a in range(3)]
        step, settled = max(abs(dx[0]), abs(dx[1]), abs(dx[2])), NEWTON_SETTLED * max(abs(t[0]), abs(t[1]), abs(t[2]))
        norm = max((abs(inv[r][0]) + abs(inv[r][1])) + abs(inv[r][2]) for r in range(3))
        if step <= settled or NEWTON_AHEAD * norm * (step * step) <= settled:
            break
    return None if inv is None else (t, inv)


def _tangent(seg: Segment, t: Vec, s: float) -> tuple[Vec, Mat] | None:
    """``dt/ds = -J^-1 dF/ds`` at ``(t, s)``, ``dF_k/ds = 2 v_k . dQ_k``, and that ``J^-1``."""
    v = _sides(seg, _lines_at(seg, s), t)
    inv = _inverse(_jacobian(seg, v))
    return None if inv is None else (_slope(seg, v, inv), inv)


def _slope(seg: Segment, v: Mat, inv: Mat) -> Vec:
    """``-inv dF/ds`` for the side vectors ``v`` (:func:`_tangent`)."""
    dt = _times(inv, [2.0 * _dot(v[k], seg.dqm[k]) for k in range(3)])
    return [-dt[0], -dt[1], -dt[2]]


# -- the proof: midpoints in doubles, radii by a-priori bounds (the module's "Rounding") --------


@dataclass(frozen=True)
class _Terms:
    """The parts of Krawczyk's bound that do not depend on ``rho``, and what the fold test
    needs of the Jacobian's enclosure."""

    a: Vec  # |C g0| + h |C g1| + h^2 |C g2|
    m0: Mat  # |I - C J0| + h |C Jw|
    c_abs: Mat  # |C|
    j0: tuple[Mat, Mat]  # J0's midpoint and radius
    jw: tuple[Mat, Mat]  # Jw's (zeros for a point test)
    h: float


def _side_vectors(seg: Segment, s_m: float, c: Vec) -> tuple[Mat, Mat]:
    """``v_k0 = Q_k(0) + s_m dQ_k + c_i u_i - c_j u_j`` (the side vectors at ``(c, s_m)``),
    midpoints ``((q + a) + b) - e`` with ``q = q0m``, ``a = fl(s_m dqm)``, ``b = fl(c_i u_i)``,
    ``e = fl(c_j u_j)``, and radii.  ``Q_k(0)`` lies in ``q0m +- q0r`` and ``dQ_k`` in
    ``dqm +- dqr`` (``s_m >= 0``: ``s_m dqr``); the rounding of the midpoint from ``q0m``,
    ``dqm``: roundings a term ``k`` = 3 (``q``), 4 (``a``), 3 (``b``), 2 (``e``), and
    ``j = 1`` for the twin's products ``|a|, |b|, |e|``: ``k + j <= 5``.  The radius
    ``(q0r + s_m dqr) + G (((|q| + |a|) + |b|) + |e|)`` has at most 5 roundings a path."""
    u = seg.u
    vm, vr = [], []
    for k, (i, j) in enumerate(SIDES):
        rm, rr = [], []
        for col in range(3):
            a, b, e = s_m * seg.dqm[k][col], c[i] * u[i][col], c[j] * u[j][col]
            q = seg.q0m[k][col]
            rm.append(((q + a) + b) - e)
            rr.append(up((seg.q0r[k][col] + s_m * seg.dqr[k][col]) + G * (((abs(q) + abs(a)) + abs(b)) + abs(e))))
        vm.append(rm)
        vr.append(rr)
    return vm, vr


def _side_slopes(seg: Segment, v: Vec) -> tuple[Mat, Mat]:
    """``w_k = dQ_k + v_i u_i - v_j u_j`` (the side vectors' slope along the path),
    midpoints ``(q + b) - e`` with ``q = dqm``, ``b = fl(v_i u_i)``, ``e = fl(v_j u_j)``, and
    radii: ``dqr`` for ``dQ_k``, and the rounding with ``k`` = 2 (``q``), 3 (``b``), 2
    (``e``) and ``j = 1`` for ``|b|, |e|``: ``k + j <= 4``.  The radius
    ``dqr + G ((|q| + |b|) + |e|)`` has at most 4 roundings a path."""
    u = seg.u
    wm, wr = [], []
    for k, (i, j) in enumerate(SIDES):
        rm, rr = [], []
        for col in range(3):
            b, e = v[i] * u[i][col], v[j] * u[j][col]
            q = seg.dqm[k][col]
            rm.append((q + b) - e)
            rr.append(up(seg.dqr[k][col] + G * ((abs(q) + abs(b)) + abs(e))))
        wm.append(rm)
        wr.append(rr)
    return wm, wr


def _square(m: Vec, r: Vec, d: float) -> tuple[float, float]:
    """``|x|^2 - d^2`` over ``x`` in ``m +- r`` (``d`` a double; 0 for ``g2``): midpoint
    ``sq - dd`` with ``sq = fl((m_0^2 + m_1^2) + m_2^2)``, ``dd = fl(d d)``, and radius.
    ``|x_c^2 - m_c^2| = |2 m_c e_c + e_c^2| <= (2 |m_c| + r_c) r_c`` for ``|e_c| <= r_c``
    (the spread, products of radii included).  The rounding of the midpoint (``d d`` is
    rounded too): ``k`` = 4 (``m_0^2``, ``m_1^2``), 3 (``m_2^2``), 2 (``d^2``); the twin is
    taken from ``sq`` (``j`` = 3, 3, 2) and ``dd`` (``j = 1``): ``k + j <= 7``, the largest
    of the step.  The radius ``spread + G (sq + dd)`` has at most 5 roundings a path."""
    dd = d * d
    sq = (m[0] * m[0] + m[1] * m[1]) + m[2] * m[2]
    spread = ((2.0 * abs(m[0]) + r[0]) * r[0] + (2.0 * abs(m[1]) + r[1]) * r[1]) + (2.0 * abs(m[2]) + r[2]) * r[2]
    return sq - dd, up(spread + G * (sq + dd))


def _jacobian_rows(seg: Segment, m: Mat, r: Mat) -> tuple[Mat, Mat]:
    """``J_ki = 2 x_k . u_i``, ``J_kj = -2 x_k . u_j`` over ``x_k`` in ``m_k +- r_k`` (exact
    zeros elsewhere, R6): midpoints ``+-2 fl(m_k . u_col)`` (the factor exact) and radii
    ``2 sum_c |u_c| (r_c + G |m_c|)``: ``|2 (x - m) . u| <= 2 sum |u_c| r_c``, and the dot
    product's rounding with ``k <= 3`` a term on the exact leaves ``m_c u_c`` (``j = 0``).
    The radius has at most 5 roundings a path."""
    u = seg.u
    jm = [[0.0, 0.0, 0.0] for _ in range(3)]
    jr = [[0.0, 0.0, 0.0] for _ in range(3)]
    for k, (i, j) in enumerate(SIDES):
        t = [r[k][c] + G * abs(m[k][c]) for c in range(3)]
        for col, sign in ((i, 2.0), (j, -2.0)):
            jm[k][col] = sign * _dot(m[k], u[col])
            jr[k][col] = 2.0 * up((abs(u[col][0]) * t[0] + abs(u[col][1]) * t[1]) + abs(u[col][2]) * t[2])
    return jm, jr


def _product(m: Vec, r: Vec, n: Vec, q: Vec) -> tuple[float, float]:
    """``2 x . y`` over ``x`` in ``m +- r``, ``y`` in ``n +- q``: midpoint ``2 fl((p_0 +
    p_1) + p_2)``, ``p_c = fl(m_c n_c)``, and radius.  ``|x_c y_c - m_c n_c| = |m_c (y_c -
    n_c) + (x_c - m_c) y_c| <= |m_c| q_c + r_c (|n_c| + q_c)`` (the spread, a product of
    radii in it); the rounding: ``k <= 3`` a term, ``j = 1`` for ``|p_c|``: ``k + j <= 4``.
    The radius has at most 6 roundings a path (``q_c``'s: ``+``, ``*``, ``+``, two sums,
    ``+``); the factor 2 is exact."""
    p = [m[0] * n[0], m[1] * n[1], m[2] * n[2]]
    spread = [abs(m[c]) * q[c] + r[c] * (abs(n[c]) + q[c]) for c in range(3)]
    rounding = G * ((abs(p[0]) + abs(p[1])) + abs(p[2]))
    return 2.0 * ((p[0] + p[1]) + p[2]), 2.0 * up(((spread[0] + spread[1]) + spread[2]) + rounding)


def _row_magnitude(c: Vec, m: Vec, r: Vec, diagonal: float = 0.0) -> float:
    """An upper bound of ``|diagonal - c . x|`` over ``x`` in ``m +- r`` (``c`` a row of
    ``C``, doubles; ``diagonal`` 0 or 1), in the form of Rump's product: ``|mid| + G
    diagonal + sum_a |c_a| (r_a + G |m_a|)`` with ``mid = fl(diagonal - ((c_0 m_0 + c_1
    m_1) + c_2 m_2))``.  ``|c . (x - m)| <= sum |c_a| r_a``; the rounding of ``mid``: ``k``
    = 4, 4, 3 for the terms ``c_a m_a`` and 1 for ``diagonal`` (the subtraction's), on exact
    leaves (``j = 0``), so ``G diagonal`` is the twin of the rounding of ``diagonal``
    (``G 1`` and ``G 0`` exact).  The radius has at most 6 roundings a path."""
    mid = diagonal - ((c[0] * m[0] + c[1] * m[1]) + c[2] * m[2])
    spread = (abs(c[0]) * (r[0] + G * abs(m[0])) + abs(c[1]) * (r[1] + G * abs(m[1]))) + abs(c[2]) * (
        r[2] + G * abs(m[2])
    )
    return up((abs(mid) + G * diagonal) + spread)


def _column_magnitude(c: Vec, m: Mat, r: Mat, col: int, diagonal: float) -> float:
    """:func:`_row_magnitude` of column ``col`` of ``m +- r``, a Jacobian of the distance
    equations: its only entries are those of the sides ``col`` (as ``i``) and ``col - 1``
    (as ``j``); the third is an exact zero, left out (R6).  The rounding of ``mid =
    fl(diagonal - (c_k m_k + c_n m_n))``: ``k`` = 3 for both terms, 1 for ``diagonal``
    (``j = 0``).  The radius has at most 5 roundings a path."""
    k, n = col, (col + 2) % 3
    mid = diagonal - (c[k] * m[k][col] + c[n] * m[n][col])
    spread = abs(c[k]) * (r[k][col] + G * abs(m[k][col])) + abs(c[n]) * (r[n][col] + G * abs(m[n][col]))
    return up((abs(mid) + G * diagonal) + spread)


def _interval_terms(seg: Segment, s_m: float, h: float, c: Vec, v: Vec | None, cm: Mat | None = None) -> _Terms | None:
    """Krawczyk's terms on ``[s_m - h, s_m + h]`` for the path ``c + (s - s_m) v`` (the
    module's docstring; ``v`` None: the point test at ``s_m``, ``h`` 0).  ``cm`` is the
    preconditioner (``mid J0^-1`` when not given); None when it has no inverse in doubles.

    ``g0``, ``g1``, ``g2``, ``J0``, ``Jw`` are balls (midpoint, radius) from the side
    vectors' (:func:`_side_vectors`, :func:`_side_slopes`), each holding its exact value;
    then ``a_r >= |C g0|_r + h |C g1|_r + h^2 |C g2|_r`` and ``m0_rc >= |I - C J0|_rc + h
    |C Jw|_rc`` over those balls (:func:`_row_magnitude`, :func:`_column_magnitude`), the
    sums of bounds by ``up()`` (R4: at most 3 roundings a path)."""
    vm, vr = _side_vectors(seg, s_m, c)
    j0 = _jacobian_rows(seg, vm, vr)
    if cm is None:
        cm = _inverse(j0[0])
        if cm is None:
            return None
    g0 = [_square(vm[k], vr[k], seg.d[k]) for k in range(3)]
    g0m, g0r = [x[0] for x in g0], [x[1] for x in g0]
    zeros = [[0.0, 0.0, 0.0] for _ in range(3)]
    if v is None:
        a = [_row_magnitude(cm[r], g0m, g0r) for r in range(3)]
        m0 = [[_column_magnitude(cm[r], *j0, col, 1.0 if r == col else 0.0) for col in range(3)] for r in range(3)]
        jw = (zeros, zeros)
    else:
        wm, wr = _side_slopes(seg, v)
        jw = _jacobian_rows(seg, wm, wr)
        g1 = [_product(vm[k], vr[k], wm[k], wr[k]) for k in range(3)]
        g2 = [_square(wm[k], wr[k], 0.0) for k in range(3)]
        a = []
        for r in range(3):
            m_g0 = _row_magnitude(cm[r], g0m, g0r)
            m_g1 = _row_magnitude(cm[r], [x[0] for x in g1], [x[1] for x in g1])
            m_g2 = _row_magnitude(cm[r], [x[0] for x in g2], [x[1] for x in g2])
            a.append(up((m_g0 + h * m_g1) + (h * h) * m_g2))
        m0 = [
            [
                up(
                    _column_magnitude(cm[r], *j0, col, 1.0 if r == col else 0.0)
                    + h * _column_magnitude(cm[r], *jw, col, 0.0)
                )
                for col in range(3)
            ]
            for r in range(3)
        ]
    return _Terms(a, m0, [[abs(x) for x in row] for row in cm], j0, jw, h)


def _jy_bound(seg: Segment, rho: Vec) -> Mat:
    """``|Jy|(rho)``: row ``k = (i, j)`` has ``2 (rho_i |u_i . u_col| + rho_j |u_j . u_col|)``
    in the columns ``col = i, j``, 0 elsewhere."""
    out = [[0.0, 0.0, 0.0] for _ in range(3)]
    for k, (i, j) in enumerate(SIDES):
        for col in (i, j):
            out[k][col] = 2.0 * up(rho[i] * seg.uu[i][col] + rho[j] * seg.uu[j][col])
    return out


def _k_bound(seg: Segment, terms: _Terms, rho: Vec) -> Vec:
    """``k_a``, the half-widths of Krawczyk's image around the path (the docstring)."""
    jy = _jy_bound(seg, rho)
    out = []
    for r in range(3):
        total = terms.a[r]
        for col in range(3):
            cjy = up((terms.c_abs[r][0] * jy[0][col] + terms.c_abs[r][1] * jy[1][col]) + terms.c_abs[r][2] * jy[2][col])
            total = up(total + up(terms.m0[r][col] + cjy) * rho[col])
        out.append(total)
    return out


def _inside(k: Vec, rho: Vec) -> bool:
    """Krawczyk's image in the box's interior (False on NaN)."""
    return all(k[a] < rho[a] for a in range(3))


def _offset(c: Vec, h: Ball, v: Vec, z: Vec) -> Vec:
    """Upper bounds of ``|c + h v - z|`` for every ``h`` of the ball ``h`` (``exact(h)`` for a
    double; it may be negative), componentwise."""
    return [mag(sub(add(exact(c[a]), mul(h, exact(v[a]))), exact(z[a]))) for a in range(3)]


def _point_enclosure(seg: Segment, s: float, z: Vec, cm: Mat | None = None) -> Vec | None:
    """Half-widths ``k`` of a box ``z + [-k, k]`` that holds a zero at ``s``, the only one
    within ``rho = 2 max |C F(z)|`` of ``z`` (Krawczyk's test with ``h = 0``: the zeros of
    the cube ``z +- rho`` lie in its image ``z +- k``); None when the test fails.  ``C`` is
    ``cm`` (any matrix: a prediction), or ``mid J0^-1`` when not given."""
    terms = _interval_terms(seg, s, 0.0, z, None, cm)
    if terms is None:
        return None
    rho = [2.0 * max(terms.a)] * 3
    k = _k_bound(seg, terms, rho)
    return k if _inside(k, rho) else None


def _determinant_holds_zero(jac: list[list[Ball]]) -> bool:
    """Whether the determinant's ball of the Jacobian's enclosure ``jac`` contains 0."""
    minors = [
        sub(mul(jac[1][(c + 1) % 3], jac[2][(c + 2) % 3]), mul(jac[1][(c + 2) % 3], jac[2][(c + 1) % 3]))
        for c in range(3)
    ]
    return contains_zero(dot3(jac[0], minors))


def _enclosure_singular(seg: Segment, terms: _Terms, rho: Vec) -> bool:
    """Whether the Jacobian's enclosure over the boxes ``X(s)`` (``J0 + sigma Jw + Jy``,
    ``|sigma| <= h``) holds a singular matrix (its determinant's ball contains 0).  The
    enclosure is ``j0m +- (j0r + h (|jwm| + jwr) + |Jy|(rho))``, each sum of bounds by
    ``up()`` (R4); the structural zeros get a radius of a few ``BALL_ETA``, which only
    widens it."""
    jy = _jy_bound(seg, rho)
    (j0m, j0r), (jwm, jwr) = terms.j0, terms.jw
    box = [
        [(j0m[r][c], up(up(j0r[r][c] + terms.h * up(abs(jwm[r][c]) + jwr[r][c])) + jy[r][c])) for c in range(3)]
        for r in range(3)
    ]
    return _determinant_holds_zero(box)


def enclose(P: np.ndarray, u: np.ndarray, d: np.ndarray, t: np.ndarray) -> float | None:
    """A radius ``r`` with exactly one zero of the distance equations within ``r`` of
    ``t`` (infinity norm), proved by Krawczyk's test (in the segment's units: :func:`_rescale`
    there and back); None when it fails (``t`` is not near a simple zero), or when ``t``
    does not cross the units exactly.  This starts a track from a pose of ``solve``."""
    seg = segment(P, P, u, d)
    given = np.asarray(t, float).tolist()
    z, _ = _rescale(given, 0.0, -seg.scale)
    found = _point_enclosure(seg, 0.0, z)
    if found is None:
        return None
    back, radius = _rescale(z, max(found), seg.scale)
    return radius if back == given else None


def step(seg: Segment, t0: Vec, r0: float) -> StepOutcome:
    """Continue the zero within ``r0`` of ``t0`` at ``s = 0`` (proved by the caller, e.g. by
    :func:`enclose` or the previous step) to ``s = 1``.  A start that proves nothing (``r0``
    negative, infinite or NaN, ``t0`` not finite) is not stepped: not continued, at ``s = 0``.
    The step runs in the segment's units; ``t`` and ``radius`` are in the units given
    (:func:`_rescale`; with no sub-interval proved, ``t0`` and ``r0`` themselves)."""
    s_a, z, r_a = 0.0, [float(x) for x in t0], [float(r0)] * 3
    if not (0.0 <= r_a[0] < math.inf and all(math.isfinite(x) for x in z)):
        return StepOutcome(False, z, r_a[0], 0.0, 0, False)
    given = z, r_a[0]
    z, r = _rescale(z, r_a[0], -seg.scale)
    r_a = [r] * 3
    span, substeps, singular, retry = 1.0, 0, False, False
    tangent = None  # the tangent at (z, s_a) and that J^-1, once computed
    while s_a < 1.0:
        span = min(span, 1.0 - s_a)
        if span < MIN_STEP or substeps >= TRACK_MAX_SUBSTEPS:  # the floor, or the bound on a step's work
            last = _rescale(z, max(r_a), seg.scale) if substeps else given
            return StepOutcome(False, *last, s_a, substeps, singular)
        if tangent is None:
            tangent = _tangent(seg, z, s_a)
            if tangent is None:
                singular = True
                span *= 0.5
                continue
        h = 0.5 * span
        s_m, s_b = s_a + h, s_a + span
        found = _sub_interval(seg, s_m, s_b, h, z, r_a, *tangent, retry)
        if isinstance(found, bool):
            singular, retry = singular or found, True
            span *= 0.5
            continue
        (z, r_a), tangent = found, None
        s_a, substeps, singular, retry = s_b, substeps + 1, False, False
        span *= 2.0
    return StepOutcome(True, *_rescale(z, max(r_a), seg.scale), 1.0, substeps, False)


def _sub_interval(
    seg: Segment, s_m: float, s_b: float, h: float, z: Vec, r_a: Vec, slope: Vec, cm: Mat, retry: bool
) -> tuple[Vec, Vec] | bool:
    """The enclosure at ``s_b`` of the zero enclosed by ``z +- r_a`` at ``s_a = s_m - h``
    (where the path's tangent is ``slope`` and ``cm`` the inverse of ``J`` there,
    :func:`_tangent`), through one Krawczyk test on ``[s_a, s_b]``; when it fails, whether
    the Jacobian's enclosure of the box tried holds a singular matrix (its determinant's ball
    contains 0).  ``retry``: a try from ``s_a`` has failed already."""
    # The predicted path c + (s - s_m) v and the preconditioner C: predictions only.
    # Krawczyk's bound holds for any C and any path (the module's docstring); they only
    # decide how tight it is.  The first try from s_a takes the tangent line from s_a,
    # c = z + h slope, v = slope, and C = cm (J^-1 at s_a): nothing to compute.  Where that
    # failed (near a fold the tangent line strays from the curving path), the tries after it
    # take c = one Newton step at s_m from there, v and C the tangent and J^-1 at (c, s_m).
    guess, v = [z[a] + h * slope[a] for a in range(3)], slope
    if retry:
        corrected = _newton(seg, guess, s_m, 1)
        found = None if corrected is None else _tangent(seg, corrected[0], s_m)
        if corrected is None or found is None:
            return True
        guess, (v, cm) = corrected[0], found
    terms = _interval_terms(seg, s_m, h, guess, v, cm)
    assert terms is not None  # None only where it would invert mid J0 itself
    back = _offset(guess, exact(-h), v, z)
    need = [up(back[a] + r_a[a]) for a in range(3)]  # E_a inside X(s_a)
    rho = [2.0 * max(max(terms.a), max(need))] * 3  # a cube: one tight component would fail by the others' coupling
    k = _k_bound(seg, terms, rho)
    if not _inside(k, rho):
        return _enclosure_singular(seg, terms, rho)
    # the point test at s_b preconditioned by the J^-1 of Newton's last step there (a prediction)
    found_end = _newton(seg, [guess[a] + h * v[a] for a in range(3)], s_b, TRACK_NEWTON_STEPS)
    if found_end is None:
        return False
    end = found_end[0]
    r_b = _point_enclosure(seg, s_b, *found_end)
    if r_b is None:
        return False
    ahead = _offset(guess, exact(h), v, end)
    if not all(up(ahead[a] + r_b[a]) <= rho[a] for a in range(3)):  # E_b inside X(s_b)
        return False
    return end, r_b


# -- tubes: ticks continued by one proof ahead (the module's "Tubes") ----------------------


@dataclass(frozen=True)
class Tube:
    """A proved tube: the lines of ``seg`` (from ``P(x_a)`` to ``P(x_a + dx)``, its sides'
    balls as given) widened by ``eps``, and its boxes ``guess + (s - 1/2) v +- rho``."""

    seg: Segment
    eps: float
    x_a: Vec
    dx: Vec
    dx2: float  # dx . dx, rounded: a row's s by projection (a prediction)
    guess: Vec
    v: Vec
    rho: float


def tube(
    P_a: np.ndarray, P_b: np.ndarray, u: np.ndarray, d: np.ndarray, x_a: Vec, dx: Vec, z: Vec, r: float
) -> Tube | None:
    """The tube of the lines ``P_a`` to ``P_b`` (of the inputs ``x_a`` and ``x_a + dx``)
    proved around the zero within ``r`` of ``z`` at ``P_a``, or None: the sides widened by
    ``TRACK_TUBE_WIDTH`` of their largest change, one Krawczyk test over ``s`` in
    ``[0, 1]`` on the tangent line from ``z`` (``C`` its ``J^-1``), and the enclosure at
    ``s = 0`` inside ``X(0)``.  Only in the units given (a segment with ``scale`` 0)."""
    seg = segment(P_a, P_b, u, d)
    dx2 = _dot(dx, dx)
    if seg.scale != 0 or not 0.0 < dx2 <= sys.float_info.max or not 0.0 <= r < math.inf:
        return None
    eps = TRACK_TUBE_WIDTH * max(abs(x) for row in seg.dqm for x in row)
    if not eps <= sys.float_info.max:
        return None
    wide = replace(seg, q0r=[[up(x + eps) for x in row] for row in seg.q0r])
    found = _tangent(wide, z, 0.0)
    if found is None:
        return None
    slope, cm = found
    guess = [z[a] + 0.5 * slope[a] for a in range(3)]
    terms = _interval_terms(wide, 0.5, 0.5, guess, slope, cm)
    assert terms is not None  # cm given
    back = _offset(guess, exact(-0.5), slope, z)
    rho = 2.0 * max(max(terms.a), max(up(back[a] + r) for a in range(3)))
    if not _inside(_k_bound(wide, terms, [rho] * 3), [rho] * 3):
        return None
    return Tube(seg, eps, list(x_a), list(dx), dx2, guess, slope, rho)


def _side_offset(q: Ball, seg: Segment, k: int, c: int, s: float) -> float:
    """An upper bound of ``|E|``, ``E = Q - (Q_k(0) + s dQ_k)`` in coordinate ``c``, for every
    ``Q`` in the ball ``q`` (a row's side) and the segment's balls of ``Q_k(0)`` and ``dQ_k``
    (``s >= 0``): ``|m3| + ((q_r + q0r) + s dqr) + G ((|q_m| + |q0m|) + |m1|)`` with
    ``m1 = fl(s dqm)``, ``m3 = fl(q_m - fl(q0m + m1))``.  The midpoint's roundings a term:
    ``k`` = 1 (``q_m``), 2 (``q0m``), 3 (``s dqm``), ``j = 1`` for ``|m1|``: ``k + j <= 4``
    (R2, R3); the radius has at most 5 roundings a path (R4)."""
    m1 = s * seg.dqm[k][c]
    m3 = q[0] - (seg.q0m[k][c] + m1)
    return up(
        (abs(m3) + ((q[1] + seg.q0r[k][c]) + s * seg.dqr[k][c])) + G * ((abs(q[0]) + abs(seg.q0m[k][c])) + abs(m1))
    )


def in_tube(
    tb: Tube, x: Vec, P: np.ndarray, u: np.ndarray, d: np.ndarray, z: Vec, s_prev: float, slope: Vec
) -> tuple[Vec, float, float] | None:
    """The row of inputs ``x`` (lines ``P``) continued in the tube ``tb`` from the row before
    it (at ``s_prev``, its zero near ``z``; ``slope``: a prediction of ``dz/ds`` there, see
    :func:`tube_slope`): its Newton point, the radius of its point test and its ``s``; None
    when the row is not in the tube, or its enclosure is not inside ``X(s)``."""
    w = [x[a] - tb.x_a[a] for a in range(3)]
    s = min(max(_dot(w, tb.dx) / tb.dx2, 0.0), 1.0)
    row = segment(P, P, u, d)  # its Q_k(0): the row's sides' balls
    if row.scale != 0:
        return None
    for k in range(3):
        for c in range(3):
            if not _side_offset((row.q0m[k][c], row.q0r[k][c]), tb.seg, k, c, s) <= tb.eps:
                return None
    found = _newton(row, [z[a] + (s - s_prev) * slope[a] for a in range(3)], 0.0, TRACK_NEWTON_STEPS)
    if found is None:
        return None
    r = _point_enclosure(row, 0.0, *found)
    if r is None:
        return None
    t = found[0]
    ahead = _offset(tb.guess, sub(exact(s), exact(0.5)), tb.v, t)  # s - 1/2 is exact only for s >= 1/4
    if not all(up(ahead[a] + r[a]) <= tb.rho for a in range(3)):
        return None
    return t, max(r), s


def tube_slope(tb: Tube, z: Vec, s_prev: float, before: tuple[Vec, float] | None) -> Vec:
    """A prediction of ``dz/ds`` at the row at ``s_prev`` of the tube (zero near ``z``): the
    secant from the row before it in the tube (``before``: its zero and ``s``), or the tube's
    tangent ``v`` at its start when there is none or the two rows share ``s``."""
    if before is None or before[1] == s_prev:
        return tb.v
    return [(z[a] - before[0][a]) / (s_prev - before[1]) for a in range(3)]


@dataclass
class Ticks:
    """What a track keeps from tick to tick (``ppsfda_track_state``'s tube): the tube proved
    last (None: none), the ``s`` of its last row, the row before that in it (its zero and
    ``s``), the next tube's length ``rows`` in steps of the tick that builds it, and the
    inputs, zero and radius the last tick left (``held``: the tube holds only from there)."""

    tube: Tube | None = None
    s_prev: float = 0.0
    before: tuple[Vec, float] | None = None
    rows: float = float(TRACK_TUBE_ROWS)
    held: tuple[Vec, Vec, float] | None = None


def tick(
    x0: Vec,
    x1: Vec,
    P0: np.ndarray,
    P1: np.ndarray,
    u: np.ndarray,
    d: np.ndarray,
    z: Vec,
    r: float,
    ticks: Ticks,
    lines: Callable[[Vec], np.ndarray],
) -> StepOutcome:
    """One tick, as ``ppsfda_track_step``: the mode within ``r`` of ``z`` at the inputs ``x0``
    (lines ``P0``) continued to ``x1`` (lines ``P1``).  In the tube of ``ticks`` where it holds
    (the last tick left ``x0``, ``z``, ``r``; the same axes ``u`` and sides ``d``: 1 sub-step);
    else in a tube proved from ``x0`` along the tick's step, ``ticks.rows`` of them long
    (``lines``: the lines of inputs), which then becomes the tube; else by :func:`step` on
    the tick's segment, after which no tube holds.  ``rows`` doubles where a tube is proved
    (up to ``TRACK_TUBE_ROWS``) and halves where one fails (down to 1).  ``ticks`` changes
    only when the mode is continued."""
    tb, rows = ticks.tube, ticks.rows
    uf, df = np.asarray(u, float).tolist(), np.asarray(d, float).tolist()
    holds = tb is not None and ticks.held == (list(x0), list(z), r) and tb.seg.u == uf and tb.seg.d == df
    if tb is not None and holds:
        got = in_tube(tb, x1, P1, u, d, z, ticks.s_prev, tube_slope(tb, z, ticks.s_prev, ticks.before))
        if got is not None:
            ticks.before, ticks.s_prev, ticks.held = (z, ticks.s_prev), got[2], (list(x1), got[0], got[1])
            return StepOutcome(True, got[0], got[1], 1.0, 1, False)
    dx = [(x1[a] - x0[a]) * rows for a in range(3)]
    fresh = tube(P0, lines([x0[a] + dx[a] for a in range(3)]), u, d, x0, dx, z, r)
    if fresh is not None:
        got = in_tube(fresh, x1, P1, u, d, z, 0.0, fresh.v)
        if got is not None:
            ticks.tube, ticks.before, ticks.s_prev = fresh, (z, 0.0), got[2]
            ticks.rows, ticks.held = _next_rows(rows, True), (list(x1), got[0], got[1])
            return StepOutcome(True, got[0], got[1], 1.0, 1, False)
    found = step(segment(P0, P1, u, d), z, r)
    if found.continued:
        ticks.tube, ticks.held = None, (list(x1), found.t, found.radius)
        ticks.rows = _next_rows(rows, fresh is not None)
    return found


def _next_rows(rows: float, proved: bool) -> float:
    """The next tube's length after one of ``rows`` steps was proved or failed: doubled up to
    ``TRACK_TUBE_ROWS``, halved down to 1."""
    return min(2.0 * rows, float(TRACK_TUBE_ROWS)) if proved else max(0.5 * rows, 1.0)
