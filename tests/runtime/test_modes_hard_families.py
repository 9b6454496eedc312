"""The hard families, against an independent exact reference (msolve), on both engines.

Every case is a mechanism; its lines ``P, u`` are the ones ppsfda builds
(:meth:`Mechanism.lines`), so an ulp in normalising ``Z`` does not count, and msolve
(a separating linear form: it does not project onto ``t2``) isolates every real
solution of the three distance equations on exactly those floats.  The solver's
real modes must be exactly the reference's: the same number, each within ``MATCH_TOL``
(the contracts') of a scale that includes the travels, each meeting the distances to
``RESIDUAL_GOAL`` of it (``tests.helpers.mechanisms.assert_reference_modes``).  The families:

- symmetric designs and inputs (several modes share one ``t2``: multiple roots);
- long rails, the travels 10 to 1000 times the platform;
- mixed scale (a base about 1e3 wide, a platform about 1e-2);
- near-parallel axes, 1e-3 to 1e-9 rad, and mirror-symmetric ones (complex pairs
  whose imaginary parts are tiny);
- near-coplanar and coplanar axes (roots at infinity);
- the same with ``actuated = "t"``;
- folds approached from 1e-3 to 1e-12.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from ppsfda_fast import load_mechanism
from ppsfda_fast.engine.modes import parallel_axes
from ppsfda_fast.generated.contracts import DEGENERATE_COPLANAR
from ppsfda_fast.model.mechanism import Mechanism
from tests.helpers.mechanisms import ENGINES, assert_reference_modes, needs_msolve, solve_modes

pytestmark = needs_msolve

EXAMPLES = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
PAPER = load_mechanism("example2")


def _require(ok: bool) -> None:
    assert ok, "degenerate platform"


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def around_pose(A, Z, gamma, inputs, passive, actuated: str = "l", accept=assume) -> Mechanism:
    """A design whose sides are those of the pose at ``passive``: that pose is a real mode
    (``accept`` rejects a degenerate platform: hypothesis's ``assume``, or ``assert``)."""
    mech = Mechanism(
        A=np.asarray(A, float),
        Z=np.array([unit(z) for z in Z]),
        gamma=np.asarray(gamma, float),
        d=np.ones(3),
        inputs=np.asarray(inputs, float),
        actuated=actuated,
    )
    P, u = mech.lines()
    B = P + np.asarray(passive, float)[:, None] * u
    d = np.linalg.norm(B - np.roll(B, -1, axis=0), axis=1)
    accept(d.min() > 1e-3 * d.max() and all(d[k] < d[(k + 1) % 3] + d[(k + 2) % 3] - 1e-9 * d.max() for k in range(3)))
    return replace(mech, d=d)


#: data as an engineer types it (9 decimals): no subnormal noise, whose exact rationals have
#: thousands of bits (the exact path refuses octics beyond certify.MAX_BITS as undecided)
unit_floats = st.floats(-1, 1, allow_nan=False).map(lambda x: round(x, 9))
vectors = st.tuples(unit_floats, unit_floats, unit_floats).filter(lambda v: np.linalg.norm(v) > 0.2)


def _spread(z) -> bool:
    """Three axes at least 1e-2 rad apart in every pair (the near-parallel families are separate)."""
    u = np.array([unit(v) for v in z])
    return bool(np.min(np.linalg.norm(np.cross(u, np.roll(u, -1, axis=0)), axis=1)) > 1e-2)


axes = st.tuples(vectors, vectors, vectors).filter(_spread)
angles = st.floats(-np.pi, np.pi, allow_nan=False).map(lambda x: round(x, 9))
small = st.floats(-10, 10, allow_nan=False).map(lambda x: round(x, 9))


# --- symmetric designs and inputs ---------------------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("v", [0.0, 1.0, 2.5, 10.0, 17.5, 30.0, 100.0])
def test_symmetric_inputs_of_example2(engine, v):
    """Example 2 at l = (v, v, v): ``t2`` carries fourfold roots (8 modes at l = 10)."""
    n = assert_reference_modes(PAPER.with_inputs([v, v, v]), engine)
    if v == 10.0:
        assert n == 8


@pytest.mark.parametrize("engine", ENGINES)
def test_nearly_symmetric_inputs_are_not_called_singular(engine):
    mech = PAPER.with_inputs([10, 10.000001, 10])
    assert assert_reference_modes(mech, engine) == 8
    assert not solve_modes(mech, engine)[2].singular[0]


@pytest.mark.parametrize("engine", ENGINES)
@EXAMPLES
@given(
    g=angles,
    side=st.floats(1, 20).map(lambda x: round(x, 9)),
    v=st.floats(0, 30).map(lambda x: round(x, 9)),
    actuated=st.sampled_from("lt"),
)
def test_symmetric_designs(engine, g, side, v, actuated):
    mech = Mechanism(
        A=PAPER.A,
        Z=PAPER.Z,
        X=PAPER.X,
        gamma=np.full(3, g),
        d=np.full(3, side),
        inputs=np.full(3, v),
        actuated=actuated,
    )
    assert_reference_modes(mech, engine)


# --- long rails -----------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
def test_long_rails_reproducer(engine):
    mech = Mechanism(
        A=-10 * np.eye(3), Z=np.eye(3), gamma=np.radians([0, 10, 20]), d=np.array([1, 1.2, 1.4]), inputs=np.full(3, 0.5)
    )
    assert assert_reference_modes(mech, engine) == 8


@pytest.mark.parametrize("engine", ENGINES)
@EXAMPLES
@given(
    z=axes,
    a=st.tuples(small, small, small),
    gamma=st.tuples(angles, angles, angles),
    inputs=st.tuples(small, small, small),
    passive=st.tuples(small, small, small),
    decades=st.floats(1, 3),
    actuated=st.sampled_from("lt"),
)
def test_long_rails(engine, z, a, gamma, inputs, passive, decades, actuated):
    """The lines' points 10 to 1000 platform sizes away along their axes."""
    base = around_pose(np.array([a, a[::-1], a[1:] + a[:1]]), z, gamma, inputs, passive, actuated)
    _, u = base.lines()
    rail = 10**decades * base.d.max()
    moved = base.A - rail * u  # back along the passive axis (the lines' directions)
    assert_reference_modes(replace(base, A=moved), engine)


# --- mixed scale ----------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
@EXAMPLES
@given(
    z=axes,
    gamma=st.tuples(angles, angles, angles),
    inputs=st.tuples(small, small, small),
    travel=st.tuples(small, small, small),
    offsets=st.tuples(vectors, vectors, vectors),
    centre=vectors,
)
def test_mixed_scale(engine, z, gamma, inputs, travel, offsets, centre):
    """A base about 1e3 wide, a platform about 1e-2: lines through B_i = c + 1e-2 r_i."""
    w, zi = Mechanism(
        A=np.zeros((3, 3)), Z=np.array([unit(v) for v in z]), gamma=np.asarray(gamma, float), d=np.ones(3)
    ).axes()
    B = 1e3 * np.asarray(centre) + 1e-2 * np.asarray(offsets)
    A = B - 1e2 * np.asarray(travel)[:, None] * zi - 1e2 * np.asarray(inputs)[:, None] * w
    mech = around_pose(A, z, gamma, 1e2 * np.asarray(inputs), 1e2 * np.asarray(travel))
    assert_reference_modes(mech, engine)


# --- near-parallel axes ---------------------------------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("angle", [1e-3, 1e-5, 1e-7, 1e-9])
def test_near_parallel_reproducer(engine, angle):
    mech = Mechanism(
        A=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float),
        Z=np.array([[0, 0, 1], unit([angle, 0, 1]), unit([0, angle, 1])]),
        gamma=np.radians([0, 90, 180]),
        d=np.array([1.0, 1.1, 1.2]),
        inputs=np.array([0.1, 0.2, 0.3]),
    )
    assert assert_reference_modes(mech, engine) == 4


@pytest.mark.parametrize("engine", ENGINES)
@EXAMPLES
@given(
    tilt=st.tuples(vectors, vectors, vectors),
    exponent=st.floats(3, 9),
    a=st.tuples(small, small, small),
    gamma=st.tuples(angles, angles, angles),
    inputs=st.tuples(small, small, small),
    passive=st.tuples(small, small, small),
    actuated=st.sampled_from("lt"),
)
def test_near_parallel_axes(engine, tilt, exponent, a, gamma, inputs, passive, actuated):
    """All three axes within 1e-3 ... 1e-9 rad of one direction, built around a pose (not
    parallel to rounding, as equal tilts make them: those rows are undecided by design,
    tests/runtime/test_exact_path_findings.py)."""
    Z = np.array([unit(np.array([0, 0, 1.0]) + 10**-exponent * np.asarray(t)) for t in tilt])
    mech = around_pose(np.array([a, a[::-1], a[1:] + a[:1]]), Z, gamma, inputs, passive, actuated)
    assume(not parallel_axes(mech.lines()[1][None])[0])
    assert_reference_modes(mech, engine)


@pytest.mark.parametrize("engine", ENGINES)
@EXAMPLES
@given(
    exponent=st.floats(3, 9),
    half=st.floats(0.5, 3).map(lambda x: round(x, 9)),
    lift=st.floats(-2, 2).map(lambda x: round(x, 9)),
    sides=st.tuples(st.floats(0.5, 5).map(lambda x: round(x, 9)), st.floats(0.5, 5).map(lambda x: round(x, 9))),
    inputs=st.tuples(st.floats(-2, 2).map(lambda x: round(x, 9)), st.floats(-2, 2).map(lambda x: round(x, 9))),
)
def test_mirror_symmetric_near_parallel(engine, exponent, half, lift, sides, inputs):
    """Axes mirrored in x = 0 and nearly parallel: complex pairs with tiny imaginary parts,
    which must not be reported as real."""
    e = 10**-exponent
    Z = np.array([[0, 0, 1.0], unit([e, 0, 1]), unit([-e, 0, 1])])
    A = np.array([[0, lift, 0], [half, 0, 0], [-half, 0, 0]])
    d13, d2 = sides[0] + half / 2, sides[1] + 2 * half
    assume(d2 < 2 * d13)  # a triangle (a Mechanism refuses other sides)
    mech = Mechanism(
        A=A,
        Z=Z,
        gamma=np.array([0.0, np.pi / 2, np.pi / 2]),
        d=np.array([d13, d2, d13]),
        inputs=np.array([inputs[0], inputs[1], inputs[1]]),
    )
    assert_reference_modes(mech, engine)


# --- near-coplanar and coplanar axes ---------------------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
@EXAMPLES
@given(
    phi=st.tuples(angles, angles, angles),
    exponent=st.one_of(st.just(None), st.floats(3, 12)),
    a=st.tuples(small, small, small),
    gamma=st.tuples(angles, angles, angles),
    inputs=st.tuples(small, small, small),
    passive=st.tuples(small, small, small),
    actuated=st.sampled_from("lt"),
)
def test_coplanar_and_near_coplanar_axes(engine, phi, exponent, a, gamma, inputs, passive, actuated):
    """Axes in the plane z = 0 (exactly coplanar: roots at infinity), or lifted by 1e-3 ... 1e-12."""
    lift = 0.0 if exponent is None else 10**-exponent
    Z = np.array([unit([np.cos(p), np.sin(p), lift * (k - 1)]) for k, p in enumerate(phi)])
    assume(min(abs(np.sin(phi[i] - phi[j])) for i, j in ((0, 1), (1, 2), (2, 0))) > 1e-2)
    mech = around_pose(np.array([a, a[::-1], a[1:] + a[:1]]), Z, gamma, inputs, passive, actuated)
    assert_reference_modes(mech, engine)
    if exponent is None and actuated == "l":  # directions exactly coplanar in floats
        modes = solve_modes(mech, engine)[2]
        assert modes.degenerate[0] == DEGENERATE_COPLANAR and modes.at_infinity[0] >= 1
        assert np.sum(~np.isfinite(modes.roots[0])) == modes.at_infinity[0]


# --- folds ----------------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("exponent", [3, 6, 9, 11.25, 11.5, 11.75, 12])
@pytest.mark.parametrize("side", [-1, 1])
def test_fold_approached(engine, exponent, side):
    """gamma = 0, l = (3, 4, 6), d = (4, 7, 7) is a double mode (|B1 B2| is the distance of
    lines 1 and 2); d1 = 4 + side 10^-exponent approaches it from either side.  Near
    10^-11.5 below it the two modes are a complex pair decided on the direct path, whose
    imaginary parts a fixed tolerance of 1e-6 would call real (a planted bug did)."""
    mech = Mechanism(
        A=PAPER.A,
        Z=PAPER.Z,
        X=PAPER.X,
        gamma=np.zeros(3),
        d=np.array([4 + side * 10.0**-exponent, 7, 7]),
        inputs=np.array([3.0, 4, 6]),
    )
    assert assert_reference_modes(mech, engine) == (2 if side > 0 else 0)


@pytest.mark.parametrize("engine", ENGINES)
def test_fold_itself_is_one_singular_mode(engine):
    mech = Mechanism(
        A=PAPER.A, Z=PAPER.Z, X=PAPER.X, gamma=np.zeros(3), d=np.array([4.0, 7, 7]), inputs=np.array([3.0, 4, 6])
    )
    assert assert_reference_modes(mech, engine) == 1
    modes = solve_modes(mech, engine)[2]
    assert modes.singular[0] and modes.certified[0]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize(
    "tilt, inputs",
    [
        (((0, 0, 1), (0.5, 1, 0), (0.5, -1, 0)), (3.0, 1.0, 0.0)),
        (((0.5, 1, 0), (0.5, 1, 0), (1, 0, 0)), (1.0, 3.0, 0.0)),
    ],
)
def test_near_parallel_rows_of_the_exact_path_are_exact(engine, tilt, inputs):
    """Found by hypothesis (10^-6.5 rad, t actuated; the second with two axes exactly
    parallel): the exact path proved the right modes, then a Newton step on the user's
    lines moved them by 6e-9 along the ill-conditioned direction, or a 64-bit enclosure
    left them 5e-11 off; now they are the zeros rounded to floats."""
    a = (0.0, 1.0, 0.0)
    Z = np.array([unit(np.array([0, 0, 1.0]) + 10**-6.5 * np.asarray(t)) for t in tilt])
    mech = around_pose(
        np.array([a, a[::-1], a[1:] + a[:1]]), Z, (0.0, 0.0, 0.0), inputs, (0.0, 0.0, 0.0), "t", accept=_require
    )
    assert assert_reference_modes(mech, engine) == 4
