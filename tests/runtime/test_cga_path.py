"""The CGA path on the paper base: where the paper's Eq. 27 divides by sin(gamma_3), and
the paper's back substitution (Eqs. 27, 28, 33, 35) against the runtime's modes."""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.engine import cga_path
from ppsfda_fast.engine.invariants import invariants
from ppsfda_fast.generated import cga_octic as cga_generated
from ppsfda_fast.generated import universal_octic as universal_generated
from ppsfda_fast.generated.contracts import MATCH_TOL, RESIDUAL_TOL
from ppsfda_fast.model.mechanism import Mechanism
from tests.helpers.tolerances import COEFFICIENT_TOL


@pytest.mark.parametrize("value", [0.0, 1e-13])
def test_gamma3_zero_on_paper_base_is_solved(value):
    """sin(gamma_3) = 0: the CGA back substitution of Eq. 27 divides by it, the octic stays
    valid; the runtime's back substitution (the conics) does not divide, so the CGA octic
    serves, and the modes are those the exact path proves."""
    mech = load_mechanism("example2")
    m = Mechanism(A=mech.A, Z=mech.Z, X=mech.X, gamma=np.array([0.7, 0.9, value]), d=mech.d, inputs=mech.inputs)
    solution = solve(m)
    assert solution.method == "cga"
    exact = solve(m, certify=True)
    assert exact.certified and len(solution.poses) == len(exact.poses) >= 2
    np.testing.assert_allclose([p.t for p in solution.poses], [p.t for p in exact.poses], atol=MATCH_TOL)
    assert all(p.residual < RESIDUAL_TOL for p in solution.poses)
    # the CGA octic (content removed) is still the right one there
    P, u = m.lines()
    ours = np.asarray(cga_generated.coefficients(*m.d, *np.cos(m.gamma), *np.sin(m.gamma), *m.inputs), dtype=float)
    ref = np.asarray(universal_generated.coefficients(*invariants(P, u, m.d)), dtype=float)
    np.testing.assert_allclose(
        ours / ours[8], ref / ref[8], rtol=COEFFICIENT_TOL, atol=COEFFICIENT_TOL * np.max(np.abs(ref / ref[8]))
    )


def test_paper_back_substitution_gives_the_modes():
    """The paper's back substitution (Eqs. 27, 28, 33, 35: B3 from the point pair, B1 from
    the 4-blade) at each real mode's t2 of Example 2 gives that mode's t1 and t3."""
    mech = load_mechanism("example2")
    P, _ = mech.lines()
    solution = solve(mech)
    assert len(solution.poses) == 8
    t2 = np.array([p.t[1] for p in solution.poses])
    params = np.repeat(cga_path.parameters_from_lines(P[None], mech.d[None]), len(t2), axis=1)
    travels, real = cga_path.back_substitute(t2, params, np.full(len(t2), 1e-9))
    assert real.all()
    np.testing.assert_allclose(travels, [p.t for p in solution.poses], atol=1e-8)
