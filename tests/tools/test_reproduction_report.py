"""docs/paper-reproduction.md is what ppsfda_tools.reproduction computes (timings aside).

The report runs the derivation (the appendix diff): it needs the ``[derive]`` extra and
skips without it.
"""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism
from ppsfda_fast.generated.contracts import SIDES

pytest.importorskip("sympy")
pytest.importorskip("galgebra")

from ppsfda_derive.paper.appendix import derived_octic  # noqa: E402
from ppsfda_derive.paper.tables import CLAIMED_TIMINGS, TABLE2, TABLE3  # noqa: E402
from ppsfda_tools.reproduction import (  # noqa: E402
    REPORT,
    TIMINGS_BEGIN,
    TIMINGS_END,
    TIMINGS_FILE,
    compare_table,
    example1_is_as_printed,
    example2_listings,
    main,
    report,
    strip_timings,
)


@pytest.fixture(scope="module")
def computed() -> str:
    return report(derived_octic())


def test_report_is_what_the_code_computes(computed):
    checked_in = REPORT.read_text(encoding="utf-8")
    assert strip_timings(checked_in) == strip_timings(
        computed
    ), "docs/paper-reproduction.md has drifted: run `python -m ppsfda_tools.reproduction`"


def test_report_lists_every_claimed_timing_and_no_measured_one():
    """The tracked report holds the paper's timings and no figure of this machine (so that
    `make reproduction` leaves a clean tree)."""
    text = REPORT.read_text(encoding="utf-8")
    timings = text[text.index(TIMINGS_BEGIN) : text.index(TIMINGS_END)]
    for claim in CLAIMED_TIMINGS:
        assert f"| {claim.seconds:g} s |" in timings
    assert "logical CPUs" not in timings and " ms per " not in timings and TIMINGS_FILE in timings


def test_measured_timings_name_the_machine_and_every_claim(tmp_path):
    """`make reproduction` writes the measured timings, with the machine, to their own file."""
    out, measured = tmp_path / "report.md", tmp_path / "timings.md"
    result = CliRunner().invoke(main, ["--out", str(out), "--timings", str(measured)])
    assert result.exit_code == 0, result.output
    text = measured.read_text(encoding="utf-8")
    assert "logical CPUs" in text and "CPython" in text and " ms per `solve`" in text
    for claim in CLAIMED_TIMINGS:
        assert f"| {claim.seconds:g} s |" in text
    assert out.read_text(encoding="utf-8") == REPORT.read_text(encoding="utf-8")


def test_check_ignores_timings_but_not_the_rest(tmp_path, computed):
    inside = computed.replace(TIMINGS_END, "measured elsewhere: 1 s\n" + TIMINGS_END)
    assert strip_timings(inside) == strip_timings(computed)
    drifted = tmp_path / "report.md"
    drifted.write_text(computed.replace("38 of 40", "39 of 40", 1), encoding="utf-8")
    out = CliRunner().invoke(main, ["--out", str(drifted), "--check"])
    assert out.exit_code == 1
    diff = out.stdout.splitlines()
    assert any(line.startswith("-") and "39 of 40" in line for line in diff)
    assert any(line.startswith("+") and "38 of 40" in line for line in diff)


def _misprints(table) -> dict[int, list[int]]:
    cmp = compare_table(table, load_mechanism(table.example))
    for row in cmp.rows:
        assert row.corrected < table.tolerance  # the rest of the row is consistent with ours
    return {r.index: list(r.misprinted) for r in cmp.rows if r.misprinted}


#: A REGRESSION PIN, not an oracle: the misprinted entries of each table as
#: ``compare_table`` found them (row -> entries; 0 = t2, then B1 x, y, z (1-3), B2 (4-6),
#: B3 (7-9)).  The rows are checked independently in
#: test_pinned_misprinted_rows_are_the_rows_violating_the_constraints.
PINNED_MISPRINTS = {"Table 2": {1: [0, 4]}, "Table 3": {1: [1, 9], 2: [1, 9], 5: [1, 9], 6: [1, 9]}}


def test_table_misprints_are_the_known_ones():
    assert _misprints(TABLE2) == PINNED_MISPRINTS["Table 2"]
    assert _misprints(TABLE3) == PINNED_MISPRINTS["Table 3"]


def _printed_row_violation(table, row) -> float:
    """How far the printed row is from a pose, from its numbers alone: the sides against
    ``d``, each B_i's distance from line i, and t2 against B2's travel along line 2."""
    mech = load_mechanism(table.example)
    P, u = mech.lines()
    B = np.array(row.B)
    sides = [abs(np.linalg.norm(B[i] - B[j]) - mech.d[k]) for k, (i, j) in enumerate(SIDES)]
    off_line = [np.linalg.norm((B[i] - P[i]) - ((B[i] - P[i]) @ u[i]) * u[i]) for i in range(3)]
    return max(*sides, *off_line, abs((B[1] - P[1]) @ u[1] - row.t2))


@pytest.mark.parametrize("table", [TABLE2, TABLE3], ids=lambda t: t.name)
def test_pinned_misprinted_rows_are_the_rows_violating_the_constraints(table):
    violating = {k for k, row in enumerate(table.rows, 1) if _printed_row_violation(table, row) > table.tolerance}
    assert violating == set(PINNED_MISPRINTS[table.name])


def test_example_listings():
    assert example1_is_as_printed()
    listings = {(x.d, x.l): x for x in example2_listings()}
    assert len(listings) == 9
    printed = listings[(10.0, 8.0, 10.0), (8.0, 10.0, 10.0)]
    assert not printed.t2_column and printed.comparison.within < 40
    best = max(listings.values(), key=lambda x: x.comparison.within)
    assert (best.d, best.l) == ((8.0, 10.0, 10.0), (10.0, 8.0, 10.0)) and best.t2_column
    # every entry of Table 3 but the pinned misprints: 8 rows of 10, less 8
    assert best.comparison.within == 10 * len(TABLE3.rows) - sum(map(len, PINNED_MISPRINTS["Table 3"].values()))
