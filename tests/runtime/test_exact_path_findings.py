"""The exact path's findings of issue 17 (section 5), and the hard families they opened:

- two folds over one exact rational root (``t2 = 2``, fourfold) were reported undecided
  by every interface: now each real solution over an exact rational root is proved
  exactly (the branches as surds, the equations and the Jacobian's determinant decided
  in ``Q(sqrt(D1), sqrt(D3))``);
- a near-parallel design translated far away (1e9, 1e12) was undecided at once on
  Mahler's a-priori root separation bound: the bound is gone, the roots are isolated
  with bounded work (Arb's ``acb_poly.roots`` up to the ladder's precision);
- axes parallel to rounding were refused as "infinitely many solutions" and their batch
  rows read ``n_real = 0`` as if decided: the message says what is true and the rows are
  undecided on both engines;
- the exact path's work is capped (the precision ladder, ``MAX_BITS``): a row it cannot
  resolve within the cap is undecided with a note.

The families (integer folds, a multiple root of distinct modes, far frames, extreme units)
are checked against msolve (``tests.helpers.msolve_reference``, an independent exact
reference) and, where the answer is known in closed form, against it.
"""

from __future__ import annotations

import json
from dataclasses import replace

import flint
import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.cli.main import main
from ppsfda_fast.engine import certify
from ppsfda_fast.engine.surds import Surd, quadratic_roots
from ppsfda_fast.errors import DegenerateError
from ppsfda_fast.generated.contracts import DEGENERATE_PARALLEL, PRECISIONS, SEPARATION_BITS
from ppsfda_fast.model.mechanism import Mechanism
from tests.helpers.mechanisms import ENGINES, assert_reference_modes, needs_msolve, solve_modes

AXES = {"Z": np.eye(3), "X": np.array([[0, 1, 0], [1, 0, 0], [1, 0, 0]], float), "gamma": np.zeros(3)}


def axis_aligned(A, d, l) -> Mechanism:
    """Lines along x, y and z (limb 1 along x, 2 along y, 3 along z), integer data."""
    return Mechanism(A=np.asarray(A, float), d=np.asarray(d, float), inputs=np.asarray(l, float), **AXES)


#: the issue's row: two real modes, both singular, over the one fourfold root t2 = 2
TWO_FOLDS = axis_aligned([[3, -3, -2], [-2, 2, -2], [10, -4, 11]], [5, 17, 14], [3, 4, 1])
TWO_FOLDS_MODES = np.array([[2.0, 2, -1], [2, 2, -25]])
TWO_FOLDS_TOML = """A = [[3, -3, -2], [-2, 2, -2], [10, -4, 11]]
Z = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
X = [[0, 1, 0], [1, 0, 0], [1, 0, 0]]
gamma = [0, 0, 0]
d = [5, 17, 14]
l = [3, 4, 1]
"""

#: integer folds found by a search (lines 1 and 2 coplanar, a pose with integer travels and
#: integer sides): each row leaves floating point, and every real mode over a rational root
#: is singular or not as its Jacobian says; (A, d, l, real modes by msolve)
INTEGER_FOLDS = [
    ([[-1, -11, 8], [-10, -9, 8], [-3, -5, 7]], [5, 5, 6], [0, 4, 1], 1),
    ([[-6, 9, -8], [-7, 1, -8], [2, 10, -8]], [13, 13, 10], [1, 5, 1], 6),
    ([[9, 5, 0], [2, 9, 0], [7, 6, 3]], [6, 10, 8], [1, 1, 2], 6),
    ([[-2, 5, 8], [9, 10, 8], [2, -2, 7]], [18, 15, 15], [5, 2, 0], 1),
    ([[-10, 8, 4], [2, 4, 4], [-4, 10, -5]], [16, 17, 17], [2, 3, 1], 6),
    ([[-3, -8, -8], [-10, -11, -8], [3, -8, -8]], [5, 13, 12], [0, 2, 1], 2),
    ([[-6, -4, 3], [-5, 9, 3], [-6, 6, -8]], [16, 17, 17], [2, 4, 5], 6),
    ([[8, 6, 6], [1, -3, 6], [-8, -4, 3]], [15, 7, 20], [2, 2, 4], 1),
]

#: mirror-symmetric lines (1 and 3 along z at x = +-3, 2 along y): the modes (+-4, +-12, -+4)
#: come in pairs sharing t2 = +-12, double roots of distinct, regular modes
MIRROR = Mechanism(
    A=np.array([[3, 0, 0], [0, 0, 0], [-3, 0, 0]], float),
    Z=np.array([[0, 0, 1], [0, 1, 0], [0, 0, 1]], float),
    X=np.array([[1, 0, 0], [1, 0, 0], [1, 0, 0]], float),
    gamma=np.zeros(3),
    d=np.array([13.0, 13, 10]),
    inputs=np.zeros(3),
)
MIRROR_MODES = np.array([[4.0, -12, -4], [-4, -12, 4], [4, 12, -4], [-4, 12, 4]])


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def near_parallel(angle: float, shift: float = 0.0) -> Mechanism:
    """The near-parallel reproducer of the hard families (axes ``angle`` rad apart), its
    frame translated by ``shift`` along (1, 1, 1)."""
    return Mechanism(
        A=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float) + shift,
        Z=np.array([[0, 0, 1], unit([angle, 0, 1]), unit([0, angle, 1])]),
        gamma=np.radians([0, 90, 180]),
        d=np.array([1.0, 1.1, 1.2]),
        inputs=np.array([0.1, 0.2, 0.3]),
    )


def same_modes(got: np.ndarray, expected: np.ndarray) -> bool:
    """The same set of modes (rows), in any order, exactly."""
    return sorted(map(tuple, got.tolist())) == sorted(map(tuple, expected.tolist()))


def run(*args: str) -> str:
    result = CliRunner().invoke(main, list(args))
    assert result.exit_code == 0, result.output
    return result.output


# --- two folds over one exact rational root ---------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
def test_two_folds_over_one_rational_root_are_proved(engine):
    modes = solve_modes(TWO_FOLDS, engine)[2]
    assert not modes.undecided[0] and modes.certified[0] and modes.singular[0]
    assert same_modes(modes.passive[0, modes.real[0]], TWO_FOLDS_MODES)
    assert np.sum(modes.roots[0] == 2) == 4  # the fourfold root, every copy


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
def test_two_folds_are_msolves(engine):
    assert assert_reference_modes(TWO_FOLDS, engine) == 2


@pytest.mark.parametrize("certified_by_request", [False, True])
def test_two_folds_through_solve(certified_by_request):
    solution = solve(TWO_FOLDS, certify=certified_by_request)
    assert solution.certified and solution.singular and not solution.undecided
    assert same_modes(np.array([p.t for p in solution.poses]), TWO_FOLDS_MODES)
    assert not any("undecided" in n for n in solution.notes)


@pytest.mark.parametrize("engine", ENGINES)
def test_two_folds_through_solve_batch(engine):
    result = solve_batch(TWO_FOLDS, np.repeat(TWO_FOLDS.inputs[None], 3, axis=0), engine=engine)
    assert result.n_real.tolist() == [2, 2, 2]
    assert result.certified.all() and result.singular.all() and not result.undecided.any()
    assert all(same_modes(result.t[k, :2], TWO_FOLDS_MODES) for k in range(3))


def test_two_folds_through_the_command_line(tmp_path):
    path = tmp_path / "folds.toml"
    path.write_text(TWO_FOLDS_TOML)
    assert ": 2 real assembly mode(s)" in run("solve", str(path)).splitlines()[0]
    doc = json.loads(run("solve", str(path), "--json"))
    assert doc["certified"] is True and doc["singular"] is True
    assert same_modes(np.array([s["t"] for s in doc["solutions"]]), TWO_FOLDS_MODES)
    rows = tmp_path / "rows.csv"
    rows.write_text("l1,l2,l3\n3,4,1\n3,4,1\n")
    out = tmp_path / "modes.npz"
    run("batch", str(path), "--inputs", str(rows), "--out", str(out))
    with np.load(out) as data:
        assert data["n_real"].tolist() == [2, 2]
        assert data["certified"].all() and data["singular"].all() and not data["undecided"].any()


def test_distinct_modes_sharing_a_rational_root_are_regular():
    """Two regular modes over each double root t2 = +-12: exact fibres call a mode singular by
    its Jacobian, not by the root's multiplicity."""
    P, u = MIRROR.lines()
    res = certify.certify_problem(P, u, MIRROR.d)
    assert res.certified and not res.singular
    assert same_modes(res.passive, MIRROR_MODES)


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
def test_mirror_pairs_are_msolves(engine):
    assert assert_reference_modes(MIRROR, engine) == 4
    modes = solve_modes(MIRROR, engine)[2]
    assert not modes.singular[0]


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("A, d, l, count", INTEGER_FOLDS)
def test_integer_folds(engine, A, d, l, count):
    mech = axis_aligned(A, d, l)
    assert assert_reference_modes(mech, engine) == count
    modes = solve_modes(mech, engine)[2]
    assert modes.certified[0] and modes.singular[0]


def test_surd_signs_are_exact():
    """Sums of square roots whose value is 0, or within 1e-8 of a rational, are decided
    exactly (a float or a ball would not tell)."""
    r2 = Surd((0, 1, 0, 0), flint.fmpq(2), flint.fmpq(3))  # sqrt 2
    r3 = Surd((0, 0, 1, 0), flint.fmpq(2), flint.fmpq(3))  # sqrt 3
    assert (r2 * r3 - Surd((0, 0, 0, 1), flint.fmpq(2), flint.fmpq(3))).is_zero()  # sqrt 6
    assert (r2 * r2 - 2).is_zero() and (r3 * r3 * r3 - 3 * r3).is_zero()
    assert not (r2 + r3).is_zero() and (r2 - r3).sign() == -1
    # sqrt 2 + sqrt 3 = 3.14626436994...
    assert (r2 + r3 - flint.fmpq(314626436, 10**8)).sign() == 1
    assert (r2 + r3 - flint.fmpq(314626437, 10**8)).sign() == -1
    assert (flint.fmpq(314626437, 10**8) - r2 - r3).sign() == 1
    # 5 - 2 sqrt 6 = (sqrt 3 - sqrt 2)^2: zero in the tower, with opposite signs inside
    assert ((r3 - r2) ** 2 - (5 - 2 * r2 * r3)).is_zero()
    assert quadratic_roots(flint.fmpq(1), flint.fmpq(0), flint.fmpq(-4))[1] == 0  # rational roots
    assert quadratic_roots(flint.fmpq(1), flint.fmpq(0), flint.fmpq(1))[0] == []  # no real root


# --- far frames -----------------------------------------------------------------------------


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("shift", [0.0, 1e6, 1e9, 1e12])
@pytest.mark.parametrize("angle", [1e-12, 1e-14])
def test_near_parallel_design_in_a_far_frame(engine, shift, angle):
    """The frame translated by 1e9 or 1e12 left the row undecided: Mahler's a-priori bound on
    the exact octic's root separation (which grows with the roots) refused it at once."""
    mech = near_parallel(angle, shift)
    assert assert_reference_modes(mech, engine) == 4
    assert solve_modes(mech, engine)[2].certified[0]


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("seed", [1, 3])
@pytest.mark.parametrize("shift", [1e6, 1e9, 1e12])
def test_near_parallel_poses_in_far_frames(engine, seed, shift):
    """Designs built around a pose, axes 1e-14 rad apart, l actuated, in far frames: the
    floats' problem changes with the frame (its lines are rounded there), msolve solves each."""
    rng = np.random.default_rng(seed)
    tilt, a = rng.normal(size=(3, 3)), rng.uniform(-3, 3, 3)
    Z = np.array([unit(np.array([0, 0, 1.0]) + 1e-14 * t) for t in tilt])
    base = Mechanism(A=np.array([a, a[::-1], np.roll(a, -1)]), Z=Z, gamma=rng.uniform(-3, 3, 3), d=np.ones(3))
    base = replace(base, inputs=rng.uniform(-3, 3, 3))
    P, u = base.lines()
    B = P + rng.uniform(-3, 3, 3)[:, None] * u
    mech = replace(base, A=base.A + shift, d=np.linalg.norm(B - np.roll(B, -1, axis=0), axis=1))
    assert assert_reference_modes(mech, engine) >= 2


@pytest.mark.parametrize("engine", ENGINES)
def test_exactly_translated_frames_give_the_same_modes(engine):
    """Dyadic data translated by powers of two are the same problem in every frame: the
    same modes to the bit (axes 2^-44 and 2^-45 rad apart, travels near 3e13)."""
    modes = []
    for shift in (0.0, 2.0**20, 2.0**30, 2.0**40):
        mech = Mechanism(
            A=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float) + shift,
            Z=np.array([[0, 0, 1.0], [2.0**-44, 0, 1.0], [0, 2.0**-45, 1.0]]),
            X=np.array([[1, 0, 0], [1, 0, 0], [1, 0, 0]], float),
            gamma=np.zeros(3),
            d=np.array([1.0, 1.25, 1.5]),
            inputs=np.array([0.125, 0.25, 0.375]),
        )
        found = solve_modes(mech, engine)[2]
        assert found.certified[0] and found.n_real[0] == 4
        modes.append(found.passive[0, found.real[0]])
    assert all(np.array_equal(m, modes[0]) for m in modes)


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("shift", [2.0**30, 2.0**40, 1e12])
def test_folds_in_a_far_frame(engine, shift):
    """The two folds, the frame translated (exactly by a power of two, or rounded at 1e12)."""
    mech = replace(TWO_FOLDS, A=TWO_FOLDS.A + shift)
    assert assert_reference_modes(mech, engine) == 2
    assert solve_modes(mech, engine)[2].singular[0]


# --- extreme units --------------------------------------------------------------------------


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("factor", [2.0**-300, 2.0**300, 1e-100, 1e-30])
def test_folds_in_extreme_units(engine, factor):
    """Every length times ``factor``: exactly (powers of two) or rounded; the two folds stay."""
    mech = replace(TWO_FOLDS, A=TWO_FOLDS.A * factor, d=TWO_FOLDS.d * factor, inputs=TWO_FOLDS.inputs * factor)
    assert assert_reference_modes(mech, engine) == 2
    modes = solve_modes(mech, engine)[2]
    assert modes.certified[0] and modes.singular[0]


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("factor", [1e-100, 1e100])
def test_near_parallel_design_in_extreme_units(engine, factor):
    base = near_parallel(1e-12)
    mech = replace(base, A=base.A * factor, d=base.d * factor, inputs=base.inputs * factor)
    assert assert_reference_modes(mech, engine) == 4


# --- axes parallel to rounding ---------------------------------------------------------------


@pytest.mark.parametrize("angle", [2e-16, 4e-16, 8e-16])
def test_axes_parallel_to_rounding_are_refused_for_what_they_are(angle):
    """Not "infinitely many solutions": these floats' lines have 4 isolated real modes, at
    travels near 1e15, which doubles cannot compute."""
    with pytest.raises(DegenerateError) as caught:
        solve(near_parallel(angle))
    message = str(caught.value)
    assert "parallel to rounding" in message and "not computable in doubles" in message
    assert "\n" not in message


@pytest.mark.parametrize("engine", ENGINES)
def test_rows_with_axes_parallel_to_rounding_are_undecided(engine):
    mech = near_parallel(4e-16)
    result = solve_batch(mech, np.repeat(mech.inputs[None], 2, axis=0), engine=engine)
    assert result.n_real.tolist() == [0, 0]
    assert result.undecided.all() and not result.certified.any()
    assert (result.degenerate == DEGENERATE_PARALLEL).all()


def test_batch_file_marks_rows_with_axes_parallel_to_rounding_undecided(tmp_path):
    path = tmp_path / "parallel.toml"
    path.write_text(
        "angle_unit = 'rad'\nA = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n"
        "Z = [[0, 0, 1], [4e-16, 0, 1], [0, 4e-16, 1]]\ngamma = [0, 1.5707963267948966, 3.141592653589793]\n"
        "d = [1.0, 1.1, 1.2]\nl = [0.1, 0.2, 0.3]\n"
    )
    rows = tmp_path / "rows.csv"
    rows.write_text("l1,l2,l3\n0.1,0.2,0.3\n")
    out = tmp_path / "modes.npz"
    run("batch", str(path), "--inputs", str(rows), "--out", str(out))
    with np.load(out) as data:
        assert data["n_real"].tolist() == [0] and data["undecided"].tolist() == [True]


# --- the exact path's work is capped ------------------------------------------------------------


def test_roots_closer_than_the_cap_leave_the_row_undecided_with_a_note(monkeypatch):
    """Two modes whose t2 are about 1e-300 apart (the paper base, l2 = 1e-300): the roots are not isolated at
    the ladder's last precision; the row is undecided, said in a note, and no isolation was
    asked beyond the cap (the work is bounded: Arb's complex_roots would raise its own precision
    without a bound)."""
    paper = load_mechanism("example2")
    mech = replace(paper, gamma=np.zeros(3), d=np.array([4.0, 7, 7]), inputs=np.array([3.0, 1e-300, 6]))
    asked = []
    isolate = certify._isolate

    def recorded(factor, bits, separated):
        asked.append(flint.ctx.prec)
        return isolate(factor, bits, separated)

    monkeypatch.setattr(certify, "_isolate", recorded)
    P, u = mech.lines()
    res = certify.certify_problem(P, u, mech.d)
    assert not res.certified and len(res.passive) == 0
    assert res.notes and f"{PRECISIONS[-1]} bits" in res.notes[0] and "may be missing" in res.notes[0]
    assert asked and max(asked) == PRECISIONS[-1] and len(asked) <= len(PRECISIONS)


def test_isolation_stops_at_the_working_precision():
    """A root pair 2^-3000 apart, beyond what Mahler's bound lets complex_roots take on, is
    not isolated at the ladder's last precision: None at once, not a longer search; the same
    factor with the pair 2^-40 apart is isolated, its two real roots exactly real."""
    x = flint.fmpz_poly([0, 1])
    saved = flint.ctx.prec
    try:
        flint.ctx.prec = PRECISIONS[-1]
        for exponent, isolated in ((3000, False), (40, True)):
            gap = flint.fmpz(2) ** exponent
            poly = (gap * x - gap) * (gap * x - gap - 1) * (x * x + 1)
            assert certify._separation_bits(poly) > SEPARATION_BITS or isolated
            found = certify._isolate(poly, 2 * exponent + 2, separated=False)
            assert (found is not None) is isolated
    finally:
        flint.ctx.prec = saved
    assert found is not None and [real for _, real in found].count(True) == 2
