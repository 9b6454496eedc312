"""Certified tracking (engine/track_step.py, api.track): the proof's terms, and the
trajectories where matching by the nearest pose jumps branch.

- Ball arithmetic against exact rationals, with operands chosen so that each rounding
  term (a midpoint's ``U |m|``, ``BALL_UP``, ``BALL_ETA``) is the one that holds the exact
  result: each test fails without its term.
- The proof's a-priori bounds (track_step's "Rounding"), each function against the exact
  supremum of the distance it bounds, in rationals, on random, mixed-scale and cancelling
  operands: each fails without its ``G`` term, ``q0r`` or ``dqr`` (``G diagonal``: with
  ``up()``'s margin removed, which covers it too).
- Krawczyk's bound over an interval of ``s`` against the exact Newton map
  ``x - C F(x, s)`` (rationals) at many ``s`` and points of the boxes: it fails when the
  interval is replaced by its midpoint or any term of the bound is dropped.
- Turning trajectories past the fold of Example 1 (two modes come close and part again,
  without meeting): the certified track ends on the right mode at every step size;
  nearest-pose matching (``ppsfda_tools.nearest_track``) ends on the wrong one.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from ppsfda_fast.api.solve import solve
from ppsfda_fast.api.track import track, track_to_json
from ppsfda_fast.engine import balls
from ppsfda_fast.engine import track_step as ts
from ppsfda_fast.generated.contracts import SCHEMA_VERSION, SIDES
from ppsfda_fast.model.mechanism import load_mechanism

FOLD_PATH = np.column_stack([np.linspace(12.9, 13.2, 31), np.full(31, 5.0), np.full(31, 5.0)])
#: Example 1's fold along FOLD_PATH (l2 = l3 = 5): two of its 4 real modes meet near l1 = 13.093
FOLD_L1 = 13.093


def turning_path(steps: int, top: float) -> np.ndarray:
    """l1 from 12.9 up to ``top`` in ``steps`` equal steps and back (l2 = l3 = 5): past
    ``top`` near the fold the modes of slots 0 and 1 come close, without meeting."""
    up = np.linspace(12.9, top, steps + 1)
    l1 = np.r_[up, up[-2::-1]]
    return np.column_stack([l1, np.full_like(l1, 5.0), np.full_like(l1, 5.0)])


# -- ball arithmetic ---------------------------------------------------------------------------


def corners(a: balls.Ball) -> list[Fraction]:
    return [Fraction(a[0]) - Fraction(a[1]), Fraction(a[0]) + Fraction(a[1])]


def holds(ball: balls.Ball, value: Fraction) -> bool:
    return abs(value - Fraction(ball[0])) <= Fraction(ball[1])


OPERATIONS = {
    "add": (balls.add, lambda x, y: x + y),
    "sub": (balls.sub, lambda x, y: x - y),
    "mul": (balls.mul, lambda x, y: x * y),
}

#: operands, each chosen for one term: an inexact midpoint (U |m|), a radius sum that rounds
#: down (BALL_UP), a product that underflows (BALL_ETA)
TERM_CASES = {
    "midpoint rounding": [((1.0, 0.0), (2.0**-53 * 3, 0.0)), ((0.1, 0.0), (0.2, 0.0)), ((1.0 / 3, 0.0), (3.0, 0.0))],
    "radius rounding": [((0.0, 1.0), (0.0, 2.0**-53)), ((0.0, 1.0 + 2.0**-52), (0.0, 2.0**-53))],
    "underflow": [((1e-200, 0.0), (1e-200, 0.0)), ((3e-170, 0.0), (-7e-170, 0.0))],
}


@pytest.mark.parametrize("term", TERM_CASES)
def test_every_ball_operation_holds_the_exact_results_of_its_operands(term):
    """The exact result at every corner of the operands lies in the computed ball."""
    for a, b in TERM_CASES[term]:
        for name, (operation, exact) in OPERATIONS.items():
            if term == "radius rounding" and name == "mul":
                continue  # radii around 0 multiply to 2^-53: no sum to round
            if term == "underflow" and name != "mul":
                continue
            out = operation(a, b)
            for x in corners(a):
                for y in corners(b):
                    assert holds(out, exact(x, y)), (term, name, a, b, out)


def test_the_magnitude_bound_is_an_upper_bound():
    for a in ((1.0, 2.0**-53), (-3.0, 2.0**-52), (1e-310, 1e-310)):
        assert max(abs(c) for c in corners(a)) <= Fraction(balls.mag(a))


def test_ball_operations_on_random_operands():
    rng = np.random.default_rng(20)
    for _ in range(2000):
        a = (float(rng.normal() * 10.0 ** rng.integers(-5, 5)), float(abs(rng.normal()) * 10.0 ** rng.integers(-20, 0)))
        b = (float(rng.normal() * 10.0 ** rng.integers(-5, 5)), float(abs(rng.normal()) * 10.0 ** rng.integers(-20, 0)))
        for operation, exact in OPERATIONS.values():
            out = operation(a, b)
            assert all(holds(out, exact(x, y)) for x in corners(a) for y in corners(b))


# -- the a-priori bounds of the proof against exact rationals ----------------------------------
#
# Each bound function of track_step (the module's "Rounding") against the exact supremum of
# the distance it bounds, in rationals: the inputs are doubles taken as exact and balls
# (midpoint, radius), and each function is linear, bilinear or separable in them, so the
# supremum over the balls is a closed form.  Random operands of mixed scales (1e-150 to
# 1e150, some products underflowing), and adversarial ones: large cancellation (the
# midpoint is rounding noise, only the G term holds the exact value) and radii that
# dominate (only q0r, dqr hold it).


def fr(x: float) -> Fraction:
    return Fraction(x)


def scaled(rng: np.random.Generator, n: int, low: int = -150, high: int = 150) -> list[float]:
    """``n`` doubles of random sign and mantissa, each at a random scale in 10^[low, high]."""
    return [float(rng.normal() * 10.0 ** rng.integers(low, high)) for _ in range(n)]


def unit(rng: np.random.Generator) -> list[float]:
    x = rng.normal(size=3)
    return [float(c) for c in x / np.linalg.norm(x)]


def near_orthogonal(rng: np.random.Generator, a: list[float], scale: float) -> list[float]:
    """A vector of size ``scale`` whose dot product with ``a`` cancels to rounding noise."""
    b = [float(c) for c in rng.normal(size=3) * scale]
    k = int(np.argmax(np.abs(a)))
    rest = sum(a[c] * b[c] for c in range(3) if c != k)
    b[k] = -rest / a[k]
    return b


def a_segment(rng: np.random.Generator, cancel: bool, radii: float) -> tuple[ts.Segment, float, list[float]]:
    """A Segment of random sides (radii ``radii`` relative), a dyadic ``s_m`` and a path
    centre ``c``; ``cancel``: ``Q_k(0)`` chosen so that each side vector cancels."""
    u = [unit(rng) for _ in range(3)]
    dqm = [scaled(rng, 3, -3, 3) for _ in range(3)]
    c = scaled(rng, 3, -3, 3)
    s_m = float(rng.integers(0, 2**12)) / 2**12
    q0m = [scaled(rng, 3, -3, 3) for _ in range(3)]
    if cancel:
        for k, (i, j) in enumerate(SIDES):
            q0m[k] = [-((s_m * dqm[k][col] + c[i] * u[i][col]) - c[j] * u[j][col]) for col in range(3)]
    q0r = [[abs(x) * radii * float(rng.random()) for x in row] for row in q0m]
    dqr = [[abs(x) * radii * float(rng.random()) for x in row] for row in dqm]
    zeros = [[0.0] * 3 for _ in range(3)]
    return ts.Segment(q0m, q0r, dqm, dqr, zeros, u, [1.0, 1.0, 1.0], zeros), s_m, c


def worst_side_vectors(seg: ts.Segment, s_m: float, c: list[float]) -> float:
    """The largest ratio of ``sup |V - vm|`` (V over the balls of Q_k(0), dQ_k) to ``vr``."""
    vm, vr = ts._side_vectors(seg, s_m, c)
    worst = 0.0
    for k, (i, j) in enumerate(SIDES):
        for col in range(3):
            centre = fr(seg.q0m[k][col]) + fr(s_m) * fr(seg.dqm[k][col])
            centre += fr(c[i]) * fr(seg.u[i][col]) - fr(c[j]) * fr(seg.u[j][col])
            sup = abs(centre - fr(vm[k][col])) + fr(seg.q0r[k][col]) + fr(s_m) * fr(seg.dqr[k][col])
            worst = max(worst, float(sup / fr(vr[k][col])))
    return worst


def worst_side_slopes(seg: ts.Segment, v: list[float]) -> float:
    wm, wr = ts._side_slopes(seg, v)
    worst = 0.0
    for k, (i, j) in enumerate(SIDES):
        for col in range(3):
            centre = fr(seg.dqm[k][col]) + fr(v[i]) * fr(seg.u[i][col]) - fr(v[j]) * fr(seg.u[j][col])
            sup = abs(centre - fr(wm[k][col])) + fr(seg.dqr[k][col])
            worst = max(worst, float(sup / fr(wr[k][col])))
    return worst


@pytest.mark.parametrize("cancel, radii", [(False, 0.0), (False, 1e-9), (True, 0.0), (True, 1e-12)])
def test_the_side_vector_bounds_hold_their_exact_values(cancel, radii):
    """``_side_vectors`` and ``_side_slopes``: the exact side vectors (slopes) over the balls
    of the sides lie within the radii; with cancellation only ``G ...`` holds them, with
    radii only ``q0r`` and ``s_m dqr`` (``dqr``)."""
    rng = np.random.default_rng(40 + 2 * cancel + (radii > 0))
    for _ in range(300):
        seg, s_m, c = a_segment(rng, cancel, radii)
        assert worst_side_vectors(seg, s_m, c) <= 1.0
        v = c
        if cancel:  # v chosen so that w_k = dQ_k + v_i u_i - v_j u_j cancels in its first column
            seg = ts.Segment(
                seg.q0m,
                seg.q0r,
                [[-((v[i] * seg.u[i][col]) - v[j] * seg.u[j][col]) for col in range(3)] for i, j in SIDES],
                seg.dqr,
                seg.q1,
                seg.u,
                seg.d,
                seg.uu,
            )
        assert worst_side_slopes(seg, v) <= 1.0


def square_sup(m: list[float], r: list[float], d: float, mid: float) -> Fraction:
    """``sup |(|x|^2 - d^2) - mid|`` over ``x`` in ``m +- r``: each ``x_c^2`` ranges over
    ``[low_c, high_c]``, the sum over the sum of the ranges."""
    high = sum((abs(fr(m[c])) + fr(r[c])) ** 2 for c in range(3))
    low = sum(max(abs(fr(m[c])) - fr(r[c]), Fraction(0)) ** 2 for c in range(3))
    dd = fr(d) ** 2
    return max(abs(high - dd - fr(mid)), abs(low - dd - fr(mid)))


def test_the_square_bound_holds_its_exact_values():
    """``_square``: ``|x|^2 - d^2`` over the ball, mixed scales, radii or none, and ``d``
    with ``d^2`` close to ``|m|^2`` (the midpoint cancels; ``d d`` itself rounds)."""
    rng = np.random.default_rng(41)
    for n in range(2000):
        m = scaled(rng, 3, -150, 150) if n % 4 == 0 else scaled(rng, 3, -2, 2)
        r = [abs(x) * float(rng.random()) * 10.0 ** float(rng.integers(-16, 0)) for x in m] if n % 3 else [0.0] * 3
        if n % 2:
            d = math.sqrt((m[0] * m[0] + m[1] * m[1]) + m[2] * m[2]) * (1.0 + float(rng.integers(-4, 5)) * 2.0**-52)
        else:
            d = scaled(rng, 1, -2, 2)[0] if n % 4 else 0.0
        mid, rad = ts._square(m, r, d)
        assert square_sup(m, r, d, mid) <= fr(rad), (m, r, d)


def test_the_jacobian_row_bounds_hold_their_exact_values():
    """``_jacobian_rows``: ``+-2 x_k . u_col`` over the balls of ``x_k``, with ``x_k``
    nearly orthogonal to ``u_col`` (the dot product cancels) or not; the structural zeros
    are exact."""
    rng = np.random.default_rng(42)
    for n in range(500):
        u = [unit(rng) for _ in range(3)]
        seg = ts.Segment([], [], [], [], [], u, [], [])
        m = [near_orthogonal(rng, u[i], 10.0 ** float(rng.integers(-3, 4))) for i, _ in SIDES]
        if n % 2:
            m = [scaled(rng, 3, -100, 100) for _ in range(3)]
        r = [[abs(x) * 1e-10 * float(rng.random()) for x in row] for row in m] if n % 3 == 0 else [[0.0] * 3] * 3
        jm, jr = ts._jacobian_rows(seg, m, r)
        for k, (i, j) in enumerate(SIDES):
            for col in range(3):
                if col not in (i, j):
                    assert jm[k][col] == 0.0 and jr[k][col] == 0.0
                    continue
                sign = 2 if col == i else -2
                exact_mid = sign * sum(fr(m[k][c]) * fr(u[col][c]) for c in range(3))
                sup = abs(exact_mid - fr(jm[k][col])) + 2 * sum(abs(fr(u[col][c])) * fr(r[k][c]) for c in range(3))
                assert sup <= fr(jr[k][col]), (m[k], u[col])


def product_sup(m, r, n, q, mid) -> Fraction:
    """``sup |2 x . y - mid|`` over the balls: each ``x_c y_c`` ranges between the products of
    the corners."""
    high, low = Fraction(0), Fraction(0)
    for c in range(3):
        corners_c = [(fr(m[c]) + a * fr(r[c])) * (fr(n[c]) + b * fr(q[c])) for a in (-1, 1) for b in (-1, 1)]
        high, low = high + max(corners_c), low + min(corners_c)
    return max(abs(2 * high - fr(mid)), abs(2 * low - fr(mid)))


def test_the_product_bound_holds_its_exact_values():
    """``_product``: ``2 x . y`` over two balls, with ``y`` nearly orthogonal to ``x`` (the
    midpoint cancels), mixed scales, radii larger than the midpoints or none."""
    rng = np.random.default_rng(43)
    for k in range(1500):
        m = scaled(rng, 3, -3, 3) if k % 4 else scaled(rng, 3, -150, 150)
        n = near_orthogonal(rng, m, 10.0 ** float(rng.integers(-3, 4))) if k % 2 else scaled(rng, 3, -150, 150)
        size = 10.0 ** float(rng.integers(-16, 1))
        r = [abs(x) * size * float(rng.random()) for x in m] if k % 3 else [0.0] * 3
        q = [abs(x) * size * float(rng.random()) for x in n] if k % 5 else [0.0] * 3
        mid, rad = ts._product(m, r, n, q)
        assert product_sup(m, r, n, q, mid) <= fr(rad), (m, r, n, q)


def row_case(rng: np.random.Generator, k: int, diagonal: float) -> tuple[list[float], list[float], list[float]]:
    """A row ``c`` and a ball ``m +- r`` with ``c . m`` near ``diagonal`` (odd ``k``: large
    terms that cancel) or of mixed scales."""
    c = scaled(rng, 3, -3, 3)
    if k % 2:
        m = [float(x) for x in rng.normal(size=3) * 10.0 ** float(rng.integers(0, 8))]
        m[2] = (diagonal - (c[0] * m[0] + c[1] * m[1])) / c[2]
    else:
        m = scaled(rng, 3, -150, 150)
    r = [abs(x) * 1e-12 * float(rng.random()) for x in m] if k % 3 == 0 else [0.0] * 3
    return c, m, r


def test_the_row_magnitude_bounds_its_exact_values():
    """``_row_magnitude``: ``|diagonal - c . x|`` over the ball, with ``c . m`` cancelling
    against ``diagonal`` (0 or 1) or not."""
    rng = np.random.default_rng(44)
    for k in range(2000):
        diagonal = float(k % 4 >= 2)
        c, m, r = row_case(rng, k, diagonal)
        sup = abs(fr(diagonal) - sum(fr(c[a]) * fr(m[a]) for a in range(3)))
        sup += sum(abs(fr(c[a])) * fr(r[a]) for a in range(3))
        assert sup <= fr(ts._row_magnitude(c, m, r, diagonal)), (c, m, r, diagonal)


def test_the_column_magnitude_bounds_its_exact_values():
    """``_column_magnitude`` on a Jacobian's pattern (column ``col`` has entries in the rows
    ``col`` and ``col - 1`` only): ``c . m`` cancelling against ``diagonal`` or not, the
    exact zero left out whatever the ``c`` it meets."""
    rng = np.random.default_rng(45)
    for k in range(2000):
        diagonal, col = float(k % 4 >= 2), k % 3
        first, second = col, (col + 2) % 3
        c = scaled(rng, 3, -3, 3)
        m = [[0.0] * 3 for _ in range(3)]
        r = [[0.0] * 3 for _ in range(3)]
        if k % 2:
            m[first][col] = float(rng.normal() * 10.0 ** float(rng.integers(0, 8)))
            m[second][col] = (diagonal - c[first] * m[first][col]) / c[second]
        else:
            m[first][col], m[second][col] = scaled(rng, 2, -150, 150)
        if k % 3 == 0:
            for row in (first, second):
                r[row][col] = abs(m[row][col]) * 1e-12 * float(rng.random())
        exact_mid = fr(diagonal) - sum(fr(c[row]) * fr(m[row][col]) for row in range(3))
        sup = abs(exact_mid) + sum(abs(fr(c[row])) * fr(r[row][col]) for row in range(3))
        assert sup <= fr(ts._column_magnitude(c, m, r, col, diagonal)), (c, m, r, col, diagonal)


def test_the_dot_bound_bounds_its_exact_values():
    """``_dot_bound``: ``|a . b|`` for nearly orthogonal (it cancels) and mixed-scale
    vectors, some products underflowing."""
    rng = np.random.default_rng(46)
    for k in range(2000):
        a = scaled(rng, 3, -3, 3) if k % 2 else scaled(rng, 3, -170, 150)
        b = near_orthogonal(rng, a, 10.0 ** float(rng.integers(-3, 4))) if k % 2 else scaled(rng, 3, -170, 150)
        exact_dot = abs(sum(fr(a[c]) * fr(b[c]) for c in range(3)))
        assert exact_dot <= fr(ts._dot_bound(a, b)), (a, b)


def test_the_rounding_of_the_diagonal_is_counted(monkeypatch):
    """``G diagonal`` covers the rounding of ``diagonal - c . m`` (``R2``): where ``c . m`` is
    tiny and negative, ``1 - c . m`` rounds to 1.  ``up()``'s margin (about 7u relative)
    also covers that rounding, so the term shows with ``up`` replaced by the identity: the
    radius expression as rounded must still hold the exact value."""
    monkeypatch.setattr(ts, "up", lambda x: x)
    rng = np.random.default_rng(47)
    for _ in range(200):
        tiny = -float(rng.uniform(1.0, 1.9)) * 2.0**-54 * 10.0 ** -float(rng.integers(0, 5))
        c, m, r = [1.0, 0.5, 0.25], [tiny, 0.0, 0.0], [0.0, 0.0, 0.0]
        assert 1 - fr(tiny) <= fr(ts._row_magnitude(c, m, r, 1.0))
        jac = [[tiny, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        assert 1 - fr(tiny) <= fr(ts._column_magnitude(c, jac, [[0.0] * 3] * 3, 0, 1.0))


# -- the predictions ---------------------------------------------------------------------------


def test_the_inverse_of_the_cyclic_sparsity_is_the_inverse():
    """``_inverse`` takes the Jacobian's cyclic sparsity (row k an exact 0 in column k + 2):
    the Jacobians it is given have it (``_jacobian`` and ``_jacobian_rows``' midpoints along a
    segment), and on random matrices of it ``inv m`` is I within rounding times the condition
    number; None on a zero determinant, an entry not finite, and a determinant whose
    reciprocal overflows (an inverse not finite)."""
    seg, _, t0 = example_segment(1.0)
    for s in (0.0, 0.25, 1.0):
        jac = ts._jacobian(seg, ts._sides(seg, ts._lines_at(seg, s), t0))
        mid = ts._jacobian_rows(seg, *ts._side_vectors(seg, s, t0))[0]
        assert all(m[k][(k + 2) % 3] == 0.0 for m in (jac, mid) for k in range(3))
    rng = np.random.default_rng(21)
    for _ in range(500):
        m = rng.normal(size=(3, 3)) * 10.0 ** rng.integers(-3, 4, (3, 3))
        for k in range(3):
            m[k, (k + 2) % 3] = 0.0
        inv = np.array(ts._inverse(m.tolist()))
        assert np.abs(inv @ m - np.eye(3)).max() <= 64 * 2.0**-52 * np.linalg.cond(m)
    m = [[1.0, 2.0, 0.0], [0.0, 1.0, 3.0], [0.5, 0.0, 1.0]]
    assert ts._inverse([[1.0, 1.0, 0.0], [0.0, 1.0, 1.0], [-1.0, 0.0, 1.0]]) is None  # a0 a1 a2 + b0 b1 b2 = 0
    assert ts._inverse([m[0], [0.0, math.inf, 3.0], m[2]]) is None
    assert ts._inverse([[1e-104 * x for x in row] for row in m]) is None  # det subnormal, 1 / det infinite


# -- Krawczyk's bound over an interval of s ----------------------------------------------------


def exact_newton_map(lines: tuple, cm: list[list[float]], s: Fraction, x: list[Fraction]) -> list[Fraction]:
    """``x - C F(x, s)`` in rationals, on the exact lines ``P(s) = P0 + s (P1 - P0)`` of the
    floats ``lines = (P0, P1, u, d)``."""
    P0, P1, u, d = ([[Fraction(float(v)) for v in np.atleast_1d(row)] for row in a] for a in lines)
    d = [row[0] for row in d]
    f = []
    for k, (i, j) in enumerate(SIDES):
        side = [
            (P0[i][c] - P0[j][c])
            + s * ((P1[i][c] - P1[j][c]) - (P0[i][c] - P0[j][c]))
            + x[i] * u[i][c]
            - x[j] * u[j][c]
            for c in range(3)
        ]
        f.append(sum(v * v for v in side) - d[k] ** 2)
    return [x[a] - sum(Fraction(cm[a][k]) * f[k] for k in range(3)) for a in range(3)]


def example_segment(scale: float) -> tuple[ts.Segment, tuple, list[float]]:
    """Example 1 from its inputs along (1, -0.5, 0.3) * scale: the segment, its lines
    ``(P0, P1, u, d)``, and mode 1's travels at the start."""
    mech = load_mechanism("example1")
    x0 = np.asarray(mech.inputs, dtype=float)
    P0, u = mech.lines(x0)
    P1, _ = mech.lines(x0 + scale * np.array([1.0, -0.5, 0.3]))
    lines = (P0, P1, u, mech.d)
    return ts.segment(*lines), lines, [float(v) for v in solve(mech).poses[1].t]


def check_bound(seg, lines, s_m, h, c, v, rho, samples=9) -> float:
    """The largest ratio of ``|N(x) - x~(s)|`` to the bound ``k``, over ``s`` in the interval
    (its ends included) and points ``x`` of the box ``X(s)`` (corners, centre, random)."""
    rng = np.random.default_rng(3)
    cm = ts._inverse(ts._jacobian_rows(seg, *ts._side_vectors(seg, s_m, c))[0])
    terms = ts._interval_terms(seg, s_m, h, c, v, cm)
    k = ts._k_bound(seg, terms, rho)
    worst = 0.0
    for sigma in np.linspace(-h, h, samples):
        s = Fraction(s_m) + Fraction(float(sigma))
        centre = [Fraction(c[a]) + Fraction(float(sigma)) * Fraction(v[a]) for a in range(3)]
        offsets = [np.array(p) for p in np.ndindex(2, 2, 2)] + [np.full(3, 0.5), rng.random(3), rng.random(3)]
        for p in offsets:
            x = [centre[a] + Fraction(float((2 * p[a] - 1) * rho[a])) for a in range(3)]
            image = exact_newton_map(lines, cm, s, x)
            worst = max(worst, max(float(abs(image[a] - centre[a]) / Fraction(k[a])) for a in range(3)))
    return worst


@pytest.mark.parametrize(
    "scale, tangent, rho",
    [(1.0, True, 1e-3), (3.0, True, 1e-2), (3.0, False, 1e-2), (1.0, False, 0.3), (0.01, True, 1e-9)],
)
def test_krawczyk_bound_holds_for_every_s_of_the_interval(scale, tangent, rho):
    """For every s of [0, 1] and every x of X(s), the exact Newton map lies within the bound:
    the interval in s is what the bound covers (with h replaced by 0, the midpoint's bound,
    this fails), whatever the path (the tangent, or not) and the box."""
    seg, lines, t0 = example_segment(scale)
    c = ts._newton(seg, t0, 0.5, 6)[0]
    v = ts._tangent(seg, c, 0.5)[0] if tangent else [0.3, -0.2, 0.1]
    assert check_bound(seg, lines, 0.5, 0.5, c, v, [rho] * 3) <= 1.0


def test_the_bound_holds_for_any_preconditioner(monkeypatch):
    """C ~ J0^-1 plays no part in the proof: with C 30 % off the inverse, |I - C J0| is the
    bound's largest term, and it still holds for every s (without that term it does not)."""
    inverse = ts._inverse
    monkeypatch.setattr(ts, "_inverse", lambda m: [[1.3 * x for x in row] for row in inverse(m)])
    seg, lines, t0 = example_segment(1.0)
    c = ts._newton(seg, t0, 0.5, 6)[0]
    assert check_bound(seg, lines, 0.5, 0.5, c, ts._tangent(seg, c, 0.5)[0], [1e-3] * 3) <= 1.0


def test_a_box_touching_its_image_is_no_proof():
    """Krawczyk's theorem needs the image in the box's interior: an image that reaches the
    boundary (or an infinite one) proves nothing."""
    assert ts._inside([0.5, 0.5, 0.5], [1.0, 1.0, 1.0])
    assert not ts._inside([0.5, 1.0, 0.5], [1.0, 1.0, 1.0])
    assert not ts._inside([math.inf] * 3, [math.inf] * 3)
    assert not ts._inside([math.nan, 0.0, 0.0], [1.0, 1.0, 1.0])


def test_a_start_enclosure_holding_two_modes_is_never_continued():
    """The step proves the zero given at s = 0 the only one of its first box: an enclosure
    that holds another mode too (a start that does not say which mode) is not continued,
    however short the step."""
    mech = load_mechanism("example1")
    x0 = np.asarray(mech.inputs, dtype=float)
    P0, u = mech.lines(x0)
    P1, _ = mech.lines(x0 + 1e-6)
    modes = [p.t for p in solve(mech).poses]
    gap = min(np.abs(modes[0] - m).max() for m in modes[1:])
    seg = ts.segment(P0, P1, u, mech.d)
    assert ts.step(seg, [float(x) for x in modes[0]], 1e-3 * gap).continued
    assert not ts.step(seg, [float(x) for x in modes[0]], 1.01 * gap).continued


@pytest.mark.parametrize("radius", [math.nan, -1e-9, math.inf])
def test_a_start_that_proves_nothing_is_not_stepped(radius):
    """A radius that bounds nothing (NaN would vanish in the box's max) is never continued."""
    seg, _, t0 = example_segment(0.01)
    out = ts.step(seg, t0, radius)
    assert not out.continued and out.substeps == 0 and out.s == 0.0


def test_a_newton_point_on_another_mode_is_not_taken(monkeypatch):
    """The box at each sub-interval's end must lie in X(s_b): when Newton's point there is
    another mode's (here planted), the sub-interval is refused and the step is not continued."""
    mech = load_mechanism("example1")
    x0 = np.asarray(mech.inputs, dtype=float)
    x1 = x0 + 0.01
    P0, u = mech.lines(x0)
    P1, _ = mech.lines(x1)
    start, other = solve(mech).poses[0].t, solve(mech, x1).poses[1].t
    newton = ts._newton
    monkeypatch.setattr(  # Newton at s_b lands on the other mode (and hands back its J^-1 there)
        ts, "_newton", lambda seg, t, s, steps: newton(seg, [float(x) for x in other] if steps > 1 else t, s, steps)
    )
    out = ts.step(ts.segment(P0, P1, u, mech.d), [float(x) for x in start], ts.enclose(P0, u, mech.d, start))
    assert not out.continued


def test_the_step_across_a_fold_is_never_a_continuation():
    """One step from before Example 1's fold to after it: the mode followed does not exist at
    the end, and no other is reported in its place."""
    mech = load_mechanism("example1")
    before, after = FOLD_PATH[19], FOLD_PATH[21]
    P0, u = mech.lines(before)
    P1, _ = mech.lines(after)
    for slot in (0, 1):
        t0 = solve(mech, before).poses[slot].t
        out = ts.step(ts.segment(P0, P1, u, mech.d), [float(x) for x in t0], ts.enclose(P0, u, mech.d, t0))
        assert not out.continued and out.singular
        assert 0.0 < out.s < 1.0


def test_overflowing_lines_are_never_certified():
    """Where the bounds overflow (k and rho both infinite) the strict test fails: with an
    inclusion test instead (k <= rho) this step would be certified."""
    huge = 1e200
    P = np.array([[0.0, 0.0, 0.0], [huge, 0.0, 0.0], [0.0, huge, 0.0]])
    u = np.eye(3)
    d = np.array([huge, huge * math.sqrt(2.0), huge])
    seg = ts.segment(P, P * 1.5, u, d)
    assert ts.enclose(P, u, d, [0.0, 0.0, 0.0]) is None
    assert not ts.step(seg, [0.0, 0.0, 0.0], 1.0).continued


# -- tracks ----------------------------------------------------------------------------------


@pytest.mark.parametrize("start", [0, 1])
@pytest.mark.parametrize("steps, top", [(2, 13.08), (2, 13.092), (4, 13.09), (10, 13.092)])
def test_turning_track_returns_on_its_own_mode(start, steps, top):
    """Up towards the fold and back along the same inputs: the followed mode retraces its
    poses, so the last step's pose is the first one's; every step is certified."""
    mech = load_mechanism("example1")
    path = turning_path(steps, top)
    tr = track(mech, path, start_index=start, engine="numpy")
    assert tr.lost_at is None and tr.certified.all()
    assert np.abs(tr.B[-1] - tr.B[0]).max() < 1e-9
    other = solve(mech, path[0]).poses[1 - start].B
    assert np.abs(tr.B[-1] - other).max() > 1.0


def test_nearest_pose_matching_jumps_branch_where_the_certified_track_does_not():
    """The reference is the same trajectory at 1000 times finer steps (nearest-pose matching
    is right there): with coarse steps, matching ends on the other mode."""
    nearest = pytest.importorskip("ppsfda_tools.nearest_track", reason="ppsfda-derive (the tools) not installed")
    mech = load_mechanism("example1")
    wrong = 0
    for steps, top in ((2, 13.092), (4, 13.09)):
        fine_result, fine = nearest.nearest_track(mech, turning_path(steps * 1000, top), 0)
        reference = fine_result.B[-1, fine[-1]]
        coarse = turning_path(steps, top)
        result, slots = nearest.nearest_track(mech, coarse, 0)
        wrong += np.abs(result.B[-1, slots[-1]] - reference).max() > 1e-6
        tr = track(mech, coarse, start_index=0, engine="numpy")
        assert tr.certified.all() and np.abs(tr.B[-1] - reference).max() < 1e-9
    assert wrong >= 1


def test_fold_is_at_the_segment_where_the_exact_path_loses_the_modes():
    """Along FOLD_PATH the certified continuation of slots 0 and 1 stops inside segment 19 -> 20,
    and the exact path (python-flint, every row proved) counts 4 real modes at step 19, 2 at 20."""
    mech = load_mechanism("example1")
    counts = [len(solve(mech, row, certify=True).poses) for row in FOLD_PATH[18:22]]
    assert counts == [4, 4, 2, 2]
    for start in (0, 1):
        tr = track(mech, FOLD_PATH, start_index=start, engine="numpy")
        assert tr.lost_at == 20 and tr.events[20].startswith("fold between steps 19 and 20")
        assert tr.certified[:20].all() and not tr.certified[20:].any()
        s = float(tr.events[20].split("s = ")[1].split()[0])
        assert abs(FOLD_PATH[19, 0] + s * (FOLD_PATH[20, 0] - FOLD_PATH[19, 0]) - FOLD_L1) < 1e-3


def test_track_json_carries_the_certificate():
    mech = load_mechanism("example1")
    doc = track_to_json(track(mech, FOLD_PATH[:5], start_index=2, engine="numpy"), mech)
    assert doc["schema_version"] == SCHEMA_VERSION == 3
    assert [s["certified"] for s in doc["steps"]] == [True] * 5
    assert [s["substeps"] for s in doc["steps"]][1:] == [1, 1, 1, 1]
    assert all(0 < s["radius"] < 1e-12 for s in doc["steps"])
    assert "slot" not in doc["steps"][0] and "n_real" not in doc["steps"][0]


# -- the track's conditioning without the SVD --------------------------------------------------


def test_the_closed_form_singular_values_are_the_svds_within_1e_9():
    """``kinematics.singular_extremes`` (the closed form where Newton settled, the SVD
    elsewhere) against the SVD on matrices of every condition number up to 1e9, the middle
    singular value anywhere between (a quarter of them in close pairs with the smallest):
    sigma_max, sigma_min and so the condition number within 1e-9 relative for cond < 1e8 (and
    the closed form takes most of the well conditioned ones: it is not the SVD throughout)."""
    from ppsfda_fast.model import kinematics

    rng = np.random.default_rng(8)
    n = 4000
    top = 10.0 ** rng.uniform(-3, 3, n)
    low = top * 10.0 ** -rng.uniform(0, 9, n)
    middle = np.exp(rng.uniform(np.log(low), np.log(top)))
    middle[: n // 4] = low[: n // 4] * (1 + 10.0 ** rng.uniform(-12, 0, n // 4))
    left, right = (np.linalg.qr(rng.normal(size=(n, 3, 3)))[0] for _ in range(2))
    m = left @ (np.stack([top, middle, low], -1)[..., None] * right)
    svd = np.linalg.svd(m, compute_uv=False)
    fine = svd[:, 0] < 1e8 * svd[:, 2]
    got_top, got_low = kinematics.singular_extremes(m)
    assert np.all(np.abs(got_top / svd[:, 0] - 1)[fine] <= 1e-9)
    assert np.all(np.abs(got_low / svd[:, 2] - 1)[fine] <= 1e-9)
    with np.errstate(all="ignore"):
        _, _, closed = kinematics._squared_extremes(m)
    assert closed[svd[:, 0] < 10 * svd[:, 2]].mean() > 0.5


def test_the_tracks_conditioning_is_the_jacobians():
    """api.track's cond and sigma_min (``kinematics.conditioning``) are those of
    ``kinematics.jacobians`` (the SVD) along a smooth trajectory and the fold path, within
    1e-9 relative (rows flagged singular or not: the rule of a proved singular mode is the
    one ``_extremes`` of both)."""
    from ppsfda_fast.model import kinematics

    mech = load_mechanism("example1")
    tr = track(mech, np.r_[FOLD_PATH[:20], turning_path(8, 13.09)], start_index=1, engine="numpy")
    kin = kinematics.jacobians(mech, tr.B)
    assert np.allclose(tr.sigma_min, kin.sigma_min, rtol=1e-9, atol=0, equal_nan=True)
    assert np.allclose(tr.cond, kin.condition, rtol=1e-9, atol=0, equal_nan=True)
    B = np.stack([tr.B[0], tr.B[0]])
    sigma_min, cond = kinematics.conditioning(mech, B, np.array([True, False]))
    want = kinematics.jacobians(mech, B, np.array([True, False]))
    assert np.allclose(sigma_min, want.sigma_min, rtol=1e-9, atol=0) and np.allclose(cond, want.condition, rtol=1e-9)
