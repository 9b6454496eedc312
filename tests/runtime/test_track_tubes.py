"""The tubes of certified tracking (:mod:`ppsfda_fast.engine.track_step`'s "Tubes": ``tube``,
``in_tube``, ``tick``) against what they claim, by references that share no code with them.

- The widening is in the proof: for every member of a tube's family at the edge of its
  widening (the sides ``Q_k(0) + s dQ_k + E_k`` with ``|E_k| = eps`` in every coordinate, signs
  mixed), the zero near the tube's path, found by Newton in 200-bit balls from the exact sides
  (python-flint), lies in the tube's box ``X(s)``.
- The side offset (``_side_offset``) bounds the exact offset of a row's sides from
  ``Q_k(0) + s dQ_k`` (exact rationals) on rows built to sit at the edge of ``eps``.
- A row whose point test lands on another mode is not continued in the tube (the enclosure
  must lie in ``X(s)``); a start enclosure wider than the tube's boxes gives no tube.
- A trajectory's rows continued in tubes report, to their radii, the zeros the step of each
  row's own segment reports (the proof without tubes).
"""

from __future__ import annotations

from fractions import Fraction

import flint
import numpy as np
import pytest

from ppsfda_fast import load_mechanism
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.engine import track_step as ts
from ppsfda_fast.engine.balls import exact, sub
from ppsfda_fast.generated.contracts import SIDES, TRACK_TUBE_ROWS
from tests.helpers.mechanisms import smooth_loop

MECH = load_mechanism("example1")


class PythonTubes:
    """The tubes of the Python twin (``tests/c/test_track_tubes_c.py`` runs the same checks on
    ``track.c``'s, through a harness)."""

    tube = staticmethod(ts.tube)
    in_tube = staticmethod(ts.in_tube)


PYTHON = PythonTubes()


def _modes(x: np.ndarray) -> np.ndarray:
    """The passive travels of every real mode at ``x`` (verified solve)."""
    row = solve_batch(MECH, x[None])
    t = row.t[0]
    return t[np.all(np.isfinite(t), axis=1)]


def _lines(x) -> np.ndarray:
    return MECH.lines(np.asarray(x, dtype=float))[0]


def _built(impl=PYTHON, rows: int = 100000, k: int = 300, slot: int = 0):
    """A tube proved at row ``k`` of the bench's trajectory (``rows`` rows) along its step, from
    the mode ``slot`` there: (tube, P_a, P_b, u, the start's travels, the path)."""
    path = smooth_loop(MECH, rows)
    x0, x1 = path[k].tolist(), path[k + 1].tolist()
    z = _modes(path[k])[slot].tolist()
    P, u = MECH.lines(path[k])
    r = ts.enclose(P, u, MECH.d, np.array(z))
    assert r is not None
    dx = [(x1[a] - x0[a]) * TRACK_TUBE_ROWS for a in range(3)]
    P_b = _lines([x0[a] + dx[a] for a in range(3)])
    tb = impl.tube(P, P_b, u, MECH.d, x0, dx, z, r)
    assert tb is not None
    return tb, P, P_b, u, z, path


def _sides_exact(P: np.ndarray) -> list[list[Fraction]]:
    return [[Fraction(P[i][c]) - Fraction(P[j][c]) for c in range(3)] for i, j in SIDES]


def _zero_near(Q: list[list[Fraction]], u: np.ndarray, d: np.ndarray, start: list[float]) -> list:
    """The zero of ``|Q_k + t_i u_i - t_j u_j|^2 = d_k^2`` near ``start``: Newton in 200-bit
    balls (python-flint's arb) on the exact sides, then balls of 1e-40 around it."""
    with flint.ctx.workprec(200):
        q = [[flint.arb(flint.fmpq(x.numerator, x.denominator)) for x in row] for row in Q]
        uu = [[flint.arb(float(x)) for x in row] for row in u]
        dd = [flint.arb(float(x)) for x in d]
        t = [flint.arb(x) for x in start]
        for _ in range(40):
            v = [[q[k][c] + t[i] * uu[i][c] - t[j] * uu[j][c] for c in range(3)] for k, (i, j) in enumerate(SIDES)]
            f = [sum(x * x for x in v[k]) - dd[k] ** 2 for k in range(3)]
            jac = [[flint.arb(0)] * 3 for _ in range(3)]
            for k, (i, j) in enumerate(SIDES):
                jac[k][i] = 2 * sum(v[k][c] * uu[i][c] for c in range(3))
                jac[k][j] = -2 * sum(v[k][c] * uu[j][c] for c in range(3))
            step = flint.arb_mat(jac).solve(flint.arb_mat([[x] for x in f]))
            t = [(t[a] - step[a, 0]).mid() for a in range(3)]
        assert all(abs(x) < flint.arb(10) ** -40 for x in f)
        return t


@pytest.mark.parametrize("slot", [0, 1, 2, 3])
def test_the_zeros_of_the_widened_family_lie_in_the_tube(slot, impl=PYTHON):
    """With ``|E_k| = eps`` the zeros move by about ``|dz/dQ| eps``, far more than the tube's
    path strays: a tube proved without the widening has boxes too small to hold them."""
    tb, P_a, P_b, u, _, _ = _built(impl, slot=slot)
    q0, q1 = _sides_exact(P_a), _sides_exact(P_b)
    eps = Fraction(tb.eps)
    rng = np.random.default_rng(slot)
    for s in (0.0, 0.25, 0.5, 0.875, 1.0):
        for signs in rng.choice([-1, 1], (4, 3, 3)):
            Q = [
                [q0[k][c] + Fraction(s) * (q1[k][c] - q0[k][c]) + int(signs[k][c]) * eps for c in range(3)]
                for k in range(3)
            ]
            centre = [tb.guess[a] + (s - 0.5) * tb.v[a] for a in range(3)]
            zero = _zero_near(Q, u, MECH.d, centre)
            assert all(abs(zero[a] - centre[a]) < tb.rho for a in range(3)), (s, zero, centre, tb.rho)


def test_the_side_offset_bounds_the_exact_offset_at_the_edge():
    """Rows placed at ``Q_k(0) + s dQ_k`` plus an offset of ``eps (1 + e)``, ``|e| <= 2e-12``,
    in one coordinate: wherever ``_side_offset`` says at most ``eps``, the exact offset is."""
    tb, P_a, P_b, u, _, _ = _built()
    q0, q1 = _sides_exact(P_a), _sides_exact(P_b)
    rng = np.random.default_rng(5)
    accepted = refused = 0
    for _ in range(3000):
        s = float(rng.uniform(0.0, 1.0))
        k, c = int(rng.integers(3)), int(rng.integers(3))
        i, j = SIDES[k]
        target = q0[k][c] + Fraction(s) * (q1[k][c] - q0[k][c]) + Fraction(tb.eps * (1.0 + rng.uniform(-2e-12, 2e-12)))
        P = np.array(P_a, dtype=float)
        P[i][c] = float(Fraction(P[j][c]) + target)  # the row's side k, coordinate c, near the target
        q = sub(exact(P[i][c]), exact(P[j][c]))
        offset = abs(Fraction(P[i][c]) - Fraction(P[j][c]) - (q0[k][c] + Fraction(s) * (q1[k][c] - q0[k][c])))
        if ts._side_offset(q, tb.seg, k, c, s) <= tb.eps:
            accepted += 1
            assert offset <= Fraction(tb.eps), (s, k, c, float(offset - Fraction(tb.eps)))
        else:
            refused += 1
    assert accepted > 100 and refused > 100  # the edge is met from both sides


def test_a_row_whose_newton_lands_on_another_mode_is_not_continued_in_the_tube(impl=PYTHON):
    tb, _, _, u, z, path = _built(impl, slot=0)
    x = path[301]
    others = [m for m in _modes(x) if np.abs(m - np.array(z)).max() > 1e-3]
    assert others
    P = _lines(x)
    for other in others:
        got = impl.in_tube(tb, x.tolist(), P, u, MECH.d, other.tolist(), 0.0, [0.0, 0.0, 0.0])
        assert got is None
    got = impl.in_tube(tb, x.tolist(), P, u, MECH.d, z, 0.0, list(tb.v))
    assert got is not None and np.abs(np.array(got[0]) - np.array(z)).max() < 1e-2


def test_a_start_enclosure_wider_than_the_tube_gives_no_tube_or_a_box_that_holds_it(impl=PYTHON):
    tb, P_a, P_b, u, z, path = _built(impl)
    x0, x1 = path[300].tolist(), path[301].tolist()
    dx = [(x1[a] - x0[a]) * TRACK_TUBE_ROWS for a in range(3)]
    for r in (1e-6, 1e-3, 1e-1, 1.0):
        wide = impl.tube(P_a, P_b, u, MECH.d, x0, dx, z, r)
        if wide is not None:
            back = ts._offset(list(wide.guess), exact(-0.5), list(wide.v), z)
            assert all(back[a] + r <= wide.rho for a in range(3)), r
    assert impl.tube(P_a, P_b, u, MECH.d, x0, dx, z, 1.0) is None


def test_tube_rows_report_the_zeros_of_their_own_segments_steps():
    """Along 3000 rows of the bench's trajectory (all in tubes but the rows that build them),
    each row's travels lie within its radius plus the segment step's radius of what the step
    of its own segment from the same start reports."""
    path = smooth_loop(MECH, 100000)[:3000]
    P, u = MECH.lines(path)
    x, ticks = path.tolist(), ts.Ticks()
    z = _modes(path[0])[1].tolist()
    r = ts.enclose(P[0], u[0], MECH.d, np.array(z))
    in_tubes = 0
    for k in range(1, len(path)):
        got = ts.tick(x[k - 1], x[k], P[k - 1], P[k], u[k], MECH.d, z, r, ticks, _lines)
        alone = ts.step(ts.segment(P[k - 1], P[k], u[k], MECH.d), z, r)
        assert got.continued and alone.continued
        assert np.abs(np.array(got.t) - np.array(alone.t)).max() <= got.radius + alone.radius
        in_tubes += ticks.tube is not None and ticks.s_prev > 0.0
        z, r = got.t, got.radius
    assert in_tubes > 2900


@pytest.mark.parametrize("beyond", [1.01, 1.2, 1.5])
def test_a_row_just_outside_the_widening_is_not_continued_in_the_tube(beyond, impl=PYTHON):
    """A row on the tube's segment moved sideways so that one side's offset is ``beyond`` times
    ``eps`` (its zero still close to the path: only the membership test refuses it)."""
    tb, P_a, P_b, u, z, path = _built(impl)
    s = 0.25
    P = np.array(P_a) + s * (np.array(P_b) - np.array(P_a))
    i, j = SIDES[0]
    P[i][0] = (
        P[j][0] + (P_a[i][0] - P_a[j][0]) + s * ((P_b[i][0] - P_b[j][0]) - (P_a[i][0] - P_a[j][0])) + beyond * tb.eps
    )
    x = [tb.x_a[a] + s * tb.dx[a] for a in range(3)]
    start = [tb.guess[a] + (s - 0.5) * tb.v[a] for a in range(3)]
    assert impl.in_tube(tb, x, P, u, MECH.d, start, s, [0.0, 0.0, 0.0]) is None
    P[i][0] = P[j][0] + (P_a[i][0] - P_a[j][0]) + s * ((P_b[i][0] - P_b[j][0]) - (P_a[i][0] - P_a[j][0])) + 0.5 * tb.eps
    assert impl.in_tube(tb, x, P, u, MECH.d, start, s, [0.0, 0.0, 0.0]) is not None  # inside: continued
