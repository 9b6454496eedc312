"""Ball arithmetic in round-to-nearest doubles: the rounding model of certified tracking.

A ball ``(m, r)`` stands for every real ``x`` with ``|x - m| <= r``.  Each operation
returns a ball that holds every exact result of its operands' members
(:mod:`ppsfda_fast.engine.track_step` builds Krawczyk's operator from them; the C twin is
``src/libppsfda/track.c``, operation for operation).

Rounding.  In round-to-nearest, ``|fl(x) - x| <= u |fl(x)|`` with ``u = 2^-53`` for a
normal result (``x`` and ``fl(x)`` lie in the same binade), plus at most ``2^-1075`` where
it underflows.  So a midpoint's own rounding is ``u |m|``.  A radius is a sum of products
of nonnegative numbers, computed with at most 6 roundings along any path, so the computed
value is at least ``(1 - u)^6`` times the exact one; ``up`` multiplies it by ``BALL_UP =
1 + 2^-50`` (itself rounded: ``(1 + 8u)(1 - u) >= (1 - u)^-6``) and adds ``BALL_ETA``, which
covers every underflow of the few operations behind it.  Products and sums by powers of two
(``2 x``, ``u |m|``) are exact.
"""

from __future__ import annotations

from ppsfda_fast.generated.contracts import BALL_ETA, BALL_UP

Ball = tuple[float, float]

#: the unit roundoff of doubles (half of EPS): |fl(x) - x| <= U |fl(x)| for normal results
U = 2.0**-53


def up(x: float) -> float:
    """An upper bound of the exact value of a nonnegative expression ``x`` computed with
    at most 6 roundings along any path (the module's "Rounding")."""
    return x * BALL_UP + BALL_ETA


def exact(x: float) -> Ball:
    return (x, 0.0)


def add(a: Ball, b: Ball) -> Ball:
    m = a[0] + b[0]
    return (m, up((a[1] + b[1]) + U * abs(m)))


def sub(a: Ball, b: Ball) -> Ball:
    m = a[0] - b[0]
    return (m, up((a[1] + b[1]) + U * abs(m)))


def mul(a: Ball, b: Ball) -> Ball:
    m = a[0] * b[0]
    return (m, up(((abs(a[0]) * b[1] + a[1] * abs(b[0])) + a[1] * b[1]) + U * abs(m)))


def twice(a: Ball) -> Ball:
    """``2 a``, exactly."""
    return (2.0 * a[0], 2.0 * a[1])


def neg(a: Ball) -> Ball:
    return (-a[0], a[1])


def dot3(a: list[Ball], b: list[Ball]) -> Ball:
    """``a0 b0 + a1 b1 + a2 b2``, in that order."""
    return add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))


def mag(a: Ball) -> float:
    """An upper bound of ``|x|`` over the ball."""
    return up(abs(a[0]) + a[1])


def contains_zero(a: Ball) -> bool:
    """Whether 0 may lie in the ball (``|m| <= r``: ``|m|`` is exact)."""
    return abs(a[0]) <= a[1]
