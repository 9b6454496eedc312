"""Conformal geometric algebra G(4,1) over SymPy, on galgebra (paper Sec. 2).

Basis ``e1, e2, e3, e+, e-`` with ``e+^2 = -e-^2 = 1`` (Eq. 5),
``e0 = (e- - e+)/2`` and ``einf = e- + e+`` (Eq. 6).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import sympy as sp
from galgebra.ga import Ga
from galgebra.mv import Mv

GA = Ga("e1 e2 e3 ep em", g=[1, 1, 1, 1, -1])
E1, E2, E3, EP, EM = GA.mv()
EINF: Mv = EM + EP
E0: Mv = (EM - EP) / 2
EUCLID = (E1, E2, E3)
#: pseudoscalar ``I = e1 ^ e2 ^ e3 ^ einf ^ e0`` (Sec. 2.1), ``I^2 = -1``
PSEUDOSCALAR: Mv = E1 ^ E2 ^ E3 ^ EINF ^ E0
_PSEUDOSCALAR_INV: Mv = -PSEUDOSCALAR
#: every basis blade, in the order of ``Mv.blade_coefs()``
_BLADES: tuple[Mv, ...] = tuple(b for grade in GA.mv_blades for b in grade)


def vector(components: Sequence[sp.Expr]) -> Mv:
    """The Euclidean vector ``x1 e1 + x2 e2 + x3 e3`` (Eq. 8)."""
    return sum((sp.sympify(c) * e for c, e in zip(components, EUCLID)), 0 * E1)


def up(components: Sequence[sp.Expr]) -> Mv:
    """Conformal point ``P = X + X^2 einf / 2 + e0`` (Table 1)."""
    x = vector(components)
    return x + sp.Rational(1, 2) * sum(sp.sympify(c) ** 2 for c in components) * EINF + E0


def sphere(center: Mv, radius_squared: sp.Expr) -> Mv:
    """IPNS sphere ``S = P - r^2 einf / 2`` (Table 1, Eqs. 23, 29, 30).

    ``center`` may be a scaled point ``w P``; the sphere is then scaled by ``w``
    too, which leaves its null space unchanged."""
    weight = -(EINF | center).scalar()
    return center - sp.Rational(1, 2) * radius_squared * weight * EINF


def translator(components: Sequence[sp.Expr]) -> Mv:
    """Translator ``T = 1 - t einf / 2`` (Eq. 11)."""
    return 1 - sp.Rational(1, 2) * vector(components) * EINF


def rotor(plane: Mv, cos_half: sp.Expr, sin_half: sp.Expr) -> Mv:
    """Rotor ``R = cos(theta/2) - L sin(theta/2)`` (Eq. 10) for the unit bivector ``L``."""
    return cos_half - plane * sin_half


def dual(a: Mv) -> Mv:
    """Conformal dual ``A* = A I^-1`` (Eq. 7)."""
    return a * _PSEUDOSCALAR_INV


def sandwich(motor: Mv, entity: Mv, reduce: Callable[[sp.Expr], sp.Expr]) -> Mv:
    """Rigid transformation ``Q' = M Q M~`` (Eq. 13), coefficients passed through ``reduce``."""
    return map_coefficients(motor * entity * motor.rev(), reduce)


def map_coefficients(a: Mv, func: Callable[[sp.Expr], sp.Expr]) -> Mv:
    """Apply ``func`` to every blade coefficient of ``a``."""
    out = 0 * E1
    for coef, blade in zip(a.blade_coefs(), _BLADES):
        value = func(sp.expand(coef))
        if value != 0:
            out = out + value * blade
    return out


def components(a: Mv) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """The Euclidean part and the weight ``-einf . a`` of a grade-1 multivector."""
    return (
        *(sp.expand((a | e).scalar()) for e in EUCLID),
        sp.expand(-(EINF | a).scalar()),
    )
