"""The holes an adversarial review found after issue 17's fixes (review items A, D, E, I,
J): each test fails on the hole, by message, exit code and files left."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from ppsfda_fast.cli import viz_commands
from tests.runtime.test_adversarial_files import listing, needs_plot, one_line_error, run

PPSFDA = [sys.executable, "-m", "ppsfda_fast"]
#: a SIGINT at the first module imported once the package has begun to load
TRIP = """
import signal, sys
class Trip:
    def find_spec(self, name, path=None, target=None):
        if "ppsfda_fast" in sys.modules and not name.startswith("ppsfda_fast"):
            signal.raise_signal(signal.SIGINT)
sys.meta_path.insert(0, Trip())
"""
MAP = ["map", "example1", "--l1", "4:6:3", "--l2", "4:6:3", "--l3", "5", "-o"]


# --- D. map's .npz through a symbolic link; both outputs or neither ------------------------------


@needs_plot
def test_map_writes_its_npz_through_a_symbolic_link_and_leaves_nothing(tmp_path):
    (tmp_path / "in2.csv").write_text("l1,l2,l3\n5,5,5\n")
    (tmp_path / "in2.npz").symlink_to("in2.csv")
    result = run(*MAP, str(tmp_path / "in2.png"))
    assert result.exit_code == 0, result.output
    assert listing(tmp_path) == ["in2.csv", "in2.npz", "in2.png"]
    assert (tmp_path / "in2.npz").is_symlink()
    with np.load(tmp_path / "in2.npz") as data:
        assert data["counts"].shape == (3, 3)


@needs_plot
def test_map_replaces_neither_output_when_one_cannot_be_committed(tmp_path, monkeypatch):
    (tmp_path / "m.png").write_bytes(b"old picture")
    monkeypatch.setattr(viz_commands, "save_npz", lambda wm, path: None)  # a writer that makes no file
    result = run(*MAP, str(tmp_path / "m.png"))
    one_line_error(result, "-o: ")
    assert "m.npz was not written" in result.stderr
    assert listing(tmp_path) == ["m.png"]
    assert (tmp_path / "m.png").read_bytes() == b"old picture"


# --- I. stdout that cannot be written -----------------------------------------------------------


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
@pytest.mark.parametrize("args", [["solve", "example1"], ["solve", "example1", "--json"], ["batch"]])
def test_a_full_stdout_is_one_line_naming_stdout(tmp_path, args):
    if args == ["batch"]:
        (tmp_path / "in.csv").write_text("l1,l2,l3\n5,5,5\n")
        args = ["batch", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(tmp_path / "o.npz")]
    with open("/dev/full", "w") as full:
        done = subprocess.run([*PPSFDA, *args], stdout=full, stderr=subprocess.PIPE, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr == "error: stdout: cannot write (No space left on device)\n"


# --- E. a folder that os.access calls writable and that refuses a new file ----------------------


def test_map_into_a_folder_that_refuses_new_files_is_refused_before_the_work(tmp_path, monkeypatch):
    if os.geteuid() == 0:  # root passes os.access and mode bits: /sys refuses it a new file
        folder = Path("/sys")
        if not folder.is_dir():
            pytest.skip("no /sys")
    else:
        folder = tmp_path / "ro"
        folder.mkdir()
        folder.chmod(0o555)
        monkeypatch.setattr(os, "access", lambda *args, **kwargs: True)
    before = listing(folder)

    def worked(*args, **kwargs):
        raise AssertionError("mapped before the folder was checked")

    monkeypatch.setattr(viz_commands, "count_map", worked)
    result = run(*MAP, str(folder / "x.png"))
    one_line_error(result, "-o: ")
    assert "its folder is not writable" in result.stderr
    assert listing(folder) == before


# --- J. control characters in the titles of the pictures -----------------------------------------


@pytest.mark.parametrize("command", ["plot", "map"])
def test_a_name_with_control_characters_is_escaped_in_the_picture(tmp_path, command):
    pytest.importorskip("matplotlib")
    example = (Path(__file__).parents[2] / "src/ppsfda_fast/examples/example1.toml").read_text()
    mech = tmp_path / "mech.toml"
    mech.write_text(example.replace('name = "example1"', 'name = "ex\\u001b[31mRED\\r"'))
    args = ["plot", str(mech), "-o"] if command == "plot" else [*MAP[:1], str(mech), *MAP[2:]]
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        result = run(*args, str(tmp_path / "p.png"))
    assert result.exit_code == 0, result.output
    assert [str(w.message) for w in seen] == []


# --- A. a stop signal while the command line starts -----------------------------------------------


@pytest.mark.parametrize("how", ["module", "script"])
def test_a_signal_at_the_first_import_after_the_package_is_one_line(tmp_path, how):
    (tmp_path / "sitecustomize.py").write_text(TRIP)
    script = Path(sys.executable).with_name("ppsfda")
    if how == "script" and not script.exists():
        pytest.skip("no console script beside the interpreter")
    command = [*PPSFDA] if how == "module" else [sys.executable, str(script)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([*command, "examples"], capture_output=True, text=True, env=env, timeout=60)
    assert (done.returncode, done.stdout, done.stderr) == (
        130,
        "",
        "error: interrupted by SIGINT; nothing was written\n",
    )
