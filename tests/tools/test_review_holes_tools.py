"""The holes an adversarial review found in the tools after issue 17's fixes (review items
F, G, H): ``appendix-diff``, ``bench`` and ``sweep`` refuse bad files and values in one
line, before the work."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from click.testing import CliRunner

import ppsfda_tools.bench
from ppsfda_fast.cli.main import main
from tests.runtime.test_adversarial_files import one_line_error

PPSFDA = [sys.executable, "-m", "ppsfda_fast"]


# --- F. appendix-diff reads a regular file of a bounded size ---------------------------------------


def test_appendix_diff_refuses_a_fifo_without_blocking(tmp_path):
    pytest.importorskip("sympy")
    os.mkfifo(tmp_path / "fifo")
    args = [*PPSFDA, "appendix-diff", "--transcription", str(tmp_path / "fifo")]
    done = subprocess.run(args, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr == f"error: {tmp_path / 'fifo'}: is a FIFO (named pipe), not a regular file; it is not read\n"


@pytest.mark.parametrize("kind", ["device", "large"])
def test_appendix_diff_refuses_a_device_and_a_large_file(tmp_path, kind):
    pytest.importorskip("sympy")
    from ppsfda_derive.paper.appendix import TRANSCRIPTION_MAX_BYTES

    path = tmp_path / "big.toml"
    if kind == "large":
        path.write_text("# " + "x" * TRANSCRIPTION_MAX_BYTES + "\n")
    else:
        path = "/dev/zero"
    result = CliRunner().invoke(main, ["appendix-diff", "--transcription", str(path)])
    one_line_error(result, f"{path}: ")
    assert ("larger than" if kind == "large" else "is a character device") in result.stderr


# --- G. bench checks --markdown before the work -----------------------------------------------------


@pytest.mark.parametrize("target", ["nodir/x.md", "fifo"])
def test_bench_refuses_its_markdown_before_the_work(tmp_path, monkeypatch, target):
    def worked(*args, **kwargs):
        raise AssertionError("measured before --markdown was checked")

    monkeypatch.setattr(ppsfda_tools.bench, "run_benchmarks", worked)
    path = tmp_path / target
    if target == "fifo":
        os.mkfifo(path)
    result = CliRunner().invoke(main, ["bench", "--quick", "--markdown", str(path)])
    one_line_error(result, "--markdown: ")


# --- H. a negative seed -------------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["bench", "sweep"])
def test_a_negative_seed_is_one_line(command):
    result = CliRunner().invoke(main, [command, "--seed", "-1"])
    one_line_error(result, "--seed: ")
