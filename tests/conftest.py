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
their tests runs beside another of the same folder.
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
#: the folders whose tests write in the checkout: one xdist group each (the module's docstring)
SHARED = ("packaging", "tools")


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
        item.add_marker(pytest.mark.xdist_group(parts[0] if parts[0] in SHARED else "/".join(parts[:2])))
