"""Every refusal of ppsfda, in one place.

Each message starts with the field it is about (``d: ...``, ``--inputs: ...``); the
command line prints it on one line and exits with code 2.
"""

from __future__ import annotations


class PpsfdaError(ValueError):
    """Something ppsfda refuses; the message names the field."""


class MechanismError(PpsfdaError):
    """A mechanism (a file, a dict or arrays) that cannot be used."""


class InputError(PpsfdaError):
    """An input or an option that cannot be used: actuated values, ranges, engines, paths."""


class DegenerateError(PpsfdaError):
    """The mechanism or its inputs are degenerate (parallel axes, non-finite octic); the
    message says how."""
