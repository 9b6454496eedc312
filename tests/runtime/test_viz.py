"""Plot, track and map: the commands and the functions under them (plots need matplotlib)."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.api import track as track_module
from ppsfda_fast.api.track import track
from ppsfda_fast.api.workmap import count_map, parse_range, save_npz
from ppsfda_fast.cli.viz_commands import map_command, plot_command, track_command
from ppsfda_fast.generated.contracts import MATCH_TOL
from ppsfda_fast.model.readers import read_inputs

#: example1 with l2 = l3 = 5: two real modes meet and leave between l1 = 13.09 and 13.10
FOLD_PATH = np.column_stack([np.linspace(12.9, 13.2, 31), np.full(31, 5.0), np.full(31, 5.0)])


#: how a track's early warning of a fold begins (it does not stop the tracking)
APPROACHING = "approaching a fold"


def warnings(events: dict[int, str]) -> dict[int, str]:
    """The early warnings among a track's events."""
    return {k: e for k, e in events.items() if e.startswith(APPROACHING)}


def stops(events: dict[int, str]) -> dict[int, str]:
    """A track's events other than the early warnings (folds, singular steps)."""
    return {k: e for k, e in events.items() if not e.startswith(APPROACHING)}


def png_size(path) -> tuple[int, int]:
    """Width and height from the PNG signature and IHDR chunk."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    assert head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def write_csv(path, header: str, rows: np.ndarray) -> None:
    path.write_text(header + "\n" + "".join(",".join(f"{v:.12g}" for v in row) + "\n" for row in rows))


def nearest_solved(mech, inputs: np.ndarray, B: np.ndarray) -> float:
    """Distance from ``B`` to the nearest real mode that ``solve`` finds at ``inputs``."""
    return min(np.linalg.norm(p.B - B) for p in solve(mech, inputs).poses)


@pytest.mark.parametrize("name, modes", [("example1", 4), ("example2", 8)])
def test_plot_is_a_png_with_one_panel_per_mode(tmp_path, name, modes):
    pytest.importorskip("matplotlib")
    from ppsfda_fast.viz.plot import COLUMNS, DPI, PANEL_INCHES, plot_modes

    out = tmp_path / "modes.png"
    picture = plot_modes(load_mechanism(name), out)
    assert picture.panels == modes == len(solve(load_mechanism(name)).poses)
    columns = min(modes, COLUMNS)
    rows = -(-modes // columns)
    assert png_size(out) == (picture.width, picture.height)
    assert picture.width == round(columns * PANEL_INCHES * DPI)
    assert picture.height == round((rows * PANEL_INCHES + 0.4) * DPI)


def test_far_from_singularities_one_mode_small_steps():
    """The mode in slot 2 passes the fold of two other modes: every step is certified, one
    Krawczyk sub-interval each, while its slot in the sorted roots moves from 2 to 0."""
    mech = load_mechanism("example1")
    tr = track(mech, FOLD_PATH, start_index=2)
    assert tr.events == {} and tr.lost_at is None
    assert tr.certified.all() and tr.substeps[1:].tolist() == [1] * 30
    assert tr.start_slot == 2 and np.abs(solve(mech, FOLD_PATH[30]).poses[0].B - tr.B[30]).max() < MATCH_TOL
    steps = np.linalg.norm(np.diff(tr.B, axis=0), axis=(1, 2))
    assert steps.max() < 0.05
    assert np.all(tr.cond < 10)
    for k in (0, 19, 20, 30):
        assert nearest_solved(mech, FOLD_PATH[k], tr.B[k]) < MATCH_TOL


def test_start_pose_picks_the_nearest_mode():
    mech = load_mechanism("example2")
    path = np.linspace([10.0, 8.0, 10.0], [10.3, 8.2, 9.9], 25)
    target = solve(mech).poses[5].B
    tr = track(mech, path, start_pose=target + 0.01)
    assert tr.start_slot == 5 and tr.events == {} and tr.certified.all()
    assert np.linalg.norm(np.diff(tr.B, axis=0), axis=(1, 2)).max() < 0.1


@pytest.mark.parametrize("start", [0, 1])
def test_fold_is_reported_at_the_step_where_the_mode_leaves(start):
    mech = load_mechanism("example1")
    counts = [len(solve(mech, row).poses) for row in FOLD_PATH]
    drop = next(k for k in range(1, len(counts)) if counts[k] < counts[k - 1])
    assert (counts[drop - 1], counts[drop]) == (4, 2)
    tr = track(mech, FOLD_PATH, start_index=start)
    assert list(stops(tr.events)) == [drop] and tr.events[drop].startswith("fold between steps")
    assert all(k < drop for k in warnings(tr.events))  # an 'approaching a fold' warning comes before it
    assert tr.lost_at == drop
    assert np.isnan(tr.B[drop:]).all() and np.isfinite(tr.B[:drop]).all()


def test_ill_conditioned_jacobian_is_marked_singular(monkeypatch):
    """Just before the fold the Jacobian's condition number climbs (about 34, then 67)."""
    monkeypatch.setattr(track_module, "COND_TOL", 50.0)
    tr = track(load_mechanism("example1"), FOLD_PATH, start_index=0)
    assert list(stops(tr.events)) == [19, 20]
    assert tr.events[19].startswith("singular: the constraint Jacobian")


def test_trajectory_csv_columns_by_name(tmp_path):
    path = tmp_path / "path.csv"
    path.write_text("l3, L1 ,l2\n\n5,1,2\n6,3,4\n")
    assert read_inputs(path, "l").tolist() == [[1, 2, 5], [3, 4, 6]]


def test_map_counts_agree_with_solve(tmp_path):
    mech = load_mechanism("example1")
    x, y = parse_range("0:18:13", "--l1"), parse_range("0:18:11", "--l2")
    wm = count_map(mech, (0, 1), x, y, 5.0)
    assert wm.counts.shape == (13, 11) and set(np.unique(wm.counts)) == {0, 2, 4}
    for i, j in np.ndindex(wm.counts.shape):
        assert wm.counts[i, j] == len(solve(mech, [x[i], y[j], 5.0]).poses)
    swapped = count_map(mech, (2, 0), y, x, 5.0)  # l3 by l1, l2 fixed
    for i, j in ((3, 4), (7, 2), (10, 12)):
        assert swapped.counts[i, j] == len(solve(mech, [x[j], 5.0, y[i]]).poses)
    save_npz(wm, tmp_path / "map.npz")
    data = np.load(tmp_path / "map.npz")
    assert data["axes"].tolist() == ["l1", "l2"] and float(data["l3"]) == 5.0
    assert np.array_equal(data["l1"], x) and np.array_equal(data["counts"], wm.counts)


def test_commands_write_their_files(tmp_path):
    pytest.importorskip("matplotlib")
    runner = CliRunner()
    result = runner.invoke(plot_command, ["example1", "-o", str(tmp_path / "p.png")])
    assert result.exit_code == 0, result.output
    assert png_size(tmp_path / "p.png") == (1600, 440)

    result = runner.invoke(map_command, ["example1", "--l1", "0:18:7", "--l2", "0:18:5", "-o", str(tmp_path / "m.png")])
    assert result.exit_code == 0, result.output
    png_size(tmp_path / "m.png")
    assert np.load(tmp_path / "m.npz")["counts"].shape == (7, 5)

    write_csv(tmp_path / "path.csv", "l1,l2,l3", FOLD_PATH)
    out = tmp_path / "track.json"
    result = runner.invoke(track_command, ["example1", "--inputs", str(tmp_path / "path.csv"), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "step 20: fold" in result.output
    doc = json.loads(out.read_text())
    assert doc["lost_at"] == 20 and [e["index"] for e in doc["events"] if not e["event"].startswith(APPROACHING)] == [
        20
    ]
    step = doc["steps"][3]
    assert set(step) >= {"index", "inputs", "t", "l", "B", "event"} and step["event"] is None
    assert np.allclose(step["inputs"], FOLD_PATH[3]) and np.array(step["B"]).shape == (3, 3)
    assert doc["steps"][25]["B"] is None


@pytest.mark.parametrize(
    "command, args, csv_text, needle",
    [
        (track_command, ["--out", "o.json"], "t1,t2,t3\n1,2,3\n", "header must name l1, l2, l3"),
        (track_command, ["--out", "o.json"], "l1,l2,l3\n1,2,abc\n", "line 2: l3 is not a number"),
        (track_command, ["--out", "o.json"], "l1,l2,l3\n1,2\n", "line 2: expected 3 values"),
        (track_command, ["--out", "o.json"], "10,8,10\n", "line 1: header must name"),
        (
            track_command,
            ["--out", "o.json", "--start-index", "9"],
            "l1,l2,l3\n10,8,10\n",
            "start index: 9 is out of range",
        ),
        (map_command, ["--l1", "0:18", "--l2", "0:1:5", "-o", "m.png"], None, "--l1: expected a range A:B:N"),
        (
            map_command,
            ["--l1", "0:18:1", "--l2", "0:1:5", "-o", "m.png"],
            None,
            "--l1: N of A:B:N must be from 2 to 4001",
        ),
        (map_command, ["--l1", "0:18:9", "-o", "m.png"], None, "exactly two of them (got 1)"),
        (map_command, ["--t1", "0:1:3", "--t2", "0:1:3", "-o", "m.png"], None, "--t1: the actuated joints"),
        (plot_command, ["-o", "p.png", "--t", "1", "2", "3"], None, "--t: the actuated joints"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, monkeypatch, command, args, csv_text, needle):
    monkeypatch.chdir(tmp_path)
    if csv_text is not None:
        (tmp_path / "in.csv").write_text(csv_text)
        args = ["--inputs", "in.csv", *args]
    result = CliRunner().invoke(command, ["example2", *args])
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], result.stderr
    assert "Traceback" not in result.output


@pytest.mark.parametrize(
    "command, args",
    [
        (plot_command, ["missing.toml", "-o", "p.png"]),
        (track_command, ["example1", "--inputs", "missing.csv", "--out", "o.json"]),
        (map_command, ["missing.toml", "--l1", "0:1:3", "--l2", "0:1:3", "-o", "m.png"]),
    ],
)
def test_missing_file_is_one_line_and_exit_2(tmp_path, monkeypatch, command, args):
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(command, args)
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and "missing." in result.stderr and "cannot read" in result.stderr


def test_track_with_actuated_t(tmp_path):
    """Example 1's design driven by the t_i: the CSV names t1, t2, t3, and the tracked
    poses are modes that solve finds."""
    import tomllib
    from importlib import resources

    from ppsfda_fast.model.mechanism import mechanism_from_dict

    data = tomllib.loads(resources.files("ppsfda_fast").joinpath("examples", "example1.toml").read_text())
    del data["l"]
    mech = mechanism_from_dict({**data, "actuated": "t", "t": [4.1135, -13.5757, 18.8486]})
    write_csv(tmp_path / "path.csv", "t1,t2,t3", np.linspace([4.1135, -13.5757, 18.8486], [3.0, -12.0, 17.0], 40))
    path = read_inputs(tmp_path / "path.csv", "t")
    tr = track(mech, path, start_index=1)
    assert tr.events == {} and np.allclose(tr.t, path)
    assert np.linalg.norm(np.diff(tr.B, axis=0), axis=(1, 2)).max() < 0.5
    for k in (0, 20, 39):
        assert nearest_solved(mech, path[k], tr.B[k]) < MATCH_TOL
