"""The built-in files (``ppsfda examples``): the mechanisms, as TOML files, and a
trajectory for ``ppsfda track``, as CSV; each is printed as packaged by ``ppsfda examples NAME``."""

from __future__ import annotations

from importlib import resources

from ppsfda_fast.errors import InputError, cut

#: the built-in mechanisms, by name (``examples/NAME.toml``)
BUILTIN_EXAMPLES = ("example1", "example2")
#: the other built-in files, by file name: Example 1's inputs across a fold, for ``track``
BUILTIN_FILES = ("example1-fold.csv",)


def builtin_text(name: str) -> str:
    """The text of a built-in: a mechanism by name (its TOML) or a file of :data:`BUILTIN_FILES`.
    Any other name is refused in one line."""
    if name in BUILTIN_EXAMPLES:
        name = f"{name}.toml"
    elif name not in BUILTIN_FILES:
        raise InputError(
            f"NAME: {cut(name)} is not a built-in (built-ins: {', '.join((*BUILTIN_EXAMPLES, *BUILTIN_FILES))})"
        )
    return resources.files(__name__).joinpath(name).read_text(encoding="utf-8")
