"""Files in and out, and bad input: every refusal one line naming its field, exit code 2,
nothing written (issue "What engineers expect", points 5 to 11)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from click.testing import CliRunner

import ppsfda_fast
from ppsfda_fast import Mechanism, MechanismError, load_mechanism, mechanism_from_arrays, mechanism_from_dict, solve
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.cli.main import main
from ppsfda_fast.generated.contracts import ECHO_CHARS, X_PERPENDICULAR_TOL
from ppsfda_fast.model.readers import read_inputs

PPSFDA = [sys.executable, "-m", "ppsfda_fast"]


def one_line_error(result, start: str) -> None:
    assert result.exit_code == 2, result.output
    assert result.stderr.count("\n") == 1 and result.stderr.startswith(f"error: {start}"), result.stderr
    assert result.stdout == ""


def batch(*args):
    return CliRunner().invoke(main, ["batch", *args])


# --- 5. one reader for batch and track ---------------------------------------------------------


def test_csv_header_must_name_the_actuated_joints(tmp_path):
    for k, (header, ok) in enumerate((("l1,l2,l3", True), ("l3,l1,l2", True), ("a,b,c", False), ("t1,t2,t3", False))):
        (tmp_path / "in.csv").write_text(f"{header}\n5,5,5\n")
        out = tmp_path / f"o{k}.npz"
        result = batch("example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(out))
        if ok:
            assert result.exit_code == 0, result.output
        else:
            one_line_error(result, "--inputs: ")
            assert "header must name l1, l2, l3" in result.stderr
            assert not out.exists()
    assert "the actuated joints are l" in result.stderr  # the t header says why


def test_csv_without_header_is_refused_not_read_as_a_row(tmp_path):
    """A first row of numbers is not a header: the old reader guessed, and a row was lost."""
    (tmp_path / "in.csv").write_text("5,5,5\n6,6,6\n")
    one_line_error(
        batch("example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(tmp_path / "o.npz")), "--inputs: "
    )


def test_bom_and_comment_lines_keep_every_row(tmp_path):
    path = tmp_path / "in.csv"
    path.write_bytes("\ufeff# made by hand\nl1,l2,l3\n# first row next\n5,5,5\n\n5,5.5,5\n".encode())
    np.testing.assert_array_equal(read_inputs(path, "l"), [[5, 5, 5], [5, 5.5, 5]])
    result = batch("example1", "--inputs", str(path), "--out", str(tmp_path / "o.npz"))
    assert result.exit_code == 0 and "2 rows" in result.stdout


def test_trailing_comment_is_refused_with_its_line(tmp_path):
    path = tmp_path / "in.csv"
    path.write_text("l1,l2,l3\n5,5,5  # a note\n")
    with pytest.raises(ppsfda_fast.InputError, match="line 2: a comment after values"):
        read_inputs(path, "l")
    track = CliRunner().invoke(main, ["track", "example1", "--inputs", str(path), "--out", str(tmp_path / "t.json")])
    one_line_error(track, "--inputs: ")


def test_npz_named_npy_gets_a_clear_message(tmp_path):
    np.savez(tmp_path / "rows.npz", inputs=np.ones((2, 3)))
    os.replace(tmp_path / "rows.npz", tmp_path / "rows.npy")
    result = batch("example1", "--inputs", str(tmp_path / "rows.npy"), "--out", str(tmp_path / "o.npz"))
    one_line_error(result, "--inputs: ")
    assert "is an .npz archive, not a .npy array" in result.stderr


# --- 6. output hazards -------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["batch", "track"])
def test_out_equal_to_an_input_is_refused_and_the_input_untouched(tmp_path, command):
    path = tmp_path / "in.npz" if command == "batch" else tmp_path / "in.csv"
    if command == "batch":  # an .npz input cannot be read, but the refusal comes first and names --out
        (tmp_path / "in.csv").write_text("l1,l2,l3\n5,5,5\n")
        args = ["batch", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(tmp_path / "in.csv")]
        path = tmp_path / "in.csv"
    else:
        path.write_text("l1,l2,l3\n5,5,5\n5,5.1,5\n")
        args = ["track", "example1", "--inputs", str(path), "--out", str(path)]
    before = path.read_bytes()
    result = CliRunner().invoke(main, args)
    one_line_error(result, "--out: ")
    assert path.read_bytes() == before


def test_batch_out_npz_equal_to_its_npy_input_by_another_name(tmp_path):
    """The same file reached by a symbolic link is the same file."""
    np.save(tmp_path / "rows.npy", np.full((3, 3), 5.0))
    os.symlink(tmp_path / "rows.npy", tmp_path / "alias.npz")
    before = (tmp_path / "rows.npy").read_bytes()
    result = batch("example1", "--inputs", str(tmp_path / "rows.npy"), "--out", str(tmp_path / "alias.npz"))
    one_line_error(result, "--out: ")
    assert (tmp_path / "rows.npy").read_bytes() == before


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name)
def test_a_signal_mid_batch_leaves_nothing_and_says_one_line(tmp_path, sig):
    rows = tmp_path / "rows.npy"
    np.save(rows, 5 + np.random.default_rng(0).uniform(-1, 1, (3_000_000, 3)))
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    process = subprocess.Popen(
        [*PPSFDA, "batch", "example1", "--inputs", str(rows), "--out", str(out_dir / "o.npz"), "--threads", "1"],
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 30
    while time.time() < deadline and not any(out_dir.iterdir()):  # the partial file exists: mid-way
        time.sleep(0.05)
    time.sleep(0.3)
    process.send_signal(sig)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + sig
    assert err == f"error: interrupted by {sig.name}; nothing was written\n"
    assert list(out_dir.iterdir()) == []


# --- 7. the same validation everywhere ---------------------------------------------------------


def test_deep_toml_is_one_line(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("A = " + "[" * 600 + "]" * 600 + "\n")
    one_line_error(CliRunner().invoke(main, ["solve", str(path)]), "deep: ")


def test_a_huge_value_is_cut_in_the_message(tmp_path):
    path = tmp_path / "huge.toml"
    path.write_text(
        'l = "' + "x" * 900_000 + '"\n' + "A = [[0,0,0],[0,0,0],[0,0,0]]\nZ = [[1,0,0],[0,1,0],[0,0,1]]\n"
        "gamma = [45, 45, 45]\nd = [8, 10, 10]\n"
    )
    result = CliRunner().invoke(main, ["solve", str(path)])
    one_line_error(result, "l: ")
    assert len(result.stderr) < ECHO_CHARS + 200 and "characters)" in result.stderr


def test_a_huge_key_is_cut_in_the_message():
    with pytest.raises(MechanismError) as info:
        mechanism_from_dict({"k" * 10_000: 1})
    assert len(str(info.value)) < ECHO_CHARS + 200


def test_batch_refuses_magnitudes_solve_refuses(tmp_path):
    np.save(tmp_path / "big.npy", np.array([[5.0, 5.0, 1e200]]))
    result = batch("example1", "--inputs", str(tmp_path / "big.npy"), "--out", str(tmp_path / "o.npz"))
    one_line_error(result, "--inputs: row 0")
    assert "1e+150" in result.stderr and not (tmp_path / "o.npz").exists()
    one_line_error(CliRunner().invoke(main, ["solve", "example1", "--l", "5", "5", "1e200"]), "l[2]: ")


def test_track_refuses_a_nan_start_pose(root, tmp_path):
    result = CliRunner().invoke(
        main,
        [
            "track",
            "example1",
            "--inputs",
            str(root / "src/ppsfda_fast/examples/example1-fold.csv"),
            "--out",
            str(tmp_path / "t.json"),
            "--start-pose",
            "nan",
            *["0"] * 8,
        ],
    )
    one_line_error(result, "--start-pose: ")
    assert not (tmp_path / "t.json").exists()


# --- 8. X typed to 6 decimals ------------------------------------------------------------------


def test_x_typed_to_six_decimals_is_reorthogonalised_with_a_note():
    m = load_mechanism("example1")
    X6 = np.round(m.frames[:, 0], 6)
    typed = mechanism_from_arrays(m.A, m.Z, np.degrees(m.gamma), m.d, angle_unit="deg", inputs=m.inputs, X=X6)
    assert np.abs(np.einsum("ij,ij->i", typed.X, typed.Z)).max() < 1e-15
    solution = solve(typed)
    assert any("re-orthogonalised" in n for n in solution.notes)
    exact = solve(m)
    assert len(solution.poses) == len(exact.poses)
    np.testing.assert_allclose([p.t for p in solution.poses], [p.t for p in exact.poses], atol=1e-4)


def test_x_beyond_the_tolerance_is_refused():
    m = load_mechanism("example1")
    X = m.frames[:, 0] + 10 * X_PERPENDICULAR_TOL * m.Z
    with pytest.raises(MechanismError, match=r"X\[0\]: not perpendicular to Z\[0\]"):
        mechanism_from_arrays(m.A, m.Z, np.degrees(m.gamma), m.d, angle_unit="deg", X=X)


# --- 9. docs and habits ------------------------------------------------------------------------


def test_version():
    result = CliRunner().invoke(main, ["--version"])
    assert result.exit_code == 0 and result.stdout.startswith(f"ppsfda {ppsfda_fast.__version__}\ncompiled engine: ")
    assert ppsfda_fast.__version__ and ppsfda_fast.__version__ != "0+unknown"


def test_unknown_builtin_lists_the_builtins():
    result = CliRunner().invoke(main, ["solve", "exampel1"])
    one_line_error(result, "exampel1: ")
    assert "built-ins: example1, example2" in result.stderr
    assert CliRunner().invoke(main, ["examples"]).stdout == "example1\nexample2\nexample1-fold.csv\n"


def test_the_docs_say_only_what_a_clone_has(root):
    text = (root / "README.md").read_text() + (root / "docs" / "mechanism-format.md").read_text()
    assert "../shared" not in text and "geometry.md" not in text
    for needle in ("length unit", "ppsfda examples", "angle_unit", "X_PERPENDICULAR_TOL"):
        assert needle in text


# --- 10. the Python API ------------------------------------------------------------------------


def test_mechanism_from_arrays_equals_the_file():
    m = load_mechanism("example2")
    built = mechanism_from_arrays(m.A, m.Z, [45, 45, 45], m.d, angle_unit="deg", inputs=(10, 8, 10), X=m.X)
    assert [p.t.tolist() for p in solve(built).poses] == [p.t.tolist() for p in solve(m).poses]
    radians = mechanism_from_arrays(
        m.A, m.Z, np.radians([45, 45, 45]), m.d, angle_unit="rad", inputs=[10, 8, 10], X=m.X
    )
    np.testing.assert_allclose(radians.gamma, m.gamma)


def test_angle_unit_is_required_and_checked():
    m = load_mechanism("example2")
    with pytest.raises(TypeError):
        mechanism_from_arrays(m.A, m.Z, [45, 45, 45], m.d)  # no angle_unit: refused by the signature
    with pytest.raises(MechanismError, match="angle_unit: must be 'deg' or 'rad'"):
        mechanism_from_arrays(m.A, m.Z, [45, 45, 45], m.d, angle_unit="grad")


@pytest.mark.parametrize(
    "bad, field",
    [({"d": [1, 1, 5]}, "d: "), ({"Z": np.zeros((3, 3))}, "Z[0]: axis is zero"), ({"gamma": [1, 2]}, "gamma: ")],
)
def test_a_bad_mechanism_is_refused_at_construction(bad, field):
    m = load_mechanism("example1")
    with pytest.raises(MechanismError) as info:
        Mechanism(**{"A": m.A, "Z": m.Z, "gamma": m.gamma, "d": m.d, **bad})
    assert str(info.value).startswith(field)


def test_inputs_may_be_lists_or_tuples():
    m = load_mechanism("example1")
    assert len(solve(m, [5, 5, 5]).poses) == len(solve(m, (5.0, 5.0, 5.0)).poses) == 4
    result = solve_batch(m, [[5, 5, 5], (5, 5.5, 5)])
    assert result.n_real.tolist()[0] == 4 and len(result.n_real) == 2


def test_readme_python_snippets_run(root, tmp_path, monkeypatch):
    """Every ```python block of the README and of docs/mechanism-format.md that uses no
    placeholder runs as written (the README's snippet once used an undefined ``mech``)."""
    text = (root / "README.md").read_text() + (root / "docs" / "mechanism-format.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    runnable = [b for b in blocks if "..." not in b]
    assert len(runnable) >= 2
    monkeypatch.chdir(tmp_path)
    for block in runnable:
        exec(compile(block, "README.md", "exec"), {})


# --- found by the review of this change -------------------------------------------------------

SINGULAR_TOML = """angle_unit = "deg"
A = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
Z = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
X = [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
gamma = [0, 0, 0]
d = [4, 7, 7]
l = [3, 4, 6]
"""


def test_undecided_rows_are_flagged_everywhere(tmp_path, monkeypatch):
    """A row the exact path cannot resolve is not a row with no modes: batch, the outputs,
    solve's notes and table, and the map all say undecided.  (Inputs of 1e40 beside 5 were
    such a row; that scale is now refused up front, so the exact path is held to 64-bit
    coefficients here and inputs of 1e15 beside 5 exceed it.)"""
    from ppsfda_fast.engine import certify

    monkeypatch.setattr(certify, "MAX_BITS", 64)
    mech = load_mechanism("example1")
    result = solve_batch(mech, [[1e15, 5, 5], [5, 5, 5]])
    assert result.undecided.tolist() == [True, False] and result.n_real.tolist() == [0, 4]
    solution = solve(mech, [1e15, 5, 5])
    assert solution.undecided and not any("no real assembly mode" in n for n in solution.notes)
    table = CliRunner().invoke(main, ["solve", "example1", "--l", "1e15", "5", "5"]).stdout
    assert "undecided" in table and "infinity" not in table
    np.save(tmp_path / "rows.npy", np.array([[1e15, 5, 5], [5, 5, 5]]))
    assert batch("example1", "--inputs", str(tmp_path / "rows.npy"), "--out", str(tmp_path / "o.npz")).exit_code == 0
    assert np.load(tmp_path / "o.npz")["undecided"].tolist() == [True, False]
    from ppsfda_fast.api.workmap import count_map

    wm = count_map(mech, (0, 1), np.array([5.0, 1e15]), np.array([5.0, 6.0]), 5.0)
    assert wm.counts[1].tolist() == [-1, -1] and (wm.counts[0] >= 0).all()


def test_numpy_scalars_are_numbers():
    m = Mechanism(
        A=np.zeros((3, 3), int),
        Z=np.eye(3),
        gamma=np.zeros(3, np.float32),
        d=np.array([4, 7, 7]),
        inputs=np.array([3, 4, 6]),
    )
    assert solve(m).poses
    ex2 = load_mechanism("example2")
    assert len(solve(ex2, np.array([10, 8, 10])).poses) == len(solve(ex2, np.array([10, 8, 10], np.float32)).poses) == 8


def test_json_has_no_nan_at_a_singular_pose(tmp_path):
    import json

    (tmp_path / "s.toml").write_text(SINGULAR_TOML)
    text = CliRunner().invoke(main, ["solve", str(tmp_path / "s.toml"), "--json"]).stdout
    doc = json.loads(text, parse_constant=lambda c: pytest.fail(f"bare {c} in the JSON"))
    assert doc["singular"] and any(None in sum(p["velocity"], []) for p in doc["solutions"])


def test_map_checks_both_outputs_first_and_writes_both_or_none(tmp_path):
    (tmp_path / "m.npz").mkdir()
    result = CliRunner().invoke(
        main, ["map", "example1", "--l1", "0:18:11", "--l2", "0:18:11", "-o", str(tmp_path / "m.png")]
    )
    one_line_error(result, "-o: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.npz"]


def test_a_builtin_name_is_not_an_input_file(tmp_path, root, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fold = str(root / "src/ppsfda_fast/examples/example1-fold.csv")
    result = CliRunner().invoke(main, ["track", "example1", "--inputs", fold, "--out", "example1"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "example1").is_file()


@pytest.mark.parametrize("args, start", [(["--threads", "99999999999"], "threads: "), (["--chunk", "0"], "--chunk: ")])
def test_threads_and_chunk_out_of_range_are_one_line(tmp_path, args, start):
    np.save(tmp_path / "rows.npy", np.full((2, 3), 5.0))
    one_line_error(
        batch("example1", "--inputs", str(tmp_path / "rows.npy"), "--out", str(tmp_path / "o.npz"), *args), start
    )
    with pytest.raises(ppsfda_fast.InputError, match="chunk: must be a whole number"):
        solve_batch(load_mechanism("example1"), [[5, 5, 5]], chunk=0)
