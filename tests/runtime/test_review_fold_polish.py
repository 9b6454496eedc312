"""Review of cd86fcf (the polish only where the side error exceeds ``POLISH_ABOVE EPS max(d)``):
near a fold, a real mode whose side error is just below that limit is reported unpolished,
tens of times farther from the exact zero than the polish puts it.

The case is row 6893 of ``tools/sweep.py``'s ``folds`` family (seed 9; the paper base,
``gamma = 0``, side 1 moved off the fold), with ``d1`` moved by ``-6 * 3e-13`` relative.  Both
real modes are verified and precise (their Newton points are proved within twice the noise of
the zero, ``engine/kantorovich.py``'s "The Newton point"), but near a fold that noise
(``||Y|| f_error``) is far above the accuracy the polish reaches.  Their side error at the
Newton point is 0.4 of the limit, so ``polish_where_needed`` (and C's ``polish``) skip them:

- at cd86fcf both engines report them 4.7e-10 of the row's scale from the exact zero (the
  msolve oracle's ``MATCH_TOL`` is 1e-9: it still passes);
- one more polish (``polish_travels`` from the reported travels) puts them at 0.9e-11-1.2e-11;
- the parent of the three commits (e201578), which always polished, reported them at those
  0.9e-11-1.2e-11 (the same bits as polishing again).

On 12000 rows of that family (seed 9) the largest error of a mode that changed was 8.4e-11
at e201578 and 4.9e-10 at cd86fcf (numpy; compiled 4.0e-11 -> 1.9e-10), with 20 (13) modes
above 1e-10 against none before.  The assertion: a reported real mode is not more than twice
as far from the exact zero as one more polish would put it.
"""

from __future__ import annotations

import flint
import numpy as np
import pytest

from ppsfda_fast.engine.equations import polish_travels
from ppsfda_fast.engine.modes import problem_scale
from tests.helpers.mechanisms import ENGINES, finder
from tests.runtime.test_newton_point import exact_zero

_H = float.fromhex
P = np.array(
    [
        [0.0, _H("0x1.1241b4e4e7309p+10"), 0.0],
        [0.0, 0.0, _H("0x1.0fc31e3b8c308p+11")],
        [_H("0x1.0703dd9343e31p+11"), 0.0, 0.0],
    ]
)
U = np.eye(3)
D = np.array([_H("0x1.0fc31e3b8ca13p+11"), _H("0x1.8ceb9ced42fd8p+11"), _H("0x1.28b96a8cc0946p+11")])


def _error(t: np.ndarray, scale: float) -> float:
    """``max_c |t_c - t*_c| / scale``, ``t*`` the exact zero near ``t`` (256-bit Newton)."""
    with flint.ctx.workprec(256):
        zero = exact_zero(P, U, D, t.astype(complex))
        return float(np.abs(t - np.array([float(z.real.mid()) for z in zero])).max()) / scale


@pytest.mark.parametrize("engine", ENGINES)
def test_a_near_fold_mode_is_as_accurate_as_its_polish(engine):
    modes = finder(engine)(P[None], U[None], D[None], True)
    scale = float(problem_scale(P[None], D[None])[0])
    real = modes.passive[0, modes.real[0]]
    assert len(real) == 2 and not modes.undecided[0]
    for t in real:
        again = polish_travels(P[None], U[None], D[None], t[None])[0][0]
        reported, polished = _error(t, scale), _error(again, scale)
        assert reported <= 2 * polished, (engine, reported, polished)
