"""The C core against the core of commit ``7746e0a`` (issue 18), both built in the same run.

Both cores are compiled here, by the same compiler with the same flags (the
``extra_compile_args`` of the working tree's ``setup.py``), each into its own shared
library in a temporary folder under ``build/``: the old one from
``git archive 7746e0a src/libppsfda generated setup.py``, the new one from the working
tree.  Each tree's own ``setup.py`` says which of its ``src/libppsfda/*.c`` are compiled
(a tree with an ISA dispatch compiles ``dispatch.c`` and the ``isa_*.c`` wrappers, which
include ``ppsfda.c``).  A small harness (:data:`HARNESS`), compiled into each library,
fills the tree's own ``ppsfda_design`` and ``ppsfda_batch`` and calls its
``ppsfda_solve_inputs`` (the old one has no stop flag: the shim is in the harness).

Both cores solve the same rows of Example 1 on one thread, the fields ``ppsfda batch``
writes by default: random rows (``bench.random_inputs``), a raster over two inputs
(``targets.sweep_inputs``) and a smooth closed trajectory (``bench.trajectory_inputs``).
Old and new are timed round by round (``bench.best_of_each``), best of the repeats, in
one process per value of ``PPSFDA_ISA`` (``auto``, then each ISA forced), so that each
ratio compares times of the same rounds.  Each process also counts the rows the new core
hands to a fallback (status ``ROW_EXACT``, path ``PATH_BRANCHES``) and the rows where
the two cores disagree (status, number of real modes, roots).

Nothing here is a test: the figures are this run's (``ppsfda bench`` prints them as its
last section; ``python -m ppsfda_tools.core_bench`` runs this section alone).
"""

from __future__ import annotations

import ast
import ctypes
import io
import json
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import click
import numpy as np

from ppsfda_fast.api.output import DEFAULT_FIELDS
from ppsfda_fast.engine import cga_path
from ppsfda_fast.engine.compiled import BATCH_FIELDS
from ppsfda_fast.generated.contracts import ISA_ENV, ISA_NAMES, MATCH_TOL, PATH_BRANCHES, ROW_EXACT, ROW_OK
from ppsfda_fast.model.mechanism import Mechanism, load_mechanism
from ppsfda_tools.bench import FULL, MECHANISM, QUICK, SEED, _duration, best_of_each, random_inputs, trajectory_inputs
from ppsfda_tools.targets import Target, sweep_inputs

#: the core the issue's speed-ups are measured against
OLD_COMMIT = "7746e0a"
#: what the old core is built from (``git archive``)
OLD_PATHS = ("src/libppsfda", "generated", "setup.py")
#: the environment variable that forces the new core's ISA, and the values tried
ISA_VARIABLE = ISA_ENV
ISAS = ISA_NAMES
#: said of the forced ISAs when the tree's library has no ``ppsfda_isa``
NO_DISPATCH = "no dispatch in this tree (the variable is ignored)"
#: the C fields wanted: those of ``ppsfda batch``'s default output the C core writes
FIELDS = tuple(name for name in BATCH_FIELDS if name in DEFAULT_FIELDS)
#: the orders of the rows: name -> the rows of the mechanism (rows, seed)
ORDERS: dict[str, Callable[[Mechanism, int, int], np.ndarray]] = {
    "random": random_inputs,
    "raster": lambda mech, rows, seed: sweep_inputs(mech, rows),
    "trajectory": lambda mech, rows, seed: trajectory_inputs(mech, rows),
}
#: issue 18's speed-ups over the old core, one thread, on the automatic ISA
SPEEDUP_GOALS = {"random": 10.0, "raster": 16.0}
#: the ISAs that, forced, must still beat the old core (issue 18)
FORCED_FASTER = ("baseline", "avx2")
#: two verified roots of one octic differ by rounding; a row solved on other inputs, by far more
#: (the tolerance of matching roots across engines)
ROOT_TOLERANCE = MATCH_TOL
#: issue 18's goals for targets the bench measures already (tools/targets.py): name prefix -> ratio
ISSUE_GOALS = {
    "solve_batch(threads=1) against the numpy.roots loop": 50.0,
    "whole process `ppsfda batch`": 15.0,
    "solve_batch, 2 threads against 1": 1.8,
}

#: compiled into each library beside the tree's sources: one stable entry whatever the
#: tree's structs; the old core's ppsfda_solve_inputs has no stop flag and returns nothing
HARNESS = r"""
#include <string.h>
#include "ppsfda.h"

int core_bench_solve(const double *A, const double *w, const double *z, const double *d, int actuated_t,
                     int cga, const double *inputs, size_t n, double *roots, signed char *real, int *n_real,
                     double *t, double *l, double *B, double *rotation, double *position, double *residual,
                     double *residual_raw, int *status, signed char *path)
{
    ppsfda_design design;
    ppsfda_batch out;
    memset(&design, 0, sizeof design);
    memset(&out, 0, sizeof out);
    memcpy(design.A, A, sizeof design.A);
    memcpy(design.w, w, sizeof design.w);
    memcpy(design.z, z, sizeof design.z);
    memcpy(design.d, d, sizeof design.d);
    design.actuated_t = actuated_t;
    design.cga = cga;
    out.roots = roots;
    out.real = real;
    out.n_real = n_real;
    out.t = t;
    out.l = l;
    out.B = B;
    out.rotation = rotation;
    out.position = position;
    out.residual = residual;
    out.residual_raw = residual_raw;
    out.status = status;
    out.path = path;
#ifdef PPSFDA_STOP_ROWS /* the stop flag and the call codes came after 7746e0a */
    return ppsfda_solve_inputs(&design, inputs, 0, n, &out, NULL, NULL);
#else
    ppsfda_solve_inputs(&design, inputs, 0, n, &out);
    return 0;
#endif
}
"""


class Skipped(Exception):
    """The cores cannot be built here; the message says why, in one line."""


@dataclass(frozen=True)
class Cores:
    """The two shared libraries, and the new tree's commit (``+`` when it has changes)."""

    old: Path
    new: Path
    commit: str
    command: str  # the compiler and flags, for the report


def _git(root: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True)


def _repository(root: Path) -> None:
    """Raise :class:`Skipped` unless ``root`` is a git checkout holding :data:`OLD_COMMIT`."""
    if shutil.which("git") is None:
        raise Skipped(f"git is not installed (the old core is built from commit {OLD_COMMIT})")
    top = _git(root, "rev-parse", "--show-toplevel")
    if top.returncode or Path(top.stdout.decode().strip()).resolve() != root.resolve():
        raise Skipped(f"{root} is not a git repository (the old core is built from commit {OLD_COMMIT})")
    if _git(root, "cat-file", "-e", f"{OLD_COMMIT}^{{commit}}").returncode:
        raise Skipped(f"commit {OLD_COMMIT} is not in the repository at {root} (a shallow clone?)")


def _setup_list(tree: Path, keyword: str) -> list[str]:
    """The literal list given as ``keyword`` (``sources``, ``extra_compile_args``) in
    ``tree/setup.py``, or :class:`Skipped`."""
    module = ast.parse((tree / "setup.py").read_text(encoding="utf-8"))
    for node in ast.walk(module):
        if isinstance(node, ast.keyword) and node.arg == keyword:
            try:
                return [str(item) for item in ast.literal_eval(node.value)]
            except ValueError:
                break
    raise Skipped(f"{tree / 'setup.py'} gives no literal list {keyword}=[...]")


def _compiler() -> list[str]:
    """The C compiler setuptools uses (``CC``, else Python's own), or :class:`Skipped`."""
    cc = shlex.split(os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc")
    if not cc or shutil.which(cc[0]) is None:
        raise Skipped(f"no C compiler ({' '.join(cc) or 'cc'} is not found)")
    return cc


def _commit(root: Path) -> str:
    head = _git(root, "rev-parse", "--short", "HEAD").stdout.decode().strip()
    dirty = _git(root, "status", "--porcelain", "--", "src/libppsfda", "generated", "setup.py").stdout.strip()
    return head + (" + working tree changes" if dirty else "")


def check_checkout(root: Path) -> None:
    """Raise :class:`Skipped` unless both cores can be built from ``root``: the C sources,
    a git checkout holding :data:`OLD_COMMIT`, a C compiler."""
    if not (root / "src" / "libppsfda" / "ppsfda.h").is_file():
        raise Skipped(f"no sources of the C core under {root} (an installed package, not a checkout)")
    _repository(root)
    _compiler()


def build_cores(root: Path, folder: Path) -> Cores:
    """Compile the old core (:data:`OLD_COMMIT`) and the working tree's into ``folder``,
    concurrently, with the same compiler and flags; ``root`` has passed :func:`check_checkout`.
    Each tree's ``setup.py`` names its sources (those under ``src/libppsfda/``)."""
    cc = _compiler()
    flags = _setup_list(root, "extra_compile_args")
    old_tree = folder / "old"
    old_tree.mkdir()
    archive = subprocess.run(
        ["git", "-C", str(root), "archive", "--format=tar", OLD_COMMIT, *OLD_PATHS], capture_output=True, check=True
    )
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        tar.extractall(old_tree, filter="data")
    harness = folder / "core_bench_harness.c"
    harness.write_text(HARNESS, encoding="utf-8")
    jobs = []
    for name, tree in (("old", old_tree), ("new", root)):
        library = folder / f"core_{name}.so"
        command = [
            *cc,
            *flags,
            "-fPIC",
            "-shared",
            "-Wl,-Bsymbolic",  # each library's calls stay inside it
            f"-I{tree / 'generated'}",
            f"-I{tree / 'src' / 'libppsfda'}",
            str(harness),
            *(str(tree / c) for c in _setup_list(tree, "sources") if c.startswith("src/libppsfda/")),
            "-o",
            str(library),
            "-lm",
        ]
        jobs.append((library, command, subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)))
    for _, command, job in jobs:
        output = job.communicate()[0].decode(errors="replace")
        if job.returncode:
            raise RuntimeError(f"{' '.join(command)} failed:\n{output}")
    return Cores(jobs[0][0], jobs[1][0], _commit(root), " ".join([*cc, *flags]))


@dataclass(frozen=True)
class Design:
    """One mechanism's design as ``ppsfda_design`` holds it."""

    A: np.ndarray
    w: np.ndarray
    z: np.ndarray
    d: np.ndarray
    actuated_t: bool
    cga: bool


def design_of(mech: Mechanism) -> Design:
    """``mech``'s design, with the octic ``ppsfda batch`` uses by default."""
    w, z = mech.axes()
    A, w, z, d = (np.ascontiguousarray(a, dtype=np.float64) for a in (mech.A, w, z, mech.d))
    return Design(A, w, z, d, mech.actuated == "t", cga_path.uses_cga(mech, "auto"))


class Buffers:
    """Output arrays for up to ``rows`` rows: every field of ``ppsfda_batch``, status and path."""

    def __init__(self, rows: int) -> None:
        self.fields = {name: np.empty((rows, *shape), dtype) for name, (shape, dtype) in BATCH_FIELDS.items()}
        self.status = np.empty(rows, np.intc)
        self.path = np.empty(rows, np.int8)

    def pointers(self) -> list[int | None]:
        """The harness's field arguments, in ``BATCH_FIELDS`` order: NULL but for :data:`FIELDS`."""
        fields = [self.fields[name].ctypes.data if name in FIELDS else None for name in BATCH_FIELDS]
        return [*fields, self.status.ctypes.data, self.path.ctypes.data]


@dataclass(frozen=True)
class Outcome:
    """What a core decided on each row: status, path, number of real modes, roots."""

    status: np.ndarray
    path: np.ndarray
    n_real: np.ndarray
    roots: np.ndarray

    @classmethod
    def of(cls, out: Buffers, rows: int) -> Outcome:
        """A copy of the first ``rows`` rows of ``out``."""
        return cls(
            out.status[:rows].copy(),
            out.path[:rows].copy(),
            out.fields["n_real"][:rows].copy(),
            out.fields["roots"][:rows].copy(),
        )


class Core:
    """One core's shared library, through :data:`HARNESS`."""

    def __init__(self, library: Path) -> None:
        self.library = ctypes.CDLL(str(library))
        solve = self.library.core_bench_solve
        p = ctypes.c_void_p
        solve.argtypes = [p, p, p, p, ctypes.c_int, ctypes.c_int, p, ctypes.c_size_t] + [p] * (len(BATCH_FIELDS) + 2)
        solve.restype = ctypes.c_int
        self._solve = solve

    def isa(self) -> str | None:
        """The ISA the next call uses (``ppsfda_isa``); ``None`` without a dispatch.  Raises
        ``LookupError`` when the ISA asked for by ``PPSFDA_ISA`` is not available."""
        if not hasattr(self.library, "ppsfda_isa"):
            return None
        code = int(self.library.ppsfda_isa())
        if code < 0:
            raise LookupError("not on this CPU")
        if not hasattr(self.library, "ppsfda_isa_name"):
            return str(code)
        self.library.ppsfda_isa_name.restype = ctypes.c_char_p
        return str(self.library.ppsfda_isa_name(code).decode())

    def run(self, design: Design, inputs: np.ndarray, out: Buffers) -> None:
        """``ppsfda_solve_inputs`` on every row of ``inputs`` (N, 3, C-contiguous doubles), one
        thread, the :data:`FIELDS` into ``out``: what is timed."""
        code = self._solve(
            design.A.ctypes.data,
            design.w.ctypes.data,
            design.z.ctypes.data,
            design.d.ctypes.data,
            int(design.actuated_t),
            int(design.cga),
            inputs.ctypes.data,
            inputs.shape[0],
            *out.pointers(),
        )
        if code != 0:
            raise RuntimeError(f"ppsfda_solve_inputs returned {code}")

    def solve(self, design: Design, inputs: np.ndarray, out: Buffers) -> Outcome:
        """:meth:`run`, and what it decided."""
        x = np.ascontiguousarray(inputs, dtype=np.float64)
        self.run(design, x, out)
        return Outcome.of(out, x.shape[0])


@dataclass(frozen=True)
class Order:
    """One order of rows in one process: seconds per row of each core, and what they decided."""

    rows: int
    old: float
    new: float
    old_exact: int
    old_branches: int
    new_exact: int
    new_branches: int
    disagree: int  # rows where the cores disagree (:func:`disagreements`)


def _matched(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rows where every root of ``a`` (N, 8) has one of ``b`` within :data:`ROOT_TOLERANCE`
    (relative, or equal: infinite roots)."""
    x, y = a[:, :, None], b[:, None, :]
    near = (x == y) | (np.abs(x - y) <= ROOT_TOLERANCE * np.maximum(1.0, np.abs(x)))
    return np.all(np.any(near, axis=2), axis=1)


def disagreements(old: Outcome, new: Outcome) -> int:
    """Rows where ``old`` and ``new`` differ on the status, or both are OK and differ on the
    number of real modes or on the roots (as sets, within :data:`ROOT_TOLERANCE`: the order
    of a conjugate pair turns on the last bit of its real part)."""
    ok = (old.status == ROW_OK) & (new.status == ROW_OK)
    differ = (old.n_real != new.n_real) | ~_matched(old.roots, new.roots) | ~_matched(new.roots, old.roots)
    return int(np.sum((old.status != new.status) | (ok & differ)))


def _counts(outcome: Outcome) -> tuple[int, int]:
    return int(np.sum(outcome.status == ROW_EXACT)), int(np.sum(outcome.path == PATH_BRANCHES))


def measure(old: Core, new: Core, rows: int, repeats: int, seed: int = SEED) -> dict[str, Order]:
    """Both cores on every order of :data:`ORDERS` (``rows`` rows each), one thread, interleaved
    round by round, best of ``repeats``."""
    mech = load_mechanism(MECHANISM)
    design = design_of(mech)
    inputs = {name: np.ascontiguousarray(make(mech, rows, seed)) for name, make in ORDERS.items()}
    out = Buffers(max(len(x) for x in inputs.values()))
    cores = {"old": old, "new": new}
    runs = {(core, order): partial(cores[core].run, design, x, out) for order, x in inputs.items() for core in cores}
    timed = best_of_each(runs, repeats)
    result = {}
    for order, x in inputs.items():
        o_old, o_new = old.solve(design, x, out), new.solve(design, x, out)  # once more, untimed
        result[order] = Order(
            len(x),
            timed["old", order][0] / len(x),
            timed["new", order][0] / len(x),
            *_counts(o_old),
            *_counts(o_new),
            disagreements(o_old, o_new),
        )
    return result


@dataclass(frozen=True)
class Run:
    """One process: ``PPSFDA_ISA`` as set, the ISA the new core used (``None``: no dispatch
    in the tree), its orders, or why it did not run."""

    forced: str
    isa: str | None
    orders: dict[str, Order] = field(default_factory=dict)
    unavailable: str = ""


def worker(spec: str) -> None:
    """The measuring process: ``spec`` (JSON: the libraries, rows, repeats, seed); prints
    one JSON line, a :class:`Run` without ``forced``."""
    s = json.loads(spec)
    old, new = Core(Path(s["old"])), Core(Path(s["new"]))
    try:
        isa = new.isa()
    except LookupError as error:
        print(json.dumps({"isa": None, "unavailable": str(error), "orders": {}}))
        return
    orders = measure(old, new, s["rows"], s["repeats"], s["seed"])
    print(json.dumps({"isa": isa, "unavailable": "", "orders": {k: vars(v) for k, v in orders.items()}}))


def _run(cores: Cores, forced: str, rows: int, repeats: int, seed: int) -> Run:
    """:func:`worker` in a process with ``PPSFDA_ISA=forced``."""
    spec = json.dumps({"old": str(cores.old), "new": str(cores.new), "rows": rows, "repeats": repeats, "seed": seed})
    code = f"from ppsfda_tools.core_bench import worker; worker({spec!r})"
    env = {**os.environ, ISA_VARIABLE: forced}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False)
    if done.returncode:
        raise RuntimeError(f"the core benchmark's process ({ISA_VARIABLE}={forced}) failed:\n{done.stderr}")
    answer = json.loads(done.stdout.strip().splitlines()[-1])
    orders = {k: Order(**v) for k, v in answer["orders"].items()}
    return Run(forced, answer["isa"], orders, answer["unavailable"])


@dataclass(frozen=True)
class CoreReport:
    """The section's figures, or why it was skipped."""

    rows: int
    repeats: int
    skipped: str = ""
    cores: Cores | None = None
    runs: tuple[Run, ...] = ()


def run_core_bench(
    rows: int = FULL.core, repeats: int = FULL.repeats, seed: int = SEED, root: Path | None = None
) -> CoreReport:
    """Build both cores under ``root/build`` and measure them: ``PPSFDA_ISA=auto``, then
    each of :data:`ISAS` forced when the tree has a dispatch."""
    root = Path(__file__).resolve().parent.parent if root is None else root
    if rows == 0:
        return CoreReport(rows, repeats, "not run (0 rows asked)")
    try:
        check_checkout(root)
        (root / "build").mkdir(exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="core-bench-", dir=root / "build") as tmp:
            cores = build_cores(root, Path(tmp))
            runs = [_run(cores, "auto", rows, repeats, seed)]
            if runs[0].isa is None:
                runs.append(Run(", ".join(ISAS), None, unavailable=NO_DISPATCH))
            else:
                runs += [_run(cores, isa, rows, repeats, seed) for isa in ISAS]
    except Skipped as why:
        return CoreReport(rows, repeats, f"skipped: {why}")
    return CoreReport(rows, repeats, "", cores, tuple(runs))


def _ratio(run: Run, order: str, o: Order) -> str:
    """The speed-up of ``o`` with its goal: issue 18's on the automatic ISA, "faster than
    the old core" for :data:`FORCED_FASTER` forced."""
    speedup = o.old / o.new
    text = f"{speedup:.3g}x"
    if run.forced == "auto" and order in SPEEDUP_GOALS:
        goal = SPEEDUP_GOALS[order]
        return f"{text} (target >= {goal:g}x: {'met' if speedup >= goal else 'NO'})"
    if run.forced in FORCED_FASTER:
        return f"{text} (target > 1x: {'met' if speedup > 1 else 'NO'})"
    return text


def _share(count: int, rows: int) -> str:
    return f"{count} ({count / rows:.2g})"


def _issue_targets(targets: Sequence[Target]) -> list[str]:
    """The bench's own measures of issue 18's other targets, each beside issue 18's goal."""
    lines = []
    for prefix, goal in ISSUE_GOALS.items():
        for t in targets:
            if t.name.startswith(prefix):
                met = "met" if t.measured >= goal else "NO"
                lines.append(
                    f"- {t.name}: {t.measured:.3g}x (target >= {goal:g}x: {met}){'; ' + t.note if t.note else ''}"
                )
    return lines


def format_core(report: CoreReport, targets: Sequence[Target] = ()) -> str:
    """The section in Markdown: the timings of every process, the fallback shares and
    disagreements of the automatic run, and issue 18's other targets from ``targets``."""
    title = f"## The C core against {OLD_COMMIT} (issue 18)"
    if report.skipped or report.cores is None:
        return f"{title}\n\nThe core benchmark was {report.skipped}."
    orders = ", ".join(ORDERS)
    lines = [
        title,
        "",
        f"Both cores built in this run by `{report.cores.command}`: {OLD_COMMIT} and this tree "
        f"({report.cores.commit}).  One thread, `ppsfda_solve_inputs` on {report.rows} rows of {MECHANISM} in "
        f"each order ({orders}: the bench's random rows, a raster over l1 and l2, the smooth trajectory of "
        f"fsolve), the fields `ppsfda batch` writes by default ({', '.join(FIELDS)}).  Best of {report.repeats} "
        f"after a warm-up, the two cores interleaved round by round, in one process per `{ISA_VARIABLE}`.",
        "",
        f"| `{ISA_VARIABLE}` | ISA used | order, rows | {OLD_COMMIT} | this tree | speed-up ({OLD_COMMIT} / this tree) |",
        "|---|---|---|---:|---:|---|",
    ]
    for run in report.runs:
        used = run.isa or NO_DISPATCH
        if run.unavailable:
            lines.append(f"| {run.forced} | {run.unavailable} | | | | |")
        for order, o in run.orders.items():
            lines.append(
                f"| {run.forced} | {used} | {order}, {o.rows} | {_duration(o.old)} | {_duration(o.new)} "
                f"| {_ratio(run, order, o)} |"
            )
    auto = report.runs[0]
    lines += [
        "",
        f"Rows sent to a fallback (`{ISA_VARIABLE}=auto`): status `ROW_EXACT` (the exact path) and path "
        "`PATH_BRANCHES` (every branch), count (fraction); and the rows where the two cores differ on the "
        f"status, the number of real modes or the set of roots (by more than {ROOT_TOLERANCE:g} relative):",
        "",
        f"| order, rows | this tree: ROW_EXACT | this tree: PATH_BRANCHES | {OLD_COMMIT}: ROW_EXACT "
        f"| {OLD_COMMIT}: PATH_BRANCHES | rows where the cores disagree |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for order, o in auto.orders.items():
        lines.append(
            f"| {order}, {o.rows} | {_share(o.new_exact, o.rows)} | {_share(o.new_branches, o.rows)} "
            f"| {_share(o.old_exact, o.rows)} | {_share(o.old_branches, o.rows)} | {o.disagree} |"
        )
    others = _issue_targets(targets)
    if others:
        lines += ["", "Issue 18's other targets, as measured for the targets table above:", "", *others]
    return "\n".join(lines)


@click.command("core-bench")
@click.option("--rows", type=click.IntRange(0), default=None, help=f"Rows in each order [{FULL.core}].")
@click.option("--repeats", type=click.IntRange(1), default=None, help=f"Best of this many [{FULL.repeats}].")
@click.option("--quick", is_flag=True, help=f"A short run (seconds): {QUICK.core} rows, {QUICK.repeats} repeat(s).")
def core_bench_command(rows: int | None, repeats: int | None, quick: bool) -> None:
    """The last section of `ppsfda bench` alone, in Markdown: the C core against 7746e0a,
    both built now."""
    sizes = QUICK if quick else FULL
    rows = sizes.core if rows is None else rows
    click.echo(format_core(run_core_bench(rows, sizes.repeats if repeats is None else repeats)))


if __name__ == "__main__":
    core_bench_command()
