"""Exact real numbers ``a + b r1 + c r3 + e r1 r3`` of ``Q(r1, r3)``, ``r1 = sqrt(D1)``, ``r3 = sqrt(D3)``.

The exact path (:mod:`ppsfda_fast.engine.certify`) substitutes an exact rational root ``t2``
of the octic: the branches of ``t1`` (``f1 = 0``) and of ``t3`` (``f2 = 0``) are then the roots
of rational quadratics, ``p +- q sqrt(D)``, and whether a combination solves ``f3 = 0``, or
its Jacobian is singular, is an exact question in ``Q(sqrt(D1), sqrt(D3))``.

Each radicand ``D`` is a positive rational that is not a square (a square root that is
rational is no radical: ``D = 0`` stands for "no radical"), so ``r1`` is irrational and
``p + q r1 = 0`` only when ``p = q = 0``.  An element is ``alpha + beta r3`` with ``alpha``,
``beta`` in ``Q(r1)``; it is zero when ``beta = alpha = 0``, or when ``alpha^2 = D3 beta^2`` in
``Q(r1)`` and ``alpha`` and ``beta`` have opposite signs (``r3 > 0``).  The sign of ``p + q r1``
is exact too: compare ``p^2`` with ``q^2 D1`` (never equal: ``D1`` is not a square).
Only ``+``, ``-`` and ``*`` are needed (the distance equations and their Jacobian).
"""

from __future__ import annotations

from typing import Any

import flint


def rational_sqrt(x: flint.fmpq) -> flint.fmpq | None:
    """The rational square root of ``x >= 0``, or None when it is irrational."""
    num, den = flint.fmpq(x).p, flint.fmpq(x).q
    return flint.fmpq(num.isqrt(), den.isqrt()) if num.is_square() and den.is_square() else None


class Surd:
    """``c[0] + c[1] r1 + c[2] r3 + c[3] r1 r3`` (``c`` rationals) in the field of ``(D1, D3)``."""

    __slots__ = ("c", "D1", "D3")

    def __init__(self, c: tuple, D1: flint.fmpq, D3: flint.fmpq) -> None:
        a0, a1, a3, a13 = (flint.fmpq(x) for x in c)
        zero = flint.fmpq(0)
        # sqrt(0) = 0: a radicand of 0 carries no radical part
        self.c = (a0, a1 if D1 else zero, a3 if D3 else zero, a13 if D1 and D3 else zero)
        self.D1, self.D3 = D1, D3

    def _lift(self, other: Any) -> Surd:
        if isinstance(other, Surd):
            if (other.D1, other.D3) != (self.D1, self.D3):
                raise ValueError("surds of different fields")
            return other
        return Surd((other, 0, 0, 0), self.D1, self.D3)

    def __add__(self, other: Any) -> Surd:
        o = self._lift(other)
        return Surd(tuple(a + b for a, b in zip(self.c, o.c)), self.D1, self.D3)

    __radd__ = __add__

    def __neg__(self) -> Surd:
        return Surd(tuple(-a for a in self.c), self.D1, self.D3)

    def __sub__(self, other: Any) -> Surd:
        return self + (-self._lift(other))

    def __rsub__(self, other: Any) -> Surd:
        return self._lift(other) - self

    def __mul__(self, other: Any) -> Surd:
        o = self._lift(other)
        a0, a1, a3, a13 = self.c
        b0, b1, b3, b13 = o.c
        D1, D3 = self.D1, self.D3
        return Surd(
            (
                a0 * b0 + D1 * a1 * b1 + D3 * a3 * b3 + D1 * D3 * a13 * b13,
                a0 * b1 + a1 * b0 + D3 * (a3 * b13 + a13 * b3),
                a0 * b3 + a3 * b0 + D1 * (a1 * b13 + a13 * b1),
                a0 * b13 + a13 * b0 + a1 * b3 + a3 * b1,
            ),
            D1,
            D3,
        )

    __rmul__ = __mul__

    def __pow__(self, k: int) -> Surd:
        out = self._lift(1)
        for _ in range(k):
            out = out * self
        return out

    def _sign1(self, p: flint.fmpq, q: flint.fmpq) -> int:
        """The sign of ``p + q r1``."""
        sp, sq = (p > 0) - (p < 0), (q > 0) - (q < 0)
        if sq == 0 or sp == sq:
            return sp or sq
        if sp == 0:
            return sq
        return sp if p * p > q * q * self.D1 else sq

    def sign(self) -> int:
        """The exact sign: -1, 0 or 1."""
        a0, a1, a3, a13 = self.c
        alpha, beta = self._sign1(a0, a1), self._sign1(a3, a13)
        if beta == 0:
            return alpha
        if alpha == 0 or alpha == beta:
            return beta or alpha
        # alpha + beta r3 with opposite signs: compare alpha^2 with D3 beta^2 in Q(r1)
        gap = (
            a0 * a0 + self.D1 * a1 * a1 - self.D3 * (a3 * a3 + self.D1 * a13 * a13),
            2 * (a0 * a1 - self.D3 * a3 * a13),
        )
        wider = self._sign1(*gap)
        return alpha if wider > 0 else 0 if wider == 0 else beta

    def is_zero(self) -> bool:
        return self.sign() == 0

    def arb(self) -> flint.arb:
        """An enclosure at the current precision."""
        r1, r3 = flint.arb(self.D1).sqrt(), flint.arb(self.D3).sqrt()
        a0, a1, a3, a13 = (flint.arb(x) for x in self.c)
        return a0 + a1 * r1 + a3 * r3 + a13 * r1 * r3


def quadratic_roots(n: flint.fmpq, b: flint.fmpq, c: flint.fmpq) -> tuple[list[tuple], flint.fmpq]:
    """The real roots of ``n x^2 + b x + c`` (``n > 0``, exact rationals) as ``(p, q)``:
    ``x = p + q sqrt(D)``, and ``D``, the radicand (0 when the roots are rational)."""
    disc = b * b - 4 * n * c
    if disc < 0:
        return [], flint.fmpq(0)
    centre, half = -b / (2 * n), 1 / (2 * n)
    if disc == 0:
        return [(centre, flint.fmpq(0))], flint.fmpq(0)
    root = rational_sqrt(disc)
    if root is not None:
        return [(centre + half * root, flint.fmpq(0)), (centre - half * root, flint.fmpq(0))], flint.fmpq(0)
    return [(centre, half), (centre, -half)], disc
