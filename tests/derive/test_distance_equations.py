"""The derivation of the distance equations (``derive/model/distance_equations.py``): the
equations against the universal octic's conics, the programs, their rounding counts and
the contracts' constants that must cover them."""

from __future__ import annotations

import pytest

sp = pytest.importorskip("sympy")
pytest.importorskip("galgebra")

from ppsfda_derive.model import distance_equations as model  # noqa: E402
from ppsfda_derive.model import universal  # noqa: E402


@pytest.fixture(scope="module")
def derived():
    return model.derive_distance_equations()


def test_the_equations_are_the_universal_conics(derived):
    """``f_k`` of the lines is the conic of side ``k`` at the invariants of ``Q, u, d``."""
    Q, U, D = model.Q, model.U, model.D
    invariants = {}
    for k, (i, j) in enumerate(model.SIDES):
        diff = Q.row(i) - Q.row(j)
        invariants |= {
            universal.C[k]: U.row(i).dot(U.row(j)),
            universal.P[k]: U.row(i).dot(diff),
            universal.Q[k]: U.row(j).dot(diff),
            universal.E[k]: diff.dot(diff) - D[k] ** 2,
            universal.N[k]: U.row(k).dot(U.row(k)),
        }
    u = universal.derive_universal()
    at = dict(zip((universal.T1, universal.T2, universal.T3), model.T, strict=True))
    for k, conic in enumerate((u.conic1, u.conic2, u.conic3)):
        assert sp.expand(conic.subs(invariants).subs(at) - derived.f[k]) == 0, k
    assert derived.jacobian == sp.Matrix(derived.f).jacobian(model.T)


def test_rounding_counts(derived):
    """Higham's k of the side vectors, J and f, as kantorovich.py's "Rounding" counts them."""
    assert (derived.k_sides, derived.k_jacobian, derived.k_values) == (3, 6, 11)
    assert (derived.f_perturbation, derived.jac_perturbation) == (4, 16)
    a, b, c, z = sp.symbols("a b c z")
    p = model.Program("y")
    s = p(p(a + b) + c)
    assert model.roundings(tuple(p.steps), (s * c, 2 * s, s * z), (z,)) == (3, 2, 3)
    assert model.roundings((), (model.square(z), model.square(a)), (z,)) == (2, 1)  # complex: ac - bd


def test_a_program_step_is_one_operation():
    a, b, c = sp.symbols("a b c")
    with pytest.raises(ValueError, match="not one operation"):
        model.Program("y")(a + b + c)


def test_the_contracts_cover_the_counts():
    model.check_constants(7, 21)  # JACOBIAN_ROUNDING = 24 covers k <= 7, EQUATION_ROUNDING = 16 k <= 21
    with pytest.raises(AssertionError, match="JACOBIAN_ROUNDING"):
        model.check_constants(8, 11)
    with pytest.raises(AssertionError, match="EQUATION_ROUNDING"):
        model.check_constants(6, 22)
