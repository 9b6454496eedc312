"""Whether the compiled engine was built, and the one announcement when it was not.

An install without a C compiler (``setup.py``: none found) has no extension
``_fastmodes``; the NumPy engine then serves every call, over 10x slower on batches (docs/benchmarks.md).
``import ppsfda_fast`` says so once per process (:func:`announce`, a
:class:`EngineFallbackWarning`), ``ppsfda --version`` in its engine line, and
``--engine compiled`` in its refusal, each with :data:`HINT`.  The check reads no
extension and loads no NumPy: it runs at the package's import.
"""

from __future__ import annotations

import warnings
from importlib.util import find_spec

#: how to get the compiled engine
HINT = (
    "install a C compiler (e.g. apt install gcc), then "
    "pip install --force-reinstall --no-cache-dir --no-binary ppsfda ppsfda, or install a binary wheel of ppsfda"
)
#: the engine's state when it is not built (``ppsfda --version``: "compiled engine: ...")
STATE = f"not built: the NumPy engine serves (over 10x slower on batches); {HINT}"
#: what the runtime says when the engine is not built
NOT_BUILT = f"the compiled engine is {STATE}"


class EngineFallbackWarning(RuntimeWarning):
    """ppsfda runs without its compiled engine (:data:`NOT_BUILT`)."""


def built() -> bool:
    """Whether the extension ``ppsfda_fast.engine._fastmodes`` is installed (found, not loaded)."""
    return find_spec("ppsfda_fast.engine._fastmodes") is not None


_announced = False


def announce() -> None:
    """Warn once per process (:class:`EngineFallbackWarning`) when the engine is not built.
    The warning is the package's, at no source line: it prints as one line, on the
    command line too (``ppsfda_fast:0: EngineFallbackWarning: ...``)."""
    global _announced
    if _announced or built():
        return
    _announced = True
    warnings.warn_explicit(NOT_BUILT, EngineFallbackWarning, "ppsfda_fast", 0, module="ppsfda_fast")
