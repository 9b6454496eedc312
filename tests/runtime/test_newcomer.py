"""What a new user meets first: the built-ins printed as files, ``map`` without
matplotlib, the C example's build confined to ``build/``, and the docs' field lists and
sizes, checked against the code and a run."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.api.output import DEFAULT_FIELDS, FIELDS, LAYOUT, write_batch
from ppsfda_fast.cli.main import main
from ppsfda_fast.cli.solve_report import solution_to_json
from ppsfda_fast.examples import BUILTIN_EXAMPLES, BUILTIN_FILES
from ppsfda_fast.model.readers import read_inputs

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def packaged(name: str) -> str:
    return resources.files("ppsfda_fast.examples").joinpath(name).read_text(encoding="utf-8")


# --- ppsfda examples -------------------------------------------------------------------


def test_examples_lists_every_builtin():
    result = CliRunner().invoke(main, ["examples"])
    assert result.exit_code == 0
    assert result.output.splitlines() == [*BUILTIN_EXAMPLES, *BUILTIN_FILES]


@pytest.mark.parametrize("name", BUILTIN_EXAMPLES)
def test_examples_name_prints_the_packaged_toml_which_loads_back(name, tmp_path):
    result = CliRunner().invoke(main, ["examples", name])
    assert result.exit_code == 0
    assert result.stdout == packaged(f"{name}.toml")  # exactly the file: redirect it and edit
    copy = tmp_path / "mine.toml"
    copy.write_text(result.stdout, encoding="utf-8")
    assert np.array_equal(solve(load_mechanism(copy)).roots, solve(load_mechanism(name)).roots, equal_nan=True)


def test_the_shipped_trajectory_tracks_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # not the repository: the README's track example works anywhere
    result = CliRunner().invoke(main, ["examples", "example1-fold.csv"])
    assert result.exit_code == 0 and result.stdout == packaged("example1-fold.csv")
    Path("fold.csv").write_text(result.stdout, encoding="utf-8")
    assert len(read_inputs(Path("fold.csv"), "l")) == 31
    tracked = CliRunner().invoke(main, ["track", "example1", "--inputs", "fold.csv", "--out", "track.json"])
    assert tracked.exit_code == 0, tracked.output
    assert "fold between steps" in tracked.stdout and Path("track.json").is_file()


def test_examples_unknown_name_is_one_line():
    result = CliRunner().invoke(main, ["examples", "example3"])
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "error: NAME: example3 is not a built-in (built-ins: example1, example2, example1-fold.csv)"
    ]
    assert result.stdout == ""


# --- ppsfda map without matplotlib ------------------------------------------------------

MAP_ARGS = ["map", "example1", "--l1", "4:6:5", "--l2", "4:6:4", "-o", "map.png"]
NO_MATPLOTLIB = "import sys; sys.modules['matplotlib'] = None; from ppsfda_fast.cli.main import main; main()"


def test_map_without_matplotlib_writes_the_npz_and_says_what_the_picture_needs(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    run = subprocess.run(
        [sys.executable, "-c", NO_MATPLOTLIB, *MAP_ARGS], cwd=tmp_path, capture_output=True, text=True, env=env
    )
    assert run.returncode == 0, run.stderr
    assert run.stderr.splitlines() == [
        "note: map.png not drawn: the picture needs matplotlib (pip install 'ppsfda[plot]')"
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.npz"]
    assert run.stdout.splitlines()[-1] == "wrote map.npz"
    with np.load(tmp_path / "map.npz") as data:
        assert data["counts"].shape == (5, 4)


def test_map_with_matplotlib_writes_both(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, MAP_ARGS)
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.npz", "map.png"]
    assert result.stderr == ""


# --- the C example builds under build/ only -----------------------------------------------


def _c_commands() -> list[str]:
    """The commands of examples/c/README.md's shell blocks, in order."""
    text = (ROOT / "examples" / "c" / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```sh\n(.*?)```", text, flags=re.S)
    return [line for block in blocks for line in block.splitlines() if line.strip()]


def test_the_c_example_builds_under_build_only(tmp_path, tmp_path_factory):
    """examples/c/README.md's manual builds, run as written in a copy of the sources,
    leave every file they make under build/, and the controller runs.  ``cc`` is the
    compiler with ``-O0`` last (a wrapper first on the PATH): the same files, in a third
    of the time."""
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler (cc) on the PATH")
    for part in ("generated", "src/libppsfda", "examples/c"):
        shutil.copytree(ROOT / part, tmp_path / part)
    wrapper = tmp_path_factory.mktemp("cc")
    (wrapper / "cc").write_text(f'#!/bin/sh\nexec {cc} "$@" -O0\n', encoding="utf-8")
    (wrapper / "cc").chmod(0o755)
    env = {**os.environ, "PATH": f"{wrapper}{os.pathsep}{os.environ['PATH']}"}
    before = {p for p in tmp_path.rglob("*")}
    commands = _c_commands()
    assert len(commands) >= 5 and any(c.startswith("ar ") for c in commands)
    for command in commands:
        run = subprocess.run(command, shell=True, cwd=tmp_path, capture_output=True, text=True, env=env)
        assert run.returncode == 0, f"{command}: {run.stderr[-2000:]}"
        if command == "./build/controller":
            assert run.stdout.splitlines()[-1].startswith("summary ticks")
    made = {p for p in tmp_path.rglob("*")} - before
    stray = sorted(str(p.relative_to(tmp_path)) for p in made if p.relative_to(tmp_path).parts[0] != "build")
    assert made and not stray, f"written outside build/: {stray}"


# --- the docs' field lists and sizes, from the code -----------------------------------------

_NAME = re.compile(r"`([A-Za-z_][A-Za-z0-9_]*)`")


def _names(start: str, end: str) -> list[str]:
    """The backticked names of the README's text from ``start`` up to ``end``."""
    begin = README.index(start) + len(start)
    text = README[begin : README.index(end, begin)]
    return _NAME.findall(text)


def test_readme_json_keys_are_the_writers():
    document = solution_to_json(solve(load_mechanism("example2")), "example2")
    keys = {*document, *document["mechanism"], *document["solutions"][0]}
    named = set(_names("`solve --json` prints a document", "`batch` writes")) - {"null"}
    assert named == keys, f"missing from the README: {sorted(keys - named)}; not written: {sorted(named - keys)}"


def test_readme_batch_fields_are_FIELDS():
    named = _names("`batch` writes", "(Both lists")
    assert named == list(FIELDS), f"README: {named}\nFIELDS: {list(FIELDS)}"


def _table(text: str, header: str) -> list[list[str]]:
    """The rows of the markdown table under the line ``header``, cells stripped."""
    lines = text[text.index(header) :].splitlines()[2:]
    rows = []
    for line in lines:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def test_scaling_sizes_are_the_layout_and_a_run(tmp_path):
    """docs/scaling.md: one row per default field, its stored bytes from LAYOUT, and the
    stored .npz's bytes per row from writing one."""
    text = (ROOT / "docs" / "scaling.md").read_text(encoding="utf-8")
    rows = _table(text, "| field | shape per row | stored | deflated | zarr (zstd) |")
    assert [row[0].strip("`") for row in rows] == list(DEFAULT_FIELDS)
    per_row = {f: int(np.prod(LAYOUT[f][0], dtype=int)) * LAYOUT[f][1].itemsize for f in DEFAULT_FIELDS}
    assert {row[0].strip("`"): int(row[2]) for row in rows} == per_row
    assert int(re.search(r"the (\d+)\s+default fields", text)[1]) == len(DEFAULT_FIELDS)
    stated = int(re.search(r"\| `OUT.npz` \|[^|]*\| (\d+) B \|", text)[1])
    assert stated == sum(per_row.values())
    n = 4000
    inputs = 5 + np.random.default_rng(0).uniform(-1, 1, (n, 3))
    write_batch(load_mechanism("example1"), inputs, tmp_path / "a.npz")
    assert abs((tmp_path / "a.npz").stat().st_size / n - stated) < 1  # the headers: under a byte a row
