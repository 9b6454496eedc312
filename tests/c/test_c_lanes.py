"""The C core in lanes (``src/libppsfda/ppsfda.c``, issue 18): Aberth's iteration by lane
rotations (``aberth``), the sweep's direct path (``extrapolated``: the candidates play no
part in the proof) and the warm starts of Aberth's iteration from the block's previous row.

A harness ``#include``s ``ppsfda.c`` (``tests/helpers/c_harness.py``'s PRELUDE, setup.py's
flags) and exports thin entries called through ctypes.  To count Aberth's work, the harness
includes a copy of ``ppsfda.c`` (written beside it, so ``#include "ppsfda.c"`` finds it first)
with three counters added and nothing else changed (:func:`counted_source`): calls of
``aberth``, its iterations, and cold starts (``starting_points``).

Planted bugs each caught here (see the report of issue 18): a rotation off by one or one
rotation short in ``aberth`` (``test_aberth_finds_the_roots_of_a_known_octic``,
``test_rows_solved_cold_are_the_numpy_engines``), ``distinct_all`` skipped in
``extrapolated`` (``test_two_lanes_on_one_zero_are_refused``), a zero reported without its
test (``test_a_guess_far_from_every_zero_is_not_reported``), the warm start taken from the
wrong coordinate (``test_warm_starts_save_aberth_work_and_change_nothing``)."""

from __future__ import annotations

import ctypes
import shutil
from pathlib import Path

import numpy as np
import pytest

from ppsfda_fast import load_mechanism
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.engine import cga_path
from ppsfda_fast.generated.contracts import BLOCK_ROWS, PATH_DIRECT, PATH_EXTRAPOLATED, ROW_OK
from tests.helpers.batches import example1_rows
from tests.helpers.c_harness import PRELUDE, build_harness

ROOT = Path(__file__).resolve().parents[2]
SOURCE = ROOT / "src" / "libppsfda" / "ppsfda.c"
GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc is not installed")
DEGREE = 8
#: roots that agree, relative to max(|root|, 1)
ROOT_TOL = 1e-12

#: (text of ppsfda.c, what the counted copy puts after it): one counter each
COUNTERS = (
    ("static void starting_points(const double *m, ppsfda_complex *z)\n{\n", "    ++lanes_cold_starts;\n"),
    ("static int aberth(const double *m, ppsfda_complex *z)\n{\n", "    ++lanes_aberth_calls;\n"),
    ("for (int iter = 0; iter < PPSFDA_ABERTH_MAX_ITER; ++iter) {\n", "        ++lanes_aberth_iterations;\n"),
)

HARNESS = (
    PRELUDE
    + r"""

long lanes_counters(long *out)
{
    out[0] = lanes_aberth_calls; out[1] = lanes_aberth_iterations; out[2] = lanes_cold_starts;
    lanes_aberth_calls = lanes_aberth_iterations = lanes_cold_starts = 0;
    return 0;
}

/* aberth on the monic octic m[0..7] (m[8] = 1) from z (cold: from starting_points) */
int lanes_aberth(const double *m, double complex *z, int cold)
{
    if (cold) starting_points(m, z);
    return aberth(m, z);
}

/* solve_row on the row P, u, d with the sweep's candidates guess (8 x 3 travels, or NULL) and
 * Aberth's warm start warm (8 t2, or NULL): its status; roots, real flags, the zeros in the
 * user's travels (lane order), path and tests */
int lanes_solve(const double *P, const double *u, const double *d, int cga, const double complex *guess,
                const double complex *warm, double complex *roots, int *real, double complex *zeros, int *path,
                int *tests)
{
    Problem pr = user_problem(P, u, d);
    RowResult r;
    memset(&r, 0, sizeof r);
    int status = solve_row(&pr, cga, (const double complex (*)[3])guess, warm, &r);
    memcpy(roots, r.roots, sizeof r.roots);
    memcpy(real, r.real, sizeof r.real);
    memcpy(zeros, r.zeros, sizeof r.zeros);
    *path = r.path;
    *tests = r.tests;
    return status;
}

/* extrapolated on the preconditioned row: its verdict; each lane's zero (user's travels),
 * verdict and existence radius (user's scale) */
int lanes_extrapolated(const double *P, const double *u, const double *d, const double complex *guess,
                       double complex *zeros, int *ok, double *r_exist, int *tests)
{
    Problem pr = user_problem(P, u, d);
    precondition(&pr);
    Zero z[W];
    int verdict = extrapolated(&pr, (const double complex (*)[3])guess, z, tests);
    for (int l = 0; l < W; ++l) {
        for (int c = 0; c < 3; ++c) zeros[3 * l + c] = z[l].x[c] * pr.factor + pr.shift[c];
        ok[l] = z[l].ok;
        r_exist[l] = z[l].r_exist * pr.factor;
    }
    return verdict;
}

/* refine_lanes from the starts (8 x 3, user's travels) on the preconditioned row: each lane's
 * verdict and radius, and Kantorovich's test made again, alone, at the point it ends on */
int lanes_refine(const double *P, const double *u, const double *d, const double complex *starts, int *ok,
                 double *r_exist, int *passes, double *exist)
{
    Problem pr = user_problem(P, u, d);
    precondition(&pr);
    Zero z[W];
    for (int l = 0; l < W; ++l)
        for (int c = 0; c < 3; ++c) z[l].x[c] = z[l].start[c] = (starts[3 * l + c] - pr.shift[c]) / pr.factor;
    int tests = refine_lanes(&pr, z);
    double v[PPSFDA_DISTANCE_COUNT];
    lines_of(v, pr.Q, pr.u, pr.dq);
    for (int l = 0; l < W; ++l) {
        double complex f[3], J[3][3], diff[3][3], Y[3][3];
        double ferr, jerr, unique;
        Bound b;
        distances_v(v, z[l].x, f, J, diff);
        int inverted = inverse_c(J, Y);
        equation_errors_v(v, pr.qerr, z[l].x, diff, &ferr, &jerr);
        kantorovich_bound(z[l].x, f, J, Y, ferr, jerr, &b, &passes[l], &exist[l], &unique);
        passes[l] &= inverted;
        ok[l] = z[l].ok;
        r_exist[l] = z[l].r_exist;
    }
    return tests;
}

/* ppsfda_solve_inputs on all n rows of inputs of one design: statuses, paths, sorted roots */
int lanes_solve_inputs(const double *A, const double *w, const double *z, const double *d, int actuated_t, int cga,
                       const double *inputs, size_t n, int *status, signed char *path, double *roots)
{
    ppsfda_design design;
    memcpy(design.A, A, sizeof design.A);
    memcpy(design.w, w, sizeof design.w);
    memcpy(design.z, z, sizeof design.z);
    memcpy(design.d, d, sizeof design.d);
    design.actuated_t = actuated_t;
    design.cga = cga;
    ppsfda_batch out;
    memset(&out, 0, sizeof out);
    out.status = status;
    out.path = path;
    out.roots = roots;
    return ppsfda_solve_inputs(&design, inputs, 0, n, &out, NULL, NULL);
}
"""
)


def counted_source() -> str:
    """``ppsfda.c`` with the counters of :data:`COUNTERS` and their declaration, nothing else."""
    text = SOURCE.read_text()
    for anchor, count in COUNTERS:
        assert text.count(anchor) == 1, f"ppsfda.c no longer has {anchor!r}"
        text = text.replace(anchor, anchor + count)
    return "static long lanes_aberth_calls, lanes_aberth_iterations, lanes_cold_starts;\n" + text


def _ptr(a: np.ndarray | None) -> ctypes.c_void_p | None:
    return None if a is None else a.ctypes.data_as(ctypes.c_void_p)


@pytest.fixture(scope="module")
def lib(tmp_path_factory) -> ctypes.CDLL:
    folder = tmp_path_factory.mktemp("lanes")
    (folder / "ppsfda.c").write_text(counted_source())  # the counted copy, included by the harness
    out = build_harness(HARNESS, folder)
    out.lanes_counters.restype = ctypes.c_long  # the other entries return int, ctypes' default
    return out


def counters(lib) -> dict[str, int]:
    """Aberth's calls, iterations and cold starts since the last read (then reset)."""
    out = np.zeros(3, np.int64)
    lib.lanes_counters(_ptr(out))
    return dict(zip(("calls", "iterations", "cold"), (int(v) for v in out)))


EXAMPLE1 = load_mechanism("example1")
CGA = cga_path.uses_cga(EXAMPLE1, "auto")


def lines(inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    P, u = EXAMPLE1.lines(np.atleast_2d(inputs))
    return np.ascontiguousarray(P[0]), np.ascontiguousarray(u[0]), np.ascontiguousarray(EXAMPLE1.d, dtype=float)


def solve(lib, inputs: np.ndarray, guess: np.ndarray | None = None, warm: np.ndarray | None = None) -> dict:
    P, u, d = lines(inputs)
    roots, zeros = np.zeros(DEGREE, complex), np.zeros((DEGREE, 3), complex)
    real, path, tests = np.zeros(DEGREE, np.intc), ctypes.c_int(), ctypes.c_int()
    guess = None if guess is None else np.ascontiguousarray(guess, complex)
    warm = None if warm is None else np.ascontiguousarray(warm, complex)
    status = lib.lanes_solve(
        _ptr(P), _ptr(u), _ptr(d), int(CGA), _ptr(guess), _ptr(warm), _ptr(roots), _ptr(real), _ptr(zeros),
        ctypes.byref(path), ctypes.byref(tests),
    )  # fmt: skip
    return dict(status=status, roots=roots, real=real, zeros=zeros, path=path.value, tests=tests.value)


def extrapolate(lib, inputs: np.ndarray, guess: np.ndarray) -> dict:
    P, u, d = lines(inputs)
    guess = np.ascontiguousarray(guess, complex)
    zeros, ok, r_exist, tests = (
        np.zeros((DEGREE, 3), complex),
        np.zeros(DEGREE, np.intc),
        np.zeros(DEGREE),
        ctypes.c_int(),
    )
    verdict = lib.lanes_extrapolated(
        _ptr(P), _ptr(u), _ptr(d), _ptr(guess), _ptr(zeros), _ptr(ok), _ptr(r_exist), ctypes.byref(tests)
    )
    return dict(verdict=verdict, zeros=zeros, ok=ok.astype(bool), r_exist=r_exist)


def assert_same_roots(got: np.ndarray, want: np.ndarray, tol: float = ROOT_TOL) -> None:
    """The same multiset of roots, matched one to one, within ``tol`` relative."""
    left = list(want)
    for r in got:
        k = int(np.argmin([abs(r - q) for q in left]))
        assert abs(r - left[k]) <= tol * max(1.0, abs(left[k])), (r, left[k], got, want)
        left.pop(k)


ROWS = example1_rows(24, 31)[1]


@pytest.fixture(scope="module")
def cold(lib) -> list[dict]:
    """Each row solved alone (no candidates, no warm start): the octic, the direct path."""
    return [solve(lib, x) for x in ROWS]


# --- 4. lane rotations ----------------------------------------------------------------------

#: octics of known roots: separated, real and complex pairs; moduli from 1e-3 to 1e3
KNOWN = {
    "separated": np.array([-3.0, -1.5, 0.5, 2.0, 1 + 1j, 1 - 1j, -0.5 + 2j, -0.5 - 2j]),
    "spread": np.array([1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1000.0, -5.0]),
}


@pytest.mark.parametrize("known", KNOWN)
@pytest.mark.parametrize("cold_start", [True, False])
def test_aberth_finds_the_roots_of_a_known_octic(lib, known, cold_start):
    """Every pairwise term 1/(z_l - z_j), j != l, once (rotations s = 1 .. 7): the roots of
    prod (z - r_k), from the cold start and from a warm one, to 1e-12 (numpy.roots agrees).
    A rotation short lets two lanes settle on one root of the spread octic."""
    roots = KNOWN[known]
    m = np.ascontiguousarray(np.poly(roots)[::-1][:DEGREE].real)
    z = np.ascontiguousarray(roots + 0.05 * (1 + 1j) * np.arange(1, DEGREE + 1))
    assert lib.lanes_aberth(_ptr(m), _ptr(z), int(cold_start)) == 0
    assert_same_roots(z, roots)
    assert_same_roots(np.roots(np.poly(roots)), roots)


def test_rows_solved_cold_are_the_numpy_engines(cold):
    """Each row alone on the direct path has the NumPy engine's roots and real flags."""
    want = solve_batch(EXAMPLE1, ROWS, engine="numpy")
    for k, got in enumerate(cold):
        assert got["status"] == ROW_OK and got["path"] == PATH_DIRECT, k
        assert got["real"].sum() == want.n_real[k], k
        assert_same_roots(got["roots"], want.roots[k], 1e-10)


# --- 3. the proof does not trust the candidates ---------------------------------------------


def test_the_exact_zeros_as_candidates_are_the_row(lib, cold):
    for x, row in zip(ROWS, cold):
        got = extrapolate(lib, x, row["zeros"])
        assert got["verdict"] == 1 and got["ok"].all()
        assert np.all(np.abs(got["zeros"] - row["zeros"]).max(axis=1) <= np.maximum(got["r_exist"], 1e-12))


def test_two_lanes_on_one_zero_are_refused(lib, cold):
    """Lanes 0 and 1 on the same zero: each is a verified zero, but their existence balls
    meet, so the 8 are not proved to be all the zeros; the row comes out right by the octic."""
    for x, row in zip(ROWS, cold):
        guess = row["zeros"].copy()
        guess[1] = guess[0]
        got = extrapolate(lib, x, guess)
        assert got["ok"][:2].all(), "both lanes are verified: only disjointness refuses them"
        assert got["verdict"] == 0
        again = solve(lib, x, guess=guess)
        assert again["status"] == ROW_OK and again["path"] == PATH_DIRECT
        assert again["roots"].tobytes() == row["roots"].tobytes()


#: candidates at random this far from the row's zeros (complex, relative to the travels ~ 10)
FAR = (0.3, 3.0, 30.0)


def far_guesses(cold: list[dict]):
    rng = np.random.default_rng(4)
    for x, row in zip(ROWS, cold):
        for size in FAR:
            yield x, row, row["zeros"] + size * (rng.normal(size=(DEGREE, 3)) + 1j * rng.normal(size=(DEGREE, 3)))


def test_a_guess_far_from_every_zero_is_not_reported(lib, cold):
    """Candidates far from the zeros: whatever the verdict, the row's real modes are the
    octic's (count, polished roots), and where the 8 are reported, each is proved: its
    existence ball holds one of the row's zeros, a different one for every lane."""
    for x, row, guess in far_guesses(cold):
        got = solve(lib, x, guess=guess)
        assert got["status"] == ROW_OK
        assert got["real"].sum() == row["real"].sum()
        real = np.sort(got["roots"][got["real"] == 1].real)
        assert np.allclose(real, np.sort(row["roots"][row["real"] == 1].real), rtol=ROOT_TOL, atol=0)
        verdict = extrapolate(lib, x, guess)
        assert (got["path"] == PATH_EXTRAPOLATED) == (verdict["verdict"] == 1)
        if verdict["verdict"]:
            left = list(range(DEGREE))
            for zero, radius in zip(verdict["zeros"], verdict["r_exist"]):
                gaps = [np.abs(zero - row["zeros"][j]).max() for j in left]
                k = int(np.argmin(gaps))
                assert gaps[k] <= radius, (zero, radius, row["zeros"][left[k]])
                left.pop(k)
        else:
            assert got["roots"].tobytes() == row["roots"].tobytes()


def test_a_zero_is_verified_only_where_its_test_passes(lib, cold):
    """refine_lanes' verdict: a lane is a verified zero only where Kantorovich's test, made
    again alone at the point the lane ends on, passes, with that test's radius.  Far starts
    (some lanes never pass in NEWTON_STEPS) and the zeros themselves (every lane passes)."""
    refused = 0
    for x, row, guess in far_guesses(cold):
        for starts in (guess, row["zeros"]):
            P, u, d = lines(x)
            ok, passes = np.zeros(DEGREE, np.intc), np.zeros(DEGREE, np.intc)
            r_exist, exist = np.zeros(DEGREE), np.zeros(DEGREE)
            starts = np.ascontiguousarray(starts, complex)
            lib.lanes_refine(
                _ptr(P), _ptr(u), _ptr(d), _ptr(starts), _ptr(ok), _ptr(r_exist), _ptr(passes), _ptr(exist)
            )
            assert np.all(passes[ok == 1] == 1), (ok, passes)
            assert np.array_equal(r_exist[ok == 1], exist[ok == 1])
            assert np.all(np.isinf(r_exist[ok == 0]))
            refused += int(np.sum(ok == 0))
            if starts is not guess:
                assert ok.all()
    assert refused > 0, "no start was refused: the test would not see a verdict without its test"


def test_extrapolated_roots_are_as_accurate_as_the_octics(lib, cold):
    """Poor candidates are refused or refined to rounding: a zero that passes Kantorovich's
    test only at the last Newton step is proved but not accurate (its radius), so the
    extrapolated path leaves the row to the octic (``Zero.precise``)."""
    for x, row, guess in far_guesses(cold):
        assert_same_roots(solve(lib, x, guess=guess)["roots"], row["roots"])


def test_the_right_zeros_in_another_lane_order_are_fine(lib, cold):
    rng = np.random.default_rng(8)
    for x, row in zip(ROWS, cold):
        order = rng.permutation(DEGREE)
        got = extrapolate(lib, x, row["zeros"][order])
        assert got["verdict"] == 1
        assert np.all(np.abs(got["zeros"] - row["zeros"][order]).max(axis=1) <= np.maximum(got["r_exist"], 1e-12))
        again = solve(lib, x, guess=row["zeros"][order])
        assert again["path"] == PATH_EXTRAPOLATED
        assert_same_roots(again["roots"], row["roots"])


# --- 5. warm starts ------------------------------------------------------------------------


def test_warm_starts_save_aberth_work_and_change_nothing(lib, cold):
    """Aberth warm-started from the previous row's t2 (as ppsfda_solve_inputs does with the
    block's history: ``sweep.zeros[0][l][1]``) gives each row's cold result, in fewer
    iterations and without a cold restart.  A warm start from the wrong coordinate (t1, t3)
    or the wrong row still gives the right result (the proof decides), but costs more."""
    counters(lib)
    for x in ROWS:
        solve(lib, x)
    alone = counters(lib)
    assert alone["calls"] == alone["cold"] == len(ROWS)
    warm = [solve(lib, x, warm=prev["zeros"][:, 1]) for x, prev in zip(ROWS[1:], cold)]
    used = counters(lib)
    for got, want in zip(warm, cold[1:]):
        assert got["status"] == ROW_OK and got["real"].sum() == want["real"].sum()
        assert_same_roots(got["roots"], want["roots"])
    assert used["calls"] == len(warm) and used["cold"] == 0, used
    assert used["iterations"] / len(warm) < 0.8 * alone["iterations"] / len(ROWS), (used, alone)


def test_the_batch_warm_starts_from_the_previous_row(lib):
    """Through ppsfda_solve_inputs (random rows of one block: the octic, warm-started): one
    cold start per block, the rest warm, and fewer iterations than cold.  A warm start taken
    from the wrong coordinate of the history shows here as a cold restart or more work."""
    rows = example1_rows(BLOCK_ROWS // 2, 32)[1]
    counters(lib)
    alone = [solve(lib, x) for x in rows]
    cold_work = counters(lib)
    got = solve_inputs(lib, rows)
    batch = counters(lib)
    assert np.all(got["status"] == ROW_OK)
    for k, want in enumerate(alone):
        assert_same_roots(got["roots"][k], want["roots"])
    octic = int(np.sum(got["path"] != PATH_EXTRAPOLATED))
    assert octic >= 0.8 * len(rows) and batch["calls"] >= octic
    assert batch["cold"] <= 1 + len(rows) // 50, batch
    assert batch["iterations"] / batch["calls"] < 0.8 * cold_work["iterations"] / len(rows), (batch, cold_work)


def solve_inputs(lib, rows: np.ndarray) -> dict[str, np.ndarray]:
    """The harness's ``ppsfda_solve_inputs`` on Example 1's design at ``rows`` (one call)."""
    w, z = EXAMPLE1.axes()
    n = len(rows)
    status, path, roots = np.zeros(n, np.intc), np.zeros(n, np.int8), np.zeros((n, DEGREE), complex)
    design = [np.ascontiguousarray(a, dtype=float) for a in (EXAMPLE1.A, w, z, EXAMPLE1.d)]
    inputs = np.ascontiguousarray(rows, dtype=float)
    code = lib.lanes_solve_inputs(
        *(_ptr(a) for a in design), int(EXAMPLE1.actuated == "t"), int(CGA), _ptr(inputs), ctypes.c_size_t(n),
        _ptr(status), _ptr(path), _ptr(roots),
    )  # fmt: skip
    assert code == 0
    return dict(status=status, path=path, roots=roots)
