"""Review (rev5): the Python twin had no ``held`` check; since fixed (``Ticks.held``, as
``tube_holds``), and the test below, an xfail then, passes.  What the review found:
``ts.tick`` continued in the tube of ``ticks`` whatever start it was given, where
``ppsfda_track_step`` drops a tube whose state was changed by hand (``tube_holds``:
``held_inputs``, ``held_passive``, ``held_radius``).

``in_tube`` links the new row to the tube's last row (its ``s_prev``), not to the start
``(x0, z, r)`` the tick is asked to continue: ``x0`` is not read, ``r`` is not read, ``z`` only
seeds Newton.  So a caller of ``ts.tick`` whose start is not the row ``ticks`` was left at
gets a row proved to continue the tube's last row, reported as the continuation of its own
start; C proves it from the start given (a fresh tube or the step).

Reproducer: Example 1 along the bench's trajectory, 19 ticks in both twins (a tube proved),
then the start's radius doubled by hand (a weaker premise, still true) before tick 20.  C
drops the tube and proves the row from the start given; Python continues in the old tube:
the radii differ.  The control: the same ticks without the edit agree bit for bit
(``tests/c/test_track_step.py``'s fine trajectory too).  (Planted fix: ``Ticks`` keeping the
row it was left at, ``(x1, t, radius)``, and ``tick`` dropping the tube when its start is
another, as ``tube_holds``, turns the xfail into a pass.)
"""

from __future__ import annotations

import ctypes

import numpy as np

from ppsfda_fast import load_mechanism
from ppsfda_fast.engine import track_step as ts
from tests.c.test_track_step import TrackResult, TrackState, _fastmodes, bits, design_of, starts
from tests.helpers.mechanisms import smooth_loop

MECH = load_mechanism("example1")
EDIT = 20  # the tick whose start is edited


def _lines(x) -> np.ndarray:
    return MECH.lines(np.asarray(x, dtype=float))[0]


def _both(factor: float) -> tuple[list, list]:
    """C and Python ticks along 29 rows, the start's radius times ``factor`` before tick
    ``EDIT``: (continued, travels, radius) of each."""
    path = smooth_loop(MECH, 100000)[:30]
    t0 = starts(MECH, path[0])[0]
    design, library, state = design_of(MECH), ctypes.CDLL(_fastmodes().__file__), TrackState()
    x = lambda row: (ctypes.c_double * 3)(*row)  # noqa: E731
    assert library.ppsfda_track_start(ctypes.byref(design), x(path[0]), x(t0), ctypes.byref(state)) == 0
    c_out, py_out = [], []
    for k in range(1, len(path)):
        if k == EDIT:
            state.radius *= factor
        res = TrackResult()
        status = library.ppsfda_track_step(ctypes.byref(design), ctypes.byref(state), x(path[k]), ctypes.byref(res))
        c_out.append((status == 0, list(res.passive), res.radius))
    P, u = MECH.lines(path)
    ticks, t, r = ts.Ticks(), [float(v) for v in t0], ts.enclose(P[0], u[0], MECH.d, t0)
    for k in range(1, len(path)):
        if k == EDIT:
            r *= factor
        got = ts.tick(path[k - 1].tolist(), path[k].tolist(), P[k - 1], P[k], u[k], MECH.d, t, r, ticks, _lines)
        py_out.append((got.continued, got.t, got.radius))
        t, r = got.t, got.radius
    return c_out, py_out


def _agree(c_out: list, py_out: list) -> None:
    for k, (c, p) in enumerate(zip(c_out, py_out), 1):
        assert c[0] == p[0] and bits(c[1]) == bits(p[1]) and bits(c[2]) == bits(p[2]), (k, c, p)


def test_a_start_edited_by_hand_gives_the_same_bits_in_both_twins():
    _agree(*_both(2.0))


def test_ticks_without_an_edit_give_the_same_bits_in_both_twins():
    _agree(*_both(1.0))
