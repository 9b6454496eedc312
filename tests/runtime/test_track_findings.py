"""The review findings of certified tracking (issue 20, ``wt-advtrack/findings``), Python side.

- 01: ``track(engine="numpy")`` and ``track(engine="compiled")`` give the same track, bit
  for bit (row 0 is solved by the NumPy engine for both), on the fold path, a turning path,
  a fold crossed and back inside one step and random smooth paths.
- 04: ``--start-pose`` with a huge coordinate takes the truly nearest mode (the squared
  distances compared in rationals), with no NumPy warning.
- 06(a), 08, 03: a stopped step's event says only what was proved, the same on both
  engines: ``fold`` only where the verified solves count fewer real modes after the stop,
  and the counts it names hold (checked here by the exact path, python-flint); the fold
  crossed and back inside one step, and a fold approached by one long step, are named at
  the fold; a stop with no loss proved says so; a start not proved simple does not call
  itself a multiple mode unless the solve proved it one.
- 07: ``examples/c/controller.c``'s W and Z are ``Mechanism.axes()``, bit for bit.
"""

from __future__ import annotations

import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from ppsfda_fast.api import track as track_api
from ppsfda_fast.api.solve import solve
from ppsfda_fast.api.track import Track, start_slot, track
from ppsfda_fast.engine import compiled
from ppsfda_fast.engine import track_step as ts
from ppsfda_fast.errors import InputError
from ppsfda_fast.generated.contracts import TRACK_MAX_SUBSTEPS, TRACK_UNDECIDED
from ppsfda_fast.model.mechanism import Mechanism, load_mechanism, mechanism_from_dict

ROOT = Path(__file__).resolve().parents[2]
FOLD_PATH = np.column_stack([np.linspace(12.9, 13.2, 31), np.full(31, 5.0), np.full(31, 5.0)])
#: Example 1, l3 = 5: the chord from (12.82, 4.8) to (13.37, 5.2) leaves the 4-mode region
#: in its middle (2 real modes there) and comes back (finding 06)
CROSSED_AND_BACK = np.array([[12.82, 4.8, 5.0], [13.37, 5.2, 5.0]])
#: where mode 0 of Example 1 at l = (5, 5, 5) meets another, along l2 = l3 = 5 (finding 08)
FOLD_OF_MODE_0 = 15.7397


def turning_path(steps: int, top: float) -> np.ndarray:
    up = np.linspace(12.9, top, steps + 1)
    l1 = np.r_[up, up[-2::-1]]
    return np.column_stack([l1, np.full_like(l1, 5.0), np.full_like(l1, 5.0)])


def smooth_path(seed: int, rows: int = 40) -> np.ndarray:
    """A random smooth closed path around Example 1's l = (5, 5, 5)."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, rows)
    amp, freq, phase = rng.uniform(0.3, 1.5, 3), rng.integers(1, 3, 3), rng.uniform(0, 2 * np.pi, 3)
    return 5.0 + amp * (np.sin(2 * np.pi * freq * s[:, None] + phase) - np.sin(phase))


PATHS = {
    "fold path": (FOLD_PATH, 0),
    "fold path, slot 1": (FOLD_PATH, 1),
    "turning path": (turning_path(2, 13.092), 0),
    "crossed and back": (CROSSED_AND_BACK, 0),
    **{f"smooth {seed}": (smooth_path(seed), seed % 4) for seed in range(3)},
}

needs_compiled = pytest.mark.skipif(not compiled.AVAILABLE, reason="the compiled extension is not built")


def claimed_counts_hold(mech: Mechanism, event: str) -> bool:
    """Whether the counts of real modes a fold event names at the inputs it names are the
    exact path's (python-flint, every row proved)."""
    found = re.search(r"count (\d+) real modes at inputs \(([^)]*)\) and (\d+) at \(([^)]*)\)", event)
    assert found, event
    before, x_a, after, x_b = found.groups()
    rows = [np.array([float(v) for v in x.split(",")]) for x in (x_a, x_b)]
    counts = [len(solve(mech, row, certify=True).poses) for row in rows]
    return counts == [int(before), int(after)] and int(after) < int(before)


def first_s(event: str) -> float:
    return float(event.split("s = ")[1].split()[0])


# -- 01: both engines, the same track ------------------------------------------------------------


@needs_compiled
@pytest.mark.parametrize("name", list(PATHS))
def test_both_engines_give_the_same_track_bit_for_bit(name):
    """Every field of the Track: the start, certified, substeps, radius, t, l, B, cond,
    sigma_min, events and lost_at (kept: where the status is continued)."""
    mech = load_mechanism("example1")
    path, slot = PATHS[name]
    a = track(mech, path, start_index=slot, engine="numpy")
    b = track(mech, path, start_index=slot, engine="compiled")
    differ = []
    for field in Track.__dataclass_fields__:
        x, y = getattr(a, field), getattr(b, field)
        if isinstance(x, np.ndarray):
            differ += [] if np.array_equal(x, y, equal_nan=x.dtype.kind == "f") else [field]
        else:
            differ += [] if x == y else [field]
    assert differ == [] and np.array_equal(a.kept, b.kept)
    assert all(getattr(a, f).dtype == getattr(b, f).dtype for f in ("certified", "substeps", "radius", "B"))


# -- 04: the start pose ---------------------------------------------------------------------------


def test_a_start_pose_with_a_huge_coordinate_takes_the_truly_nearest_mode():
    """Mode 2's pose with B1x moved by 1e200: the squared distance is dominated by
    ``-2 B1x 1e200``, so the nearest is the mode with the largest B1x, mode 2; float norms
    overflow (a warning) and tie every mode at inf (slot 0)."""
    mech = load_mechanism("example1")
    B = np.array([p.B for p in solve(mech).poses])
    assert np.argmax(B[:, 0, 0]) == 2
    pose = B[2].copy()
    pose[0, 0] += 1e200
    padded = np.concatenate([B, np.full((8 - len(B), 3, 3), np.nan)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert start_slot(padded, len(B), pose=pose) == 2
        assert start_slot(padded, len(B), pose=B[3]) == 3
    with pytest.raises(InputError, match="^start pose: expected 9 finite numbers"):
        start_slot(padded, len(B), pose=np.full((3, 3), np.inf))


def test_the_track_command_takes_the_nearest_mode_of_a_huge_start_pose_without_a_warning(tmp_path):
    mech = load_mechanism("example1")
    pose = solve(mech).poses[2].B.copy()
    pose[0, 0] += 1e200
    rows = tmp_path / "rows.csv"
    rows.write_text("l1,l2,l3\n5,5,5\n5,5,5.01\n")
    cmd = [sys.executable, "-m", "ppsfda_fast", "track", "example1", "--inputs", str(rows)]
    cmd += ["--out", str(tmp_path / "o.json"), "--start-pose", *(repr(float(v)) for v in pose.ravel())]
    run = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    assert "real mode of index 2 at step 0" in run.stdout
    assert "Warning" not in run.stderr


# -- 06(a), 08, 03: the events' words -------------------------------------------------------------


@pytest.mark.parametrize("engine", ["numpy", *(["compiled"] if compiled.AVAILABLE else [])])
def test_a_fold_crossed_and_back_inside_one_step_is_a_fold_at_the_fold(engine):
    """The end counts agree (4 and 4); the verified solves just after the stop count 2: a
    fold, the same words on both engines, and its counts are the exact path's."""
    mech = load_mechanism("example1")
    counts = [len(solve(mech, x, certify=True).poses) for x in (CROSSED_AND_BACK[0], CROSSED_AND_BACK[1])]
    assert counts == [4, 4]
    tr = track(mech, CROSSED_AND_BACK, start_index=0, engine=engine)
    event = tr.events[1]
    assert tr.lost_at == 1 and event.startswith("fold between steps 0 and 1: real modes are lost between s = ")
    assert "no singular Jacobian" not in event and claimed_counts_hold(mech, event)
    stop = float(event.split("stops at s = ")[1].split()[0])
    assert stop <= first_s(event) < stop + 1e-6  # at the stop (0.284854), where the chord meets the fold


@pytest.mark.parametrize("end", [30.0, 1e8])
def test_a_fold_approached_by_one_long_step_is_named_at_the_fold(end):
    """l1 from 5 to ``end`` in one step: mode 0 is proved up to near its fold at 15.7397
    (before it by 0.12 when the floor 2^-30 of the step is 0.093 input units); the event is
    a fold named within 1e-3 of it, with the exact path's counts, never "undecided ... no
    singular Jacobian in reach"."""
    mech = load_mechanism("example1")
    path = np.array([[5.0, 5.0, 5.0], [end, 5.0, 5.0]])
    tr = track(mech, path, start_index=0, engine="numpy")
    event = tr.events[1]
    assert event.startswith("fold between steps 0 and 1") and claimed_counts_hold(mech, event)
    assert abs(5.0 + first_s(event) * (end - 5.0) - FOLD_OF_MODE_0) < 1e-3


def test_a_stop_at_s_0_does_not_say_the_mode_meets_a_singular_jacobian_there():
    """l1 from 5 to 1e16: the floor of the step is 9e6 input units, the step stops at s = 0
    where the mode is proved simple; the event names the first loss of real modes the
    verified solves find after it (another pair's fold, 13.093), with the exact path's counts."""
    mech = load_mechanism("example1")
    path = np.array([[5.0, 5.0, 5.0], [1e16, 5.0, 5.0]])
    event = track(mech, path, start_index=0, engine="numpy").events[1]
    assert event.startswith("fold between steps 0 and 1") and "meets a singular Jacobian" not in event
    assert "stops at s = 0.0 " in event and claimed_counts_hold(mech, event)


def test_a_stop_with_no_loss_of_real_modes_is_undecided_and_says_what_was_counted(monkeypatch):
    """A step that stalls (here: made to, at s = 1/2) on a smooth segment with 4 real modes
    throughout: undecided, with the counts, never "no singular Jacobian in reach" (the
    step's own flag is no evidence either way)."""
    mech = load_mechanism("example1")
    real_tick = ts.tick

    def stalled(*args):
        got = real_tick(*args)
        return ts.StepOutcome(False, got.t, got.radius, 0.5, 1, True)

    monkeypatch.setattr(track_api, "tick", stalled)
    path = np.array([[5.0, 5.0, 5.0], [5.2, 5.0, 5.0]])
    event = track(mech, path, start_index=0, engine="numpy").events[1]
    assert event.startswith("undecided: the certified continuation of the tracked mode stops at s = 0.5 ")
    assert "no loss of real modes proved (the verified solves count 4 real modes at s = 0.5 and no fewer" in event
    assert "singular Jacobian" not in event


def test_a_start_not_proved_simple_is_called_multiple_only_when_the_solve_proves_it(monkeypatch):
    """Finding 03's words: where Krawczyk's test at the start fails on a mode the solve finds
    simple (there: Example 1 scaled by 1e120, before the step ran in scaled units; here: the
    start's test made to fail), the event says so, not "a multiple mode, at a fold"."""
    monkeypatch.setattr(track_api, "enclose", lambda *args: None)
    mech = load_mechanism("example1")
    path = np.column_stack([np.linspace(12.9, 13.05, 4), np.full(4, 5.0), np.full(4, 5.0)])
    tr = track(mech, path, start_index=0)
    assert tr.lost_at is not None
    event = tr.events[tr.lost_at]
    assert event.startswith("undecided: the tracked mode of step 0 is not proved simple"), event
    assert "the solve does not prove it multiple" in event and "a multiple mode" not in event


# -- 07: the controller's constants ---------------------------------------------------------------


def test_the_controllers_axes_are_the_mechanisms_bit_for_bit():
    source = (ROOT / "examples" / "c" / "controller.c").read_text()

    def table(name: str) -> np.ndarray:
        block = source.split(f"static const double {name}[3][3] = {{")[1].split("};")[0]
        values = re.findall(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?", block)
        return np.array([float(v) for v in values]).reshape(3, 3)

    w, z = load_mechanism("example1").axes()
    assert np.array_equal(table("W"), w) and np.array_equal(table("Z"), z)


# -- 10: a step's work is bounded ------------------------------------------------------------------

#: a machine with nearly parallel z axes (within ~4e-4 rad) where one coarse step took some
#: 35 000 sub-intervals before the floor, the step before it 13 000 (finding 10)
NEAR_PARALLEL = {
    "angle_unit": "rad",
    "actuated": "l",
    "A": [
        [-5.9942822244479155, -3.0474526833958855, 8.537463440369567],
        [7.687709064574655, 4.662752204998448, -8.030893567403961],
        [-9.174028817643975, -9.719477971387976, 1.641553321611127],
    ],
    "Z": [
        [-0.09764741974122004, -0.08802302525902356, -0.991320799964437],
        [-0.09754641507762386, -0.08766416517563495, -0.9913625426903938],
        [-0.09747654925652958, -0.08785083303937263, -0.9913528904882094],
    ],
    "gamma": [1.137401457299707, 1.6795016088822088, -1.6083182772316365],
    "l": [-7.711765811204211, 2.392616444793772, 1.5872488430924587],
    "d": [14.639888354102483, 19.2722282876519, 16.609465833705613],
}
NEAR_PARALLEL_PATH = np.array(
    [
        [-7.711765811204211, 2.392616444793772, 1.5872488430924587],
        [-10.01928664238164, 1.7769191838501603, 2.3699801333741655],
        [-12.32680747355907, 1.1612219229065488, 3.152711423655872],
    ]
)


@pytest.mark.parametrize("engine", ["numpy", *(["compiled"] if compiled.AVAILABLE else [])])
def test_a_step_stops_after_the_most_sub_intervals_a_step_takes(engine):
    """A controller's tick has a bounded cost: a step that would need more than
    TRACK_MAX_SUBSTEPS proved sub-intervals stops there, undecided, and says why; both
    engines stop at the same s."""
    mech = mechanism_from_dict(NEAR_PARALLEL)
    tr = track(mech, NEAR_PARALLEL_PATH, start_index=0, engine=engine)
    assert tr.lost_at == 1 and not tr.certified[1:].any()
    assert int(tr.substeps[1]) == TRACK_MAX_SUBSTEPS
    event = tr.events[1]
    assert event.startswith("undecided: the certified continuation of the tracked mode stops at s = "), event
    assert f"(it took {TRACK_MAX_SUBSTEPS} sub-intervals, the most a step takes)" in event
    P0, u = mech.lines(NEAR_PARALLEL_PATH[0])
    P1, _ = mech.lines(NEAR_PARALLEL_PATH[1])
    passive0 = tr.t[0]  # the passive travels: the l joints are actuated
    radius0 = ts.enclose(P0, u, mech.d, passive0)
    got = ts.step(ts.segment(P0, P1, u, mech.d), list(passive0), radius0)
    assert not got.continued and got.substeps == TRACK_MAX_SUBSTEPS and 0.0 < got.s < 1.0
    if engine == "compiled":
        c = compiled.track_steps(mech, NEAR_PARALLEL_PATH[0], passive0, radius0, NEAR_PARALLEL_PATH[1:2])
        assert int(c["substeps"][0]) == TRACK_MAX_SUBSTEPS and float(c["s"][0]) == got.s
        assert int(c["status"][0]) == TRACK_UNDECIDED
