"""Fixtures and the markers of the layers.

The tests are grouped by layer (docs/architecture.md, "Tests by layer"):
``tests/runtime`` and ``tests/c`` need the runtime (``pip install ".[test]"``) and gcc;
``tests/derive`` (marker ``derive``) and ``tests/tools`` (marker ``tools``) need the
second distribution ppsfda-derive (``packaging/ppsfda-derive``); ``tests/packaging``
(marker ``packaging``) builds and installs the distributions in fresh venvs.  The
markers are set here from the folder, so ``-m "not derive and not tools"`` deselects
them.  Shared helpers live in
``tests/helpers``, never in a test module.
"""

from __future__ import annotations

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


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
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
