"""The Makefile's environments follow what they install: ``.venv-runtime`` and ``.venv-example``
are ``pip install .`` (not editable), so a file installed there but not a prerequisite of
their stamp would be tested stale (and make test's full suite would then leave its tests
out: tests/conftest.py)."""

from __future__ import annotations

import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.skipif(shutil.which("make") is None, reason="no make")
@pytest.mark.parametrize("stamp", [".venv-runtime/.installed", ".venv-example/.installed"])
def test_an_installed_environment_follows_every_file_it_installs(stamp: str) -> None:
    database = subprocess.run(["make", "-pnq"], cwd=ROOT, capture_output=True, text=True).stdout
    (line,) = [row for row in database.splitlines() if row.startswith(f"{stamp}:")]
    prerequisites = set(line.split(":", 1)[1].split())
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    installed = {
        path.relative_to(ROOT).as_posix()
        for package, patterns in data.items()
        if package.startswith("ppsfda_fast.") and package != "ppsfda_fast.generated"  # generated/: its own rule
        for pattern in patterns
        for path in (ROOT / "src" / package.replace(".", "/")).glob(pattern)
    }
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "src" / "ppsfda_fast").rglob("*.py")}
    generated = {p.relative_to(ROOT).as_posix() for p in (ROOT / "generated").iterdir() if p.is_file()}
    assert installed and modules and generated
    assert installed | modules | generated <= prerequisites, sorted((installed | modules | generated) - prerequisites)
