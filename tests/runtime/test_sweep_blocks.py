"""Issue 18's fixed blocks of rows on the new C core: a row's candidates (the sweep's
extrapolated zeros, Aberth's warm start) come from the earlier rows of its block of
``BLOCK_ROWS`` rows only, so its result is byte-identical for any thread count, chunk size,
``lead`` context or dask block; the NumPy engine stays the reference on the hard families,
in sweep order and in random order; and the fallback shares are counted, so a candidate
path that stops working (a bug hidden as a slowdown) fails a test.

Planted bugs each caught here (see the report of issue 18): the replay of a block's
earlier rows removed (``test_lead_context_is_the_whole_batch``,
``test_chunks_give_the_same_bytes``, ``test_dask_blocks_of_odd_sizes``), the threads split
inside blocks with the replay removed (``test_threads_give_the_same_bytes``), extrapolation
always failing (``test_fallback_shares``)."""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast import load_mechanism
from ppsfda_fast.api import output
from ppsfda_fast.api.batch import BatchResult, solve_batch
from ppsfda_fast.engine import cga_path, compiled
from ppsfda_fast.engine.modes import problem_scale
from ppsfda_fast.generated.contracts import (
    BLOCK_ROWS,
    PATH_BRANCHES,
    PATH_DIRECT,
    PATH_EXTRAPOLATED,
    ROW_EXACT,
    ROW_OK,
    STOP_ROWS,
)
from ppsfda_fast.model.mechanism import Mechanism
from tests.helpers.batches import assert_holds, assert_same_result, example1_rows
from tests.runtime.test_modes_hard_families import PAPER

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="the compiled extension is not built")

EXAMPLE1 = load_mechanism("example1")
#: roots of the two engines agree to this, relative to max(|root|, the row's length scale)
ROOT_TOL = 1e-12


def loop(base: np.ndarray, rows: int, amplitude: float, turns: float = 2.0) -> np.ndarray:
    """``rows`` inputs along a smooth closed loop around ``base`` (sweep order)."""
    s = np.linspace(0.0, 2 * np.pi * turns, rows)[:, None]
    return base + amplitude * np.sin(s + np.array([0.0, 2.0, 4.0]))


#: a few blocks and a partial one, in sweep order; random rows; random rows then a sweep
CASES = {
    "sweep": loop(EXAMPLE1.inputs, 3 * BLOCK_ROWS + 37, 0.5),
    "random": example1_rows(2 * BLOCK_ROWS + 11, 7)[1],
}
CASES["mixed"] = np.concatenate([CASES["random"][:100], CASES["sweep"][:500]])


def solve_c(mech: Mechanism, inputs: np.ndarray, threads: int = 1, lead: int = 0) -> dict[str, np.ndarray]:
    """Every field of the binding's ``solve_inputs``, with the statuses and the paths."""
    w, z = mech.axes()
    cga = cga_path.uses_cga(mech, "auto")
    fields, status, path = compiled.solve_inputs(
        mech.A, w, z, mech.d, mech.actuated == "t", cga, inputs, threads, lead=lead
    )
    return {**fields, "status": status, "path": path}


def assert_same_bytes(got: dict[str, np.ndarray], want: dict[str, np.ndarray], label: str = "") -> None:
    assert sorted(got) == sorted(want)
    for name in want:
        assert got[name].shape == want[name].shape, (label, name)
        assert got[name].tobytes() == want[name].tobytes(), (label, name)


@pytest.fixture(scope="module")
def whole() -> dict[str, dict[str, np.ndarray]]:
    """Each case in one call on one thread."""
    return {case: solve_c(EXAMPLE1, x) for case, x in CASES.items()}


@pytest.fixture(scope="module")
def batches() -> dict[str, BatchResult]:
    """Each case by one ``solve_batch`` on one thread, one chunk."""
    return {case: solve_batch(EXAMPLE1, x, threads=1) for case, x in CASES.items()}


# --- 1. determinism --------------------------------------------------------------------------


def test_the_cases_take_the_paths_they_test(whole):
    """The sweep is extrapolated (the blocks matter), random rows mostly are not."""
    assert np.mean(whole["sweep"]["path"] == PATH_EXTRAPOLATED) > 0.9
    assert np.mean(whole["random"]["path"] == PATH_EXTRAPOLATED) < 0.1
    assert np.any(whole["random"]["path"] == PATH_DIRECT)
    for case in CASES:
        assert np.all(whole[case]["status"] == ROW_OK), case


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("threads", [2, 3])
def test_threads_give_the_same_bytes(whole, case, threads):
    assert_same_bytes(solve_c(EXAMPLE1, CASES[case], threads), whole[case], f"{threads} threads")


@pytest.mark.parametrize("case", CASES)
def test_lead_context_is_the_whole_batch(whole, batches, case):
    """A part of a batch with its block's earlier rows as ``lead`` context (the binding's
    ``first``, and ``solve_batch(lead=)``) has the whole batch's bytes, statuses and paths."""
    x = CASES[case]
    for start in (1, 7, BLOCK_ROWS - 1, BLOCK_ROWS, BLOCK_ROWS + 1, 2 * BLOCK_ROWS - 5):
        back = start % BLOCK_ROWS
        part = solve_c(EXAMPLE1, x[start - back :], threads=2, lead=back)
        assert_same_bytes(part, {name: value[start:] for name, value in whole[case].items()}, f"start {start}")
        tail = solve_batch(EXAMPLE1, x[start - back :], threads=1, lead=back)
        assert_same_result(tail, BatchResult(**{k: _rows(v, start) for k, v in vars(batches[case]).items()}))


@pytest.mark.parametrize("case", CASES)
def test_small_calls_in_the_calling_thread_give_the_same_bytes(whole, case):
    """A call of at most ``STOP_ROWS`` rows, its block's replayed rows included, runs in the
    calling thread (no worker to start: most of a single solve's time); 65 rows or more in
    workers.  Both give the whole batch's bytes, with and without ``lead`` context."""
    x = CASES[case]
    for start, count in (
        (0, 1),
        (0, STOP_ROWS - 1),
        (0, STOP_ROWS),
        (0, STOP_ROWS + 1),
        (30, STOP_ROWS - 30),
        (30, 40),
    ):
        part = solve_c(EXAMPLE1, x[: start + count], threads=2, lead=start)
        want = {name: value[start : start + count] for name, value in whole[case].items()}
        assert_same_bytes(part, want, f"rows {start} .. {start + count - 1}")


def _rows(value: np.ndarray | None, start: int) -> np.ndarray | None:
    return None if value is None else value[start:]


def test_the_context_is_observable(whole):
    """Without its context a part in mid-block starts cold: the lead test above can fail."""
    start = BLOCK_ROWS + 1
    alone = solve_c(EXAMPLE1, CASES["sweep"][start:])
    assert alone["path"][0] != whole["sweep"]["path"][start] == PATH_EXTRAPOLATED


@pytest.mark.parametrize("chunk", [1, 7, 255, 256, 257, 1000, None])
def test_chunks_give_the_same_bytes(batches, chunk):
    for case, x in CASES.items():
        got = solve_batch(EXAMPLE1, x, threads=2, **({} if chunk is None else {"chunk": chunk}))
        assert_same_result(got, batches[case])


def test_dask_blocks_of_odd_sizes(batches):
    da = pytest.importorskip("dask.array")
    from ppsfda_fast.api.distributed import solve_dask  # noqa: PLC0415

    for case, x in CASES.items():
        for chunks in ((97, 3), ((50, 213, len(x) - 263), (3,))):
            arrays = solve_dask(EXAMPLE1, da.from_array(x, chunks=chunks))
            data = dict(zip(arrays, da.compute(*arrays.values(), scheduler="synchronous")))
            assert_holds(data, batches[case], output.DEFAULT_FIELDS)


# --- 2. the NumPy engine is the reference ----------------------------------------------------


def assert_engines_agree(
    mech: Mechanism, inputs: np.ndarray, label: str, tol: np.ndarray | float = ROOT_TOL
) -> BatchResult:
    """The same statuses (degenerate, undecided, certified, singular), the same real counts,
    every root within ``tol`` (per row) relative to max(|root|, the row's length scale)
    (matched one to one; the real modes slot by slot): the compiled engine, on one thread
    in this order, against NumPy's."""
    got = solve_batch(mech, inputs, engine="compiled", threads=1)
    want = solve_batch(mech, inputs, engine="numpy")
    for name in ("n_real", "degenerate", "undecided", "certified", "singular"):
        assert np.array_equal(getattr(got, name), getattr(want, name)), (label, name)
    P, _ = mech.lines(inputs)
    scale = problem_scale(P, np.broadcast_to(mech.d, (len(inputs), 3)))
    tol = np.broadcast_to(tol, scale.shape)
    assert np.array_equal(np.isfinite(got.roots), np.isfinite(want.roots)), label
    for row in range(len(inputs)):
        n = int(want.n_real[row])
        real = np.abs(got.roots[row, :n] - want.roots[row, :n]) / np.maximum(np.abs(want.roots[row, :n]), scale[row])
        assert np.all(real <= tol[row]), (label, row, "real modes", real)
        left = [r for r in want.roots[row] if np.isfinite(r)]
        for r in got.roots[row][np.isfinite(got.roots[row])]:
            k = int(np.argmin([abs(r - q) for q in left]))
            assert abs(r - left[k]) <= tol[row] * max(abs(left[k]), scale[row]), (label, row, r, left[k])
            left.pop(k)
    return got


try:
    from ppsfda_tools import sweep as families
except ImportError:  # the tools are not installed: the family tests have no parameters
    families = None  # type: ignore[assignment]


#: the finding of issue 18 these tests show (see tests/c/test_c_lanes.py, the same finding)
@pytest.mark.parametrize("order", ["sweep", "random"])
@pytest.mark.parametrize("family", list(families.FAMILIES) if families else [])
def test_hard_families_against_numpy(family, order):
    """Two machines of each hard family (``ppsfda_tools.sweep.FAMILIES``), each along a smooth
    loop of inputs of 1e-2 of the platform (sweep order: the extrapolated path, where the C core decides in floats),
    or the same rows shuffled.  The rows the C core leaves to the exact path are slow on
    both engines: a few of them suffice."""
    k = list(families.FAMILIES).index(family)
    draws = families.FAMILIES[family](np.arange(2), np.random.default_rng(k).random((2, families.DRAWS)))
    _, _, d = families.problems(draws)
    for r in range(2):
        mech = draws.mechanism(r, d[r])
        x = loop(mech.inputs, 200, 1e-2 * float(mech.d.max()))  # steps of 1e-4 of the platform
        c = solve_c(mech, x)
        if np.any(c["status"] == ROW_EXACT):
            x = x[:4]
        elif order == "sweep":
            assert np.mean(c["path"] == PATH_EXTRAPOLATED) > 0.2, (family, r)
        if order == "random":
            x = np.random.default_rng(r).permutation(x)
        assert_engines_agree(mech, x, f"{family} {r} {order}")


def test_unpolished_extrapolated_zero_reproducer():
    """Mixed scale (a platform of 6e-4 on lines 27 away), 200 rows of a loop of 1e-3 of the
    inputs, shuffled: row 7 was extrapolated from a far row and reported a complex root
    3.7e-8 off (accepted at the last Newton step); now it is as accurate as NumPy's."""
    if families is None:
        pytest.skip("the tools are not installed")
    k = list(families.FAMILIES).index("mixed-scale")
    draws = families.FAMILIES["mixed-scale"](np.arange(2), np.random.default_rng(k).random((2, families.DRAWS)))
    mech = draws.mechanism(0, families.problems(draws)[2][0])
    x = loop(mech.inputs, 200, 1e-3 * float(np.abs(mech.inputs).max()))
    assert_engines_agree(mech, np.random.default_rng(0).permutation(x), "mixed-scale reproducer")


#: the paper base at gamma = 0, d = (4, 7, 7): l = (3, 4, 6) is a fold (a double mode);
#: l2 below it gives two real modes, above it none
FOLD = Mechanism(
    A=PAPER.A, Z=PAPER.Z, X=PAPER.X, gamma=np.zeros(3), d=np.array([4.0, 7, 7]), inputs=np.array([3.0, 4, 6])
)
#: within 1e-3 of the fold the two near-double roots are known to about eps / their
#: separation: the cold C core and NumPy differ by up to 1.4e-10 of the scale there
FOLD_TOL = 1e-9


def _along_l2(s: np.ndarray) -> np.ndarray:
    return FOLD.inputs + s[:, None] * np.array([0.0, 1.0, 0.0])


def _fold_tol(s: np.ndarray) -> np.ndarray:
    return np.where(np.abs(s) < 1e-3, FOLD_TOL, ROOT_TOL)


def test_folds_crossed_and_approached_along_a_trajectory():
    approach = 10.0 ** -np.linspace(2, 12, BLOCK_ROWS // 2)
    trajectories = {
        "crossed": np.linspace(-0.02, 0.02, BLOCK_ROWS),
        "approached from below": -approach,
        "approached from above": approach,
    }
    for label, s in trajectories.items():
        got = assert_engines_agree(FOLD, _along_l2(s), label, _fold_tol(s))
        assert set(got.n_real[s < -1e-9]) <= {2} and set(got.n_real[s > 1e-9]) <= {0}, label
        assert np.mean(solve_c(FOLD, _along_l2(s))["path"] == PATH_EXTRAPOLATED) > 0.5, label


@pytest.mark.parametrize("side, modes", [(-1, 2), (1, 0)])
def test_two_modes_come_close_without_meeting(side, modes):
    """l2 comes within 1e-8 of the fold and goes back: two real modes (or a complex pair)
    come within about 1e-4 of each other along the sweep and part again."""
    t = np.linspace(-1.0, 1.0, BLOCK_ROWS + 1)
    s = side * (1e-8 + 0.01 * t**2)
    got = assert_engines_agree(FOLD, _along_l2(s), f"side {side}", _fold_tol(s))
    assert np.all(got.n_real == modes)
    if modes:
        gap = np.abs(got.t[:, 0] - got.t[:, 1]).max(axis=1)
        assert gap.min() < 1e-3 < gap.max()
    else:
        pair = np.sort(np.abs(got.roots.imag), axis=1)[:, :2].max(axis=1)
        assert pair.min() < 1e-3 < pair.max()


# --- 6. the fallback shares, counted -----------------------------------------------------------


def test_fallback_shares():
    """Over 2000 random Example 1 rows and 2000 sweep rows: no row to the exact path, few to
    every branch, the sweep extrapolated (>= 90 %), random rows hardly (< 10 %).  A
    candidate path that always fails only slows the core down: this count catches it."""
    rows = {"random": example1_rows(2000, 11)[1], "sweep": loop(EXAMPLE1.inputs, 2000, 0.5, turns=4.0)}
    for case, x in rows.items():
        got = solve_c(EXAMPLE1, x)
        assert np.count_nonzero(got["status"] == ROW_EXACT) == 0, case
        assert np.count_nonzero(got["path"] == PATH_BRANCHES) <= 2, case
        share = np.mean(got["path"] == PATH_EXTRAPOLATED)
        assert share >= 0.9 if case == "sweep" else share < 0.1, (case, share)
