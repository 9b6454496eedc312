"""ppsfda: closed-form forward displacement analysis of 3-PPS parallel mechanisms.

The octic and the back substitution are generated from the CGA derivation of
Huang, Ma and Su, Mech. Mach. Theory 137 (2019) 280-296 (see ``derive/``).
"""

# first: on the command line, a stop signal from here on is one line (ppsfda_fast.signals)
from ppsfda_fast import signals  # noqa: F401, I001
from ppsfda_fast.engine import fallback  # noqa: I001

from importlib import import_module
from typing import TYPE_CHECKING, Any

fallback.announce()  # once, when the compiled engine is not built (NumPy serves)

if TYPE_CHECKING:
    from ppsfda_fast.api.batch import BatchResult, solve_batch
    from ppsfda_fast.api.solve import Pose, Solution, solve
    from ppsfda_fast.errors import DegenerateError, InputError, MechanismError, PpsfdaError
    from ppsfda_fast.model.mechanism import Mechanism, load_mechanism, mechanism_from_arrays, mechanism_from_dict

#: where each public name lives; imported when first asked for, so that importing the
#: package costs nothing and the command line can install its signal handlers before
#: NumPy loads (``ppsfda_fast.signals``)
_HOMES = {
    **dict.fromkeys(("BatchResult", "solve_batch"), "ppsfda_fast.api.batch"),
    **dict.fromkeys(("Pose", "Solution", "solve"), "ppsfda_fast.api.solve"),
    **dict.fromkeys(("DegenerateError", "InputError", "MechanismError", "PpsfdaError"), "ppsfda_fast.errors"),
    **dict.fromkeys(
        ("Mechanism", "load_mechanism", "mechanism_from_arrays", "mechanism_from_dict"), "ppsfda_fast.model.mechanism"
    ),
}


def __getattr__(name: str) -> Any:
    """A public name, imported from its module when first asked for (:data:`_HOMES`), and
    ``__version__``, read from the installed distribution (``importlib.metadata`` costs
    20 ms at start-up)."""
    if name in _HOMES:
        value = getattr(import_module(_HOMES[name]), name)
        globals()[name] = value
        return value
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
