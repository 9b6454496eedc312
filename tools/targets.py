"""The speed targets of the issue "Fast at every size", measured in one run.

Every figure is a time per pose on random Example 1 inputs (the bench's), measured
here beside its baseline, so that the ratios compare times of the same run:

- the C core alone (``engine.compiled.solve_inputs``, one thread: lines, all 8 roots,
  every real pose polished with its residual, ``t``, ``l``, ``B``), on random rows
  and on rows in sweep order (a raster over two inputs);
- ``solve_batch(..., threads=1)`` and its ratio to a bare ``numpy.roots`` loop given
  the coefficients (the coefficients of every row are computed before the loop is
  timed);
- ``solve_batch`` on 2 threads against 1 (the speed-up);
- the whole process ``ppsfda batch`` on ``Sizes.process`` rows (reading the ``.npy``,
  solving, writing the ``.npz``; the best of 3 processes), per pose, against the same
  ``numpy.roots`` loop;
- the NumPy engine; one ``solve`` from the Python API; ``ppsfda solve FILE`` as a
  process against ``python -c "import numpy, click"``; ``make derive`` (when the
  derive extra is installed).

A target is met or missed by the numbers of this run; nothing here is a test.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.api.solve import solve
from ppsfda_fast.engine import compiled, invariants
from ppsfda_fast.model.mechanism import Mechanism, load_mechanism


@dataclass(frozen=True)
class Target:
    """One target: what was measured, the goal, and whether this run met it."""

    name: str
    measured: float
    goal: float
    unit: str  # "µs", "x" (a ratio to reach at least), "s"
    at_least: bool  # the goal is a floor (ratios), not a ceiling (times)
    note: str = ""

    @property
    def met(self) -> bool:
        return self.measured >= self.goal if self.at_least else self.measured <= self.goal


def _best(run: Callable[[], object], repeats: int) -> float:
    run()
    best = np.inf
    for _ in range(max(repeats, 1)):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def sweep_inputs(mech: Mechanism, rows: int) -> np.ndarray:
    """A raster over the first two inputs around the mechanism's (the third fixed): rows in
    sweep order, each next to the previous one."""
    side = max(int(np.sqrt(rows)), 2)
    a = np.linspace(-1.0, 1.0, side)
    grid = np.stack(np.meshgrid(a, a, indexing="ij"), axis=-1).reshape(-1, 2)[:rows]
    return mech.inputs + np.column_stack([grid, np.zeros(len(grid))])


def _process_seconds(args: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    return time.perf_counter() - start


def measure_targets(inputs: np.ndarray, rows: int, loop: int, process_rows: int, repeats: int) -> list[Target]:
    """Every target on the bench's random ``inputs`` (``rows`` for the batches, ``loop`` for
    the loops, ``process_rows`` for the whole-process batch)."""
    mech = load_mechanism("example1")
    x = inputs[:rows]
    w, z = mech.axes()
    P, u = mech.lines(inputs[:loop])
    coefficients = invariants.coefficients(invariants.invariants(P, u, np.broadcast_to(mech.d, (loop, 3))))
    roots_loop = _best(lambda: [np.roots(c[::-1]) for c in coefficients], repeats) / loop
    out = []
    if compiled.AVAILABLE:

        def core(values: np.ndarray) -> Callable[[], object]:
            return lambda: compiled.solve_inputs(mech.A, w, z, mech.d, False, False, values, 1)

        random_core = _best(core(x), repeats) / len(x)
        sweep_core = _best(core(sweep_inputs(mech, len(x))), repeats) / len(x)
        one = _best(lambda: solve_batch(mech, x, engine="compiled", threads=1), repeats) / len(x)
        two = _best(lambda: solve_batch(mech, x, engine="compiled", threads=2), repeats) / len(x)
        out += [
            Target("C core, random rows, 1 thread", random_core * 1e6, 0.6, "µs", False),
            Target("C core, rows in sweep order, 1 thread", sweep_core * 1e6, 0.4, "µs", False),
            Target("solve_batch(threads=1)", one * 1e6, 1.0, "µs", False),
            Target(
                "solve_batch(threads=1) against the numpy.roots loop",
                roots_loop / one,
                30.0,
                "x",
                True,
                f"numpy.roots loop given the coefficients: {roots_loop * 1e6:.3g} µs per octic",
            ),
            Target("solve_batch, 2 threads against 1", one / two, 1.8, "x", True, f"2 threads: {two * 1e6:.3g} µs"),
        ]
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "inputs.npy"
            big = mech.inputs + np.random.default_rng(1).uniform(-1.0, 1.0, (process_rows, 3))
            np.save(path, big)
            batch = [
                sys.executable,
                "-m",
                "ppsfda_fast",
                "batch",
                "example1",
                "--inputs",
                str(path),
                "--out",
                str(Path(tmp) / "out.npz"),
            ]
            seconds = min(_process_seconds(batch) for _ in range(3)) / process_rows  # best of 3, as the starts below
        out.append(
            Target(
                f"whole process `ppsfda batch`, {process_rows} rows, against the numpy.roots loop",
                roots_loop / seconds,
                15.0,
                "x",
                True,
                f"{seconds * 1e6:.3g} µs per pose",
            )
        )
    numpy_rows = x[: max(len(x) // 10, 1)]
    numpy_engine = _best(lambda: solve_batch(mech, numpy_rows, engine="numpy"), repeats) / len(numpy_rows)
    single = _best(lambda: [solve(mech, r) for r in inputs[:loop]], repeats) / loop
    out += [
        Target("NumPy engine", numpy_engine * 1e6, 15.0, "µs", False),
        Target("one solve from the Python API", single * 1e6, 30.0, "µs", False),
    ]
    bare = min(_process_seconds([sys.executable, "-c", "import numpy, click"]) for _ in range(3))
    command = min(_process_seconds([sys.executable, "-m", "ppsfda_fast", "solve", "example1"]) for _ in range(3))
    out.append(
        Target(
            '`ppsfda solve FILE` process against `python -c "import numpy, click"`',
            command / bare,
            2.0,
            "x (at most)",
            False,
            f"{command * 1e3:.0f} ms against {bare * 1e3:.0f} ms",
        )
    )
    try:
        import sympy  # noqa: F401  (the derive extra)

        with tempfile.TemporaryDirectory() as tmp:
            derive = _process_seconds([sys.executable, "-m", "ppsfda_derive", "--out", tmp])
        out.append(Target("make derive", derive, 60.0, "s", False))
    except ImportError:
        pass
    return out


def format_targets(targets: list[Target]) -> str:
    """The targets as a Markdown table."""
    lines = ["| target | measured | goal | met | note |", "|---|---:|---:|---|---|"]
    for t in targets:
        goal = f"{'>=' if t.at_least else '<='} {t.goal:g} {t.unit.split()[0]}"
        lines.append(
            f"| {t.name} | {t.measured:.3g} {t.unit.split()[0]} | {goal} | {'yes' if t.met else 'NO'} " f"| {t.note} |"
        )
    return "\n".join(lines)
