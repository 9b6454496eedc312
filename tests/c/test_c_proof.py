"""The C library's proof (``src/libppsfda/ppsfda.c``: ``kantorovich_bound``, ``equation_errors_v``,
``classify``, ``same``, ``disjoint``, ``distinct_all``, ``collect``) on the cases of
``tests/runtime/test_proof_audit.py``, each a case a planted bug in the proof gets wrong.

Those functions are ``static``: a small harness ``#include``s ``ppsfda.c`` and exports a
thin entry for each, built as a shared library with setup.py's flags and called through
ctypes (complex arrays are passed as NumPy complex128 buffers: C99's ``double complex``).
"""

from __future__ import annotations

import ctypes
import shutil

import flint
import numpy as np
import pytest

from tests.helpers.c_harness import DENSE_INVERSES, PRELUDE, build_harness
from tests.runtime import test_proof_audit as audit

GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc is not installed")
DEGREE = audit.DEGREE

HARNESS = (
    PRELUDE
    + DENSE_INVERSES
    + r"""

/* out: ok, r_exist, r_unique, norm_y, delta, K, beta, h */
static void fill(const Zero *z, const Bound *b, double *out)
{
    double v[8] = {z->ok, z->r_exist, z->r_unique, b->norm_y, b->delta, b->K, b->beta, b->h};
    memcpy(out, v, sizeof v);
}

int proof_bound(const double complex *x, const double complex *f, const double complex *jac, double ferr,
                double jerr, double *out, double complex *y)
{
    Zero z;
    double complex J[3][3], Y[3][3];
    memcpy(z.x, x, sizeof z.x);
    memcpy(J, jac, sizeof J);
    if (!dense_inverse(J, Y)) return 0;  /* the audit's J are dense: kantorovich_bound takes any Y */
    Bound b;
    kantorovich_bound(z.x, f, J, Y, ferr, jerr, &b, &z.ok, &z.r_exist, &z.r_unique);
    fill(&z, &b, out);
    memcpy(y, Y, sizeof Y);
    return 1;
}

/* kantorovich_bound with the given Y, any: the bound takes no inverse for granted */
int proof_bound_y(const double complex *x, const double complex *f, const double complex *jac,
                  const double complex *y, double *out)
{
    Zero z;
    double complex J[3][3], Y[3][3];
    memcpy(z.x, x, sizeof z.x);
    memcpy(J, jac, sizeof J);
    memcpy(Y, y, sizeof Y);
    Bound b;
    kantorovich_bound(z.x, f, J, Y, 0.0, 0.0, &b, &z.ok, &z.r_exist, &z.r_unique);
    fill(&z, &b, out);
    return 1;
}

int proof_verify(const double *Q, const double *u, const double *d, double qerr, const double complex *x,
                 double *out, double complex *y, double complex *jac)
{
    Problem pr = problem_of(Q, u, d, qerr);
    Zero z;
    memcpy(z.x, x, sizeof z.x);
    double complex f[3], J[3][3], diff[3][3], Y[3][3];
    double v[PPSFDA_DISTANCE_COUNT];
    lines_of(v, pr.Q, pr.u, pr.dq);
    distances_v(v, z.x, f, J, diff);
    if (!inverse_c(J, Y)) return 0;
    double ferr, jerr;
    equation_errors_v(v, pr.qerr, z.x, diff, &ferr, &jerr);
    Bound b;
    kantorovich_bound(z.x, f, J, Y, ferr, jerr, &b, &z.ok, &z.r_exist, &z.r_unique);
    fill(&z, &b, out);
    memcpy(y, Y, sizeof Y);
    memcpy(jac, J, sizeof J);
    return 1;
}

static Zero zero_at(const double complex *x, double r_exist, double r_unique)
{
    Zero z;
    memset(&z, 0, sizeof z);
    memcpy(z.x, x, sizeof z.x);
    z.r_exist = r_exist;
    z.r_unique = r_unique;
    z.ok = 1;
    return z;
}

int proof_classify(const double complex *x, double r_exist, double r_unique)
{
    Zero z = zero_at(x, r_exist, r_unique);
    return classify(&z);
}

int proof_same(const double complex *x, double r_exist, const double complex *y, double r_unique)
{
    Zero a = zero_at(x, r_exist, 0.0), b = zero_at(y, 0.0, r_unique);
    return same(&a, &b);
}

int proof_disjoint(const double complex *x, double r_x, const double complex *y, double r_y)
{
    Zero a = zero_at(x, r_x, 0.0), b = zero_at(y, r_y, 0.0);
    return disjoint(&a, &b);
}

int proof_distinct(int n, const double complex *x, const double *r_exist)
{
    Zero z[PPSFDA_BRANCH_STARTS];
    for (int k = 0; k < n; ++k) z[k] = zero_at(x + 3 * k, r_exist[k], 0.0);
    return distinct_all(z, n);
}

/* 1 and the kept candidates' indices in kept, or 0 */
int proof_collect(int n, const double complex *x, const int *ok, const double *r_exist, const double *r_unique,
                  int *kept)
{
    Zero cand[PPSFDA_BRANCH_STARTS], out[PPSFDA_DEGREE];
    for (int k = 0; k < n; ++k) {
        cand[k] = zero_at(x + 3 * k, r_exist[k], r_unique[k]);
        cand[k].ok = ok[k];
        cand[k].start[0] = k;
    }
    if (!collect(cand, n, out)) return 0;
    for (int k = 0; k < PPSFDA_DEGREE; ++k) kept[k] = (int)creal(out[k].start[0]);
    return 1;
}
"""
)


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> ctypes.CDLL:
    """The harness, built with setup.py's flags (the extension's arithmetic)."""
    lib = build_harness(HARNESS, tmp_path_factory.mktemp("proof"))
    p, dbl, i = ctypes.c_void_p, ctypes.c_double, ctypes.c_int
    signatures = {
        "proof_bound": [p, p, p, dbl, dbl, p, p],
        "proof_bound_y": [p, p, p, p, p],
        "proof_verify": [p, p, p, dbl, p, p, p, p],
        "proof_classify": [p, dbl, dbl],
        "proof_same": [p, dbl, p, dbl],
        "proof_disjoint": [p, dbl, p, dbl],
        "proof_distinct": [i, p, p],
        "proof_collect": [i, p, p, p, p, p],
    }
    for name, args in signatures.items():
        getattr(lib, name).argtypes = args
        getattr(lib, name).restype = i
    return lib


def _buf(a, dtype=complex) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=dtype)


def _ptr(a: np.ndarray) -> int:
    return a.ctypes.data


class CProof:
    """The C library's proof behind :class:`tests.runtime.test_proof_audit.PythonProof`'s interface."""

    name = "c"

    def __init__(self, lib: ctypes.CDLL):
        self.lib = lib

    @staticmethod
    def _result(out: np.ndarray, y: np.ndarray) -> dict:
        names = ("verified", "r_exist", "r_unique", "norm_y", "delta", "K", "beta", "h")
        result = dict(zip(names, out.tolist(), strict=True))
        result["verified"] = bool(result["verified"])
        result["Y"] = y
        return result

    def bound(self, x, f, jac, f_error=0.0, jac_error=0.0) -> dict:
        bufs = [_buf(x), _buf(f), _buf(jac)]
        out, y = np.zeros(8), np.zeros((3, 3), complex)
        assert self.lib.proof_bound(*map(_ptr, bufs), f_error, jac_error, _ptr(out), _ptr(y))
        return self._result(out, y)

    def verify(self, Q, u, d, x, q_error=0.0) -> dict:
        bufs = [_buf(Q, float), _buf(u, float), _buf(d, float)]
        xb = _buf(x)
        out, y, jac = np.zeros(8), np.zeros((3, 3), complex), np.zeros((3, 3), complex)
        assert self.lib.proof_verify(*map(_ptr, bufs), q_error, _ptr(xb), _ptr(out), _ptr(y), _ptr(jac))
        result = self._result(out, y)
        result["jac"] = jac
        return result

    def classify(self, x, r_exist, r_unique) -> tuple[bool, bool]:
        verdict = self.lib.proof_classify(_ptr(_buf(x)), float(r_exist), float(r_unique))
        return verdict == 1, verdict >= 0

    def distinct(self, x, r_exist) -> bool:
        xb, rb = _buf(x), _buf(r_exist, float)
        return bool(self.lib.proof_distinct(len(xb), _ptr(xb), _ptr(rb)))

    def same(self, x, r_exist, y, r_unique) -> bool:
        xb, yb = _buf(x), _buf(y)
        return bool(self.lib.proof_same(_ptr(xb), float(r_exist), _ptr(yb), float(r_unique)))

    def disjoint(self, x, r_x, y, r_y) -> bool:
        xb, yb = _buf(x), _buf(y)
        return bool(self.lib.proof_disjoint(_ptr(xb), float(r_x), _ptr(yb), float(r_y)))

    def collect(self, x, ok, r_exist, r_unique) -> list[int] | None:
        bufs = [_buf(x), _buf(ok, np.intc), _buf(r_exist, float), _buf(r_unique, float)]
        kept = np.zeros(DEGREE, np.intc)
        if not self.lib.proof_collect(len(bufs[0]), *map(_ptr, bufs), _ptr(kept)):
            return None
        return sorted(kept.tolist())


@pytest.fixture(scope="module")
def engine(library) -> CProof:
    return CProof(library)


def test_h_just_above_one_half_is_not_verified(engine):
    audit.check_h_edge(engine)


def test_the_existence_ball_holds_the_zero(engine):
    audit.check_existence_ball(engine)


def test_two_starts_at_one_zero_are_one_zero(engine):
    audit.check_one_zero_is_not_two(engine)


def test_a_complex_zero_near_the_axis_is_not_real(engine):
    audit.check_complex_pair(engine)


def test_every_branch_keeps_no_zero_twice(engine):
    audit.check_collect(engine)


def test_every_bound_is_rounded_up(engine):
    audit.check_bounds_dominate(engine)


def test_the_computed_jacobian_rounding_is_in_the_bound(engine):
    audit.check_jacobian_rounding(engine)


def test_ball_comparisons_are_rounded_the_safe_way(engine):
    audit.check_comparisons_at_the_edge(engine)


def test_the_harness_is_the_python_proof(engine):
    """On the same cases the C verifier and the NumPy one agree to rounding: the harness calls
    what it means to call."""
    python = audit.PythonProof()
    for case in (audit.quadratic((1 - 1e-6) / 16), audit.quadratic((1 - 1e-6) / 16, 0.1)):
        a, b = python.bound(*case), engine.bound(*case)
        assert a["verified"] == b["verified"]
        for name in ("r_exist", "r_unique", "K", "beta", "h"):
            assert a[name] == pytest.approx(b[name], rel=1e-12)
    Q, u, d, x = audit.far_problem(0)
    a, b = python.verify(Q, u, d, x), engine.verify(Q, u, d, x)
    assert np.allclose(a["jac"], b["jac"], rtol=1e-12) and a["delta"] == pytest.approx(b["delta"], rel=1e-6)


def test_the_bound_holds_for_a_y_that_is_not_the_inverse(library):
    """The proof does not rely on Y being J's inverse (inverse_c's comment): with Y a computed
    inverse times I + E, E of 1e-6 to 1e-3, every bound still dominates the exact value of
    what it bounds (delta >= ||I - Y J|| among them), and on these well-conditioned J the
    test still passes."""
    rng = np.random.default_rng(29)
    engine, passed = CProof(library), 0
    with flint.ctx.workprec(256):
        for case in range(40):
            jac = np.eye(3) + 0.2 * (rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3)))
            noise = rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3))
            y = _buf(np.linalg.inv(jac) @ (np.eye(3) + 10.0 ** (-6 + case % 4) * noise))
            f = (rng.standard_normal(3) + 1j * rng.standard_normal(3)) * 0.0005
            x = rng.standard_normal(3) + 1j * rng.standard_normal(3)
            out = np.zeros(8)
            library.proof_bound_y(*map(_ptr, (_buf(x), _buf(f), _buf(jac), y, out)))
            b = CProof._result(out, y)
            f_exact = flint.acb_mat(3, 1, [flint.acb(float(z.real), float(z.imag)) for z in f])
            audit.check_against_exact(engine, b, audit._acb_matrix(jac), f_exact)
            passed += b["verified"]
    assert passed == 40
