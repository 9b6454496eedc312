"""The batch writers (api/output.py) and ``ppsfda batch``'s outputs: the same values
whatever the threads, the chunk and the format; the fields asked for and no other; a
refusal is one line with exit code 2; a failed write leaves nothing behind."""

from __future__ import annotations

import importlib
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.api import output
from ppsfda_fast.api.batch import EXTRA_FIELDS, chunk_rows, solve_batch
from ppsfda_fast.cli.main import main
from ppsfda_fast.engine import compiled
from ppsfda_fast.errors import InputError
from ppsfda_fast.generated.contracts import METHOD_UNIVERSAL, SCHEMA_VERSION
from tests.helpers.batches import assert_holds, assert_same_result, example1_rows

needs_compiled = pytest.mark.skipif(not compiled.AVAILABLE, reason="the C extension is not built")


def importable(name: str) -> bool:
    try:
        importlib.import_module(name)
    except ImportError:
        return False
    return True


needs_zarr = pytest.mark.skipif(not importable("zarr"), reason="zarr (the [zarr] extra) is missing")

ROWS = 10_000


@pytest.fixture(scope="module")
def example1():
    return example1_rows(ROWS, 11)


@pytest.fixture(scope="module")
def reference(example1):
    mech, inputs = example1
    return solve_batch(mech, inputs)


def run(*args: str):
    return CliRunner().invoke(main, ["batch", *args])


def one_line_refusal(result, start: str) -> None:
    assert result.exit_code == 2, result.output
    assert result.output.startswith(f"error: {start}") and result.output.count("\n") == 1, result.output


# --- the same values whatever the threads and the chunk -----------------------------------------


@needs_compiled
def test_threads_and_chunk_do_not_change_a_bit(example1):
    mech, inputs = example1
    one = solve_batch(mech, inputs, engine="compiled", threads=1)
    assert_same_result(one, solve_batch(mech, inputs, engine="compiled", threads=2))
    assert_same_result(one, solve_batch(mech, inputs, engine="compiled", threads=1, chunk=777))
    assert_same_result(one, solve_batch(mech, inputs, engine="compiled", threads=2, chunk=777))
    extras = solve_batch(mech, inputs[:2000], engine="compiled", threads=1, extras=EXTRA_FIELDS)
    assert_same_result(
        extras, solve_batch(mech, inputs[:2000], engine="compiled", threads=2, chunk=777, extras=EXTRA_FIELDS)
    )


def test_extra_fields_are_written_and_equal_solve(tmp_path, example1):
    """``--fields`` with the extras writes the platform frames and the kinematics of every
    real mode, equal to a single solve's, and the per-row certified, singular and method."""
    mech, inputs = example1
    out = tmp_path / "out.npz"
    names = "n_real,certified,singular,method,rotation,position,velocity,sigma_min,condition"
    np.save(tmp_path / "in.npy", inputs[:50])
    result = run("example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(out), "--fields", names)
    assert result.exit_code == 0, result.output
    data = output.read_output(out)
    assert sorted(data) == sorted(names.split(","))
    for row in (0, 17, 49):
        solution = solve(mech, inputs[row])
        k = len(solution.poses)
        assert data["n_real"][row] == k and not data["certified"][row] and not data["singular"][row]
        assert data["method"][row] == METHOD_UNIVERSAL
        np.testing.assert_allclose(data["rotation"][row, :k], [p.rotation for p in solution.poses], atol=1e-12)
        np.testing.assert_allclose(data["position"][row, :k], [p.position for p in solution.poses], atol=1e-12)
        np.testing.assert_allclose(data["velocity"][row, :k], solution.jacobians.velocity, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(data["sigma_min"][row, :k], solution.jacobians.sigma_min, rtol=1e-9)
        assert np.isnan(data["sigma_min"][row, k:]).all() and np.isnan(data["rotation"][row, k:]).all()


# --- .npz ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("compress", [False, True])
def test_npz_holds_exactly_solve_batch(tmp_path, example1, reference, compress):
    mech, inputs = example1
    out = tmp_path / "out.npz"
    done = []
    output.write_npz(mech, inputs, out, chunk=3000, progress=done.append, compress=compress)
    step = chunk_rows(3000)  # 3072 on the compiled engine: whole blocks of BLOCK_ROWS
    assert done == [*range(step, ROWS, step), ROWS]
    with zipfile.ZipFile(out) as archive:
        assert archive.testzip() is None  # every CRC right
        kinds = {info.compress_type for info in archive.infolist()}
        assert kinds == {zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED}
        assert [info.filename for info in archive.infolist()] == [f"{n}.npy" for n in output.DEFAULT_FIELDS]
    assert_holds(output.read_output(out), reference)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.npz"]


@needs_compiled
def test_stored_npz_is_the_same_bytes_whatever_threads_and_chunk(tmp_path, example1):
    mech, inputs = example1
    output.write_npz(mech, inputs, tmp_path / "a.npz", engine="compiled", threads=1)
    output.write_npz(mech, inputs, tmp_path / "b.npz", engine="compiled", threads=2, chunk=777)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()


def test_npz_through_the_command_line(tmp_path, example1, reference):
    _, inputs = example1
    np.save(tmp_path / "in.npy", inputs)
    out = tmp_path / "out.npz"
    result = run(
        "example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(out), "--threads", "1", "--chunk", "4096"
    )
    assert result.exit_code == 0, result.output
    assert_holds(output.read_output(out), reference)
    result = run(
        "example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(out), "--fields", "n_real, B", "--compress"
    )
    assert result.exit_code == 0, result.output
    assert_holds(output.read_output(out), reference, ("n_real", "B"))


# --- Zarr ----------------------------------------------------------------------------------------


@needs_zarr
def test_zarr_holds_exactly_solve_batch(tmp_path, example1, reference):
    import zarr

    mech, inputs = example1
    out = tmp_path / "out.zarr"
    output.write_zarr(mech, inputs, out, chunk=4000)
    assert_holds(output.read_output(out), reference)
    group = zarr.open_group(str(out), mode="r")
    assert dict(group.attrs) == {
        "ppsfda_schema": SCHEMA_VERSION, "method_codes": {"universal": 0, "cga": 1}, "mechanism": "example1",
        "actuation": "l", "method": "auto", "octic": "universal", "fields": list(output.DEFAULT_FIELDS), "rows": ROWS,
        "chunk": 4000,
    }  # fmt: skip
    assert group["B"].chunks == (4000, 8, 3, 3) and group["roots"].chunks == (4000, 8)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.zarr"]


@needs_zarr
def test_zarr_fields_through_the_command_line(tmp_path, example1, reference):
    _, inputs = example1
    np.savetxt(tmp_path / "in.csv", inputs, delimiter=",", header="l1,l2,l3", comments="")
    out = tmp_path / "out.zarr"
    result = run("example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(out), "--fields", "degenerate,roots")
    assert result.exit_code == 0, result.output
    assert_holds(output.read_output(out), reference, ("roots", "degenerate"))
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["degenerate", "roots"]
    # written again: the old store is replaced by the new one, nothing else is left
    result = run("example1", "--inputs", str(tmp_path / "in.csv"), "--out", str(out), "--fields", "t")
    assert result.exit_code == 0, result.output
    assert_holds(output.read_output(out), reference, ("t",))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv", "out.zarr"]


# --- refusals ------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".npz", ".zarr"])
def test_bad_fields_and_bad_suffixes_are_one_line(tmp_path, example1, suffix):
    np.save(tmp_path / "in.npy", example1[1][:10])
    out = tmp_path / f"out{suffix}"
    for bad in ("B,bogus", "", " , "):
        result = run("example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(out), "--fields", bad)
        one_line_refusal(result, "--fields")
        assert "roots, n_real, t, l, B, residual, degenerate" in result.output
    for name in (tmp_path / "out.h5", tmp_path / "out.npy", tmp_path / "out", "s3://bucket/out.zarr"):
        result = run("example1", "--inputs", str(tmp_path / "in.npy"), "--out", str(name))
        one_line_refusal(result, "--out")
        assert ("is a URL" if str(name).startswith("s3") else "must end in .npz or .zarr") in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npy"]


def test_the_api_refuses_the_same_way(tmp_path, example1):
    mech, inputs = example1
    with pytest.raises(InputError, match="^--fields: unknown field 'x'; choose from roots, n_real"):
        output.write_npz(mech, inputs, tmp_path / "a.npz", fields=["t", "x"])
    with pytest.raises(InputError, match="^--out: .* must end in .npz or .zarr"):
        output.write_batch(mech, inputs, tmp_path / "a.txt")
    with pytest.raises(InputError, match="^--out: .*does not exist"):
        output.write_npz(mech, inputs, tmp_path / "missing" / "a.npz")


@needs_zarr
def test_a_directory_that_is_not_a_store_is_not_replaced(tmp_path, example1):
    mech, inputs = example1
    (tmp_path / "plain.zarr").mkdir()
    (tmp_path / "plain.zarr" / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="is not a Zarr store; it is not replaced"):
        output.write_zarr(mech, inputs, tmp_path / "plain.zarr")
    assert (tmp_path / "plain.zarr" / "notes.txt").read_text() == "mine"


# --- a failed write leaves nothing behind ---------------------------------------------------------


def _failing_after_one_chunk(error):
    real = output.iter_batch

    def iter_batch(*args, **kwargs):
        for k, item in enumerate(real(*args, **kwargs)):
            if k == 1:
                raise error
            yield item

    return iter_batch


@pytest.mark.parametrize("error", [RuntimeError("solver failed"), KeyboardInterrupt()])
@pytest.mark.parametrize("target", ["out.npz", "deflated.npz", pytest.param("out.zarr", marks=needs_zarr)])
def test_a_failed_write_leaves_nothing(tmp_path, monkeypatch, example1, error, target):
    mech, inputs = example1
    out = tmp_path / target
    monkeypatch.setattr(output, "iter_batch", _failing_after_one_chunk(error))
    with pytest.raises(type(error)):
        output.write_batch(mech, inputs, out, chunk=2000, compress=target == "deflated.npz")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_keeps_the_old_output(tmp_path, monkeypatch, example1):
    mech, inputs = example1
    out = tmp_path / "out.npz"
    output.write_npz(mech, inputs[:5], out)
    before = out.read_bytes()
    monkeypatch.setattr(output, "iter_batch", _failing_after_one_chunk(RuntimeError("solver failed")))
    with pytest.raises(RuntimeError):
        output.write_npz(mech, inputs, out, chunk=2000)
    assert out.read_bytes() == before and list(tmp_path.iterdir()) == [out]


# --- without zarr -----------------------------------------------------------------------------------


def test_zarr_output_without_zarr_is_one_line(tmp_path):
    np.save(tmp_path / "in.npy", load_mechanism("example1").inputs[None, :])
    code = (
        "import sys\n"
        "sys.modules['zarr'] = None\n"
        "from ppsfda_fast.cli.main import main\n"
        "sys.argv = ['ppsfda', 'batch', 'example1', '--inputs', 'in.npy', '--out', 'x.zarr']\n"
        "main()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == "error: --out: writing .zarr needs the zarr package: pip install 'ppsfda[zarr]'\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.npy"]
