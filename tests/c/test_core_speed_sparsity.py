"""The Jacobian's cyclic sparsity, which the C core's inverses take (``src/libppsfda/ppsfda.c``:
``inverse_c`` in Kantorovich's test and Newton's steps, ``adjugate_r`` in ``polish``): row ``k``
of ``J = df/dt`` is zero at column ``k + 2 (mod 3)``, exactly, so each cofactor is one product.

- the pattern holds: the generated Jacobian (NumPy and C) writes those entries as exact zeros,
  and the side order of the contracts is the one the pattern is derived from;
- on such matrices with finite entries, ``inverse_c`` (9 products) and ``adjugate_r`` give the
  bits of the dense inverses they replace (``DENSE_INVERSES``: the library's at 7746e0a; a
  zero's sign aside), and they are inverses (a swapped index fails both checks);
- ``polish``'s Newton steps through ``adjugate_r`` converge: from travels 1e-7 off a real
  pose they reach it to rounding (a wrong cofactor or a transposed J makes its steps fail and
  polish keep them off: it takes a step only where it helps);
- with an infinite or NaN part in an entry, or a zero determinant, both refuse the matrix
  (the claim of ``inverse_c``'s comment: the verdict is the same, not the bits).
"""

from __future__ import annotations

import ctypes
import shutil

import numpy as np
import pytest

from ppsfda_fast.generated import contracts
from ppsfda_fast.generated import distance_equations as generated
from tests.helpers.c_harness import DENSE_INVERSES, PRELUDE, build_harness

GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc is not installed")

#: the flat indices (row by row) of the entries the pattern says are zero: (k, k + 2 mod 3)
ZEROS = [3 * k + (k + 2) % 3 for k in range(3)]
#: the others: a_k = J[k][k] and b_k = J[k][k + 1]
ENTRIES = [k for k in range(9) if k not in ZEROS]

HARNESS = (
    PRELUDE
    + DENSE_INVERSES
    + r"""
/* inverse_c and dense_inverse of the 3 x 3 jac into fast and dense; their verdicts in ok[0], ok[1] */
void speed_inverses(const double complex *jac, double complex *fast, double complex *dense, int *ok)
{
    double complex J[3][3], Y[3][3], D[3][3];
    memcpy(J, jac, sizeof J);
    ok[0] = inverse_c(J, Y);
    ok[1] = dense_inverse(J, D);
    memcpy(fast, Y, sizeof Y);
    memcpy(dense, D, sizeof D);
}

/* adjugate_r and dense_adjugate_r of the real 3 x 3 jac; the determinants in det[0], det[1] */
void speed_adjugates(const double *jac, double *fast, double *dense, double *det)
{
    double J[3][3], A[3][3], D[3][3];
    memcpy(J, jac, sizeof J);
    det[0] = adjugate_r(J, A);
    det[1] = dense_adjugate_r(J, D);
    memcpy(fast, A, sizeof A);
    memcpy(dense, D, sizeof D);
}

/* polish on the user's lines P, u, sides d from the W real travels t (3 x W, by coordinate):
 * t polished in place, each lane's side error after it in residual */
void speed_polish(const double *P, const double *u, const double *d, double *t, double *residual)
{
    Problem pr;
    int real[W];
    memset(&pr, 0, sizeof pr);
    memcpy(pr.P, P, sizeof pr.P);
    memcpy(pr.u, u, sizeof pr.u);
    memcpy(pr.d, d, sizeof pr.d);
    for (int l = 0; l < W; ++l) real[l] = 1;
    polish(&pr, (double (*)[W])t, real, residual);
}

/* the computed Jacobian at complex travels t on the lines Q, u, sides d (distances_v) */
void speed_jacobian(const double *Q, const double *u, const double *d, const double complex *t, double complex *jac)
{
    Problem pr = problem_of(Q, u, d, 0.0);
    double v[PPSFDA_DISTANCE_COUNT];
    double complex f[3], J[3][3], diff[3][3];
    lines_of(v, pr.Q, pr.u, pr.dq);
    distances_v(v, t, f, J, diff);
    memcpy(jac, J, sizeof J);
}
"""
)


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    lib = build_harness(HARNESS, tmp_path_factory.mktemp("speed_sparsity"))
    p = ctypes.c_void_p
    for name, args in {
        "speed_inverses": [p] * 4,
        "speed_adjugates": [p] * 4,
        "speed_jacobian": [p] * 5,
        "speed_polish": [p] * 5,
    }.items():
        getattr(lib, name).argtypes = args
        getattr(lib, name).restype = None
    return lib


def _ptr(a: np.ndarray) -> int:
    return a.ctypes.data


def _lines(rng):
    Q = rng.standard_normal((3, 3))
    u = rng.standard_normal((3, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return Q, u, rng.uniform(0.5, 2.0, 3)


def _inverses(lib, jac: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[int]]:
    fast, dense, ok = np.zeros((3, 3), complex), np.zeros((3, 3), complex), np.zeros(2, np.intc)
    lib.speed_inverses(_ptr(np.ascontiguousarray(jac, complex)), _ptr(fast), _ptr(dense), _ptr(ok))
    return fast, dense, ok.tolist()


def _cyclic(rng, scale: float = 1.0) -> np.ndarray:
    jac = scale * (rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3)))
    jac.flat[ZEROS] = 0
    return np.ascontiguousarray(jac)


def test_the_side_order_is_the_cyclic_one():
    """Side k joins limbs k and k + 1: f_k does not depend on t_(k+2), the pattern's source."""
    assert contracts.SIDES == ((0, 1), (1, 2), (2, 0))


def test_the_generated_jacobian_has_exact_zeros_where_the_pattern_says(lib):
    rng = np.random.default_rng(18)
    names = [f"{a}{i}{c}" for a in "qu" for i in (1, 2, 3) for c in (1, 2, 3)]
    for _ in range(20):
        Q, u, d = _lines(rng)
        t = rng.standard_normal(3) + 1j * rng.standard_normal(3)
        jac = np.zeros((3, 3), complex)
        lib.speed_jacobian(*map(_ptr, (Q, u, d, np.ascontiguousarray(t))), _ptr(jac))
        assert all(jac.flat[k] == 0 for k in ZEROS)
        assert all(jac.flat[k] != 0 for k in ENTRIES)
        named = dict(zip(names, [*Q.ravel(), *u.ravel()], strict=True)) | {"d1": d[0], "d2": d[1], "d3": d[2]}
        sides = generated.side_vectors(*t, **named)
        flat = generated.jacobian(*sides, **named)
        assert all(flat[k] == 0 for k in ZEROS)


def test_the_nine_product_inverse_is_the_dense_adjugate_bit_for_bit(lib):
    rng = np.random.default_rng(7)
    for case in range(300):
        jac = _cyclic(rng, 10.0 ** rng.uniform(-3, 3))
        if case % 10 == 0:  # a real Jacobian (the real modes)
            jac = np.ascontiguousarray(jac.real.astype(complex))
        if case % 10 == 1:  # an entry of the pattern zero, or a part of it (+0 and -0)
            jac.flat[ENTRIES[case // 10 % 6]] = 0
            jac.flat[ENTRIES[(case // 10 + 1) % 6]] = complex(jac.flat[ENTRIES[(case // 10 + 1) % 6]].real, -0.0)
        fast, dense, ok = _inverses(lib, jac)
        assert ok == [1, 1]
        assert np.array_equal(fast, dense)  # the same values (a zero's sign aside)
        assert np.allclose(fast @ jac, np.eye(3), atol=1e-12 * np.linalg.cond(jac))


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan, complex(0, np.inf), complex(1, np.nan)], ids=str)
def test_an_entry_not_finite_is_refused_by_both(lib, bad):
    """The dense adjugate has NaNs (inf 0) where the 9 products may be finite: the bits differ,
    but det J is not finite in both, so both refuse J (and Y is not used)."""
    rng = np.random.default_rng(3)
    for k in ENTRIES:
        jac = _cyclic(rng)
        jac.flat[k] = bad
        assert _inverses(lib, jac)[2] == [0, 0]


def test_a_singular_cyclic_jacobian_is_refused_by_both(lib):
    for entries in ([1, 1, 1, 1, -1, 1], [0, 1, 1, 0, 1, 0], [0, 0, 0, 0, 0, 0]):
        jac = np.zeros((3, 3), complex)  # det = a0 a1 a2 + b0 b1 b2 = 0
        jac.flat[[0, 1, 4, 5, 6, 8]] = entries
        assert _inverses(lib, jac)[2] == [0, 0]


def test_the_real_adjugate_is_the_dense_one_bit_for_bit(lib):
    """polish's real inverse: adjugate_r against the rows' cross products it replaced."""
    rng = np.random.default_rng(11)
    for case in range(300):
        jac = rng.standard_normal((3, 3)) * 10.0 ** rng.uniform(-3, 3)
        jac.flat[ZEROS] = 0
        if case % 10 == 1:
            jac.flat[ENTRIES[case // 10 % 6]] = 0
        jac = np.ascontiguousarray(jac)
        fast, dense, det = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(2)
        lib.speed_adjugates(*map(_ptr, (jac, fast, dense, det)))
        assert np.array_equal(fast, dense) and det[0] == det[1]
        scale = np.abs(jac).max() ** 3
        assert np.allclose(fast @ jac, det[0] * np.eye(3), rtol=0, atol=1e-13 * scale)


def test_polish_reaches_a_real_pose_from_near_it(lib):
    """Sides made from a real pose t* on random lines (d_k = |B_i - B_j| at t*), polish started
    1e-7 off it in each lane: the side error after it is at rounding and t is t* to 1e-12."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        P, u, _ = _lines(rng)
        pose = rng.uniform(-1.0, 1.0, 3)
        B = P + pose[:, None] * u
        d = np.array([np.linalg.norm(B[i] - B[j]) for i, j in contracts.SIDES])
        t = np.ascontiguousarray(pose[:, None] + 1e-7 * rng.standard_normal((3, contracts.DEGREE)))
        residual = np.zeros(contracts.DEGREE)
        lib.speed_polish(*map(_ptr, (P, np.ascontiguousarray(u), d, t, residual)))
        assert np.all(residual <= 1e-14), residual
        assert np.allclose(t, pose[:, None], rtol=0, atol=1e-12)
