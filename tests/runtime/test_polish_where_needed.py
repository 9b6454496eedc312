"""The polish of real modes runs only where the side error asks for it, in both engines.

A verified zero is reported at its Newton point, proved within twice the rounding noise of
the zero where precise (``tests/runtime/test_newton_point.py``).  On the user's lines each
engine polishes a real mode only where its side error there exceeds
``POLISH_ABOVE EPS max(d)`` (``engine.equations.polish_where_needed``; ``polish`` in
``src/libppsfda/ppsfda.c``, which returns how many lanes it polished):

- travels on a known pose (rounded) are left as they are, bit for bit, and counted as not
  polished (always polishing shows here as a count, not as a wrong answer);
- travels 1e-6 to 1e-10 off it are polished back to it, to 1e-13 (never polishing, or a limit
  far too loose, fails here);
- the lanes polished are exactly those whose side error exceeds the limit.
"""

from __future__ import annotations

import ctypes
import shutil

import numpy as np
import pytest

from ppsfda_fast.engine.equations import distance_equations, polish_where_needed, side_error
from ppsfda_fast.generated.contracts import DEGREE, POLISH_ABOVE, SIDES
from tests.helpers.c_harness import POLISH, PRELUDE, build_harness

GCC = shutil.which("gcc")
EPS = float(np.finfo(float).eps)

HARNESS = PRELUDE + POLISH


def python_polish(P, u, d, t):
    """(travels (8, 3), side errors (8,), how many polished) by the NumPy engine's rule."""
    k = len(t)
    t, after, polished = polish_where_needed(
        np.repeat(P[None], k, 0), np.repeat(u[None], k, 0), np.repeat(d[None], k, 0), t
    )
    return t, after, int(polished.sum())


@pytest.fixture(scope="module", params=["numpy", "c"])
def polish(request, tmp_path_factory):
    if request.param == "numpy":
        return python_polish
    if GCC is None:
        pytest.skip("gcc is not installed")
    lib = build_harness(HARNESS, tmp_path_factory.mktemp("polish"))
    lib.harness_polish.argtypes = [ctypes.c_void_p] * 5
    lib.harness_polish.restype = ctypes.c_int

    def c_polish(P, u, d, t):
        by_coordinate = np.ascontiguousarray(np.asarray(t, float).T)
        residual = np.zeros(DEGREE)
        bufs = [np.ascontiguousarray(a, float) for a in (P, u, d)]
        count = lib.harness_polish(*(b.ctypes.data for b in bufs), by_coordinate.ctypes.data, residual.ctypes.data)
        return by_coordinate.T.copy(), residual, count

    return c_polish


def _problem(rng, scale):
    """Lines through a known pose at ``scale`` (sides about ``scale``), the pose, its sides;
    the Jacobian there conditioned to 100 at most, so the rounding of ``d`` moves the zero by
    less than 1e-13 ``scale``."""
    while True:
        P = scale * rng.uniform(-1.0, 1.0, (3, 3))
        u = rng.standard_normal((3, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        pose = scale * rng.uniform(-0.5, 0.5, 3)
        B = P + pose[:, None] * u
        d = np.array([np.linalg.norm(B[i] - B[j]) for i, j in SIDES])
        if np.linalg.cond(distance_equations(P, u, d, pose)[1]) <= 100:
            return P, u, d, pose


@pytest.mark.parametrize("scale", [1.0, 10.0, 1e4])
def test_a_pose_is_left_and_an_offset_is_polished(polish, scale):
    rng = np.random.default_rng(int(scale))
    on_pose = polished_total = 0
    for _ in range(30):
        P, u, d, pose = _problem(rng, scale)
        offsets = np.array([0, 0, 0, 0, 1e-6, 1e-8, 1e-9, 1e-10])
        t0 = pose + scale * offsets[:, None] * rng.choice([-1.0, 1.0], (DEGREE, 3))
        limit = POLISH_ABOVE * EPS * d.max()
        before = side_error(
            np.repeat(P[None], DEGREE, 0), np.repeat(u[None], DEGREE, 0), np.repeat(d[None], DEGREE, 0), t0
        )
        t, after, count = polish(P, u, d, t0)
        needs = ~(before <= limit)
        assert count == int(needs.sum())  # the rule, and the count reported
        assert np.array_equal(t[~needs], t0[~needs])  # left bit for bit
        assert np.array_equal(after[~needs], before[~needs])
        assert needs[4:].all()  # every offset asks for the polish
        assert np.abs(t[4:] - pose).max() <= 1e-13 * scale, t[4:] - pose
        assert after[4:].max() <= 1e-13 * scale
        on_pose += int((~needs[:4]).sum())
        polished_total += count
    assert on_pose >= 100  # most poses need no polish: the polish is the exception
    assert polished_total >= 120
