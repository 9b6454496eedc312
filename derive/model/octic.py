"""From ``B1 . B1 = 0`` to the octic in ``t2`` (paper Eqs. 34-37).

Eq. 34 expands to Eq. 35, ``a1 k3^2 + a2 k3 + a3 = 0``, with ``k3^2 = q(t2)``
(Eq. 28).  The printed Eq. 36 is garbled; the squaring that removes ``k3`` is
``(a1 q + a3)^2 - a2^2 q = 0`` (README, "Where the paper disagrees"), an octic in ``t2`` (Eq. 37) once its
content, the factor free of ``t2``, is divided out.

Polynomials are reduced modulo ``s_i^2 + c_i^2 = 1`` to the normal form of
degree at most one in each ``c_i`` (the smallest of the two normal forms).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import sympy as sp
from sympy import QQ
from sympy.polys.rings import PolyElement, ring


class TrigRing:
    """Polynomials over QQ in ``t2``, the design symbols and ``extra`` ones (``k3``),
    reduced by ``c_i^2 = 1 - s_i^2``."""

    def __init__(
        self,
        t2: sp.Symbol,
        design: Sequence[sp.Symbol],
        angles: Sequence[tuple[sp.Symbol, sp.Symbol]],
        extra: Sequence[sp.Symbol] = (),
    ):
        self.symbols = (t2, *design, *extra)
        self.ring, *gens = ring(self.symbols, QQ)
        index = {s: g for s, g in zip(self.symbols, gens)}
        self.ideal = [index[c] ** 2 + index[s] ** 2 - 1 for c, s in angles]

    def reduce(self, expr: sp.Expr) -> PolyElement:
        """``expr`` in normal form modulo ``s_i^2 + c_i^2 = 1``."""
        return self.ring(sp.expand(expr)).rem(self.ideal)

    def coefficients_in_t2(self, poly: PolyElement) -> list[PolyElement]:
        """``[a0, ..., an]`` with ``poly = sum a_k t2^k``."""
        degree = max((m[0] for m in poly.monoms()), default=0)
        coeffs = [self.ring.zero] * (degree + 1)
        for monom, coef in poly.terms():
            coeffs[monom[0]] += self.ring({(0, *monom[1:]): coef})
        return coeffs


def squared_octic(a1: PolyElement, a2: PolyElement, a3: PolyElement, q: PolyElement) -> PolyElement:
    """``(a1 q + a3)^2 - a2^2 q``: Eq. 35 with its odd part in ``k3`` squared away (Eqs. 36-37)."""
    return (a1 * q + a3) ** 2 - a2**2 * q


def primitive_monic(ctx: TrigRing, poly: PolyElement) -> list[PolyElement]:
    """``[a0, ..., a8]`` of Eq. 37: the content (gcd of the coefficients in ``t2``)
    divided out, scaled so that ``a8 = 1`` when the leading coefficient is a constant."""
    coeffs = ctx.coefficients_in_t2(poly)
    content = functools.reduce(lambda a, b: a.gcd(b), coeffs)
    coeffs = [c.quo(content) for c in coeffs]
    lead = coeffs[-1]
    if lead.is_ground:
        coeffs = [c.quo_ground(lead.LC) for c in coeffs]
    return [ctx.ring(c.rem(ctx.ideal)) for c in coeffs]
