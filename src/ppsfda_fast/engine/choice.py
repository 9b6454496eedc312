"""The one choice of engine: the compiled C solver where it is built, NumPy otherwise.

Both engines run the same algorithm (:mod:`ppsfda_fast.engine.modes`) and read the same
contracts; rows either engine cannot decide in floating point go to the exact path.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable

import numpy as np

from ppsfda_fast.engine import compiled, fallback
from ppsfda_fast.engine.modes import Modes, find_modes
from ppsfda_fast.errors import InputError
from ppsfda_fast.generated.contracts import MAX_THREADS

#: ``compiled``: the C solver; ``numpy``: the vectorised NumPy engine; ``auto``: compiled when built
ENGINES = ("auto", "compiled", "numpy")

ModeFinder = Callable[[np.ndarray, np.ndarray, np.ndarray, bool], Modes]


def engine_in_use(engine: str) -> str:
    """``"compiled"`` or ``"numpy"``: what ``engine`` (one of ``ENGINES``) runs on here."""
    if engine not in ENGINES:
        raise InputError(f"engine: must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "compiled" and not compiled.AVAILABLE:
        raise InputError(f"engine: {fallback.NOT_BUILT}")
    return "compiled" if engine != "numpy" and compiled.AVAILABLE else "numpy"


def default_threads() -> int:
    """The cores this process may run on (all of them, unless an affinity mask says less)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # not on Linux
        return max(os.cpu_count() or 1, 1)


def threads_in_use(threads: int | None) -> int:
    """``threads`` validated; None means :func:`default_threads`."""
    if threads is None:
        return default_threads()
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or not 1 <= threads <= MAX_THREADS:
        raise InputError(f"threads: must be a whole number from 1 to {MAX_THREADS}, got {threads!r}")
    return int(threads)


def mode_finder(engine: str = "auto", certify: bool = False) -> ModeFinder:
    """``find_modes(P, u, d, cga)`` of ``engine``; with ``certify``, every row proved by
    python-flint (the NumPy engine's ``certify_all``, whatever ``engine`` says)."""
    in_use = engine_in_use(engine)
    if certify:
        return functools.partial(find_modes, certify_all=True)
    return compiled.find_modes_compiled if in_use == "compiled" else find_modes
