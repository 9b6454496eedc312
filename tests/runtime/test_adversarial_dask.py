"""Adversarial dask runs (issue 17; api/distributed.py, ``ppsfda batch --scheduler``): a
cluster whose workers die fails in one line and leaves nothing; bad rows, an unreachable
scheduler and an unwritable output are refused on the client, before any cluster starts.

The worker deaths are real: a preload script (``distributed.worker.preload``, through the
environment of the subprocess) replaces the block writer on every worker by one that kills
its process with ``os._exit``.  The subprocess timeouts are guards against a hang, not
timing assertions."""

from __future__ import annotations

import json
import logging
import os
import socket
import subprocess
import sys
import threading
from contextlib import contextmanager

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism
from ppsfda_fast.cli.main import main
from ppsfda_fast.errors import InputError

pytest.importorskip("distributed")
pytest.importorskip("dask.array")
pytest.importorskip("zarr")

from ppsfda_fast.api import distributed as on_dask  # noqa: E402 (after the skips)

#: generous on a loaded 2-core machine: a guard against a hang only
GUARD_SECONDS = 300

#: runs on every worker as it starts.  With ``PPSFDA_TEST_KILL``, each block kills its
#: worker (``os._exit``); once one has, a restarted worker dies as it starts
#: (``PPSFDA_TEST_MARK``), so none is left.  With ``PPSFDA_TEST_DIE_AT_START``, every worker
#: dies as it starts.  A worker that exits normally logs an error on its way out, after
#: its own silencing has ended; and every worker writes on its stdout and stderr as it
#: starts, as the traceback of a worker closed while it starts does (``multiprocessing``
#: prints it): none of it must reach the terminal
PRELOAD = """
import atexit
import logging
import os
import ppsfda_fast.api.distributed as on_dask

MARK = os.environ.get("PPSFDA_TEST_MARK")
atexit.register(lambda: logging.getLogger("distributed.worker").error("a worker's late log line"))

def dask_setup(worker):
    os.write(1, b"a worker's stdout\\n")
    os.write(2, b"Process Dask Worker process (from Nanny):\\nTraceback (most recent call last):\\n")
    if os.environ.get("PPSFDA_TEST_DIE_AT_START") or (MARK and os.path.exists(MARK)):
        os._exit(1)

def _store_block(*args, **kwargs):
    if MARK:
        open(MARK, "w").close()
    os._exit(1)

if os.environ.get("PPSFDA_TEST_KILL"):
    on_dask._store_block = _store_block
"""

#: the command line, in a fresh process, with the bound on a cluster without workers given
CLIENT = """
import os, sys
import ppsfda_fast.api.distributed as on_dask
on_dask.WORKERLESS_SECONDS = float(os.environ["PPSFDA_TEST_WORKERLESS"])
from ppsfda_fast.cli.main import main
sys.argv = ["ppsfda", *sys.argv[1:]]
main()
"""


def _batch_in_subprocess(tmp_path, env: dict[str, str]) -> subprocess.CompletedProcess:
    work = tmp_path / "work"
    work.mkdir()
    np.save(work / "in.npy", np.tile(load_mechanism("example1").inputs, (400, 1)))
    (tmp_path / "preload.py").write_text(PRELOAD)
    env = {
        **os.environ,
        "DASK_DISTRIBUTED__WORKER__PRELOAD": json.dumps([str(tmp_path / "preload.py")]),
        **env,
    }
    args = ["batch", "example1", "--inputs", "in.npy", "--out", "out.zarr", "--scheduler", "local", "--chunk", "100"]
    return subprocess.run(
        [sys.executable, "-c", CLIENT, *args], capture_output=True, text=True, cwd=work, env=env, timeout=GUARD_SECONDS
    )


def _left(tmp_path) -> list[str]:
    return sorted(p.name for p in (tmp_path / "work").iterdir())


def test_a_cluster_that_loses_every_worker_fails_in_one_line(tmp_path):
    done = _batch_in_subprocess(
        tmp_path, {"PPSFDA_TEST_KILL": "1", "PPSFDA_TEST_MARK": str(tmp_path / "mark"), "PPSFDA_TEST_WORKERLESS": "2"}
    )
    assert (tmp_path / "mark").exists()  # a worker did die running a block
    assert done.returncode == 2, done.stderr
    assert done.stderr == (
        "error: --scheduler: no worker left on the cluster for 2 s (all lost, or none started); nothing written\n"
    )
    assert done.stdout == ""
    assert _left(tmp_path) == ["in.npy"]  # no .partial, no output


def test_workers_dying_on_a_block_fail_in_one_line(tmp_path):
    # the default bound: a restarted worker may take seconds to come back on a loaded machine
    done = _batch_in_subprocess(
        tmp_path,
        {
            "PPSFDA_TEST_KILL": "1",
            "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1",
            "PPSFDA_TEST_WORKERLESS": str(on_dask.WORKERLESS_SECONDS),
        },
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr == (
        "error: --scheduler: the workers running a block died, time after time (dask's KilledWorker); "
        "nothing written\n"
    )
    assert done.stdout == ""
    assert _left(tmp_path) == ["in.npy"]


def test_the_local_workers_log_nothing_on_the_terminal(tmp_path):
    done = _batch_in_subprocess(tmp_path, {"PPSFDA_TEST_WORKERLESS": "60"})
    assert done.returncode == 0, done.stderr
    assert (done.stdout, done.stderr) == ("wrote out.zarr: 400 rows\n", "")
    assert _left(tmp_path) == ["in.npy", "out.zarr"]


def test_a_local_cluster_that_does_not_start_fails_in_one_line(tmp_path):
    done = _batch_in_subprocess(tmp_path, {"PPSFDA_TEST_DIE_AT_START": "1", "PPSFDA_TEST_WORKERLESS": "60"})
    assert done.returncode == 2, done.stderr
    assert done.stderr == "error: --scheduler: the local cluster did not start (RuntimeError: Nanny failed to start.)\n"
    assert _left(tmp_path) == ["in.npy"]


def one_line_error(result, line: str) -> None:
    assert result.exit_code == 2, (result.output, result.exception)
    assert result.stderr.count("\n") == 1 and result.stderr.startswith(f"error: {line}"), result.stderr
    assert result.stdout == ""


@pytest.fixture
def no_cluster(monkeypatch):
    """Any attempt to reach or start a cluster fails the test."""

    @contextmanager
    def refused(scheduler):
        raise AssertionError(f"a cluster ({scheduler}) was reached before the refusal")
        yield

    monkeypatch.setattr(on_dask, "client_for", refused)


@pytest.mark.parametrize(
    ("value", "what"),
    [
        (np.nan, "is not finite ([5.0, nan, 5.0])"),
        (np.inf, "is not finite ([5.0, inf, 5.0])"),
        (1e200, "has a value beyond 1e+150 in magnitude ([5.0, 1e+200, 5.0]): its square would overflow"),
    ],
)
def test_bad_rows_are_refused_on_the_client_before_any_cluster(tmp_path, no_cluster, value, what):
    rows = np.full((1000, 3), 5.0)
    rows[777, 1] = value  # in the eighth block of 100 rows: named by its row in the whole file
    np.save(tmp_path / "in.npy", rows)
    out = tmp_path / "out.zarr"
    args = ["--inputs", str(tmp_path / "in.npy"), "--out", str(out), "--chunk", "100"]
    result = CliRunner().invoke(main, ["batch", "example1", *args, "--scheduler", "local"])
    one_line_error(result, f"--inputs: row 777 {what}")
    assert result.stderr == f"error: --inputs: row 777 {what}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npy"]
    # the same refusal as the local batch
    local = CliRunner().invoke(main, ["batch", "example1", *args])
    assert local.exit_code == 2 and local.stderr == result.stderr


def test_a_worker_checks_its_block_again(tmp_path):
    """The file may change after the client checked it: the worker's read refuses the same way."""
    rows = np.full((300, 3), 5.0)
    rows[250, 2] = 1e200
    np.save(tmp_path / "in.npy", rows)
    with pytest.raises(InputError, match=r"^--inputs: row 250 has a value beyond 1e\+150 in magnitude"):
        on_dask._read_npy_rows(str(tmp_path / "in.npy"), 200, 300)
    assert on_dask._read_npy_rows(str(tmp_path / "in.npy"), 0, 200).shape == (200, 3)


def test_an_unreachable_scheduler_is_refused_by_a_short_connect(tmp_path, monkeypatch):
    import distributed

    def client(*args, **kwargs):  # dask's own connect retries for its whole timeout (10 s)
        raise AssertionError("distributed.Client was called on a closed port")

    monkeypatch.setattr(distributed, "Client", client)
    with socket.socket() as probe:  # a port that was free a moment ago: nothing listens there
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    np.save(tmp_path / "in.npy", load_mechanism("example1").inputs[None, :])
    address = f"tcp://127.0.0.1:{port}"
    result = CliRunner().invoke(
        main, ["batch", "example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(tmp_path / "o.zarr"),
               "--scheduler", address],
    )  # fmt: skip
    one_line_error(result, f"--scheduler: cannot connect to {address} (ConnectionRefusedError: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npy"]
    with pytest.raises(InputError, match=r"^--scheduler: cannot connect to tcp://127\.0\.0\.1:1 "):
        on_dask._reachable("tcp://127.0.0.1:1")
    with pytest.raises(InputError, match=r"^--scheduler: cannot connect to tcp://nowhere \(ValueError: "):
        on_dask._reachable("tcp://nowhere")  # no port


def test_an_unwritable_output_is_refused_before_any_cluster(tmp_path, no_cluster):
    np.save(tmp_path / "in.npy", load_mechanism("example1").inputs[None, :])
    result = CliRunner().invoke(
        main, ["batch", "example1", "--inputs", str(tmp_path / "in.npy"), "--out", "/proc/ppsfda-test.zarr",
               "--scheduler", "local"],
    )  # fmt: skip
    one_line_error(result, "--out: cannot write /proc/ppsfda-test.zarr")  # even as root
    assert not os.path.exists("/proc/ppsfda-test.zarr")


@pytest.mark.parametrize("suffix", [".npy", ".csv"])
def test_rows_of_a_degenerate_scale_are_refused_on_the_client(tmp_path, no_cluster, suffix):
    """A row no float computation resolves (an input of 1e149 beside sides of 10) is refused
    before any cluster starts, as the local batch refuses it, numbered in the whole file."""
    rows = np.full((300, 3), 5.0)
    rows[250, 0] = 1e149
    if suffix == ".npy":
        np.save(tmp_path / "in.npy", rows)
    else:
        np.savetxt(tmp_path / "in.csv", rows, delimiter=",", header="l1,l2,l3", comments="")
    args = ["--inputs", str(tmp_path / f"in{suffix}"), "--out", str(tmp_path / "out.zarr"), "--chunk", "100"]
    result = CliRunner().invoke(main, ["batch", "example1", *args, "--scheduler", "local"])
    one_line_error(result, "--inputs: row 250 has a value of 1e+149" if suffix == ".npy" else "inputs: row 250")
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"in{suffix}"]


@contextmanager
def _peer(answer: bytes | None):
    """The address of a local TCP server (a thread) that is no dask scheduler: it answers
    each connection with ``answer`` and closes it, or (``None``) takes it and stays silent."""
    server = socket.create_server(("127.0.0.1", 0))
    taken: list[socket.socket] = []

    def serve() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:  # closed: the test is over
                return
            if answer is None:
                taken.append(conn)  # open and silent until the end
            else:
                with conn:
                    conn.sendall(answer)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        server.close()
        for conn in taken:
            conn.close()


def _batch_at(tmp_path, address: str):
    """``ppsfda batch ... --scheduler address`` in a thread, with a guard against a hang."""
    np.save(tmp_path / "in.npy", load_mechanism("example1").inputs[None, :])
    args = ["batch", "example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(tmp_path / "o.zarr")]
    done: list = []
    run = threading.Thread(target=lambda: done.append(CliRunner().invoke(main, [*args, "--scheduler", address])))
    run.daemon = True  # a hang fails the test, and does not hold the test run
    run.start()
    run.join(GUARD_SECONDS)
    assert done, f"batch --scheduler {address} still runs after {GUARD_SECONDS} s"
    return done[0]


def test_a_scheduler_address_that_speaks_another_protocol_is_one_line(tmp_path):
    """An HTTP server's first bytes, read by dask as a frame length, asked for 3 EiB (a
    69-line MemoryError traceback, rc 1)."""
    with _peer(b"HTTP/1.1 400 Bad Request\r\n\r\n") as address:
        result = _batch_at(tmp_path, address)
    one_line_error(result, f"--scheduler: {address} does not speak dask's protocol (not a dask scheduler?)")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npy"]


def test_a_scheduler_address_that_stays_silent_is_one_line_after_a_bound(tmp_path, monkeypatch):
    """dask's handshake waits for ever on a peer that takes the connection and says nothing."""
    monkeypatch.setattr(on_dask, "HANDSHAKE_SECONDS", 0.5)  # the constant bounds the wait
    with _peer(None) as address:
        result = _batch_at(tmp_path, address)
    one_line_error(
        result, f"--scheduler: {address} took the connection but sent no dask handshake within 0.5 s (not a dask"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npy"]


def test_a_real_scheduler_address_passes_the_handshake(tmp_path):
    """The check lets a dask scheduler through: a batch at its address is written."""
    import distributed

    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None, silence_logs=logging.CRITICAL
    ) as cluster:
        result = _batch_at(tmp_path, cluster.scheduler_address)
    assert result.exit_code == 0, (result.output, result.exception)
    assert result.stdout == f"wrote {tmp_path / 'o.zarr'}: 1 rows\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npy", "o.zarr"]


def test_the_quiet_preload_comes_first_and_keeps_the_configured_ones():
    import dask

    quiet = on_dask.QUIET_PRELOAD
    with dask.config.set({"distributed.worker.preload": ["a.py"], "distributed.worker.preload-argv": [["--x"]]}):
        assert on_dask._quiet_preloads() == {"preload": [quiet, "a.py"], "preload_argv": [[], ["--x"]]}
    with dask.config.set({"distributed.worker.preload": "a.py", "distributed.worker.preload-argv": ["--x"]}):
        assert on_dask._quiet_preloads() == {"preload": [quiet, "a.py"], "preload_argv": ["--x"]}  # given to each


def test_a_broken_npy_is_refused_by_its_header_before_any_cluster(tmp_path, no_cluster):
    """inputs_from_npy checks the header first, as the local batch does: an empty file and
    pickled objects are the local batch's one line, before anything is mapped or sent."""
    (tmp_path / "empty.npy").write_bytes(b"")
    np.save(tmp_path / "objects.npy", np.array([[1, "a", None]], dtype=object), allow_pickle=True)
    for name in ("empty.npy", "objects.npy"):
        args = ["--inputs", str(tmp_path / name), "--out", str(tmp_path / "out.zarr")]
        result = CliRunner().invoke(main, ["batch", "example1", *args, "--scheduler", "local"])
        local = CliRunner().invoke(main, ["batch", "example1", *args])
        one_line_error(result, f"--inputs: {tmp_path / name}: ")
        assert local.exit_code == 2 and result.stderr == local.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.npy", "objects.npy"]
