"""The C core against 7746e0a (``tools/core_bench.py``): both cores build in one run, the
section has its structure, the two cores are fed the same design and rows (they agree), and
a checkout without git says in one line why the section is skipped.  No assertion on time."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism
from ppsfda_fast.engine import compiled
from ppsfda_fast.generated.contracts import ROW_OK
from ppsfda_tools import core_bench
from ppsfda_tools.bench import random_inputs
from ppsfda_tools.core_bench import (
    FIELDS,
    ISAS,
    NO_DISPATCH,
    ORDERS,
    Buffers,
    Core,
    CoreReport,
    Outcome,
    Run,
    Skipped,
    build_cores,
    check_checkout,
    core_bench_command,
    design_of,
    disagreements,
    format_core,
    measure,
    run_core_bench,
)
from ppsfda_tools.targets import Target

ROOT = Path(__file__).resolve().parents[2]
ROWS = 40


@pytest.fixture(scope="module")
def cores(tmp_path_factory: pytest.TempPathFactory) -> tuple[Core, Core]:
    try:
        check_checkout(ROOT)
    except Skipped as why:
        pytest.skip(str(why))
    built = build_cores(ROOT, tmp_path_factory.mktemp("core-bench"))
    return Core(built.old), Core(built.new)


def _cpu_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text(encoding="utf-8")
    except OSError:
        return set()
    return {flag for line in text.splitlines() if line.startswith("flags") for flag in line.split(":", 1)[1].split()}


def test_section_builds_both_cores_and_reports_every_order_and_isa():
    try:
        check_checkout(ROOT)
    except Skipped as why:
        pytest.skip(str(why))
    report = run_core_bench(ROWS, 1)
    assert not report.skipped and report.cores is not None
    assert not any((ROOT / "build").glob("core-bench-*")), "the temporary folder is left behind"
    auto, *forced = report.runs
    assert auto.forced == "auto" and not auto.unavailable and list(auto.orders) == list(ORDERS)
    for order in auto.orders.values():
        assert order.rows > 0 and order.old > 0 and order.new > 0
        for count in (order.old_exact, order.old_branches, order.new_exact, order.new_branches, order.disagree):
            assert 0 <= count <= order.rows
    if auto.isa is None:  # before the dispatch: one line for every forced ISA
        assert [(r.forced, r.unavailable) for r in forced] == [(", ".join(ISAS), NO_DISPATCH)]
    else:  # each ISA the CPU has runs; the others say so
        flags = _cpu_flags()
        has = {"baseline": True, "avx2": {"avx2", "fma"} <= flags, "avx512": "avx512f" in flags}
        assert [r.forced for r in forced] == list(ISAS)
        for run in forced:
            assert (run.unavailable == "") == has[run.forced], run
            assert run.unavailable in ("", "not on this CPU") and bool(run.orders) == has[run.forced]
            assert run.isa == (run.forced if has[run.forced] else None), run  # the variant forced ran
    text = format_core(report)
    assert text.startswith("## The C core against 7746e0a (issue 18)") and "ppsfda_solve_inputs" in text
    for order, o in auto.orders.items():
        assert f"| auto | {auto.isa or NO_DISPATCH} | {order}, {o.rows} |" in text
        assert f"| {order}, {o.rows} | {o.new_exact} (" in text
    assert "(target >= 10x: " in text and "(target >= 16x: " in text


def test_old_and_new_cores_agree_on_the_same_rows(cores):
    old, new = cores
    for order, o in measure(old, new, ROWS, 1).items():  # the harness's own feeding of both cores
        assert o.disagree == 0 and o.old_exact == o.new_exact == 0, (order, o)
    mech = load_mechanism("example1")
    design = design_of(mech)
    x = random_inputs(mech, ROWS)
    out = Buffers(ROWS)
    a, b = old.solve(design, x, out), new.solve(design, x, out)
    assert np.array_equal(a.status, b.status) and np.all(a.status == ROW_OK)
    assert np.array_equal(a.n_real, b.n_real)
    assert disagreements(a, b) == 0
    if compiled.AVAILABLE:  # the harness fills the design as the binding does
        w, z = mech.axes()
        fields, status, path = compiled.solve_inputs(
            mech.A, w, z, mech.d, design.actuated_t, design.cga, x, 1, wanted=FIELDS
        )
        assert disagreements(b, Outcome(status, path, fields["n_real"], fields["roots"])) == 0
    shuffled = old.solve(design, x[::-1], out)  # the cross-check sees rows fed in another order
    assert disagreements(shuffled, b) == ROWS


@pytest.mark.parametrize(
    ("case", "reason"),
    [
        ("not a checkout", "no sources of the C core under "),
        ("no git repository", " is not a git repository (the old core is built from commit 7746e0a)"),
        ("no git", "git is not installed (the old core is built from commit 7746e0a)"),
    ],
)
def test_without_the_repository_the_section_says_why_in_one_line(tmp_path, monkeypatch, case, reason):
    if case != "not a checkout":
        (tmp_path / "src" / "libppsfda").mkdir(parents=True)
        (tmp_path / "src" / "libppsfda" / "ppsfda.h").write_text("", encoding="utf-8")
    if case == "no git":
        monkeypatch.setattr(core_bench.shutil, "which", lambda name: None)
    report = run_core_bench(ROWS, 1, root=tmp_path)
    assert report.skipped.startswith("skipped: ") and reason in report.skipped and not report.runs
    assert not (tmp_path / "build").exists()
    title, blank, line = format_core(report).splitlines()
    assert title.startswith("## The C core") and blank == "" and line == f"The core benchmark was {report.skipped}."


def test_command_prints_the_section():
    result = CliRunner().invoke(core_bench_command, ["--rows", "0"])
    assert result.exit_code == 0, result.output
    assert (
        result.output == "## The C core against 7746e0a (issue 18)\n\nThe core benchmark was not run (0 rows asked).\n"
    )


def test_other_targets_are_stated_beside_issue_18s_goals():
    targets = [
        Target("solve_batch(threads=1) against the numpy.roots loop", 62.0, 30.0, "x", True, "note"),
        Target("whole process `ppsfda batch`, 1000000 rows, against the numpy.roots loop", 9.0, 15.0, "x", True),
        Target("solve_batch, 2 threads against 1", 1.9, 1.8, "x", True),
        Target("NumPy engine", 40.0, 15.0, "µs", False),
    ]
    orders = {name: core_bench.Order(10, 5e-6, 4e-7, 0, 0, 0, 0, 0) for name in ORDERS}
    report = CoreReport(10, 1, "", core_bench.Cores(Path("o"), Path("n"), "abc", "cc"), (Run("auto", None, orders),))
    text = format_core(report, targets)
    assert "- solve_batch(threads=1) against the numpy.roots loop: 62x (target >= 50x: met); note" in text
    assert "rows, against the numpy.roots loop: 9x (target >= 15x: NO)" in text
    assert "- solve_batch, 2 threads against 1: 1.9x (target >= 1.8x: met)" in text
    assert "NumPy engine" not in text
    assert "| auto | " + NO_DISPATCH + " | random, 10 | 5 µs | 400 ns | 12.5x (target >= 10x: met) |" in text


def test_a_setup_py_without_a_literal_source_list_is_a_one_line_skip(tmp_path):
    (tmp_path / "setup.py").write_text("setup(ext_modules=[Extension('x', sources=SOURCES)])\n", encoding="utf-8")
    with pytest.raises(Skipped, match=r"setup\.py gives no literal list sources=\[\.\.\.\]$"):
        core_bench._setup_list(tmp_path, "sources")
    assert core_bench._setup_list(ROOT, "sources")[-1].startswith("src/libppsfda/")
