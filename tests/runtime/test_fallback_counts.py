"""How many rows leave the direct path: counted and bounded, on both engines.

The exact path (and, before it, the restart from every branch) turns a classification
bug into a slowdown, not a wrong answer: a wrong branch choice or a broken test in
the direct path would still give right modes, only slowly.  So the rows each engine
sends to its fallbacks are counted on Example 1 inputs and on the random family of
the sweep, and bounded (counts, not times).  Measured when written: 0 of 20000
Example 1 rows off the direct path, on either engine; on 5000 random designs, 22 by
every branch and 3 by the exact path.
"""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast import load_mechanism
from ppsfda_fast.engine import compiled
from ppsfda_fast.generated.contracts import MATCH_TOL, PATH_BRANCHES, PATH_DIRECT, PATH_EXACT
from tests.helpers.mechanisms import ENGINES, finder

# the inputs and the random family are the tools' (ppsfda-derive): in the runtime-only
# environment (pip install ".[test]") these counts are not taken
pytest.importorskip("ppsfda_tools", reason="the tools (ppsfda-derive) are not installed")

from ppsfda_tools.bench import random_inputs  # noqa: E402
from ppsfda_tools.sweep import DRAWS, decode, problems, solve_rows  # noqa: E402

#: the largest share of Example 1 rows allowed off the direct path
EXAMPLE1_SHARE = 1e-3
#: the largest shares of random designs allowed to need every branch, or the exact path
RANDOM_BRANCHES_SHARE = 1e-2
RANDOM_EXACT_SHARE = 2e-3


def counts(path: np.ndarray) -> dict[str, int]:
    return {
        name: int(np.sum(path == code))
        for name, code in (("direct", PATH_DIRECT), ("branches", PATH_BRANCHES), ("exact", PATH_EXACT))
    }


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("inputs", ["bench", "uniform"])
def test_example1_rows_stay_on_the_direct_path(engine, inputs):
    mech = load_mechanism("example1")
    n = 20_000
    x = random_inputs(mech, n) if inputs == "bench" else np.random.default_rng(1).uniform(0, 18, (n, 3))
    P, u = mech.lines(x)
    modes = finder(engine)(P, u, np.broadcast_to(mech.d, (n, 3)))
    seen = counts(modes.path)
    assert seen["branches"] + seen["exact"] <= EXAMPLE1_SHARE * n, seen
    assert not modes.undecided.any()


@pytest.mark.parametrize("engine", ENGINES)
def test_random_designs_rarely_need_a_fallback(engine):
    n = 5000
    draws = decode(np.arange(n), np.random.default_rng(5).random((n, DRAWS)))
    P, u, d = problems(draws)
    modes = solve_rows(draws, P, u, d, engine)
    seen = counts(modes.path)
    assert seen["branches"] <= RANDOM_BRANCHES_SHARE * n, seen
    assert seen["exact"] <= RANDOM_EXACT_SHARE * n, seen
    assert not modes.undecided.any()


def test_both_engines_decide_the_same_rows_the_same_way():
    """The same algorithm in C and NumPy: the same path per row (and the same modes)."""
    if not compiled.AVAILABLE:
        pytest.skip("the compiled extension is not built")
    n = 2000
    draws = decode(np.arange(n), np.random.default_rng(6).random((n, DRAWS)))
    P, u, d = problems(draws)
    a, b = solve_rows(draws, P, u, d, "numpy"), solve_rows(draws, P, u, d, "compiled")
    assert np.array_equal(a.n_real, b.n_real)
    assert np.mean(a.path == b.path) >= 0.999
    for k in range(n):  # modes sharing t2 (symmetric designs) are ordered by rounding: compare as sets
        ta, tb = a.passive[k, a.real[k]], b.passive[k, b.real[k]]
        scale = max(np.abs(d[k]).max(), np.abs(ta).max(initial=0.0))
        for mode in ta:
            assert np.min(np.abs(tb - mode).max(axis=1)) <= MATCH_TOL * scale
