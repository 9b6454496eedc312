"""The certified step in C (``src/libppsfda/track.c``: ``ppsfda_track_start``,
``ppsfda_track_step``, ``ppsfda_track_inputs``) against its Python reference
(:mod:`ppsfda_fast.engine.track_step`), bit for bit.

On every step of each family (Example 1 along random smooth trajectories, coarse steps of
scale 1 and 3, the turning paths past its fold, the fold path itself, Example 2 on the
CGA base, Example 1 with the t joints actuated, Example 1 far from the origin) the C
step and the Python step give the same outcome: continued or not, the number of
sub-steps, the ``s`` reached, the travels and the radius, as the same doubles.  The
first step not continued is the C batch's last one stepped (the rest ``TRACK_NOT_RUN``);
across the fold it is ``TRACK_FOLD``, at the segment where the verified solves lose two
real modes.  The C calls refuse NULL pointers (``PPSFDA_CALL_NULL``) and axes that are not
unit (``PPSFDA_CALL_NOT_UNIT``).
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from ppsfda_fast import load_mechanism
from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.engine import compiled
from ppsfda_fast.engine import track_step as ts
from ppsfda_fast.generated.contracts import (
    CALL_NOT_UNIT,
    CALL_NULL,
    TRACK_CONTINUED,
    TRACK_FOLD,
    TRACK_NEEDS_EXACT,
    TRACK_NOT_RUN,
    TRACK_OUT_OF_RANGE,
    TRACK_UNDECIDED,
)
from ppsfda_fast.model.mechanism import Mechanism, mechanism_from_dict
from tests.helpers.c_harness import Design
from tests.helpers.mechanisms import T_ACTUATED, smooth_loop

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="the C extension is not built")

#: Example 1's fold path (l2 = l3 = 5): slots 0 and 1 meet between rows 19 and 20
FOLD_PATH = np.column_stack([np.linspace(12.9, 13.2, 31), np.full(31, 5.0), np.full(31, 5.0)])
FOLD_STEP = 20


def far_from_origin() -> Mechanism:
    """Example 1 with its base moved 1000 away: large lines, sides of 10."""
    m = load_mechanism("example1")
    return Mechanism(A=m.A + [1000.0, -700.0, 400.0], Z=m.Z, gamma=m.gamma, d=m.d, inputs=m.inputs, X=m.X)


def smooth(x0: np.ndarray, rng: np.random.Generator, steps: int, amplitude: float) -> np.ndarray:
    """A smooth trajectory from ``x0``: a random sum of two sines per input, ``steps`` steps."""
    s = np.linspace(0.0, 1.0, steps + 1)[:, None]
    a, b = rng.uniform(-amplitude, amplitude, (2, 3))
    f = rng.uniform(0.5, 2.0, 3)
    return x0 + a * np.sin(2 * np.pi * f * s) + b * (1 - np.cos(np.pi * s))


def coarse(x0: np.ndarray, scale: float, steps: int = 6) -> np.ndarray:
    """Steps of ``scale`` along a fixed direction of the inputs (Example 1's tests' step)."""
    return x0 + scale * np.arange(steps + 1)[:, None] * np.array([1.0, -0.5, 0.3]) / steps * 3


def turning(steps: int, top: float) -> np.ndarray:
    """l1 from 12.9 up to ``top`` and back (l2 = l3 = 5): two modes come close near the fold."""
    up = np.linspace(12.9, top, steps + 1)
    l1 = np.r_[up, up[-2::-1]]
    return np.column_stack([l1, np.full_like(l1, 5.0), np.full_like(l1, 5.0)])


def starts(mech: Mechanism, x0: np.ndarray) -> np.ndarray:
    """The passive travels of every real mode at ``x0`` (verified solve)."""
    row = solve_batch(mech, x0[None])
    t, l = row.t[0], row.l[0]
    passive = l if mech.actuated == "t" else t
    return passive[np.all(np.isfinite(passive), axis=1)]


def python_track(mech: Mechanism, path: np.ndarray, t0: np.ndarray, r0: float) -> list[ts.StepOutcome]:
    """The Python ticks (:func:`ts.tick`, tubes and all) row to row until the first not continued."""
    return [step for step, _ in python_ticks(mech, path, t0, r0)]


def python_ticks(mech: Mechanism, path: np.ndarray, t0: np.ndarray, r0: float) -> list[tuple[ts.StepOutcome, tuple]]:
    """:func:`python_track`'s steps, each with the tube it leaves (:func:`tube_fields`)."""
    P, u = mech.lines(path)
    x, ticks = path.tolist(), ts.Ticks()
    t, r, out = [float(v) for v in t0], float(r0), []
    for k in range(1, len(path)):
        got = ts.tick(x[k - 1], x[k], P[k - 1], P[k], u[k], mech.d, t, r, ticks, lambda xb: mech.lines(np.array(xb))[0])
        tb = ticks.tube
        fields = () if tb is None else (tb.eps, tb.rho, *tb.guess, *tb.v, ticks.s_prev, ticks.rows)
        out.append((got, fields))
        if not got.continued:
            break
        t, r = got.t, got.radius
    return out


def tube_fields(state: TrackState) -> tuple:
    """The proof's values of a C state's tube, as :func:`python_ticks` gives them (empty: none)."""
    tb = state.tube
    if not tb.have:
        return ()
    return (tb.eps, tb.rho, *tb.guess, *tb.v, tb.s_prev, tb.rows)


def bits(x) -> bytes:
    return np.asarray(x, dtype=np.float64).tobytes()


def design_of(mech: Mechanism) -> Design:
    """``ppsfda_design`` of ``mech`` for the ctypes calls."""
    w, z = mech.axes()
    flat = lambda a: (ctypes.c_double * a.size)(*np.ravel(a))  # noqa: E731
    return Design(flat(mech.A), flat(w), flat(z), flat(mech.d), int(mech.actuated == "t"), 0)


def c_ticks(mech: Mechanism, path: np.ndarray, t0: np.ndarray) -> list[tuple[TrackResult, tuple]]:
    """``ppsfda_track_step`` once a row (a controller's ticks) until the first not continued,
    each with the tube it leaves in the state (:func:`tube_fields`)."""
    library, design_, state = ctypes.CDLL(_fastmodes().__file__), design_of(mech), TrackState()
    x = (ctypes.c_double * 3)(*path[0])
    assert library.ppsfda_track_start(ctypes.byref(design_), x, (ctypes.c_double * 3)(*t0), ctypes.byref(state)) == 0
    out = []
    for row in path[1:]:
        res = TrackResult()
        status = library.ppsfda_track_step(
            ctypes.byref(design_), ctypes.byref(state), (ctypes.c_double * 3)(*row), ctypes.byref(res)
        )
        out.append((res, tube_fields(state)))
        if status != TRACK_CONTINUED:
            break
    return out


def check_agree(mech: Mechanism, path: np.ndarray, tubes_at_least: int = 0) -> list[int]:
    """Every mode at ``path[0]`` tracked in Python and in C: the same bits on every step, as a
    controller's ticks (``ppsfda_track_step`` row to row against :func:`ts.tick`) and as a
    batch (``ppsfda_track_inputs``, the same ticks).  Returns the C statuses of each mode's
    last step stepped."""
    P, u = mech.lines(path[0])
    last, tubes = [], 0
    for t0 in starts(mech, path[0]):
        r0 = ts.enclose(P, u, mech.d, t0)
        assert r0 is not None
        assert bits(compiled.track_start(mech, path[0], t0)) == bits(r0)
        want = python_ticks(mech, path, t0, r0)
        ticks = c_ticks(mech, path, t0)
        got = compiled.track_steps(mech, path[0], t0, r0, path[1:])
        assert len(ticks) == len(want)
        for k, ((step, tube), (tick, c_tube)) in enumerate(zip(want, ticks)):
            where = f"mode {t0}, step {k + 1}"
            assert bits(c_tube) == bits(tube), where  # the same tube proved and kept, where continued
            tubes += bool(tube)
            assert (tick.status == TRACK_CONTINUED) == step.continued, where
            assert tick.substeps == step.substeps == got["substeps"][k], where
            assert got["status"][k] == tick.status, where
            assert bits(tick.s) == bits(step.s) == bits(got["s"][k]), where
            assert bits(list(tick.passive)) == bits(step.t) == bits(got["passive"][k]), where
            assert bits(tick.radius) == bits(step.radius) == bits(got["radius"][k]), where
        stepped = len(want)
        assert np.all(got["status"][stepped:] == TRACK_NOT_RUN)
        assert np.all(np.isnan(got["s"][stepped:]))
        ok = got["status"][:stepped] == TRACK_CONTINUED
        passive = got["l"] if mech.actuated == "t" else got["t"]
        assert bits(passive[:stepped][ok]) == bits(got["passive"][:stepped][ok])
        assert np.all(got["residual"][:stepped][ok] < 1e-9)
        assert np.all(np.isnan(got["B"][:stepped][~ok]))
        last.append(int(got["status"][stepped - 1]))
    assert tubes >= tubes_at_least  # the steps that left a tube
    return last


def test_a_fine_trajectory_agrees_bit_for_bit_in_its_tubes():
    """1500 rows of the bench's trajectory (steps of 6e-5): nearly every tick in a tube."""
    mech = load_mechanism("example1")
    assert check_agree(mech, smooth_loop(mech, 100000)[:1500], tubes_at_least=4 * 1400) == [TRACK_CONTINUED] * 4


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_example1_smooth_trajectories_agree_bit_for_bit(seed):
    mech = load_mechanism("example1")
    path = smooth(mech.inputs, np.random.default_rng(seed), steps=12, amplitude=1.0)
    assert check_agree(mech, path) == [TRACK_CONTINUED] * 4


@pytest.mark.parametrize("scale", [1.0, 3.0])
def test_example1_coarse_steps_agree_bit_for_bit(scale):
    mech = load_mechanism("example1")
    check_agree(mech, coarse(mech.inputs, scale))


@pytest.mark.parametrize(("steps", "top"), [(3, 13.09), (12, 13.09), (2, 13.0925)])
def test_turning_paths_past_the_fold_agree_bit_for_bit(steps, top):
    check_agree(load_mechanism("example1"), turning(steps, top))


def test_the_fold_path_agrees_and_ends_in_a_fold_at_its_segment():
    mech = load_mechanism("example1")
    last = check_agree(mech, FOLD_PATH)
    assert sorted(last) == [TRACK_CONTINUED, TRACK_CONTINUED, TRACK_FOLD, TRACK_FOLD]
    P, u = mech.lines(FOLD_PATH[0])
    for t0 in starts(mech, FOLD_PATH[0])[:2]:  # slots 0 and 1 meet at the fold
        found = compiled.track_inputs(mech, FOLD_PATH, t0, ts.enclose(P, u, mech.d, t0))
        status, substeps, s, passive, radius = (found[k] for k in ("status", "substeps", "s", "passive", "radius"))
        assert np.all(np.isnan(found["B"][FOLD_STEP:])) and np.array_equal(found["t"][:FOLD_STEP], passive[:FOLD_STEP])
        stop = np.flatnonzero(status != TRACK_CONTINUED)
        assert stop[0] == FOLD_STEP and status[FOLD_STEP] == TRACK_FOLD and 0.0 < s[FOLD_STEP] < 1.0
        assert np.all(status[FOLD_STEP + 1 :] == TRACK_NOT_RUN) and np.all(np.isnan(radius[FOLD_STEP:]))
        assert np.all(np.isnan(passive[FOLD_STEP:]))
        assert (status[0], substeps[0], s[0], radius[0]) == (TRACK_CONTINUED, 0, 1.0, ts.enclose(P, u, mech.d, t0))
        assert np.all(substeps[1:FOLD_STEP] >= 1) and np.array_equal(passive[0], t0)


@pytest.mark.parametrize(
    "mech",
    [load_mechanism("example2"), mechanism_from_dict(T_ACTUATED), far_from_origin()],
    ids=["example2", "t-actuated", "far-origin"],
)
def test_other_designs_agree_bit_for_bit(mech):
    path = smooth(mech.inputs, np.random.default_rng(7), steps=8, amplitude=0.5)
    last = check_agree(mech, path)
    assert last and all(status in (TRACK_CONTINUED, TRACK_FOLD, TRACK_UNDECIDED, TRACK_NEEDS_EXACT) for status in last)


# -- the C calls' refusals, through ctypes on the extension's own symbols --------------------


class TrackTube(ctypes.Structure):
    """ppsfda_track_tube of ppsfda.h"""

    _fields_ = [
        *((name, ctypes.c_double * 9) for name in ("q0m", "q0r", "dqm", "dqr", "u")),
        ("d", ctypes.c_double * 3),
        ("uu", ctypes.c_double * 9),
        ("eps", ctypes.c_double),
        ("x_a", ctypes.c_double * 3),
        ("dx", ctypes.c_double * 3),
        ("dx2", ctypes.c_double),
        ("guess", ctypes.c_double * 3),
        ("v", ctypes.c_double * 3),
        ("rho", ctypes.c_double),
        ("s_prev", ctypes.c_double),
        ("z_before", ctypes.c_double * 3),
        ("s_before", ctypes.c_double),
        ("rows", ctypes.c_double),
        ("held_inputs", ctypes.c_double * 3),
        ("held_passive", ctypes.c_double * 3),
        ("held_radius", ctypes.c_double),
        ("have", ctypes.c_int),
        ("before", ctypes.c_int),
    ]


class TrackState(ctypes.Structure):
    """ppsfda_track_state of ppsfda.h"""

    _fields_ = [
        ("inputs", ctypes.c_double * 3),
        ("passive", ctypes.c_double * 3),
        ("radius", ctypes.c_double),
        ("tube", TrackTube),
    ]


class TrackResult(ctypes.Structure):
    """ppsfda_track_result of ppsfda.h"""

    _fields_ = [
        ("status", ctypes.c_int),
        ("substeps", ctypes.c_int),
        ("s", ctypes.c_double),
        ("passive", ctypes.c_double * 3),
        ("radius", ctypes.c_double),
        ("t", ctypes.c_double * 3),
        ("l", ctypes.c_double * 3),
        ("B", ctypes.c_double * 9),
        ("residual", ctypes.c_double),
    ]


@pytest.fixture(scope="module")
def library() -> ctypes.CDLL:
    return ctypes.CDLL(_fastmodes().__file__)


def example1_design(axis_scale: float = 1.0) -> Design:
    mech = load_mechanism("example1")
    w, z = mech.axes()
    flat = lambda a: (ctypes.c_double * a.size)(*np.ravel(a))  # noqa: E731
    return Design(flat(mech.A), flat(w * axis_scale), flat(z), flat(mech.d), 0, 0)


def test_a_tick_through_the_c_api_moves_the_state_only_when_continued(library):
    mech = load_mechanism("example1")
    t0 = starts(mech, mech.inputs)[0]
    design_ = example1_design()
    state = TrackState()
    x0 = (ctypes.c_double * 3)(*mech.inputs)
    assert library.ppsfda_track_start(ctypes.byref(design_), x0, (ctypes.c_double * 3)(*t0), ctypes.byref(state)) == 0
    out = TrackResult()
    x1 = (ctypes.c_double * 3)(*(mech.inputs + [0.01, -0.02, 0.005]))
    assert library.ppsfda_track_step(ctypes.byref(design_), ctypes.byref(state), x1, ctypes.byref(out)) == 0
    assert list(state.inputs) == list(x1) and list(state.passive) == list(out.passive)
    assert out.s == 1.0 and out.substeps >= 1 and out.residual < 1e-9
    f0 = starts(mech, FOLD_PATH[FOLD_STEP - 1])[0]  # the fold path's segment 19 -> 20, from slot 0
    x = (ctypes.c_double * 3)(*FOLD_PATH[FOLD_STEP - 1])
    assert library.ppsfda_track_start(ctypes.byref(design_), x, (ctypes.c_double * 3)(*f0), ctypes.byref(state)) == 0
    before = bytes(state)
    x2 = (ctypes.c_double * 3)(*FOLD_PATH[FOLD_STEP])
    assert library.ppsfda_track_step(ctypes.byref(design_), ctypes.byref(state), x2, ctypes.byref(out)) == TRACK_FOLD
    assert bytes(state) == before  # a controller holds its last pose
    assert np.isnan(out.residual) and np.all(np.isnan(list(out.B)))


def test_null_pointers_and_non_unit_axes_are_refused(library):
    design_, state, out = example1_design(), TrackState(), TrackResult()
    x = (ctypes.c_double * 3)(5.0, 5.0, 5.0)
    null = None
    assert library.ppsfda_track_start(null, x, x, ctypes.byref(state)) == CALL_NULL
    assert library.ppsfda_track_start(ctypes.byref(design_), x, x, null) == CALL_NULL
    assert library.ppsfda_track_step(ctypes.byref(design_), null, x, ctypes.byref(out)) == CALL_NULL
    assert library.ppsfda_track_step(ctypes.byref(design_), ctypes.byref(state), null, ctypes.byref(out)) == CALL_NULL
    assert library.ppsfda_track_step(ctypes.byref(design_), ctypes.byref(state), x, null) == CALL_NULL
    assert library.ppsfda_track_inputs(null, ctypes.byref(state), x, ctypes.c_size_t(1), null, null, null) == CALL_NULL
    bent = example1_design(axis_scale=1.01)
    assert library.ppsfda_track_start(ctypes.byref(bent), x, x, ctypes.byref(state)) == CALL_NOT_UNIT
    assert library.ppsfda_track_step(ctypes.byref(bent), ctypes.byref(state), x, ctypes.byref(out)) == CALL_NOT_UNIT


# -- the C twin's balls and strict test, through a harness that includes track.c -------------

HARNESS = r"""
#include "track.c"

/* a stand-in: the harness never stalls into a verified solve */
int ppsfda_solve_row(const double P[3][3], const double u[3][3], const double d[3], int cga, ppsfda_row_result *out)
{
    (void)P; (void)u; (void)d; (void)cga; (void)out;
    return PPSFDA_CALL_NULL;
}

int harness_inside(const double *k, const double *rho) { return inside(k, rho); }

/* op 0 add, 1 sub, 2 mul, 3 mag (into out[0]) of the balls a, b (midpoint, radius) */
void harness_ball(int op, const double *a, const double *b, double *out)
{
    Ball x = {a[0], a[1]}, y = {b[0], b[1]}, r = op == 0 ? add(x, y) : op == 1 ? sub(x, y) : mul(x, y);
    if (op == 3) { out[0] = mag(x); out[1] = 0.0; return; }
    out[0] = r.m;
    out[1] = r.r;
}
"""


@pytest.fixture(scope="module")
def harness(tmp_path_factory) -> ctypes.CDLL:
    from tests.helpers.c_harness import build_harness

    lib = build_harness(HARNESS, tmp_path_factory.mktemp("track_harness"))
    ptr = np.ctypeslib.ndpointer(np.float64, flags="C")
    lib.harness_inside.argtypes = [ptr, ptr]
    lib.harness_ball.argtypes = [ctypes.c_int, ptr, ptr, ptr]
    lib.harness_ball.restype = None
    return lib


def test_the_c_interior_test_is_strict(harness):
    """Krawczyk's conclusion needs the image in the box's interior: an image that reaches
    the box's face (k = rho), or a NaN, proves nothing."""
    rho = np.array([1e-9, 2e-9, 3e-9])
    assert harness.harness_inside(rho * 0.5, rho) == 1
    for a in range(3):
        k = rho * 0.5
        k[a] = rho[a]
        assert harness.harness_inside(k, rho) == 0
        k[a] = np.nan
        assert harness.harness_inside(k, rho) == 0


def test_the_c_balls_are_the_python_balls_bit_for_bit(harness):
    """add, sub, mul and mag of engine/balls.py and of track.c on random operands (every
    rounding term of the radius: the midpoint's, BALL_UP's, BALL_ETA's)."""
    from ppsfda_fast.engine import balls

    rng = np.random.default_rng(20)
    ops = [balls.add, balls.sub, balls.mul, lambda a, b: (balls.mag(a), 0.0)]
    out = np.empty(2)
    for _ in range(200):
        scale = 10.0 ** rng.integers(-300, 300, 2)
        a = np.array([rng.standard_normal() * scale[0], abs(rng.standard_normal()) * scale[0] * 1e-12])
        b = np.array([rng.standard_normal() * scale[1], abs(rng.standard_normal()) * scale[1] * 1e-12])
        for op, python in enumerate(ops):
            harness.harness_ball(op, a, b, out)
            want = python((float(a[0]), float(a[1])), (float(b[0]), float(b[1])))
            assert bits(out) == bits(want), (op, a, b)


@pytest.mark.parametrize("radius", [np.nan, -1e-12, np.inf])
def test_a_state_that_proves_nothing_is_undecided(library, radius):
    """A NaN radius would drop out of the first box's max (as in Python's max): the step
    must not start from it, nor from a negative or infinite one."""
    mech = load_mechanism("example1")
    t0 = starts(mech, mech.inputs)[0]
    state = TrackState((ctypes.c_double * 3)(*mech.inputs), (ctypes.c_double * 3)(*t0), radius)
    before, out = bytes(state), TrackResult()
    x1 = (ctypes.c_double * 3)(*(mech.inputs + [0.01, -0.02, 0.005]))
    design_ = example1_design()
    assert (
        library.ppsfda_track_step(ctypes.byref(design_), ctypes.byref(state), x1, ctypes.byref(out)) == TRACK_UNDECIDED
    )
    assert bytes(state) == before and out.s == 0.0 and out.substeps == 0 and np.isnan(out.residual)


def test_the_binding_refuses_axes_that_are_not_unit():
    mech = load_mechanism("example1")
    w, z = mech.axes()
    bent = (mech.A, 1.01 * w, z, mech.d, False, False)
    with pytest.raises(ValueError, match="^w, z: every axis must be a unit vector"):
        _fastmodes().track_start(*bent, mech.inputs, mech.inputs)


def _fastmodes():
    from ppsfda_fast.engine import _fastmodes  # type: ignore[attr-defined]

    return _fastmodes


@pytest.mark.parametrize("end", [[np.nan, 5.0, 5.0], [np.inf, 5.0, 5.0], [1e300, 5.0, 5.0]], ids=str)
def test_a_step_to_inputs_out_of_reach_is_never_continued(end):
    """Lines that overflow or are NaN: neither step continues, both stop at s = 0 with the
    same enclosure, and C refuses the inputs (TRACK_OUT_OF_RANGE, before any solve)."""
    mech = load_mechanism("example1")
    t0 = starts(mech, mech.inputs)[0]
    P, u = mech.lines(mech.inputs)
    r0 = ts.enclose(P, u, mech.d, t0)
    path = np.array([mech.inputs, end])
    with np.errstate(all="ignore"):
        (want,) = python_track(mech, path, t0, r0)
    got = compiled.track_steps(mech, mech.inputs, t0, r0, path[1:])
    assert not want.continued and want.s == 0.0 and got["status"][0] == TRACK_OUT_OF_RANGE
    assert bits(got["passive"][0]) == bits(want.t) and bits(got["radius"][0]) == bits(want.radius)


@pytest.mark.parametrize(
    ("position", "value", "message"),
    [
        (6, np.zeros(2), r"^start: expected shape \(3,\), got \(2,\)$"),
        (9, np.zeros((4, 2)), r"^inputs: expected shape \(4, 3\), got \(4, 2\)$"),
        (10, np.zeros(4), r"^status: expected intc"),
        (14, np.zeros((5, 3)), r"^radius_out: expected shape \(4,\), got \(5, 3\)$"),
    ],
)
def test_the_binding_checks_every_buffer(position, value, message):
    """track_inputs' arguments (A, w, z, d, actuated_t, cga, start, passive, radius, inputs,
    then the outputs) are checked, each refusal naming its argument."""
    mech = load_mechanism("example1")
    w, z = mech.axes()
    n = 4
    args = [mech.A, w, z, mech.d, False, False, mech.inputs, mech.inputs, 1e-9, np.zeros((n, 3))]
    args += [np.zeros(n, np.intc), np.zeros(n, np.intc), np.zeros(n), np.zeros((n, 3)), np.zeros(n)]
    args += [np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros(n)]
    args[position] = value
    with pytest.raises(ValueError, match=message):
        _fastmodes().track_inputs(*args)
