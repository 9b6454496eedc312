"""Input files of ``batch`` and ``track``: one reader for both.

- ``.npy``: an ``(N, 3)`` array of the inputs (memory-mapped).  An ``.npz`` archive
  given under a ``.npy`` name is named as such.
- ``.csv``: a header naming the columns, then rows of three numbers.
  - The header is ``l1, l2, l3`` for an ``l``-actuated mechanism, or ``t1, t2, t3`` when
    ``t`` is actuated, in any order. Any other header is refused: a header is never
    guessed, so a first row of numbers is never mistaken for one, nor one for a row.
  - A UTF-8 byte-order mark is accepted. Blank lines are skipped.
  - A line whose first non-blank character is ``#`` is a comment. A ``#`` anywhere
    else (a trailing comment) is refused with its line number: ``float`` would not read
    it, and dropping it silently could drop a value.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from ppsfda_fast.errors import InputError, cut
from ppsfda_fast.generated.contracts import MAX_MAGNITUDE

#: the first bytes of a ZIP archive (an .npz)
_ZIP_MAGIC = b"PK\x03\x04"


def as_inputs(values: Any, name: str = "inputs", start: int = 0) -> np.ndarray:
    """``values`` as an ``(N, 3)`` float array of finite inputs of at most ``MAX_MAGNITUDE``
    (a list, tuple or array); refused in one line naming ``name`` otherwise (a bad row by
    its number plus ``start``: the row of a block in the whole input)."""
    raw = np.asarray(values)
    if raw.dtype.kind not in "iuf":
        raise InputError(f"{name}: expected real numbers, got an array of {raw.dtype}")
    a = raw.astype(float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"{name}: expected N rows of 3 values, got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
    if bad.size:
        raise InputError(f"{name}: row {start + bad[0]} is not finite ({a[bad[0]].tolist()})")
    big = np.flatnonzero((np.abs(a) > MAX_MAGNITUDE).any(axis=1))
    if big.size:
        raise InputError(
            f"{name}: row {start + big[0]} has a value beyond {MAX_MAGNITUDE:g} in magnitude ({a[big[0]].tolist()}): "
            "its square would overflow"
        )
    return a


def read_inputs(path: str | Path, actuated: str, flag: str = "--inputs") -> np.ndarray:
    """The inputs ``(N, 3)`` in ``path`` (``.npy`` or ``.csv``), for a mechanism whose
    ``actuated`` joints are ``"l"`` or ``"t"``.  Every refusal is one line naming ``flag``."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".npy", ".csv"):
        raise InputError(f"{flag}: {cut(str(path))} is neither .npy nor .csv")
    try:
        if suffix == ".npy":
            with open(path, "rb") as handle:
                if handle.read(4) == _ZIP_MAGIC:
                    raise InputError(
                        f"{flag}: {cut(str(path))} is an .npz archive, not a .npy array (save the (N, 3) inputs "
                        "with numpy.save)"
                    )
            values = np.load(path, mmap_mode="r", allow_pickle=False)
            if not isinstance(values, np.ndarray):
                raise InputError(f"{flag}: {cut(str(path))} does not hold one array")
            return as_inputs(values, flag)
        return as_inputs(_read_csv(path, actuated, flag), flag)
    except (OSError, ValueError, UnicodeDecodeError, csv.Error) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{flag}: cannot read {cut(str(path))} ({exc.__class__.__name__}: {cut(str(exc))})") from None


def _read_csv(path: Path, actuated: str, flag: str) -> np.ndarray:
    names = [f"{actuated}{i}" for i in (1, 2, 3)]
    expected = ", ".join(names)
    where = f"{flag}: {cut(str(path))}"
    with open(path, newline="", encoding="utf-8-sig") as handle:
        lines = []
        for n, text in enumerate(handle, 1):
            stripped = text.strip()
            if not stripped or stripped.startswith("#"):
                continue
            if "#" in stripped:
                raise InputError(f"{where}: line {n}: a comment after values (a line may be a # comment, or values)")
            lines.append((n, next(csv.reader([stripped]))))
    if not lines:
        raise InputError(f"{where}: empty (expected a header naming {expected}, then rows)")
    line, header = lines[0]
    header = [c.strip().lower() for c in header]
    if sorted(header) != names:
        other = "t" if actuated == "l" else "l"
        hint = f"; the actuated joints are {actuated}" if sorted(header) == [f"{other}{i}" for i in (1, 2, 3)] else ""
        raise InputError(f"{where}: line {line}: header must name {expected}, got {cut(', '.join(header))!r}{hint}")
    if len(lines) == 1:
        raise InputError(f"{where}: no rows after the header")
    order = [header.index(name) for name in names]
    rows = np.empty((len(lines) - 1, 3))
    for r, (line, row) in enumerate(lines[1:]):
        if len(row) != 3:
            raise InputError(f"{where}: line {line}: expected 3 values ({expected}), got {len(row)}")
        for c, (name, k) in enumerate(zip(names, order)):
            try:
                rows[r, c] = float(row[k])
            except ValueError:
                raise InputError(f"{where}: line {line}: {name} is not a number ({cut(row[k].strip())!r})") from None
            if not np.isfinite(rows[r, c]):
                raise InputError(f"{where}: line {line}: {name} is not finite ({cut(row[k].strip())!r})")
    return rows
