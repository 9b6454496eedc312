"""The proof of the float path tested on its own (``ppsfda_fast.engine.kantorovich``, ``branches.collect``):
each test has a case that a planted bug in the proof gets wrong.

Small synthetic systems, given to the test by their computed ``f`` and ``J`` (the test
takes any system whose Jacobian is ``LIPSCHITZ``-Lipschitz):

- ``quadratic(beta0)``: ``f(x) = (4 x1^2 - x1 + beta0, x2, x3)``, Kantorovich's example of
  sharpness.  At ``x = 0``, ``||J^-1|| = 1``, ``||J^-1 f|| = beta0`` and ``L = 8`` is its
  Jacobian's Lipschitz constant, so ``h = 8 beta0``; its zeros ``x1 = (1 +- sqrt(1 - 2h)) / 8``
  are real for ``h <= 1/2`` and not for ``h > 1/2``.
- ``complex_pair(b)``: ``f(x) = (4 ((x1 - 1)^2 + b^2), x2, x3)``, zeros ``x1 = 1 +- i b``.

The same checks run on the C verifier (``tests/c/test_c_proof.py``) through the adapters'
common interface (:class:`PythonProof`).  The bounds are checked against exact values
(python-flint's balls, and fractions) of the quantities the theorem needs.
"""

from __future__ import annotations

from fractions import Fraction

import flint
import numpy as np
import pytest

from ppsfda_fast.engine import branches, kantorovich
from ppsfda_fast.generated.contracts import DEGREE, LIPSCHITZ

EPS = kantorovich.EPS


class PythonProof:
    """The NumPy engine's proof behind the interface the checks use (one point at a time)."""

    name = "numpy"

    def bound(self, x, f, jac, f_error=0.0, jac_error=0.0) -> dict:
        """Kantorovich's test of a system given by ``f`` (3,), ``J`` (3, 3) at ``x`` (3,)."""
        b = kantorovich.bound(
            np.asarray(x, complex)[None],
            np.asarray(f, complex)[None],
            np.asarray(jac, complex)[None],
            np.array([f_error]),
            np.array([jac_error]),
        )
        out = {name: getattr(b, name)[0] for name in ("verified", "r_exist", "r_unique", "norm_y", "delta", "K")}
        out.update(beta=b.beta[0], h=b.h[0], Y=kantorovich._inverse(np.asarray(jac, complex)))
        return out

    def verify(self, Q, u, d, x, q_error=0.0) -> dict:
        """The test of the distance equations of ``Q, u, d`` at ``x``, with the computed ``J``."""
        x = np.asarray(x, complex)[None]
        f, jac, f_error, jac_error = kantorovich.equations_at(Q[None], u[None], d[None], x, np.array([q_error]))
        out = self.bound(x[0], f[0], jac[0], float(f_error[0]), float(jac_error[0]))
        out["jac"] = jac[0]
        return out

    def classify(self, x, r_exist, r_unique) -> tuple[bool, bool]:
        real, decided = kantorovich.classify(np.asarray(x, complex)[None], np.array([r_exist]), np.array([r_unique]))
        return bool(real[0]), bool(decided[0])

    def distinct(self, x, r_exist) -> bool:
        return bool(kantorovich.distinct(np.asarray(x, complex)[None], np.asarray(r_exist, float)[None])[0])

    def same(self, x, r_exist, y, r_unique) -> bool:
        x, y = np.asarray(x, complex), np.asarray(y, complex)
        return bool(kantorovich.same(x, np.float64(r_exist), y, np.float64(r_unique)))

    def disjoint(self, x, r_x, y, r_y) -> bool:
        x, y = np.asarray(x, complex), np.asarray(y, complex)
        return bool(kantorovich.disjoint(x, np.float64(r_x), y, np.float64(r_y)))

    def collect(self, x, ok, r_exist, r_unique) -> list[int] | None:
        kept = branches.collect(np.asarray(x, complex), np.asarray(ok), np.asarray(r_exist), np.asarray(r_unique))
        return None if kept is None else sorted(int(k) for k in kept)


# the systems


def quadratic(beta0: float, at: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    """``(x, f, J, f_error, J_error)`` of Kantorovich's quadratic at ``x = (at, 0, 0)``."""
    f = np.array([4 * at * at - at + beta0, 0, 0], dtype=complex)
    jac = np.diag([8 * at - 1, 1.0, 1.0]).astype(complex)
    f_error = 4 * EPS * (4 * at * at + abs(at) + beta0)  # three roundings of 4 at^2 - at + beta0
    return np.array([at, 0, 0], dtype=complex), f, jac, f_error, 2 * EPS * (8 * abs(at) + 1)


def quadratic_zeros(beta0: float) -> tuple[float, float]:
    """Both real zeros ``x1`` of the quadratic, the near one without cancellation."""
    root = np.sqrt(1 - 16 * beta0)
    return 2 * beta0 / (1 + root), (1 + root) / 8


def complex_pair(b: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(x, f, J)`` of the system with zeros ``x1 = 1 +- i b`` at its zero ``1 + i b`` (exact)."""
    return np.array([1 + 1j * b, 0, 0]), np.zeros(3, complex), np.diag([8j * b, 1, 1])


def engines() -> list:
    return [PythonProof()]


# Kantorovich's condition h <= 1/2


def check_h_edge(engine) -> None:
    """Just below ``h = 1/2`` the quadratic verifies; just above it has no real zero at all (its
    zeros are a complex pair) and must not (a test loosened to ``h <= 0.6`` verifies it)."""
    below = engine.bound(*quadratic((1 - 1e-9) / 16))
    assert below["verified"] and below["h"] <= 0.5
    above = engine.bound(*quadratic((1 + 1e-9) / 16))
    assert not above["verified"] and above["h"] > 0.5


@pytest.mark.parametrize("engine", engines(), ids=lambda e: e.name)
def test_h_just_above_one_half_is_not_verified(engine):
    check_h_edge(engine)


# the radii


def check_existence_ball(engine) -> None:
    """At ``h = 1/2 - 5e-7`` the near zero is ``0.1249``, about ``2 beta``: the existence ball
    holds it (and the uniqueness ball not the far zero ``0.1251``).  With ``beta`` taken as
    the existence radius the ball ``|x| <= 0.0625`` holds no zero at all."""
    beta0 = (1 - 1e-6) / 16
    near, far = quadratic_zeros(beta0)
    b = engine.bound(*quadratic(beta0))
    assert b["verified"]
    assert b["r_exist"] >= near > 1.9 * beta0
    assert b["r_unique"] <= far
    assert b["r_exist"] < b["r_unique"]


def check_one_zero_is_not_two(engine) -> None:
    """Newton from ``x = 0`` and a start at the near zero reach the same zero: their existence
    balls meet, so the direct path must not count them as two (with ``beta`` as the
    existence radius the balls are disjoint: a false disjointness; without the check, the
    same)."""
    beta0 = (1 - 1e-6) / 16
    near, _ = quadratic_zeros(beta0)
    a, b = engine.bound(*quadratic(beta0)), engine.bound(*quadratic(beta0, near))
    assert a["verified"] and b["verified"] and b["r_exist"] < 1e-9
    x = np.array([[0, 0, 0], [near, 0, 0]], dtype=complex)
    assert not engine.distinct(x, [a["r_exist"], b["r_exist"]])
    # two separated zeros are distinct: the check is not a blanket refusal
    assert engine.distinct(x, [near / 3, b["r_exist"]])


@pytest.mark.parametrize("engine", engines(), ids=lambda e: e.name)
def test_the_existence_ball_holds_the_zero(engine):
    check_existence_ball(engine)


@pytest.mark.parametrize("engine", engines(), ids=lambda e: e.name)
def test_two_starts_at_one_zero_are_one_zero(engine):
    check_one_zero_is_not_two(engine)


# realness


def check_complex_pair(engine) -> None:
    """At the zero ``1 + 1e-6 i`` the uniqueness radius is ``2e-6`` (its mirror image is the other
    zero): ``|Im x| = 1e-6 < r_unique``, yet the zero is not real.  Decided not real; the
    quadratic's real zero is decided real."""
    b = engine.bound(*complex_pair(1e-6))
    assert b["verified"] and 1e-6 < b["r_unique"] <= 2e-6
    assert engine.classify(complex_pair(1e-6)[0], b["r_exist"], b["r_unique"]) == (False, True)
    beta0 = (1 - 1e-6) / 16
    near, _ = quadratic_zeros(beta0)
    z = engine.bound(*quadratic(beta0, near))
    assert engine.classify(np.array([near, 0, 0]), z["r_exist"], z["r_unique"]) == (True, True)


@pytest.mark.parametrize("engine", engines(), ids=lambda e: e.name)
def test_a_complex_zero_near_the_axis_is_not_real(engine):
    check_complex_pair(engine)


# the every-branch path's disjointness


def candidates(engine) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Verified candidates: 7 zeros far apart, then two starts at the quadratic's near zero
    (one at the zero, one at 0: overlapping balls, neither in the other's uniqueness
    ball), then one more start 1e-7 from the zero (the same zero)."""
    beta0 = (1 - 1e-6) / 16
    near, _ = quadratic_zeros(beta0)
    x = [[10.0 * m, 0, 0] for m in range(1, 8)] + [[near, 0, 0], [0, 0, 0], [near + 1e-7, 0, 0]]
    r_exist, r_unique = [1e-12] * 7, [1.0] * 7
    for at in (near, 0.0, near + 1e-7):
        b = engine.bound(*quadratic(beta0, at))
        assert b["verified"]
        r_exist.append(b["r_exist"])
        r_unique.append(b["r_unique"])
    return np.array(x, dtype=complex), np.array(r_exist), np.array(r_unique)


def check_collect(engine) -> None:
    """Of 6 far zeros and two starts at one zero, ``collect`` keeps none (7 zeros are proved,
    the two starts are not proved distinct); a planted bug that skips the disjointness keeps
    8, one zero twice.  A start whose ball lies in a kept zero's uniqueness ball is that
    zero: of 7 far zeros, the zero and that start, 8 are kept."""
    x, r_exist, r_unique = candidates(engine)
    main = [*range(6), 7, 8]
    assert engine.collect(x[main], np.ones(8, bool), r_exist[main], r_unique[main]) is None
    control = [*range(7), 7, 9]
    assert engine.collect(x[control], np.ones(9, bool), r_exist[control], r_unique[control]) == list(range(DEGREE))


@pytest.mark.parametrize("engine", engines(), ids=lambda e: e.name)
def test_every_branch_keeps_no_zero_twice(engine):
    check_collect(engine)


# the bounds against exact values


def _acb_matrix(a: np.ndarray) -> flint.acb_mat:
    return flint.acb_mat(3, 3, [flint.acb(float(z.real), float(z.imag)) for z in np.asarray(a, complex).ravel()])


def _norm(rows) -> flint.arb:
    """``max_r sum_c |a_rc|`` of an acb_mat (the infinity norm with the complex modulus)."""
    return max((sum((abs(rows[r, c]) for c in range(3)), flint.arb(0)) for r in range(3)), key=lambda v: v.mid())


def _upper_norm(a: np.ndarray) -> Fraction:
    """``max_r sum_c (|Re a_rc| + |Im a_rc|)``, exactly."""
    return max(sum(abs(Fraction(float(z.real))) + abs(Fraction(float(z.imag))) for z in row) for row in a)


def check_against_exact(engine, b: dict, jac_exact: flint.acb_mat, f_exact: flint.acb_mat) -> None:
    """The theorem's hypotheses, exactly: ``delta >= ||I - Y J(x)||``, ``K >= ||J(x)^-1||``,
    ``beta >= ||J(x)^-1 f(x)||``, with the exact ``J(x)``, ``f(x)`` (balls); and each computed
    bound against its own formula evaluated exactly (fractions), which catches a bound
    rounded to nearest instead of up."""
    eye = flint.acb_mat(3, 3, [1 if r == c else 0 for r in range(3) for c in range(3)])
    assert _norm(eye - _acb_matrix(b["Y"]) * jac_exact) < b["delta"]
    inverse = jac_exact.inv()
    assert _norm(inverse) < b["K"]
    step = inverse * f_exact
    assert max((abs(step[r, 0]) for r in range(3)), key=lambda v: v.mid()) < b["beta"]
    assert Fraction(b["norm_y"]) >= _upper_norm(b["Y"])
    K, beta, h = Fraction(b["K"]), Fraction(b["beta"]), Fraction(b["h"])
    assert h >= K * Fraction(LIPSCHITZ) * beta
    if not b["verified"]:
        return
    # r_exist >= 2 beta / (1 + s) and r_unique <= (1 + s) / (K L), s = sqrt(1 - 2h), by squares
    s2 = 1 - 2 * h
    r_e, r_u = Fraction(b["r_exist"]), Fraction(b["r_unique"])
    assert 2 * beta - r_e <= 0 or r_e * r_e * s2 >= (2 * beta - r_e) ** 2
    assert r_u * K * Fraction(LIPSCHITZ) - 1 <= 0 or (r_u * K * Fraction(LIPSCHITZ) - 1) ** 2 <= s2


def check_bounds_dominate(engine, cases: int = 60) -> None:
    """Random complex systems (``J`` near the identity, ``f`` of a size giving ``h`` from 0.05
    to 0.45): every bound dominates the exact value of what it bounds."""
    rng = np.random.default_rng(17)
    with flint.ctx.workprec(256):
        for _ in range(cases):
            jac = np.eye(3) + 0.3 * (rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3)))
            f = (rng.standard_normal(3) + 1j * rng.standard_normal(3)) * rng.uniform(0.002, 0.02)
            x = rng.standard_normal(3) + 1j * rng.standard_normal(3)
            b = engine.bound(x, f, jac)
            f_exact = flint.acb_mat(3, 1, [flint.acb(float(z.real), float(z.imag)) for z in f])
            check_against_exact(engine, b, _acb_matrix(jac), f_exact)


@pytest.mark.parametrize("engine", engines(), ids=lambda e: e.name)
def test_every_bound_is_rounded_up(engine):
    check_bounds_dominate(engine)


def far_problem(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Lines 1000 from the origin with sides of about 1 (``span >> ||J||``), and a point."""
    rng = np.random.default_rng(seed)
    Q = 1000.0 + rng.standard_normal((3, 3))
    u = rng.standard_normal((3, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    d = rng.uniform(0.5, 2.0, 3)
    x = rng.standard_normal(3) + 1j * rng.standard_normal(3)
    return Q, u, d, x


def exact_equations(Q, u, d, x) -> tuple[flint.acb_mat, flint.acb_mat]:
    """``f(x)`` (3, 1) and ``J(x)`` of the distance equations, in ball arithmetic (``x``
    complex floats, or balls)."""
    t = [z if isinstance(z, flint.acb) else flint.acb(float(z.real), float(z.imag)) for z in x]
    B = [[flint.acb(float(Q[i, c])) + t[i] * float(u[i, c]) for c in range(3)] for i in range(3)]
    f, jac = [], [[flint.acb(0)] * 3 for _ in range(3)]
    for k, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
        diff = [B[i][c] - B[j][c] for c in range(3)]
        f.append(sum((v * v for v in diff), flint.acb(0)) - flint.acb(float(d[k])) ** 2)
        jac[k][i] = 2 * sum((diff[c] * float(u[i, c]) for c in range(3)), flint.acb(0))
        jac[k][j] = -2 * sum((diff[c] * float(u[j, c]) for c in range(3)), flint.acb(0))
    return flint.acb_mat(3, 1, f), flint.acb_mat(3, 3, [v for row in jac for v in row])


def check_jacobian_rounding(engine, cases: int = 20) -> None:
    """Far from the origin the rounding of the computed Jacobian's own entries (about
    ``EPS span``) outweighs every other term of ``delta``: without its term ``delta`` falls
    below ``||I - Y J(x)||`` (the exact ``J(x)``)."""
    with flint.ctx.workprec(256):
        for seed in range(cases):
            Q, u, d, x = far_problem(seed)
            b = engine.verify(Q, u, d, x)
            f_exact, jac_exact = exact_equations(Q, u, d, x)
            check_against_exact(engine, b, jac_exact, f_exact)


@pytest.mark.parametrize("engine", engines(), ids=lambda e: e.name)
def test_the_computed_jacobian_rounding_is_in_the_bound(engine):
    check_jacobian_rounding(engine)


def check_comparisons_at_the_edge(engine, cases: int = 1000) -> None:
    """Whether one zero is another's, at the edge of rounding: the uniqueness radius is the
    float just above ``||x - y|| + r_exist`` computed without a margin (three roundings: the
    differences, ``|Re| + |Im|``, the sum; without the margin about 1 case in 130 is a false
    "same").  A verdict "the same zero" must hold exactly (fractions); and two balls the
    exact gap keeps apart are found apart."""
    rng = np.random.default_rng(3)
    for _ in range(cases):
        xa = rng.uniform(-1e-3, 1e-3, 3) + 1j * rng.uniform(-1e-3, 1e-3, 3)
        xb = rng.uniform(-1e-3, 1e-3, 3) + 1j * rng.uniform(-1e-3, 1e-3, 3)  # inexact differences
        r_a = float(rng.uniform(0, 1e-9))
        computed = float(kantorovich.upper(xa - xb).max()) + r_a
        r_u = float(np.nextafter(computed, np.inf))
        exact = max(
            abs(Fraction(float(p.real)) - Fraction(float(q.real)))
            + abs(Fraction(float(p.imag)) - Fraction(float(q.imag)))
            for p, q in zip(xa, xb)
        )
        if engine.same(xa, r_a, xb, r_u):
            assert exact + Fraction(r_a) < Fraction(r_u)
        # disjoint by the exact largest |Re| or |Im| of the differences: the test must see it
        lo = max(
            max(
                abs(Fraction(float(p.real)) - Fraction(float(q.real))),
                abs(Fraction(float(p.imag)) - Fraction(float(q.imag))),
            )
            for p, q in zip(xa, xb)
        )
        r_b = float(lo / 3)
        if lo > Fraction(r_b) * 2 * (1 + Fraction(1, 10**9)):
            assert engine.disjoint(xa, r_b, xb, r_b)


@pytest.mark.parametrize("engine", engines(), ids=lambda e: e.name)
def test_ball_comparisons_are_rounded_the_safe_way(engine):
    check_comparisons_at_the_edge(engine)
