"""The output of ``ppsfda track`` (api.track.write_track_json, the command's writer): the
document streamed in chunks is :func:`ppsfda_fast.api.track.track_to_json`'s, value for
value, and the command's memory stays bounded on long trajectories.

- The streamed text, parsed, is the in-memory document on a smooth track, the fold path
  (a ``fold`` stop, ``approaching`` events, lost steps written ``null``), a turning track,
  and a track with NaN and infinite fields planted in it; with chunks of a few steps, so
  that events and lost steps fall on the chunks' edges.  Each parsed document is
  compared through ``json.dumps``, which spells every double by ``repr`` (a double
  written with ``%.15g``, a lost step's pose written as NaN, an event on the wrong step,
  a missing comma between chunks, or the inputs' text reused for joints that differ from
  them by a sign of zero or an ulp each fail it).
- The text is also byte for byte the layout the command wrote before it streamed (the
  summary indented by one, one line per step), so files and doc snippets are unchanged.
- Peak resident memory of the whole command on 2e5 steps, in a subprocess
  (``getrusage`` of its children): under :data:`RSS_BOUND_MB`; the document built in
  memory took about 765 MB there.  Not a timing test.
- A failure in the middle of the stream leaves no file and no partial sibling.
"""

from __future__ import annotations

import dataclasses
import io
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast.api import track as track_api
from ppsfda_fast.api.track import Track, track, track_to_json, write_track_json
from ppsfda_fast.cli.main import main
from ppsfda_fast.model.mechanism import load_mechanism

MECH = load_mechanism("example1")
FOLD_PATH = np.column_stack([np.linspace(12.9, 13.2, 31), np.full(31, 5.0), np.full(31, 5.0)])
#: peak resident memory of ``ppsfda track`` on 2e5 steps: the streamed output stayed at 182 MB,
#: the document built in memory (``track_to_json`` then one string) reached 765 MB
RSS_BOUND_MB = 400
RSS_ROWS = 200_000


def smooth_path(n: int) -> np.ndarray:
    """Example 1's inputs along a smooth closed loop of ``n`` rows (three sines)."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return np.array([5.0, 5.0, 5.0]) + np.array([1.5, 1.0, 0.8]) * np.sin(2 * np.pi * np.array([3, 5, 2]) * s)


def turning_path(steps: int, top: float) -> np.ndarray:
    """l1 from 12.9 to ``top`` and back (l2 = l3 = 5), close to Example 1's fold."""
    up = np.linspace(12.9, top, steps + 1)
    l1 = np.r_[up, up[-2::-1]]
    return np.column_stack([l1, np.full_like(l1, 5.0), np.full_like(l1, 5.0)])


def planted(tr: Track) -> Track:
    """``tr`` with NaN and infinities in kept steps (a NaN in ``t``, an infinite ``B`` entry
    and ``cond``, a NaN ``radius``), events on every step from 2 to 5, and actuated joints
    ``l`` that differ from the inputs by a sign of zero (step 6) or one ulp (step 7), and
    passive ones ``t`` equal to them (step 8)."""
    inputs, t, l, B = tr.inputs.copy(), tr.t.copy(), tr.l.copy(), tr.B.copy()
    cond, radius = tr.cond.copy(), tr.radius.copy()
    inputs[6, 1], l[6, 1] = 0.0, -0.0
    l[7, 0] = np.nextafter(inputs[7, 0], np.inf)
    t[8] = inputs[8]
    t[1, 2] = np.nan
    B[3, 1, 0] = -np.inf
    cond[2] = np.inf
    radius[4] = np.nan
    events = {**tr.events, **{k: f'planted "event" {k}\n\u00e9' for k in range(2, 6)}}
    events = dict(sorted(events.items()))
    return dataclasses.replace(tr, inputs=inputs, t=t, l=l, B=B, cond=cond, radius=radius, events=events)


def old_text(doc: dict) -> str:
    """The text the command wrote before it streamed (json.dumps of the whole document)."""
    summary = json.dumps({k: v for k, v in doc.items() if k != "steps"}, indent=1)
    steps = ",\n  ".join(json.dumps(step) for step in doc["steps"])
    return f'{summary[:-2]},\n "steps": [\n  {steps}\n ]\n}}\n'


def streamed(tr: Track) -> str:
    file = io.StringIO()
    write_track_json(tr, MECH, file)
    return file.getvalue()


TRACKS = {
    "smooth": lambda: track(MECH, smooth_path(50)),
    "fold path (fold stop, lost steps)": lambda: track(MECH, FOLD_PATH, start_index=0),
    "fold path, numpy engine": lambda: track(MECH, FOLD_PATH, start_index=1, engine="numpy"),
    "turning near the fold (approaching events)": lambda: track(
        MECH, np.r_[FOLD_PATH[:20], turning_path(8, 13.09)], start_index=1
    ),
    "planted NaN, infinities and events": lambda: planted(track(MECH, FOLD_PATH, start_index=0)),
    "one step": lambda: track(MECH, FOLD_PATH[:1]),
}


@pytest.fixture(scope="module", params=list(TRACKS))
def case(request) -> Track:
    return TRACKS[request.param]()


@pytest.mark.parametrize("chunk", [1, 3, 7, track_api.JSON_CHUNK_ROWS])
def test_the_streamed_document_is_track_to_json(case, chunk, monkeypatch):
    monkeypatch.setattr(track_api, "JSON_CHUNK_ROWS", chunk)
    text = streamed(case)
    doc = track_to_json(case, MECH)
    assert json.dumps(json.loads(text)) == json.dumps(doc)  # every double by repr, NaN as NaN
    assert text == old_text(doc)


def test_the_cases_hold_what_they_are_there_for():
    """The fold path stops with a fold and writes its lost steps as null; the planted track
    has NaN and infinities in kept steps; the turning track has an approaching event."""
    fold = json.loads(streamed(TRACKS["fold path (fold stop, lost steps)"]()))
    assert fold["lost_at"] == 20 and fold["steps"][20]["event"].startswith("fold between steps 19 and 20")
    assert all(step[key] is None for step in fold["steps"][20:] for key in ("t", "l", "B", "radius"))
    assert any(e["event"].startswith("approaching a fold") for e in fold["events"])
    text = streamed(TRACKS["planted NaN, infinities and events"]())
    assert '"t": [' in text and "NaN]" in text and "-Infinity" in text and '"cond": null' in text
    assert '"inputs": [12.96, 0.0, 5.0], "t": [' in text and '"l": [12.96, -0.0, 5.0]' in text
    turning = json.loads(streamed(TRACKS["turning near the fold (approaching events)"]()))
    assert turning["lost_at"] is None and any(e["event"].startswith("approaching") for e in turning["events"])


def test_the_command_writes_the_streamed_document(tmp_path):
    out = tmp_path / "track.json"
    csv = tmp_path / "fold.csv"
    np.savetxt(csv, FOLD_PATH, delimiter=",", header="l1,l2,l3", comments="")
    result = CliRunner().invoke(main, ["track", "example1", "--inputs", str(csv), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_text(encoding="utf-8") == old_text(track_to_json(track(MECH, FOLD_PATH), MECH))


def test_a_failure_inside_the_stream_leaves_nothing(tmp_path, monkeypatch):
    """The second chunk fails: no --out, no hidden sibling, one line on stderr."""
    monkeypatch.setattr(track_api, "JSON_CHUNK_ROWS", 8)
    calls = []
    steps_text = track_api._steps_text

    def failing(*args):
        calls.append(args)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return steps_text(*args)

    monkeypatch.setattr(track_api, "_steps_text", failing)
    csv = tmp_path / "fold.csv"
    np.savetxt(csv, FOLD_PATH, delimiter=",", header="l1,l2,l3", comments="")
    out = tmp_path / "track.json"
    result = CliRunner().invoke(main, ["track", "example1", "--inputs", str(csv), "--out", str(out)])
    assert result.exit_code == 2 and "--out: cannot write" in result.output and "No space left" in result.output
    assert len(calls) == 2 and sorted(p.name for p in tmp_path.iterdir()) == ["fold.csv"]


def test_the_commands_memory_stays_bounded_on_long_tracks(tmp_path):
    """Peak RSS of ``ppsfda track`` on 2e5 smooth steps, in a subprocess of a subprocess
    (its ``getrusage(RUSAGE_CHILDREN)`` is that command's alone)."""
    csv, out = tmp_path / "long.csv", tmp_path / "long.json"
    np.savetxt(csv, smooth_path(RSS_ROWS), delimiter=",", header="l1,l2,l3", comments="")
    probe = textwrap.dedent(
        f"""
        import resource, subprocess, sys
        subprocess.run([sys.executable, "-m", "ppsfda_fast", "track", "example1", "--inputs", {str(csv)!r},
                        "--out", {str(out)!r}], check=True, stdout=subprocess.DEVNULL)
        print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
        """
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    peak_mb = int(done.stdout.split()[-1]) / 1024  # ru_maxrss is in KiB on Linux
    with out.open(encoding="utf-8") as file:  # line by line: the document whole would take ~0.8 GB here
        summary = "".join(line for line in file if line.startswith(("{", ' "', " ]", "}")))
        file.seek(0)
        steps = sum(1 for line in file if line.startswith('  {"index": '))
    assert '"n_steps": 200000' in summary and '"lost_at": null' in summary and steps == RSS_ROWS
    assert peak_mb < RSS_BOUND_MB, f"ppsfda track on {RSS_ROWS} steps peaked at {peak_mb:.0f} MB"
