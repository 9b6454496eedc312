"""``solve`` on random mechanisms and on the paper base: the known pose is recovered,
and the CGA and universal octics give the same modes."""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.generated.contracts import MATCH_TOL, MISS_TOL, RESIDUAL_TOL
from ppsfda_fast.model.mechanism import mechanism_from_dict
from tests.helpers.mechanisms import random_mechanism


@pytest.mark.parametrize("actuated", ["l", "t"])
@pytest.mark.parametrize("explicit_x", [False, True])
def test_random_mechanisms_recover_the_known_pose(actuated, explicit_x):
    rng = np.random.default_rng([ord(actuated), int(explicit_x)])
    for _ in range(100):
        data, passive = random_mechanism(rng, actuated, explicit_x)
        solution = solve(mechanism_from_dict(data))
        inputs = np.array([p.l if actuated == "l" else p.t for p in solution.poses])
        found = np.array([p.t if actuated == "l" else p.l for p in solution.poses])
        assert np.allclose(inputs, data[actuated], rtol=0, atol=1e-12)
        assert np.min(np.max(np.abs(found - passive), axis=1)) < MISS_TOL
        assert all(p.residual < RESIDUAL_TOL for p in solution.poses)


def test_paper_base_both_paths_agree():
    rng = np.random.default_rng(3)
    mech = load_mechanism("example2")
    for _ in range(50):
        l = rng.uniform(2, 12, 3)
        a, b = solve(mech, l, method="cga"), solve(mech, l, method="universal")
        assert a.method == "cga" and b.method == "universal"
        assert len(a.poses) == len(b.poses)
        scale = max(mech.d.max(), *(np.abs(q.B).max() for q in b.poses))
        for p, q in zip(a.poses, b.poses):
            np.testing.assert_allclose(p.B, q.B, rtol=0, atol=MATCH_TOL * scale)
