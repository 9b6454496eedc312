"""Every refusal of ppsfda, in one place.

Each message starts with the field it is about (``d: ...``, ``--inputs: ...``); the
command line prints it on one line and exits with code 2.
"""

from __future__ import annotations

from typing import Any

from ppsfda_fast.generated.contracts import ECHO_CHARS


def printable(text: str) -> str:
    """``text`` with every character that is not printable (a control character, a line
    or paragraph separator, a format character) escaped as Python writes it (``\\x1b``)."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def cut(text: str) -> str:
    """``text`` for a message or the terminal: control and other unprintable characters
    (ESC, CR, a newline, bidirectional overrides) escaped as ``\\x1b``, ``\\r``..., then cut
    to ``ECHO_CHARS`` characters (a 50 MB value must not come back as a 50 MB line).
    Every path, name, unit and value a message or a report echoes goes through here."""
    head = printable(text[:ECHO_CHARS])
    if len(head) <= ECHO_CHARS and len(text) <= ECHO_CHARS:
        return head
    return f"{head[:ECHO_CHARS]}... ({len(text)} characters)"


def shown(value: Any) -> str:
    """``repr(value)``, cut (:func:`cut`)."""
    return cut(repr(value))


class PpsfdaError(ValueError):
    """Something ppsfda refuses; the message names the field."""


class MechanismError(PpsfdaError):
    """A mechanism (a file, a dict or arrays) that cannot be used."""


class InputError(PpsfdaError):
    """An input or an option that cannot be used: actuated values, ranges, engines, paths."""


class DegenerateError(PpsfdaError):
    """The mechanism or its inputs are degenerate (parallel axes, non-finite octic); the
    message says how."""
