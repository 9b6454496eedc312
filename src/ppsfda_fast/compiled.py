"""The compiled path (being rewritten)."""
from __future__ import annotations
import numpy as np
from ppsfda_fast.modes import Modes, find_modes
_fastmodes = None
AVAILABLE = False

def find_modes_compiled(P: np.ndarray, u: np.ndarray, d: np.ndarray, cga: bool = False) -> Modes:
    raise RuntimeError("the compiled extension is not built")
