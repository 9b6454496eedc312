"""Limb frames ``x_i, y_i, z_i`` (paper Eqs. 16-17; docs/mechanism-format.md).

Default rule: rotate about ``z`` by ``beta_i`` (Eq. 17), then about the new ``x``
by ``alpha_i`` (Eq. 16), so ``x_i = normalize(e3 x z_i)`` with a non-negative
x-component (``x_i = e1`` when ``z_i`` is parallel to ``e3``) and
``y_i = z_i x x_i``.  Explicit ``x_i`` replace the rule.
"""

from __future__ import annotations

import numpy as np

from ppsfda_fast.generated.contracts import VERTICAL_AXIS_TOL


def default_x_axis(z: np.ndarray) -> np.ndarray:
    """``x_i`` of the default rule for the unit axis ``z`` (Eqs. 16-19)."""
    x = np.cross([0.0, 0.0, 1.0], z)
    norm = np.linalg.norm(x)
    if norm < VERTICAL_AXIS_TOL:
        return np.array([1.0, 0.0, 0.0])
    x = x / norm
    return -x if x[0] < 0 else x


def limb_frames(Z: np.ndarray, X: np.ndarray | None = None) -> np.ndarray:
    """Frames as an array ``(3 limbs, 3 axes x, y, z, 3 coordinates)``."""
    frames = np.empty((3, 3, 3))
    for i in range(3):
        z = Z[i]
        x = default_x_axis(z) if X is None else X[i]
        frames[i] = (x, np.cross(z, x), z)
    return frames
