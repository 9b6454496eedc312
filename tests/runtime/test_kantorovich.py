"""Kantorovich's test and the classification of zeros (``ppsfda_fast.engine.kantorovich``), and the
same decisions in C, on cases where a fixed tolerance or a loose test would be wrong."""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast import load_mechanism
from ppsfda_fast.engine import kantorovich
from ppsfda_fast.engine.modes import find_modes
from ppsfda_fast.engine.precondition import precondition
from ppsfda_fast.generated.contracts import PATH_DIRECT
from tests.helpers.mechanisms import ENGINES, finder

#: a random design of the sweep (seed 11, row 16633): besides 2 real modes it has a complex
#: pair whose t2 has |Im| = 2.9e-8, decided on the direct path; reported as real, it would
#: be 2 false modes (msolve finds 2 real solutions)
TINY_PAIR = (
    np.array(
        [
            [-0.2249688137641036, -0.04839466918478244, 0.14328360270266466],
            [0.07571906796645667, -0.3255704527856221, 0.08083597856907454],
            [-0.4649212814367929, 0.19466377044832717, 0.09253966260751292],
        ]
    ),
    np.array(
        [
            [-0.8217033967993862, -0.3127843072788783, -0.4764131660737585],
            [0.4086950966129412, -0.5627846919963426, -0.7184996231447309],
            [0.2539737106081286, 0.1238993230431174, -0.9592425720689193],
        ]
    ),
    np.array([0.38037471464899275, 0.7309256798628695, 0.41980451308908306]),
)


@pytest.mark.parametrize("engine", ENGINES)
def test_complex_pair_with_a_tiny_imaginary_part_is_not_real(engine):
    P, u, d = TINY_PAIR
    modes = finder(engine)(P[None], u[None], d[None])
    assert modes.path[0] == PATH_DIRECT  # decided by the balls, not sent to the exact path
    assert modes.n_real[0] == 2
    pair = modes.roots[0, ~modes.real[0]]
    assert np.min(np.abs(pair.imag)) < 1e-7  # the pair is there, off the axis by less than 1e-7


def example2_zeros():
    """The 8 verified zeros of Example 2 in its preconditioned problem."""
    mech = load_mechanism("example2")
    P, u = mech.lines()
    pre = precondition(P[None], u[None], mech.d[None])
    modes = find_modes(P[None], u[None], mech.d[None])
    tau = (modes.passive[0] - pre.shift[0]) / pre.factor[0]
    return pre, tau


def run_test(pre, x):
    k = len(x)
    rep = np.zeros(k, dtype=int)
    return kantorovich.refine(pre.Q[rep], pre.u[rep], pre.d[rep], x, np.zeros(k))


def test_a_point_far_from_every_zero_is_not_verified():
    """Kantorovich's h exceeds 1/2 a tenth of the platform away from a zero: no ball."""
    pre, tau = example2_zeros()
    x = tau + 0.1
    Q, u, d = pre.Q[[0] * 8], pre.u[[0] * 8], pre.d[[0] * 8]
    ok = kantorovich.verify(Q, u, d, x.astype(complex), np.zeros(8)).verified
    assert not ok.any()


def test_balls_hold_their_zero_and_no_other():
    """From starts 1e-3 off, each verified ball holds the known zero, and its uniqueness
    ball none of the 7 others."""
    pre, tau = example2_zeros()
    x, newton, ok, precise, r_exist, r_unique = run_test(pre, (tau + 1e-3).astype(complex))
    assert ok.all() and precise.all()
    assert np.abs(newton - tau).max() <= 1e-14  # the reported points: accepted as accurate
    for k in range(8):
        gaps = np.abs(x[k] - tau).max(axis=1)
        assert gaps[k] <= r_exist[k] + 1e-15
        assert np.all(np.delete(gaps, k) > r_unique[k])
    real, decided = kantorovich.classify(x, r_exist, r_unique)
    assert real.all() and decided.all()


def test_classification_by_the_balls():
    """Real when the mirror image is in the uniqueness ball; not real when |Im| > r_exist;
    undecided in between, whatever the size of |Im|."""
    x = np.array([[1.0 + 1e-12j, 2, 3], [1.0 + 1e-8j, 2, 3], [1.0 + 1e-8j, 2, 3]])
    r_exist = np.array([1e-14, 1e-12, 1e-8])
    r_unique = np.array([1e-3, 1e-9, 1e-8])  # a pair 2e-8 apart: each zero unique only within 1e-8
    real, decided = kantorovich.classify(x, r_exist, r_unique)
    assert real.tolist() == [True, False, False]
    assert decided.tolist() == [True, True, False]


def test_a_displaced_real_zero_is_not_proved():
    """certify_zeros proves what it is given, nothing more: one of Example 1's 8 zeros
    replaced by a point far from every zero (Newton from it does not come back) must make
    the proof fail; a planted bug that skipped the containment test of the real boxes
    'proved' it.  (A zero moved by up to 3 is pulled back by the Newton steps on the
    centre, and then its proof is a proof.)"""
    from ppsfda_fast.engine import certify
    from ppsfda_fast.engine.float_path import float_path

    mech = load_mechanism("example1")
    P, u = mech.lines()
    pre = precondition(P[None], u[None], mech.d[None])
    zeros, _ = float_path(pre, np.arange(1), False)
    t = zeros.x[0] * pre.factor[0] + pre.shift[0]
    assert certify.certify_zeros(P, u, mech.d, t, zeros.real[0]) is not None
    k = int(np.flatnonzero(zeros.real[0])[0])
    moved = t.copy()
    moved[k] = [9.88646821388372, -24.905396771143298, 22.32324183227521]
    assert certify.certify_zeros(P, u, mech.d, moved, zeros.real[0]) is None
    moved[k] = t[k].real + 1e-3
    assert certify.certify_zeros(P, u, mech.d, moved, zeros.real[0]) is not None
