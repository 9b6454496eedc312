"""Benchmarks (issue 5): the cost per pose of the batch engines, single calls, a
``numpy.roots`` loop, SciPy's ``fsolve`` and SymPy's Dixon and resultant routes.

Every method runs on the same inputs: Example 1 (a general base) at
``l = (5, 5, 5) + U(-1, 1)^3``, fixed seed.  The one exception is ``fsolve``,
which tracks one assembly mode along a smooth closed trajectory of inputs, as a
controller does.  Times are best of ``repeats`` after a warm-up, by
``time.perf_counter``, the fast methods interleaved round by round (the SymPy ones
run once per pose); ratios are to the ``numpy.roots`` loop of the same run.
SciPy and SymPy are optional: without them their rows are skipped with a note.

``ppsfda bench`` prints the tables; :func:`run_benchmarks` returns the rows,
:func:`time_split` says where the time of the two batch engines goes and
:func:`exact_latency` gives the distribution of one ``solve``'s time on designs that
take the exact path (python-flint), family by family.
"""

from __future__ import annotations

import datetime
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import click
import numpy as np

from ppsfda_fast.api.batch import CHUNK, BatchResult, solve_batch
from ppsfda_fast.api.solve import solve
from ppsfda_fast.cli.support import check_outputs, refusals, write_output
from ppsfda_fast.engine import compiled, invariants, kantorovich
from ppsfda_fast.engine.branches import best_start, branch_starts, every_branch
from ppsfda_fast.engine.certify import certify_problem
from ppsfda_fast.engine.equations import distance_equations, polish_travels
from ppsfda_fast.engine.float_path import coordinate_error, octic_roots
from ppsfda_fast.engine.modes import find_modes
from ppsfda_fast.engine.precondition import precondition
from ppsfda_fast.engine.roots import batched_roots
from ppsfda_fast.generated.contracts import PATH_BRANCHES, PATH_DIRECT, PATH_EXACT, SIDES
from ppsfda_fast.model.mechanism import Mechanism, load_mechanism
from ppsfda_tools.machine import machine
from ppsfda_tools.sweep import DRAWS, FAMILIES, Draws, problems
from ppsfda_tools.targets import Target, format_targets, measure_targets

if TYPE_CHECKING:
    import sympy

MECHANISM = "example1"
SEED = 20190325
#: half-width of the uniform noise added to the example's inputs
NOISE = 1.0
#: the SymPy routes work on the data rounded to fractions with denominators up to this
DENOMINATOR = 1000
#: amplitude of the smooth closed trajectory tracked by fsolve
TRAJECTORY_AMPLITUDE = 0.8
_ALL = "8 roots + every real pose + residual"
_ROOTS = "8 roots only"
_COMPILED = 'solve_batch(engine="compiled")'
_FSOLVE = "scipy.optimize.fsolve from the last pose"
#: rows timed on each fallback
EXACT_ROWS = 20
#: the entry put at ``A[1, 1]`` (the slowest of the nine entries tried) in the second family of
#: :func:`exact_path_designs`
TINY_ENTRY = 1e-300
#: the quantiles of :class:`Latency` (percent)
QUANTILES = (50, 90, 99)
K = TypeVar("K")


@dataclass(frozen=True)
class Sizes:
    """How many poses each method runs, and the repeats of the fast ones."""

    compiled: int = 200_000  # rows of the compiled batch
    numpy: int = 100_000  # rows of the NumPy batch
    loop: int = 2000  # calls of solve, of the numpy.roots loop, and fsolve steps
    dixon: int = 2  # poses by the Dixon resultant (about a second each)
    resultant: int = 5  # poses by sympy.resultant
    repeats: int = 5  # best of this many, for every method but the SymPy ones
    process: int = 1_000_000  # rows of the whole-process `ppsfda batch` of the targets
    latency: int = 100  # designs of each exact-path family, one solve call each
    core: int = 100_000  # rows of each order of the C core against 7746e0a (tools/core_bench.py); 0: not run
    track: int = 100_000  # rows of the certified tracking section (tools/track_bench.py); 0: not run


FULL = Sizes()
QUICK = Sizes(
    compiled=2000, numpy=1000, loop=50, dixon=1, resultant=1, repeats=1, process=20000, latency=5, core=2000, track=2000
)


@dataclass(frozen=True)
class Row:
    """One method: the time per pose, or ``None`` when it was skipped (``note`` says why)."""

    method: str
    poses: int
    seconds: float | None  # per pose
    ratio: float | None  # seconds / seconds of the numpy.roots loop
    output: str  # what each pose gets
    note: str = ""


@dataclass(frozen=True)
class Stage:
    """One stage of a batch engine: seconds per pose and share of the engine's total."""

    engine: str
    stage: str
    seconds: float
    share: float


@dataclass(frozen=True)
class Latency:
    """The wall time of one ``solve`` call on the designs of one family that took the exact
    path: ``seconds`` sorted, ``designs`` the number drawn (the others are left out)."""

    family: str
    designs: int
    seconds: tuple[float, ...]

    def quantile(self, percent: float) -> float:
        """The ``percent`` quantile of ``seconds`` (NaN when no design took the exact path)."""
        return float(np.percentile(self.seconds, percent)) if self.seconds else float("nan")


def random_inputs(mech: Mechanism, rows: int, seed: int = SEED) -> np.ndarray:
    """``rows`` inputs: the mechanism's plus uniform noise in ``[-NOISE, NOISE]``."""
    return mech.inputs + np.random.default_rng(seed).uniform(-NOISE, NOISE, (rows, 3))


def trajectory_inputs(mech: Mechanism, rows: int) -> np.ndarray:
    """A smooth closed loop of ``rows`` inputs around the mechanism's (phases 120 degrees apart)."""
    phase = 2 * np.pi * np.arange(rows)[:, None] / rows + np.array([0.0, 2.0, 4.0]) * np.pi / 3
    return mech.inputs + TRAJECTORY_AMPLITUDE * np.sin(phase)


def best_of_each(runs: dict[K, Callable[[], object]], repeats: int) -> dict[K, tuple[float, object]]:
    """Smallest wall time (seconds) of ``repeats`` calls of each of ``runs`` after one
    warm-up call each, and its last result.  The calls are interleaved round by round,
    so that a burst of load from other processes falls on all of them alike.  A call's
    previous result is dropped before it runs again (a batch's result is large)."""
    last = {key: run() for key, run in runs.items()}
    best = dict.fromkeys(runs, np.inf)
    for _ in range(max(repeats, 1)):
        for key, run in runs.items():
            last[key] = None
            start = time.perf_counter()
            last[key] = run()
            best[key] = min(best[key], time.perf_counter() - start)
    return {key: (best[key], last[key]) for key in runs}


def _roots_loop(mech: Mechanism, inputs: np.ndarray) -> None:
    """The baseline: per pose, lines, invariants, generated coefficients, ``numpy.roots``."""
    d = mech.d[None]
    for row in inputs:
        P, u = mech.lines(row[None])
        np.roots(invariants.coefficients(invariants.invariants(P, u, d))[0, ::-1])


def _solve_loop(mech: Mechanism, inputs: np.ndarray) -> None:
    for row in inputs:
        solve(mech, row)


def _distances(t: np.ndarray, P: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
    return distance_equations(P, u, d, t)[0]


def _jacobian(t: np.ndarray, P: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
    return distance_equations(P, u, d, t)[1]


def _fsolve_track(fsolve: Callable, mech: Mechanism, inputs: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, int]:
    """Track one mode along ``inputs`` from the travels ``start``: each call starts at the
    previous row's solution.  Returns the travels (N, 3) and the number of calls that
    did not report convergence."""
    out = np.empty((inputs.shape[0], 3))
    failed = 0
    t = start
    for k, row in enumerate(inputs):
        P, u = mech.lines(row)
        t, _, ier, _ = fsolve(_distances, t, args=(P, u, mech.d), fprime=_jacobian, full_output=True)
        failed += ier != 1
        out[k] = t
    return out, failed


def _rational(value: float) -> sympy.Rational:
    import sympy

    f = Fraction(float(value)).limit_denominator(DENOMINATOR)
    return sympy.Rational(f.numerator, f.denominator)


def _sympy_equations(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> tuple[list, tuple]:
    """The three distance equations ``|B_i - B_j|^2 - d_k^2`` in ``t1, t2, t3`` over rationals."""
    import sympy

    t = sympy.symbols("t1 t2 t3")
    B = [[_rational(P[i, c]) + t[i] * _rational(u[i, c]) for c in range(3)] for i in range(3)]
    f = [
        sympy.expand(sum((B[i][c] - B[j][c]) ** 2 for c in range(3)) - _rational(d[k]) ** 2)
        for k, (i, j) in enumerate(SIDES)
    ]
    return f, t


def dixon_roots(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Roots ``t2`` of one problem by the Dixon resultant: ``t1, t3`` eliminated from the
    distance equations, the determinant of the Dixon matrix with its zero rows and
    columns removed, then ``nroots``.  Needs SymPy."""
    import sympy
    from sympy.polys.multivariate_resultants import DixonResultant

    f, (t1, t2, t3) = _sympy_equations(P, u, d)
    dixon = DixonResultant(f, [t1, t3])
    matrix = dixon.delete_zero_rows_and_columns(dixon.get_dixon_matrix(dixon.get_dixon_polynomial()))
    return np.array(sympy.Poly(matrix.det(method="berkowitz"), t2).nroots(), dtype=complex)


def resultant_roots(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Roots ``t2`` of one problem by ``sympy.resultant`` twice (``t1`` from ``f12, f31``,
    then ``t3`` with ``f23``), then ``nroots``.  Needs SymPy."""
    import sympy

    (f12, f23, f31), (t1, t2, t3) = _sympy_equations(P, u, d)
    return np.array(sympy.Poly(sympy.resultant(sympy.resultant(f12, f31, t1), f23, t3), t2).nroots(), dtype=complex)


def _root_error(found: np.ndarray, reference: np.ndarray) -> float:
    """Largest distance from a root in ``found`` to the nearest in ``reference``."""
    return float(np.max(np.min(np.abs(found[:, None] - reference[None, :]), axis=1)))


def _symbolic_row(method: str, route: Callable, mech: Mechanism, inputs: np.ndarray) -> Row:
    """Time ``route`` once per pose (no repeats), and compare its roots with the NumPy batch's."""
    if inputs.shape[0] == 0:
        return Row(method, 0, None, None, _ROOTS, "not run (0 poses asked)")
    try:
        import sympy
    except ImportError:
        return Row(method, 0, None, None, _ROOTS, "skipped: SymPy is not installed (pip install sympy)")
    reference = solve_batch(mech, inputs, engine="numpy").roots
    P, u = mech.lines(inputs)
    route(P[0], u[0], mech.d)  # warm-up: SymPy's caches and imports
    sympy.core.cache.clear_cache()
    total, error, degree = 0.0, 0.0, set()
    for k in range(inputs.shape[0]):
        start = time.perf_counter()
        roots = route(P[k], u[k], mech.d)
        total += time.perf_counter() - start
        sympy.core.cache.clear_cache()
        error = max(error, _root_error(roots, reference[k]))
        degree.add(roots.size)
    return Row(
        method,
        inputs.shape[0],
        total / inputs.shape[0],
        None,
        _ROOTS,
        f"exact rationals (limit_denominator({DENOMINATOR})), degree {'/'.join(map(str, sorted(degree)))} "
        f"in t2; roots within {error:.1e} of the float octic's; SymPy {sympy.__version__}",
    )


def _fsolve_run(mech: Mechanism, rows: int) -> Callable[[], tuple[np.ndarray, int]] | None:
    """The ``fsolve`` tracking of one mode along the trajectory, from the first mode
    of its first row; ``None`` without SciPy."""
    try:
        from scipy.optimize import fsolve
    except ImportError:
        return None
    path = trajectory_inputs(mech, rows)
    start = solve(mech, path[0]).poses[0].t
    return lambda: _fsolve_track(fsolve, mech, path, start)


def _fsolve_row(mech: Mechanism, rows: int, seconds: float, travels: np.ndarray, failed: int) -> Row:
    P, u = mech.lines(trajectory_inputs(mech, rows))
    d = np.broadcast_to(mech.d, (rows, 3))
    residual = np.max(polish_travels(P, u, d, travels, steps=0)[2])  # no step: the side residuals
    return Row(
        _FSOLVE,
        rows,
        seconds / rows,
        None,
        "1 pose (the tracked mode)",
        f"smooth closed trajectory l = l0 + {TRAJECTORY_AMPLITUDE} sin(2 pi s + 0, 120, 240 deg), "
        f"{rows} steps (not the random inputs); analytic Jacobian; largest residual {residual:.1e}; "
        f"{failed} call(s) not converged; SciPy {machine()['scipy']}",
    )


def _batch_note(result: BatchResult) -> str:
    return f"mean {result.n_real.mean():.2f} real modes per pose, largest residual " f"{np.nanmax(result.residual):.1e}"


def run_benchmarks(sizes: Sizes = FULL, seed: int = SEED, progress: Callable[[str], None] | None = None) -> list[Row]:
    """Measure every method (see the module's docstring); ``progress`` is told what
    runs next.  Rows: the compiled batch, the NumPy batch, the ``solve`` loop, the
    ``numpy.roots`` loop (the baseline, ratio 1), ``fsolve``, the Dixon resultant,
    ``sympy.resultant``.  The fast five are timed together by :func:`best_of_each`."""
    say = progress or (lambda _: None)
    mech = load_mechanism(MECHANISM)
    inputs = random_inputs(mech, max(sizes.compiled, sizes.numpy, sizes.loop, sizes.dixon, sizes.resultant), seed)
    x_compiled, x_numpy, x_loop = inputs[: sizes.compiled], inputs[: sizes.numpy], inputs[: sizes.loop]
    runs = {
        "numpy": lambda: solve_batch(mech, x_numpy, engine="numpy"),
        "solve": lambda: _solve_loop(mech, x_loop),
        "roots": lambda: _roots_loop(mech, x_loop),
    }
    if compiled.AVAILABLE:
        runs["compiled"] = lambda: solve_batch(mech, x_compiled, engine="compiled")
    fsolve_run = _fsolve_run(mech, sizes.loop)
    if fsolve_run is not None:
        runs["fsolve"] = fsolve_run
    say(f"batches, solve loop, numpy.roots loop, fsolve ({sizes.repeats} round(s), interleaved)")
    timed = best_of_each(runs, sizes.repeats)

    baseline = timed["roots"][0] / len(x_loop)
    rows = []
    if compiled.AVAILABLE:
        seconds, result = timed["compiled"]
        rows.append(Row(_COMPILED, len(x_compiled), seconds / len(x_compiled), None, _ALL, _batch_note(result)))
    else:
        rows.append(Row(_COMPILED, 0, None, None, _ALL, "skipped: the compiled extension is not built"))
    seconds, result = timed["numpy"]
    rows.append(
        Row('solve_batch(engine="numpy")', len(x_numpy), seconds / len(x_numpy), None, _ALL, _batch_note(result))
    )
    rows.append(Row("solve(mech, l), one call per pose", len(x_loop), timed["solve"][0] / len(x_loop), None, _ALL))
    rows.append(
        Row(
            "numpy.roots loop (baseline)",
            len(x_loop),
            baseline,
            None,
            _ROOTS,
            "per pose: lines, invariants, generated coefficients, numpy.roots",
        )
    )
    if fsolve_run is None:
        rows.append(Row(_FSOLVE, 0, None, None, "1 pose", "skipped: SciPy is not installed (pip install scipy)"))
    else:
        seconds, (travels, failed) = timed["fsolve"]
        rows.append(_fsolve_row(mech, sizes.loop, seconds, travels, failed))

    say("Dixon resultant")
    rows.append(_symbolic_row("SymPy DixonResultant, det, nroots", dixon_roots, mech, inputs[: sizes.dixon]))
    say("sympy.resultant")
    rows.append(_symbolic_row("sympy.resultant twice, nroots", resultant_roots, mech, inputs[: sizes.resultant]))
    return [row if row.seconds is None else replace(row, ratio=row.seconds / baseline) for row in rows]


def find_modes_every_branch(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> list:
    """The NumPy path with the direct decision skipped: step 5 (all 32 starts) on every row."""
    pre = precondition(P, u, d)
    roots, rows, _ = octic_roots(pre, np.arange(P.shape[0]), False)
    Q, d_unit = pre.Q[rows], pre.d[rows]
    starts = branch_starts(roots, invariants.invariants(Q, u[rows], d_unit))
    return every_branch(Q, u[rows], d_unit, starts, coordinate_error(pre, rows))


def time_split(sizes: Sizes = FULL, seed: int = SEED) -> list[Stage]:
    """Where the time of each batch engine goes, per pose, on one chunk of the same
    random inputs (up to ``batch.CHUNK`` rows), and what the rows that leave the
    direct path cost.

    NumPy: the lines, the preconditioning, the invariants and generated coefficients,
    the companion eigenvalues, the branch starts, Newton with Kantorovich's test on
    the 8 candidates of every row, the rest of ``find_modes`` (classification,
    polishing on the user's lines, sorting), the rows that need every branch or the
    exact path, and the batch wrapper (joints, ``B``, concatenation).  Compiled: the
    lines, the C call on the rows it decides, the rows it hands to the exact path,
    and the wrapper.  The numpy.roots loop (on ``sizes.loop`` of the rows): its four
    stages.  Every piece is timed by :func:`best_of_each`, so the differences compare
    times taken in the same rounds."""
    mech = load_mechanism(MECHANISM)
    x = random_inputs(mech, min(sizes.numpy, CHUNK), seed)
    n = x.shape[0]
    P, u = mech.lines(x)
    d = np.broadcast_to(mech.d, (n, 3))
    pre = precondition(P, u, d)
    inv = invariants.invariants(pre.Q, u, pre.d)
    a = invariants.coefficients(inv)
    roots = batched_roots(a)
    starts = branch_starts(roots, inv)
    first = best_start(starts, inv).reshape(-1, 3)
    rep = np.repeat(np.arange(n), 8)
    q_error = np.zeros(n * 8)
    numpy_modes = find_modes(P, u, d)
    direct = np.flatnonzero(numpy_modes.path == PATH_DIRECT)
    others = f"rows off the direct path ({n - direct.size} of {n}: every branch or the exact path)"

    loop = x[: sizes.loop]
    loop_lines = [mech.lines(r[None]) for r in loop]
    loop_inv = [invariants.invariants(Pr, ur, d[:1]) for Pr, ur in loop_lines]
    loop_a = [invariants.coefficients(i)[0, ::-1] for i in loop_inv]
    numpy_stages = {
        "preconditioning": lambda: precondition(P, u, d),
        "invariants, octic coefficients (generated)": lambda: invariants.coefficients(
            invariants.invariants(pre.Q, u, pre.d)
        ),
        "roots (companion eigenvalues)": lambda: batched_roots(a),
        "branch starts (generated conics, complex)": lambda: best_start(branch_starts(roots, inv), inv),
        "Newton and Kantorovich's test, 8 candidates": lambda: kantorovich.refine(
            pre.Q[rep], u[rep], pre.d[rep], first, q_error
        ),
    }
    loop_stages = {
        "lines P, u": lambda: [mech.lines(r[None]) for r in loop],
        "invariants": lambda: [invariants.invariants(Pr, ur, d[:1]) for Pr, ur in loop_lines],
        "octic coefficients (generated, on 1 row)": lambda: [invariants.coefficients(i) for i in loop_inv],
        "numpy.roots": lambda: [np.roots(c) for c in loop_a],
    }
    runs = {
        "lines": lambda: mech.lines(x),
        **{("numpy", name): run for name, run in numpy_stages.items()},
        "modes": lambda: find_modes(P, u, d),
        "modes direct": lambda: find_modes(P[direct], u[direct], d[direct]),
        "total": lambda: solve_batch(mech, x, engine="numpy"),
        "loop": lambda: _roots_loop(mech, loop),
        **{("loop", name): run for name, run in loop_stages.items()},
    }
    if compiled.AVAILABLE:
        compiled_modes = compiled.find_modes_compiled(P, u, d)
        c_exact = np.flatnonzero(compiled_modes.path == PATH_EXACT)
        runs |= {
            "c call": lambda: compiled.find_modes_compiled(P, u, d),
            "c exact": lambda: find_modes(P[c_exact], u[c_exact], d[c_exact], exact_rows=np.arange(c_exact.size)),
            "c total": lambda: solve_batch(mech, x, engine="compiled", threads=1),  # the C call's one thread
        }
    t = {key: seconds for key, (seconds, _) in best_of_each(runs, sizes.repeats).items()}

    stages = sum(t["numpy", name] for name in numpy_stages)
    modes_direct = t["modes direct"] * n / max(direct.size, 1)
    split = [
        ("lines P, u", t["lines"]),
        *((name, t["numpy", name]) for name in numpy_stages),
        ("rest of find_modes (classification, polish on the user's lines, order)", modes_direct - stages),
        (others, t["modes"] - modes_direct),
        ("batch wrapper (joints, B, concatenation)", t["total"] - t["modes"] - t["lines"]),
    ]
    # stages found by subtraction can come out below zero in the noise: shown as zero
    out = [Stage("numpy", stage, max(s, 0.0) / n, max(s, 0.0) / t["total"]) for stage, s in split]
    if compiled.AVAILABLE:
        exact = t["c exact"] if c_exact.size else 0.0
        each = f", {_duration(exact / c_exact.size)} each" if c_exact.size else ""
        branches = int(np.sum(compiled_modes.path == PATH_BRANCHES))
        for stage, s in (
            ("lines P, u", t["lines"]),
            (
                f"C call (precondition, octic, Aberth, branches, Newton, Kantorovich, polish; "
                f"{branches} of {n} rows by every branch)",
                t["c call"] - exact,
            ),
            (f"rows sent to the exact path ({c_exact.size} of {n}{each})", exact),
            ("batch wrapper (joints, B, concatenation)", t["c total"] - t["c call"] - t["lines"]),
        ):
            out.append(Stage("compiled", stage, max(s, 0.0) / n, max(s, 0.0) / t["c total"]))
    out += [
        Stage("numpy.roots loop", name, t["loop", name] / len(loop), t["loop", name] / t["loop"])
        for name in loop_stages
    ]
    few = min(EXACT_ROWS, n)  # what one row costs on each fallback, whether or not any row needed it
    fallbacks = {
        "every branch (32 Newton starts), NumPy": lambda: [
            find_modes_every_branch(P[k : k + 1], u[k : k + 1], d[k : k + 1]) for k in range(few)
        ],
        "exact path (certify.certify_problem, python-flint)": lambda: [
            certify_problem(P[k], u[k], d[k]) for k in range(few)
        ],
        "proof of the 8 zeros (certify.certify_zeros, --certify)": lambda: find_modes(
            P[:few], u[:few], d[:few], certify_all=True
        ),
    }
    for name, (seconds, _) in best_of_each(fallbacks, 1).items():
        out.append(Stage("one row", f"{name}, per row (on {few} rows)", seconds / few, 0.0))
    return out


def _fold_draws(rows: int, w: np.ndarray, tiny: bool) -> Draws:
    """The sweep's folds exactly at the fold (side 1 the distance of lines 1 and 2: a double
    mode), with ``A[1, 1] = TINY_ENTRY`` when ``tiny`` (off the paper base, by a hair)."""
    draws = FAMILIES["folds"](np.arange(rows), w)
    A = draws.A.copy()
    if tiny:
        A[:, 1, 1] = TINY_ENTRY
    return replace(draws, A=A, side_shift=np.zeros(rows))


def exact_path_designs(rows: int, seed: int = SEED) -> dict[str, list[Mechanism]]:
    """``rows`` designs of each family whose rows the float path hands to the exact path
    (the adversarial run's slow ones): folds exactly at the fold, the same with a
    ``TINY_ENTRY`` in the base, and the sweep's near-parallel axes with ``t`` actuated."""
    rng = np.random.default_rng(seed)
    folds, tiny = (_fold_draws(rows, rng.random((rows, DRAWS)), tiny) for tiny in (False, True))
    near = FAMILIES["near-parallel"](np.arange(4 * rows), rng.random((4 * rows, DRAWS)))
    drawn = {
        "folds at the fold (a double mode)": (folds, np.arange(rows)),
        f"folds at the fold, A[1, 1] = {TINY_ENTRY:g}": (tiny, np.arange(rows)),
        "near-parallel axes (1e-3 ... 1e-9 rad), t actuated": (near, np.flatnonzero(near.actuated == "t")[:rows]),
    }
    designs = {}
    for family, (draws, keep) in drawn.items():
        d = problems(draws)[2]
        designs[family] = [draws.mechanism(k, d[k]) for k in keep]
    return designs


def exact_latency(rows: int, seed: int = SEED) -> list[Latency]:
    """One ``solve`` call, timed, on each of :func:`exact_path_designs`: per family, the
    times of the calls that took the exact path (``certified`` or ``undecided``, which only
    the exact path sets without ``--certify``).  python-flint is loaded before the first."""
    designs = exact_path_designs(rows, seed)
    solve(next(iter(designs.values()))[0])  # the warm-up: python-flint's import is not a row's latency
    out = []
    for family, mechs in designs.items():
        seconds = []
        for mech in mechs:
            start = time.perf_counter()
            solution = solve(mech)
            elapsed = time.perf_counter() - start
            if solution.certified or solution.undecided:
                seconds.append(elapsed)
        out.append(Latency(family, len(mechs), tuple(sorted(seconds))))
    return out


def format_latency(latencies: Sequence[Latency]) -> str:
    """The exact path's latency as a Markdown table: a row per family, then all of them."""
    every = Latency("all", sum(x.designs for x in latencies), tuple(sorted(s for x in latencies for s in x.seconds)))
    names = " | ".join(f"p{q}" if q != 50 else "median" for q in QUANTILES)
    lines = [
        f"| family | designs | took the exact path | min | {names} | max |",
        "|---|---:|---:|---:|" + "---:|" * len(QUANTILES) + "---:|",
    ]
    for x in [*latencies, every]:
        if x.seconds:
            times = [x.seconds[0], *(x.quantile(q) for q in QUANTILES), x.seconds[-1]]
            cells = " | ".join(_duration(t) for t in times)
        else:
            cells = " | ".join(["-"] * (len(QUANTILES) + 2))
        lines.append(f"| {x.family} | {x.designs} | {len(x.seconds)} | {cells} |")
    return "\n".join(lines)


def _duration(seconds: float) -> str:
    """``seconds`` with a unit."""
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if abs(seconds) >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds / 1e-9:.3g} ns"


def format_rows(rows: Sequence[Row]) -> str:
    """The methods as a Markdown table."""
    lines = [
        "| method | poses | time per pose | ratio to numpy.roots loop | each pose gets | note |",
        "|---|---:|---:|---:|---|---|",
    ]
    for r in rows:
        time_text = "skipped" if r.seconds is None else _duration(r.seconds)
        ratio = "" if r.ratio is None else f"{r.ratio:.3g}"
        lines.append(f"| {r.method} | {r.poses} | {time_text} | {ratio} | {r.output} | {r.note} |")
    return "\n".join(lines)


def format_split(stages: Sequence[Stage]) -> str:
    """The time split as a Markdown table."""
    lines = ["| engine | stage | time per pose | share |", "|---|---|---:|---:|"]
    lines += [f"| {s.engine} | {s.stage} | {_duration(s.seconds)} | {100 * s.share:.0f} % |" for s in stages]
    return "\n".join(lines)


def command_line(sizes: Sizes, seed: int) -> str:
    """The ``ppsfda bench`` command that repeats a run of these sizes."""
    return (
        f"ppsfda bench --rows {sizes.compiled} {sizes.numpy} --loops {sizes.loop} --dixon {sizes.dixon} "
        f"--resultant {sizes.resultant} --repeats {sizes.repeats} --latency {sizes.latency} "
        f"--core-rows {sizes.core} --track-rows {sizes.track} --seed {seed}"
    )


def report(
    rows: Sequence[Row],
    stages: Sequence[Stage],
    sizes: Sizes,
    seed: int,
    targets: Sequence[Target] = (),
    latencies: Sequence[Latency] = (),
    core: str = "",
    tracking: str = "",
) -> str:
    """The whole report in Markdown: date, command, inputs, machine and the tables; ``core``,
    the section of :mod:`ppsfda_tools.core_bench`, and ``tracking``, that of
    :mod:`ppsfda_tools.track_bench`, last."""
    mech = load_mechanism(MECHANISM)
    facts = machine()
    return "\n".join(
        [
            "# Benchmarks",
            "",
            f"Date: {datetime.date.today().isoformat()}; command: `{command_line(sizes, seed)}`.",
            "",
            f"Inputs: {MECHANISM} (general base) at l = {tuple(float(v) for v in mech.inputs)} + U(-{NOISE:g}, {NOISE:g}) "
            f"per joint, seed {seed}, the same rows for every method (fsolve: a smooth trajectory, see its note).  "
            f"Best of {sizes.repeats} repeat(s) after a warm-up (the SymPy rows: one run per pose).",
            "",
            "Machine:",
            "",
            *(f"- {key}: {value}" for key, value in facts.items()),
            "",
            format_rows(rows),
            "",
            f"Where the time goes, per pose, on {min(CHUNK, sizes.numpy)} rows (one chunk of the same inputs):",
            "",
            format_split(stages),
            "",
            *(
                [
                    "The exact path's latency: the wall time of one `solve` call (`solve` notes \"every real mode "
                    'proved by the exact path", or undecided; the batch field `certified`), on designs whose row '
                    "the float path hands to it (python-flint loaded first):",
                    "",
                    format_latency(latencies),
                    "",
                ]
                if latencies
                else []
            ),
            *(
                [
                    'The speed targets (issue "Fast at every size"), measured in the same run:',
                    "",
                    format_targets(list(targets)),
                    "",
                ]
                if targets
                else []
            ),
            *([core, ""] if core else []),
            *([tracking, ""] if tracking else []),
        ]
    )


@click.command("bench")
@click.option(
    "--rows",
    nargs=2,
    type=click.IntRange(1),
    default=None,
    metavar="COMPILED NUMPY",
    help=f"Rows of the compiled and NumPy batches [{FULL.compiled} {FULL.numpy}].",
)
@click.option(
    "--loops",
    type=click.IntRange(1),
    default=None,
    help=f"Calls of the solve, numpy.roots and fsolve loops [{FULL.loop}].",
)
@click.option("--dixon", type=click.IntRange(0), default=None, help=f"Poses by the Dixon resultant [{FULL.dixon}].")
@click.option("--resultant", type=click.IntRange(0), default=None, help=f"Poses by sympy.resultant [{FULL.resultant}].")
@click.option("--repeats", type=click.IntRange(1), default=None, help=f"Best of this many [{FULL.repeats}].")
@click.option(
    "--latency",
    type=click.IntRange(0),
    default=None,
    help=f"Designs of each exact-path family, one solve call each [{FULL.latency}].",
)
@click.option(
    "--core-rows",
    type=click.IntRange(0),
    default=None,
    help=f"Rows of each order of the C core against 7746e0a, both built now; 0: not run [{FULL.core}].",
)
@click.option(
    "--track-rows",
    type=click.IntRange(0),
    default=None,
    help=f"Rows of the certified tracking section (a tick against a solve, track against matching); 0: not run "
    f"[{FULL.track}].",
)
@click.option("--seed", type=click.IntRange(min=0), default=SEED, show_default=True, help="Seed of the random inputs.")
@click.option("--quick", is_flag=True, help="A short run (seconds): small sizes, one repeat.")
@click.option(
    "--markdown",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    metavar="PATH",
    help="Also write the report (machine, date, command, tables) to PATH.",
)
def bench_command(
    rows: tuple[int, int] | None,
    loops: int | None,
    dixon: int | None,
    resultant: int | None,
    repeats: int | None,
    latency: int | None,
    core_rows: int | None,
    track_rows: int | None,
    seed: int,
    quick: bool,
    markdown: Path | None,
) -> None:
    """Time per pose of every FDA method on the same inputs of Example 1, and the ratio
    to a numpy.roots loop measured in the same run."""
    sizes = QUICK if quick else FULL
    given = {
        "compiled": rows[0] if rows else None,
        "numpy": rows[1] if rows else None,
        "loop": loops,
        "dixon": dixon,
        "resultant": resultant,
        "repeats": repeats,
        "latency": latency,
        "core": core_rows,
        "track": track_rows,
    }
    sizes = replace(sizes, **{key: value for key, value in given.items() if value is not None})
    if markdown is not None:
        with refusals():  # before the work, not after it
            check_outputs([(markdown, "--markdown")])
    measured = run_benchmarks(sizes, seed, progress=lambda name: click.echo(f"measuring: {name}", err=True))
    click.echo("measuring: time split", err=True)
    stages = time_split(sizes, seed)
    click.echo("measuring: targets", err=True)
    mech = load_mechanism(MECHANISM)
    inputs = random_inputs(mech, max(sizes.compiled, sizes.loop), seed)
    targets = measure_targets(inputs, min(sizes.compiled, CHUNK * 5), sizes.loop, sizes.process, sizes.repeats)
    click.echo("measuring: the exact path's latency", err=True)
    latencies = exact_latency(sizes.latency, seed) if sizes.latency else []
    click.echo("measuring: the C core against 7746e0a", err=True)
    from ppsfda_tools.core_bench import format_core, run_core_bench  # it imports this module

    core = format_core(run_core_bench(sizes.core, sizes.repeats, seed), targets)
    click.echo("measuring: certified tracking", err=True)
    from ppsfda_tools.track_bench import format_track, run_track_bench  # it imports this module

    tracking = format_track(run_track_bench(sizes.track, sizes.repeats, seed))
    text = report(measured, stages, sizes, seed, targets, latencies, core, tracking)
    click.echo(text)
    if markdown is not None:
        with refusals():
            write_output(markdown, "--markdown", lambda path: path.write_text(text, encoding="utf-8"))
