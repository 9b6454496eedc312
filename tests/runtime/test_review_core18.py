"""Regression tests of the adversarial review of the lane core (issue 18: ``src/libppsfda/ppsfda.c``
with sweep extrapolation in blocks of ``BLOCK_ROWS``, warm Aberth starts, ``sqrt_c``, ISA dispatch).

Each ``xfail(strict=True)`` test is a finding of the review, failing on the core as it stands: the
lead flips it when the core is fixed.  The other tests pin what the review tried and found right,
each checked to fail on a planted bug (the report says which).
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ppsfda_fast import load_mechanism, solve_batch
from ppsfda_fast.engine import compiled
from ppsfda_fast.generated.contracts import BLOCK_ROWS, CALL_DONE, CALL_NOT_UNIT, PATH_EXTRAPOLATED, ROW_EXACT, ROW_OK
from ppsfda_fast.model.mechanism import Mechanism
from tests.helpers.batches import assert_same_result
from tests.helpers.c_harness import PRELUDE, build_harness
from tests.helpers.mechanisms import needs_msolve
from tests.helpers.msolve_reference import real_solutions

ROOT = Path(__file__).resolve().parents[2]
GCC = shutil.which("gcc")
needs_compiled = pytest.mark.skipif(not compiled.AVAILABLE, reason="the compiled extension is not built")
needs_gcc = pytest.mark.skipif(GCC is None, reason="gcc is not installed")

EXAMPLE1 = load_mechanism("example1")
PAPER = load_mechanism("example2")
#: the fold of the paper base (tests/runtime/test_modes_hard_families.py): l = (3, 4, 6) with
#: d = (4, 7, 7) is a double mode; l1 swept across it
FOLD = Mechanism(
    A=PAPER.A, Z=PAPER.Z, X=PAPER.X, gamma=np.zeros(3), d=np.array([4.0, 7, 7]), inputs=np.array([3.0, 4, 6])
)


def _line(mech: Mechanism, rows: int, step) -> np.ndarray:
    """``rows`` inputs in sweep order from the mechanism's own, along ``step`` in all."""
    return mech.inputs + np.linspace(0, 1, rows)[:, None] * np.asarray(step, float)


def _rows_alone(mech: Mechanism, x: np.ndarray, cga: bool = False) -> tuple[dict, np.ndarray, np.ndarray]:
    """Every row of ``x`` through ``compiled.solve_inputs`` on its own (a block of one row: no
    sweep candidates, no warm start): the fields, statuses and paths, stacked."""
    w, z = mech.axes()
    outs = [
        compiled.solve_inputs(mech.A, w, z, mech.d, mech.actuated == "t", cga, x[i : i + 1], 1) for i in range(len(x))
    ]
    fields = {name: np.concatenate([o[0][name] for o in outs]) for name in outs[0][0]}
    return fields, np.concatenate([o[1] for o in outs]), np.concatenate([o[2] for o in outs])


def _matched_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance, relative to max(1, |z|), from a root of a row of ``a`` to the nearest
    root of the same row of ``b`` (roots as sets: the slots of a conjugate pair may differ)."""
    gaps = np.abs(a[:, :, None] - b[:, None, :]).min(axis=-1) / np.maximum(1.0, np.abs(a))
    return float(np.max(gaps))


# --- findings (xfail strict: the core is wrong or fragile there) -------------------------------

_NULL_INPUTS = r"""
import ctypes, sys
lib = ctypes.CDLL(sys.argv[1])

class Design(ctypes.Structure):
    _fields_ = [("A", ctypes.c_double * 9), ("w", ctypes.c_double * 9), ("z", ctypes.c_double * 9),
                ("d", ctypes.c_double * 3), ("actuated_t", ctypes.c_int), ("cga", ctypes.c_int)]

class Batch(ctypes.Structure):
    _fields_ = [(name, ctypes.c_void_p) for name in ("roots", "real", "n_real", "t", "l", "B", "rotation",
                                                     "position", "residual", "residual_raw", "status", "path")]

design, out, done = Design(), Batch(), ctypes.c_size_t(7)
lib.ppsfda_solve_inputs.restype = ctypes.c_int
code = lib.ppsfda_solve_inputs(ctypes.byref(design), None, ctypes.c_size_t(int(sys.argv[2])), ctypes.c_size_t(0),
                               ctypes.byref(out), None, ctypes.byref(done))
print(code, done.value)
"""


def _solve_no_rows(first: int) -> subprocess.CompletedProcess:
    """``ppsfda_solve_inputs(design, inputs = NULL, first, count = 0, ...)`` on the extension's
    library, in a child process (a crash must not take the test run with it)."""
    return subprocess.run(
        [sys.executable, "-c", _NULL_INPUTS, compiled._fastmodes.__file__, str(first)],
        capture_output=True,
        text=True,
        timeout=60,
    )


@needs_compiled
def test_no_rows_from_a_block_start_reads_no_inputs():
    """``count = 0`` allows ``inputs = NULL`` (ppsfda.h); from a block start nothing is read."""
    run = _solve_no_rows(BLOCK_ROWS)
    assert run.returncode == 0 and run.stdout.split() == ["0", "0"], run


@needs_compiled
def test_no_rows_inside_a_block_reads_no_inputs():
    """Review finding: with count = 0 the block's earlier rows were replayed, so inputs = NULL
    (allowed when count = 0) was dereferenced (SIGSEGV for first = 300)."""
    run = _solve_no_rows(BLOCK_ROWS + 44)
    assert run.returncode == 0 and run.stdout.split() == ["0", "0"], run


_SQRT_HARNESS = (
    PRELUDE
    + r"""
void review_sqrt_c(const double *w, double *out)
{
    double complex z;
    memcpy(&z, w, sizeof z);  /* the bits as given: signed zeros too */
    z = sqrt_c(z);
    memcpy(out, &z, sizeof z);
}
"""
)


@pytest.fixture(scope="module")
def sqrt_c(tmp_path_factory):
    """ppsfda.c's static ``sqrt_c`` through a harness built with setup.py's flags."""
    if GCC is None:
        pytest.skip("gcc is not installed")
    lib = build_harness(_SQRT_HARNESS, tmp_path_factory.mktemp("review_sqrt"))

    def call(w: complex) -> complex:
        given, out = np.array([w.real, w.imag]), np.empty(2)
        lib.review_sqrt_c(given.ctypes.data_as(ctypes.c_void_p), out.ctypes.data_as(ctypes.c_void_p))
        return complex(out[0], out[1])

    return call


#: hostile values sqrt_c gets right, bit for bit with the principal root (csqrt): signed zeros,
#: negative reals on either side of the cut, tiny and wide-ranging parts
HOSTILE = [
    (0.0, 0.0, 0.0, 0.0),
    (-0.0, 0.0, 0.0, 0.0),
    (0.0, -0.0, 0.0, -0.0),
    (-4.0, 0.0, 0.0, 2.0),
    (-4.0, -0.0, 0.0, -2.0),
    (4.0, -0.0, 2.0, -0.0),
    (-1e-320, 0.0, 0.0, np.sqrt(1e-320)),
    (1e-30, -1.0, np.sqrt(0.5), -np.sqrt(0.5)),
]


@needs_gcc
@pytest.mark.parametrize("re, im, root_re, root_im", HOSTILE)
def test_sqrt_c_on_hostile_values(sqrt_c, re, im, root_re, root_im):
    got = sqrt_c(complex(re, im))
    assert np.isclose(got.real, root_re, rtol=1e-15, atol=0) and np.isclose(got.imag, root_im, rtol=1e-15, atol=0)
    assert np.signbit(got.imag) == np.signbit(root_im), got  # the side of the cut


@needs_gcc
@pytest.mark.parametrize("w", [complex(-1e308, 1e308), complex(1e308, 1e308), complex(-1.7e308, 0.0)])
def test_sqrt_c_near_the_top_of_the_range(sqrt_c, w):
    """Review finding: sqrt_c formed |a| + |w| before halving it and overflowed for |w| above
    DBL_MAX / 2 ((1e308 + 1e308i) gave (inf, 0)); it scales by max(|a|, |b|) now."""
    got, want = sqrt_c(w), complex(np.sqrt(np.complex128(w)))
    assert abs(got - want) <= 1e-15 * abs(want), (got, want)


@needs_compiled
@pytest.mark.xfail(
    strict=True,
    reason="a conjugate pair's slots follow the last bit of its real parts (order by (re, im)): "
    "slot by slot the engines differ by 2 Im on 1 row in 2 (pre-existing: the core of 4cb5c24 too)",
)
def test_both_engines_put_a_conjugate_pair_in_the_same_slots():
    x = EXAMPLE1.inputs + np.random.default_rng(1).uniform(-1, 1, (40, 3))
    c = solve_batch(EXAMPLE1, x, engine="compiled", threads=1)
    n = solve_batch(EXAMPLE1, x, engine="numpy")
    assert _matched_gap(c.roots, n.roots) < 1e-12  # the same roots as sets ...
    assert np.max(np.abs(c.roots - n.roots) / np.maximum(1.0, np.abs(n.roots))) < 1e-12  # ... and slots


def _solve_rows_c(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``ppsfda_solve_rows`` of the extension's library on rows ``P``, ``u``, ``d`` (N, 3, 3 / N, 3)
    as given (no normalisation): the statuses and the real flags (N, 8)."""
    lib = ctypes.CDLL(compiled._fastmodes.__file__)
    n = len(P)
    outs = [
        np.empty((n, 8), complex),
        np.empty((n, 8), np.int8),
        np.empty((n, 8, 3)),
        np.empty((n, 8)),
        np.empty((n, 8)),
    ]
    status, path = np.full(n, -99, np.intc), np.empty(n, np.int8)
    given = [np.ascontiguousarray(a, dtype=float) for a in (P, u, d)]
    pointers = [a.ctypes.data_as(ctypes.c_void_p) for a in (*given, *outs, status, path)]
    code = lib.ppsfda_solve_rows(ctypes.c_size_t(n), *pointers[:3], ctypes.c_int(0), *pointers[3:])
    return code, status, outs[1]


@needs_compiled
def test_directions_that_are_not_unit_are_refused():
    """Review finding: the C API took directions u that are not unit vectors (the Lipschitz
    constant and the rounding bounds assume |u_i| = 1): with u scaled by 30 this Example 1 row
    was OK with 8 real modes (2 complex pairs called real) where the same lines have 4.  Now the
    call is refused (CALL_NOT_UNIT) and writes nothing."""
    x = np.array([[3.3010607025902168, 7.950452242529673, 6.733016377618197]])
    P, u = EXAMPLE1.lines(x)
    d = EXAMPLE1.d[None]
    code, status, real = _solve_rows_c(P, u, d)
    assert code == CALL_DONE and status[0] == ROW_OK and real[0].sum() == 4  # the lines as given: 4 real modes
    code, status, real = _solve_rows_c(P, 30 * u, d)  # the same lines, travels divided by 30
    assert code == CALL_NOT_UNIT and status[0] == -99  # refused, nothing written
    code, status, real = _solve_rows_c(P, u * (1 + 2 * np.finfo(float).eps), d)  # unit to rounding: solved
    assert code == CALL_DONE and status[0] == ROW_OK and real[0].sum() == 4


@needs_compiled
@pytest.mark.xfail(
    strict=True,
    reason="modes that share one t2 (Example 2 at symmetric inputs: 4 modes a t2) are ordered by t2, "
    "then t1, t3 (exact ties), but their t2 differ in the last bits between the sweep and the row "
    "alone, so the slots of t, l, B can differ (the modes agree as sets); open",
)
def test_modes_that_share_a_t2_take_the_same_slots_in_a_sweep_and_alone():
    x = np.repeat(np.linspace(1, 30, 64)[:, None], 3, axis=1)
    swept = solve_batch(PAPER, x, engine="compiled", threads=1)
    alone, status, _ = _rows_alone(PAPER, x, True)
    assert np.all(status == ROW_OK) and np.all(swept.n_real == 8)
    assert np.allclose(swept.t, alone["t"], rtol=0, atol=1e-9)


# --- what the review found right (each guards a planted bug) -------------------------------------


_EXTRAPOLATED_HARNESS = (
    PRELUDE
    + r"""
/* the sweep's direct path (extrapolated) on the row P, u, d, its candidates the row's own 8 zeros
 * (a cold solve), lane `lane` then replaced: by lane 0's zero (how = 1), or by NaN (how = 2);
 * returns extrapolated's verdict, or -1 when the cold solve fails */
int review_extrapolated(const double *P, const double *u, const double *d, int lane, int how)
{
    Problem pr;
    RowResult r;
    memcpy(pr.P, P, sizeof pr.P);
    memcpy(pr.u, u, sizeof pr.u);
    memcpy(pr.d, d, sizeof pr.d);
    if (solve_row(&pr, 0, NULL, NULL, &r) != PPSFDA_ROW_OK) return -1;
    double complex guess[W][3];
    memcpy(guess, r.zeros, sizeof guess);
    for (int c = 0; c < 3; ++c) guess[lane][c] = how == 1 ? guess[0][c] : how == 2 ? NAN : guess[lane][c];
    Zero zeros[W];
    int tests;
    return extrapolated(&pr, (const double complex (*)[3])guess, zeros, &tests);
}
"""
)


@pytest.fixture(scope="module")
def extrapolated(tmp_path_factory):
    """ppsfda.c's static ``extrapolated`` (the sweep's direct path) through a harness."""
    if GCC is None:
        pytest.skip("gcc is not installed")
    lib = build_harness(_EXTRAPOLATED_HARNESS, tmp_path_factory.mktemp("review_extrapolated"))
    P, u = EXAMPLE1.lines()
    buffers = [np.ascontiguousarray(a, dtype=float) for a in (P, u, EXAMPLE1.d)]

    def call(lane: int, how: int) -> int:
        return lib.review_extrapolated(*(b.ctypes.data_as(ctypes.c_void_p) for b in buffers), lane, how)

    return call


@needs_gcc
@pytest.mark.parametrize("lane", [1, 4, 7])
def test_extrapolated_candidates_are_proved_and_apart(extrapolated, lane):
    """The sweep path takes a row's 8 candidates only when each is a verified zero and their
    existence balls are pairwise disjoint: the row's own zeros pass; two lanes at one zero
    (each verified) or a lane that is no zero at all do not."""
    assert extrapolated(lane, 0) == 1
    assert extrapolated(lane, 1) == 0  # the disjointness check
    assert extrapolated(lane, 2) == 0  # the test of every lane


@needs_compiled
@pytest.mark.parametrize("method", ["universal", "cga"])
@pytest.mark.parametrize("span", [1e-2, 1e-5])
def test_a_sweep_across_a_fold_is_the_rows_alone(method, span):
    """l1 swept across the fold of the paper base, in one block: the sweep path (extrapolated
    zeros, warm starts) gives every row the status, real count and roots of the row solved
    alone, and the undecided rows stay undecided."""
    x = FOLD.inputs + np.linspace(-span, span, 96)[:, None] * np.array([1.0, 0, 0])
    cga = method == "cga"
    w, z = FOLD.axes()
    swept, status, path = compiled.solve_inputs(FOLD.A, w, z, FOLD.d, False, cga, x, 1)
    alone, status_alone, _ = _rows_alone(FOLD, x, cga)
    assert np.array_equal(status, status_alone)
    ok = status == ROW_OK
    assert np.array_equal(swept["n_real"][ok], alone["n_real"][ok])
    assert _matched_gap(swept["roots"][ok], alone["roots"][ok]) < 1e-8  # ill-conditioned beside the fold: 3e-9 at 1e-5
    assert np.any(path[ok] == PATH_EXTRAPOLATED)
    if span < 1e-3:
        assert np.any(status == ROW_EXACT)  # the rows nearest the fold: undecided in floats


@needs_compiled
def test_a_sweep_that_jumps_repeats_and_turns_back_is_the_rows_alone():
    """Sweep order at its most hostile inside one block: constant rows, a jump, back and forth."""
    line = _line(EXAMPLE1, 40, [2.0, -1.5, 1.0])
    x = np.concatenate([line[:10], np.repeat(line[10:11], 5, 0), line[30:], line[11:30][::-1], line[::7]])
    swept, status, _ = compiled.solve_inputs(EXAMPLE1.A, *EXAMPLE1.axes(), EXAMPLE1.d, False, False, x, 1)
    alone, status_alone, _ = _rows_alone(EXAMPLE1, x)
    assert np.array_equal(status, status_alone) and np.all(status == ROW_OK)
    assert np.array_equal(swept["n_real"], alone["n_real"])
    assert _matched_gap(swept["roots"], alone["roots"]) < 1e-12


_ISA_HASH = r"""
import hashlib, sys
import numpy as np
from ppsfda_fast import load_mechanism, solve_batch
from ppsfda_fast.engine import compiled
mech = load_mechanism("example1")
line = mech.inputs + np.linspace(0, 1, 300)[:, None] * np.array([2.0, -1.5, 1.0])
x = np.concatenate([line[:150], mech.inputs + np.random.default_rng(5).uniform(-1, 1, (120, 3)), line[150:]])
r = solve_batch(mech, x, engine="compiled", threads=2, chunk=100)
fields = ("roots", "n_real", "t", "l", "B", "residual")
print(compiled.isa(), hashlib.sha256(b"".join(getattr(r, f).tobytes() for f in fields)).hexdigest())
"""


@needs_compiled
def test_every_instruction_set_gives_the_same_bits_on_a_mixed_sweep():
    """Sweep rows, random rows and sweep rows again, through every variant this CPU runs
    (PPSFDA_ISA forced): the same bytes (the report names which variants ran)."""
    hashes = {}
    for isa in ("baseline", "avx2", "avx512"):
        env = {**os.environ, "PPSFDA_ISA": isa}
        run = subprocess.run([sys.executable, "-c", _ISA_HASH], capture_output=True, text=True, env=env, timeout=120)
        if run.returncode != 0 and "does not run here" in run.stderr:
            continue
        assert run.returncode == 0, run.stderr
        ran, digest = run.stdout.split()
        assert ran == isa
        hashes[isa] = digest
    assert "baseline" in hashes and len(set(hashes.values())) == 1, hashes


@needs_compiled
def test_a_mixed_sweep_is_the_same_for_any_threads_chunk_and_lead():
    line = _line(EXAMPLE1, 400, [2.0, -1.5, 1.0])
    x = np.concatenate([line[:200], EXAMPLE1.inputs + np.random.default_rng(6).uniform(-1, 1, (150, 3)), line[200:]])
    ref = solve_batch(EXAMPLE1, x, engine="compiled", threads=1)
    for kw in ({"threads": 2}, {"threads": 2, "chunk": 7}, {"threads": 1, "chunk": 255}, {"threads": 2, "chunk": 257}):
        assert_same_result(ref, solve_batch(EXAMPLE1, x, engine="compiled", **kw))
    for start in (1, 255, 300, 513):
        lead = start % BLOCK_ROWS
        part = solve_batch(EXAMPLE1, x[start - lead :], engine="compiled", threads=2, lead=lead)
        for name in ("roots", "n_real", "t", "B", "residual"):
            assert getattr(part, name).tobytes() == getattr(ref, name)[start:].tobytes(), (start, name)


@needs_compiled
@needs_msolve
def test_extrapolated_rows_across_a_fold_have_msolve_s_real_modes():
    """The sweep path beside the fold (1e-3 either side, CGA octic): every 16th row it decided
    has msolve's real modes on the same lines, the same number and each within 1e-9."""
    x = FOLD.inputs + np.linspace(-1e-3, 1e-3, 96)[:, None] * np.array([1.0, 0, 0])
    result = solve_batch(FOLD, x, method="cga", engine="compiled", threads=1)
    _, _, path = compiled.solve_inputs(FOLD.A, *FOLD.axes(), FOLD.d, False, True, x, 1)
    P, u = FOLD.lines(x)
    rows = np.flatnonzero(path == PATH_EXTRAPOLATED)[::16]
    assert rows.size >= 4
    for i in rows:
        reference = real_solutions(P[i], u[i], FOLD.d)
        got = result.t[i, : result.n_real[i]]
        assert len(got) == len(reference), i
        for mode in got:
            assert np.min(np.max(np.abs(reference - mode), axis=1)) < 1e-9, (i, mode)
