"""``write_behind``: a batch's chunks are written in a second thread while the next is solved
(``ppsfda batch`` to ``.npz``); in order, reported once written, and never after it returns."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.api.output import read_output, write_behind, write_npz
from ppsfda_fast.model.mechanism import load_mechanism


def chunks(n: int, log: list[str], fail_at: int | None = None, solved: threading.Event | None = None):
    for k in range(n):
        if k == fail_at:
            raise KeyboardInterrupt  # as a Ctrl-C in the solve of chunk k
        log.append(f"solved {k}")
        if k == 1 and solved is not None:
            solved.set()
        yield slice(10 * k, 10 * k + 10), k


def test_chunks_are_written_in_order_beside_the_next_solve_and_reported_once_written() -> None:
    log: list[str] = []
    main, solved_1 = threading.get_ident(), threading.Event()

    def write(k: int) -> None:
        assert threading.get_ident() != main
        if k == 0:  # chunk 1 is solved while chunk 0 is being written (a sequential loop would wait here)
            log.append(f"overlapped {solved_1.wait(timeout=10)}")
        log.append(f"written {k}")

    write_behind(chunks(4, log, solved=solved_1), write, lambda rows: log.append(f"progress {rows}"))
    assert "overlapped True" in log
    assert [e for e in log if e.startswith("written")] == [f"written {k}" for k in range(4)]
    for k in range(4):  # each chunk's rows are reported after its write, never before
        assert log.index(f"written {k}") < log.index(f"progress {10 * k + 10}")


def test_a_write_error_is_raised_and_no_later_chunk_is_written() -> None:
    log: list[str] = []

    def write(k: int) -> None:
        if k == 1:
            raise OSError(28, "No space left on device")
        log.append(f"written {k}")

    with pytest.raises(OSError, match="No space left"):
        write_behind(chunks(5, log), write)
    assert "written 2" not in log and "written 3" not in log


def test_an_interrupt_in_the_solve_waits_for_the_write_under_way() -> None:
    log: list[str] = []
    busy = threading.Event()

    def write(k: int) -> None:
        busy.set()
        time.sleep(0.1)
        log.append(f"written {k}")

    with pytest.raises(KeyboardInterrupt):
        write_behind(chunks(3, log, fail_at=2), write)
    # returned only after the write of chunk 1 ended: nothing writes into the file the caller discards
    assert log[-1] == "written 1" and busy.is_set()


def test_the_npz_is_the_batch_byte_for_byte_across_chunks(tmp_path) -> None:
    mech = load_mechanism("example1")
    x = mech.inputs + np.random.default_rng(5).uniform(-1.0, 1.0, (3000, 3))
    done: list[int] = []
    write_npz(mech, x, tmp_path / "out.npz", chunk=512, progress=done.append)
    whole = solve_batch(mech, x)
    got = read_output(tmp_path / "out.npz")
    for name in ("roots", "n_real", "t", "l", "B", "residual"):
        np.testing.assert_array_equal(got[name], getattr(whole, name))
    assert done == sorted(done) and done[-1] == 3000
