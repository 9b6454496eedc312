"""The generated distance equations (``generated/distance_equations``) against exact rationals.

At float points ``x`` (complex) of float lines ``Q, u, d``, python-flint's ``fmpq`` gives the
exact side vectors, ``f(x)`` and ``J(x)``; each emitted bound must hold entry by entry:
``|fl(f_k) - f_k(x)| <= f_error_k`` and ``sum_c |fl(J_kc) - J_kc(x)| <= jac_error_k``
(``|z|`` taken as ``|Re z| + |Im z|``, which is larger).  With ``q_error > 0`` the exact
values are those of lines moved by up to ``q_error`` a coordinate (the problem as given,
before its preconditioning was rounded).  The inputs are random, far from the origin,
of mixed scales, and far out on the lines (large ``|x|``): a bound that drops a term
(the ``|x|`` of ``span``, the ``q_error`` term, the rounding constant) fails on them.
"""

from __future__ import annotations

from fractions import Fraction

import flint
import numpy as np
import pytest

from ppsfda_fast.engine import kantorovich
from ppsfda_fast.engine.equations import distance_equations, flat, lines, side_vectors
from ppsfda_fast.generated import distance_equations as generated
from ppsfda_fast.generated.contracts import SIDES


def q(v: float) -> flint.fmpq:
    f = Fraction(float(v))
    return flint.fmpq(f.numerator, f.denominator)


def _unit(rng: np.random.Generator, n: int) -> np.ndarray:
    u = rng.normal(size=(n, 3, 3))
    return u / np.linalg.norm(u, axis=-1, keepdims=True)


def cases(kind: str, n: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``Q, u`` (n, 3, 3), ``d`` (n, 3), ``x`` (n, 3) complex."""
    rng = np.random.default_rng(["random", "far", "mixed", "long"].index(kind))
    u = _unit(rng, n)
    x = rng.normal(size=(n, 3)) + 1j * rng.normal(size=(n, 3)) * rng.choice([0.0, 1e-3, 1.0], size=(n, 1))
    Q = rng.normal(size=(n, 3, 3))
    d = rng.uniform(0.5, 2.0, size=(n, 3))
    if kind == "far":  # the lines far from the origin, short sides: span >> |f|, |J|
        Q = Q * 1e-2 + rng.normal(size=(n, 1, 3)) * 1e5
        d = d * 1e-2
    elif kind == "mixed":  # coordinates from 1e-6 to 1e4
        Q = Q * 10.0 ** rng.integers(-6, 5, size=(n, 3, 3))
        d = d * 10.0 ** rng.integers(-3, 4, size=(n, 1))
    elif kind == "long":  # far out on the lines: |x| >> |Q|
        x = x * 1e4
    return Q, u, d, x


def exact(Q: np.ndarray, u: np.ndarray, d: np.ndarray, x: np.ndarray, move: np.ndarray):
    """Exact ``f`` (3 pairs re, im) and ``J`` (3 x 3 pairs) of one point, lines ``Q + move``."""
    Qe = [[q(Q[i, c]) + q(move[i, c]) for c in range(3)] for i in range(3)]
    ue = [[q(u[i, c]) for c in range(3)] for i in range(3)]
    xr, xi = [q(v.real) for v in x], [q(v.imag) for v in x]
    f, jac = [], [[(flint.fmpq(0), flint.fmpq(0))] * 3 for _ in range(3)]
    for k, (i, j) in enumerate(SIDES):
        sr = [Qe[i][c] + xr[i] * ue[i][c] - Qe[j][c] - xr[j] * ue[j][c] for c in range(3)]
        si = [xi[i] * ue[i][c] - xi[j] * ue[j][c] for c in range(3)]
        dk = q(d[k])
        f.append((sum(a * a - b * b for a, b in zip(sr, si)) - dk * dk, sum(2 * a * b for a, b in zip(sr, si))))
        for limb, sign in ((i, 2), (j, -2)):
            jac[k][limb] = (
                sign * sum(a * w for a, w in zip(sr, ue[limb])),
                sign * sum(b * w for b, w in zip(si, ue[limb])),
            )
    return f, jac


def gap(computed: complex, value: tuple[flint.fmpq, flint.fmpq]) -> flint.fmpq:
    """``|Re| + |Im|`` of ``computed - value``, exactly."""
    return abs(q(computed.real) - value[0]) + abs(q(computed.imag) - value[1])


def emitted(Q, u, d, x, q_error):
    """The computed ``f``, ``J`` and the emitted bounds (per entry) of the engines."""
    diff = side_vectors(Q, u, d, x)
    f, jac = distance_equations(Q, u, d, x, diff)
    named, abs_t = lines(Q, u, d), [kantorovich.upper(x[..., i]) for i in range(3)]
    f_error = np.moveaxis(generated.f_error(*flat(kantorovich.upper(diff)), *abs_t, q_error, **named), 0, -1)
    jac_error = np.moveaxis(generated.jac_error(*abs_t, q_error, **named), 0, -1)
    return f, jac, f_error, jac_error


def worst_ratios(kind: str, q_scale: float) -> tuple[float, float]:
    """The largest error / bound of ``f`` and ``J`` over the cases (must be <= 1)."""
    Q, u, d, x = cases(kind)
    rng = np.random.default_rng(11)
    size = np.abs(Q).max(axis=(1, 2)) + 1.0
    q_error = q_scale * size
    f, jac, f_error, jac_error = emitted(Q, u, d, x, q_error)
    worst_f = worst_j = 0.0
    for n in range(len(Q)):
        move = q_error[n] * rng.choice([-1.0, 1.0], size=(3, 3))  # exact: a float times +-1
        fe, je = exact(Q[n], u[n], d[n], x[n], move)
        for k in range(3):
            worst_f = max(worst_f, float(gap(complex(f[n, k]), fe[k]) / q(f_error[n, k])))
            row = sum((gap(complex(jac[n, k, c]), je[k][c]) for c in range(3)), flint.fmpq(0))
            worst_j = max(worst_j, float(row / q(jac_error[n, k])))
    return worst_f, worst_j


@pytest.mark.parametrize("kind", ["random", "far", "mixed", "long"])
@pytest.mark.parametrize("q_scale", [0.0, 1e-12])
def test_emitted_bounds_hold_against_exact_rationals(kind, q_scale):
    worst_f, worst_j = worst_ratios(kind, q_scale)
    assert worst_f <= 1.0 and worst_j <= 1.0, (worst_f, worst_j)


def test_the_bounds_are_not_vacuous():
    """The rounding terms are within a factor 100 of the errors seen (a test of a bound 1e6
    times too large would pass anything), and the q_error term is nearly reached."""
    assert max(worst_ratios("long", 0.0)) > 1e-2
    assert worst_ratios("random", 1e-9)[0] > 0.1


def test_the_engines_take_the_largest_entry():
    Q, u, d, x = cases("random", 8)
    q_error = np.full(8, 1e-15)
    f, jac, f_error, jac_error = emitted(Q, u, d, x, q_error)
    f2, jac2, fe_max, je_max = kantorovich.equations_at(Q, u, d, x, q_error)
    assert np.array_equal(f, f2) and np.array_equal(jac, jac2)
    assert np.array_equal(f_error.max(axis=-1), fe_max) and np.array_equal(jac_error.max(axis=-1), je_max)
