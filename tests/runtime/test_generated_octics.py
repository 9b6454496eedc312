"""The generated octics against each other: the CGA octic of the paper base is the
universal octic of the same lines divided by its leading coefficient, which is
16 det(Gram(u1, u2, u3))^2 on any base (computed here from the axes)."""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast import load_mechanism
from ppsfda_fast.engine.invariants import invariants
from ppsfda_fast.generated import cga_octic as cga_generated
from ppsfda_fast.generated import universal_octic as universal_generated
from ppsfda_fast.model.mechanism import Mechanism
from tests.helpers.mechanisms import triangle_sides
from tests.helpers.tolerances import COEFFICIENT_TOL


def gram_leading(u: np.ndarray) -> float:
    """``16 det(Gram(u1, u2, u3))^2``: the leading coefficient a8 of the universal octic."""
    return 16 * np.linalg.det(u @ u.T) ** 2


def test_universal_leading_coefficient_is_16_det_gram_squared():
    """On random bases, axes and sides, a8 of the universal octic is 16 det(Gram(u))^2, and
    it vanishes (to rounding) when the axes are coplanar."""
    rng = np.random.default_rng(17)
    for _ in range(200):
        Z = rng.normal(size=(3, 3))
        Z /= np.linalg.norm(Z, axis=1)[:, None]
        mech = Mechanism(
            A=rng.uniform(-10, 10, (3, 3)),
            Z=Z,
            gamma=rng.uniform(-np.pi, np.pi, 3),
            d=triangle_sides(rng, 1, 15),
            inputs=rng.uniform(-8, 8, 3),
        )
        P, u = mech.lines()
        a = np.asarray(universal_generated.coefficients(*invariants(P, u, mech.d)), dtype=float)
        assert a[8] == pytest.approx(gram_leading(u), rel=COEFFICIENT_TOL)
    Z = np.array([[1.0, 0, 0], [0, 1.0, 0], [np.sqrt(0.5), np.sqrt(0.5), 0]])
    coplanar = Mechanism(A=np.zeros((3, 3)), Z=Z, gamma=np.zeros(3), d=np.array([6.0, 7, 8]), inputs=np.ones(3))
    P, u = coplanar.lines()
    a = np.asarray(universal_generated.coefficients(*invariants(P, u, coplanar.d)), dtype=float)
    assert abs(a[8]) <= COEFFICIENT_TOL * np.max(np.abs(a))


def test_paper_base_octics_agree_up_to_a_factor():
    rng = np.random.default_rng(11)
    mech = load_mechanism("example2")
    for _ in range(100):
        d, gamma, l = triangle_sides(rng, 2, 15), rng.uniform(-np.pi, np.pi, 3), rng.uniform(1, 12, 3)
        m = Mechanism(A=mech.A, Z=mech.Z, X=mech.X, gamma=gamma, d=d, inputs=l)
        P, u = m.lines()
        ours = np.asarray(cga_generated.coefficients(*d, *np.cos(gamma), *np.sin(gamma), *l), dtype=float)
        ref = np.asarray(universal_generated.coefficients(*invariants(P, u, d)), dtype=float)
        # ours is monic; the universal octic's a8 is 16 det(Gram(u))^2, 16 for the axes e_i
        assert ours[8] == pytest.approx(1.0, rel=COEFFICIENT_TOL) and gram_leading(u) == pytest.approx(16.0)
        ratio = ref[8] / ours[8]
        assert ratio == pytest.approx(gram_leading(u), rel=COEFFICIENT_TOL)
        assert np.max(np.abs(ours * ratio - ref)) <= COEFFICIENT_TOL * np.max(np.abs(ref))
