"""The first-order kinematics of every pose (model/kinematics.py) against finite differences,
and where solve, batch and track report it.

An independent check: the velocity map ``dq/dx`` is compared with central differences of
the solver's own poses at perturbed inputs (the solver never computes a derivative), and
the Jacobians with finite differences of the distance equations evaluated from ``B``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast import load_mechanism, mechanism_from_dict, solve, solve_batch
from ppsfda_fast.api.batch import EXTRA_FIELDS
from ppsfda_fast.api.track import track
from ppsfda_fast.cli.main import main
from ppsfda_fast.generated.contracts import SIDES
from ppsfda_fast.model.kinematics import jacobians
from ppsfda_fast.model.readers import read_inputs
from tests.helpers.mechanisms import T_ACTUATED

STEP = 1e-6


def mechanisms():
    return [load_mechanism("example1"), load_mechanism("example2"), mechanism_from_dict(T_ACTUATED)]


def passive(mech, pose) -> np.ndarray:
    return pose.t if mech.actuated == "l" else pose.l


def nearest(mech, solution, q: np.ndarray) -> np.ndarray:
    return min((passive(mech, p) for p in solution.poses), key=lambda other: float(np.abs(other - q).max()))


@pytest.mark.parametrize("mech", mechanisms(), ids=lambda m: m.name)
def test_velocity_map_is_the_derivative_of_the_poses(mech):
    solution = solve(mech)
    assert solution.poses
    kin = solution.jacobians
    for n in range(3):
        up, down = mech.inputs.copy(), mech.inputs.copy()
        up[n] += STEP
        down[n] -= STEP
        above, below = solve(mech, up), solve(mech, down)
        for k, pose in enumerate(solution.poses):
            q = passive(mech, pose)
            derivative = (nearest(mech, above, q) - nearest(mech, below, q)) / (2 * STEP)
            scale = max(1.0, float(np.abs(derivative).max()))
            assert np.abs(derivative - kin.velocity[k][:, n]).max() < 1e-5 * scale, (mech.name, n, k)


@pytest.mark.parametrize("mech", mechanisms(), ids=lambda m: m.name)
def test_jacobians_are_the_derivatives_of_the_distance_equations(mech):
    """``dF_k/dq_n`` and ``dF_k/dx_n`` by central differences of ``F_k = |B_i - B_j|^2 - d_k^2``,
    with ``B`` moved along the joint axes."""
    w, z = mech.axes()
    moving, fixed = (w, z) if mech.actuated == "l" else (z, w)
    solution = solve(mech)
    kin = solution.jacobians

    def F(B):
        return np.array([np.sum((B[i] - B[j]) ** 2) - mech.d[k] ** 2 for k, (i, j) in enumerate(SIDES)])

    for k, pose in enumerate(solution.poses):
        for n in range(3):
            for axes, jac in ((fixed, kin.passive), (moving, kin.inputs)):
                moved_up, moved_down = pose.B.copy(), pose.B.copy()
                moved_up[n] += STEP * axes[n]
                moved_down[n] -= STEP * axes[n]
                derivative = (F(moved_up) - F(moved_down)) / (2 * STEP)
                assert np.abs(derivative - jac[k][:, n]).max() < 1e-6 * max(1.0, np.abs(derivative).max())


def test_distance_to_singularity_vanishes_at_a_fold(root):
    """Along Example 1's trajectory into a fold, sigma_min of the tracked mode falls towards 0
    and the condition number grows; track warns before the fold."""
    mech = load_mechanism("example1")
    inputs = read_inputs(root / "src/ppsfda_fast/examples/example1-fold.csv", "l")
    tr = track(mech, inputs)
    kept = tr.kept
    sigma = tr.sigma_min[kept]
    assert sigma[0] > 1.0 and sigma[-1] < 0.3 * sigma[0]
    assert np.all(np.diff(sigma[-6:]) < 0)
    assert tr.cond[kept][-1] > tr.cond[kept][0]
    warnings = [k for k, e in tr.events.items() if e.startswith("approaching a fold")]
    assert warnings and tr.lost_at is not None and max(warnings) < tr.lost_at


def test_solve_json_and_table_report_the_kinematics():
    result = CliRunner().invoke(main, ["solve", "example1", "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["schema_version"] >= 2 and doc["mechanism"] == {"name": "example1", "source": "example1"}
    assert doc["actuated"] == "l" and doc["inputs"] == [5.0, 5.0, 5.0] and doc["unknown"] == "t2"
    solution = solve(load_mechanism("example1"))
    for k, pose in enumerate(doc["solutions"]):
        assert pose["residual_raw"] == solution.poses[k].residual_raw
        np.testing.assert_allclose(pose["velocity"], solution.jacobians.velocity[k], rtol=1e-12)
        assert pose["sigma_min"] == pytest.approx(solution.jacobians.sigma_min[k], rel=1e-12)
        assert np.shape(pose["jacobian_passive"]) == (3, 3) and np.shape(pose["jacobian_inputs"]) == (3, 3)
    table = CliRunner().invoke(main, ["solve", "example1"]).stdout
    assert table.count("distance to singularity") == len(doc["solutions"])


def test_batch_extras_are_the_single_solves_kinematics():
    mech = load_mechanism("example1")
    inputs = mech.inputs + np.random.default_rng(3).uniform(-1, 1, (40, 3))
    result = solve_batch(mech, inputs, extras=EXTRA_FIELDS)
    for row in range(0, 40, 7):
        solution = solve(mech, inputs[row])
        k = len(solution.poses)
        np.testing.assert_allclose(result.velocity[row, :k], solution.jacobians.velocity, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(result.condition[row, :k], solution.jacobians.condition, rtol=1e-9)
        expected = jacobians(mech, result.B[row, :k])
        np.testing.assert_array_equal(result.jacobian_passive[row, :k], expected.passive)
