"""Review (rev5): ``tests/runtime/test_review_rev5_tubes.py``'s row at the edge of a tube's
box on the C twin (``track.c``'s ``in_tube``, through ``tests/c/test_track_tubes_c.py``'s
harness): the same ``fl(s - 1/2)`` it had, the same fix (``s - 1/2`` a ball)."""

from __future__ import annotations

from tests.c.test_track_tubes_c import c_tubes  # noqa: F401  (the fixture)
from tests.runtime import test_review_rev5_tubes as review


def test_a_c_tube_rows_box_lies_in_the_box_of_its_own_s(c_tubes):  # noqa: F811
    review.test_a_tube_rows_box_lies_in_the_box_of_its_own_s(impl=c_tubes)


def test_a_c_tube_rows_box_lies_in_the_box_of_its_own_s_where_s_minus_a_half_is_exact(c_tubes):  # noqa: F811
    review.test_a_tube_rows_box_lies_in_the_box_of_its_own_s_where_s_minus_a_half_is_exact(impl=c_tubes)
