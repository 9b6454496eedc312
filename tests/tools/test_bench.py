"""The benchmark (``ppsfda bench``) runs and reports every method (no assertion on time).

Rows needing SciPy or SymPy (the ``[bench]`` extra) say they are skipped without them."""

from __future__ import annotations

import sys

from click.testing import CliRunner

from ppsfda_tools.bench import QUICK, Sizes, bench_command, run_benchmarks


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
        "--markdown",
        str(out),
    ]
    result = CliRunner().invoke(bench_command, args)
    assert result.exit_code == 0, result.output
    text = out.read_text(encoding="utf-8")
    assert "ratio to numpy.roots loop" in text and "Where the time goes" in text and "CPU:" in text
    assert "ppsfda bench --rows 200 200 --loops 5" in text
    assert text.strip() in result.output
