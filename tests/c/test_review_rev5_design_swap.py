"""Review (rev5): a state's tube was not bound to the design it was proved for, and the twins
parted there; since fixed (the tube keeps its fixed axes ``u`` and sides ``d`` and holds only
for a design with the same, in both twins), and the test below, an xfail then, passes and
checks that every tick leaves a tube of the axes it ticked with.  What the review found:

``ppsfda_track_tube`` keeps the proof's sides, ``uu`` (the bounds of ``|u_a . u_b|`` of the
design that proved it) and ``held_*`` (the state it holds for), but neither the axes ``u`` nor
the sides ``d``: a state ticked with another design keeps its tube, the rows whose lines stay
in it are continued by a proof made for the other equations.  In C the row's point test
then runs with the new design's ``u`` and ``d`` but the tube's ``uu`` (``point_segment``
copies ``tb->uu``), so its ``|Jy|`` bound is of the old axes (an upper bound of nothing for the
new ones); ``ts.in_tube`` takes the row's own (``segment(P, P, u, d)``).

Reproducer: Example 1 along the bench's trajectory, 19 ticks with its design (a tube proved),
then ticks with the same design but ``z_0`` turned by 1e-3 about the vertical (``w``, ``A``,
``d`` kept: the same lines, so the rows stay in the tube).  Every tick is continued in a
tube in both twins, and at tick 24 the radii differ in the last bit (C 8.855555479032273e-14,
Python 8.855555479032274e-14); with the turn at 1e-9 and 1e-6 the twins agree.  The control: the
same ticks with one design throughout agree bit for bit.  (Planted fix: ``point_segment``
bounding ``|u_a . u_b|`` from the row's ``u`` by ``dot_bound``, as Python, turns the xfail
into a pass; the tube's proof is still of the old design's equations.)
"""

from __future__ import annotations

import ctypes

import numpy as np

from ppsfda_fast import load_mechanism
from ppsfda_fast.engine import track_step as ts
from tests.c.test_track_step import TrackResult, TrackState, _fastmodes, bits, design_of, starts
from tests.helpers.c_harness import Design
from tests.helpers.mechanisms import smooth_loop

MECH = load_mechanism("example1")
SWAP = 20  # the first tick with the other design


def _turned(angle: float) -> np.ndarray:
    """The passive axes with ``z_0`` turned by ``angle`` about the vertical (unit)."""
    _, z = MECH.axes()
    out = z.copy()
    out[0] = z[0] * np.cos(angle) + np.cross([0.0, 0.0, 1.0], z[0]) * np.sin(angle)
    return out / np.linalg.norm(out, axis=1)[:, None]


def _both(angle: float) -> tuple[list, list]:
    """The C ticks (``ppsfda_track_step``) and the Python ticks (``ts.tick``) along 29 rows,
    the design's axes ``z`` turned by ``angle`` from tick ``SWAP`` on: (status, travels,
    radius) of each."""
    path = smooth_loop(MECH, 100000)[:30]
    t0 = starts(MECH, path[0])[0]
    w, z = MECH.axes()
    zb = _turned(angle)
    flat = lambda a: (ctypes.c_double * a.size)(*np.ravel(a))  # noqa: E731
    first, other = design_of(MECH), Design(flat(MECH.A), flat(w), flat(zb), flat(MECH.d), 0, 0)
    library, state = ctypes.CDLL(_fastmodes().__file__), TrackState()
    x = lambda row: (ctypes.c_double * 3)(*row)  # noqa: E731
    assert library.ppsfda_track_start(ctypes.byref(first), x(path[0]), x(t0), ctypes.byref(state)) == 0
    c_out, py_out = [], []
    for k in range(1, len(path)):
        res = TrackResult()
        design = first if k < SWAP else other
        status = library.ppsfda_track_step(ctypes.byref(design), ctypes.byref(state), x(path[k]), ctypes.byref(res))
        c_out.append((status == 0, list(res.passive), res.radius))
        if status == 0:  # the tube the tick leaves is one of the design it ticked with
            assert list(state.tube.u) == list(np.ravel(z if k < SWAP else zb)), k
    P, u = MECH.lines(path)
    assert np.array_equal(u[0], z)
    ticks, t, r = ts.Ticks(), [float(v) for v in t0], ts.enclose(P[0], u[0], MECH.d, t0)
    for k in range(1, len(path)):
        axes = u[k] if k < SWAP else zb
        got = ts.tick(path[k - 1].tolist(), path[k].tolist(), P[k - 1], P[k], axes, MECH.d, t, r, ticks, _lines)
        py_out.append((got.continued, got.t, got.radius))
        assert ticks.tube is None or ticks.tube.seg.u == np.asarray(axes, float).tolist(), k
        t, r = got.t, got.radius
    return c_out, py_out


def _lines(x) -> np.ndarray:
    return MECH.lines(np.asarray(x, dtype=float))[0]


def _agree(c_out: list, py_out: list) -> None:
    for k, (c, p) in enumerate(zip(c_out, py_out), 1):
        assert c[0] == p[0] and bits(c[1]) == bits(p[1]) and bits(c[2]) == bits(p[2]), (k, c, p)


def test_a_state_ticked_with_other_axes_gives_the_same_bits_in_both_twins():
    _agree(*_both(1e-3))


def test_one_design_throughout_gives_the_same_bits_in_both_twins():
    _agree(*_both(0.0))
