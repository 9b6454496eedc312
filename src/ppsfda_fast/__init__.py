"""ppsfda: closed-form forward displacement analysis of 3-PPS parallel mechanisms.

The octic and the back substitution are generated from the CGA derivation of
Huang, Ma and Su, Mech. Mach. Theory 137 (2019) 280-296 (see ``derive/``).
"""

from ppsfda_fast.api.batch import BatchResult, solve_batch
from ppsfda_fast.api.solve import Pose, Solution, solve
from ppsfda_fast.errors import DegenerateError, InputError, MechanismError, PpsfdaError
from ppsfda_fast.model.mechanism import Mechanism, load_mechanism, mechanism_from_arrays, mechanism_from_dict


def __getattr__(name: str) -> str:
    """``__version__``, read from the installed distribution when first asked for
    (``importlib.metadata`` costs 20 ms at start-up)."""
    if name != "__version__":
        raise AttributeError(f"module 'ppsfda_fast' has no attribute {name!r}")
    from importlib import metadata

    try:
        return metadata.version("ppsfda")
    except metadata.PackageNotFoundError:  # run from a checkout that is not installed
        return "0+unknown"


__all__ = [
    "BatchResult",
    "DegenerateError",
    "InputError",
    "Mechanism",
    "MechanismError",
    "Pose",
    "PpsfdaError",
    "Solution",
    "__version__",
    "load_mechanism",
    "mechanism_from_arrays",
    "mechanism_from_dict",
    "solve",
    "solve_batch",
]
