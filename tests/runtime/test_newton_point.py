"""A zero is reported at the Newton point of the point where its test passed, accurately.

Both engines (``engine/kantorovich.py``'s ``refine``; ``refine_lanes`` in
``src/libppsfda/ppsfda.c``) take a plain Newton step from each start, then Kantorovich's test
at each Newton point until it passes with the step at the level of rounding (precise), and
report the Newton point of that point.  Checked against exact zeros (python-flint):

- from starts 1e-3 to 1e-12 off the zeros of Example 2 and of random problems, every precise
  zero is reported within ``ACCURATE`` (2e-14 relative) of the exact zero;
- near folds, complex roots within 5e-11 of the exact path's.  A one-test variant (the test at
  the start itself, the zero accepted where its Newton point was proved within twice the
  noise) reported them up to 5.7e-10 off (the noise, ``||Y|| f_error``, is far above what more
  Newton steps reach there), against 7e-12 here.
"""

from __future__ import annotations

import ctypes
import shutil

import flint
import numpy as np
import pytest

from ppsfda_fast.engine import certify, kantorovich
from ppsfda_fast.generated.contracts import DEGREE, NEWTON_STEPS
from tests.helpers.c_harness import PRELUDE, build_harness
from tests.helpers.mechanisms import ENGINES, finder
from tests.runtime.test_kantorovich import example2_zeros
from tests.runtime.test_proof_audit import exact_equations

GCC = shutil.which("gcc")
#: the reported points of precise zeros against the exact zeros, relative to max(1, |x|)
ACCURATE = 2e-14

HARNESS = (
    PRELUDE
    + r"""
/* refine_lanes from the W starts (W x 3) on the lines Q, u, sides d (unit size, exact):
 * the reported points (W x 3), ok and precise (W each); the number of tests returned */
int np_refine(const double *Q, const double *u, const double *d, const double complex *starts,
              double complex *newton, int *ok, int *precise)
{
    Problem pr = problem_of(Q, u, d, 0.0);
    Zero z[W];
    for (int l = 0; l < W; ++l) memcpy(z[l].x, starts + 3 * l, sizeof z[l].x);
    int tests = refine_lanes(&pr, z);
    for (int l = 0; l < W; ++l) {
        memcpy(newton + 3 * l, z[l].newton, sizeof z[l].newton);
        ok[l] = z[l].ok;
        precise[l] = z[l].precise;
    }
    return tests;
}
"""
)


# --- the engines behind one interface ------------------------------------------------------


class PythonNewton:
    name = "numpy"

    def refine(self, Q, u, d, starts) -> tuple[np.ndarray, np.ndarray, int]:
        k = len(starts)
        rep = np.zeros(k, dtype=int)
        r = kantorovich.refine(Q[None][rep], u[None][rep], d[None][rep], starts, np.zeros(k))
        return r.newton, r.verified & r.precise, -1


class CNewton:
    name = "c"

    def __init__(self, lib: ctypes.CDLL) -> None:
        self.lib = lib

    def refine(self, Q, u, d, starts) -> tuple[np.ndarray, np.ndarray, int]:
        newton, ok, precise = np.zeros((DEGREE, 3), complex), np.zeros(DEGREE, np.intc), np.zeros(DEGREE, np.intc)
        bufs = [np.ascontiguousarray(a, float) for a in (Q, u, d)] + [np.ascontiguousarray(starts, complex)]
        tests = self.lib.np_refine(
            *(b.ctypes.data for b in bufs), newton.ctypes.data, ok.ctypes.data, precise.ctypes.data
        )
        return newton, ok.astype(bool) & precise.astype(bool), tests


@pytest.fixture(scope="module", params=["numpy", "c"])
def engine(request, tmp_path_factory):
    if request.param == "numpy":
        return PythonNewton()
    if GCC is None:
        pytest.skip("gcc is not installed")
    lib = build_harness(HARNESS, tmp_path_factory.mktemp("newton_point"))
    p = ctypes.c_void_p
    lib.np_refine.argtypes = [p] * 7
    lib.np_refine.restype = ctypes.c_int
    return CNewton(lib)


# --- exact values ------------------------------------------------------------------------------


def _gap(newton: np.ndarray, exact: list) -> flint.arb:
    """``max_c |newton_c - exact_c|``, an upper bound in ball arithmetic."""
    gaps = [abs(flint.acb(float(z.real), float(z.imag)) - e) for z, e in zip(newton, exact)]
    top = gaps[0]
    for g in gaps[1:]:
        top = top.max(g)
    return top


def _holds(gap: flint.arb, bound: float) -> bool:
    """``gap < bound`` proved (the ball's upper end below it)."""
    return bool(gap < flint.arb(bound))


def exact_zero(Q, u, d, x0) -> list:
    """The zero of the distance equations of ``Q, u, d`` near ``x0``: Newton in 256-bit balls."""
    x = [flint.acb(float(z.real), float(z.imag)) for z in x0]
    for _ in range(12):
        x = [z.mid() for z in x]
        f, jac = exact_equations(Q, u, d, x)
        step = jac.solve(f)
        x = [x[i] - step[i, 0] for i in range(3)]
    return x


# --- refine: every accepted zero is reported accurately --------------------------------------


def _random_problem(rng):
    """Lines of unit size through a known real pose, and that pose (exact, as balls)."""
    Q = rng.uniform(-1.0, 1.0, (3, 3))
    u = rng.standard_normal((3, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    pose = rng.uniform(-0.5, 0.5, 3)
    B = Q + pose[:, None] * u
    d = np.array([np.linalg.norm(B[i] - B[j]) for i, j in ((0, 1), (1, 2), (2, 0))])
    return Q, u, d, exact_zero(Q, u, d, pose.astype(complex))


def _example2():
    """Example 2's preconditioned lines and its 8 real zeros there."""
    pre, tau = example2_zeros()
    return pre.Q[0], pre.u[0], pre.d[0], tau.astype(complex)


@pytest.mark.parametrize("offset", [1e-3, 1e-5, 1e-8, 1e-12, 0.0])
def test_refine_reports_every_accepted_zero_accurately(engine, offset):
    """Example 2's 8 real zeros (its lines preconditioned) from starts ``offset`` off: every
    zero accepted before the last test is reported within ``ACCURATE`` of the exact zero.
    Far starts are not accepted at their first test (a test taking the first Newton point
    for the zero fails here); starts on the zero are, at one test."""
    Q, u, d, tau = _example2()
    rng = np.random.default_rng(int(offset * 1e12) % 1000)
    starts = tau + offset * (rng.standard_normal((DEGREE, 3)) + 1j * rng.standard_normal((DEGREE, 3)))
    newton, accepted, tests = engine.refine(Q, u, d, starts)
    assert accepted.all()
    with flint.ctx.workprec(256):
        for k in range(DEGREE):
            zero = exact_zero(Q, u, d, tau[k])
            size = max(1.0, float(np.abs(tau[k]).max()))
            assert _holds(_gap(newton[k], zero), ACCURATE * size), (k, offset)
    if engine.name == "c" and offset <= 1e-12:
        assert tests == 1
    if engine.name == "c" and offset >= 1e-5:
        assert 1 < tests <= NEWTON_STEPS


def test_refine_on_random_problems(engine):
    """Random problems through a known pose, starts 1e-9 to 1e-4 off it: accepted zeros are
    within ``ACCURATE`` of it."""
    rng = np.random.default_rng(41)
    accepted_count = 0
    with flint.ctx.workprec(256):
        for _ in range(6):
            Q, u, d, zero = _random_problem(rng)
            x = np.array([complex(float(z.real.mid()), float(z.imag.mid())) for z in zero])
            offsets = 10.0 ** rng.uniform(-9, -4, DEGREE)
            starts = x + offsets[:, None] * rng.standard_normal((DEGREE, 3))
            newton, accepted, _ = engine.refine(Q, u, d, starts)
            for k in np.flatnonzero(accepted):
                assert _holds(_gap(newton[k], zero), ACCURATE), (k, offsets[k])
            accepted_count += int(accepted.sum())
    assert accepted_count >= 40


_H = float.fromhex
#: rows 1299 and 49 of tools/sweep.py's folds family (seed 9): the paper base (u = I), a side
#: moved off a fold; (P row by row, d)
FOLD_ROWS = [
    (
        [
            "0x0.0p+0",
            "0x1.83a885122e775p+9",
            "0x0.0p+0",
            "0x0.0p+0",
            "0x0.0p+0",
            "0x1.12030ccb9c78dp+10",
            "0x1.784a37c824e35p+10",
            "0x0.0p+0",
            "0x0.0p+0",
        ],
        ["0x1.12030ccb998c7p+10", "0x1.ff9c5dcc251bfp+10", "0x1.a77cfcff03f73p+10"],
    ),
    (
        [
            "0x0.0p+0",
            "0x1.1b1b0e010e1e1p+2",
            "0x0.0p+0",
            "0x0.0p+0",
            "0x0.0p+0",
            "0x1.7f81c27d72428p+2",
            "0x1.2b62b12b88a3cp+2",
            "0x0.0p+0",
            "0x0.0p+0",
        ],
        ["0x1.7f81c27d708c1p+2", "0x1.1cab15bde5166p+3", "0x1.9c26b2d50c46dp+2"],
    ),
]


@pytest.mark.parametrize("row", range(len(FOLD_ROWS)))
@pytest.mark.parametrize("engine", ENGINES)
def test_complex_roots_near_folds_are_accurate(engine, row):
    """Near a fold, the complex roots reported are within 5e-11 (relative to the row's largest
    root) of the exact path's (python-flint), as the real modes, which are polished, are."""
    P = np.array([_H(v) for v in FOLD_ROWS[row][0]]).reshape(3, 3)
    d = np.array([_H(v) for v in FOLD_ROWS[row][1]])
    u = np.eye(3)
    exact = certify.certify_problem(P, u, d).roots
    modes = finder(engine)(P[None], u[None], d[None], True)
    assert not modes.undecided[0] and np.isfinite(exact).all()
    roots = modes.roots[0][~modes.real[0]]
    assert len(roots) >= 2
    scale = max(1.0, float(np.abs(exact).max()))
    assert np.abs(roots[:, None] - exact[None, :]).min(axis=1).max() <= 5e-11 * scale
