"""Degenerate machines and inputs: each detected and named."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.cli.main import main
from ppsfda_fast.generated import cga_octic as cga_generated
from ppsfda_fast.model.mechanism import Mechanism
from ppsfda_fast.errors import DegenerateError

PAPER = load_mechanism("example2")


def paper_base(gamma, d, l) -> Mechanism:
    return Mechanism(A=PAPER.A, Z=PAPER.Z, X=PAPER.X, gamma=np.asarray(gamma, float), d=np.asarray(d, float),
                     inputs=np.asarray(l, float))


def test_coplanar_directions_put_roots_at_infinity():
    """a8 = 16 det(Gram(u1, u2, u3))^2: coplanar directions lose roots to infinity, the rest is solved."""
    Z = np.array([[1.0, 0, 0], [0, 1.0, 0], [np.sqrt(0.5), np.sqrt(0.5), 0]])
    A = np.array([[0.0, 0, 0], [0.0, 0, 3], [0.0, 5, 1]])
    mech = Mechanism(A=A, Z=Z, gamma=np.array([0.3, 1.1, -0.4]), d=np.array([6.0, 7.0, 8.0]), inputs=np.ones(3))
    solution = solve(mech)
    assert any("coplanar" in n and "infinity" in n for n in solution.notes)
    assert np.sum(~np.isfinite(solution.roots)) >= 1
    assert all(p.residual < 1e-9 for p in solution.poses)
    out = CliRunner().invoke(main, ["solve", "example1"])  # a regular machine has no such note
    assert "infinity" not in out.output


def test_parallel_axes_are_refused_by_name(tmp_path):
    Z = np.array([[0.0, 0, 1], [0.0, 0, 1], [0.0, 0, -1]])
    mech = Mechanism(A=np.array([[0.0, 0, 0], [5.0, 0, 0], [0, 5.0, 0]]), Z=Z, gamma=np.zeros(3),
                     d=np.array([5.0, 7.0, 5.0]), inputs=np.ones(3))
    with pytest.raises(DegenerateError, match="all three axes are parallel"):
        solve(mech)
    path = tmp_path / "parallel.toml"
    path.write_text('A = [[0, 0, 0], [5, 0, 0], [0, 5, 0]]\nZ = [[0, 0, 1], [0, 0, 1], [0, 0, -1]]\n'
                    'gamma = [0, 0, 0]\nd = [5, 7, 5]\nl = [1, 1, 1]\n')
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
    np.testing.assert_allclose(solution.poses[0].B, [[0, 3, 0], [0, 3, 4], [6, 0, 2]], atol=1e-7)


def test_no_real_mode_is_an_empty_list_and_a_message():
    result = CliRunner().invoke(main, ["solve", "example2", "--l", "1", "50", "100"])
    assert result.exit_code == 0
    assert "0 real assembly mode(s)" in result.output and "no real assembly mode at these inputs" in result.output
    assert solve(PAPER, [1, 50, 100]).poses == []


def test_gamma3_zero_keeps_our_octic_monic_where_the_papers_vanishes():
    """The paper's normalisation a8 = -s3^4 vanishes at gamma_3 = 0 (all its a_k carry s3^4);
    ours divides that content out, so a8 = 1, no root goes to infinity, and the CGA octic
    serves there (its back substitution is by the conics, which do not divide by s3)."""
    a = cga_generated.coefficients(8, 10, 10, 0.7, 0.7, 1.0, 0.7, 0.7, 0.0, 10, 8, 10)
    assert a[8] == 1
    mech = paper_base([0.8, 0.8, 0.0], [8, 10, 10], [10, 8, 10])
    solution = solve(mech)
    assert np.all(np.isfinite(solution.roots))
    assert solution.method == "cga"
    exact = solve(mech, certify=True)
    assert exact.certified and len(exact.poses) == len(solution.poses) >= 2
    np.testing.assert_allclose([p.t for p in solution.poses], [p.t for p in exact.poses], atol=1e-9)


@pytest.mark.parametrize("engine_solve", ["solve", "batch"])
def test_gamma1_zero_on_paper_base_is_solved_right(engine_solve):
    """sin(gamma_1) = 0 zeroes every coefficient of Eq. 35, so the sign of k3 cannot be chosen
    there: the universal octic serves, and the modes equal its own."""
    from ppsfda_fast.api.batch import solve_batch

    mech = paper_base([0.0, np.pi / 4, np.pi / 4], [8, 10, 10], [6, 2, 4])
    reference = solve(mech, method="universal")
    assert len(reference.poses) == 6
    if engine_solve == "solve":
        got = [p.B for p in solve(mech).poses]
    else:
        result = solve_batch(mech, mech.inputs[None])
        got = list(result.B[0, : result.n_real[0]])
    assert len(got) == 6
    np.testing.assert_allclose(got, [p.B for p in reference.poses], atol=1e-9)
