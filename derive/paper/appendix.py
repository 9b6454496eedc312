"""The paper's appendix (a0..a8 of Eq. 37) against the derived octic: ``python -m ppsfda_derive.paper.appendix``.

The transcription ``derive/paper/appendix_eq37.toml`` (installed with ``ppsfda_derive``) holds what the appendix prints,
unreadable passages replaced by symbols ``ILLEGIBLE_n``.  Both sides are reduced to
the normal form modulo ``s_i^2 + c_i^2 = 1`` of :class:`ppsfda_derive.octic.TrigRing`
(degree at most one in each ``c_i``) and compared term by term, up to one common
factor for all nine coefficients, read off ``a8``: the paper normalises Eq. 37 to
``a8 = -s3^4``, our octic is monic.

A coefficient with unread passages is compared where they cannot reach.  Every
``a_k`` is homogeneous of degree ``8 - k`` in the lengths ``d_i, l_i`` (``t2`` is a
length), so an expanded term ``m * ILLEGIBLE...`` with length monomial ``m`` can
only add to length monomials that ``m`` divides; the others are compared exactly.

Where a coefficient differs, the index permutations of the families ``gamma``
(``c_i, s_i`` together), ``l`` and ``d`` are tried, simplest first, and the
differing terms are listed as the paper's term beside ours.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import json
import sys
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import click
import sympy as sp
from sympy.polys.rings import PolyElement

from ppsfda_derive.model.construction import T2
from ppsfda_derive.model.octic import TrigRing
from ppsfda_derive.model.paper_base import PARAMETERS, C, D, L, S, derive_paper_base
from ppsfda_fast.errors import PpsfdaError, cut
from ppsfda_fast.model.readers import open_regular

TRANSCRIPTION = Path(__file__).resolve().parent / "appendix_eq37.toml"
#: how reports name the built-in transcription
TRANSCRIPTION_NAME = "derive/paper/appendix_eq37.toml"
#: the largest transcription read (the one installed is about 50 kB)
TRANSCRIPTION_MAX_BYTES = 1 << 22
#: the coefficients, highest power first (the paper prints a8 first)
COEFFICIENTS: tuple[str, ...] = tuple(f"a{k}" for k in range(8, -1, -1))
#: the paper's normalisation of Eq. 37
PAPER_A8 = -(S[2] ** 4)
STATUSES = ("transcribed", "partly transcribed", "illegible")
ILLEGIBLE = "ILLEGIBLE_"
_LENGTHS = (*D, *L)
_IDENTITY = (1, 2, 3)


class TranscriptionError(ValueError):
    """A transcription that cannot be compared; the message names the coefficient."""


@dataclass(frozen=True)
class Transcribed:
    """One coefficient as printed: ``expr`` in ``PARAMETERS`` and ``ILLEGIBLE_n`` symbols."""

    name: str
    status: str
    expr: sp.Expr
    illegible: tuple[str, ...]  # the transcriber's note on each ILLEGIBLE_n

    @property
    def unread(self) -> tuple[sp.Symbol, ...]:
        """The ``ILLEGIBLE_n`` symbols of ``expr``, by number."""
        found = [s for s in self.expr.free_symbols if s.name.startswith(ILLEGIBLE)]
        return tuple(sorted(found, key=lambda s: int(s.name.removeprefix(ILLEGIBLE))))


def _parse(name: str, table: object) -> Transcribed:
    if not isinstance(table, Mapping) or not isinstance(table.get("expr"), str):
        raise TranscriptionError(f"{name}: missing, or without an expr string")
    status = table.get("status")
    if status not in STATUSES:
        raise TranscriptionError(f"{name}: status must be one of {', '.join(STATUSES)}, got {status!r}")
    known = {str(s): s for s in PARAMETERS}
    try:
        expr = sp.sympify(table["expr"], locals=known)
    except (sp.SympifyError, SyntaxError, TypeError, ValueError) as exc:
        raise TranscriptionError(f"{name}: expr does not parse ({exc.__class__.__name__})") from None
    if not isinstance(expr, sp.Expr):
        raise TranscriptionError(f"{name}: expr is not an expression")
    for symbol in sorted(expr.free_symbols, key=str):
        number = symbol.name.removeprefix(ILLEGIBLE)
        if symbol not in PARAMETERS and not (symbol.name.startswith(ILLEGIBLE) and number.isdigit()):
            raise TranscriptionError(f"{name}: unknown symbol {symbol} in expr")
    if not expr.is_polynomial(*expr.free_symbols):
        raise TranscriptionError(f"{name}: expr is not a polynomial")
    notes = table.get("illegible", [])
    if not isinstance(notes, list) or not all(isinstance(n, str) for n in notes):
        raise TranscriptionError(f"{name}: illegible must be a list of strings")
    return Transcribed(name, status, expr, tuple(notes))


def load_transcription(path: Path = TRANSCRIPTION) -> dict[str, Transcribed]:
    """The tables ``a0..a8`` of the transcription of the appendix (Eq. 37): a regular file
    (a FIFO or a device is refused without blocking: the runtime's reader) of at most
    :data:`TRANSCRIPTION_MAX_BYTES`."""
    where = cut(str(path))
    try:
        with open_regular(Path(path), where) as handle:
            raw = handle.read(TRANSCRIPTION_MAX_BYTES + 1)
        if len(raw) > TRANSCRIPTION_MAX_BYTES:
            raise TranscriptionError(f"{where}: larger than {TRANSCRIPTION_MAX_BYTES} bytes; it is not read")
        data = tomllib.loads(raw.decode("utf-8"))
    except PpsfdaError as exc:
        raise TranscriptionError(str(exc)) from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise TranscriptionError(f"{where}: cannot read ({exc.__class__.__name__}: {cut(str(exc))})") from None
    return {name: _parse(name, data.get(name)) for name in COEFFICIENTS}


@dataclass(frozen=True)
class Relabeling:
    """Index permutations, ours to the paper's: ``gamma == (2, 1, 3)`` says that our
    ``gamma_1`` (``c1, s1``) is the paper's ``gamma_2`` and our ``gamma_2`` its ``gamma_1``."""

    gamma: tuple[int, int, int] = _IDENTITY
    l: tuple[int, int, int] = _IDENTITY
    d: tuple[int, int, int] = _IDENTITY

    @property
    def rank(self) -> int:
        """0: none; 1: one family moved, or all three by the same permutation; 2, 3: more."""
        moved = [p for p in (self.gamma, self.l, self.d) if p != _IDENTITY]
        return 1 if moved and self.gamma == self.l == self.d else len(moved)

    def substitution(self) -> dict[sp.Symbol, sp.Symbol]:
        """Each of our symbols to the paper's."""
        families = ((self.gamma, C), (self.gamma, S), (self.l, L), (self.d, D))
        return {symbols[i]: symbols[p[i] - 1] for p, symbols in families for i in range(3)}

    def describe(self) -> str:
        """``gamma_1 <-> gamma_2``, ``l_1 -> l_2 -> l_3 -> l_1``, ``1 <-> 2 in gamma, l and d``, or ``none``."""
        if self.rank == 0:
            return "none"
        if self.gamma == self.l == self.d:
            return f"{_cycle(self.gamma, '')} in gamma, l and d"
        named = (("gamma", self.gamma), ("l", self.l), ("d", self.d))
        return ", ".join(_cycle(p, f"{name}_") for name, p in named if p != _IDENTITY)


def _cycle(p: tuple[int, int, int], name: str) -> str:
    """A transposition as ``x1 <-> x2``, a 3-cycle as ``x1 -> x2 -> x3 -> x1`` (``x`` = ``name``)."""
    moved = [i for i in _IDENTITY if p[i - 1] != i]
    if len(moved) == 2:
        return f"{name}{moved[0]} <-> {name}{moved[1]}"
    return " -> ".join(f"{name}{i}" for i in (1, p[0], p[p[0] - 1], 1))


def relabelings() -> list[Relabeling]:
    """All 216 relabelings, simplest first (identity, then one family or all jointly, ...)."""
    perms = list(itertools.permutations(_IDENTITY))
    every = [Relabeling(g, l, d) for g in perms for l in perms for d in perms]
    return sorted(every, key=lambda r: r.rank)


@dataclass(frozen=True)
class TermDifference:
    """One monomial whose coefficients differ: the paper's term and ours (each ``"0"`` if absent)."""

    paper: str
    ours: str


@dataclass(frozen=True)
class CoefficientDiff:
    """The comparison of one ``a_k``."""

    name: str
    status: str
    verdict: str
    relabeling: str  # applied to ours before comparing ("none")
    compared: int  # length monomials compared
    length_monomials: int  # length monomials of ours and of the readable terms
    differences: tuple[TermDifference, ...]  # after the relabeling
    differences_unrelabeled: int
    unread: tuple[str, ...]  # ILLEGIBLE_n symbols
    uncertain_agreeing: int  # readable terms the unread passages reach that equal ours
    uncertain: int  # readable terms the unread passages reach


@dataclass(frozen=True)
class AppendixDiff:
    """The nine comparisons and the common factor ``paper = ours * factor``."""

    transcription: str
    factor: str
    factor_as_stated: bool  # factor == -s3^4
    coefficients: tuple[CoefficientDiff, ...]

    def to_json(self) -> dict:
        return dataclasses.asdict(self)


class _Comparison:
    """One coefficient in the ring: the paper's terms, ours, what can be compared."""

    def __init__(self, ctx: TrigRing, paper: PolyElement, ours: PolyElement, factor: PolyElement):
        self.ctx, self.ours, self.factor = ctx, ours, factor
        self.width = 1 + len(PARAMETERS)  # t2 and the design; ILLEGIBLE_n after them
        self.length_at = [ctx.symbols.index(s) for s in _LENGTHS]
        self.readable = {m: c for m, c in paper.terms() if not any(m[self.width :])}
        self.reach = {self.lengths(m) for m in paper.monoms() if any(m[self.width :])}
        self.cosines = [ctx.symbols.index(c) for c in C]
        # a factor free of the c_i keeps ours in normal form (degree <= 1 in each c_i)
        self.reduce_after = any(m[i] for m in factor.monoms() for i in self.cosines)
        self._comparable: dict[tuple[int, ...], bool] = {}

    def lengths(self, monom: tuple[int, ...]) -> tuple[int, ...]:
        return tuple(monom[i] for i in self.length_at)

    def comparable(self, monom: tuple[int, ...]) -> bool:
        """Whether no unread passage can add to the length monomial of ``monom``."""
        mu = self.lengths(monom)
        if mu not in self._comparable:
            self._comparable[mu] = not any(all(a <= b for a, b in zip(base, mu)) for base in self.reach)
        return self._comparable[mu]

    def scaled(self, relabeling: Relabeling) -> dict[tuple[int, ...], object]:
        """Ours relabeled into the paper's indices, times the common factor, in normal form."""
        index = {s: i for i, s in enumerate(self.ctx.symbols)}
        target = list(range(len(self.ctx.symbols)))
        for ours, theirs in relabeling.substitution().items():
            target[index[ours]] = index[theirs]
        moved = {}
        for monom, coef in self.ours.terms():
            new = [0] * len(monom)
            for i, e in enumerate(monom):
                new[target[i]] = e
            moved[tuple(new)] = coef
        product = self.ctx.ring(moved) * self.factor
        return dict((product.rem(self.ctx.ideal) if self.reduce_after else product).terms())

    def differing(self, scaled: Mapping) -> list[tuple[int, ...]]:
        zero = self.ctx.ring.domain.zero
        monoms = set(self.readable) | set(scaled)
        return sorted(
            (m for m in monoms if self.comparable(m) and self.readable.get(m, zero) != scaled.get(m, zero)),
            reverse=True,
        )

    def term(self, monom: tuple[int, ...], coef: object) -> str:
        return str(self.ctx.ring({monom: coef}).as_expr()) if coef else "0"


def _verdict(status: str, unread: bool, relabeling: Relabeling, n_diff: int, compared: int, total: int) -> str:
    after = f" after relabeling {relabeling.describe()}" if relabeling.rank else ""
    terms = f"{n_diff} term{'s' if n_diff != 1 else ''}"
    if not unread:
        return f"agrees{after}" if n_diff == 0 else f"differs ({terms}{after})"
    if compared == 0:
        return f"{status}: nothing comparable (the unread passages can reach all {total} length monomials)"
    scope = f"{compared} of {total} length monomials compared"
    if n_diff == 0:
        return f"{status}: the readable terms agree{after} ({scope})"
    return f"{status}: the readable terms differ ({terms}{after}; {scope})"


def compare_coefficient(ctx: TrigRing, printed: Transcribed, ours: PolyElement, factor: PolyElement) -> CoefficientDiff:
    """Compare one ``a_k`` as printed with ``factor`` times ours (Eq. 37).

    Unless they agree, the relabelings are tried in order and the first with the
    fewest differing terms is kept (ties: the most readable terms equal to ours
    among those the unread passages reach)."""
    cmp = _Comparison(ctx, ctx.reduce(printed.expr), ours, factor)
    zero = ctx.ring.domain.zero
    uncertain = [m for m in cmp.readable if not cmp.comparable(m)]

    def score(relabeling: Relabeling) -> tuple[int, int, dict, list]:
        scaled = cmp.scaled(relabeling)
        diff = cmp.differing(scaled)
        agreeing = sum(1 for m in uncertain if cmp.readable[m] == scaled.get(m, zero))
        return len(diff), -agreeing, scaled, diff

    candidates = relabelings()
    first = best = score(candidates[0])
    chosen = candidates[0]
    for relabeling in candidates[1:]:
        if best[:2] == (0, -len(uncertain)):
            break
        trial = score(relabeling)
        if trial[:2] < best[:2]:
            best, chosen = trial, relabeling
    n_diff, minus_agreeing, scaled, diff = best
    monoms = set(cmp.readable) | set(scaled)
    lengths = {cmp.lengths(m) for m in monoms}
    compared = {cmp.lengths(m) for m in monoms if cmp.comparable(m)}
    return CoefficientDiff(
        name=printed.name,
        status=printed.status,
        verdict=_verdict(printed.status, bool(printed.unread), chosen, n_diff, len(compared), len(lengths)),
        relabeling=chosen.describe(),
        compared=len(compared),
        length_monomials=len(lengths),
        differences=tuple(
            TermDifference(cmp.term(m, cmp.readable.get(m, zero)), cmp.term(m, scaled.get(m, zero))) for m in diff
        ),
        differences_unrelabeled=first[0],
        unread=tuple(s.name for s in printed.unread),
        uncertain_agreeing=-minus_agreeing,
        uncertain=len(uncertain),
    )


def diff_appendix(
    transcription: Mapping[str, Transcribed], octic: Sequence[sp.Expr], source: str = TRANSCRIPTION_NAME
) -> AppendixDiff:
    """Compare the transcribed ``a0..a8`` with the derived ``octic`` (``a0..a8``, Eq. 37)
    up to the common factor that ``a8`` fixes."""
    unread = sorted({s for t in transcription.values() for s in t.unread}, key=str)
    ctx = TrigRing(T2, PARAMETERS, tuple(zip(C, S)), extra=unread)
    ours = {f"a{k}": ctx.reduce(a) for k, a in enumerate(octic)}
    a8 = transcription["a8"]
    if a8.unread or not ours["a8"].is_ground or not ours["a8"]:
        raise TranscriptionError("a8: must be fully readable (it fixes the common factor), and ours a nonzero constant")
    factor = ctx.reduce(a8.expr).quo_ground(ours["a8"].LC)
    return AppendixDiff(
        transcription=source,
        factor=str(factor.as_expr()),
        factor_as_stated=factor == ctx.reduce(PAPER_A8),
        coefficients=tuple(compare_coefficient(ctx, transcription[n], ours[n], factor) for n in COEFFICIENTS),
    )


@functools.cache
def derived_octic() -> tuple[sp.Expr, ...]:
    """``a0..a8`` of Eq. 37 on the paper base (:func:`ppsfda_derive.paper_base.derive_paper_base`), once per process."""
    return derive_paper_base().octic


def format_text(result: AppendixDiff) -> str:
    """Nine verdict lines, then the details of each coefficient."""
    stated = "as the paper normalises" if result.factor_as_stated else f"NOT the paper's stated {PAPER_A8}"
    lines = [
        f"Appendix (a0..a8 of Eq. 37), {result.transcription}, against derive_paper_base(),",
        f"modulo s_i^2 + c_i^2 = 1; common factor from a8: paper = ours * ({result.factor}), {stated}.",
        "",
        *(f"{c.name}: {c.verdict}" for c in result.coefficients),
        "",
        "details (a relabeling maps our indices to the paper's; terms in normal form, ours times the factor)",
    ]
    for c in result.coefficients:
        lines.append(f"{c.name} ({c.status}{'; unread: ' + ', '.join(c.unread) if c.unread else ''})")
        lines.append(
            f"  compared {c.compared} of {c.length_monomials} length monomials"
            + (
                f"; the other {c.length_monomials - c.compared} can receive terms from unread passages"
                if c.compared < c.length_monomials
                else ""
            )
        )
        if c.relabeling != "none" and c.compared:
            lines.append(f"  relabeling {c.relabeling} (with our indices {c.differences_unrelabeled} terms differ)")
        elif c.relabeling != "none":
            lines.append(f"  relabeling {c.relabeling} (the one that makes the most readable terms equal ours)")
        if c.differences:
            lines.append("  terms that differ: paper | ours")
            lines += [f"    {d.paper} | {d.ours}" for d in c.differences]
        if c.uncertain:
            lines.append(
                f"  readable terms that unread passages reach: {c.uncertain_agreeing} of {c.uncertain}"
                " equal ours (not decisive)"
            )
    return "\n".join(lines)


@click.command("appendix-diff")
@click.option(
    "--transcription",
    type=click.Path(dir_okay=False, path_type=Path),
    default=TRANSCRIPTION,
    show_default=TRANSCRIPTION_NAME,
    help="The transcription of the appendix (TOML).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def appendix_diff(transcription: Path, as_json: bool) -> None:
    """Diff the paper's appendix (a0..a8 of Eq. 37) against the derived octic: one
    verdict per coefficient, then the terms that differ.  Exit 0 whenever the
    comparison ran, 2 when the transcription cannot be read."""
    source = TRANSCRIPTION_NAME if transcription.resolve() == TRANSCRIPTION else str(transcription)
    try:
        result = diff_appendix(load_transcription(transcription), derived_octic(), source)
    except TranscriptionError as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    click.echo(json.dumps(result.to_json(), indent=2) if as_json else format_text(result))


if __name__ == "__main__":
    appendix_diff()
