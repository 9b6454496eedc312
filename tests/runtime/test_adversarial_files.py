"""Files in and out, signals and messages under hostile inputs (issue 17, sections 1 to 3
and the CSV points of 4): each test is named for what it guards, and checks the message,
the exit code and the files left."""

from __future__ import annotations

import asyncio
import importlib.util
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import MechanismError, load_mechanism
from ppsfda_fast.api import output
from ppsfda_fast.cli import viz_commands
from ppsfda_fast.cli.main import main
from ppsfda_fast.errors import InputError
from ppsfda_fast.generated.contracts import ECHO_CHARS, MECHANISM_MAX_BYTES
from ppsfda_fast.model.readers import read_inputs
from ppsfda_fast.signals import STOP_SIGNALS

PPSFDA = [sys.executable, "-m", "ppsfda_fast"]
INTERRUPTED = "error: interrupted by SIGINT; nothing was written\n"
FOLD_CSV = "l1,l2,l3\n5,5,5\n5,5.1,5\n5,5.2,5\n"

needs_zarr = pytest.mark.skipif(importlib.util.find_spec("zarr") is None, reason="zarr (the [zarr] extra) is missing")
needs_plot = pytest.mark.skipif(
    importlib.util.find_spec("matplotlib") is None, reason="matplotlib (the [plot] extra) is missing"
)


def run(*args: str):
    return CliRunner().invoke(main, list(args))


def one_line_error(result, start: str) -> None:
    assert result.exit_code == 2, result.output
    assert result.stderr.count("\n") == 1 and result.stderr.startswith(f"error: {start}"), result.stderr
    assert result.stdout == ""


def write_case(folder: Path) -> tuple[Path, Path]:
    """A mechanism file and a CSV of inputs in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    mech = folder / "mech.toml"
    mech.write_text((Path(__file__).parents[2] / "src/ppsfda_fast/examples/example1.toml").read_text())
    rows = folder / "rows.csv"
    rows.write_text(FOLD_CSV)
    return mech, rows


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# --- 1. data loss and system files --------------------------------------------------------------


@needs_zarr
def test_out_holding_the_inputs_is_refused_and_the_inputs_kept(tmp_path):
    """``batch store.zarr/mech.toml --inputs store.zarr/rows.npy --out store.zarr`` once
    deleted both inputs with the old store."""
    store = tmp_path / "store.zarr"
    mech, _ = write_case(tmp_path)
    np.save(tmp_path / "rows.npy", np.full((4, 3), 5.0))
    assert run("batch", str(mech), "--inputs", str(tmp_path / "rows.npy"), "--out", str(store)).exit_code == 0
    shutil.move(mech, store / "mech.toml")
    shutil.move(tmp_path / "rows.npy", store / "rows.npy")
    np.save(tmp_path / "outside.npy", np.full((4, 3), 5.0))
    before = {p.name: p.read_bytes() for p in (store / "mech.toml", store / "rows.npy")}
    for args in (
        ["batch", str(store / "mech.toml"), "--inputs", str(store / "rows.npy"), "--out", str(store)],
        ["batch", "example1", "--inputs", str(store / "rows.npy"), "--out", str(store)],
        ["batch", str(store / "mech.toml"), "--inputs", str(tmp_path / "outside.npy"), "--out", str(store)],
    ):
        result = run(*args)
        one_line_error(result, "--out: ")
        assert "holds the" in result.stderr
        assert {p: (store / p).read_bytes() for p in before} == before


def _special_outputs(tmp_path: Path) -> dict[str, Path]:
    fifo = tmp_path / "fifo.out"
    os.mkfifo(fifo)
    links = {}
    for name in ("o.npz", "o.png", "o.json"):
        links[f"fifo {name}"] = tmp_path / f"fifo-{name}"
        links[f"fifo {name}"].symlink_to(fifo)
        links[f"null {name}"] = tmp_path / f"null-{name}"
        links[f"null {name}"].symlink_to(os.devnull)
    links["fifo itself"] = fifo
    return links


def test_out_that_is_a_fifo_or_a_link_to_a_device_is_refused_and_kept(tmp_path):
    """``--out /dev/null`` replaced the system's /dev/null (as root); ``-o /dev/stdout`` too.
    Never the real /dev/null here: links to it, which must still lead to a character device."""
    links = _special_outputs(tmp_path)
    inputs = tmp_path / "in.csv"
    inputs.write_text(FOLD_CSV)
    np.save(tmp_path / "rows.npy", np.full((2, 3), 5.0))
    cases = [
        (links["fifo itself"], ["track", "example1", "--inputs", str(inputs), "--out"], "--out: "),
        (links["fifo o.json"], ["track", "example1", "--inputs", str(inputs), "--out"], "--out: "),
        (links["null o.json"], ["track", "example1", "--inputs", str(inputs), "--out"], "--out: "),
        (links["fifo o.png"], ["plot", "example2", "-o"], "-o: "),
        (links["null o.png"], ["plot", "example2", "-o"], "-o: "),
        (links["null o.png"], ["map", "example1", "--l1", "0:18:5", "--l2", "0:18:5", "-o"], "-o: "),
        (links["fifo o.npz"], ["batch", "example1", "--inputs", str(tmp_path / "rows.npy"), "--out"], "--out: "),
        (links["null o.npz"], ["batch", "example1", "--inputs", str(tmp_path / "rows.npy"), "--out"], "--out: "),
    ]
    for out, args, start in cases:
        result = run(*args, str(out))
        one_line_error(result, start)
        assert "not a regular file" in result.stderr
    for name, link in links.items():
        if name != "fifo itself":
            assert link.is_symlink(), name
        kind = os.stat(link).st_mode
        assert stat.S_ISCHR(kind) if name.startswith("null") else stat.S_ISFIFO(kind), name
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("target", ["t.json", "o.npz", pytest.param("o.zarr", marks=needs_zarr)])
def test_a_rerun_keeps_the_output_mode(tmp_path, target):
    out = tmp_path / target
    (tmp_path / "in.csv").write_text(FOLD_CSV)
    command = "track" if target.endswith(".json") else "batch"
    args = [command, "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(out)]
    assert run(*args).exit_code == 0
    os.chmod(out, 0o700 if out.is_dir() else 0o600)
    assert run(*args).exit_code == 0
    assert stat.S_IMODE(out.stat().st_mode) == (0o700 if out.is_dir() else 0o600)


def test_a_symlink_to_a_regular_output_is_followed_and_kept(tmp_path):
    (tmp_path / "in.csv").write_text(FOLD_CSV)
    real = tmp_path / "real.json"
    real.write_text("old")
    (tmp_path / "link.json").symlink_to(real)
    assert (
        run("track", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(tmp_path / "link.json")).exit_code
        == 0
    )
    assert (tmp_path / "link.json").is_symlink() and real.read_text().startswith("{")


# --- 2. hangs and unbounded reads ----------------------------------------------------------------


def _no_hang(args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([*PPSFDA, *args], capture_output=True, text=True, timeout=60)


def test_a_fifo_as_mechanism_or_inputs_is_refused_without_blocking(tmp_path):
    for name in ("m.toml", "in.csv", "in.npy"):
        os.mkfifo(tmp_path / name)
    for args, start in (
        (["solve", str(tmp_path / "m.toml")], "error: "),
        (
            ["batch", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(tmp_path / "o.npz")],
            "error: --inputs: ",
        ),
        (
            ["batch", "example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(tmp_path / "o.npz")],
            "error: --inputs: ",
        ),
        (
            ["track", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(tmp_path / "t.json")],
            "error: --inputs: ",
        ),
    ):
        done = _no_hang(args)
        assert done.returncode == 2 and done.stdout == "", done
        assert done.stderr.count("\n") == 1 and done.stderr.startswith(start), done.stderr
        assert "a FIFO (named pipe), not a regular file" in done.stderr
    assert listing(tmp_path) == ["in.csv", "in.npy", "m.toml"]


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_an_endless_device_is_refused_in_one_line(tmp_path, device):
    """Read until memory ran out (a MemoryError traceback)."""
    if not os.path.exists(device):
        pytest.skip(f"no {device}")
    one_line_error(run("solve", device), f"{device}: is a character device")
    (tmp_path / "dev.npy").symlink_to(device)
    (tmp_path / "dev.csv").symlink_to(device)
    for name in ("dev.npy", "dev.csv"):
        result = run("batch", "example1", "--inputs", str(tmp_path / name), "--out", str(tmp_path / "o.npz"))
        one_line_error(result, "--inputs: ")
        assert "is a character device, not a regular file" in result.stderr
    assert not (tmp_path / "o.npz").exists()


def test_a_mechanism_file_beyond_the_cap_is_refused_unread(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text("gamma = [" + ",".join(["1"] * (MECHANISM_MAX_BYTES // 2 + 10)) + "]\n")
    assert path.stat().st_size > MECHANISM_MAX_BYTES
    result = run("solve", str(path))
    one_line_error(result, f"{path}: larger than {MECHANISM_MAX_BYTES} bytes")


def test_a_long_array_is_refused_by_its_length_before_conversion(tmp_path, monkeypatch):
    """A 3M-element gamma took 13 s to refuse: the shapes are checked on the parsed file,
    before a value is converted or echoed."""
    path = tmp_path / "long.toml"
    path.write_text(
        "A = [[0,0,0],[0,0,0],[0,0,0]]\nZ = [[1,0,0],[0,1,0],[0,0,1]]\nd = [8,10,10]\n"
        "gamma = [" + ",".join(["1"] * 150_000) + "]\n"
    )
    from ppsfda_fast.model import mechanism

    def no_conversion(*args, **kwargs):
        raise AssertionError("converted before its shape was checked")

    monkeypatch.setattr(mechanism, "_vector", no_conversion)
    with pytest.raises(MechanismError, match=r"^gamma: expected a list of 3 numbers, got a list of 150000 items$"):
        load_mechanism(path)
    path.write_text("A = [[0,0,0],[0,0,0],[0," + ",".join(["0"] * 100_000) + "]]\n")
    with pytest.raises(MechanismError, match=r"^A\[2\]: expected a list of 3 numbers, got a list of 100001 items$"):
        load_mechanism(path)


@pytest.mark.parametrize("command", ["plot", "map", "track"])
def test_plot_map_and_track_into_a_read_only_folder_refuse_before_the_work(tmp_path, monkeypatch, command):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    real_access = os.access
    if os.geteuid() == 0:  # root writes anywhere: make the folder read-only as for anyone else
        monkeypatch.setattr(os, "access", lambda p, m, **k: False if Path(p) == folder else real_access(p, m, **k))

    def rendered(*args, **kwargs):
        raise AssertionError("rendered before the folder was checked")

    for name in ("plot_modes", "render_map", "count_map", "track"):
        monkeypatch.setattr(viz_commands, name, rendered)
    (tmp_path / "in.csv").write_text(FOLD_CSV)
    args = {
        "plot": ["plot", "example2", "-o"],
        "map": ["map", "example1", "--l1", "0:18:5", "--l2", "0:18:5", "-o"],
        "track": ["track", "example1", "--inputs", str(tmp_path / "in.csv"), "--out"],
    }[command]
    try:
        result = run(*args, str(folder / "p.png"))
        one_line_error(result, f"{args[-1]}: ")
        assert "its folder is not writable" in result.stderr
        assert listing(folder) == []
    finally:
        folder.chmod(0o755)


# --- 3. signals ----------------------------------------------------------------------------------


@needs_zarr
def test_sigint_twice_during_a_zarr_write_leaves_nothing_and_one_line(tmp_path):
    """A hidden .partial store was left (1 in 14 runs; 2 in 3 with a second Ctrl-C 10 ms
    later), with asyncio "Task was destroyed" lines or a RuntimeError traceback."""
    rows = tmp_path / "rows.npy"
    np.save(rows, 5 + np.random.default_rng(0).uniform(-1, 1, (200_000, 3)))
    for k, delay in enumerate((0.02, 0.2, 0.4, 0.7)):
        out_dir = tmp_path / f"out{k}"
        out_dir.mkdir()
        process = subprocess.Popen(
            [
                *PPSFDA,
                "batch",
                "example1",
                "--inputs",
                str(rows),
                "--out",
                str(out_dir / "o.zarr"),
                "--chunk",
                "100",
                "--threads",
                "1",
            ],
            stderr=subprocess.PIPE,
            text=True,
        )
        deadline = time.time() + 60
        while time.time() < deadline and not any(out_dir.iterdir()):  # the partial store exists
            time.sleep(0.01)
        time.sleep(delay)
        process.send_signal(signal.SIGINT)
        time.sleep(0.01)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=120)
        assert (process.returncode, err) == (128 + signal.SIGINT, INTERRUPTED), (delay, err)
        assert listing(out_dir) == [], delay


@needs_zarr
def test_sigint_during_a_zarr_write_waits_for_it_and_leaves_nothing(tmp_path, monkeypatch):
    """Deterministic: the signal comes while one chunk's write is in flight in zarr's I/O
    thread (slowed down); the partial store is removed only once that write is done, so no
    file is written into a removed store."""
    from zarr.storage import LocalStore

    real, calls = LocalStore.set, []

    async def slow_set(self, key, value):
        calls.append(key)
        if len(calls) == 40:  # mid-way through the chunks: Ctrl-C while this write is in flight
            os.kill(os.getpid(), signal.SIGINT)
            await asyncio.sleep(0.3)
        return await real(self, key, value)

    monkeypatch.setattr(LocalStore, "set", slow_set)
    np.save(tmp_path / "rows.npy", np.full((2000, 3), 5.0))
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    saved = {s: signal.getsignal(s) for s in STOP_SIGNALS}
    try:
        result = run(
            "batch",
            "example1",
            "--inputs",
            str(tmp_path / "rows.npy"),
            "--out",
            str(out_dir / "o.zarr"),
            "--chunk",
            "100",
        )
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)
    assert len(calls) >= 40
    assert (result.exit_code, result.stderr) == (128 + signal.SIGINT, INTERRUPTED)
    time.sleep(0.4)  # what a write still running would have made by now
    assert listing(out_dir) == []


def _mapped(pid: int, needle: str) -> bool:
    try:
        return needle in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc to see the imports")
def test_sigint_while_modules_import_is_one_line():
    """A Ctrl-C in the first second gave a KeyboardInterrupt traceback and rc -2 (29 of 80):
    signals at several instants from the moment NumPy starts to load."""
    outcomes = []
    for delay in (0.0, 0.0, 0.01, 0.03, 0.06, 0.1, 0.2):
        process = subprocess.Popen(
            [*PPSFDA, "solve", "example1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        deadline = time.time() + 30
        while time.time() < deadline and process.poll() is None and not _mapped(process.pid, "_multiarray_umath"):
            time.sleep(0.001)
        time.sleep(delay)
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=60)
        if process.returncode == 0:  # it finished first
            assert err == "" and "real assembly mode" in out
        else:
            assert (process.returncode, err, out) == (128 + signal.SIGINT, INTERRUPTED, ""), delay
        outcomes.append(process.returncode)
    assert outcomes[0] == outcomes[1] == 128 + signal.SIGINT


def _dead_pid() -> int:
    child = subprocess.Popen(["true"])
    child.wait()
    return child.pid


@pytest.mark.parametrize("target", ["o.npz", pytest.param("o.zarr", marks=needs_zarr), "t.json"])
def test_a_stale_partial_of_a_killed_writer_is_removed_by_the_next_run(tmp_path, target):
    """SIGKILL left a hidden partial (up to 1.2 GB) forever.  Only this output's partials
    whose writer is gone go: not a live writer's, nor another output's."""
    (tmp_path / "in.csv").write_text(FOLD_CSV)
    out = tmp_path / target
    mine = f"{os.getpid():08x}"
    live = output.sibling(out)
    stale = live.with_name(live.name.replace(mine, f"{_dead_pid():08x}", 1))
    other = output.sibling(tmp_path / "other.npz")
    other = other.with_name(other.name.replace(mine, f"{_dead_pid():08x}", 1))
    for path in (live, stale, other):
        if target.endswith(".zarr") and path is not other:
            path.mkdir()
            (path / "zarr.json").write_text("{}")
        else:
            path.write_bytes(b"partial")
    command = "track" if target.endswith(".json") else "batch"
    assert run(command, "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(out)).exit_code == 0
    assert sorted(listing(tmp_path)) == sorted(["in.csv", out.name, live.name, other.name])


@pytest.mark.parametrize(
    "command",
    [
        "batch-npz",
        pytest.param("batch-zarr", marks=needs_zarr),
        "track",
        pytest.param("plot", marks=needs_plot),
        pytest.param("map", marks=needs_plot),
    ],
)
def test_a_legal_long_name_is_written_and_a_longer_one_refused(tmp_path, command):
    """The hidden sibling of a 250-byte name was over the 255-byte limit (a traceback)."""
    (tmp_path / "in.csv").write_text(FOLD_CSV)
    suffix = {"batch-npz": ".npz", "batch-zarr": ".zarr", "track": ".json", "plot": ".png", "map": ".png"}[command]
    args = {
        "batch-npz": ["batch", "example1", "--inputs", str(tmp_path / "in.csv"), "--out"],
        "batch-zarr": ["batch", "example1", "--inputs", str(tmp_path / "in.csv"), "--out"],
        "track": ["track", "example1", "--inputs", str(tmp_path / "in.csv"), "--out"],
        "plot": ["plot", "example2", "-o"],
        "map": ["map", "example1", "--l1", "0:18:4", "--l2", "0:18:4", "-o"],
    }[command]
    legal = tmp_path / ("é" * 60 + "x" * (250 - 120 - len(suffix)) + suffix)
    assert len(os.fsencode(legal.name)) == 250
    result = run(*args, str(legal))
    assert result.exit_code == 0, result.output
    assert legal.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    too_long = tmp_path / ("y" * 300 + suffix)
    one_line_error(run(*args, str(too_long)), "-o: " if args[-1] == "-o" else "--out: ")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith("y")]


def test_a_mechanism_name_too_long_is_one_line(tmp_path):
    result = run("solve", str(tmp_path / ("a" * 300 + ".toml")))
    one_line_error(result, "")
    assert "File name too long" in result.stderr and len(result.stderr) < ECHO_CHARS + 200


# --- 3. messages ----------------------------------------------------------------------------------


def test_every_echoed_path_is_cut(tmp_path):
    """A 4000-character path was printed twice (8133 characters); a missing folder 8100."""
    long_dir = tmp_path / "/".join(["d" * 200] * 20)
    (tmp_path / "in.csv").write_text(FOLD_CSV)
    cases = [
        ("batch", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(long_dir / "o.npz")),
        ("batch", "example1", "--inputs", str(long_dir / "in.csv"), "--out", str(tmp_path / "o.npz")),
        ("track", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(long_dir / "t.json")),
        ("plot", "example2", "-o", str(long_dir / "p.png")),
        ("map", "example1", "--l1", "0:18:4", "--l2", "0:18:4", "-o", str(long_dir / "m.png")),
        ("solve", str(long_dir / "m.toml")),
        ("batch", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(long_dir / "o.txt")),
        ("batch", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", "o.npz", "--fields", "f" * 5000),
        ("map", "example1", "--l1", "0:18:4", "--l2", "0:18:4", "--l3", "x" * 5000, "-o", str(tmp_path / "m.png")),
        ("map", "example1", "--l1", "0:18:" + "9" * 5000, "--l2", "0:18:4", "-o", str(tmp_path / "m.png")),
    ]
    assert len(str(long_dir)) > 4000
    for args in cases:
        result = run(*args)
        one_line_error(result, "")
        assert len(result.stderr) < 2 * ECHO_CHARS + 200, (args[0], len(result.stderr))


def test_control_characters_are_escaped_in_names_and_paths(tmp_path):
    """A name or unit holding ESC or CR was printed raw to the terminal."""
    mech = tmp_path / "evil.toml"
    mech.write_text(
        (Path(__file__).parents[2] / "src/ppsfda_fast/examples/example1.toml")
        .read_text()
        .replace('name = "example1"', 'name = "evil\\u001b[2J\\rname"')
    )
    raw = ("\x1b", "\r", "\x07")
    (tmp_path / "in.csv").write_text(FOLD_CSV)
    for args in (
        ["solve", str(mech)],
        ["solve", str(mech), "--t", "1", "2", "3"],
        ["batch", "example1", "--inputs", str(tmp_path / "in\x1b[2J\x07.csv"), "--out", str(tmp_path / "o.npz")],
        ["batch", "example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(tmp_path / "no\x1b[31m\r/o.npz")],
    ):
        result = run(*args)
        assert not any(c in result.stdout + result.stderr for c in raw), (args, result.output)
        assert "\\x1b" in result.stdout + result.stderr


# --- 3. .npy inputs -------------------------------------------------------------------------------


def _npy_with_header(path: Path, shape: tuple[int, ...]) -> None:
    with open(path, "wb") as handle:
        np.lib.format.write_array_header_1_0(handle, {"descr": "<f8", "fortran_order": False, "shape": shape})
        handle.write(b"\0" * 72)


@pytest.mark.parametrize(
    "case, message",
    [
        ("empty", "is empty (0 bytes)"),
        ("huge header", "its header says shape (4611686018427387904, 3)"),
        ("objects", "holds Python objects (pickled data)"),
        ("zero device", "is a character device, not a regular file"),
        ("not npy", "not an .npy array"),
    ],
)
def test_a_broken_npy_is_one_clear_line(tmp_path, case, message):
    path = tmp_path / "in.npy"
    if case == "empty":
        path.write_bytes(b"")
    elif case == "huge header":
        _npy_with_header(path, (2**62, 3))
    elif case == "objects":
        np.save(path, np.array([[1, 2, 3]], dtype=object), allow_pickle=True)
    elif case == "zero device":
        path.symlink_to("/dev/zero")
    else:
        path.write_text("l1,l2,l3\n5,5,5\n")
    result = run("batch", "example1", "--inputs", str(path), "--out", str(tmp_path / "o.npz"))
    one_line_error(result, f"--inputs: {path}: ")
    assert message in result.stderr
    assert listing(tmp_path) == ["in.npy"]


# --- 4. the CSV reader ----------------------------------------------------------------------------


def test_a_big_csv_is_read_in_memory_proportional_to_the_array(tmp_path):
    """10^7 rows ended in a MemoryError (2.8 GB): the rows are parsed into a growing array."""
    n = 20_000
    path = tmp_path / "big.csv"
    values = np.random.default_rng(1).uniform(1, 9, (n, 3))
    np.savetxt(path, values, delimiter=",", header="l1,l2,l3", comments="", fmt="%.17g")
    tracemalloc.start()
    try:
        rows = read_inputs(path, "l")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    np.testing.assert_array_equal(rows, values)
    assert peak < 5 * values.nbytes, peak / values.nbytes


@pytest.mark.parametrize("cell", ["5_0", "\u0665", "\uff15", "1\u0660", "0x10", "5 0", "\u20005"])
def test_a_csv_number_is_ascii_decimal_only(tmp_path, cell):
    """``5_0`` was read as 50 and Arabic-Indic digits as numbers."""
    path = tmp_path / "in.csv"
    path.write_text(f"l1,l2,l3\n5,5,5\n5,{cell},5\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"line 3: l2 is not a number .*ASCII decimal digits only"):
        read_inputs(path, "l")
    one_line_error(run("track", "example1", "--inputs", str(path), "--out", str(tmp_path / "t.json")), "--inputs: ")
    assert listing(tmp_path) == ["in.csv"]


def test_a_csv_without_line_breaks_is_refused_by_its_first_line(tmp_path):
    path = tmp_path / "in.csv"
    path.write_text("l1,l2,l3\n" + "5," * 2_000_000)
    with pytest.raises(InputError, match=r"line 2: longer than 65536 characters"):
        read_inputs(path, "l")


def test_ascii_decimal_forms_are_read(tmp_path):
    path = tmp_path / "in.csv"
    path.write_text("l1,l2,l3\n+5,5.,.5e1\n5E0, 5.0 ,50e-1\n")
    np.testing.assert_array_equal(read_inputs(path, "l"), [[5, 5, 5], [5, 5, 5]])
