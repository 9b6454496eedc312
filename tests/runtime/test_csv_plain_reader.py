"""The CSV reader's two paths (``model/readers.py``): a file of plain rows is parsed by
``numpy.loadtxt`` in blocks (``_plain_rows``); every other file is read from the start by
the checked reader (``_checked_rows``), which names the line of a refusal.

The checked reader is the reference: on every file, read_inputs gives its array bit for
bit, or its refusal word for word.  The plain path must be taken where it should be
(counted: a path that always declined would pass the equality tests as a slowdown)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest

from ppsfda_fast.errors import InputError
from ppsfda_fast.model import readers
from ppsfda_fast.model.readers import read_inputs

HEADER = "l1,l2,l3\n"


def checked(path: Path) -> np.ndarray | str:
    """What read_inputs gives by the checked reader alone: the array, or the refusal."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(readers, "_plain_rows", lambda handle, actuated: None)
        return read(path)


def read(path: Path) -> np.ndarray | str:
    try:
        return read_inputs(path, "l")
    except InputError as exc:
        return str(exc)


def plain(path: Path) -> np.ndarray | None:
    with open(path, "rb") as handle:
        return readers._plain_rows(handle, "l")


def same(a: np.ndarray | str, b: np.ndarray | str) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def savetxt_csv(values: np.ndarray) -> bytes:
    """``values`` (n, 3) as ``numpy.savetxt`` writes them (``%.17g``) under the header l1,l2,l3."""
    buf = io.BytesIO()
    np.savetxt(buf, values, fmt="%.17g", delimiter=",", header="l1,l2,l3", comments="")
    return buf.getvalue()


def write(tmp_path: Path, data: bytes, name: str = "in.csv") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


PLAIN = {
    "savetxt %.17g": savetxt_csv(np.random.default_rng(3).uniform(-9, 9, (3000, 3))),
    "short decimals": b"l1,l2,l3\n5,5.5,-0.25\n4.75,5,5e0\n",
    "CRLF": b"l1,l2,l3\r\n5,5,5\r\n5.5,5,5\r\n",
    "byte-order mark": b"\xef\xbb\xbfl1,l2,l3\n5,5,5\n",
    "blanks in cells": b"l1 , l2 ,l3\n 5 ,\t5.5 , 5\n",
    "columns in another order": b"l3,l1,l2\n1,2,3\n4,5,6\n",
    "no final line break": b"l1,l2,l3\n5,5,5\n6,6,6",
    "forms of _NUMBER": b"l1,l2,l3\n+5,5.,.5e1\n5E0,5.0,50e-1\n-0,0005,1e+0\n",
}


@pytest.mark.parametrize("name", sorted(PLAIN))
def test_plain_files_take_the_plain_path_and_read_as_the_checked_reader(tmp_path, name):
    path = write(tmp_path, PLAIN[name])
    assert plain(path) is not None  # the plain path was taken
    expected = checked(path)
    assert not isinstance(expected, str)
    assert same(read(path), expected)
    assert same(readers.as_inputs(plain(path)), expected)


def test_a_file_larger_than_a_block_is_read_across_its_blocks(tmp_path, monkeypatch):
    """Lines cut by a block's end are carried into the next block."""
    monkeypatch.setattr(readers, "_PLAIN_BLOCK", 37)  # a block ends inside most lines
    values = np.random.default_rng(4).uniform(1, 9, (500, 3))
    path = write(tmp_path, savetxt_csv(values))
    assert plain(path) is not None
    assert same(read(path), values) and same(read(path), checked(path))


NOT_PLAIN = {
    "a blank line": b"l1,l2,l3\n5,5,5\n\n6,6,6\n",
    "a blank line of spaces": b"l1,l2,l3\n5,5,5\n   \n6,6,6\n",
    "a comment line": b"l1,l2,l3\n# from the rig\n5,5,5\n",
    "a trailing comment": b"l1,l2,l3\n5,5,5 # bad\n",
    "a comment before the header": b"# rig 3\nl1,l2,l3\n5,5,5\n",
    "quoted cells": b'l1,l2,l3\n"5","5","5"\n',
    "a quoted header": b'"l1","l2","l3"\n5,5,5\n',
    "nan": b"l1,l2,l3\n5,nan,5\n",
    "inf": b"l1,l2,l3\n5,5,-inf\n",
    "an overflow to inf": b"l1,l2,l3\n5,1e400,5\n",
    "a lone carriage return": b"l1,l2,l3\n5,5\r,5\n",
    "a carriage return ending the header": b"l1,l2,l3\r5,5,5\n",
    "a carriage return inside the header": b"l1,l2\r,l3\n5,5,5\n",
    "four fields": b"l1,l2,l3\n5,5,5,5\n",
    "two fields": b"l1,l2,l3\n5,5\n",
    "an empty field": b"l1,l2,l3\n5,,5\n",
    "a trailing comma": b"l1,l2,l3\n5,5,\n",
    "digits of another script": "l1,l2,l3\n5,\u0665,5\n".encode(),
    "fullwidth digits": "l1,l2,l3\n5,\uff15,5\n".encode(),
    "an underscore": b"l1,l2,l3\n5,5_0,5\n",
    "hexadecimal": b"l1,l2,l3\n5,0x10,5\n",
    "a blank inside a number": b"l1,l2,l3\n5,5 0,5\n",
    "a double sign": b"l1,l2,l3\n5,+-5,5\n",
    "a bare exponent": b"l1,l2,l3\n5,1e,5\n",
    "two points": b"l1,l2,l3\n5,1.2.3,5\n",
    "a long line": b"l1,l2,l3\n" + b"0" * 70_000 + b"5,5,5\n",
    "a line over the plain limit": b"l1,l2,l3\n" + b"0" * 2_000 + b"5,5,5\n",
    "no rows": b"l1,l2,l3\n",
    "no header": b"5,5,5\n6,6,6\n",
    "the other joints": b"t1,t2,t3\n5,5,5\n",
    "a header only, no line break": b"l1,l2,l3",
    "empty": b"",
    "invalid UTF-8": b"l1,l2,l3\n5,5,\xff\n",
    "a byte-order mark inside": b"l1,l2,l3\n\xef\xbb\xbf5,5,5\n",
    "a NUL": b"l1,l2,l3\n5,5,5\x00\n",
    "a vertical tab": b"l1,l2,l3\n5,\x0b5,5\n",
    "a form feed": b"l1,l2,l3\n5,5\x0c,5\n",
    "a file separator": b"l1,l2,l3\n5,5,5\x1c\n",
}


@pytest.mark.parametrize("name", sorted(NOT_PLAIN))
def test_every_other_file_is_left_to_the_checked_reader(tmp_path, name):
    path = write(tmp_path, NOT_PLAIN[name])
    assert plain(path) is None
    assert same(read(path), checked(path))


@pytest.mark.filterwarnings("error")
def test_a_block_of_blank_lines_is_left_to_the_checked_reader_without_a_warning(tmp_path, monkeypatch):
    """Blank lines alone in a block made loadtxt warn "input contained no data" (an error
    under -W error): the checked reader reads them, silently."""
    path = write(tmp_path, b"l1,l2,l3\n\n\n")
    assert plain(path) is None
    got = read(path)
    assert isinstance(got, str) and "no rows after the header" in got
    monkeypatch.setattr(readers, "_PLAIN_BLOCK", 6)  # the last block is the final blank line alone
    path = write(tmp_path, b"l1,l2,l3\n5,5,5\n\n")
    assert plain(path) is None
    assert same(read(path), np.array([[5.0, 5.0, 5.0]]))


def test_the_refusals_the_plain_path_must_not_hide(tmp_path):
    """Files the plain path would read, were a check of its own missing, and the checked
    reader refuses: a lone ``\\r`` breaks a line there; a line of 70000 bytes is too long;
    1e400 is not finite (``as_inputs`` would name another row and reason); ``loadtxt``
    strips a vertical tab from a cell, the checked reader only blanks and tabs."""
    cases = {
        b"l1,l2,l3\n5,\x0b5,5\n": "line 2: l2 is not a number",
        b"l1,l2,l3\n5,5\r,5\n": "line 2: expected 3 values",
        b"l1,l2,l3\n" + b"0" * 70_000 + b"5,5,5\n": "line 2: longer than 65536 characters",
        b"l1,l2,l3\n5,1e400,5\n": "line 2: l2 is not finite",
        "l1,l2,l3\n5,\u0665,5\n".encode(): "line 2: l2 is not a number",
    }
    for data, message in cases.items():
        path = write(tmp_path, data)
        got = read(path)
        assert isinstance(got, str) and message in got, (data[:40], got)


TOKENS = [
    b"5",
    b"-0.5",
    b"1e3",
    b"+.5",
    b"5.",
    b"0.1",
    b"7E-2",
    b"1e400",
    b"nan",
    b"inf",
    b"",
    b" ",
    b"\t",
    b"5_0",
    b"0x1",
    b"1e",
    b"#",
    b'"5"',
    b"\r",
    "\u0665".encode(),
    b"12345678901234567890",
]


def test_random_files_read_as_the_checked_reader(tmp_path):
    """Texts built from numbers, blanks, the odd cell and the odd line: read_inputs and the
    checked reader agree on every one (an array bit for bit, or the same refusal)."""
    rng = np.random.default_rng(20190325)
    taken = 0
    for case in range(400):
        lines = [b"l1,l2,l3"]
        odd = rng.random() < 0.5  # half the files plain numbers only
        for _ in range(int(rng.integers(1, 6))):
            if odd and rng.random() < 0.15:
                lines.append(rng.choice([b"", b"  ", b"# c", b"5,5", b"5,5,5,5"]))
                continue
            cells = []
            for _ in range(3):
                if odd and rng.random() < 0.2:
                    cells.append(TOKENS[int(rng.integers(len(TOKENS)))])
                else:
                    digits = str(rng.integers(0, 10 ** int(rng.integers(1, 18))))
                    point = int(rng.integers(0, len(digits) + 1))
                    number = f"{'-' if rng.random() < 0.3 else ''}{digits[:point]}.{digits[point:]}"
                    if rng.random() < 0.3:
                        number += f"e{int(rng.integers(-30, 30))}"
                    cells.append(number.encode())
            lines.append(b",".join(cells))
        ending = rng.choice([b"\n", b"\r\n"])
        data = ending.join(lines) + (ending if rng.random() < 0.8 else b"")
        path = write(tmp_path, data, f"case{case}.csv")
        taken += plain(path) is not None
        assert same(read(path), checked(path)), data
    assert taken >= 150  # the plain files took the plain path


def test_the_plain_path_parses_as_python_float(tmp_path):
    """Its values are Python's correctly rounded ``float`` of each cell, bit for bit, on
    numbers of 1 to 25 digits and exponents across the range of doubles."""
    rng = np.random.default_rng(7)
    cells = []
    for _ in range(3000):
        digits = "".join(map(str, rng.integers(0, 10, int(rng.integers(1, 26)))))
        point = int(rng.integers(0, len(digits) + 1))
        cells.append(f"{digits[:point]}.{digits[point:]}e{int(rng.integers(-300, 280))}")
    text = HEADER + "\n".join(",".join(cells[k : k + 3]) for k in range(0, len(cells), 3)) + "\n"
    path = write(tmp_path, text.encode())
    rows = plain(path)
    assert rows is not None
    expected = np.array([float(c) for c in cells]).reshape(-1, 3)
    assert np.array_equal(rows.view(np.uint64), expected.view(np.uint64))


def test_a_line_without_end_is_not_gathered(tmp_path):
    """A file of 4 MB without a line break: the plain path gives up within a block, rather
    than holding the whole line (the checked reader then refuses it by its first line)."""
    path = write(tmp_path, b"l1,l2,l3\n" + b"5," * 2_000_000)
    with open(path, "rb") as handle:
        assert readers._plain_rows(handle, "l") is None
        assert handle.tell() <= len(HEADER) + 2 * readers._PLAIN_BLOCK
    got = read(path)
    assert isinstance(got, str) and "line 2: longer than 65536 characters" in got
