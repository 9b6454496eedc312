"""The batch API and command: the compiled and NumPy paths agree with each other and with solve."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.cli.main import main
from ppsfda_fast.generated.contracts import MATCH_TOL, RESIDUAL_GOAL
from ppsfda_fast.model.mechanism import mechanism_from_dict
from tests.helpers.mechanisms import needs_compiled, random_mechanism


def _inputs(name: str, n: int, seed: int) -> tuple:
    mech = load_mechanism(name)
    return mech, mech.inputs + np.random.default_rng(seed).uniform(-1, 1, (n, 3))


def _same_roots(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal as multisets, each root to ``MATCH_TOL`` relative."""
    return all(np.min(np.abs(b - r)) <= MATCH_TOL * max(1.0, abs(r)) for r in a)


@needs_compiled
@pytest.mark.parametrize("name", ["example1", "example2"])
def test_compiled_and_numpy_agree(name):
    mech, inputs = _inputs(name, 3000, 5)
    a = solve_batch(mech, inputs, engine="compiled")
    b = solve_batch(mech, inputs, engine="numpy")
    np.testing.assert_array_equal(a.n_real, b.n_real)
    scale = np.nanmax(np.abs(b.t))
    np.testing.assert_allclose(a.t, b.t, rtol=0, atol=MATCH_TOL * scale, equal_nan=True)
    np.testing.assert_allclose(a.B, b.B, rtol=0, atol=MATCH_TOL * scale, equal_nan=True)
    for ra, rb in zip(a.roots, b.roots):
        assert _same_roots(ra, rb)
    assert np.nanmax(a.residual) < RESIDUAL_GOAL * scale


@needs_compiled
def test_compiled_on_random_mechanisms_agrees_with_numpy():
    rng = np.random.default_rng(8)
    for _ in range(30):
        data, _ = random_mechanism(rng, rng.choice(["l", "t"]), bool(rng.integers(2)))
        mech = mechanism_from_dict(data)
        inputs = mech.inputs + rng.uniform(-0.5, 0.5, (50, 3))
        a = solve_batch(mech, inputs, engine="compiled")
        b = solve_batch(mech, inputs, engine="numpy")
        np.testing.assert_array_equal(a.n_real, b.n_real)
        np.testing.assert_allclose(a.B, b.B, rtol=0, atol=MATCH_TOL * np.nanmax(np.abs(b.B)), equal_nan=True)


def test_batch_rows_equal_single_solves():
    mech, inputs = _inputs("example1", 40, 9)
    batch = solve_batch(mech, inputs)
    for row, values in enumerate(inputs):
        single = solve(mech, values)
        assert batch.n_real[row] == len(single.poses)
        np.testing.assert_allclose(batch.B[row, : len(single.poses)], [p.B for p in single.poses], atol=MATCH_TOL)
        assert np.all(np.isnan(batch.t[row, len(single.poses) :]))


@pytest.mark.parametrize("suffix", [".npy", ".csv"])
def test_batch_command_writes_the_npz(tmp_path, suffix):
    mech, inputs = _inputs("example2", 500, 3)
    path = tmp_path / f"in{suffix}"
    if suffix == ".npy":
        np.save(path, inputs)
    else:
        np.savetxt(path, inputs, delimiter=",", header="l1,l2,l3", comments="")
    out = tmp_path / "out.npz"
    result = CliRunner().invoke(main, ["batch", "example2", "--inputs", str(path), "--out", str(out)])
    assert result.exit_code == 0, result.output
    data = np.load(out)
    assert data["roots"].shape == (500, 8) and data["roots"].dtype == complex
    assert data["t"].shape == data["l"].shape == (500, 8, 3) and data["B"].shape == (500, 8, 3, 3)
    expected = solve_batch(mech, inputs)
    np.testing.assert_array_equal(data["n_real"], expected.n_real)
    np.testing.assert_allclose(data["B"], expected.B, equal_nan=True)
    np.testing.assert_allclose(data["l"][:, 0], inputs, atol=1e-12)  # l is the input when l is actuated


def test_batch_command_refuses_bad_inputs(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("l1,l2,l3\n1,2\n")
    out = tmp_path / "out.npz"
    result = CliRunner().invoke(main, ["batch", "example2", "--inputs", str(bad), "--out", str(out)])
    assert result.exit_code == 2 and result.output.startswith("error: --inputs") and result.output.count("\n") == 1
    assert not out.exists()
    np.save(tmp_path / "nan.npy", np.array([[1.0, np.nan, 2.0]]))
    result = CliRunner().invoke(main, ["batch", "example2", "--inputs", str(tmp_path / "nan.npy"), "--out", str(out)])
    assert result.exit_code == 2 and "row 0 is not finite" in result.output


def test_batch_command_refuses_non_numeric_arrays(tmp_path):
    np.save(tmp_path / "s.npy", np.array([["a", "b", "c"]]))
    out = tmp_path / "out.npz"
    result = CliRunner().invoke(main, ["batch", "example2", "--inputs", str(tmp_path / "s.npy"), "--out", str(out)])
    assert result.exit_code == 2 and "--inputs: expected real numbers" in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)


@needs_compiled
def test_the_compiled_batch_is_one_chunk_unless_progress_chunk_or_extras_are_asked(monkeypatch):
    """solve_batch's result is all in memory: on the compiled engine it is solved as one
    chunk (no merge of chunks, copied once more), with the same bytes as chunk by chunk."""
    import dataclasses

    from ppsfda_fast.api import batch

    mech, inputs = _inputs("example1", 45_000, 9)
    calls = []
    real = batch._compiled_part
    monkeypatch.setattr(batch, "_compiled_part", lambda *a, **k: calls.append(1) or real(*a, **k))
    whole = solve_batch(mech, inputs, engine="compiled")
    assert len(calls) == 1
    chunked = solve_batch(mech, inputs, engine="compiled", chunk=batch.CHUNK)
    assert len(calls) == 1 + 3  # 45000 rows in chunks of 20000 (rounded up to whole blocks)
    done = []
    solve_batch(mech, inputs, engine="compiled", progress=done.append)
    assert len(calls) == 1 + 3 + 3 and done[-1] == 45_000 and len(done) == 3
    solve_batch(mech, inputs, engine="compiled", extras="jacobian_passive")  # the extras' work arrays: by chunk
    assert len(calls) == 1 + 3 + 3 + 3
    for f in dataclasses.fields(whole):
        a, b = getattr(whole, f.name), getattr(chunked, f.name)
        if a is None or a.dtype == object:  # absent, or strings (compared as values)
            assert (a is None and b is None) or list(a) == list(b), f.name
        else:
            assert a.tobytes() == b.tobytes(), f.name


def test_extras_given_as_an_array_of_names_are_accepted():
    """``extras`` may be an array of names (``_extra_names``): the one-chunk rule must not take
    its truth value (a bare ValueError; found by review)."""
    mech, inputs = _inputs("example1", 50, 1)
    result = solve_batch(mech, inputs, extras=np.array(["rotation", "position"]))
    assert result.rotation is not None and result.position is not None
    assert solve_batch(mech, inputs, extras=np.array([], dtype=str)).rotation is None
