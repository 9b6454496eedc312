"""Findings of the review of certified tracking, C side (issue 20; the reproducers of
``findings/`` in the review's worktree), each fixed and held here:

- 05: the binding's ``track_inputs`` ran ``ppsfda_track_inputs`` with ``stop = NULL``, so
  Ctrl-C waited for the whole trajectory.  It now runs in a worker thread while the calling
  thread watches for signals, as ``solve_inputs`` (fastmodes.c's ``run_watched``): a handler
  that raises stops the steps within ``STOP_ROWS`` rows, the later rows are
  ``TRACK_NOT_RUN``, and the exception propagates.
- 02: ``ppsfda_track_step`` answered NaN, infinite or huge inputs with
  ``TRACK_NEEDS_EXACT`` after two full solves.  Inputs not finite or beyond
  ``MAX_MAGNITUDE`` (as ``api``'s ``as_inputs``), or whose lines are not finite, are now
  ``TRACK_OUT_OF_RANGE`` before any solve, the state left as it was; a stalled step whose
  end the float solve cannot compute at all (``ROW_NOT_FINITE``, ``ROW_PARALLEL``: the
  exact path cannot count those either) is ``TRACK_UNDECIDED``, not ``TRACK_NEEDS_EXACT``.
"""

from __future__ import annotations

import ctypes
import math
import signal
from fractions import Fraction

import numpy as np
import pytest

from ppsfda_fast import load_mechanism
from ppsfda_fast.api.track import _steps_numpy, track
from ppsfda_fast.engine import compiled
from ppsfda_fast.engine import track_step as ts
from ppsfda_fast.generated.contracts import (
    MAX_MAGNITUDE,
    TRACK_CONTINUED,
    TRACK_NOT_RUN,
    TRACK_OUT_OF_RANGE,
    TRACK_UNDECIDED,
)
from ppsfda_fast.model.mechanism import Mechanism
from tests.c.test_track_step import TrackResult, TrackState, _fastmodes, starts
from tests.helpers.c_harness import Design

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="the C extension is not built")


def _smooth_rows(n: int) -> np.ndarray:
    """Example 1's inputs along a smooth closed trajectory of ``n`` rows (every step continues)."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return np.array([5.0, 5.0, 5.0]) + np.array([1.5, 1.0, 0.8]) * np.sin(2 * np.pi * np.array([3, 5, 2]) * s)


# -- 05: Ctrl-C during the C tracking call -----------------------------------------------------


def test_a_signal_handler_that_raises_stops_the_c_track_call_within_its_rows() -> None:
    """The binding's call on 300000 rows, SIGALRM 20 ms into it (its handler raises
    KeyboardInterrupt): the exception propagates and the rows after the stop are
    ``TRACK_NOT_RUN``, so the C loop saw the flag; with ``stop = NULL`` every row was
    continued and the exception came only after the call."""
    mech = load_mechanism("example1")
    x = _smooth_rows(300_000)
    t0 = starts(mech, x[0])[0]
    P, u = mech.lines(x[0])
    r0 = ts.enclose(P, u, mech.d, t0)
    rows = np.ascontiguousarray(x[1:])
    out = {name: np.empty((len(rows), *shape), dtype) for name, (shape, dtype) in compiled.TRACK_FIELDS.items()}
    design = compiled._design(mech)

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    try:
        with pytest.raises(KeyboardInterrupt):
            signal.setitimer(signal.ITIMER_REAL, 0.02)
            _fastmodes().track_inputs(*design, x[0], t0, r0, rows, *out.values())
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
    status = out["status"]
    stepped = int(np.count_nonzero(status != TRACK_NOT_RUN))
    assert stepped < len(rows)  # stopped: the rest not run
    assert np.all(status[:stepped] == TRACK_CONTINUED) and np.all(status[stepped:] == TRACK_NOT_RUN)
    assert np.all(np.isnan(out["radius"][stepped:]))


def test_the_track_call_without_a_signal_runs_every_row_as_before() -> None:
    """The worker thread changes nothing of the results: the same bits as the Python steps
    (the NumPy engine's, tubes and all)."""
    mech = load_mechanism("example1")
    x = _smooth_rows(40)
    t0 = starts(mech, x[0])[0]
    P, u = mech.lines(x)
    r0 = ts.enclose(P[0], u[0], mech.d, t0)
    got = compiled.track_steps(mech, x[0], t0, r0, x[1:])
    want = _steps_numpy(mech, x, t0, r0, None)
    assert np.all(want.status == TRACK_CONTINUED) and np.all(got["status"] == TRACK_CONTINUED)
    assert (
        got["passive"].tobytes() == want.passive[1:].tobytes() and got["radius"].tobytes() == want.radius[1:].tobytes()
    )


# -- 02: inputs out of range, refused before any solve -----------------------------------------


@pytest.fixture(scope="module")
def library() -> ctypes.CDLL:
    return ctypes.CDLL(_fastmodes().__file__)


def _design(A: np.ndarray, w: np.ndarray, z: np.ndarray, d: np.ndarray) -> Design:
    flat = lambda a: (ctypes.c_double * a.size)(*np.ravel(a))  # noqa: E731
    return Design(flat(A), flat(w), flat(z), flat(d), 0, 0)


def _vector(x) -> ctypes.Array:
    return (ctypes.c_double * 3)(*x)


def _started(library) -> tuple[Design, TrackState]:
    """Example 1's design and a track state started at mode 0 of its inputs."""
    mech = load_mechanism("example1")
    w, z = mech.axes()
    t0 = starts(mech, mech.inputs)[0]
    design = _design(mech.A, w, z, mech.d)
    state = TrackState()
    assert library.ppsfda_track_start(ctypes.byref(design), _vector(mech.inputs), _vector(t0), ctypes.byref(state)) == 0
    return design, state


@pytest.mark.parametrize(
    "end",
    [[np.nan, 5, 5], [5, np.inf, 5], [5, 5, -np.inf], [1e300, 5, 5], [5, -2 * MAX_MAGNITUDE, 5]],
    ids=str,
)
def test_a_tick_to_inputs_out_of_range_is_refused_and_holds_the_state(library, end) -> None:
    design, state = _started(library)
    before, out = bytes(state), TrackResult()
    status = library.ppsfda_track_step(ctypes.byref(design), ctypes.byref(state), _vector(end), ctypes.byref(out))
    assert status == out.status == TRACK_OUT_OF_RANGE
    assert bytes(state) == before  # the controller holds its pose
    assert (out.s, out.substeps, out.radius, list(out.passive)) == (0.0, 0, state.radius, list(state.passive))
    assert np.all(np.isnan([*out.t, *out.l, *out.B, out.residual]))


def test_inputs_at_max_magnitude_are_stepped_not_refused(library) -> None:
    """The refusal's edge: |x| = MAX_MAGNITUDE is in range (stepped: it does not continue, and
    is not OUT_OF_RANGE)."""
    design, state = _started(library)
    out = TrackResult()
    status = library.ppsfda_track_step(
        ctypes.byref(design), ctypes.byref(state), _vector([MAX_MAGNITUDE, 5, 5]), ctypes.byref(out)
    )
    assert status not in (TRACK_CONTINUED, TRACK_OUT_OF_RANGE)


def test_a_trajectory_stops_at_its_first_row_out_of_range() -> None:
    """ppsfda_track_inputs: the rows before are continued, the row out of range is
    ``TRACK_OUT_OF_RANGE`` at s = 0 with the last state's enclosure, the rest not run."""
    mech = load_mechanism("example1")
    x = _smooth_rows(12)
    x[7, 1] = np.nan
    t0 = starts(mech, x[0])[0]
    P, u = mech.lines(x[0])
    r0 = ts.enclose(P, u, mech.d, t0)
    got = compiled.track_steps(mech, x[0], t0, r0, x[1:])
    assert list(got["status"]) == [TRACK_CONTINUED] * 6 + [TRACK_OUT_OF_RANGE] + [TRACK_NOT_RUN] * 4
    assert got["s"][6] == 0.0 and got["substeps"][6] == 0
    assert got["passive"][6].tobytes() == got["passive"][5].tobytes() and got["radius"][6] == got["radius"][5]


def test_a_stalled_step_whose_end_has_parallel_axes_is_undecided_not_needs_exact(library) -> None:
    """All three axes parallel: the Jacobian is singular everywhere (the platform slides), the
    step stalls and both ends' solves are ROW_PARALLEL, whose modes no exact path counts:
    UNDECIDED, not NEEDS_EXACT."""
    mech = load_mechanism("example1")
    w, z = mech.axes()
    design = _design(mech.A, w, np.array([z[0], z[0], z[0]]), mech.d)
    t0 = starts(mech, mech.inputs)[0]
    state = TrackState(_vector(mech.inputs), _vector(t0), 1e-9)
    out = TrackResult()
    x1 = _vector(mech.inputs + [0.01, -0.02, 0.005])
    assert (
        library.ppsfda_track_step(ctypes.byref(design), ctypes.byref(state), x1, ctypes.byref(out)) == TRACK_UNDECIDED
    )


# -- 03: the step in scaled units ------------------------------------------------------------


def _example1_scaled(f: float) -> Mechanism:
    base = load_mechanism("example1")
    return Mechanism(A=base.A * f, Z=base.Z, gamma=base.gamma, d=base.d * f, inputs=base.inputs * f, X=base.X)


@pytest.mark.parametrize("f", [2.0**400, 2.0**-400, 1e120, 1e-120], ids=lambda f: f"{f:.3g}")
def test_example1_scaled_far_tracks_certified_as_unscaled(f: float) -> None:
    """Example 1 scaled by ``f``: every step certified, the C steps and the Python steps
    from the same start the same bits, and the poses those of the unscaled track times
    ``f`` (for a power of two the two proved enclosures, ``t +- radius``, must meet: both
    hold the same zero).  Unscaled units failed at step 0 (the adjugate's overflow,
    BALL_ETA at tiny scales)."""
    path = _smooth_rows(24)
    want = track(load_mechanism("example1"), path, start_index=0, engine="compiled")
    mech, scaled = _example1_scaled(f), path * f
    got = track(mech, scaled, start_index=0, engine="compiled")
    assert want.lost_at is None and got.lost_at is None and bool(np.all(got.certified))
    P, u = mech.lines(scaled)
    t0 = got.t[0]
    r0 = ts.enclose(P[0], u[0], mech.d, t0)
    assert r0 is not None and compiled.track_start(mech, scaled[0], t0) == r0
    steps = compiled.track_steps(mech, scaled[0], t0, r0, scaled[1:])
    t, r = [float(x) for x in t0], r0
    for k in range(1, len(scaled)):
        step = ts.step(ts.segment(P[k - 1], P[k], u[k], mech.d), t, r)
        assert (
            step.continued and steps["status"][k - 1] == TRACK_CONTINUED and steps["substeps"][k - 1] == step.substeps
        )
        assert (
            steps["passive"][k - 1].tobytes() == np.asarray(step.t).tobytes() and steps["radius"][k - 1] == step.radius
        )
        t, r = step.t, step.radius
    assert steps["passive"].tobytes() == got.t[1:].tobytes() and steps["radius"].tobytes() == got.radius[1:].tobytes()
    assert np.allclose(got.t / f, want.t, rtol=1e-9, atol=0.0) and np.allclose(got.B / f, want.B, rtol=1e-9)
    if math.frexp(f)[0] == 0.5:  # a power of two: the mechanism is scaled exactly
        gap = np.abs(got.t - f * want.t).max(axis=1)
        assert np.all(gap <= (got.radius + f * want.radius) * (1 + 1e-9))


def test_rescale_covers_the_rounding_of_subnormal_results() -> None:
    """``_rescale``'s claim, against exact rationals: the radius returned is at least
    ``2^e r`` plus the largest rounding of ``2^e t``, where results fall subnormal."""
    rng = np.random.default_rng(20)
    widened = 0
    for _ in range(3000):
        e = int(rng.integers(-80, 81))
        t = [float(x) for x in rng.standard_normal(3) * 2.0 ** rng.integers(-1060, -960, 3).astype(float)]
        r = float(abs(rng.standard_normal()) * 2.0 ** float(rng.integers(-1060, -960)))
        out, radius = ts._rescale(t, r, e)
        exact = [Fraction(x) * Fraction(2) ** e for x in t]
        need = Fraction(r) * Fraction(2) ** e + max(abs(Fraction(o) - x) for o, x in zip(out, exact))
        assert Fraction(radius) >= need, (t, r, e)
        widened += radius != math.ldexp(r, e)
    assert widened > 100  # the inexact case was met
