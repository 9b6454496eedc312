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
the tangent there) and the boxes ``X(s) = x~(s) + [-rho, rho]``.  With ``sigma = s - s_m``
the side vectors on the path are exactly ``v_k0 + sigma w_k`` (``w_k = dQ_k + v_i u_i -
v_j u_j``), so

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

Every quantity of the proof is a ball (:mod:`ppsfda_fast.engine.balls`), so rounding is
accounted for; the predictions (tangents, Newton steps, ``C``) are plain doubles and play no
part in it.  Sub-intervals grow on success (``H`` doubles) and halve on failure, with
dyadic ends, so every ``s``, ``s_m`` and ``h`` is exact; below ``2^-TRACK_MIN_LEVEL`` the
step stops and says where.  The same step runs in ``src/libppsfda/track.c``
(``ppsfda_track_step``), operation for operation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ppsfda_fast.engine.balls import (
    Ball,
    add,
    contains_zero,
    dot3,
    exact,
    mag,
    mul,
    neg,
    sub,
    twice,
    up,
)
from ppsfda_fast.generated.contracts import NEWTON_SETTLED, SIDES, TRACK_MIN_LEVEL, TRACK_NEWTON_STEPS

Vec = list[float]
Mat = list[list[float]]

#: the smallest sub-interval of s a step tries
MIN_STEP = 2.0**-TRACK_MIN_LEVEL


@dataclass(frozen=True)
class Segment:
    """The lines of one step: ``P(s) = P0 + s (P1 - P0)`` along the fixed directions ``u``."""

    q0: list[list[Ball]]  # Q_k(0) = P0_i - P0_j, as balls (exact sides of the floats P0)
    dq: list[list[Ball]]  # dQ_k = Q_k(1) - Q_k(0)
    q1: Mat  # Q_k(1), rounded: the predictions at s = 1 use the end's own lines
    u: Mat
    d: Vec


def segment(P0: np.ndarray, P1: np.ndarray, u: np.ndarray, d: np.ndarray) -> Segment:
    """The step from the lines ``P0`` to ``P1`` (3, 3) along ``u`` (3, 3), sides ``d`` (3,)."""
    p0, p1 = np.asarray(P0, float).tolist(), np.asarray(P1, float).tolist()
    q0, dq, q1 = [], [], []
    for i, j in SIDES:
        a = [sub(exact(p0[i][c]), exact(p0[j][c])) for c in range(3)]
        b = [sub(exact(p1[i][c]), exact(p1[j][c])) for c in range(3)]
        q0.append(a)
        dq.append([sub(b[c], a[c]) for c in range(3)])
        q1.append([b[c][0] for c in range(3)])
    return Segment(q0, dq, q1, np.asarray(u, float).tolist(), np.asarray(d, float).tolist())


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
    return [[seg.q0[k][c][0] + s * seg.dq[k][c][0] for c in range(3)] for k in range(3)]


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
    """``m^-1`` by the adjugate; None when it is singular or not finite."""
    adj = [
        [
            m[(c + 1) % 3][(r + 1) % 3] * m[(c + 2) % 3][(r + 2) % 3]
            - m[(c + 1) % 3][(r + 2) % 3] * m[(c + 2) % 3][(r + 1) % 3]
            for c in range(3)
        ]
        for r in range(3)
    ]
    det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0]
    if not (det != 0.0 and np.isfinite(det)):
        return None
    inv = [[adj[r][c] / det for c in range(3)] for r in range(3)]
    return inv if all(np.isfinite(x) for row in inv for x in row) else None


def _times(m: Mat, x: Vec) -> Vec:
    return [_dot(m[r], x) for r in range(3)]


def _newton(seg: Segment, t: Vec, s: float, steps: int) -> Vec | None:
    """At most ``steps`` Newton steps at ``s`` from ``t``; they stop after a step below
    ``NEWTON_SETTLED`` relative (the next could only move ``t`` by rounding)."""
    q = _lines_at(seg, s)
    for _ in range(steps):
        v = _sides(seg, q, t)
        inv = _inverse(_jacobian(seg, v))
        if inv is None:
            return None
        f = [_dot(v[k], v[k]) - seg.d[k] * seg.d[k] for k in range(3)]
        dx = _times(inv, f)
        t = [t[a] - dx[a] for a in range(3)]
        if max(abs(dx[0]), abs(dx[1]), abs(dx[2])) <= NEWTON_SETTLED * max(abs(t[0]), abs(t[1]), abs(t[2])):
            break
    return t


def _tangent(seg: Segment, t: Vec, s: float) -> Vec | None:
    """``dt/ds = -J^-1 dF/ds`` at ``(t, s)``, ``dF_k/ds = 2 v_k . dQ_k``."""
    v = _sides(seg, _lines_at(seg, s), t)
    inv = _inverse(_jacobian(seg, v))
    if inv is None:
        return None
    fs = [2.0 * _dot(v[k], [seg.dq[k][c][0] for c in range(3)]) for k in range(3)]
    dt = _times(inv, fs)
    return [-dt[a] for a in range(3)]


# -- the proof: balls -------------------------------------------------------------------------


@dataclass(frozen=True)
class _Terms:
    """The parts of Krawczyk's bound that do not depend on ``rho``."""

    a: Vec  # |C g0| + h |C g1| + h^2 |C g2|
    m0: Mat  # |I - C J0| + h |C Jw|
    c_abs: Mat  # |C|
    uu: Mat  # |u_a . u_b|, upper bounds
    jac: list[list[Ball]]  # J0, its balls widened by h |Jw|: the Jacobian's enclosure without Jy


def _interval_terms(seg: Segment, s_m: float, h: float, c: Vec, v: Vec) -> _Terms | None:
    """Krawczyk's terms on ``[s_m - h, s_m + h]`` for the path ``c + (s - s_m) v`` (the
    module's docstring); None when ``mid J0`` has no inverse in doubles."""
    u = seg.u
    vk0, wk = [], []
    for k, (i, j) in enumerate(SIDES):
        qm = [add(seg.q0[k][col], mul(exact(s_m), seg.dq[k][col])) for col in range(3)]
        vk0.append(
            [
                sub(add(qm[col], mul(exact(c[i]), exact(u[i][col]))), mul(exact(c[j]), exact(u[j][col])))
                for col in range(3)
            ]
        )
        wk.append(
            [
                sub(add(seg.dq[k][col], mul(exact(v[i]), exact(u[i][col]))), mul(exact(v[j]), exact(u[j][col])))
                for col in range(3)
            ]
        )
    ub = [[exact(x) for x in row] for row in u]
    zero = exact(0.0)
    j0 = [[zero, zero, zero] for _ in range(3)]
    jw = [[zero, zero, zero] for _ in range(3)]
    g0, g1, g2 = [], [], []
    for k, (i, j) in enumerate(SIDES):
        dk = exact(seg.d[k])
        g0.append(sub(dot3(vk0[k], vk0[k]), mul(dk, dk)))
        g1.append(twice(dot3(vk0[k], wk[k])))
        g2.append(dot3(wk[k], wk[k]))
        j0[k][i], j0[k][j] = twice(dot3(vk0[k], ub[i])), neg(twice(dot3(vk0[k], ub[j])))
        jw[k][i], jw[k][j] = twice(dot3(wk[k], ub[i])), neg(twice(dot3(wk[k], ub[j])))
    cm = _inverse([[x[0] for x in row] for row in j0])
    if cm is None:
        return None
    cb = [[exact(x) for x in row] for row in cm]

    def times(row: list[Ball], col: list[Ball]) -> Ball:
        return dot3(row, col)

    a = []
    for r in range(3):
        m_g0, m_g1, m_g2 = (mag(times(cb[r], g)) for g in (g0, g1, g2))
        a.append(up((m_g0 + h * m_g1) + (h * h) * m_g2))
    m0 = []
    for r in range(3):
        row = []
        for col in range(3):
            rc = sub(exact(1.0 if r == col else 0.0), times(cb[r], [j0[0][col], j0[1][col], j0[2][col]]))
            cw = times(cb[r], [jw[0][col], jw[1][col], jw[2][col]])
            row.append(up(mag(rc) + h * mag(cw)))
        m0.append(row)
    uu = [[mag(dot3(ub[p], ub[q])) for q in range(3)] for p in range(3)]
    jac = [[(j0[k][col][0], up(j0[k][col][1] + h * mag(jw[k][col]))) for col in range(3)] for k in range(3)]
    return _Terms(a, m0, [[abs(x) for x in row] for row in cm], uu, jac)


def _jy_bound(terms: _Terms, rho: Vec) -> Mat:
    """``|Jy|(rho)``: row ``k = (i, j)`` has ``2 (rho_i |u_i . u_col| + rho_j |u_j . u_col|)``
    in the columns ``col = i, j``, 0 elsewhere."""
    out = [[0.0, 0.0, 0.0] for _ in range(3)]
    for k, (i, j) in enumerate(SIDES):
        for col in (i, j):
            out[k][col] = 2.0 * up(rho[i] * terms.uu[i][col] + rho[j] * terms.uu[j][col])
    return out


def _k_bound(terms: _Terms, rho: Vec) -> Vec:
    """``k_a``, the half-widths of Krawczyk's image around the path (the docstring)."""
    jy = _jy_bound(terms, rho)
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


def _offset(c: Vec, h: float, v: Vec, z: Vec) -> Vec:
    """Upper bounds of ``|c + h v - z|``, componentwise (``h`` may be negative)."""
    return [mag(sub(add(exact(c[a]), mul(exact(h), exact(v[a]))), exact(z[a]))) for a in range(3)]


def _point_enclosure(seg: Segment, s: float, z: Vec) -> Vec | None:
    """Half-widths ``k`` of a box ``z + [-k, k]`` that holds a zero at ``s``, the only one
    within ``rho = 2 max |C F(z)|`` of ``z`` (Krawczyk's test with ``h = 0``: the zeros of
    the cube ``z +- rho`` lie in its image ``z +- k``); None when the test fails."""
    terms = _interval_terms(seg, s, 0.0, z, [0.0, 0.0, 0.0])
    if terms is None:
        return None
    rho = [2.0 * max(terms.a)] * 3
    k = _k_bound(terms, rho)
    return k if _inside(k, rho) else None


def _determinant_holds_zero(jac: list[list[Ball]]) -> bool:
    """Whether the determinant's ball of the Jacobian's enclosure ``jac`` contains 0."""
    minors = [
        sub(mul(jac[1][(c + 1) % 3], jac[2][(c + 2) % 3]), mul(jac[1][(c + 2) % 3], jac[2][(c + 1) % 3]))
        for c in range(3)
    ]
    return contains_zero(dot3(jac[0], minors))


def enclose(P: np.ndarray, u: np.ndarray, d: np.ndarray, t: np.ndarray) -> float | None:
    """A radius ``r`` with exactly one zero of the distance equations within ``r`` of
    ``t`` (infinity norm), proved by Krawczyk's test; None when it fails (``t`` is not near a
    simple zero).  This starts a track from a pose of ``solve``."""
    found = _point_enclosure(segment(P, P, u, d), 0.0, np.asarray(t, float).tolist())
    return None if found is None else max(found)


def step(seg: Segment, t0: Vec, r0: float) -> StepOutcome:
    """Continue the zero within ``r0`` of ``t0`` at ``s = 0`` (proved by the caller, e.g. by
    :func:`enclose` or the previous step) to ``s = 1``.  A start that proves nothing (``r0``
    negative, infinite or NaN, ``t0`` not finite) is not stepped: not continued, at ``s = 0``."""
    s_a, z, r_a = 0.0, [float(x) for x in t0], [float(r0)] * 3
    if not (0.0 <= r_a[0] < math.inf and all(math.isfinite(x) for x in z)):
        return StepOutcome(False, z, r_a[0], 0.0, 0, False)
    span, substeps, singular = 1.0, 0, False
    while s_a < 1.0:
        span = min(span, 1.0 - s_a)
        if span < MIN_STEP:
            return StepOutcome(False, z, max(r_a), s_a, substeps, singular)
        h = 0.5 * span
        s_m, s_b = s_a + h, s_a + span
        found = _sub_interval(seg, s_a, s_m, s_b, h, z, r_a)
        if isinstance(found, bool):
            singular = singular or found
            span *= 0.5
            continue
        z, r_a = found
        s_a, substeps, singular = s_b, substeps + 1, False
        span *= 2.0
    return StepOutcome(True, z, max(r_a), 1.0, substeps, False)


def _sub_interval(
    seg: Segment, s_a: float, s_m: float, s_b: float, h: float, z: Vec, r_a: Vec
) -> tuple[Vec, Vec] | bool:
    """The enclosure at ``s_b`` of the zero enclosed by ``z +- r_a`` at ``s_a``, through one
    Krawczyk test on ``[s_a, s_b]``; when it fails, whether the Jacobian's enclosure of the
    box tried holds a singular matrix (its determinant's ball contains 0)."""
    slope = _tangent(seg, z, s_a)
    if slope is None:
        return True
    guess = _newton(seg, [z[a] + h * slope[a] for a in range(3)], s_m, 1)
    v = None if guess is None else _tangent(seg, guess, s_m)
    if guess is None or v is None:
        return True
    terms = _interval_terms(seg, s_m, h, guess, v)
    if terms is None:
        return True
    back = _offset(guess, -h, v, z)
    need = [up(back[a] + r_a[a]) for a in range(3)]  # E_a inside X(s_a)
    rho = [2.0 * max(max(terms.a), max(need))] * 3  # a cube: one tight component would fail by the others' coupling
    k = _k_bound(terms, rho)
    if not _inside(k, rho):
        jy = _jy_bound(terms, rho)
        box = [[(x[0], up(x[1] + jy[r][col])) for col, x in enumerate(row)] for r, row in enumerate(terms.jac)]
        return bool(_determinant_holds_zero(box))
    end = _newton(seg, [guess[a] + h * v[a] for a in range(3)], s_b, TRACK_NEWTON_STEPS)
    r_b = None if end is None else _point_enclosure(seg, s_b, end)
    if end is None or r_b is None:
        return False
    ahead = _offset(guess, h, v, end)
    if not all(up(ahead[a] + r_b[a]) <= rho[a] for a in range(3)):  # E_b inside X(s_b)
        return False
    return end, r_b
