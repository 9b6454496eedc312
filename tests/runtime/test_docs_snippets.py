"""Every snippet of README.md and docs/*.md runs as written.

The fenced ``python`` blocks run whole; each ``ppsfda ...`` line of a ``sh``/``bash``/
``console`` block runs as one command (in-process, in a temporary folder holding the
placeholder files the docs name: ``my_machine.toml``, ``rows.npy``); ``toml`` blocks load
as mechanisms.  A snippet that cannot run here is skipped by name, with its reason, from
:data:`SKIPPED` or for a missing extra; none is left out silently.
"""

from __future__ import annotations

import re
import shlex
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast.cli.main import main
from ppsfda_fast.examples import builtin_text
from ppsfda_fast.model.mechanism import mechanism_from_dict

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SHELL = {"sh", "bash", "console", "shell"}
FENCE = re.compile(r"^(?P<indent>[ ]*)```(?P<lang>\w*)[ ]*$")

#: snippets not run, by a text they contain, and why (each one shows up as a named skip)
SKIPPED = {
    "make ": "a make target builds environments in minutes: `make example` is timed in the README, CI runs `make test`",
    "tcp://HEAD:8786": "needs a dask cluster at HEAD",
    "dask scheduler": "starts a dask cluster",
    "dask worker": "starts a dask cluster",
    "appendix-diff": "needs the derivation (the [derive] extra), not the runtime",
    "pip install": "installs the package (the packaging tests install it)",
    "ppsfda_tools.core_bench": "a benchmark of minutes (the tools)",
}
#: snippets that need an extra, by a text they contain: (module, extra)
NEEDS = {".zarr": ("zarr", "zarr"), "ppsfda plot": ("matplotlib", "plot")}


@dataclass(frozen=True)
class Snippet:
    """One runnable piece of a doc: a whole block (python, toml) or one shell command."""

    where: str
    lang: str
    text: str
    #: the commands before it in its block that write a file it may read (``CMD > FILE``)
    setup: tuple[str, ...] = ()


def _blocks(path: Path) -> list[tuple[int, str, str]]:
    """The fenced blocks of ``path``: (line of the fence, language, text without the indent)."""
    blocks, lines, k = [], path.read_text(encoding="utf-8").splitlines(), 0
    while k < len(lines):
        opening = FENCE.match(lines[k])
        if opening is None:
            k += 1
            continue
        indent, body = len(opening["indent"]), []
        k += 1
        while not lines[k].strip().startswith("```"):
            body.append(lines[k][indent:])
            k += 1
        blocks.append((k - len(body), opening["lang"], "\n".join(body) + "\n"))
        k += 1
    return blocks


def _commands(text: str) -> list[str]:
    """The commands of a shell block: continuation lines joined, comments dropped."""
    joined = re.sub(r"\\\n\s*", " ", text)
    return [line.split(" #")[0].strip() for line in joined.splitlines() if line.strip()]


def snippets() -> list[Snippet]:
    """Every python, toml and shell snippet of the docs, in order."""
    found = []
    for path in DOCS:
        for line, lang, text in _blocks(path):
            where = f"{path.relative_to(ROOT)}:{line}"
            if lang in SHELL:
                commands = _commands(text)
                found += [
                    Snippet(where, "sh", command, tuple(c for c in commands[:k] if " > " in c))
                    for k, command in enumerate(commands)
                ]
            elif lang in ("python", "toml"):
                found.append(Snippet(where, lang, text))
    return found


SNIPPETS = snippets()


def _skip_reason(snippet: Snippet) -> str | None:
    for text, reason in SKIPPED.items():
        if text in snippet.text:
            return reason
    for text, (module, extra) in NEEDS.items():
        if text in snippet.text:
            try:
                __import__(module)
            except ImportError:
                return f"needs the [{extra}] extra ({module} is not installed here)"
    return None


@pytest.fixture
def placeholders(tmp_path, monkeypatch):
    """A folder with the files the docs name as the user's own."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my_machine.toml").write_text(builtin_text("example1"), encoding="utf-8")
    np.save(tmp_path / "rows.npy", np.array([[5.0, 5.0, 5.0], [5.1, 5.0, 4.9], [5.2, 4.8, 5.0]]))
    return tmp_path


def run_shell(command: str) -> None:
    """One ``ppsfda ...`` command, ``> FILE`` taking its output; it must succeed."""
    command, _, redirect = command.partition(" > ")
    args = shlex.split(command)
    assert Path(args[0]).name == "ppsfda", f"not a ppsfda command: {command!r} (run it, or name it in SKIPPED)"
    result = CliRunner().invoke(main, args[1:], catch_exceptions=False)
    assert result.exit_code == 0, f"{command}: exit {result.exit_code}: {result.output}"
    if redirect:
        Path(redirect.strip()).write_text(result.stdout, encoding="utf-8")


def run_snippet(snippet: Snippet) -> None:
    """Run one snippet as its kind runs."""
    if snippet.lang == "python":
        exec(compile(snippet.text, snippet.where, "exec"), {"__name__": "__snippet__"})
    elif snippet.lang == "toml":
        mechanism_from_dict(tomllib.loads(snippet.text), "snippet")
    else:
        for command in (*snippet.setup, snippet.text):
            run_shell(command)


@pytest.mark.parametrize("snippet", SNIPPETS, ids=[f"{s.where} {s.text.splitlines()[0][:60]}" for s in SNIPPETS])
def test_snippet_runs(snippet: Snippet, placeholders) -> None:
    reason = _skip_reason(snippet)
    if reason is not None:
        pytest.skip(reason)
    run_snippet(snippet)


def test_every_doc_has_its_snippets_found() -> None:
    """The extraction sees the README's blocks (a fence it misread would hide them all)."""
    readme = [s for s in SNIPPETS if s.where.startswith("README.md")]
    assert {s.lang for s in readme} == {"sh", "python", "toml"}
    assert any("ppsfda track" in s.text for s in readme)


def test_a_broken_snippet_fails() -> None:
    """The runner is not lenient: a failing command or block raises, naming the snippet."""
    with pytest.raises(AssertionError, match="no_such_file.toml"):
        run_shell("ppsfda solve no_such_file.toml")
    with pytest.raises(NameError):
        run_snippet(Snippet("README.md:1", "python", "undefined_name\n"))
