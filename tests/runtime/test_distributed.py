"""Batches on dask (api/distributed.py, ``ppsfda batch --scheduler``): on a LocalCluster of
two single-threaded worker processes, 10^5 Example 1 rows give the bytes of a local
``solve_batch``; a bad row is one line and leaves nothing behind; the runtime imports
without dask, and says what to install."""

from __future__ import annotations

import logging
import subprocess
import sys
import time

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism
from ppsfda_fast.api import output
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.cli.main import main
from ppsfda_fast.errors import InputError
from tests.helpers.batches import assert_holds, example1_rows

ROWS = 100_000


@pytest.fixture(scope="module")
def example1():
    return example1_rows(ROWS, 21)


@pytest.fixture(scope="module")
def reference(example1):
    return solve_batch(*example1)


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    pytest.importorskip("dask.array")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.CRITICAL
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def test_solve_dask_is_solve_batch(client, example1, reference):
    import dask.array as da

    from ppsfda_fast.api.distributed import solve_dask

    mech, inputs = example1
    # blocks that are not the batch chunk, and columns cut in two (rechunked to 3)
    arrays = solve_dask(mech, da.from_array(inputs, chunks=(15_000, 2)))
    assert arrays["B"].chunks[0] == (15_000,) * 6 + (10_000,)
    assert_holds(client.compute(arrays, sync=True), reference)
    # each block solved once, whatever the number of fields
    graph = dict(da.concatenate([arrays["t"], arrays["l"]], axis=0).__dask_graph__())
    assert sum(str(key).startswith("_solve_block") for key in graph) == 7


def test_solve_dask_fields(client, example1):
    from ppsfda_fast.api.distributed import solve_dask

    mech, inputs = example1
    arrays = solve_dask(mech, inputs[:20_000], fields="residual,n_real", threads=2)
    assert_holds(client.compute(arrays, sync=True), solve_batch(mech, inputs[:20_000]), ("n_real", "residual"))


def test_write_zarr_dask_is_write_zarr(tmp_path, client, example1, reference):
    pytest.importorskip("zarr")
    from ppsfda_fast.api.distributed import write_zarr_dask

    mech, inputs = example1
    assert write_zarr_dask(mech, inputs, tmp_path / "d.zarr", client, chunk=25_000) == ROWS
    output.write_zarr(mech, inputs, tmp_path / "l.zarr", chunk=25_000)
    assert_holds(output.read_output(tmp_path / "d.zarr"), reference)
    for name in output.DEFAULT_FIELDS:  # the same store: the same chunk files, byte for byte
        chunks = sorted(
            p.relative_to(tmp_path / "d.zarr") for p in (tmp_path / "d.zarr" / name).rglob("*") if p.is_file()
        )
        assert chunks == sorted(
            p.relative_to(tmp_path / "l.zarr") for p in (tmp_path / "l.zarr" / name).rglob("*") if p.is_file()
        )
        for chunk in chunks:
            assert (tmp_path / "d.zarr" / chunk).read_bytes() == (tmp_path / "l.zarr" / chunk).read_bytes(), chunk


def test_a_bad_row_is_refused_by_the_client_and_leaves_nothing(tmp_path, client, example1):
    """The client reads every block before the cluster sees one (a worker checks its block
    again: tests/runtime/test_adversarial_dask.py)."""
    pytest.importorskip("zarr")
    from ppsfda_fast.api.distributed import inputs_from_npy, write_zarr_dask

    mech, inputs = example1
    bad = inputs.copy()
    bad[77_777, 2] = np.inf
    np.save(tmp_path / "bad.npy", bad)
    with pytest.raises(InputError, match=r"^--inputs: row 77777 is not finite"):
        write_zarr_dask(mech, inputs_from_npy(tmp_path / "bad.npy", 10_000), tmp_path / "x.zarr", client, chunk=10_000)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.npy"]


def test_an_interrupt_leaves_nothing(tmp_path, monkeypatch, client, example1):
    pytest.importorskip("zarr")
    from ppsfda_fast.api.distributed import write_zarr_dask

    mech, inputs = example1

    def interrupted(futures):
        futures[0].result()  # the first block is written, the others are queued or running
        raise KeyboardInterrupt

    monkeypatch.setattr(client, "gather", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_zarr_dask(mech, inputs, tmp_path / "x.zarr", client, chunk=10_000)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    time.sleep(1.0)  # a block still running would have written by now
    assert list(tmp_path.iterdir()) == []


def test_batch_command_on_a_local_cluster(tmp_path, example1, reference):
    pytest.importorskip("distributed")
    pytest.importorskip("zarr")
    _, inputs = example1
    np.save(tmp_path / "in.npy", inputs)
    out = tmp_path / "out.zarr"
    result = CliRunner().invoke(
        main, ["batch", "example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(out), "--scheduler", "local"]
    )
    assert result.exit_code == 0, result.output
    assert result.output == f"wrote {out}: {ROWS} rows\n"
    assert_holds(output.read_output(out), reference)
    result = CliRunner().invoke(
        main,
        ["batch", "example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(tmp_path / "x.npz"), "--scheduler", "local"],
    )  # fmt: skip
    assert result.exit_code == 2 and result.output == (
        "error: --scheduler: the workers write a Zarr store; give --out NAME.zarr\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npy", "out.zarr"]


#: without dask, distributed and zarr: every module of the runtime imports, and
#: ``--scheduler`` says what to install, in one line
WITHOUT_DASK = """
import sys
for name in ("dask", "dask.array", "distributed", "zarr"):
    sys.modules[name] = None
import importlib, pkgutil, ppsfda_fast
for info in pkgutil.walk_packages(ppsfda_fast.__path__, "ppsfda_fast."):
    if not info.name.endswith("__main__"):
        importlib.import_module(info.name)
assert "ppsfda_fast.api.distributed" in sys.modules and "ppsfda_fast.api.output" in sys.modules
assert not {"dask", "distributed", "zarr"} & {m for m, v in sys.modules.items() if v is not None}
from ppsfda_fast.cli.main import main
sys.argv = ["ppsfda", "batch", "example1", "--inputs", "in.npy", "--out", "x.zarr", "--scheduler", "local"]
main()
"""


def test_without_dask(tmp_path):
    np.save(tmp_path / "in.npy", load_mechanism("example1").inputs[None, :])
    done = subprocess.run([sys.executable, "-c", WITHOUT_DASK], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert done.stderr == (
        "error: --scheduler: running on dask needs dask and distributed: pip install 'ppsfda[dask]'\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npy"]
