"""Mechanism files and command-line values: one-line errors naming the field, exit code 2."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast.cli.main import main
from ppsfda_fast.model.frames import limb_frames

GOOD = """
angle_unit = "deg"
A = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
Z = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
X = [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
gamma = [45, 45, 45]
d = [8, 10, 10]
l = [10, 8, 10]
"""


def run(tmp_path, text: str, *args: str):
    path = tmp_path / "m.toml"
    path.write_text(text)
    return CliRunner().invoke(main, ["solve", str(path), *args])


def test_good_file_solves(tmp_path):
    result = run(tmp_path, GOOD, "--json")
    assert result.exit_code == 0, result.output
    assert len(json.loads(result.output)["solutions"]) == 8


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda s: s + "colour = 1\n", "colour: unknown key"),
        (lambda s: s.replace("d = [8, 10, 10]", "d = [8, 10]"), "d: expected a list of 3 numbers"),
        (lambda s: s.replace("d = [8, 10, 10]", "d = [8, 0, 10]"), "d[1]: must be positive"),
        (lambda s: s.replace("d = [8, 10, 10]", "d = [8, -1, 10]"), "d[1]: must be positive"),
        (lambda s: s.replace("d = [8, 10, 10]", "d = [8, nan, 10]"), "d[1]: must be finite"),
        (lambda s: s.replace("Z = [[1, 0, 0]", "Z = [[0, 0, 0]"), "Z[0]: axis is zero"),
        (lambda s: s.replace("Z = [[1, 0, 0]", "Z = [[1, 0, inf]"), "Z[0][2]: must be finite"),
        (lambda s: s.replace("X = [[0, 1, 0]", "X = [[1, 1, 0]"), "X[0]: not perpendicular to Z[0]"),
        (lambda s: s.replace('angle_unit = "deg"', 'angle_unit = "grad"'), "angle_unit: must be 'deg' or 'rad'"),
        (lambda s: s.replace("l = [10, 8, 10]\n", ""), "l: no inputs given"),
        (lambda s: s.replace("gamma = [45, 45, 45]\n", ""), "gamma: missing"),
        (lambda s: s.replace("A = [[0, 0, 0]", "A = [['a', 0, 0]"), "A[0][0]: expected a number"),
        (lambda s: s + "[[[", "not valid TOML"),
    ],
)
def test_bad_file_is_refused_in_one_line(tmp_path, edit, field):
    result = run(tmp_path, edit(GOOD))
    assert result.exit_code == 2
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], result.output
    assert "Traceback" not in result.output


def test_missing_file_is_one_line(tmp_path):
    result = CliRunner().invoke(main, ["solve", str(tmp_path / "nope.toml")])
    assert result.exit_code == 2 and "cannot read" in result.output and len(result.output.strip().splitlines()) == 1


def test_command_line_inputs_are_validated(tmp_path):
    result = run(tmp_path, GOOD, "--l", "1", "inf", "3")
    assert result.exit_code == 2 and "l[1]: must be finite" in result.output


def test_command_line_inputs_override_the_file(tmp_path):
    a = json.loads(run(tmp_path, GOOD, "--json").output)
    b = json.loads(
        run(tmp_path, GOOD.replace("l = [10, 8, 10]", "l = [1, 1, 1]"), "--json", "--l", "10", "8", "10").output
    )
    assert a["roots"] == b["roots"]


def test_default_frames_follow_the_rule():
    """x_i horizontal with a non-negative x-component, y_i = z_i x x_i (Eqs. 16-17)."""
    Z = np.array([[0.663414, 0.55667, 0.5], [0.925417, 0.336824, 0.173648], [0.15038, -0.852869, -0.5]])
    Z /= np.linalg.norm(Z, axis=1)[:, None]
    frames = limb_frames(Z)
    for (x, y, z), zi in zip(frames, Z):
        np.testing.assert_allclose(z, zi)
        assert abs(x[2]) < 1e-15 and x[0] >= 0 and abs(x @ z) < 1e-15
        np.testing.assert_allclose(np.cross(x, y), z, atol=1e-15)
    np.testing.assert_allclose(limb_frames(np.eye(3))[2, 0], [1, 0, 0])


def test_sides_that_make_no_triangle_are_refused(tmp_path):
    result = run(tmp_path, GOOD.replace("d = [8, 10, 10]", "d = [5, 5, 10]"))
    assert result.exit_code == 2 and "d: the sides 5, 5, 10 make no triangle" in result.output


def test_axes_have_no_scale(tmp_path):
    tiny = GOOD.replace("Z = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "Z = [[1e-13, 0, 0], [0, 1e140, 0], [0, 0, 1]]")
    assert json.loads(run(tmp_path, tiny, "--json").output) == json.loads(run(tmp_path, GOOD, "--json").output)
