"""The API and kinematics findings of the adversarial run (issue 17, sections 2, 4 and 5):
a proved singular mode, read-only mechanisms, loose inputs, degenerate scales, rotations
at extreme length scales, and Ctrl-C during a long C chunk."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import Mechanism, load_mechanism, mechanism_from_arrays, solve
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.cli.main import main
from ppsfda_fast.engine import compiled
from ppsfda_fast.errors import InputError, MechanismError, PpsfdaError
from ppsfda_fast.generated.contracts import ECHO_CHARS, SIDE_RESOLUTION
from ppsfda_fast.model.kinematics import platform_frames

PPSFDA = [sys.executable, "-m", "ppsfda_fast"]
ENGINES = ["numpy", *(["compiled"] if compiled.AVAILABLE else [])]

#: axis-aligned lines with a proved singular mode (issue 17, section 4)
SINGULAR = {
    "A": [[-2, 2, 3], [-2, -1, -3], [-13, -8, -3]],
    "Z": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    "X": [[0, 1, 0], [1, 0, 0], [1, 0, 0]],
    "gamma": [0, 0, 0],
    "d": [9, 11, 14],
    "l": [2, 1, 3],
}


def _singular_mechanism() -> Mechanism:
    m = SINGULAR
    return mechanism_from_arrays(m["A"], m["Z"], m["gamma"], m["d"], angle_unit="rad", X=m["X"], inputs=m["l"])


def _toml(data: dict) -> str:
    return "".join(f"{key} = {json.dumps(value)}\n" for key, value in data.items())


def one_line_error(result, start: str) -> None:
    assert result.exit_code == 2, result.output
    assert result.stderr.count("\n") == 1 and result.stderr.startswith(f"error: {start}"), result.stderr
    assert result.stdout == ""


# --- a proved singular mode -------------------------------------------------------------------


def test_singular_mode_has_zero_sigma_min_infinite_condition_and_no_velocity() -> None:
    """The mode is proved singular: sigma_min is 0, the condition infinite, the velocity
    NaN, and a note says so; before, Solution.jacobians raised numpy's LinAlgError."""
    solution = solve(_singular_mechanism())
    assert solution.singular and solution.certified and len(solution.poses) == 1
    kin = solution.jacobians
    assert kin.sigma_min.tolist() == [0.0]
    assert kin.condition.tolist() == [np.inf]
    assert np.isnan(kin.velocity).all()
    assert np.isfinite(kin.passive).all() and np.isfinite(kin.inputs).all()
    assert any("velocity map undefined" in note for note in solution.notes)


@pytest.mark.parametrize("engine", ENGINES)
def test_singular_mode_extras_of_a_batch(engine: str) -> None:
    """solve_batch's kinematic extras at the singular row (each alone, as the issue ran
    them, and together), beside a regular row that keeps finite values."""
    mech = _singular_mechanism()
    rows = [SINGULAR["l"], [2.0, 1.0, 3.5]]
    for extras in (("velocity",), ("sigma_min",), ("velocity", "sigma_min", "condition")):
        result = solve_batch(mech, rows, engine=engine, extras=extras)
        assert result.singular.tolist()[0] and int(result.n_real[0]) == 1
        if result.sigma_min is not None:
            assert result.sigma_min[0, 0] == 0.0
        if result.velocity is not None:
            assert np.isnan(result.velocity[0]).all()
        if result.condition is not None:
            assert result.condition[0, 0] == np.inf
    regular = np.flatnonzero(~np.isnan(result.sigma_min[1]))
    assert not result.singular[1] and regular.size and (result.sigma_min[1, regular] > 0).all()
    assert np.isfinite(result.velocity[1, regular]).all()


def test_singular_mode_in_solve_json_and_table(tmp_path) -> None:
    """``solve --json``: strict JSON, velocity and condition null, sigma_min 0; the table prints."""
    path = tmp_path / "singular.toml"
    path.write_text('angle_unit = "rad"\n' + _toml(SINGULAR))
    result = CliRunner().invoke(main, ["solve", str(path), "--json"])
    assert result.exit_code == 0, result.output

    def refuse(constant: str) -> None:
        raise AssertionError(f"bare {constant} in the JSON")

    document = json.loads(result.stdout, parse_constant=refuse)
    (mode,) = document["solutions"]
    assert mode["sigma_min"] == 0.0 and mode["condition"] is None
    assert all(v is None for row in mode["velocity"] for v in row)
    table = CliRunner().invoke(main, ["solve", str(path)])
    assert table.exit_code == 0 and "Traceback" not in table.output, table.output


@pytest.mark.parametrize("suffix", [".npz", ".zarr"])
def test_singular_mode_through_the_batch_writers(tmp_path, suffix: str) -> None:
    """``batch --fields`` with the kinematic extras writes the singular row (NaN velocity)."""
    if suffix == ".zarr":
        pytest.importorskip("zarr")
    path = tmp_path / "singular.toml"
    path.write_text('angle_unit = "rad"\n' + _toml(SINGULAR))
    rows = tmp_path / "rows.npy"
    np.save(rows, np.array([SINGULAR["l"]], dtype=float))
    out = tmp_path / f"o{suffix}"
    args = ["batch", str(path), "--inputs", str(rows), "--out", str(out), "--fields", "n_real,velocity,sigma_min"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    if suffix == ".npz":
        with np.load(out) as data:
            sigma_min, velocity = data["sigma_min"], data["velocity"]
    else:
        import zarr

        store = zarr.open_group(str(out), mode="r")
        sigma_min, velocity = store["sigma_min"][:], store["velocity"][:]
    assert sigma_min[0, 0] == 0.0 and np.isnan(velocity[0]).all()


# --- rotation at extreme length scales --------------------------------------------------------


@pytest.mark.parametrize("scale", [1e-100, 1e76, 1e77])
def test_rotation_is_the_same_at_extreme_length_scales(scale: float) -> None:
    """Lengths times 1e-100 gave NaN rotations (the squares underflowed), times 1e76 a zero
    column (they overflowed; Example 1's sides are short enough to need 1e77), while B was
    right: normalised before squaring, in Python and C."""
    mech = load_mechanism("example1")
    reference = np.array([p.rotation for p in solve(mech).poses])
    scaled = mechanism_from_arrays(
        mech.A * scale, mech.Z, mech.gamma, mech.d * scale, angle_unit="rad", X=mech.X, inputs=mech.inputs * scale
    )
    rotation = np.array([p.rotation for p in solve(scaled).poses])  # the compiled engine where built
    np.testing.assert_allclose(rotation, reference, atol=1e-12)
    for engine in ENGINES:
        result = solve_batch(scaled, scaled.inputs[None], engine=engine, extras=("rotation",))
        np.testing.assert_allclose(result.rotation[0, : len(reference)], reference, atol=1e-12)
    np.testing.assert_allclose(platform_frames(result.B[0, : len(reference)])[0], reference, atol=1e-12)


# --- Mechanism: read-only, validated -----------------------------------------------------------


def test_mechanism_arrays_are_read_only() -> None:
    """``m.d[:] = [1, 1, 100]`` was solved silently after validation."""
    mech = load_mechanism("example2").with_inputs([10, 8, 10])
    explicit = _singular_mechanism()
    arrays = [getattr(m, k) for m in (mech, explicit) for k in ("A", "Z", "gamma", "d", "inputs", "X", "frames")]
    arrays += [*mech.axes(), *explicit.axes()]
    for array in arrays:
        if array is not None:
            assert not array.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        mech.d[:] = [1, 1, 100]
    w, _ = mech.axes()
    with pytest.raises(ValueError, match="read-only"):
        w[0, 0] = 5.0
    for array in arrays:  # and for good: the flag cannot be set back
        if array is not None:
            with pytest.raises(ValueError, match="WRITEABLE"):
                array.flags.writeable = True


@pytest.mark.parametrize(
    ("field", "value"),
    [("name", 5), ("name", "n" * 1000), ("length_unit", 5), ("length_unit", "m" * 1000), ("length_unit", "a\nb")],
)
def test_direct_construction_validates_name_and_unit(field: str, value: object) -> None:
    """``Mechanism(name=5)`` and a 1000-character ``length_unit`` were accepted."""
    mech = load_mechanism("example1")
    with pytest.raises(MechanismError) as info:
        Mechanism(A=mech.A, Z=mech.Z, gamma=mech.gamma, d=mech.d, **{field: value})
    message = str(info.value)
    assert message.startswith(f"{field}: ") and "\n" not in message and len(message) < ECHO_CHARS + 200


# --- loose inputs of solve_batch ----------------------------------------------------------------


@pytest.mark.parametrize("rows", [[[1, 2, 3], [1, 2]], [[1, 2, 3], [1, 2, [3]]], [[1, 2, 3], 5]])
def test_ragged_batch_inputs_are_one_ppsfda_error(rows: list) -> None:
    """Ragged rows raised numpy's ValueError, not a PpsfdaError."""
    with pytest.raises(InputError) as info:
        solve_batch(load_mechanism("example1"), rows)
    assert str(info.value).startswith("inputs: ") and "\n" not in str(info.value)


def test_extras_as_one_string_is_a_name_not_letters() -> None:
    """``extras="rotation"`` was read letter by letter (unknown field 'r'); it is one name,
    and a comma-separated string several, as ``fields`` reads them."""
    mech = load_mechanism("example1")
    one = solve_batch(mech, [[5, 5, 5]], extras="rotation")
    assert one.rotation is not None and one.velocity is None and one.position is None
    two = solve_batch(mech, [[5, 5, 5]], extras="rotation, velocity")
    assert two.rotation is not None and two.velocity is not None
    np.testing.assert_array_equal(one.rotation, solve_batch(mech, [[5, 5, 5]], extras=("rotation",)).rotation)
    for bad in ("rot", 5, [5]):
        with pytest.raises(InputError, match="^extras: "):
            solve_batch(mech, [[5, 5, 5]], extras=bad)  # type: ignore[arg-type]


# --- degenerate scales ---------------------------------------------------------------------------


def _example1_with(**changes) -> dict:
    mech = load_mechanism("example1")
    data = {"A": mech.A.tolist(), "Z": mech.Z.tolist(), "gamma": mech.gamma.tolist(), "d": mech.d.tolist()}
    return {**data, "l": mech.inputs.tolist(), **changes}


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"d": [1e-300, 1e-300, 1e-300]}, "d: "),
        ({"A": [[1e149, 2, 1], [11, 7, 1], [2, 12, 2]]}, "d: "),
        ({"l": [1e149, 5, 5]}, "l: "),
    ],
    ids=["d_1e-300", "A_1e149", "l_1e149"],
)
def test_degenerate_scale_is_refused_up_front(tmp_path, changes: dict, field: str) -> None:
    """Every row was undecided, at a fraction of a second a row, without a word: the
    smallest side below the rounding of the largest length is refused in one line, at once."""
    path = tmp_path / "m.toml"
    path.write_text('angle_unit = "rad"\n' + _toml(_example1_with(**changes)))
    started = time.perf_counter()
    one_line_error(CliRunner().invoke(main, ["solve", str(path)]), field)
    assert "no float computation resolves the platform" in CliRunner().invoke(main, ["solve", str(path)]).stderr
    assert time.perf_counter() - started < 60  # a guard, not a timing: refused before any solve


def test_degenerate_scale_of_batch_rows_is_refused_before_the_work(tmp_path) -> None:
    """Rows whose inputs dwarf the sides are refused before any row is solved (no file)."""
    rows = tmp_path / "rows.npy"
    np.save(rows, np.array([[5, 5, 5]] * 10 + [[5, 1e149, 5]], dtype=float))
    out = tmp_path / "o.npz"
    result = CliRunner().invoke(main, ["batch", "example1", "--inputs", str(rows), "--out", str(out)])
    one_line_error(result, "inputs: row 10 ")
    assert not out.exists()
    with pytest.raises(PpsfdaError, match="^inputs: row 1 "):
        solve_batch(load_mechanism("example1"), [[5, 5, 5], [1e149, 5, 5]])


def test_the_resolution_bound_is_one_ulp_and_uniform_scales_pass() -> None:
    """The bound is the contract's: a side just above one ulp of the largest length is
    accepted, just below refused; scaling every length together changes nothing."""
    mech = load_mechanism("example1")
    largest = float(np.abs(mech.A).max())
    ok = mech.d * 0 + 2 * SIDE_RESOLUTION * largest
    mechanism_from_arrays(mech.A, mech.Z, mech.gamma, ok, angle_unit="rad", X=mech.X)
    with pytest.raises(MechanismError, match="^d: "):
        mechanism_from_arrays(mech.A, mech.Z, mech.gamma, ok / 4, angle_unit="rad", X=mech.X)
    for scale in (1e-300, 1e140):
        scaled = mechanism_from_arrays(mech.A * scale, mech.Z, mech.gamma, mech.d * scale, angle_unit="rad", X=mech.X)
        assert int(solve_batch(scaled, mech.inputs[None] * scale).n_real[0]) == 4


# --- Ctrl-C during one long C chunk ---------------------------------------------------------------


@pytest.mark.skipif(not compiled.AVAILABLE, reason="the compiled extension is not built")
def test_sigint_during_one_long_chunk_ends_quickly(tmp_path) -> None:
    """With ``--chunk`` as large as the input, Ctrl-C waited for the whole chunk (35 s
    with --chunk 1000000): the C loop now sees a stop flag between blocks of rows.  The
    guard is generous (the chunk alone takes longer); the one-line message and no file left."""
    rows = tmp_path / "rows.npy"
    np.save(rows, 5 + np.random.default_rng(0).uniform(-1, 1, (3_000_000, 3)))
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    command = [*PPSFDA, "batch", "example1", "--inputs", str(rows), "--out", str(out_dir / "o.npz")]
    process = subprocess.Popen([*command, "--chunk", "3000000", "--threads", "1"], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not any(out_dir.iterdir()):  # the partial file exists
        time.sleep(0.05)
    time.sleep(2.0)  # past the checks of the 3e6 rows: in the C chunk (about 20 s in one thread)
    process.send_signal(signal.SIGINT)
    try:
        _, err = process.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        pytest.fail("SIGINT was not seen within 10 s: the chunk ran to its end")
    assert process.returncode == 128 + signal.SIGINT
    assert err == "error: interrupted by SIGINT; nothing was written\n"
    assert list(out_dir.iterdir()) == []


def test_a_track_from_the_proved_singular_mode_reports_sigma_min_zero_and_stops() -> None:
    """track passes the first step's proof of singularity to the kinematics, as solve and batch
    do (sigma_min 0 and the condition infinite, not their rounded values); a double mode is
    in no Krawczyk box alone, so no step from it is certified: the track stops, undecided."""
    from ppsfda_fast.api.track import track

    mech = _singular_mechanism()
    tr = track(mech, [SINGULAR["l"], SINGULAR["l"]])
    assert tr.sigma_min[0] == 0.0 and tr.cond[0] == np.inf
    assert tr.certified.tolist() == [False, False] and tr.lost_at == 1
    assert tr.events[1].startswith("undecided: the tracked mode of step 0 is not proved simple")
