"""generated/ is an artefact of the derivation: no drift, deterministic bytes, the header.

These run the derivation (``python -m ppsfda_derive``): they need the ``[derive]`` extra
(SymPy, galgebra, jinja2) and skip without it.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

pytest.importorskip("sympy")
pytest.importorskip("galgebra")
pytest.importorskip("jinja2")

from ppsfda_derive.emit.render import diff_tree  # noqa: E402
from ppsfda_derive.emit.targets import generated_files  # noqa: E402


@pytest.fixture(scope="module")
def derived(tmp_path_factory):
    """The derivation run now, written to a temporary folder."""
    out = tmp_path_factory.mktemp("generated")
    subprocess.run(
        [sys.executable, "-m", "ppsfda_derive", "--out", str(out)],
        check=True,
        capture_output=True,
        env={**os.environ, "PYTHONHASHSEED": "12345"},
    )
    return out


def test_generated_has_not_drifted(root, derived):
    files = {p.name: p.read_text() for p in derived.iterdir() if p.is_file()}
    diff = diff_tree(files, root / "generated")
    assert not diff, "generated/ differs from the derivation; run `make derive`:\n" + diff


def test_derivation_is_deterministic(derived):
    """In-process (another hash seed) the bytes equal those of the subprocess run."""
    for name, text in generated_files().items():
        assert (derived / name).read_bytes() == text.encode("utf-8"), name


def test_every_generated_file_has_a_do_not_edit_header(root):
    for path in sorted((root / "generated").iterdir()):
        if path.is_file():
            head = path.read_text().splitlines()[:3]
            assert "DO NOT EDIT" in head[0] and "make derive" in head[0], path
            assert "derive/emit/templates/" in head[1], path
            assert "Operation count:" in head[2], path
