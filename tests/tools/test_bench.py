"""The benchmark (``ppsfda bench``) runs and reports every method (no assertion on time).

Rows needing SciPy or SymPy (the ``[bench]`` extra) say they are skipped without them."""

from __future__ import annotations

import sys

from click.testing import CliRunner

from ppsfda_fast import load_mechanism, solve, solve_batch
from ppsfda_tools.bench import (
    QUICK,
    Sizes,
    bench_command,
    exact_latency,
    exact_path_designs,
    format_latency,
    run_benchmarks,
)

#: what ``solve`` notes when the exact path proved a row
EXACT_NOTE = "every real mode proved by the exact path"


def test_quick_run_gives_every_method_with_time_and_ratio():
    rows = run_benchmarks(QUICK)
    assert len(rows) == 7
    baseline = [r for r in rows if r.method.startswith("numpy.roots loop")]
    assert len(baseline) == 1 and baseline[0].ratio == 1.0
    for row in rows:
        if row.seconds is None:  # an optional package or the extension is missing: said so
            assert row.note.startswith("skipped") and row.ratio is None
        else:
            assert row.poses > 0 and row.seconds > 0 and row.ratio > 0, row


def test_missing_scipy_and_sympy_skip_their_rows(monkeypatch):
    for name in ("scipy", "scipy.optimize", "sympy"):
        monkeypatch.setitem(sys.modules, name, None)  # import raises ImportError
    rows = run_benchmarks(Sizes(compiled=200, numpy=200, loop=5, dixon=1, resultant=1, repeats=1))
    skipped = {r.method: r.note for r in rows if r.seconds is None}
    assert any("fsolve" in m and "SciPy is not installed" in n for m, n in skipped.items())
    assert sum("SymPy is not installed" in n for n in skipped.values()) == 2
    assert all(r.seconds > 0 for r in rows if r.method not in skipped)


def test_command_prints_and_writes_the_report(tmp_path):
    out = tmp_path / "bench.md"
    args = [
        "--rows",
        "200",
        "200",
        "--loops",
        "5",
        "--dixon",
        "0",
        "--resultant",
        "0",
        "--repeats",
        "1",
        "--latency",
        "1",
        "--core-rows",
        "0",
        "--track-rows",
        "0",
        "--markdown",
        str(out),
    ]
    result = CliRunner().invoke(bench_command, args)
    assert result.exit_code == 0, result.output
    text = out.read_text(encoding="utf-8")
    assert "ratio to numpy.roots loop" in text and "Where the time goes" in text and "CPU:" in text
    assert "ppsfda bench --rows 200 200 --loops 5" in text and "--latency 1 " in text
    assert "The exact path's latency" in text and "| family | designs | took the exact path | min | median |" in text
    assert "--core-rows 0 " in text and "The core benchmark was not run (0 rows asked)." in text
    assert "--track-rows 0 " in text and "Certified tracking (not run: fewer than 2 rows asked)." in text
    assert text.strip() in result.output


def test_exact_latency_is_a_distribution_over_designs_that_take_the_exact_path():
    latencies = exact_latency(3)
    assert len(latencies) == 3
    for family in latencies:  # every design drawn took the exact path: the family still measures it
        assert family.designs == 3 and len(family.seconds) == 3, family
        assert all(s > 0 for s in family.seconds) and list(family.seconds) == sorted(family.seconds)
        assert family.seconds[0] <= family.quantile(50) <= family.quantile(99) <= family.seconds[-1]
    table = format_latency(latencies).splitlines()
    assert len(table) == 2 + 3 + 1 and table[-1].startswith("| all | 9 | 9 | ")


def test_solve_and_batch_say_when_a_row_took_the_exact_path():
    for family, mechs in exact_path_designs(2).items():
        for mech in mechs:
            solution = solve(mech)
            assert solution.certified and any(n.startswith(EXACT_NOTE) for n in solution.notes), (
                family,
                solution.notes,
            )
            assert solve_batch(mech, mech.inputs[None, :]).certified.tolist() == [True], family
    mech = load_mechanism("example1")  # the direct path: not said
    solution = solve(mech)
    assert not solution.certified and not any(EXACT_NOTE in n for n in solution.notes)
    assert solve_batch(mech, mech.inputs[None, :]).certified.tolist() == [False]
