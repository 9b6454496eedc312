"""``docs/paper-reproduction.md``: the paper's Sec. 5 and appendix against our code.

``python -m ppsfda_tools.reproduction`` (``make reproduction``) writes the report:
Tables 2 and 3 beside our solutions (every entry that breaks the constraints named,
with the value that satisfies them), the example listings that do and do not
reproduce the tables, the verdicts of :mod:`ppsfda_derive.paper.appendix` on Eq. 37, and the
paper's timings.  The report is a function of the code alone, so ``--check`` (and
``tests/tools/test_reproduction_report.py``) regenerate it and diff, and running it
leaves a clean tree.  Our timings depend on the machine: they are measured by the
same command into :data:`TIMINGS_FILE` (under ``build/``, not tracked), beside the
paper's, with the machine.
"""

from __future__ import annotations

import difflib
import itertools
import re
import sys
import time
import timeit
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import click
import numpy as np

from ppsfda_derive.model.paper_base import derive_paper_base
from ppsfda_derive.paper.appendix import AppendixDiff, derived_octic, diff_appendix, load_transcription
from ppsfda_derive.paper.tables import (
    CLAIMED_TIMINGS,
    EXAMPLE1_AS_PRINTED,
    EXAMPLE2_AS_PRINTED,
    PAPER_MACHINE,
    TABLE2,
    TABLE3,
    PrintedTable,
)
from ppsfda_fast import Mechanism, Solution, load_mechanism, solve
from ppsfda_fast.engine import cga_path
from ppsfda_fast.generated.contracts import RESIDUAL_TOL, SIDES
from ppsfda_tools.machine import one_line

REPORT = Path(__file__).resolve().parent.parent / "docs" / "paper-reproduction.md"
TIMINGS_BEGIN = "<!-- timings: measured by `python -m ppsfda_tools.reproduction`, not compared by the test -->"
TIMINGS_END = "<!-- end of timings -->"
#: the measured timings (machine-dependent, so not in the tracked report)
TIMINGS_FILE = "build/paper-reproduction-timings.md"
ENTRY_LABELS = ("t2", *(f"B{i} {axis}" for i in (1, 2, 3) for axis in "xyz"))


def _values(t2: float, B: np.ndarray) -> np.ndarray:
    """The 10 entries of a table row: ``t2``, then ``B1, B2, B3`` coordinates."""
    return np.concatenate([[t2], np.asarray(B, dtype=float).ravel()])


def constraint_residuals(mech: Mechanism, t2: float, B: np.ndarray) -> dict[str, float]:
    """What a row must satisfy: the sides ``|B_i B_j| = d_k`` (Eqs. 23, 29, 30), each
    ``B_i`` on its limb's line, and ``t2`` the travel of ``B2`` along ``z2``."""
    P, u = mech.lines()
    B = np.asarray(B, dtype=float)
    out = {
        f"|B{i + 1}B{j + 1}| - d{k + 1}": float(np.linalg.norm(B[i] - B[j]) - mech.d[k])
        for k, (i, j) in enumerate(SIDES)
    }
    for i in range(3):
        off = B[i] - P[i]
        out[f"B{i + 1} off its line"] = float(np.linalg.norm(off - (off @ u[i]) * u[i]))
    out["t2 - (B2 - P2).z2"] = float(t2 - (B[1] - P[1]) @ u[1])
    return out


@dataclass(frozen=True)
class RowComparison:
    """A printed row beside the assembly mode it matches."""

    index: int  # 1-based, as printed
    printed: np.ndarray  # the 10 entries
    ours: np.ndarray | None  # None: no mode of ours matches
    misprinted: tuple[int, ...]  # entries farther than the tolerance from ours
    violated: dict[str, float]  # constraints the printed row breaks (beyond the tolerance)
    corrected: float  # largest constraint residual with the misprinted entries replaced by ours


@dataclass(frozen=True)
class TableComparison:
    table: PrintedTable
    solution: Solution
    rows: tuple[RowComparison, ...]

    @property
    def within(self) -> int:
        """Entries within the tolerance of ours."""
        return sum(10 - len(r.misprinted) for r in self.rows)


def _match(printed: Sequence[np.ndarray], ours: Sequence[np.ndarray], tol: float) -> list[int | None]:
    """For each printed row the index of our mode: the assignment with the most entries
    within ``tol``, then the least total deviation (every assignment is tried)."""
    score = [[(int(np.sum(np.abs(p - o) <= tol)), -float(np.sum(np.abs(p - o)))) for o in ours] for p in printed]
    best: tuple[tuple[int, float], list[int | None]] = ((-1, 0.0), [None] * len(printed))
    for chosen in itertools.permutations(range(len(printed)), min(len(printed), len(ours))):
        total = (sum(score[r][k][0] for k, r in enumerate(chosen)), sum(score[r][k][1] for k, r in enumerate(chosen)))
        if total > best[0]:
            assignment: list[int | None] = [None] * len(printed)
            for k, r in enumerate(chosen):
                assignment[r] = k
            best = (total, assignment)
    return best[1]


def compare_table(table: PrintedTable, mech: Mechanism) -> TableComparison:
    """Solve ``mech`` and set each printed row beside the mode it matches."""
    solution = solve(mech)
    ours = [_values(p.t[1], p.B) for p in solution.poses]
    printed = [_values(r.t2, r.B) for r in table.rows]
    rows = []
    for index, (row, values, k) in enumerate(zip(table.rows, printed, _match(printed, ours, table.tolerance)), 1):
        mine = None if k is None else ours[k]
        off = np.ones(10, dtype=bool) if mine is None else np.abs(values - mine) > table.tolerance
        fixed = values if mine is None else np.where(off, mine, values)
        residuals = constraint_residuals(mech, row.t2, np.array(row.B))
        rows.append(
            RowComparison(
                index=index,
                printed=values,
                ours=mine,
                misprinted=tuple(int(i) for i in np.flatnonzero(off)),
                violated={name: r for name, r in residuals.items() if abs(r) > table.tolerance},
                corrected=max(abs(r) for r in constraint_residuals(mech, fixed[0], fixed[1:].reshape(3, 3)).values()),
            )
        )
    return TableComparison(table, solution, tuple(rows))


@dataclass(frozen=True)
class Listing:
    """Example 2 with the printed ``d`` and ``l`` lists permuted."""

    d: tuple[float, ...]
    l: tuple[float, ...]
    comparison: TableComparison

    @property
    def t2_column(self) -> bool:
        """All of Table 3's ``t2`` within the tolerance of ours."""
        return all(r.ours is not None and 0 not in r.misprinted for r in self.comparison.rows)


def _distinct_permutations(values: Sequence[float]) -> list[tuple[float, ...]]:
    return sorted(set(itertools.permutations(values)), reverse=True)


def example2_listings() -> list[Listing]:
    """Every distinct permutation of the printed ``d`` and of the printed ``l`` (Sec. 5.2)."""
    base = load_mechanism(TABLE3.example)
    return [
        Listing(d, l, compare_table(TABLE3, replace(base, d=np.array(d), inputs=np.array(l))))
        for d in _distinct_permutations(EXAMPLE2_AS_PRINTED["d"])
        for l in _distinct_permutations(EXAMPLE2_AS_PRINTED["l"])
    ]


def example1_is_as_printed() -> bool:
    """Whether the built-in ``example1`` is the listing of Sec. 5.1."""
    mech, p = load_mechanism(TABLE2.example), EXAMPLE1_AS_PRINTED
    Z = np.array(p["Z"]) / np.linalg.norm(p["Z"], axis=1)[:, None]
    return bool(
        np.allclose(mech.d, p["d"])
        and np.allclose(np.degrees(mech.gamma), p["gamma_deg"])
        and np.allclose(mech.inputs, p["l"])
        and np.allclose(mech.A, p["A"])
        and np.allclose(mech.Z, Z)
    )


@dataclass(frozen=True)
class Timings:
    """Measured here: the derivation once, the rest per call (best of 5 repeats)."""

    machine: str
    derivation_s: float
    solve_s: dict[str, float]
    method: dict[str, str]  # the octic solve used on each example
    coefficients_s: float  # Example 2: a0..a8 of Eq. 37 (generated) and numpy.roots


def _per_call(fn, number: int) -> float:
    return min(timeit.repeat(fn, number=number, repeat=5)) / number


def measure_timings() -> tuple[Timings, tuple]:
    """Time ``derive_paper_base`` (once) and the runtime on both examples; also return
    the derived octic, so that it is not derived twice."""
    start = time.perf_counter()
    octic = derive_paper_base().octic
    derivation = time.perf_counter() - start
    mechs = {name: load_mechanism(name) for name in (TABLE2.example, TABLE3.example)}
    m2 = mechs[TABLE3.example]
    P, _ = m2.lines()
    params = cga_path.parameters_from_lines(P[None], m2.d[None])

    def coefficients() -> np.ndarray:
        return np.roots(cga_path.coefficients(params)[0][::-1])

    return Timings(
        machine=one_line(),
        derivation_s=derivation,
        solve_s={name: _per_call(lambda m=m: solve(m), 200) for name, m in mechs.items()},
        method={name: solve(m).method for name, m in mechs.items()},
        coefficients_s=_per_call(coefficients, 2000),
    ), octic


# ---------------------------------------------------------------- rendering


def _num(v: float) -> str:
    return f"{v:g}"


def _vec(values: np.ndarray, bold: Sequence[bool] = (False,) * 3, fmt=_num) -> str:
    return "(" + ", ".join(f"**{fmt(v)}**" if b else fmt(v) for v, b in zip(values, bold)) + ")"


def _ours(v: float) -> str:
    return f"{v:.4f}"


def _listing(values: Sequence[float]) -> str:
    return "(" + ", ".join(_num(v) for v in values) + ")"


def _largest(cmp: TableComparison) -> str:
    """The largest deviation from ours among the reproduced entries, and where."""
    deviation, row, entry = max(
        (abs(r.printed[i] - r.ours[i]), r.index, i)
        for r in cmp.rows
        if r.ours is not None
        for i in range(10)
        if i not in r.misprinted
    )
    return f"{deviation:.1e}, row {row} {ENTRY_LABELS[entry]}"


def _table_section(cmp: TableComparison, heading: str) -> list[str]:
    t = cmp.table
    sol = cmp.solution
    lines = [
        f"## {heading}",
        "",
        f'Ours: `solve(load_mechanism("{t.example}"))`, method `{sol.method}`, {len(sol.poses)} real modes of '
        f"{len(sol.roots)} roots.  An entry counts as reproduced within {t.tolerance:g} of ours; "
        f"{cmp.within} of {10 * len(t.rows)} are (largest deviation among them: {_largest(cmp)}).  "
        "**Bold**: entries that are not.",
        "",
        "| row | t2 paper | t2 ours | B1 paper | B1 ours | B2 paper | B2 ours | B3 paper | B3 ours |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in cmp.rows:
        bad = [i in r.misprinted for i in range(10)]
        cells = [
            str(r.index),
            f"**{_num(r.printed[0])}**" if bad[0] else _num(r.printed[0]),
            _ours(r.ours[0]) if r.ours is not None else "-",
        ]
        for i in range(3):
            span = slice(1 + 3 * i, 4 + 3 * i)
            cells += [_vec(r.printed[span], bad[span]), _vec(r.ours[span], fmt=_ours) if r.ours is not None else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"Entries of {t.name} that do not satisfy the constraints, with the value that does (ours):", ""]
    for r in cmp.rows:
        if r.ours is None:
            lines.append(f"- row {r.index}: no mode of ours matches it.")
        if r.ours is None or not r.misprinted:
            continue
        named = ", ".join(
            f"{ENTRY_LABELS[i]} printed {_num(r.printed[i])}, constraints give {_ours(r.ours[i])}" for i in r.misprinted
        )
        broken = ", ".join(
            f"{name} = {value:{'.4f' if 'off' in name else '+.4f'}}" for name, value in r.violated.items()
        )
        lines.append(
            f"- row {r.index}: {named}.  The printed row gives {broken}; with these entries replaced, "
            f"the largest residual is {r.corrected:.1e}."
        )
    return lines


def _listings_section(e1: TableComparison, listings: Sequence[Listing]) -> list[str]:
    p = EXAMPLE1_AS_PRINTED
    shipped = load_mechanism(TABLE3.example)
    best = max(x.comparison.within for x in listings)
    lines = [
        "## 1. The examples' parameter listings",
        "",
        f"Example 1 (Sec. 5.1) as printed: d = {_listing(p['d'])}, gamma = {_listing(p['gamma_deg'])} deg, "
        f"l = {_listing(p['l'])}, A = {', '.join(_listing(a) for a in p['A'])}, "
        f"Z = {', '.join(_listing(z) for z in p['Z'])}, default limb frames.  "
        f"The built-in `example1` (`ppsfda examples example1`) is this listing: {'yes' if example1_is_as_printed() else 'NO'}.  "
        f"It gives {len(e1.solution.poses)} real modes and reproduces {e1.within} of {10 * len(TABLE2.rows)} "
        f"entries of Table 2 (section 2).",
        "",
        f"Example 2 (Sec. 5.2) prints d = {_listing(EXAMPLE2_AS_PRINTED['d'])}, l = "
        f"{_listing(EXAMPLE2_AS_PRINTED['l'])}, gamma = 45 deg, on the paper base.  Each distinct permutation of the "
        f"two printed lists, solved and set beside Table 3 ({10 * len(TABLE3.rows)} entries, tolerance "
        f"{TABLE3.tolerance:g}):",
        "",
        "| d | l | real modes | Table 3's t2 column | entries reproduced | note |",
        "|---|---|---|---|---|---|",
    ]
    for x in listings:
        notes = []
        if x.d == EXAMPLE2_AS_PRINTED["d"] and x.l == EXAMPLE2_AS_PRINTED["l"]:
            notes.append("as printed")
        if np.allclose(x.d, shipped.d) and np.allclose(x.l, shipped.inputs):
            notes.append("the built-in `example2` (limbs 1 and 2 exchanged)")
        if x.comparison.within == best:
            notes.append("**reproduces the most**")
        lines.append(
            f"| {_listing(x.d)} | {_listing(x.l)} | {len(x.comparison.solution.poses)} | "
            f"{'yes' if x.t2_column else 'no'} | {x.comparison.within} | {'; '.join(notes)} |"
        )
    return lines


def _appendix_section(result: AppendixDiff, notes: dict[str, tuple[str, ...]]) -> list[str]:
    lines = [
        "## 4. The appendix: a0..a8 of Eq. 37",
        "",
        f"`python -m ppsfda_derive.paper.appendix` (`ppsfda appendix-diff`): the transcription `{result.transcription}` against "
        f"`derive_paper_base()`, modulo s_i^2 + c_i^2 = 1, with the common factor read off a8: paper = ours * "
        f"({result.factor}){', as the paper normalises' if result.factor_as_stated else ', NOT as the paper states'}.  "
        "Where unread passages (ILLEGIBLE_n) could add terms, nothing is compared.",
        "",
        "| coefficient | verdict |",
        "|---|---|",
        *(f"| {c.name} | {c.verdict} |" for c in result.coefficients),
        "",
    ]
    for c in result.coefficients:
        if c.differences:
            lines.append(f"Terms of {c.name} that differ (paper | ours, relabeling {c.relabeling}):")
            lines += ["", *(f"- `{d.paper}` | `{d.ours}`" for d in c.differences), ""]
    reached = [f"{c.name} {c.uncertain_agreeing} of {c.uncertain}" for c in result.coefficients if c.uncertain]
    lines += [
        f"Readable terms that unread passages could change, equal to ours (not decisive): {', '.join(reached)}.",
        "",
        "Not read (the transcription's own heading of each passage; its `illegible` entries say more):",
        "",
    ]
    lines += [
        f"- {c.name}: " + "; ".join(note.split(":", 1)[0] for note in notes[c.name]) + "."
        for c in result.coefficients
        if notes[c.name]
    ]
    return lines


def _claims_section() -> list[str]:
    """The paper's timings (the tracked report): ours are measured into :data:`TIMINGS_FILE`."""
    lines = [
        TIMINGS_BEGIN,
        "## 5. Timings",
        "",
        f"Paper: {PAPER_MACHINE}.  Ours depend on the machine, so they are not in this file: "
        f"`make reproduction` measures them and writes `{TIMINGS_FILE}` (not tracked), with the machine.",
        "",
        "| task | paper, method | paper | paper memory |",
        "|---|---|---|---|",
    ]
    lines += [f"| {c.task} | {c.method} | {c.seconds:g} s | {c.memory_mb:g} MB |" for c in CLAIMED_TIMINGS]
    return [*lines, "", TIMINGS_END]


def timings_report(t: Timings) -> str:
    """The measured timings beside the paper's, with the machine (:data:`TIMINGS_FILE`)."""
    return "\n".join(["# Paper reproduction: timings on this machine", "", *_timings_section(t)[1:-1], ""])


def _timings_section(t: Timings) -> list[str]:
    claimed = {(c.task, c.method): c for c in CLAIMED_TIMINGS}
    solve_cell = {name: f"{1e3 * t.solve_s[name]:.2f} ms per `solve` (method `{t.method[name]}`)" for name in t.solve_s}
    ours = {
        "Example 1, all configurations": solve_cell[TABLE2.example],
        "Example 2, all configurations": solve_cell[TABLE3.example],
        "Example 2, substituting into Eq. 37": f"{1e6 * t.coefficients_s:.1f} us per call (a0..a8 and numpy.roots)",
    }
    lines = [
        TIMINGS_BEGIN,
        "## 5. Timings",
        "",
        f"Paper: {PAPER_MACHINE}.  Ours: {t.machine}; generated NumPy code, per call, best of 5 repeats; "
        "memory not measured.",
        "",
        "| task | paper, method | paper | paper memory | ours |",
        "|---|---|---|---|---|",
    ]
    for (task, method), c in claimed.items():
        lines.append(
            f"| {task} | {method} | {c.seconds:g} s | {c.memory_mb:g} MB | "
            f"{ours[task] if method != 'Dixon resultant' else '-'} |"
        )
    lines += [
        "",
        f"Deriving the symbolic octic and back substitution once (`derive_paper_base()`, SymPy; the paper "
        f"does not say whether its totals include its symbolic derivation): {t.derivation_s:.2f} s.",
        "",
        TIMINGS_END,
    ]
    return lines


def _closing(tables: Sequence[TableComparison], listings: Sequence[Listing], result: AppendixDiff) -> list[str]:
    lines = ["## 6. Closing note", "", "What the paper got wrong, as computed above:", ""]
    for relabeling in sorted({c.relabeling for c in result.coefficients if c.relabeling != "none"}):
        agreeing = [
            c.name for c in result.coefficients if c.relabeling == relabeling and c.compared and not c.differences
        ]
        if agreeing:
            lines.append(
                f"- Appendix: {', '.join(agreeing)} agree with ours (where read) only after relabeling "
                f"{relabeling} (our index to the paper's): the appendix's indices are not those of the "
                "paper base (docs/mechanism-format.md), B1 = (t1, l1 c1, l1 s1), B2 = (l2 s2, t2, l2 c2), "
                "B3 = (l3 c3, l3 s3, t3)."
            )
    for c in result.coefficients:
        if c.differences:
            after = f" (relabeling {c.relabeling})" if c.relabeling != "none" else ""
            lines.append(
                f"- Appendix, {c.name}: {len(c.differences)} term(s) differ{after}: "
                + "; ".join(f"printed `{d.paper}`, derived `{d.ours}`" for d in c.differences)
                + "."
            )
    for cmp in tables:
        for r in cmp.rows:
            if r.misprinted and r.ours is not None:
                lines.append(
                    f"- {cmp.table.name}, row {r.index}: "
                    + ", ".join(
                        f"{ENTRY_LABELS[i]} {_num(r.printed[i])} (should be {_ours(r.ours[i])})" for i in r.misprinted
                    )
                    + "."
                )
    printed = next(x for x in listings if x.d == EXAMPLE2_AS_PRINTED["d"] and x.l == EXAMPLE2_AS_PRINTED["l"])
    best = max(listings, key=lambda x: x.comparison.within)
    lines.append(
        f"- Example 2's listing (d = {_listing(printed.d)}, l = {_listing(printed.l)}) gives "
        f"{len(printed.comparison.solution.poses)} real modes and {printed.comparison.within} of "
        f"{10 * len(TABLE3.rows)} entries of Table 3; the listing that reproduces the most "
        f"({best.comparison.within}) is d = {_listing(best.d)}, l = {_listing(best.l)} (section 1)."
    )
    unread = [f"{c.name} ({len(c.unread)})" for c in result.coefficients if c.unread]
    blind = [c.name for c in result.coefficients if c.compared == 0]
    lines += [
        "",
        f"What we could not read: the passages listed in section 4 (ILLEGIBLE_n symbols: {', '.join(unread)}); "
        "there the comparison is partial"
        + (f", and for {', '.join(blind)} nothing could be compared" if blind else "")
        + ".",
        "",
    ]
    return lines


def _residuals(tables: Sequence[TableComparison]) -> str:
    """Whether every mode of ours meets the three distances to ``RESIDUAL_TOL``."""
    worst = max(p.residual for cmp in tables for p in cmp.solution.poses)
    return (
        f"every mode of ours satisfies the constraints to {RESIDUAL_TOL:g}"
        if worst < RESIDUAL_TOL
        else f"NOT every mode of ours satisfies the constraints (largest residual {worst:.1e})"
    )


def render(
    result: AppendixDiff,
    notes: dict[str, tuple[str, ...]],
    tables: Sequence[TableComparison],
    listings: Sequence[Listing],
    timings: Timings | None,
) -> str:
    """The report (``notes``: the transcription's note on each unread passage, by
    coefficient); without ``timings`` the timings section is left empty."""
    lines = [
        "# Paper reproduction: Huang, Ma, Su (2019) against ppsfda",
        "",
        "Generated by `python -m ppsfda_tools.reproduction` (do not edit): `tests/tools/test_reproduction_report.py` regenerates "
        "everything outside the timings section and fails if it differs.  The printed values are in "
        '`derive/paper/tables.py`, the appendix in `derive/paper/appendix_eq37.toml`; "ours" is what the code '
        f"computes: {_residuals(tables)}.",
        "",
        *_listings_section(tables[0], listings),
        "",
        *_table_section(tables[0], "2. Table 2 (Example 1) beside our solutions"),
        "",
        *_table_section(tables[1], "3. Table 3 (Example 2, limbs 1 and 2 exchanged) beside our solutions"),
        "",
        *_appendix_section(result, notes),
        "",
        *(_timings_section(timings) if timings else _claims_section()),
        "",
        *_closing(tables, listings, result),
    ]
    return "\n".join(lines)


def strip_timings(text: str) -> str:
    """``text`` with the body of the timings section removed."""
    pattern = re.escape(TIMINGS_BEGIN) + ".*?" + re.escape(TIMINGS_END)
    return re.sub(pattern, TIMINGS_BEGIN + "\n" + TIMINGS_END, text, flags=re.DOTALL)


def report(octic: Sequence | None = None, timings: Timings | None = None) -> str:
    """Compute everything and render it (``octic``: a0..a8 if already derived)."""
    transcription = load_transcription()
    result = diff_appendix(transcription, derived_octic() if octic is None else octic)
    tables = [compare_table(t, load_mechanism(t.example)) for t in (TABLE2, TABLE3)]
    notes = {name: t.illegible for name, t in transcription.items()}
    return render(result, notes, tables, example2_listings(), timings)


@click.command()
@click.option(
    "--out", type=click.Path(dir_okay=False, path_type=Path), default=REPORT, show_default="docs/paper-reproduction.md"
)
@click.option("--check", is_flag=True, help="Write nothing; exit 1 with a diff if OUT (timings aside) has drifted.")
@click.option(
    "--timings",
    "timings_file",
    type=click.Path(dir_okay=False),
    default=TIMINGS_FILE,
    show_default=True,
    help="Where the timings measured on this machine go (not tracked).",
)
def main(out: Path, check: bool, timings_file: str) -> None:
    """Write the paper-reproduction report (measuring the timings here), or check it."""
    if check:
        old = out.read_text(encoding="utf-8") if out.exists() else ""
        diff = "".join(
            difflib.unified_diff(
                strip_timings(old).splitlines(keepends=True),
                strip_timings(report()).splitlines(keepends=True),
                fromfile=f"{out} (checked in)",
                tofile=f"{out} (computed now)",
            )
        )
        if diff:
            click.echo(diff, nl=False)
            sys.exit(1)
        click.echo(f"{out}: up to date (timings not compared)")
        return
    timings, octic = measure_timings()
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(report(octic), encoding="utf-8")
    measured = Path(timings_file)
    measured.parent.mkdir(parents=True, exist_ok=True)
    measured.write_text(timings_report(timings), encoding="utf-8")
    click.echo(f"wrote {out} and {measured} (the timings on this machine)")


if __name__ == "__main__":
    main()
