"""The universal octic: any base, either actuated joint (distance equations).

With ``B_i = P_i + t_i u_i`` (a point running on a line) the three distance
equations (paper Eqs. 23, 29, 30) are conics whose coefficients are
coordinate-invariant.  For the side ``k`` joining limbs ``(i, j)``, ``(1, 2), (2, 3), (3, 1)``:

    f_k(t_i, t_j) = n_i t_i^2 + n_j t_j^2 - 2 c_k t_i t_j + 2 p_k t_i - 2 q_k t_j + e_k
    c_k = u_i . u_j,  p_k = u_i . (P_i - P_j),  q_k = u_j . (P_i - P_j),
    e_k = |P_i - P_j|^2 - d_k^2,  n_i = u_i . u_i.

``n_i = 1`` for unit axes; it is kept because a unit axis rounded to floats is not of
unit length, and the exact path (``ppsfda_fast.engine.certify``) solves the floats' lines
exactly: at axes 1e-9 rad apart, ``u_i . u_j`` rounds to 1 and only ``n_i`` tells the
lines apart.

``t1`` is eliminated between ``f1`` and ``f3`` (both of leading coefficient ``n1`` in
``t1``), then ``t3`` between that eliminant and ``f2`` (leading coefficient ``n3`` in
``t3``).  Each resultant has a closed form: for ``n x^2 + a x + b`` and
``n x^2 + a' x + b'`` it is ``n^2 (b - b')^2 - n (a - a')(a' b - a b')``; for
``n x^2 + b x + c`` and a polynomial ``r`` of degree ``D`` whose pseudo-remainder
``n^(D-1) r`` modulo it is ``alpha x + beta`` it is, up to a power of ``n``,
``n beta^2 - b alpha beta + c alpha^2``.  The last product is kept unexpanded, as
convolutions of coefficient lists in ``t2``, so that shared subexpressions stay
shared: that is what keeps the operation count small.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy import QQ
from sympy.polys.rings import PolyElement, ring

T1, T2, T3 = sp.symbols("t1 t2 t3")
C = sp.symbols("c1:4")
P = sp.symbols("p1:4")
Q = sp.symbols("q1:4")
E = sp.symbols("e1:4")
N = sp.symbols("n1:4")
#: argument order of every generated function of the universal octic
INVARIANTS: tuple[sp.Symbol, ...] = (*C, *P, *Q, *E, *N)
#: the limbs (i, j) of the sides k = 1, 2, 3
SIDES = ((0, 1), (1, 2), (2, 0))

_RING, _t2, _t3, _t1, *_inv = ring((T2, T3, T1, *INVARIANTS), QQ)
_c, _p, _q, _e, _n = _inv[0:3], _inv[3:6], _inv[6:9], _inv[9:12], _inv[12:15]


def conic(k: int, ti: PolyElement, tj: PolyElement) -> PolyElement:
    """``f_k(t_i, t_j)``: ``|B_i - B_j|^2 - d_k^2`` in the invariants of side ``k``."""
    i, j = SIDES[k]
    return _n[i] * ti**2 + _n[j] * tj**2 - 2 * _c[k] * ti * tj + 2 * _p[k] * ti - 2 * _q[k] * tj + _e[k]


def _coefficients(f: PolyElement, var: int) -> list[PolyElement]:
    """Coefficients of ``f`` in ring generator number ``var`` (0: t2, 1: t3, 2: t1)."""
    degree = max((m[var] for m in f.monoms()), default=0)
    out = [_RING.zero] * (degree + 1)
    for monom, coef in f.terms():
        rest = list(monom)
        rest[var] = 0
        out[monom[var]] += _RING({tuple(rest): coef})
    return out


def _quadratic(f: PolyElement, var: int) -> tuple[PolyElement, PolyElement, PolyElement]:
    """``(n, a, b)`` with ``f = n x^2 + a x + b`` in generator ``var``."""
    b, a, lead = _coefficients(f, var)
    return lead, a, b


def eliminant_t1() -> PolyElement:
    """``R(t2, t3) = Res_t1(f1(t1, t2), f3(t3, t1))``: both quadratics in ``t1`` of leading
    coefficient ``n1``."""
    n, a, b = _quadratic(conic(0, _t1, _t2), 2)
    n3, a2, b2 = _quadratic(conic(2, _t3, _t1), 2)
    if n != n3:
        raise ValueError("f1 and f3 differ in their leading coefficient in t1")
    return n**2 * (b - b2) ** 2 - n * (a - a2) * (a2 * b - a * b2)


def remainder_mod_f2(r: PolyElement) -> tuple[PolyElement, PolyElement]:
    """``(alpha, beta)`` with ``n3^(D-1) r = alpha t3 + beta`` modulo ``f2(t2, t3) = n3 t3^2 +
    b t3 + c`` (``D``: the degree of ``r`` in ``t3``): ``n3^(k-1) t3^k = A_k t3 + B_k`` with
    ``(A_1, B_1) = (1, 0)`` and ``(A_(k+1), B_(k+1)) = (n3 B_k - b A_k, -c A_k)``."""
    n, b, c = _quadratic(conic(1, _t2, _t3), 1)
    coefficients = _coefficients(r, 1)
    top = len(coefficients) - 1
    alpha, beta = _RING.zero, coefficients[0] * n ** (top - 1)
    power = (_RING.one, _RING.zero)
    for k, coef in enumerate(coefficients[1:], start=1):
        alpha += coef * n ** (top - k) * power[0]
        beta += coef * n ** (top - k) * power[1]
        power = (n * power[1] - b * power[0], -c * power[0])
    return alpha, beta


def _in_t2(f: PolyElement) -> list[sp.Expr]:
    return [c.as_expr() for c in _coefficients(f, 0)]


def _multiply(u: list[sp.Expr], v: list[sp.Expr]) -> list[sp.Expr]:
    out: list[sp.Expr] = [sp.Integer(0)] * (len(u) + len(v) - 1)
    for i, x in enumerate(u):
        for j, y in enumerate(v):
            out[i + j] += x * y
    return out


def _combine(*terms: list[sp.Expr]) -> list[sp.Expr]:
    out: list[sp.Expr] = [sp.Integer(0)] * max(len(t) for t in terms)
    for t in terms:
        for i, x in enumerate(t):
            out[i] += x
    return out


@dataclass(frozen=True)
class UniversalDerivation:
    """The octic and the polynomials back substitution needs, in ``INVARIANTS``."""

    octic: tuple[sp.Expr, ...]  # a0..a8, unexpanded, in t2
    octic_expanded_terms: int  # number of terms of the expanded octic
    conic1: sp.Expr  # f1(t1, t2): t1 from it
    conic2: sp.Expr  # f2(t2, t3): t3 from it
    conic3: sp.Expr  # f3(t3, t1): picks the branch of t1


def derive_universal() -> UniversalDerivation:
    """``Res_t3(Res_t1(f1, f3), f2)`` (times a power of ``n3``), the octic in ``t2`` for every 3-PPS."""
    r = eliminant_t1()
    alpha, beta = remainder_mod_f2(r)
    n, b, c = _quadratic(conic(1, _t2, _t3), 1)
    expanded = n * beta**2 - b * alpha * beta + c * alpha**2
    A, B, bb, cc = _in_t2(alpha), _in_t2(beta), _in_t2(b), _in_t2(c)
    nB = [n.as_expr() * x for x in B]
    octic = _combine(_multiply(nB, B), [-x for x in _multiply(bb, _multiply(A, B))], _multiply(cc, _multiply(A, A)))
    if len(octic) != 9:
        raise ValueError("the eliminant is not an octic in t2")
    return UniversalDerivation(
        octic=tuple(octic),
        octic_expanded_terms=len(expanded.terms()),
        conic1=conic(0, _t1, _t2).as_expr(),
        conic2=conic(1, _t2, _t3).as_expr(),
        conic3=conic(2, _t3, _t1).as_expr(),
    )
