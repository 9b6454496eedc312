"""The preconditioning's powers of two are exact, and the same in both engines.

``engine/precondition.py`` and ``precondition`` in ``src/libppsfda/ppsfda.c`` divide a problem
by ``2^round(log2 size)`` and round its origin to ``2^(floor(log2 size) - GRID_BITS)``.  Both
engines take these exponents from the double's own exponent and mantissa (``frexp``; the IEEE
bits in C), never from a rounded logarithm, so no ``libm`` decides them:

- ``floor(log2 x)`` and the integer nearest ``log2 x`` equal their definitions (exact rationals)
  on random doubles of every exponent, and where a rounded ``log2`` is wrong: just below a power
  of two (``log2`` rounds up to the integer) and at the double nearest ``sqrt 2`` times a power
  of two (``log2`` rounds to the half-integer, and ``nearbyint`` then to the even side);
- C's ``on_grid`` and Python's give the same bits, and C's ``precondition`` the same factor as
  Python's, on those sizes;
- sizes that are not finite keep the logarithm's answer (inf, NaN), and ``TINY`` floors a zero.
"""

from __future__ import annotations

import ctypes
import math
import shutil
from fractions import Fraction

import numpy as np
import pytest

from ppsfda_fast.engine import precondition as pre
from ppsfda_fast.generated.contracts import GRID_BITS, SQRT2_ABOVE, TINY
from tests.helpers.c_harness import PRELUDE, build_harness

GCC = shutil.which("gcc")

HARNESS = (
    PRELUDE
    + r"""
/* on_grid of the 3 values x with the floor given, in place */
void powers_on_grid(double *x, double floor) { on_grid(x, floor); }

/* precondition of the lines P, u (3 x 3, rows) and sides d: its factor */
double powers_factor(const double *P, const double *u, const double *d) { return preconditioned(P, u, d).factor; }
"""
)


def _floor_log2(x: float) -> int:
    """``floor(log2 x)`` of a positive double, from exact rationals."""
    q = Fraction(x)
    k = q.numerator.bit_length() - q.denominator.bit_length()
    return k if Fraction(2) ** k <= q else k - 1


def _nearest_log2(x: float) -> int:
    """The integer nearest ``log2 x``: ``k + 1`` where ``x > sqrt(2) 2^k``, i.e. ``x^2 > 2^(2k+1)``."""
    k = _floor_log2(x)
    return k + 1 if Fraction(x) ** 2 > Fraction(2) ** (2 * k + 1) else k


def _hard_sizes() -> list[float]:
    """Just below a power of two, at it, and on both sides of sqrt(2) times it."""
    below_sqrt2 = np.nextafter(SQRT2_ABOVE, 0.0)
    out = []
    for k in (-900, -52, -3, 0, 1, 2, 10, 11, 40, 41, 500, 1000):
        p = math.ldexp(1.0, k)
        out += [float(np.nextafter(p, 0.0)), p, math.ldexp(SQRT2_ABOVE, k), math.ldexp(float(below_sqrt2), k)]
    return out


def _random_sizes(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.ldexp(rng.uniform(1.0, 2.0, n), rng.integers(-990, 1000, n))


def test_sqrt2_above_is_the_double_nearest_sqrt2_and_above_it():
    """The contract's claim: no double between sqrt 2 and SQRT2_ABOVE, which is above."""
    below = float(np.nextafter(SQRT2_ABOVE, 0.0))
    assert Fraction(SQRT2_ABOVE) ** 2 > 2 > Fraction(below) ** 2


def test_the_powers_are_their_definitions_where_a_rounded_log2_is_wrong():
    sizes = np.array(_hard_sizes())
    floor = pre._exponent(sizes)
    near = pre.nearest_power(sizes)
    assert [int(k) for k in floor] == [_floor_log2(x) for x in sizes]
    assert [math.frexp(p)[1] - 1 for p in near] == [_nearest_log2(x) for x in sizes]
    # a rounded logarithm gets some of these wrong: the exact exponents are what is tested
    rounded_floor = np.floor(np.log2(sizes)).astype(int)
    rounded_near = np.round(np.log2(sizes)).astype(int)
    assert np.any(rounded_floor != floor) and np.any(rounded_near != np.frexp(near)[1] - 1)


def test_the_powers_are_their_definitions_on_random_doubles():
    sizes = _random_sizes(np.random.default_rng(18), 3000)
    assert [int(k) for k in pre._exponent(sizes)] == [_floor_log2(x) for x in sizes]
    assert [math.frexp(p)[1] - 1 for p in pre.nearest_power(sizes)] == [_nearest_log2(x) for x in sizes]


def test_sizes_not_finite_or_zero():
    near = pre.nearest_power(np.array([np.inf, np.nan, 0.0]))
    assert near[0] == np.inf and np.isnan(near[1]) and near[2] == 2.0 ** _nearest_log2(TINY)
    with np.errstate(invalid="ignore"):  # inf 0, as before
        grid = pre.on_grid(np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]]), np.array([np.inf, np.nan]))
    assert np.isnan(grid).all()


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    if GCC is None:
        pytest.skip("gcc is not installed")
    lib = build_harness(HARNESS, tmp_path_factory.mktemp("powers"))
    lib.powers_on_grid.argtypes = [ctypes.c_void_p, ctypes.c_double]
    lib.powers_on_grid.restype = None
    lib.powers_factor.argtypes = [ctypes.c_void_p] * 3
    lib.powers_factor.restype = ctypes.c_double
    return lib


def _c_on_grid(lib, x: np.ndarray, floor: float) -> np.ndarray:
    out = np.ascontiguousarray(x, float).copy()
    lib.powers_on_grid(out.ctypes.data, floor)
    return out


def test_c_and_python_round_to_the_same_grid(lib):
    """x of a few units on the grid of each size: step 2^(floor(log2 size) - GRID_BITS)."""
    rng = np.random.default_rng(19)
    sizes = [*_hard_sizes(), *_random_sizes(rng, 500), np.inf, np.nan]
    for size in sizes:
        x = rng.uniform(-1.0, 1.0, 3) * (size if np.isfinite(size) and size < 1e300 else 1.0)
        c = _c_on_grid(lib, x, size)
        with np.errstate(invalid="ignore"):
            py = pre.on_grid(x[None, :], np.array([max(size, np.abs(x).max())]))[0]
        assert np.array_equal(c, py, equal_nan=True), (size, c, py)
        if np.isfinite(size):
            step = Fraction(2) ** (_floor_log2(max(size, float(np.abs(x).max()), TINY)) - GRID_BITS)
            assert all((Fraction(v) / step).denominator == 1 for v in c)


def test_c_and_python_divide_by_the_same_factor(lib):
    """The sides set the size (the lines lie within a unit of the origin): C's precondition and
    Python's divide by 2^(the integer nearest log2 size), exactly."""
    rng = np.random.default_rng(20)
    u = rng.standard_normal((3, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = rng.uniform(-0.5, 0.5, (3, 3))
    random = np.ldexp(rng.uniform(1.0, 2.0, 200), rng.integers(2, 490, 200))
    sizes = [x for x in (*_hard_sizes(), *random) if 4.0 <= x <= 1e150]
    assert len(sizes) > 200
    for size in sizes:
        d = np.array([size, 1.0, 1.0])
        c = lib.powers_factor(P.ctypes.data, np.ascontiguousarray(u).ctypes.data, d.ctypes.data)
        py = pre.precondition(P[None], u[None], d[None]).factor[0]
        assert c == py == 2.0 ** _nearest_log2(size), (size, c, py)
