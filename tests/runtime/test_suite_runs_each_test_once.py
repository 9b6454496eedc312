"""``make test`` runs each test once (tests/conftest.py): the full suite leaves out the tests
that passed in the runtime environment, but only for a file written for this very tree."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests import conftest


@pytest.fixture
def tree(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A small checkout in place of the real one: a source, a test, the two config files."""
    for name, text in {
        "src/ppsfda_fast/solver.py": "x = 1\n",
        "generated/contracts.py": "Y = 2\n",
        "tests/runtime/test_a.py": "def test_a(): pass\n",
        "setup.py": "",
        "pyproject.toml": "",
        "README.md": "# ppsfda\n",
        "docs/architecture.md": "layers\n",
        "src/ppsfda_fast/examples/example1.toml": "[design]\n",
    }.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    monkeypatch.setattr(conftest, "ROOT", tmp_path)
    return tmp_path


@pytest.mark.parametrize(
    "changed",
    [
        "src/ppsfda_fast/solver.py",
        "src/ppsfda_fast/examples/example1.toml",
        "generated/contracts.py",
        "tests/runtime/test_a.py",
        "README.md",
        "docs/architecture.md",
    ],
)
def test_the_digest_follows_every_file_the_tests_read(tree: Path, changed: str) -> None:
    before = conftest.tree_digest()
    (tree / changed).write_text((tree / changed).read_text() + "# edited\n")
    assert conftest.tree_digest() != before


def test_the_digest_ignores_what_builds_and_runs_leave(tree: Path) -> None:
    before = conftest.tree_digest()
    for name in (
        "src/ppsfda_fast/engine/_fastmodes.cpython-311-x86_64-linux-gnu.so",
        "src/ppsfda_fast/__pycache__/solver.cpython-311.pyc",
        "src/ppsfda.egg-info/PKG-INFO",
        "build/runtime-passed.txt",
        ".venv-runtime/lib/site.py",
        ".hypothesis/examples/x",
        ".mypy_cache/3.11/x.json",
        "packaging/ppsfda-derive/build/lib/x.py",
    ):
        (tree / name).parent.mkdir(parents=True, exist_ok=True)
        (tree / name).write_text("built")
    assert conftest.tree_digest() == before


def test_a_file_of_this_tree_names_the_tests_to_leave_out(tree: Path) -> None:
    file = tree / "build" / "passed.txt"
    file.parent.mkdir(exist_ok=True)
    file.write_text(f"# tree {conftest.tree_digest()}\ntests/runtime/test_a.py::test_a\n")
    ids, line = conftest._passed_in(str(file))
    assert ids == {"tests/runtime/test_a.py::test_a"}
    assert line.startswith("1 tests passed in this tree's runtime environment")


def test_a_file_of_another_tree_leaves_out_nothing(tree: Path) -> None:
    file = tree / "build" / "passed.txt"
    file.parent.mkdir(exist_ok=True)
    file.write_text(f"# tree {conftest.tree_digest()}\ntests/runtime/test_a.py::test_a\n")
    (tree / "src/ppsfda_fast/solver.py").write_text("x = 2\n")  # the code changed since
    ids, line = conftest._passed_in(str(file))
    assert ids == set() and "another tree; every test runs" in line
    ids, line = conftest._passed_in(str(tree / "missing.txt"))
    assert ids == set() and "no such file; every test runs" in line
    (tree / "empty.txt").write_text("")
    ids, line = conftest._passed_in(str(tree / "empty.txt"))
    assert ids == set() and "another tree; every test runs" in line


def test_the_file_has_the_tree_as_the_run_started(tree: Path) -> None:
    """An edit made while the runtime tests run was not tested there: the file must not
    vouch for it."""
    log = conftest.PassedLog(tree / "build" / "passed.txt")  # build/: left out of the digest, as make test's
    started = conftest.tree_digest()
    (tree / "src/ppsfda_fast/solver.py").write_text("x = 3\n")  # edited during the run
    log.pytest_sessionfinish()
    assert (tree / "build" / "passed.txt").read_text().splitlines()[0] == f"# tree {started}"
    assert conftest._passed_in(str(tree / "build" / "passed.txt"))[0] == set()


def test_only_calls_that_passed_are_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(conftest, "tree_digest", lambda: "d")
    log = conftest.PassedLog(tmp_path / "out" / "passed.txt")

    def report(nodeid: str, when: str, outcome: str, xfail: bool = False) -> pytest.TestReport:
        rep = pytest.TestReport(nodeid, ("f.py", 0, nodeid), {}, outcome, None, when, [])
        if xfail:
            rep.wasxfail = "why"  # type: ignore[attr-defined]
        return rep

    for rep in (
        report("t::passed", "setup", "passed"),
        report("t::passed", "call", "passed"),
        report("t::failed", "call", "failed"),
        report("t::skipped", "setup", "skipped"),
        report("t::xpassed", "call", "passed", xfail=True),
    ):
        log.pytest_runtest_logreport(rep)
    log.pytest_sessionfinish()
    assert (tmp_path / "out" / "passed.txt").read_text() == "# tree d\nt::passed\n"
