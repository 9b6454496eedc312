"""The certified tracking section of ``ppsfda bench`` (issue 20's targets; no test on time).

(a) One certified tick: Example 1 along the bench's smooth closed trajectory
(:func:`ppsfda_tools.bench.trajectory_inputs`), one ``ppsfda_track_step`` per row in C
(``ppsfda_track_inputs``, :func:`ppsfda_fast.engine.compiled.track_steps`), against one full
C solve per row (``ppsfda_solve_inputs`` on one thread: every mode, verified) on the bench's
random rows and on the same trajectory.  Target: a tick costs at most
:data:`TICK_TARGET` of a full C solve on random rows.  For scale, one call of
:func:`ppsfda_fast.api.solve.solve` (the Python API, at most :data:`SOLVE_CALLS` rows).

(b) ``track`` on many steps: :func:`ppsfda_fast.api.track.track` (row 0 solved whole, then
the certified steps in C) against solving every row and matching the modes by the nearest
pose (:func:`ppsfda_tools.nearest_track.nearest_track`, how ``ppsfda track`` worked
before), on the same trajectory; and the whole ``ppsfda track`` command on those rows, in a
subprocess (interpreter start, reading the CSV, tracking, writing the JSON: everything the
user waits for), against the same in-process matching, which reads and writes nothing (so
the command's ratio is a lower bound of its speed-up over the old command), with two of
its parts timed in process: reading the CSV (:func:`ppsfda_fast.model.readers.read_inputs`)
and writing the JSON (:func:`ppsfda_fast.api.track.write_track_json`).  Target: at least
:data:`SPEEDUP_TARGET` times faster.

Every time is the best of ``repeats`` after a warm-up, the runs interleaved
(:func:`ppsfda_tools.bench.best_of_each`), all in the same process.
"""

from __future__ import annotations

import io
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ppsfda_fast.api.solve import solve
from ppsfda_fast.api.track import track, write_track_json
from ppsfda_fast.engine import cga_path, compiled
from ppsfda_fast.engine.track_step import enclose
from ppsfda_fast.generated.contracts import TRACK_CONTINUED
from ppsfda_fast.model.mechanism import Mechanism, load_mechanism
from ppsfda_fast.model.readers import read_inputs
from ppsfda_tools.bench import _duration, best_of_each, random_inputs, trajectory_inputs

#: a certified tick's cost, at most this share of a full solve's (issue 20)
TICK_TARGET = 0.10
#: ``track``'s certified steps, at least this many times faster than solving and matching
SPEEDUP_TARGET = 10.0
#: the most rows of (a) timed by one ``solve`` call each
SOLVE_CALLS = 200
#: the fields a full solve writes in (a): every mode's joints, vertices and residuals
_SOLVE_FIELDS = ("roots", "n_real", "t", "l", "B", "residual")


@dataclass(frozen=True)
class TrackBench:
    """Seconds per row of each run (``None``: not run, ``note`` says why)."""

    rows: int
    tick: float | None  # one certified step in C along the trajectory
    solve_random: float | None  # one full C solve, random rows
    solve_trajectory: float | None  # one full C solve, the trajectory's rows
    solve_call: float | None  # one call of api.solve (random rows)
    track: float | None  # api.track, per step
    matched: float | None  # solve_batch and nearest-pose matching, per step
    command: float | None  # the whole ppsfda track command (a subprocess), per step
    read: float | None  # the command's reading of the CSV, per row
    write: float | None  # the command's writing of the JSON, per step
    substeps: float  # mean sub-steps of a tick
    note: str = ""

    @property
    def tick_share(self) -> float | None:
        """A tick's time over a full solve's on random rows."""
        return None if self.tick is None or not self.solve_random else self.tick / self.solve_random

    @property
    def speedup(self) -> float | None:
        """Solve-and-match's time over the certified track's."""
        return None if self.matched is None or not self.track else self.matched / self.track

    @property
    def command_speedup(self) -> float | None:
        """Solve-and-match's time over the whole ``ppsfda track`` command's."""
        return None if self.matched is None or not self.command else self.matched / self.command


def _solve_rows(mech: Mechanism, inputs: np.ndarray) -> None:
    w, z = mech.axes()
    cga = cga_path.uses_cga(mech, "auto")
    compiled.solve_inputs(mech.A, w, z, mech.d, mech.actuated == "t", cga, inputs, 1, _SOLVE_FIELDS)


def _track_command(inputs: Path, out: Path) -> None:
    """``ppsfda track example1 --inputs INPUTS --out OUT`` in a fresh interpreter."""
    command = [sys.executable, "-m", "ppsfda_fast", "track", "example1", "--inputs", str(inputs), "--out", str(out)]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)


def run_track_bench(rows: int, repeats: int, seed: int) -> TrackBench:
    """Measure (a) and (b) of the module's docstring on ``rows`` rows (0: nothing run)."""
    if rows < 2 or not compiled.AVAILABLE:
        why = "fewer than 2 rows asked" if rows < 2 else "the compiled extension is not built"
        return TrackBench(rows, None, None, None, None, None, None, None, None, None, float("nan"), f"not run: {why}")
    mech = load_mechanism("example1")
    path, noise = trajectory_inputs(mech, rows), random_inputs(mech, rows, seed)
    with tempfile.TemporaryDirectory(prefix="ppsfda-track-bench-") as folder:
        csv = Path(folder) / "trajectory.csv"
        np.savetxt(csv, path, fmt="%.17g", delimiter=",", header="l1,l2,l3", comments="")  # the doubles exactly
        return _run(mech, path, noise, csv, repeats)


def _run(mech: Mechanism, path: np.ndarray, noise: np.ndarray, csv: Path, repeats: int) -> TrackBench:
    """(a) and (b) on the trajectory ``path`` (also in ``csv``) and the random rows ``noise``."""
    rows = len(path)
    first = track(mech, path[:1], engine="compiled")
    passive0 = (first.t if mech.actuated == "l" else first.l)[0]
    P0, u0 = mech.lines(path[0])
    radius0 = enclose(P0, u0, mech.d, passive0)
    whole = track(mech, path, engine="compiled")  # the document the command writes
    runs = {
        "tick": lambda: compiled.track_steps(mech, path[0], passive0, radius0, path[1:]),
        "solve_random": lambda: _solve_rows(mech, noise),
        "solve_trajectory": lambda: _solve_rows(mech, path),
        "solve_call": lambda: [solve(mech, x) for x in noise[:SOLVE_CALLS]],
        "track": lambda: track(mech, path, engine="compiled"),
        "command": lambda: _track_command(csv, csv.with_suffix(".json")),
        "read": lambda: read_inputs(csv, mech.actuated),
        "write": lambda: write_track_json(whole, mech, io.StringIO()),
    }
    try:
        from ppsfda_tools.nearest_track import nearest_track
    except ImportError:  # the baseline is not there: said so
        nearest_track = None
    else:
        runs["matched"] = lambda: nearest_track(mech, path)
    timed = best_of_each(runs, repeats)
    steps = timed["tick"][1]
    continued = int(np.sum(steps["status"] == TRACK_CONTINUED))
    note = f"{continued} of {rows - 1} ticks continued"
    if nearest_track is None:
        note += "; solve-and-match not run: ppsfda_tools.nearest_track is missing"
    per_row = {key: seconds / rows for key, (seconds, _) in timed.items()}
    per_row["solve_call"] = timed["solve_call"][0] / min(rows, SOLVE_CALLS)
    return TrackBench(
        rows,
        timed["tick"][0] / (rows - 1),
        per_row["solve_random"],
        per_row["solve_trajectory"],
        per_row["solve_call"],
        per_row["track"],
        per_row.get("matched"),
        per_row["command"],
        per_row["read"],
        per_row["write"],
        float(np.mean(steps["substeps"])),
        note,
    )


def _time(seconds: float | None) -> str:
    return "-" if seconds is None else _duration(seconds)


def _ratio(value: float | None) -> str:
    return "-" if value is None else f"{value:.3g}"


def format_track(result: TrackBench) -> str:
    """The section in Markdown: the two comparisons, their ratios and targets."""
    if result.tick is None:
        return f"Certified tracking ({result.note})."
    share = result.tick_share
    speedup, whole = result.speedup, result.command_speedup
    lines = [
        f"Certified tracking (Example 1, a smooth closed trajectory of {result.rows} rows; {result.note}):",
        "",
        "| run | time per row | ratio |",
        "|---|---:|---:|",
        f"| one certified tick in C (ppsfda_track_inputs), mean {result.substeps:.2f} sub-steps | "
        f"{_time(result.tick)} | {_ratio(share)} of a full C solve, "
        f"{_ratio(None if not result.solve_call else result.tick / result.solve_call)} of an api.solve call |",
        f"| one full C solve (ppsfda_solve_inputs, 1 thread), random rows | {_time(result.solve_random)} | 1 |",
        f"| one full C solve, the trajectory's rows | {_time(result.solve_trajectory)} | "
        f"{_ratio(None if not result.solve_random else result.solve_trajectory / result.solve_random)} |",
        f"| one call of api.solve (Python), random rows | {_time(result.solve_call)} | "
        f"{_ratio(None if not result.solve_random else result.solve_call / result.solve_random)} |",
        f"| api.track, certified steps in C | {_time(result.track)} | {_ratio(speedup)}x faster than matching |",
        f"| the whole ppsfda track command (a subprocess: start, CSV, track, JSON) | {_time(result.command)} | "
        f"{_ratio(whole)}x faster than matching |",
        f"| the command's reading of the CSV (read_inputs), in process | {_time(result.read)} | "
        f"{_ratio(None if not result.command else result.read / result.command)} of the command |",
        f"| the command's writing of the JSON (write_track_json, to memory), in process | {_time(result.write)} | "
        f"{_ratio(None if not result.command else result.write / result.command)} of the command |",
        f"| solve_batch + nearest-pose matching (the old track; in process, no file read or written) | "
        f"{_time(result.matched)} | 1 |",
        "",
        f"Targets: a tick at most {TICK_TARGET:.0%} of a full C solve: "
        f"{'-' if share is None else ('met' if share <= TICK_TARGET else 'NOT met')} ({_ratio(share)}); "
        f"track at least {SPEEDUP_TARGET:g}x faster than solve-and-match: "
        f"{'-' if speedup is None else ('met' if speedup >= SPEEDUP_TARGET else 'NOT met')} ({_ratio(speedup)}x; "
        f"the whole command: {'-' if whole is None else ('met' if whole >= SPEEDUP_TARGET else 'NOT met')}, "
        f"{_ratio(whole)}x).",
    ]
    return "\n".join(lines)
