"""The appendix diff (derive/paper/appendix.py): the transcription of Eq. 37 against the derived octic."""

from __future__ import annotations

import json
import random
import re
import tomllib

import click
import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_derive.paper.command import appendix_diff_command
from ppsfda_fast.generated import cga_octic as cga_generated
from tests.helpers.tolerances import COEFFICIENT_TOL

sp = pytest.importorskip("sympy")
pytest.importorskip("galgebra")

from ppsfda_derive.paper.appendix import (  # noqa: E402
    COEFFICIENTS,
    TRANSCRIPTION,
    Relabeling,
    appendix_diff,
    derived_octic,
    diff_appendix,
    load_transcription,
    relabelings,
)

_GAMMA = "after relabeling gamma_1 <-> gamma_2"
#: A REGRESSION PIN, not an oracle: the verdicts as ``python -m ppsfda_derive.paper.appendix``
#: printed them when the transcription was checked in; a change of any verdict must be
#: noticed (and explained).  The fully transcribed a8, a7, a6 are checked independently by
#: numbers in test_fully_transcribed_coefficients_agree_by_numbers; the partly transcribed
#: a5..a0 have no independent check (their unread passages cannot be evaluated).
PINNED_VERDICTS = {
    "a8": "agrees",
    "a7": f"agrees {_GAMMA}",
    "a6": f"agrees {_GAMMA}",
    "a5": f"partly transcribed: the readable terms differ (2 terms {_GAMMA}; 8 of 15 length monomials compared)",
    "a4": f"partly transcribed: the readable terms agree {_GAMMA} (36 of 39 length monomials compared)",
    "a3": f"partly transcribed: the readable terms agree {_GAMMA} (46 of 55 length monomials compared)",
    "a2": f"partly transcribed: the readable terms agree {_GAMMA} (56 of 102 length monomials compared)",
    "a1": f"partly transcribed: the readable terms agree {_GAMMA} (18 of 118 length monomials compared)",
    "a0": "partly transcribed: nothing comparable (the unread passages can reach all 171 length monomials)",
}
#: the ILLEGIBLE_n passages of each coefficient (a pin of the transcription, checked against
#: its raw text in test_transcription_parses)
UNREAD = {"a8": 0, "a7": 0, "a6": 0, "a5": 6, "a4": 3, "a3": 1, "a2": 1, "a1": 17, "a0": 19}
PERTURBATION = "7*d1*l2*s3**4"


@pytest.fixture(scope="module")
def result():
    return diff_appendix(load_transcription(), derived_octic())


def _verdicts(report: dict) -> dict[str, str]:
    """The verdicts of a ``--json`` report."""
    return {c["name"]: c["verdict"] for c in report["coefficients"]}


def test_transcription_parses():
    transcription = load_transcription()
    assert tuple(transcription) == COEFFICIENTS
    assert {name: len(t.unread) for name, t in transcription.items()} == UNREAD
    raw = tomllib.loads(TRANSCRIPTION.read_text(encoding="utf-8"))  # the passages, counted in the text
    assert {name: len(set(re.findall(r"ILLEGIBLE_\d+", raw[name]["expr"]))) for name in COEFFICIENTS} == UNREAD
    for t in transcription.values():
        assert t.status == ("transcribed" if not t.unread else "partly transcribed")


def test_verdicts_are_stable(result):
    assert result.factor == "-s3**4" and result.factor_as_stated
    assert {c.name: c.verdict for c in result.coefficients} == PINNED_VERDICTS


def test_a5_lists_the_paper_term_beside_ours(result):
    """A regression pin of the differing terms (as the diff printed them when written)."""
    a5 = next(c for c in result.coefficients if c.name == "a5")
    assert [(d.paper, d.ours) for d in a5.differences] == [
        ("-c2*d1**2*l1*s3**4", "-6*c2*d1**2*l1*s3**4"),
        ("-c2*d2**2*l1*s3**4", "-6*c2*d2**2*l1*s3**4"),
    ]
    a7 = next(c for c in result.coefficients if c.name == "a7")
    assert a7.differences_unrelabeled == 2 and not a7.differences  # c2 printed where ours has c1


def test_cli_prints_nine_verdicts_then_details():
    out = CliRunner().invoke(appendix_diff, [])
    assert out.exit_code == 0, out.output
    lines = out.stdout.splitlines()
    assert lines[3:12] == [f"{name}: {PINNED_VERDICTS[name]}" for name in COEFFICIENTS]
    assert lines[13].startswith("details")
    assert "    -c2*d1**2*l1*s3**4 | -6*c2*d1**2*l1*s3**4" in lines


def _perturbed(tmp_path, old: str, new: str):
    text = TRANSCRIPTION.read_text(encoding="utf-8")
    section = re.search(r"^\[a6\]\n(?:.*\n)*?expr = \"", text, re.MULTILINE)
    start = section.end()
    assert text.startswith(old, start)
    path = tmp_path / "perturbed.toml"
    path.write_text(text[:start] + new + text[start + len(old) :], encoding="utf-8")
    return path


def test_perturbed_transcription_is_reported_with_the_term(tmp_path):
    path = _perturbed(tmp_path, "-2*s3**4", f"{PERTURBATION} - 2*s3**4")
    out = CliRunner().invoke(appendix_diff, ["--transcription", str(path), "--json"])
    assert out.exit_code == 0, out.output
    report = json.loads(out.stdout)
    assert _verdicts(report) == {**PINNED_VERDICTS, "a6": f"differs (1 term {_GAMMA})"}
    a6 = next(c for c in report["coefficients"] if c["name"] == "a6")
    assert a6["differences"] == [{"paper": PERTURBATION, "ours": "0"}]


def test_unreadable_transcription_exits_2_naming_the_coefficient(tmp_path):
    path = _perturbed(tmp_path, "-2*s3**4", "-2*s3**4*((")
    out = CliRunner().invoke(appendix_diff, ["--transcription", str(path)])
    assert out.exit_code == 2
    assert out.stdout == ""
    assert out.stderr.count("\n") == 1 and out.stderr.startswith("error: a6: expr does not parse")


def test_relabelings_simplest_first():
    every = relabelings()
    assert len(set(every)) == 216 and every[0] == Relabeling()
    assert [r.rank for r in every] == sorted(r.rank for r in every)
    assert Relabeling(gamma=(2, 1, 3)).describe() == "gamma_1 <-> gamma_2"
    assert Relabeling((2, 3, 1), (2, 3, 1), (2, 3, 1)).describe() == "1 -> 2 -> 3 -> 1 in gamma, l and d"
    assert Relabeling(l=(3, 1, 2), d=(1, 3, 2)).describe() == "l_1 -> l_3 -> l_2 -> l_1, d_2 <-> d_3"


def test_ppsfda_subcommand_forwards_its_options():
    group = click.Group("ppsfda", commands=[appendix_diff_command])
    out = CliRunner().invoke(group, ["appendix-diff", "--json"])
    assert out.exit_code == 0, out.output
    assert _verdicts(json.loads(out.stdout)) == PINNED_VERDICTS


#: the fully transcribed coefficients and the relabeling of ours each agrees after:
#: index k of the generated octic, and whether gamma_1 and gamma_2 are exchanged
FULLY_TRANSCRIBED = {"a8": (8, False), "a7": (7, True), "a6": (6, True)}


def test_fully_transcribed_coefficients_agree_by_numbers():
    """Independent of the symbolic comparison (normal forms modulo s^2 + c^2 = 1, the
    relabeling search): random angles, sides and inputs substituted into the transcribed
    text (read with SymPy alone) and into the generated octic (floating point).  The
    paper's a_k is -s3^4 times ours, so ours is monic and a8 is the paper's -s3^4; a7 and
    a6 agree only with gamma_1 and gamma_2 exchanged, and a7 differs without it."""
    raw = tomllib.loads(TRANSCRIPTION.read_text(encoding="utf-8"))
    names = [f"{k}{i}" for k in "dcsl" for i in (1, 2, 3)]
    symbols = sp.symbols(names)
    printed = {name: sp.sympify(raw[name]["expr"], locals=dict(zip(names, symbols))) for name in FULLY_TRANSCRIBED}
    rng = random.Random(37)
    for _ in range(50):
        gamma = [rng.uniform(-np.pi, np.pi) for _ in range(3)]
        d = [rng.uniform(2, 15) for _ in range(3)]
        l = [rng.uniform(1, 12) for _ in range(3)]
        c, s = [np.cos(g) for g in gamma], [np.sin(g) for g in gamma]
        values = dict(zip(symbols, [*d, *c, *s, *l]))
        ours = np.asarray(cga_generated.coefficients(*d, *c, *s, *l), dtype=float)
        swapped = np.asarray(cga_generated.coefficients(*d, c[1], c[0], c[2], s[1], s[0], s[2], *l), dtype=float)
        factor = -(s[2] ** 4)
        assert ours[8] == pytest.approx(1.0, rel=COEFFICIENT_TOL)
        for name, (k, exchanged) in FULLY_TRANSCRIBED.items():
            paper = float(printed[name].subs(values))
            size = float(sum(abs(term.subs(values)) for term in sp.Add.make_args(sp.expand(printed[name]))))
            assert abs(paper - factor * (swapped if exchanged else ours)[k]) <= COEFFICIENT_TOL * size, name
        paper_a7 = float(printed["a7"].subs(values))
        assert abs(paper_a7 - factor * ours[7]) > 1e-6 * abs(factor), "a7 agrees without the relabeling"
