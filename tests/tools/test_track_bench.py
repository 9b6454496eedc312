"""The certified tracking section of ``ppsfda bench`` (tools/track_bench.py) runs on tiny
sizes and reports its comparisons (a tick against a solve; api.track and the whole
``ppsfda track`` command against matching) with their ratios and targets (no assertion on
time)."""

from __future__ import annotations

import pytest

from ppsfda_fast.engine import compiled
from ppsfda_tools.track_bench import SPEEDUP_TARGET, TICK_TARGET, format_track, run_track_bench


@pytest.mark.skipif(not compiled.AVAILABLE, reason="the C extension is not built")
def test_the_section_measures_a_tick_against_a_solve_and_track_against_matching():
    result = run_track_bench(300, 1, 5)
    assert result.note.startswith("299 of 299 ticks continued"), result.note
    timed = (result.tick, result.solve_random, result.solve_trajectory, result.solve_call, result.track, result.command)
    timed += (result.read, result.write)
    for seconds in timed:
        assert seconds is not None and seconds > 0
    assert result.matched is not None and result.matched > 0  # ppsfda_tools.nearest_track is there
    assert result.tick_share == result.tick / result.solve_random
    assert result.speedup == result.matched / result.track and result.substeps >= 1
    assert result.command_speedup == result.matched / result.command
    text = format_track(result)
    assert "| one certified tick in C (ppsfda_track_inputs)" in text and "x faster than matching |" in text
    assert "| one call of api.solve (Python), random rows |" in text
    assert "| the whole ppsfda track command (a subprocess: start, CSV, track, JSON) | " in text
    assert "| the command's reading of the CSV (read_inputs), in process | " in text
    assert "| the command's writing of the JSON (write_track_json, to memory), in process | " in text
    assert f"the whole command: {'met' if result.command_speedup >= SPEEDUP_TARGET else 'NOT met'}, " in text
    assert f"a tick at most {TICK_TARGET:.0%} of a full C solve: " in text
    assert f"track at least {SPEEDUP_TARGET:g}x faster than solve-and-match: " in text


def test_no_rows_is_said():
    result = run_track_bench(0, 1, 5)
    assert result.tick is None and result.speedup is None and result.command_speedup is None
    assert format_track(result) == "Certified tracking (not run: fewer than 2 rows asked)."
