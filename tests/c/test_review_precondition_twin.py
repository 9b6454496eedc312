"""Review (rev4): the two engines' preconditionings are not the same bits.

``engine/precondition.py`` said "the same arithmetic runs in ``src/libppsfda/ppsfda.c``
(``precondition``)"; the powers of two are the same bits (``tests/c/test_precondition_powers.py``),
and its docstring now says where the rest differs.  The origin ``v`` is not the same bits: NumPy solves ``(3 I - sum u_i u_i^T + lam I) v = rhs`` by
``np.linalg.solve`` (LU, pivoting) with ``rhs = sum (I - u_i u_i^T) P_i + lam mean(P)``; C by
the adjugate over the determinant with ``rhs = sum (P_i - u_i (u_i . P_i) + lam P_i / 3)``.
Both are then rounded to the grid ``2^(floor(log2 size) - GRID_BITS)`` (``on_grid``), which
hides the difference except where ``v`` lies near a grid tie or is ill-conditioned:

- three lines concurrent at a point halfway between grid points (``v`` exact there; each
  engine's rounding of it decides the side): the origins differ by one grid step;
- nearly parallel axes (``tools/sweep.py``'s near-parallel family, seed 7, 250 rows, row 30):
  ``v`` is ill-conditioned along the common axis, and the shifts differ by 1.5e-6 (sides
  about 1; up to 1.4e-3 of the factor in the 121 of those 250 rows that differ, and 106 of
  250 mirror rows differ too).

Then ``Q``, the shifts and ``q_error`` differ in their bits (the factor did not in those
rows).  Both origins are valid (any origin serves, the proof is about the user's problem),
and no status or root disagreement came of it in the rows tried; the twins are not bitwise
twins there.  The control (a general row) agrees.
"""

from __future__ import annotations

import ctypes
import shutil

import numpy as np
import pytest

from ppsfda_fast.engine import precondition as pre
from ppsfda_fast.engine.float_path import coordinate_error
from tests.helpers.c_harness import PRELUDE, build_harness

GCC = shutil.which("gcc")
_H = float.fromhex

HARNESS = (
    PRELUDE
    + r"""
/* precondition of the lines P, u and sides d: Q (9), dq (3), shift (3), factor, qerr into out */
void twin_precondition(const double *P, const double *u, const double *d, double *out)
{
    Problem pr = preconditioned(P, u, d);
    memcpy(out, pr.Q, sizeof pr.Q);
    memcpy(out + 9, pr.dq, sizeof pr.dq);
    memcpy(out + 12, pr.shift, sizeof pr.shift);
    out[15] = pr.factor;
    out[16] = pr.qerr;
}
"""
)

#: three lines through (1.5, 3.5, -5.5) 2^-30 (halfway between grid points of a unit problem)
TIE = (
    ["-0x1.8000000000000p-30", "0x1.c000000000000p-29", "-0x1.6000000000000p-28"] * 3,
    [
        "0x1.8862275a49c72p-2",
        "-0x1.7396cf454825fp-2",
        "0x1.b2e4fbf1412e7p-1",
        "-0x1.bf203d99821e8p-1",
        "0x1.929334b6191f2p-4",
        "0x1.e8a193a6be2c0p-2",
        "-0x1.d7df9f4e0e68ep-3",
        "0x1.e8349eb4770f9p-1",
        "0x1.8da631d1ed4b7p-3",
    ],
    ["0x1.0000000000000p+0", "0x1.999999999999ap-1", "0x1.8000000000000p-1"],
)

#: tools/sweep.py near-parallel, seed 7, 250 rows, row 30
NEAR_PARALLEL = (
    [
        "0x1.a299d9caf2cb4p-2",
        "0x1.969391c495218p-3",
        "0x1.382c8ec24a9d9p-2",
        "-0x1.ce68744ca529ap-3",
        "0x1.33bdcef189749p-2",
        "-0x1.a13edcdb2c0aep-2",
        "0x1.c7064650645d8p-2",
        "0x1.5c80665f71002p-4",
        "-0x1.a4740df1db510p-9",
    ],
    [
        "-0x1.c2b65bb540dc0p-4",
        "-0x1.02e2a5e959dd0p-1",
        "0x1.b61e793c520fbp-1",
        "-0x1.c2b6793afd34bp-4",
        "-0x1.02e2a6725a2fep-1",
        "0x1.b61e7871e1d7ap-1",
        "-0x1.c2b6654faa63ap-4",
        "-0x1.02e2a77bfecdep-1",
        "0x1.b61e7826e164fp-1",
    ],
    ["0x1.26aaa538f23b5p+0", "0x1.6f9b53c917a70p-1", "0x1.ba6f34c8cd84dp-1"],
)


def _general_row() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(44)
    u = rng.standard_normal((3, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return rng.uniform(-3.0, 3.0, (3, 3)), u, np.array([2.0, 2.5, 3.0])


def _row(case) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    P, u, d = (np.array([_H(v) for v in vals]) for vals in case)
    return P.reshape(3, 3), u.reshape(3, 3), d


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    if GCC is None:
        pytest.skip("gcc is not installed")
    lib = build_harness(HARNESS, tmp_path_factory.mktemp("twin_precondition"))
    lib.twin_precondition.argtypes = [ctypes.c_void_p] * 4
    lib.twin_precondition.restype = None
    return lib


def _both(lib, P, u, d) -> tuple[np.ndarray, np.ndarray]:
    """C's and NumPy's Q, d, shift, factor and q_error of one row, side by side."""
    out = np.zeros(17)
    bufs = [np.ascontiguousarray(a, float) for a in (P, u, d)]
    lib.twin_precondition(*(b.ctypes.data for b in bufs), out.ctypes.data)
    p = pre.precondition(P[None], u[None], d[None])
    py = np.concatenate([p.Q[0].ravel(), p.d[0], p.shift[0], p.factor, coordinate_error(p, np.array([0]))])
    return out, py


def test_a_general_row_is_the_same_bits(lib):
    c, py = _both(lib, *_general_row())
    assert np.array_equal(c, py)


@pytest.mark.xfail(
    strict=True,
    reason="review rev4: the origin v is solved by different arithmetic in the engines "
    "(np.linalg.solve vs the adjugate), so at a grid tie or for nearly parallel axes C's and "
    "NumPy's Q, shifts and q_error differ in their bits",
)
@pytest.mark.parametrize("case", [TIE, NEAR_PARALLEL], ids=["grid-tie", "near-parallel"])
def test_hard_rows_are_the_same_bits(lib, case):
    c, py = _both(lib, *_row(case))
    assert np.array_equal(c, py), {"C shift": c[12:15].tolist(), "NumPy shift": py[12:15].tolist()}
