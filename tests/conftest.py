"""Fixtures and the markers of the layers.

The tests are grouped by layer (docs/architecture.md, "Tests by layer"):
``tests/runtime`` and ``tests/c`` need the runtime (``pip install ".[test]"``) and gcc;
``tests/derive`` (marker ``derive``) and ``tests/tools`` (marker ``tools``) need the
second distribution ppsfda-derive (``packaging/ppsfda-derive``); ``tests/packaging``
(marker ``packaging``) builds and installs the distributions in fresh venvs.  The
markers are set here from the folder, so ``-m "not derive and not tools"`` deselects
them.  Shared helpers live in
``tests/helpers``, never in a test module.

Run in parallel (``pytest -n 2``, pytest-xdist: ``make test`` does), each test carries an
``xdist_group`` (:data:`SHARED`; ``--dist loadgroup`` keeps a group on one worker): a test
module's tests stay together, so its module fixtures (a compiled harness, a venv) are built
once; the folders whose tests write in the checkout (``tests/packaging``: ``build/``,
``dist/``, egg-info; ``tests/tools``: ``build/core-bench-*``) are one group each, so none of
their tests runs beside another of the same folder.  Those two groups are collected first
(``--no-loadscope-reorder`` keeps that order), so that the longest groups do not start last.

Each test runs once in ``make test``: the runtime environment records the tests that passed
there (``--passed-file``), and the full suite deselects them (``--skip-passed``), but only when
the file was written for this very tree (:func:`tree_digest`, over every file of the checkout
but what builds and runs leave, as the runtime run started); a file from another tree, or
an empty one, deselects nothing, and the run says so.  The full suite's summary says how
many it left to the runtime environment.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
#: folder -> marker of its tests (runtime and c have none: they run everywhere)
LAYERS = {
    "runtime": None,
    "c": None,
    "derive": pytest.mark.derive,
    "tools": pytest.mark.tools,
    "packaging": pytest.mark.packaging,
}
#: the folders whose tests write in the checkout: one xdist group each (the module's docstring)
SHARED = ("packaging", "tools")


#: what builds, runs and tools leave in the checkout, left out of the tree's digest: folders (by
#: name, at any depth; and any ``*.egg-info``) and file suffixes
UNDIGESTED_DIRS = frozenset(
    {".git", "build", "dist", "__pycache__", ".mypy_cache", ".ruff_cache", ".pytest_cache", ".hypothesis"}
)
UNDIGESTED_SUFFIXES = (".so", ".pyd", ".pyc", ".o")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def tree_digest() -> str:
    """SHA-256 over the relative paths and bytes of every file of the checkout (the tests read
    the docs, the Makefile and the examples too), but what builds, runs and tools leave
    there (:data:`UNDIGESTED_DIRS`, :data:`UNDIGESTED_SUFFIXES`, the virtual environments
    ``.venv*``): equal when the tests would run the same code on the same files."""
    digest = hashlib.sha256()
    for folder, dirs, files in os.walk(ROOT):
        dirs[:] = sorted(
            d for d in dirs if d not in UNDIGESTED_DIRS and not d.startswith(".venv") and not d.endswith(".egg-info")
        )
        for name in sorted(files):
            if name.endswith(UNDIGESTED_SUFFIXES):
                continue
            file = Path(folder) / name
            digest.update(file.relative_to(ROOT).as_posix().encode() + b"\0" + file.read_bytes() + b"\0")
    return digest.hexdigest()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("ppsfda")
    group.addoption("--passed-file", help="write the node ids of the tests that passed, with the tree's digest, here")
    group.addoption(
        "--skip-passed", help="deselect the tests this file (of --passed-file) lists, when it is of this very tree"
    )


def _passed_in(path: str) -> tuple[set[str], str]:
    """The node ids a ``--passed-file`` lists, and a line for the summary; none when it is
    missing or of another tree."""
    file = Path(path)
    if not file.is_file():
        return set(), f"--skip-passed {path}: no such file; every test runs"
    first, *ids = file.read_text(encoding="utf-8").splitlines() or [""]
    if first != f"# tree {tree_digest()}":
        return set(), f"--skip-passed {path}: written for another tree; every test runs"
    return set(ids), f"{len(ids)} tests passed in this tree's runtime environment ({path}): deselected here"


class PassedLog:
    """``--passed-file``: the node ids of the tests whose call passed (not xfail), written at
    the end of the run by its own process (with pytest-xdist, the controller, which receives
    every worker's reports), after the line ``# tree <digest>``, the digest of the tree as the
    run started."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.passed: list[str] = []
        self.digest = tree_digest()  # the tree as the run starts: what it tests (an edit meanwhile is not)

    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        if report.when == "call" and report.passed and not hasattr(report, "wasxfail"):
            self.passed.append(report.nodeid)

    def pytest_sessionfinish(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.path.write_text("\n".join([f"# tree {self.digest}", *self.passed]) + "\n", encoding="utf-8")


_SKIP = pytest.StashKey[tuple[set[str], str]]()


def pytest_configure(config: pytest.Config) -> None:
    out = config.getoption("passed_file")
    if out and not hasattr(config, "workerinput"):  # not in a pytest-xdist worker
        config.pluginmanager.register(PassedLog(Path(out)), "ppsfda-passed-log")
    skip = config.getoption("skip_passed")
    config.stash[_SKIP] = _passed_in(skip) if skip else (set(), "")


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter, config: pytest.Config) -> None:
    line = config.stash[_SKIP][1]
    if line:
        terminalreporter.write_line(line)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    passed = config.stash[_SKIP][0]
    if passed:
        config.hook.pytest_deselected(items=[item for item in items if item.nodeid in passed])
        items[:] = [item for item in items if item.nodeid not in passed]
    shared = set()
    for item in items:
        try:
            parts = item.path.resolve().relative_to(TESTS).parts
        except ValueError:
            continue  # a test outside tests/ (given on the command line): no layer
        if len(parts) < 2 or parts[0] not in LAYERS:
            raise pytest.UsageError(f"{item.nodeid}: a test belongs in one of tests/{{{', '.join(LAYERS)}}}/")
        marker = LAYERS[parts[0]]
        if marker is not None:
            item.add_marker(marker)
        item.add_marker(pytest.mark.xdist_group(parts[0] if parts[0] in SHARED else "/".join(parts[:2])))
        if parts[0] in SHARED:
            shared.add(item.nodeid)
    items.sort(key=lambda item: item.nodeid not in shared)  # stable: the shared folders' groups first
