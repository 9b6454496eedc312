"""Review (rev4): near folds the two engines' roots differ beyond 1e-12 (relative).

Both engines prove each zero at the point ``x`` where Kantorovich's test passed with the
step at the level of rounding and report its Newton point (``kantorovich.refine``,
``refine_lanes``).  Near a fold that level (``||Y|| f_error``) is far above a double's
spacing, and the engines reach it from different starts (companion eigenvalues in NumPy,
Aberth's iteration in C), so they stop at different points within it; the real modes are then
polished on the user's lines, which stops where the residual no longer falls.  On
``tools/sweep.py``'s folds family (seed 7, 250 rows, rows 0 and 179, both on the direct path in
both engines, neither undecided) the reported roots differ by:

- row 0: the two real modes 0.1539411 and 0.1539419 (5e-6 apart): 8.6e-12 (NumPy 9.7e-12
  from the exact path's, C 1.1e-12);
- row 179: the complex pair 3.0336 +- 1.04e-5 i: 1.5e-11 (NumPy 7.4e-12 from the exact path's,
  C 8.0e-12; C's two members are not each other's conjugates to 7e-11 of their imaginary part).

Both are within what doubles resolve there (about ``EPS`` over the zeros' separation) and
within the 5e-11 of ``test_newton_point.test_complex_roots_near_folds_are_accurate`` and the
sweep's ``MATCH_TOL``; the 1e-12 agreement the review asked of the twins does not hold.  Fold
rows beyond 1e-12: 37 of 250 (seed 7), 90 of 600 (seed 11), 250 of 1500 (seed 13), at most
2.8e-11; elsewhere 3 of 250 and 4 of 600 coplanar rows, and 4 of 600 random rows (far complex
zeros, ``|t2|`` 1e5 beside sides of 1e2: 7e-12).  The control: general rows agree to 1e-12.
"""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast.engine import compiled
from ppsfda_fast.engine.modes import find_modes
from tests.helpers.mechanisms import needs_compiled

_H = float.fromhex
AGREE = 1e-12

#: tools/sweep.py's folds family, seed 7, 250 rows: rows 0 and 179 (the paper base, u = I); (P, d)
FOLD_ROWS = {
    "row0": (
        ["0x0.0p+0", "0x1.3b45b0b7913e5p-3", "0x0.0p+0"]
        + ["0x0.0p+0", "0x0.0p+0", "0x1.79536254a5832p-3"]
        + ["0x1.cca83d4ddef0ap-3", "0x0.0p+0", "0x0.0p+0"],
        ["0x1.79536254a9011p-3", "0x1.6616c0588928fp-2", "0x1.196089a3db86bp-2"],
    ),
    "row179": (
        ["0x0.0p+0", "0x1.844c685c2d4cep+1", "0x0.0p+0"]
        + ["0x0.0p+0", "0x0.0p+0", "0x1.028afe5869161p+2"]
        + ["0x1.bc1ee2ccc9653p+1", "0x0.0p+0", "0x0.0p+0"],
        ["0x1.028afe5864c8ep+2", "0x1.1b8d5914eb530p+3", "0x1.737ac75ff33c9p+2"],
    ),
}


def _disagreement(P: np.ndarray, u: np.ndarray, d: np.ndarray, cga: bool) -> float:
    """The largest distance from a root of one engine to the nearest of the other's, relative to
    ``max(1, |roots|)``; both engines must decide the row alike."""
    a = find_modes(P[None], u[None], d[None], cga)
    b = compiled.find_modes_compiled(P[None], u[None], d[None], cga)
    assert not a.undecided[0] and not b.undecided[0]
    assert a.real[0].sum() == b.real[0].sum() and a.path[0] == b.path[0]
    ra, rb = a.roots[0], b.roots[0]
    gaps = np.abs(ra[:, None] - rb[None, :])
    return float(max(gaps.min(axis=1).max(), gaps.min(axis=0).max()) / max(1.0, np.abs(ra).max()))


@needs_compiled
def test_general_rows_agree():
    rng = np.random.default_rng(45)
    for _ in range(20):
        u = rng.standard_normal((3, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        Q = rng.uniform(-1.0, 1.0, (3, 3))
        B = Q + rng.uniform(-0.5, 0.5, 3)[:, None] * u
        d = np.linalg.norm(B - np.roll(B, -1, axis=0), axis=1)
        assert _disagreement(Q, u, d, False) <= AGREE


@needs_compiled
@pytest.mark.xfail(
    strict=True,
    reason="review rev4: near a fold the engines stop at different points within the rounding "
    "level of Kantorovich's test (and of the polish): roots 8.6e-12 and 1.5e-11 apart, both "
    "engines within 1e-11 of the exact path's",
)
@pytest.mark.parametrize("row", sorted(FOLD_ROWS))
def test_fold_rows_agree(row):
    P = np.array([_H(v) for v in FOLD_ROWS[row][0]]).reshape(3, 3)
    d = np.array([_H(v) for v in FOLD_ROWS[row][1]])
    assert _disagreement(P, np.eye(3), d, True) <= AGREE
