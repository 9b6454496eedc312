"""Input files of ``batch`` and ``track``: one reader for both.

Both must be regular files: a FIFO, a device (``/dev/zero``) or a directory is refused
in one line, without being opened for reading (nothing blocks, nothing is read without end).

- ``.npy``: an ``(N, 3)`` array of the inputs (memory-mapped).  Its header is checked
  before the data is touched: an empty file, an ``.npz`` archive under a ``.npy`` name,
  values that are not real numbers (Python objects: pickled data) and a shape the file
  does not hold (a header claiming ``(2**62, 3)``) are each named in one line.
- ``.csv``: a header naming the columns, then rows of three numbers.
  - The header is ``l1, l2, l3`` for an ``l``-actuated mechanism, or ``t1, t2, t3`` when
    ``t`` is actuated, in any order. Any other header is refused: a header is never
    guessed, so a first row of numbers is never mistaken for one, nor one for a row.
  - A UTF-8 byte-order mark is accepted. Blank lines are skipped.
  - A value is an ASCII decimal number (``5``, ``-0.5``, ``1e3``; ``nan`` and ``inf`` are
    read and refused as not finite): Python's ``float`` also takes ``5_0`` (as 50) and
    digits of other scripts, which are refused with their line.
  - Memory stays proportional to the array (24 bytes a row), whatever the file's size.
    A file of plain rows (only ASCII numbers, commas and blanks; no blank, comment or
    quoted line) is parsed by ``numpy.loadtxt`` in blocks of lines, 3.6x faster than
    line by line; any other file is read again from its start, line by line, by the
    checked reader, whose refusals name the line (a file found not plain near its end is
    so read twice, 1.3x the checked reader's time).  Both give the same doubles: within
    the plain bytes, ``loadtxt`` takes exactly the numbers the checked reader takes, and
    rounds them as Python's ``float`` does.
  - A line whose first non-blank character is ``#`` is a comment. A ``#`` anywhere
    else (a trailing comment) is refused with its line number: ``float`` would not read
    it, and dropping it silently could drop a value.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import re
import stat
from collections.abc import Generator, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from ppsfda_fast.errors import InputError, PpsfdaError, cut
from ppsfda_fast.generated.contracts import MAX_MAGNITUDE

#: the first bytes of a ZIP archive (an .npz)
_ZIP_MAGIC = b"PK\x03\x04"
#: a number in a CSV: ASCII decimal float syntax (``nan``, ``inf`` too, refused later as not finite)
_NUMBER = re.compile(r"[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf|infinity|nan)", re.IGNORECASE)
#: the longest line of a CSV read (a file with no line break is not read whole)
_LINE_CHARS = 1 << 16
#: rows a CSV's array starts with; it doubles as it fills
_FIRST_ROWS = 1024
#: the bytes of a CSV read at a time by its plain reader (:func:`_plain_rows`)
_PLAIN_BLOCK = 1 << 16
#: the longest line the plain reader takes (longer ones are left to the checked reader)
_PLAIN_LINE = 1 << 10
#: the bytes of a plain CSV's rows: ASCII digits, ``.eE+-``, the comma, space, tab, ``\r`` and ``\n``
_PLAIN_BYTES = np.zeros(256, dtype=bool)
_PLAIN_BYTES[np.frombuffer(b"0123456789.eE+-, \t\r\n", dtype=np.uint8)] = True
_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
)


def file_kind(mode: int) -> str:
    """What a file of ``st_mode`` ``mode`` that is not a regular file is, for a message."""
    return next((what for test, what in _KINDS if test(mode)), "not a regular file")


def open_regular(path: Path, where: str, error: type[PpsfdaError] = InputError) -> IO[bytes]:
    """``path`` opened for reading (binary) when it is a regular file; anything else (a FIFO,
    a device, a directory) is refused in one line starting with ``where``, raising ``error``.
    It is opened without blocking (a FIFO with no writer would wait forever) and checked on
    the open file, so nothing can be swapped in between."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise error(f"{where}: cannot read ({exc.__class__.__name__}: {cut(exc.strerror or str(exc))})") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise error(f"{where}: is {file_kind(mode)}, not a regular file; it is not read")
    if hasattr(os, "set_blocking"):
        os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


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
    where = f"{flag}: {cut(str(path))}"
    try:
        if suffix == ".csv":
            with open_regular(path, where) as handle:
                return as_inputs(_read_csv(handle, actuated, where), flag)
        check_npy(path, flag)
        values = np.load(path, mmap_mode="r", allow_pickle=False)
        if not isinstance(values, np.ndarray):
            raise InputError(f"{where}: does not hold one array")
        return as_inputs(values, flag)
    except (OSError, ValueError, UnicodeDecodeError, csv.Error, EOFError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{where}: cannot read ({exc.__class__.__name__}: {cut(str(exc))})") from None


def check_npy(path: Path, flag: str = "--inputs") -> None:
    """Refuse, from its header and before the data is touched, an ``.npy`` that is not a
    regular file of ``(N, 3)`` real numbers, in one line naming ``flag``."""
    where = f"{flag}: {cut(str(path))}"
    with open_regular(path, where) as handle:
        _check_npy(handle, where, flag)


def _check_npy(handle: IO[bytes], where: str, flag: str) -> None:
    """Refuse, from its header, an ``.npy`` that does not hold ``(N, 3)`` real numbers (the
    dtype and shape in :func:`as_inputs`'s words, naming ``flag``)."""
    size = os.fstat(handle.fileno()).st_size
    if size == 0:
        raise InputError(f"{where}: is empty (0 bytes); expected an .npy array of N rows of 3 values")
    if handle.read(4) == _ZIP_MAGIC:
        raise InputError(f"{where}: is an .npz archive, not a .npy array (save the (N, 3) inputs with numpy.save)")
    handle.seek(0)
    try:
        version = np.lib.format.read_magic(handle)
        read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        shape, _, dtype = read_header(handle)
    except (ValueError, SyntaxError, EOFError) as exc:
        raise InputError(f"{where}: not an .npy array ({cut(str(exc))})") from None
    if dtype.hasobject:
        raise InputError(f"{where}: holds Python objects (pickled data), not numbers; it is not loaded")
    if dtype.kind not in "iuf":
        raise InputError(f"{flag}: expected real numbers, got an array of {cut(str(dtype))}")
    if len(shape) != 2 or shape[1] != 3:
        raise InputError(f"{flag}: expected N rows of 3 values, got shape {cut(str(shape))}")
    needed, held = shape[0] * shape[1] * dtype.itemsize, size - handle.tell()  # Python integers: no overflow
    if needed > held:
        raise InputError(
            f"{where}: its header says shape {shape}, {needed} bytes of data, but the file holds {held} (cut short?)"
        )


def _data_lines(handle: IO[bytes], where: str) -> Generator[tuple[int, list[str]], None, None]:
    """``(line number, cells)`` of each line that is neither blank nor a comment.  The text
    wrapper is detached when the lines end, fail or are closed: ``handle`` stays its
    caller's to close (a wrapper collected unclosed warned ``ResourceWarning``)."""
    text = io.TextIOWrapper(handle, encoding="utf-8-sig", newline="")
    try:
        for n, line in enumerate(iter(lambda: text.readline(_LINE_CHARS), ""), 1):
            if len(line) == _LINE_CHARS and not line.endswith("\n"):
                raise InputError(f"{where}: line {n}: longer than {_LINE_CHARS} characters (a row is three numbers)")
            stripped = line.strip()
            if not stripped or stripped.startswith("#"):
                continue
            if "#" in stripped:
                raise InputError(f"{where}: line {n}: a comment after values (a line may be a # comment, or values)")
            yield n, (stripped.split(",") if '"' not in stripped else next(csv.reader([stripped])))
    finally:
        text.detach()


def _read_csv(handle: IO[bytes], actuated: str, where: str) -> np.ndarray:
    """The rows of a CSV: a file of plain rows by :func:`_plain_rows`, any other by
    :func:`_checked_rows`, which reads it from the start and names the line of a refusal."""
    rows = _plain_rows(handle, actuated)
    if rows is not None:
        return rows
    handle.seek(0)
    return _checked_rows(handle, actuated, where)


def _column_order(cells: list[str], actuated: str) -> list[int] | None:
    """The column of each of ``actuated`` 1, 2, 3 in a header's cells (blanks around a
    name and its case ignored, any order); None when they name other columns."""
    names = [f"{actuated}{i}" for i in (1, 2, 3)]
    header = [c.strip().lower() for c in cells]
    return [header.index(name) for name in names] if sorted(header) == names else None


def _plain_rows(handle: IO[bytes], actuated: str) -> np.ndarray | None:
    """The rows of a CSV of plain rows, parsed by ``numpy.loadtxt`` a block of lines at a
    time (:data:`_PLAIN_BLOCK` bytes: memory stays proportional to the array); None, having
    read part of the file, when any line is not plain.  Plain: after a header line (a
    UTF-8 byte-order mark allowed), every line is a row of three fields, each a finite
    number ``loadtxt`` reads, in at most :data:`_PLAIN_LINE` bytes of :data:`_PLAIN_BYTES`
    (ASCII digits, ``.eE+-``, the comma, space, tab, and ``\r`` and ``\n`` ending it).
    Within those bytes ``loadtxt`` (Python's correctly rounded ``float``) takes exactly the
    numbers of :data:`_NUMBER`, so the values are those :func:`_checked_rows` reads; every
    other file (a blank or comment line, quotes, ``nan``, an error) is left to it."""
    first = handle.readline(_PLAIN_LINE + 1)
    line = first.removeprefix(b"\xef\xbb\xbf").rstrip(b"\r\n")
    if not first.endswith(b"\n") or not line.isascii() or any(c in line for c in (b'"', b"#", b"\r")):
        return None  # quotes, a comment, or a \r that ends a line for the checked reader
    order = _column_order(line.decode("ascii").split(","), actuated)
    if order is None:
        return None
    blocks, rest = [], b""
    while True:
        data = handle.read(_PLAIN_BLOCK)
        text = rest + data
        cut_at = len(text) if not data else text.rfind(b"\n") + 1
        text, rest = text[:cut_at], text[cut_at:]
        if len(rest) > _PLAIN_LINE:
            return None
        if text:
            block = _plain_block(text)
            if block is None:
                return None
            blocks.append(block[:, order])
        if not data:
            break
    return np.concatenate(blocks) if blocks else None


def _plain_block(text: bytes) -> np.ndarray | None:
    """The ``(n, 3)`` rows of whole lines ``text`` when each is plain (:func:`_plain_rows`):
    only :data:`_PLAIN_BYTES`, at most :data:`_PLAIN_LINE` bytes, one row of 3 finite
    values a line (``loadtxt`` refuses a ``\r`` inside a line and skips a blank line,
    so a blank line, or a line of other than 3 fields, does not give one)."""
    codes = np.frombuffer(text, dtype=np.uint8)
    if not _PLAIN_BYTES[codes].all():
        return None  # loadtxt would also strip \v, \f and \x1c-\x1f from a cell
    breaks = np.flatnonzero(codes == ord("\n"))
    if text[-1:] != b"\n":
        breaks = np.append(breaks, len(text))
    lengths = np.diff(breaks, prepend=-1) - 1
    if (lengths > _PLAIN_LINE).any() or (lengths == 0).any():
        return None  # a blank line: a block of them would make loadtxt warn "no data"
    try:
        rows = np.loadtxt(io.StringIO(text.decode("ascii")), delimiter=",", dtype=np.float64, ndmin=2, comments=None)
    except ValueError:
        return None
    return rows if rows.shape == (len(breaks), 3) and np.isfinite(rows).all() else None


def _checked_rows(handle: IO[bytes], actuated: str, where: str) -> np.ndarray:
    """The rows of a CSV, checked line by line (:func:`_checked_lines`); its lines closed
    before ``handle`` is (their text wrapper detached, not left to the collector)."""
    with contextlib.closing(_data_lines(handle, where)) as lines:
        return _checked_lines(lines, actuated, where)


def _checked_lines(lines: Iterator[tuple[int, list[str]]], actuated: str, where: str) -> np.ndarray:
    """The rows of a CSV's data lines (:func:`_data_lines`), checked and parsed as they are
    read into an array that doubles as it fills (in place, ``ndarray.resize``): memory
    stays proportional to the array."""
    names = [f"{actuated}{i}" for i in (1, 2, 3)]
    expected = ", ".join(names)
    first = next(lines, None)
    if first is None:
        raise InputError(f"{where}: empty (expected a header naming {expected}, then rows)")
    line, cells = first
    order = _column_order(cells, actuated)
    if order is None:
        other = "t" if actuated == "l" else "l"
        hint = f"; the actuated joints are {actuated}" if _column_order(cells, other) is not None else ""
        header = ", ".join(c.strip().lower() for c in cells)
        raise InputError(f"{where}: line {line}: header must name {expected}, got {cut(header)!r}{hint}")
    rows = np.empty((_FIRST_ROWS, 3))
    count = 0
    for line, row in lines:
        if len(row) != 3:
            raise InputError(f"{where}: line {line}: expected 3 values ({expected}), got {len(row)}")
        if count == rows.shape[0]:
            rows.resize((2 * count, 3), refcheck=False)
        cells = [row[k].strip(" \t") for k in order]
        for k, (name, cell) in enumerate(zip(names, cells)):
            if not _NUMBER.fullmatch(cell):
                raise InputError(
                    f"{where}: line {line}: {name} is not a number ({cut(cell)!r}; ASCII decimal digits only)"
                )
            rows[count, k] = value = float(cell)
            if not math.isfinite(value):
                raise InputError(f"{where}: line {line}: {name} is not finite ({cut(cell)!r})")
        count += 1
    if count == 0:
        raise InputError(f"{where}: no rows after the header")
    rows.resize((count, 3), refcheck=False)
    return rows
