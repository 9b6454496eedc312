"""The universal octic against an exact elimination (SymPy resultants of the distance
equations in Cartesian form, no invariants): random rational mechanisms around known poses.

SymPy is the oracle here, so this lives with the derivation and skips without it.
"""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest

from ppsfda_fast.engine.modes import find_modes
from ppsfda_fast.generated.contracts import DEGENERATE_NONE, MISS_TOL, RESIDUAL_TOL

sp = pytest.importorskip("sympy")

t1, t2, t3 = sp.symbols("t1 t2 t3")


def rational_unit(rng: random.Random) -> list[Fraction]:
    """A unit vector with rational coordinates (inverse stereographic projection)."""
    a, b = (Fraction(rng.randint(-30, 30), rng.randint(1, 15)) for _ in range(2))
    n = 1 + a * a + b * b
    return [(1 - a * a - b * b) / n, 2 * a / n, 2 * b / n]


def exact_problem(rng: random.Random):
    """Rational lines ``B_i = P_i + t_i u_i`` and a known rational pose; ``d^2`` from it."""
    P = [[Fraction(rng.randint(-100, 100), 10) for _ in range(3)] for _ in range(3)]
    u = [rational_unit(rng) for _ in range(3)]
    t = [Fraction(rng.randint(-100, 100), 10) for _ in range(3)]
    B = [[P[i][c] + t[i] * u[i][c] for c in range(3)] for i in range(3)]
    d2 = [sum((B[i][c] - B[j][c]) ** 2 for c in range(3)) for i, j in ((0, 1), (1, 2), (2, 0))]
    return P, u, t, d2


def eliminate(P, u, d2) -> sp.Poly:
    """SymPy resultants of the distance equations in Cartesian form (no invariants)."""
    q = lambda x: sp.Rational(x.numerator, x.denominator)  # noqa: E731
    T = (t1, t2, t3)
    B = [sp.Matrix([q(P[i][c]) + T[i] * q(u[i][c]) for c in range(3)]) for i in range(3)]
    f = [((B[i] - B[j]).T * (B[i] - B[j]))[0] - q(d2[k]) for k, (i, j) in enumerate(((0, 1), (1, 2), (2, 0)))]
    return sp.Poly(sp.resultant(sp.resultant(f[0], f[2], t1), f[1], t3), t2)


def test_random_mechanisms_against_exact_elimination():
    rng = random.Random(137)
    checked = 0
    for _ in range(200):
        P, u, t, d2 = exact_problem(rng)
        Pf, uf = np.array(P, dtype=float), np.array(u, dtype=float)
        df = np.sqrt(np.array(d2, dtype=float))
        modes = find_modes(Pf[None], uf[None], df[None])
        assert modes.degenerate[0] == DEGENERATE_NONE
        ours = modes.passive[0][modes.real[0]]
        # the known pose is among the reported modes
        assert np.min(np.max(np.abs(ours - np.array(t, dtype=float)), axis=1)) < MISS_TOL
        assert np.all(modes.residual[0][modes.real[0]] < RESIDUAL_TOL * max(df.max(), 1))
        # the real modes are the real roots of the exact eliminant (real t2 gives real t1, t3 generically)
        exact = eliminate(P, u, d2)
        assert exact.degree() == 8
        roots = sorted(float(r) for r in exact.real_roots())
        distinct = sorted(set(round(r, 9) for r in roots))
        if len(distinct) != len(roots):
            continue  # a double root: a singular configuration, left to the certified classification
        assert np.allclose(sorted(ours[:, 1]), roots, rtol=MISS_TOL, atol=MISS_TOL), (sorted(ours[:, 1]), roots)
        checked += 1
    assert checked >= 190
