"""Property tests: random mechanisms built around known real poses, and the rows they found.

Each example draws a design (base points, axes, angles, default or explicit
frames, either actuated joint, a length scale from 1e-3 to 1e3, or the paper
base), its inputs and the passive joints of a pose; the sides of that pose are
the design's ``d``.  So the pose is a real assembly mode, and ``solve`` must
report it (within ``MISS_TOL`` of the scale); and the number of real modes, on both
engines, must be the number of real solutions that msolve (an independent exact
reference, ``tests.helpers.msolve_reference``) finds on the same lines, whatever
their multiplicity or clustering.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.engine import cga_path
from ppsfda_fast.engine.equations import distance_equations
from ppsfda_fast.engine.modes import problem_scale
from ppsfda_fast.generated.contracts import MISS_TOL, RESIDUAL_TOL
from ppsfda_fast.model.mechanism import Mechanism, mechanism_from_dict
from tests.helpers.mechanisms import ENGINES, finder, needs_msolve
from tests.helpers.msolve_reference import MSOLVE, real_solution_count
from tests.helpers.tolerances import HANG_SECONDS, MIN_JACOBIAN, MIN_SIDE, MIN_VOLUME

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True, database=None)


coordinate = st.floats(-10.0, 10.0, allow_nan=False)
triple = st.lists(coordinate, min_size=3, max_size=3)
direction = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=3, max_size=3)
angle_deg = st.floats(-180.0, 180.0, allow_nan=False)


def perpendicular(z: np.ndarray, psi: float) -> np.ndarray:
    """The unit vector at angle ``psi`` in the plane perpendicular to the unit ``z``."""
    e = np.cross(z, np.eye(3)[np.argmin(np.abs(z))])
    e /= np.linalg.norm(e)
    return np.cos(psi) * e + np.sin(psi) * np.cross(z, e)


def pose_problem(data: dict, passive: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lines ``P, u`` of ``data`` (a mechanism file's keys, without ``d``) and the sides
    ``d`` of its pose with passive joints ``passive``: ``B_i = P_i + passive_i u_i``."""
    P, u = mechanism_from_dict({**data, "d": [1.0, 1.0, 1.0]}).lines()
    B = P + passive[:, None] * u
    return P, u, np.linalg.norm(B - np.roll(B, -1, axis=0), axis=1)


def around_pose(data: dict, passive: np.ndarray) -> Mechanism:
    """The mechanism of ``data`` with the sides of the pose ``passive``."""
    return mechanism_from_dict({**data, "d": pose_problem(data, passive)[2].tolist()})


PAPER_BASE = {
    "A": np.zeros((3, 3)).tolist(),
    "Z": np.eye(3).tolist(),
    "X": np.roll(np.eye(3), 1, axis=1).tolist(),
    "actuated": "l",
}


@st.composite
def known_pose_mechanisms(draw: st.DrawFn) -> tuple[Mechanism, np.ndarray]:
    """A mechanism (through the loader) and the passive joints of one of its real poses."""
    scale = 10.0 ** draw(st.integers(-3, 3))
    unit = draw(st.sampled_from(["deg", "rad"]))
    gamma = np.array(draw(st.lists(angle_deg, min_size=3, max_size=3)))
    data: dict = {"angle_unit": unit, "gamma": (gamma if unit == "deg" else np.radians(gamma)).tolist()}
    if draw(st.integers(0, 7)) == 0:  # the paper base, one draw in eight
        data.update(PAPER_BASE)
    else:
        Z = np.array([draw(direction) for _ in range(3)])
        norms = np.linalg.norm(Z, axis=1)
        assume(norms.min() > 0.1)
        data.update(
            A=(scale * np.array([draw(triple) for _ in range(3)])).tolist(),
            Z=Z.tolist(),
            actuated=draw(st.sampled_from(["l", "t"])),
        )
        if draw(st.booleans()):
            psi = draw(st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3))
            data["X"] = [perpendicular(z / n, p).tolist() for z, n, p in zip(Z, norms, psi)]
    data[data["actuated"]] = (scale * np.array(draw(triple))).tolist()
    passive = scale * np.array(draw(triple))
    P, u, d = pose_problem(data, passive)
    with np.errstate(all="ignore"):
        assume(abs(np.linalg.det(u)) > MIN_VOLUME)
        assume(d.min() > MIN_SIDE * problem_scale(P[None], d[None])[0])
        _, jacobian = distance_equations(P, u, d, passive)
        assume(abs(np.linalg.det(jacobian)) > MIN_JACOBIAN * np.prod(2 * d))
    return mechanism_from_dict({**data, "d": d.tolist()}), passive


def scale_of(mech: Mechanism) -> float:
    """The mechanism's length scale (the solver's, :func:`ppsfda_fast.engine.modes.problem_scale`)."""
    P, _ = mech.lines()
    return float(problem_scale(P[None], mech.d[None])[0])


@SETTINGS
@given(known_pose_mechanisms())
def test_known_pose_is_reported(case: tuple[Mechanism, np.ndarray]) -> None:
    mech, passive = case
    solution = solve(mech)
    scale = scale_of(mech)
    reported = np.array([p.l if mech.actuated == "t" else p.t for p in solution.poses]).reshape(-1, 3)
    assert reported.size, f"no mode reported; the known pose has passive joints {passive}"
    assert np.min(np.max(np.abs(reported - passive), axis=1)) <= MISS_TOL * scale, (reported, passive)
    assert all(p.residual <= RESIDUAL_TOL * scale for p in solution.poses)


def modes_of(mech: Mechanism, engine: str):
    """``find_modes`` of ``mech`` by ``engine``, the octic ``solve`` would choose."""
    P, u = mech.lines()
    return finder(engine)(P[None], u[None], mech.d[None], cga_path.uses_cga(mech, "auto"))


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(known_pose_mechanisms())
def test_real_modes_match_the_reference_count(engine: str, case: tuple[Mechanism, np.ndarray]) -> None:
    """No excuse: multiple roots, clusters and singular rows are counted too."""
    mech, _ = case
    P, u = mech.lines()
    assert modes_of(mech, engine).n_real[0] == real_solution_count(P, u, mech.d)


def test_paper_base_with_sin_gamma1_zero() -> None:
    """The CGA octic has the content ``s1^4 s3^8`` divided out: at ``sin gamma_1 = 0`` it stays
    valid (a false mode and a missed one when the CGA back substitution served there)."""
    passive = np.array([0.5, -0.7, 1.2])
    mech = around_pose({**PAPER_BASE, "gamma": [0, 30, 50], "l": [2.0, 3.0, 1.5]}, passive)
    solution = solve(mech)
    assert all(p.residual <= RESIDUAL_TOL * scale_of(mech) for p in solution.poses)
    assert any(np.max(np.abs(p.t - passive)) <= MISS_TOL * scale_of(mech) for p in solution.poses)


def test_tiny_input_does_not_hang() -> None:
    """Inputs whose exact rationals have 1000-bit denominators (1e-300 beside 1), certified:
    root isolation took minutes before the problems were preconditioned."""
    command = [
        sys.executable,
        "-c",
        "from ppsfda_fast.cli.main import main; main()",
        "solve",
        "example2",
        "--l",
        "0",
        "1e-300",
        "0",
        "--certify",
    ]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=HANG_SECONDS, check=False)
    except subprocess.TimeoutExpired:
        pytest.fail(f"no answer in {HANG_SECONDS} s")
    assert done.returncode == 0, done.stderr
    assert "8 real assembly mode(s)" in done.stdout


def test_mode_with_a_double_branch_is_reported() -> None:
    """At t2 = +-3, t1 is a double root of f1 (side 1 perpendicular to line 1): rounding in
    t2 made its discriminant negative and the mode was dropped (7 of 8 modes by the NumPy
    path, 6 by the compiled one, before the fix)."""
    mech = around_pose({**PAPER_BASE, "gamma": [0, 0, 0], "l": [0.0, 1.0, 1.0]}, np.array([0.0, 3.0, 1.5]))
    P, u = mech.lines()
    if MSOLVE is not None:
        assert real_solution_count(P, u, mech.d) == 8  # t2 = +-3 are among them
    assert len(solve(mech).poses) == 8
    for engine in ENGINES:
        assert modes_of(mech, engine).n_real[0] == 8


def test_close_doubtful_modes_are_both_kept() -> None:
    """A row found by the sweep (its exact lines and sides): two real roots 1e-4 of the
    scale apart; resolving the doubt, Newton carried the best branch of one to the other's
    pose, so both gave one pose (3 modes of 4, not singular, before the fix)."""
    P = np.array(
        [
            [95.20545995381137, -70.20694061830073, 257.1789671728347],
            [-123.93406765198719, -226.43370423057274, -40.7667431834427],
            [82.10390621845062, 70.93550279285424, -292.61375216996976],
        ]
    )
    u = np.array(
        [
            [-0.08657912674898244, 0.458617221217894, 0.8844061845180421],
            [0.1983271236211511, -0.4743892975678148, -0.8576835934010141],
            [0.06103297697011778, -0.289444672238312, 0.9552469614895517],
        ]
    )
    d = np.array([486.50572490461406, 687.8630864189652, 967.718232811708])
    if MSOLVE is not None:
        assert real_solution_count(P, u, d) == 4
    for engine in ENGINES:
        modes = finder(engine)(P[None], u[None], d[None])
        assert modes.n_real[0] == 4 and not modes.singular[0]


def test_uncertified_double_root_keeps_both_modes() -> None:
    passive = np.array([0.0, 30.0, -10.0])
    mech = around_pose({**PAPER_BASE, "gamma": [0, 0, 0], "l": [0.0, 1e-307, 5.0]}, passive)
    solution = solve(mech)
    assert any(np.max(np.abs(p.t - passive)) <= MISS_TOL * scale_of(mech) for p in solution.poses)
    assert len(solution.poses) == 8


@pytest.mark.parametrize("factor", [1e-50, 1e38])
def test_example1_survives_scale(factor: float) -> None:
    mech = load_mechanism("example1")
    scaled = replace(mech, A=mech.A * factor, d=mech.d * factor, inputs=mech.inputs * factor)
    assert len(solve(scaled).poses) == len(solve(mech).poses) == 4


def test_cluster_of_close_roots_is_in_doubt() -> None:
    degree = np.pi / 180
    data = {
        **PAPER_BASE,
        "angle_unit": "rad",
        "gamma": [-0.5 * degree, 0.25 * degree, 0.0],
        "l": [-0.25, 0.001953125, 0.0],
    }
    mech = around_pose(data, np.array([0.5, -0.09375, 0.0]))
    P, u = mech.lines()
    if MSOLVE is not None:
        assert real_solution_count(P, u, mech.d) == 2
    assert len(solve(mech).poses) == 2


def test_tiny_lengths_and_double_roots_keep_every_mode() -> None:
    """l3 = 1e-300 beside lengths of 1, four double roots (mirrored poses sharing t2): 4 of
    the 8 modes were reported, without a note, while the exact octic was too large to certify."""
    passive = np.array([-1.0, 0.0, 1.0])
    mech = around_pose({**PAPER_BASE, "gamma": [1, 0, 1], "l": [0.5, 0.0, 1e-300]}, passive)
    solution = solve(mech)
    assert any(np.max(np.abs(p.t - passive)) <= MISS_TOL * scale_of(mech) for p in solution.poses)
    assert len(solution.poses) == 8


def test_distinct_modes_sharing_t2_are_both_kept() -> None:
    """Row 91973 of ``ppsfda sweep --seed 1``, as its exact lines and sides."""
    P = np.array(
        [
            [-0.019551072847635787, -0.0028497598016281583, -0.010072351741148134],
            [0.0098577156986182, 0.028799083650504473, 0.012056864562577659],
            [0.008611024845316425, 0.03380088320212702, 0.010688729726675587],
        ]
    )
    u = np.array(
        [
            [0.5881773635635149, -0.7803947561935919, -0.21220606376118667],
            [0.3062518509257418, -0.05072360292147916, -0.9505981905680345],
            [0.6915015622738655, -0.6559485299629253, -0.302584063381204],
        ]
    )
    d = np.array([0.050879523778700565, 0.014833153964015008, 0.047776644477479924])
    passive = np.array([-0.01778234153702843, -0.01346080200233918, -0.0013618985287558462])
    if MSOLVE is not None:
        assert real_solution_count(P, u, d) == 4
    for engine in ENGINES:
        modes = finder(engine)(P[None], u[None], d[None])
        reported = modes.passive[0][modes.real[0]]
        assert np.min(np.max(np.abs(reported - passive), axis=1)) <= MISS_TOL * problem_scale(P[None], d[None])[0]
        assert modes.n_real[0] == 4 and not modes.singular[0]


def test_lines_through_the_origin_keep_their_modes() -> None:
    """The paper base with l = (0, 0, 0): the octic's roots are fourfold (+-t2); before the
    preconditioning and the verified zeros, 'no real assembly mode' was reported."""
    passive = np.array([1.0, 0.125, 1.0])
    mech = around_pose({**PAPER_BASE, "gamma": [45, 45, 45], "l": [0.0, 0.0, 0.0]}, passive)
    solution = solve(mech)
    assert any(np.max(np.abs(p.t - passive)) <= MISS_TOL * scale_of(mech) for p in solution.poses)
    assert len(solution.poses) == 8
