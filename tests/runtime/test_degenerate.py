"""Degenerate machines and inputs: each detected and named."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.cli.main import main
from ppsfda_fast.engine.invariants import invariants
from ppsfda_fast.errors import DegenerateError
from ppsfda_fast.generated import cga_octic as cga_generated
from ppsfda_fast.generated import universal_octic as universal_generated
from ppsfda_fast.generated.contracts import MATCH_TOL, RESIDUAL_TOL, SIDES
from ppsfda_fast.model.mechanism import Mechanism
from tests.helpers.mechanisms import ENGINES, assert_reference_modes, needs_msolve, paper_base
from tests.helpers.tolerances import DOUBLE_ROOT_TOL

PAPER = load_mechanism("example2")


def test_coplanar_directions_put_roots_at_infinity():
    """a8 = 16 det(Gram(u1, u2, u3))^2: coplanar directions lose roots to infinity, the rest is solved."""
    Z = np.array([[1.0, 0, 0], [0, 1.0, 0], [np.sqrt(0.5), np.sqrt(0.5), 0]])
    A = np.array([[0.0, 0, 0], [0.0, 0, 3], [0.0, 5, 1]])
    mech = Mechanism(A=A, Z=Z, gamma=np.array([0.3, 1.1, -0.4]), d=np.array([6.0, 7.0, 8.0]), inputs=np.ones(3))
    solution = solve(mech)
    assert any("coplanar" in n and "infinity" in n for n in solution.notes)
    assert np.sum(~np.isfinite(solution.roots)) >= 1
    assert all(p.residual < RESIDUAL_TOL for p in solution.poses)
    out = CliRunner().invoke(main, ["solve", "example1"])  # a regular machine has no such note
    assert "infinity" not in out.output


def test_parallel_axes_are_refused_by_name(tmp_path):
    Z = np.array([[0.0, 0, 1], [0.0, 0, 1], [0.0, 0, -1]])
    mech = Mechanism(
        A=np.array([[0.0, 0, 0], [5.0, 0, 0], [0, 5.0, 0]]),
        Z=Z,
        gamma=np.zeros(3),
        d=np.array([5.0, 7.0, 5.0]),
        inputs=np.ones(3),
    )
    with pytest.raises(DegenerateError, match="all three axes are parallel"):
        solve(mech)
    path = tmp_path / "parallel.toml"
    path.write_text(
        "A = [[0, 0, 0], [5, 0, 0], [0, 5, 0]]\nZ = [[0, 0, 1], [0, 0, 1], [0, 0, -1]]\n"
        "gamma = [0, 0, 0]\nd = [5, 7, 5]\nl = [1, 1, 1]\n"
    )
    result = CliRunner().invoke(main, ["solve", str(path)])
    assert result.exit_code == 2
    assert result.output.count("\n") == 1 and "all three axes are parallel" in result.output


def test_singular_configuration_is_named():
    """gamma = 0, l = (3, 4, 6), d = (4, 7, 7): the only real pose B1 = (0, 3, 0), B2 = (0, 3, 4),
    B3 = (6, 0, 2) sits where |B1 B2| is the distance of lines 1 and 2, a double root of the octic."""
    solution = solve(paper_base([0, 0, 0], [4, 7, 7], [3, 4, 6]))
    assert solution.singular and solution.certified
    assert any("singular configuration" in n for n in solution.notes)
    assert len(solution.poses) == 1
    np.testing.assert_allclose(solution.poses[0].B, [[0, 3, 0], [0, 3, 4], [6, 0, 2]], atol=DOUBLE_ROOT_TOL)


def test_no_real_mode_is_an_empty_list_and_a_message():
    result = CliRunner().invoke(main, ["solve", "example2", "--l", "1", "50", "100"])
    assert result.exit_code == 0
    assert "0 real assembly mode(s)" in result.output and "no real assembly mode at these inputs" in result.output
    assert solve(PAPER, [1, 50, 100]).poses == []


def test_gamma3_zero_keeps_our_octic_monic_where_the_papers_vanishes():
    """The paper's normalisation a8 = -s3^4 vanishes at gamma_3 = 0 (all its a_k carry s3^4);
    ours divides that content out, so no root goes to infinity, and the CGA octic serves
    there (its back substitution is by the conics, which do not divide by s3).

    Checked against a different elimination: the universal octic of the same lines, whose
    leading coefficient is 16 det(Gram(u1, u2, u3))^2 (computed here from the axes), divided
    by it, is the CGA octic, coefficient by coefficient; so the CGA octic's a8 is 1 there."""
    mech = paper_base([0.8, 0.8, 0.0], [8, 10, 10], [10, 8, 10])
    P, u = mech.lines()
    ours = np.asarray(cga_generated.coefficients(*mech.d, *np.cos(mech.gamma), *np.sin(mech.gamma), *mech.inputs))
    universal = np.asarray(universal_generated.coefficients(*invariants(P, u, mech.d)))
    gram = 16 * np.linalg.det(u @ u.T) ** 2
    assert universal[8] == pytest.approx(gram, rel=MATCH_TOL)
    np.testing.assert_allclose(ours, universal / gram, rtol=0, atol=MATCH_TOL * np.max(np.abs(universal / gram)))
    solution = solve(mech)
    assert np.all(np.isfinite(solution.roots))
    assert solution.method == "cga"
    exact = solve(mech, certify=True)
    assert exact.certified and len(exact.poses) == len(solution.poses) >= 2
    np.testing.assert_allclose([p.t for p in solution.poses], [p.t for p in exact.poses], atol=MATCH_TOL)


#: sin(gamma_1) = 0 on the paper base: every coefficient of Eq. 35 vanishes, so the sign of
#: k3 cannot be chosen there; msolve finds 6 real solutions (when this test was written)
GAMMA1_ZERO = dict(gamma=[0.0, np.pi / 4, np.pi / 4], d=[8, 10, 10], l=[6, 2, 4])
GAMMA1_ZERO_MODES = 6


def _gamma1_zero_poses(door: str) -> np.ndarray:
    """The poses ``B`` (k, 3, 3) that ``solve`` or ``solve_batch`` report at sin(gamma_1) = 0."""
    mech = paper_base(**GAMMA1_ZERO)
    if door == "solve":
        return np.array([p.B for p in solve(mech).poses]).reshape(-1, 3, 3)
    result = solve_batch(mech, mech.inputs[None])
    return result.B[0, : result.n_real[0]]


@pytest.mark.parametrize("door", ["solve", "batch"])
def test_gamma1_zero_poses_meet_the_inverse_kinematics(door):
    """Every pose reported at sin(gamma_1) = 0, checked here from its B alone: B_i lies on
    line i (the inputs give the lines), the three sides are d, and the poses are distinct;
    and the default method (the CGA octic) gives the poses of the universal one."""
    mech = paper_base(**GAMMA1_ZERO)
    P, u = mech.lines()
    B = _gamma1_zero_poses(door)
    assert len(B) == GAMMA1_ZERO_MODES
    scale = max(np.abs(B).max(), mech.d.max())
    for pose in B:
        t = np.einsum("ij,ij->i", pose - P, u)  # the travel of each B_i along its line
        np.testing.assert_allclose(P + t[:, None] * u, pose, rtol=0, atol=RESIDUAL_TOL * scale)
        sides = [np.linalg.norm(pose[i] - pose[j]) for i, j in SIDES]
        np.testing.assert_allclose(sides, mech.d, rtol=0, atol=RESIDUAL_TOL * scale)
    gaps = [np.abs(B[i] - B[j]).max() for i in range(len(B)) for j in range(i)]
    assert min(gaps) > 1e-3 * scale
    universal = [p.B for p in solve(mech, method="universal").poses]
    assert len(universal) == len(B)
    for pose in B:
        assert min(np.abs(pose - q).max() for q in universal) <= MATCH_TOL * scale


@needs_msolve
@pytest.mark.parametrize("engine", ENGINES)
def test_gamma1_zero_modes_are_msolves(engine):
    """The modes at sin(gamma_1) = 0 are msolve's real solutions of the three distance
    equations on the same lines (an exact reference sharing no code with either octic)."""
    assert assert_reference_modes(paper_base(**GAMMA1_ZERO), engine) == GAMMA1_ZERO_MODES
