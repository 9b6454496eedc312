"""Hard inputs (the reproducers of the issue "No silent misses") through every interface:
the table and the JSON of ``ppsfda solve``, ``--certify``, ``solve_batch`` on both
engines, ``batch`` and ``track``.  Before the fix each gave a wrong answer without a warning."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.cli.main import main
from ppsfda_fast.generated.contracts import RESIDUAL_GOAL
from tests.helpers.mechanisms import ENGINES

LONG_RAILS = """A = [[-10, 0, 0], [0, -10, 0], [0, 0, -10]]
Z = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
gamma = [0, 10, 20]
d = [1, 1.2, 1.4]
l = [0.5, 0.5, 0.5]
"""
COPLANAR = """A = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
Z = [[1, 0, 0], [0, 1, 0], [1, 1, 0]]
gamma = [10, 20, 30]
d = [1, 1.2, 1.4]
l = [0.5, 0.6, 0.7]
"""
#: (mechanism, inputs, real modes): the issue's reproducers, counts from msolve
CASES = [
    ("example2", ["10", "10", "10"], 8),
    ("example2", ["10", "10.000001", "10"], 8),
    ("example2", ["100", "100", "100"], 8),
    ("example2", ["0", "0", "0"], 8),
    ("long_rails", None, 8),
]


def path_of(name: str, tmp_path) -> str:
    if name in ("long_rails", "coplanar"):
        path = tmp_path / f"{name}.toml"
        path.write_text(LONG_RAILS if name == "long_rails" else COPLANAR)
        return str(path)
    return name


def run(*args: str) -> str:
    result = CliRunner().invoke(main, list(args))
    assert result.exit_code == 0, result.output
    return result.output


@pytest.mark.parametrize("name, inputs, count", CASES)
@pytest.mark.parametrize("certify", [False, True])
def test_solve_table_and_json(tmp_path, name, inputs, count, certify):
    args = [path_of(name, tmp_path), *(["--l", *inputs] if inputs else []), *(["--certify"] if certify else [])]
    table = run("solve", *args)
    assert f": {count} real assembly mode(s)" in table.splitlines()[0]
    assert "singular configuration" not in table and "undecided" not in table
    result = json.loads(run("solve", *args, "--json"))
    assert len(result["solutions"]) == count
    assert result["certified"] is certify and result["singular"] is False
    assert max(s["residual"] for s in result["solutions"]) < RESIDUAL_GOAL


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("name, inputs, count", CASES)
def test_batch_engines(tmp_path, engine, name, inputs, count):
    mech = load_mechanism(path_of(name, tmp_path))
    values = np.array([[float(v) for v in inputs]]) if inputs else mech.inputs[None]
    result = solve_batch(mech, np.repeat(values, 3, axis=0), engine=engine)
    assert result.n_real.tolist() == [count] * 3


def test_batch_command(tmp_path):
    rows = tmp_path / "rows.csv"
    rows.write_text("l1,l2,l3\n10,10,10\n100,100,100\n0,0,0\n10,8,10\n")
    out = tmp_path / "modes.npz"
    run("batch", "example2", "--inputs", str(rows), "--out", str(out))
    with np.load(out) as data:
        assert data["n_real"].tolist() == [8, 8, 8, 8]


def test_track_through_symmetric_inputs_has_no_false_fold(tmp_path):
    """Along l2 = 8 -> 10 (l1 = l3 = 10) every step has 8 modes and no fold: the end is
    the symmetric input with fourfold roots."""
    rows = tmp_path / "path.csv"
    rows.write_text("l1,l2,l3\n" + "".join(f"10,{float(v)!r},10\n" for v in np.linspace(8, 10, 41)))
    out = tmp_path / "track.json"
    run("track", "example2", "--inputs", str(rows), "--out", str(out))
    track = json.loads(out.read_text())
    assert track["lost_at"] is None and not track["events"]
    assert [s["certified"] for s in track["steps"]] == [True] * 41


def test_coplanar_axes_have_four_roots_at_infinity_and_no_spurious_root(tmp_path):
    """Exactly coplanar directions (the z-components are 0): the exact octic has degree 4.
    A spurious real root near 1e15 and 3 roots at infinity were reported."""
    result = json.loads(run("solve", path_of("coplanar", tmp_path), "--json"))
    assert result["roots_at_infinity"] == 4
    finite = [complex(*r) for r in result["roots"] if r is not None]
    assert len(finite) == 4 and max(abs(r) for r in finite) < 10
    assert any("coplanar" in n and "(4 of 8)" in n for n in result["notes"])
