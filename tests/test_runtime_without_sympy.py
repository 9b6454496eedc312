"""The installed runtime needs numpy, click and python-flint only.

The runtime is run in a subprocess where SymPy, galgebra, jinja2 and the derivation
cannot be imported: every row, the hard ones included, is solved and proved there
(the exact path needs python-flint alone).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

BLOCK_AND_RUN = """
import sys
for name in ("sympy", "galgebra", "jinja2", "derive"):
    sys.modules[name] = None  # any import of these now raises ImportError
from ppsfda_fast.cli.main import main
sys.argv = ["ppsfda", "solve", "example2", "--json", *sys.argv[1:]]
main()
"""


def run_blocked(tmp_path, *args: str) -> dict:
    out = subprocess.run([sys.executable, "-c", BLOCK_AND_RUN, *args], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_solver_runs_with_sympy_unimportable(tmp_path):
    result = run_blocked(tmp_path)
    assert len(result["roots"]) == 8
    assert len(result["solutions"]) == 8
    assert max(s["residual"] for s in result["solutions"]) < 1e-9


@pytest.mark.parametrize("inputs, modes", [(("100", "100", "100"), 8), (("0", "0", "0"), 8), (("10", "10", "10"), 8)])
@pytest.mark.parametrize("certify", [False, True])
def test_hard_rows_are_decided_without_the_derivation(tmp_path, inputs, modes, certify):
    """Symmetric and far inputs of Example 2 (0 or 6 modes were reported, and --certify
    answered 'certified: false', when python-flint was optional and absent)."""
    result = run_blocked(tmp_path, "--l", *inputs, *(["--certify"] if certify else []))
    assert len(result["solutions"]) == modes
    assert result["certified"] is certify
