"""The paper's examples: Example 1 (Sec. 5.1, Table 2) on its general base, and Example 2
on the paper base (Sec. 5.2, Table 3), with limbs 1 and 2 exchanged (docs/paper-reproduction.md).  The printed
tables are the oracle (misprints named where the constraints disagree with them)."""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.generated.contracts import RESIDUAL_GOAL, RESIDUAL_TOL, SIDES

# Table 3, column t2, as printed: (value, digits after the point)
TABLE3_T2 = [(13.959, 3), (0.1827, 4), (13.0644, 4), (1.0777, 4), (12.4002, 4), (1.7420, 4), (9.9400, 4), (4.2021, 4)]


@pytest.fixture(scope="module")
def solution():
    return solve(load_mechanism("example2"))


def test_example2_eight_real_roots_match_table3(solution):
    assert solution.method == "cga"
    assert len(solution.roots) == 8
    assert np.max(np.abs(solution.roots.imag)) < 1e-9
    ours = sorted(solution.roots.real)
    for root, (printed, digits) in zip(ours, sorted(TABLE3_T2)):
        assert round(root, digits) == printed, (root, printed)


def test_example2_every_pose_meets_the_three_distances(solution):
    mech = load_mechanism("example2")
    assert len(solution.poses) == 8
    for pose in solution.poses:
        B = pose.B
        sides = [np.linalg.norm(B[i] - B[j]) for i, j in SIDES]
        assert np.max(np.abs(np.array(sides) - mech.d)) < RESIDUAL_TOL
        assert pose.residual < RESIDUAL_TOL
        # each B_i on its limb's line: B1 = (t1, l1 c1, l1 s1), B2 = (l2 s2, t2, l2 c2), B3 = (l3 c3, l3 s3, t3)
        c = s = np.sqrt(0.5)
        l1, l2, l3 = mech.inputs
        np.testing.assert_allclose(B[0], [pose.t[0], l1 * c, l1 * s], atol=1e-12)
        np.testing.assert_allclose(B[1], [l2 * s, pose.t[1], l2 * c], atol=1e-12)
        np.testing.assert_allclose(B[2], [l3 * c, l3 * s, pose.t[2]], atol=1e-12)


def test_example2_platform_frame_is_a_rotation_on_b1(solution):
    for pose in solution.poses:
        R = pose.rotation
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_allclose(pose.position, pose.B[0])
        # B2 lies on the platform x axis, B3 in the platform's x-y plane
        local = (pose.B - pose.position) @ R
        assert abs(local[1, 1]) < 1e-12 and abs(local[1, 2]) < 1e-12 and abs(local[2, 2]) < 1e-12


def test_example1_matches_table2():
    """Table 2 (Sec. 5.1), t2 and B to about 1e-3, except its misprints."""
    solution = solve(load_mechanism("example1"))
    assert solution.method == "universal"
    assert len(solution.poses) == 4
    table2 = {  # t2: (B1, B2, B3) as printed
        -0.8025: ((15.035, 9.674, 4.613), (11.818, 4.637, -3.403), (5.404, 7.089, 3.866)),
        -6.9077: ((-0.969, -3.754, -7.448), (6.168, 2.58, -4.462), (7.934, -7.261, -4.546)),
        -13.575: ((7.994, 3.766, -0.693), (-0.002, 0.335, -5.619), (7.672, -5.773, -3.674)),
    }
    poses = sorted(solution.poses, key=lambda p: p.t[1])
    for pose, (printed_t2, printed_B) in zip(poses[:3], sorted(table2.items())):
        assert abs(pose.t[1] - printed_t2) < 1.5e-3
        assert np.max(np.abs(pose.B - np.array(printed_B))) < 4e-3
    # row 1 of Table 2 prints t2 = 0.2414 and B2_x = 12.263; the constraints give these:
    last = poses[3]
    assert abs(last.t[1] - 0.0016016) < 1e-6
    np.testing.assert_allclose(
        last.B, [[3.757, 0.211, -3.886], [12.563, 4.908, -3.264], [5.487, 6.62, 3.591]], atol=1.5e-3
    )
    for pose in poses:
        assert pose.residual < RESIDUAL_GOAL * 10  # the sides are 10
