"""The checks of ``tests/runtime/test_track_tubes.py`` on the C twin's tubes (``track.c``'s
``tube`` and ``in_tube``, through a harness that includes it): the widened family's zeros in
the boxes, rows just outside the widening and rows on another mode refused, a start wider than
the tube.  (The C and Python ticks give the same bits, tubes included:
``tests/c/test_track_step.py``; these catch a bug planted in both alike, or in the C alone
where the families never reach it.)"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from tests.c.test_track_step import HARNESS, TrackTube
from tests.runtime import test_track_tubes as checks

TUBE_HARNESS = (
    HARNESS
    + r"""
int harness_tube(const double *P_a, const double *P_b, const double *u, const double *d, const double *x_a,
                 const double *dx, const double *z, double r, ppsfda_track_tube *tb)
{
    return tube((const double (*)[3])P_a, (const double (*)[3])P_b, (const double (*)[3])u, d, x_a, dx, z, r, tb);
}

/* in_tube into out: t[3], radius, s */
int harness_in_tube(const ppsfda_track_tube *tb, const double *x, const double *P, const double *u, const double *d,
                    const double *z, double s_prev, const double *slope, double *out)
{
    return in_tube(tb, x, (const double (*)[3])P, (const double (*)[3])u, d, z, s_prev, slope, out, out + 3, out + 4);
}
"""
)


class CTubes:
    """``tube`` and ``in_tube`` of ``track.c``, called as the Python twin's."""

    def __init__(self, lib: ctypes.CDLL):
        self.lib = lib

    @staticmethod
    def _doubles(values) -> ctypes.Array:
        flat = np.ascontiguousarray(values, dtype=np.float64).ravel()
        return (ctypes.c_double * len(flat))(*flat)

    def tube(self, P_a, P_b, u, d, x_a, dx, z, r) -> TrackTube | None:
        tb = TrackTube()
        args = (self._doubles(v) for v in (P_a, P_b, u, d, x_a, dx, z))
        return tb if self.lib.harness_tube(*args, ctypes.c_double(r), ctypes.byref(tb)) else None

    def in_tube(self, tb, x, P, u, d, z, s_prev, slope):
        out = (ctypes.c_double * 5)()
        args = (self._doubles(v) for v in (x, P, u, d, z))
        found = self.lib.harness_in_tube(ctypes.byref(tb), *args, ctypes.c_double(s_prev), self._doubles(slope), out)
        return (list(out[:3]), out[3], out[4]) if found else None


@pytest.fixture(scope="module")
def c_tubes(tmp_path_factory) -> CTubes:
    from tests.helpers.c_harness import build_harness

    return CTubes(build_harness(TUBE_HARNESS, tmp_path_factory.mktemp("tube_harness")))


@pytest.mark.parametrize("slot", [0, 1, 2, 3])
def test_the_zeros_of_the_widened_family_lie_in_the_c_tube(c_tubes, slot):
    checks.test_the_zeros_of_the_widened_family_lie_in_the_tube(slot, impl=c_tubes)


@pytest.mark.parametrize("beyond", [1.01, 1.2, 1.5])
def test_a_row_just_outside_the_widening_is_not_continued_in_the_c_tube(c_tubes, beyond):
    checks.test_a_row_just_outside_the_widening_is_not_continued_in_the_tube(beyond, impl=c_tubes)


def test_a_row_whose_newton_lands_on_another_mode_is_not_continued_in_the_c_tube(c_tubes):
    checks.test_a_row_whose_newton_lands_on_another_mode_is_not_continued_in_the_tube(impl=c_tubes)


def test_a_start_wider_than_the_c_tube_gives_none_or_a_box_that_holds_it(c_tubes):
    checks.test_a_start_enclosure_wider_than_the_tube_gives_no_tube_or_a_box_that_holds_it(impl=c_tubes)


def test_the_c_tube_is_the_python_tube(c_tubes):
    """The same tube, field for field, from the same start (the ticks' bit test covers the rest)."""
    py_tube, *_ = checks._built()
    c_tube, *_ = checks._built(c_tubes)
    assert (c_tube.eps, c_tube.rho, *c_tube.guess, *c_tube.v) == (py_tube.eps, py_tube.rho, *py_tube.guess, *py_tube.v)
