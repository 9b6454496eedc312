"""The sweep (``ppsfda sweep``, ``ppsfda_tools.sweep``): the command and a small clean run."""

from __future__ import annotations

import json

from click.testing import CliRunner

from ppsfda_fast.generated.contracts import RESIDUAL_GOAL
from ppsfda_tools.sweep import run_sweep, sweep_command


def test_sweep_command_prints_its_figures() -> None:
    result = CliRunner().invoke(sweep_command, ["--n", "200", "--seed", "1", "--subsample", "20", "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert report["n"] == 200 and report["exact_checked"] >= 20 and report["passed"]


def test_small_sweep_is_clean() -> None:
    """The sweep on a few hundred rows: zero missed, zero false, the residual goal met."""
    report = run_sweep(500, seed=0, subsample=50)
    assert (report.missed, report.false_modes, report.exact_mismatches) == (0, 0, 0), report.examples
    assert report.max_residual < RESIDUAL_GOAL and report.passed
