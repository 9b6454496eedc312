"""The tests' own tolerances, in one place.

The tolerances the runtime and the C solver share (``MATCH_TOL``, ``RESIDUAL_TOL``,
``RESIDUAL_GOAL``, ``MISS_TOL``, ``SAME_POSE_TOL``, ...) are read from
``ppsfda_fast.generated.contracts`` by the tests; none of them is repeated here.
"""

from __future__ import annotations

#: a pose at a double root (a singular configuration) is accurate to about sqrt(eps)
DOUBLE_ROOT_TOL = 1e-7

#: property draws whose three line directions span less volume than this are nearly coplanar
MIN_VOLUME = 1e-3
#: property draws with a side shorter than this, relative to the scale, have a tiny platform
MIN_SIDE = 1e-2
#: property draws whose known pose has ``|det J| / prod(2 d_k)`` below this sit near a singular
#: configuration (e.g. a side equal to the distance of its two lines), where rounding the
#: sides to floats may leave no real pose at all
MIN_JACOBIAN = 1e-3

#: two floating-point evaluations of one octic (two eliminations, or two designs' octics
#: scaled to one another) agree to this, relative to their largest coefficient
COEFFICIENT_TOL = 1e-9
#: a generated function compiled from its C header agrees with its NumPy twin to this (relative)
C_HEADER_TOL = 1e-12

#: a solve that takes longer than this (seconds) hangs (it takes a few ms)
HANG_SECONDS = 5.0
