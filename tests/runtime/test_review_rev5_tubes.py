"""Review (rev5): a tube row's box was checked at ``fl(s - 1/2)``, not at the row's ``s``;
since fixed (``in_tube`` takes ``s - 1/2`` as a ball), and the test below, an xfail then,
passes in both twins.  What the review found:

``in_tube`` (both twins: ``track_step.in_tube``, ``track.c``'s ``in_tube``) tests the row's
side offsets at its ``s`` and then its enclosure against the tube's box by
``_offset(guess, s - 0.5, v, t)``, the ball of ``guess + h v - t`` with ``h`` taken as an
exact double.  For ``s < 1/4`` the difference ``s - 0.5`` is not always a double (Sterbenz
covers ``s`` in ``[1/4, 1]`` only): ``h = fl(s - 1/2)`` is off by up to ``2^-55``, and that
error times ``|v|`` is accounted nowhere ("Rounding": only the product's and the sums'
roundings are).  So the box checked is ``X(1/2 + h)``, a box displaced from ``X(s)`` by
``(h - (s - 1/2)) v``, while the family's offset ``E`` was bounded at ``s``: neither the
row's box in ``X(s)`` nor its sides within ``eps`` of ``Q_k(1/2 + h)`` is proved.

The gap is one rounding (about ``2^-55 |v|``, ``1e-17`` for the bench's tubes, whose
``rho`` is far larger), so the rows of the trajectories tried never sit that close to a
box's edge; the test below puts rows there.  A tube of the bench's trajectory (proved) with
its fields edited to place a row's Newton point at the edge: the side test with a large
``eps``, ``x_a`` and ``dx`` chosen so that the row's ``s`` is ``< 1/4`` (a full-precision
double), and ``guess``, ``v`` (``1e8`` in one coordinate), ``rho`` so that ``in_tube``'s
bound is met with equality.  ``in_tube`` continues those rows, and for some of them the exact
distance of the point from the centre of ``X(s)`` (rationals, at the row's own ``s``) plus
the radius exceeds ``rho`` (by 3.7e-9 here, about ``2^-55 |v|``): the box reported is not
inside ``X(s)``.  The control: rows with ``s`` in ``[1/4, 1)``, where ``s - 1/2`` is exact,
all lie inside.  (Planted fix, by the review: ``s = 0.5 + (s - 0.5)`` in ``in_tube``, which makes
``s - 1/2`` exact, turned the xfail into a pass; the fix kept bounds the rounding instead.  The
edge rows are placed by ``in_tube``'s own bound, the ball of ``s - 1/2`` included.)
"""

from __future__ import annotations

import ctypes
import dataclasses
from fractions import Fraction

import numpy as np

from ppsfda_fast.engine import track_step as ts
from ppsfda_fast.engine.balls import exact, up
from tests.runtime import test_track_tubes as checks


def _edited(tb, **fields):
    """``tb`` (a Python ``Tube`` or a C ``ppsfda_track_tube``) with ``fields`` replaced."""
    if dataclasses.is_dataclass(tb):
        return dataclasses.replace(tb, **fields)
    out = type(tb)()
    ctypes.memmove(ctypes.byref(out), ctypes.byref(tb), ctypes.sizeof(tb))
    for name, value in fields.items():
        if isinstance(value, list):
            getattr(out, name)[:] = value
        else:
            setattr(out, name, value)
    return out


def _edge_rows(impl, low: float, high: float, margin: float, tries: int = 200) -> tuple[Fraction, int]:
    """Rows of the bench's trajectory put at the edge of tubes edited so that the row's ``s``
    (the one ``in_tube`` returns) is in ``[low, high)`` and its point meets, in coordinate 0
    (``v`` large there), the bound of a box check at ``fl(s - 1/2)`` taken as exact, times
    ``1 + margin``: the largest excess of a box ``impl.in_tube`` reports over ``X(s)`` in that
    coordinate, exact distance plus radius less ``rho`` (rationals; at most 0 when every box
    lies inside), and how many it continued."""
    tb, _, _, u, z, path = checks._built(impl)
    x = path[301].tolist()
    P = checks._lines(x)
    rng = np.random.default_rng(3)
    worst, continued = Fraction(-1), 0
    for _ in range(tries):
        target = float(rng.uniform(low, high))
        # dx = (1, 0, 0), dx2 = 3: in_tube's s = (x_0 - x_a_0) / 3, a full-precision double
        wide = _edited(tb, eps=1e6, x_a=[x[0] - 3.0 * target, x[1], x[2]], dx=[1.0, 0.0, 0.0], dx2=3.0, rho=1e300)
        got = impl.in_tube(wide, x, P, u, checks.MECH.d, z, 0.0, [0.0, 0.0, 0.0])
        assert got is not None
        t, radius, s = got
        h = s - 0.5  # rounded, as in_tube formed it before the fix
        v = [float(rng.uniform(1.0, 2.0)) * 1e8, 1.0, 1.0]
        guess = [t[a] - h * v[a] for a in range(3)]
        ahead = ts._offset(guess, exact(h), v, t)
        rho = max(up(ahead[a] + radius) for a in range(3)) * (1.0 + margin)
        again = impl.in_tube(_edited(wide, guess=guess, v=v, rho=rho), x, P, u, checks.MECH.d, z, 0.0, [0.0] * 3)
        if again is None:
            continue  # refused: nothing claimed
        assert again[0] == t and again[2] == s
        continued += 1
        centre = Fraction(guess[0]) + (Fraction(s) - Fraction(1, 2)) * Fraction(v[0])
        worst = max(worst, abs(Fraction(t[0]) - centre) + Fraction(radius) - Fraction(rho))
    return worst, continued


def test_a_tube_rows_box_lies_in_the_box_of_its_own_s(impl=checks.PYTHON):
    """At the edge, with ``s < 1/4``: a row continued has its box inside ``X(s)``."""
    assert _edge_rows(impl, 0.0, 0.25, 0.0)[0] <= 0


def test_a_tube_rows_box_lies_in_the_box_of_its_own_s_where_s_minus_a_half_is_exact(impl=checks.PYTHON):
    """The control, inside the edge (its bound doubled; ``s - 1/2`` exact): every row continued, inside."""
    worst, continued = _edge_rows(impl, 0.25, 1.0, 1.0)
    assert worst <= 0 and continued == 200
