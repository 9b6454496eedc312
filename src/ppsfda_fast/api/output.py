"""The batch writers, in one place: ``.npz`` and Zarr, written chunk by chunk as the rows
are solved (memory bounded by the chunk), atomically, with the fields the user chooses.

**Fields.**  Any subset of :data:`FIELDS` (``roots, n_real, t, l, B, residual,
degenerate``; default all); the layout of each is :data:`LAYOUT`.

**Atomic.**  Every writer writes to a hidden sibling of the output
(``.NAME.<pid><host><random>.partial``, shortened to fit the file system's name limit
whenever the output's name fits) and renames it to the output at the end.  On any
exception, ``KeyboardInterrupt`` included, the sibling is removed: nothing partial is
left behind (a stop signal waits for the Zarr write under way:
:func:`ppsfda_fast.signals.signals_held`).  A sibling left by a writer that was killed
(SIGKILL) is removed by the next write of the same output, once its process is gone.  An existing output is replaced only by a complete one, and keeps
its permission mode.  Only a regular file, or a Zarr store this tool wrote (its
``ppsfda_schema`` attribute), is ever replaced: a directory, a device (``/dev/null``), a
FIFO, a socket, or a symbolic link to one, is refused in one line before any work (a
symbolic link to a regular file is followed: the file is replaced, the link stays).

**.npz, stored (the default).**  The archive is written straight into the output file,
without a temporary folder: every member's size is known before the first row is solved
(an ``.npy`` header, then ``N`` rows of a fixed width), so each member's place in the
file is computed up front and each chunk of each field is written at its place as soon
as it is solved.  Each field's chunks come in row order, so each member's CRC-32 runs
along.  The local headers (with the CRCs) and the central directory are written last.
The archive is ZIP64 with a fixed timestamp (1980-01-01): the same rows give the same
bytes, whatever the threads or the chunk.

**.npz, deflated** (``compress=True``).  A compressed member's size is known only once
it is complete, and ZIP members are contiguous, so the fields cannot all be streamed in
place: the first member is (its header is rewritten at the end), the others are
compressed as they come into anonymous temporary files next to the output (unlinked at
once: nothing is left behind even if the process is killed) and copied in after it.
Peak disk use is about twice the compressed size.

**Zarr** (``OUT.zarr``, a directory store; needs the ``[zarr]`` extra).  One array per
field, chunked along the rows by the batch chunk, each chunk written as solved, compressed
with zarr's default codec (zstd in zarr 3: on Example 1, 470 bytes a row of the 1168
stored, in about half the solver's time on one core; Blosc zstd with shuffle saves 6%
more at three times the time).  The group's attributes say what it is
(:func:`zarr_attributes`).  Big outputs belong here: chunks are independent, so many
processes can write one store (:mod:`ppsfda_fast.api.distributed`).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
import secrets
import shutil
import socket
import stat
import struct
import tempfile
import zlib
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType
from typing import IO, Any, cast

import numpy as np

from ppsfda_fast.api.batch import CHUNK, EXTRA_FIELDS, iter_batch
from ppsfda_fast.engine import cga_path
from ppsfda_fast.engine.choice import engine_in_use, threads_in_use
from ppsfda_fast.errors import InputError, cut, shown
from ppsfda_fast.generated.contracts import METHOD_CGA, METHOD_UNIVERSAL, SCHEMA_VERSION
from ppsfda_fast.model.mechanism import Mechanism
from ppsfda_fast.model.readers import as_inputs, file_kind
from ppsfda_fast.signals import signals_held

#: the fields a batch writes by default, in this order
DEFAULT_FIELDS = (
    "roots",
    "n_real",
    "t",
    "l",
    "B",
    "residual",
    "degenerate",
    "certified",
    "singular",
    "undecided",
    "method",
)
#: every field a batch can write: the defaults, then the extras (computed only when asked for)
FIELDS = (*DEFAULT_FIELDS, *EXTRA_FIELDS)

#: each field's shape per row and dtype (``method``: a METHOD_* code of the contracts)
LAYOUT: dict[str, tuple[tuple[int, ...], np.dtype]] = {
    "roots": ((8,), np.dtype(np.complex128)),
    "n_real": ((), np.dtype(np.int64)),
    "t": ((8, 3), np.dtype(np.float64)),
    "l": ((8, 3), np.dtype(np.float64)),
    "B": ((8, 3, 3), np.dtype(np.float64)),
    "residual": ((8,), np.dtype(np.float64)),
    "degenerate": ((), np.dtype(np.int64)),
    "certified": ((), np.dtype(np.bool_)),
    "singular": ((), np.dtype(np.bool_)),
    "undecided": ((), np.dtype(np.bool_)),
    "method": ((), np.dtype(np.uint8)),
    "rotation": ((8, 3, 3), np.dtype(np.float64)),
    "position": ((8, 3), np.dtype(np.float64)),
    "jacobian_passive": ((8, 3, 3), np.dtype(np.float64)),
    "jacobian_inputs": ((8, 3, 3), np.dtype(np.float64)),
    "velocity": ((8, 3, 3), np.dtype(np.float64)),
    "sigma_min": ((8,), np.dtype(np.float64)),
    "condition": ((8,), np.dtype(np.float64)),
}

#: the names of each field's axes (Zarr ``dimension_names``, xarray's ``_ARRAY_DIMENSIONS``)
DIMENSIONS = {
    "roots": ("row", "slot"),
    "n_real": ("row",),
    "t": ("row", "slot", "limb"),
    "l": ("row", "slot", "limb"),
    "B": ("row", "slot", "point", "xyz"),
    "residual": ("row", "slot"),
    "degenerate": ("row",),
    "certified": ("row",),
    "singular": ("row",),
    "undecided": ("row",),
    "method": ("row",),
    "rotation": ("row", "slot", "xyz", "axis"),
    "position": ("row", "slot", "xyz"),
    "jacobian_passive": ("row", "slot", "side", "joint"),
    "jacobian_inputs": ("row", "slot", "side", "joint"),
    "velocity": ("row", "slot", "joint", "input"),
    "sigma_min": ("row", "slot"),
    "condition": ("row", "slot"),
}

#: the METHOD_* code of each octic (the ``method`` field)
METHOD_CODES = {"universal": METHOD_UNIVERSAL, "cga": METHOD_CGA}

#: the output suffixes, and what they are
SUFFIXES = {".npz": "npz", ".zarr": "zarr"}

ZARR_EXTRA = "pip install 'ppsfda[zarr]'"


def parse_fields(fields: str | Sequence[str] | None, flag: str = "--fields") -> tuple[str, ...]:
    """The fields to write, in :data:`FIELDS` order: ``None`` (all), a comma-separated
    string or names.  Unknown or no names are refused in one line naming ``flag``."""
    if fields is None:
        return DEFAULT_FIELDS
    names = [n.strip() for n in fields.split(",")] if isinstance(fields, str) else [str(n).strip() for n in fields]
    unknown = [n for n in names if n not in FIELDS]
    if unknown or not any(names):
        what = f"unknown field {shown(unknown[0])}" if unknown else "no field given"
        raise InputError(f"{flag}: {what}; choose from {', '.join(FIELDS)}")
    return tuple(n for n in FIELDS if n in names)


def output_kind(path: Path | str, flag: str = "--out") -> str:
    """``"npz"`` or ``"zarr"`` by the suffix of ``path``; anything else is refused in one line.
    URLs (``s3://...``) are refused too: an object store cannot rename, so it cannot be
    written atomically; write to a shared file system."""
    text = str(path)
    if re.match(r"^[A-Za-z][A-Za-z0-9+.-]+:/", text):
        raise InputError(f"{flag}: {cut(text)} is a URL; write to a local or shared file system path")
    kind = SUFFIXES.get(Path(text).suffix.lower())
    if kind is None:
        raise InputError(f"{flag}: {cut(text)} must end in .npz or .zarr")
    return kind


#: the longest file name (bytes) taken where the file system does not say
NAME_MAX = 255
#: the longest suffix a hidden sibling keeps (``.png``, ``.npz``: some writers pick the format by it)
_SUFFIX_KEPT = 16
#: what a hidden sibling is: a new output being written, or an old Zarr store being swapped out
_SIBLING_KINDS = ("partial", "old")
#: this machine, in the names of the siblings it writes (a shared folder may see other hosts)
_HOST = hashlib.blake2s(socket.gethostname().encode(), digest_size=4).hexdigest()
#: the attribute that marks a Zarr store as one this tool wrote (:func:`zarr_attributes`)
_ZARR_MARK = "ppsfda_schema"


def final_path(path: Path) -> Path:
    """The file an output ``path`` names: a symbolic link to a regular file or a directory
    is followed (the file it points to is replaced, and the link stays).  A link to anything
    else (a device, a FIFO) is left as it is, refused by :func:`_check_target` and never
    followed to the device itself."""
    if path.is_symlink():
        target = path.resolve()
        if target.is_file() or target.is_dir():
            return target
    return path


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return NAME_MAX


def _written_by_us(store: Path) -> bool:
    """Whether the directory ``store`` is a Zarr store this tool wrote (its group carries
    :data:`_ZARR_MARK`; zarr 3's ``zarr.json`` or zarr 2's ``.zattrs``)."""
    for name, key in (("zarr.json", "attributes"), (".zattrs", None)):
        try:
            with open(store / name, "rb") as handle:
                meta = json.loads(handle.read(1 << 24))
        except (OSError, ValueError):
            continue
        attributes = meta.get(key, {}) if key and isinstance(meta, dict) else meta
        if isinstance(attributes, dict) and _ZARR_MARK in attributes:
            return True
    return False


def _probe(target: Path, named: str, flag: str) -> None:
    """Create (and remove) a hidden sibling of ``target``: a folder that ``os.access`` calls
    writable may still refuse a new file (``/sys`` as root, a read-only mount).  A probe left
    by a killed process is a stale partial (:func:`clean_stale`)."""
    probe = sibling(target)
    try:
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
    except OSError as exc:
        raise InputError(
            f"{flag}: cannot write {named} (its folder is not writable: {exc.strerror or exc.__class__.__name__})"
        ) from None
    probe.unlink(missing_ok=True)


def _check_target(path: Path, kind: str, flag: str = "--out") -> None:
    """Refuse, before anything is solved, an output that could not be written or must not be
    replaced: a missing or unwritable folder, a name longer than the file system takes, an
    existing directory (for a file; for a ``.zarr``, a directory that is not a store this
    tool wrote), and anything that is not a regular file (a device such as ``/dev/null``, a
    FIFO, a symbolic link to one): those are never replaced nor written into.  ``kind``:
    ``"npz"``, ``"zarr"`` or ``"file"`` (any other file a command writes)."""
    named = cut(str(path))
    try:
        folder = path.parent
        size, most = len(os.fsencode(path.name)), _name_max(folder if folder.is_dir() else Path("."))
        if size > most:
            raise InputError(f"{flag}: cannot write {named} (its name is {size} bytes; the file system takes {most})")
        target = final_path(path)
        if not target.parent.is_dir():
            raise InputError(f"{flag}: cannot write {named} (its folder does not exist)")
        if not os.access(target.parent, os.W_OK | os.X_OK):
            raise InputError(f"{flag}: cannot write {named} (its folder is not writable)")
        _probe(target, named, flag)
        if not (target.exists() or target.is_symlink()):
            return
        mode = target.stat().st_mode
    except OSError as exc:
        raise InputError(f"{flag}: cannot write {named} ({exc.strerror or exc.__class__.__name__})") from None
    if stat.S_ISDIR(mode):
        if kind != "zarr":
            raise InputError(f"{flag}: {named} is a directory")
        if not _written_by_us(target):
            raise InputError(
                f"{flag}: {named} exists and is not a Zarr store; it is not replaced (only a store ppsfda wrote is)"
            )
    elif not stat.S_ISREG(mode):
        raise InputError(
            f"{flag}: {named} is {file_kind(mode)}, not a regular file; it is neither replaced nor written into "
            "(give the name of a file)"
        )
    elif kind == "zarr":
        raise InputError(f"{flag}: {named} exists and is not a Zarr store (a directory)")


#: a sibling's tag: its writer's pid, its host, a random token (8 hex digits each), and its kind
_TAG = "{pid:08x}{host}{token}.{kind}"
_TAG_BYTES = 3 * 8 + 1 + max(len(kind) for kind in _SIBLING_KINDS)


def _sibling_parts(name: str) -> tuple[str, str]:
    """The stem and suffix of every hidden sibling of the output ``name``: ``.STEM.TAG SUFFIX``
    fits the file system's name limit whenever ``name`` does (a long stem is shortened and
    ends in a hash of ``name``), and is the same for every sibling of the same output, so
    that stale ones can be found."""
    suffix = Path(name).suffix if len(Path(name).suffix) <= _SUFFIX_KEPT else ""
    stem = name[: len(name) - len(suffix)]
    room = NAME_MAX - 2 - _TAG_BYTES - len(os.fsencode(suffix))
    if len(os.fsencode(stem)) > room:
        digest = hashlib.blake2s(os.fsencode(name), digest_size=6).hexdigest()
        kept = os.fsencode(stem)[: room - len(digest) - 1].decode("utf-8", "ignore")
        stem = f"{kept}~{digest}"
    return stem, suffix


def sibling(path: Path, kind: str = "partial") -> Path:
    """A new hidden sibling of ``path``, ``.NAME.<pid><host><random>.KIND<suffix>``: its
    writer (this process, on this machine) is in its name (:func:`clean_stale`)."""
    if kind not in _SIBLING_KINDS:
        raise ValueError(f"kind: one of {_SIBLING_KINDS}")
    stem, suffix = _sibling_parts(path.name)
    tag = _TAG.format(pid=os.getpid(), host=_HOST, token=secrets.token_hex(4), kind=kind)
    return path.with_name(f".{stem}.{tag}{suffix}")


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process, or no way to tell: alive
        return True
    return True


def clean_stale(path: Path) -> list[Path]:
    """Remove the partial siblings of the output ``path`` that a killed writer (SIGKILL, a
    crash) left behind: only those this tool names (:func:`sibling`), for this output, written
    on this machine by a process that is gone.  Returns what was removed."""
    stem, suffix = _sibling_parts(path.name)
    matcher = re.compile(
        rf"{re.escape(f'.{stem}.')}(?P<pid>[0-9a-f]{{8}}){_HOST}[0-9a-f]{{8}}{re.escape(f'.partial{suffix}')}"
    )
    removed: list[Path] = []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        match = matcher.fullmatch(entry.name)
        if match and 0 < int(match["pid"], 16) < 2**31 and not _alive(int(match["pid"], 16)):
            _remove(Path(entry.path))
            removed.append(Path(entry.path))
    return removed


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


class Replacement:
    """The atomic replacement of one output: a hidden sibling to write (:func:`sibling`, a
    new directory when ``directory``), then :meth:`commit` renames it to the output, or
    :meth:`discard` removes it.  The output's symbolic link is followed (:func:`final_path`);
    stale partials of the same output are removed first (:func:`clean_stale`); an existing
    output keeps its permission mode; nothing but a regular file (or, for a directory, a
    Zarr store this tool wrote) is ever renamed over."""

    def __init__(self, path: Path, directory: bool = False, flag: str = "--out") -> None:
        self.final = final_path(Path(path))
        self.directory = directory
        self.flag = flag
        clean_stale(self.final)
        self.partial = sibling(self.final)
        if directory:
            self.partial.mkdir()

    def ready(self) -> bool:
        """Check, renaming nothing, that the sibling was written and the output may still be
        replaced, and give the sibling the old output's mode; whether an old output exists.
        :func:`ppsfda_fast.cli.support.write_outputs` readies every output before it renames
        one, so that a refusal here leaves every output as it was."""
        if not (self.partial.exists() or self.partial.is_symlink()):
            raise InputError(f"{self.flag}: {cut(str(self.final))} was not written (its writer made no file)")
        try:
            old = self.final.stat()
        except FileNotFoundError:
            return False
        expected = stat.S_ISDIR(old.st_mode) if self.directory else stat.S_ISREG(old.st_mode)
        if not expected or (self.directory and not _written_by_us(self.final)):
            raise InputError(
                f"{self.flag}: {cut(str(self.final))} became {file_kind(old.st_mode)} while it was written; "
                "it is not replaced"
            )
        os.chmod(self.partial, stat.S_IMODE(old.st_mode))
        return True

    def commit(self) -> None:
        """Rename the complete sibling to the output (for a directory, the old one is swapped
        out first and removed after), once :meth:`ready`."""
        old = self.ready()
        if self.directory and old:  # a directory cannot be replaced in one rename
            swapped = sibling(self.final, "old")
            self.final.rename(swapped)
            try:
                self.partial.rename(self.final)
            except BaseException:
                swapped.rename(self.final)
                raise
            _remove(swapped)
        else:
            os.replace(self.partial, self.final)

    def discard(self) -> None:
        """Remove the sibling (nothing partial is left)."""
        _remove(self.partial)


@contextmanager
def atomic_path(path: Path, directory: bool = False) -> Iterator[Path]:
    """A hidden sibling of ``path`` to write (a new directory when ``directory``), renamed
    to ``path`` when the block ends normally and removed on any exception (:class:`Replacement`)."""
    replacement = Replacement(path, directory)
    try:
        yield replacement.partial
        replacement.commit()
    except BaseException:
        replacement.discard()
        raise


def _checked(
    mech: Mechanism, inputs: Any, method: str, engine: str, threads: int | None, chunk: int
) -> tuple[np.ndarray, bool]:
    """Everything refusable is refused before a file is made."""
    inputs = as_inputs(inputs)
    if inputs.shape[0] == 0:
        raise InputError("inputs: no rows")
    engine_in_use(engine)
    threads_in_use(threads)
    if isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1:
        raise InputError(f"chunk: must be a whole number of at least 1, got {chunk!r}")
    return inputs, cga_path.uses_cga(mech, method)


def field_rows(part: Any, name: str) -> np.ndarray:
    """Field ``name`` of a batch result as written: the dtype of :data:`LAYOUT`, ``method``
    as its METHOD_* code."""
    _, dtype = LAYOUT[name]
    values = getattr(part, name)
    if name == "method":
        values = [METHOD_CODES[str(m)] for m in values]
    return np.ascontiguousarray(values, dtype=dtype)


def extras_of(names: Sequence[str]) -> tuple[str, ...]:
    """The extras among ``names``: what the solver must compute besides the defaults."""
    return tuple(n for n in names if n in EXTRA_FIELDS)


# ---------------------------------------------------------------------------- .npz


def _npy_header(shape: tuple[int, ...], dtype: np.dtype) -> bytes:
    buffer = io.BytesIO()
    header = {"descr": np.lib.format.dtype_to_descr(dtype), "fortran_order": False, "shape": shape}
    np.lib.format.write_array_header_1_0(buffer, header)
    return buffer.getvalue()


_STORED, _DEFLATED = 0, 8
_ZIP64 = 45  # the version needed to extract a ZIP64 member
_DOS_DATE = (0 << 9) | (1 << 5) | 1  # 1980-01-01, 00:00: the same bytes every run
_SIZES_IN_ZIP64 = 0xFFFFFFFF


def _local_header(name: bytes, method: int, crc: int, csize: int, usize: int) -> bytes:
    extra = struct.pack("<HHQQ", 0x0001, 16, usize, csize)
    return (
        struct.pack(
            "<IHHHHHIIIHH", 0x04034B50, _ZIP64, 0, method, 0, _DOS_DATE, crc,
            _SIZES_IN_ZIP64, _SIZES_IN_ZIP64, len(name), len(extra),
        )
        + name
        + extra
    )  # fmt: skip


def _central_header(name: bytes, method: int, crc: int, csize: int, usize: int, offset: int) -> bytes:
    extra = struct.pack("<HHQQQ", 0x0001, 24, usize, csize, offset)
    return (
        struct.pack(
            "<IHHHHHHIIIHHHHHII", 0x02014B50, (3 << 8) | _ZIP64, _ZIP64, 0, method, 0, _DOS_DATE, crc,
            _SIZES_IN_ZIP64, _SIZES_IN_ZIP64, len(name), len(extra), 0, 0, 0, 0o100644 << 16, _SIZES_IN_ZIP64,
        )
        + name
        + extra
    )  # fmt: skip


def _end_records(count: int, cd_offset: int, cd_size: int) -> bytes:
    zip64_end = struct.pack(
        "<IQHHIIQQQQ", 0x06064B50, 44, (3 << 8) | _ZIP64, _ZIP64, 0, 0, count, count, cd_size, cd_offset
    )
    locator = struct.pack("<IIQI", 0x07064B50, 0, cd_offset + cd_size, 1)
    end = struct.pack(
        "<IHHHHIIH", 0x06054B50, 0, 0, count, count,
        min(cd_size, _SIZES_IN_ZIP64), min(cd_offset, _SIZES_IN_ZIP64), 0,
    )  # fmt: skip
    return zip64_end + locator + end


class _Member:
    """One ``.npy`` member: its header, its size, its running CRC-32."""

    def __init__(self, name: str, n: int) -> None:
        tail, dtype = LAYOUT[name]
        self.name = f"{name}.npy".encode()
        self.header = _npy_header((n, *tail), dtype)
        self.usize = len(self.header) + n * int(np.prod(tail, dtype=np.int64)) * dtype.itemsize
        self.crc = zlib.crc32(self.header)
        self.written = len(self.header)
        self.csize = 0
        self.offset = 0
        self.position = 0  # where the next stored byte goes

    def local_size(self) -> int:
        return len(_local_header(self.name, 0, 0, 0, 0))


class NpzStream:
    """A ZIP64 ``.npz`` written into ``handle`` field by field, chunk by chunk (rows in
    order for each field), stored in place or deflated (module docstring)."""

    def __init__(
        self, handle: IO[bytes], fields: Sequence[str], n: int, compress: bool = False, spill_dir: Path | None = None
    ) -> None:
        self.handle = handle
        self.method = _DEFLATED if compress else _STORED
        self.members = {name: _Member(name, n) for name in fields}
        self.spills: dict[str, IO[bytes]] = {}
        self.deflaters: dict[str, Any] = {}
        offset = 0
        for k, member in enumerate(self.members.values()):
            member.offset = offset
            start = offset + member.local_size()
            if self.method == _STORED:
                member.position = start + len(member.header)
                handle.seek(start)
                handle.write(member.header)
                offset = start + member.usize
            else:
                deflater = zlib.compressobj(6, zlib.DEFLATED, -15)
                self.deflaters[member.name.decode()] = deflater
                if k == 0:  # the first member goes straight into the output
                    handle.seek(start)
                else:
                    self.spills[member.name.decode()] = tempfile.TemporaryFile(dir=spill_dir)
                self._deflate(member, member.header)

    def _deflate(self, member: _Member, data: bytes | memoryview) -> None:
        key = member.name.decode()
        out = self.spills.get(key, self.handle)
        packed = self.deflaters[key].compress(data)
        out.write(packed)
        member.csize += len(packed)

    def write(self, name: str, rows: np.ndarray) -> None:
        """Append ``rows`` (contiguous, the member's dtype) to the field ``name``."""
        member = self.members[name]
        data = memoryview(cast(Any, rows)).cast("B")  # numpy arrays are buffers
        member.crc = zlib.crc32(data, member.crc)
        member.written += len(data)
        if member.written > member.usize:
            raise ValueError(f"{name}: more rows than the archive was laid out for")
        if self.method == _STORED:
            self.handle.seek(member.position)
            self.handle.write(data)
            member.position += len(data)
        else:
            self._deflate(member, data)

    def close(self) -> None:
        """The rest of the archive: spilled members, local headers, central directory."""
        members = list(self.members.values())
        for member in members:
            if member.written != member.usize:
                raise ValueError(f"{member.name.decode()}: {member.written} of {member.usize} bytes written")
        if self.method == _STORED:
            for member in members:
                member.csize = member.usize
            end = members[-1].offset + members[-1].local_size() + members[-1].csize
        else:
            first = members[0]
            tail = self.deflaters[first.name.decode()].flush()
            self.handle.seek(first.offset + first.local_size() + first.csize)
            self.handle.write(tail)
            first.csize += len(tail)
            end = first.offset + first.local_size() + first.csize
            for member in members[1:]:
                spill = self.spills.pop(member.name.decode())
                tail = self.deflaters[member.name.decode()].flush()
                spill.write(tail)
                member.csize += len(tail)
                member.offset = end
                self.handle.seek(end + member.local_size())
                spill.seek(0)
                shutil.copyfileobj(spill, self.handle, 1 << 22)
                spill.close()
                end += member.local_size() + member.csize
        for member in members:
            self.handle.seek(member.offset)
            self.handle.write(_local_header(member.name, self.method, member.crc, member.csize, member.usize))
        central = b"".join(_central_header(m.name, self.method, m.crc, m.csize, m.usize, m.offset) for m in members)
        self.handle.seek(end)
        self.handle.write(central)
        self.handle.write(_end_records(len(members), end, len(central)))
        self.handle.truncate()

    def discard(self) -> None:
        for spill in self.spills.values():
            spill.close()
        self.spills.clear()


def write_npz(
    mech: Mechanism,
    inputs: np.ndarray,
    path: Path | str,
    method: str = "auto",
    engine: str = "auto",
    chunk: int = CHUNK,
    progress: Callable[[int], None] | None = None,
    threads: int | None = None,
    fields: str | Sequence[str] | None = None,
    compress: bool = False,
) -> None:
    """Solve ``inputs`` (N, 3) and write ``fields`` (default all of :data:`FIELDS`) to the
    ``.npz`` at ``path``, chunk by chunk: stored members straight into the file, or
    ``compress``ed (ZIP_DEFLATED) with all but the first member spilled compressed to
    anonymous temporary files (the module docstring says why).  Atomic; ``progress`` is
    called with the rows done after each chunk."""
    path = Path(path)
    if output_kind(path) != "npz":
        raise InputError(f"--out: {cut(str(path))} must end in .npz")
    names = parse_fields(fields)
    _check_target(path, "npz")
    inputs, _ = _checked(mech, inputs, method, engine, threads, chunk)
    with atomic_path(path) as partial, open(partial, "wb") as handle:
        archive = NpzStream(handle, names, inputs.shape[0], compress, spill_dir=path.parent)

        def write(part: Any) -> None:
            for name in names:
                archive.write(name, field_rows(part, name))

        try:
            write_behind(iter_batch(mech, inputs, method, engine, chunk, threads, extras_of(names)), write, progress)
            archive.close()
        finally:
            archive.discard()


def write_behind(
    chunks: Iterable[tuple[slice, Any]], write: Callable[[Any], None], progress: Callable[[int], None] | None = None
) -> None:
    """``write`` each chunk's result in a second thread while this thread solves the next
    (``chunks``: :func:`iter_batch`'s), in order, one chunk written at a time; ``progress``
    is called with the rows done once a chunk is written.  The solve stays in this thread,
    where a signal handler runs (Ctrl-C stops the compiled solve within a block of rows);
    the writes (``zlib.crc32``, the file's ``write``) release the GIL, so a write overlaps
    the solve instead of following it.  On an error or an interrupt, the write under way
    ends before this returns (the caller then discards the file); a write's own error is
    raised here, at the next chunk or at the end."""
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="ppsfda-write") as writer:
        pending: tuple[Future[None], int] | None = None
        for rows, part in chunks:
            if pending is not None:
                _written(pending, progress)
            pending = writer.submit(write, part), rows.stop
        if pending is not None:
            _written(pending, progress)


def _written(pending: tuple[Future[None], int], progress: Callable[[int], None] | None) -> None:
    """Wait for a chunk's write (its error raised), then report its rows done."""
    pending[0].result()
    if progress is not None:
        progress(pending[1])


# ---------------------------------------------------------------------------- Zarr


def zarr_module(flag: str = "--out") -> ModuleType:
    """``zarr``, or a one-line refusal naming the extra."""
    try:
        import zarr  # noqa: PLC0415 (an optional extra, loaded when a .zarr is written)
    except ImportError:
        raise InputError(f"{flag}: writing .zarr needs the zarr package: {ZARR_EXTRA}") from None
    return zarr


def zarr_attributes(mech: Mechanism, method: str, cga: bool, fields: Sequence[str], n: int, chunk: int) -> dict:
    """The group attributes of a batch store (schema :data:`SCHEMA_VERSION`)."""
    return {
        "ppsfda_schema": SCHEMA_VERSION,
        "method_codes": {name: code for name, code in METHOD_CODES.items()},
        "mechanism": mech.name,
        "actuation": mech.actuated,
        "method": method,
        "octic": "cga" if cga else "universal",
        "fields": list(fields),
        "rows": int(n),
        "chunk": int(chunk),
    }


def create_zarr(path: Path, fields: Sequence[str], n: int, chunk: int, attributes: dict) -> dict[str, Any]:
    """A new Zarr group at ``path`` with one empty array per field, chunked by ``chunk`` rows
    (zarr 3 writes the v3 format, zarr 2 the v2 format)."""
    zarr = zarr_module()
    with signals_held():
        return _create_zarr(zarr, path, fields, n, chunk, attributes)


def _create_zarr(zarr: ModuleType, path: Path, fields: Sequence[str], n: int, chunk: int, attributes: dict) -> dict:
    group = zarr.open_group(str(path), mode="w")
    arrays = {}
    for name in fields:
        tail, dtype = LAYOUT[name]
        shape, chunks = (n, *tail), (min(chunk, n), *tail)
        if int(zarr.__version__.split(".")[0]) >= 3:
            arrays[name] = group.create_array(
                name, shape=shape, chunks=chunks, dtype=dtype, fill_value=0, dimension_names=DIMENSIONS[name]
            )
        else:  # pragma: no cover (zarr 2: the v2 format, xarray's dimension names)
            arrays[name] = group.create_dataset(name, shape=shape, chunks=chunks, dtype=dtype, fill_value=0)
            arrays[name].attrs["_ARRAY_DIMENSIONS"] = list(DIMENSIONS[name])
    group.attrs.update(attributes)
    return arrays


def write_zarr(
    mech: Mechanism,
    inputs: np.ndarray,
    path: Path | str,
    method: str = "auto",
    engine: str = "auto",
    chunk: int = CHUNK,
    progress: Callable[[int], None] | None = None,
    threads: int | None = None,
    fields: str | Sequence[str] | None = None,
) -> None:
    """Solve ``inputs`` (N, 3) and write ``fields`` to the Zarr directory store at ``path``
    (one array per field, chunked by ``chunk`` rows, each chunk written as solved).  Atomic."""
    path = Path(path)
    if output_kind(path) != "zarr":
        raise InputError(f"--out: {cut(str(path))} must end in .zarr")
    names = parse_fields(fields)
    zarr_module()
    _check_target(path, "zarr")
    inputs, cga = _checked(mech, inputs, method, engine, threads, chunk)
    n = inputs.shape[0]
    with atomic_path(path, directory=True) as partial:
        arrays = create_zarr(partial, names, n, chunk, zarr_attributes(mech, method, cga, names, n, chunk))
        for rows, part in iter_batch(mech, inputs, method, engine, chunk, threads, extras_of(names)):
            with signals_held():  # zarr's writes are never cut in the middle: an interrupt waits for them
                for name in names:
                    arrays[name][rows] = field_rows(part, name)
            if progress is not None:
                progress(rows.stop)


def write_batch(
    mech: Mechanism,
    inputs: np.ndarray,
    path: Path | str,
    method: str = "auto",
    engine: str = "auto",
    chunk: int = CHUNK,
    progress: Callable[[int], None] | None = None,
    threads: int | None = None,
    fields: str | Sequence[str] | None = None,
    compress: bool = False,
) -> None:
    """:func:`write_npz` or :func:`write_zarr`, by the suffix of ``path``."""
    if output_kind(path) == "npz":
        write_npz(mech, inputs, path, method, engine, chunk, progress, threads, fields, compress)
    else:
        write_zarr(mech, inputs, path, method, engine, chunk, progress, threads, fields)


def read_output(path: Path | str) -> dict[str, np.ndarray]:
    """Every field of a batch output (``.npz`` or ``.zarr``), loaded."""
    path = Path(path)
    if output_kind(path, "path") == "npz":
        with np.load(path, allow_pickle=False) as data:
            return {name: data[name] for name in data.files}
    group = zarr_module("path").open_group(str(path), mode="r")
    return {name: group[name][...] for name in group.attrs["fields"]}
