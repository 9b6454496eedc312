"""Many inputs of one mechanism at once, in chunks (bounded memory)."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from ppsfda_fast.engine import cga_path, compiled
from ppsfda_fast.engine.choice import ModeFinder, engine_in_use, mode_finder, threads_in_use
from ppsfda_fast.engine.modes import find_modes, unsolved
from ppsfda_fast.errors import InputError, PpsfdaError, shown
from ppsfda_fast.generated.contracts import BLOCK_ROWS, ROW_DEGENERATE, ROW_EXACT
from ppsfda_fast.model.kinematics import jacobians, platform_frames
from ppsfda_fast.model.mechanism import Mechanism
from ppsfda_fast.model.readers import as_inputs

#: rows solved together; about 25 kB of working memory per row
CHUNK = 20_000


#: fields computed only when asked for (``extras``): the platform frames and the
#: first-order kinematics of every real mode (:mod:`ppsfda_fast.model.kinematics`)
EXTRA_FIELDS = ("rotation", "position", "jacobian_passive", "jacobian_inputs", "velocity", "sigma_min", "condition")
_FRAMES = ("rotation", "position")


@dataclass(frozen=True)
class BatchResult:
    """``N`` rows of inputs; slots are real modes first, NaN where a slot has no real mode.
    The :data:`EXTRA_FIELDS` are None unless asked for."""

    roots: np.ndarray  # (N, 8) complex
    n_real: np.ndarray  # (N,) int
    t: np.ndarray  # (N, 8, 3)
    l: np.ndarray  # (N, 8, 3)
    B: np.ndarray  # (N, 8, 3, 3)
    residual: np.ndarray  # (N, 8)
    degenerate: np.ndarray  # (N,) int, a DEGENERATE_* code of ppsfda_fast.generated.contracts
    method: np.ndarray  # (N,) str: "cga" or "universal"
    certified: np.ndarray  # (N,) bool: the exact path proved every real mode of the row
    singular: np.ndarray  # (N,) bool: a real mode is a multiple solution (proved)
    undecided: np.ndarray  # (N,) bool: the exact path did not resolve it, or it is degenerate: modes may be missing
    rotation: np.ndarray | None = None  # (N, 8, 3, 3) platform frames' axes as columns
    position: np.ndarray | None = None  # (N, 8, 3) their origins, B1
    jacobian_passive: np.ndarray | None = None  # (N, 8, 3, 3)
    jacobian_inputs: np.ndarray | None = None  # (N, 8, 3, 3)
    velocity: np.ndarray | None = None  # (N, 8, 3, 3) d passive / d inputs; NaN at a singular pose
    sigma_min: np.ndarray | None = None  # (N, 8) distance to a singular pose: 0 at a proved one
    condition: np.ndarray | None = None  # (N, 8): inf at a proved singular pose


def _with_extras(part: BatchResult, mech: Mechanism, extras: tuple[str, ...]) -> BatchResult:
    """``part`` with the kinematic extras asked for, computed from ``B`` (frames: only when
    the engine did not give them)."""
    more: dict[str, np.ndarray] = {}
    if any(e in extras and getattr(part, e) is None for e in _FRAMES):
        more["rotation"], more["position"] = platform_frames(part.B)
    kinematic = [e for e in extras if e not in _FRAMES]
    if kinematic:
        kin = jacobians(mech, part.B, part.singular[:, None])
        more |= {
            "jacobian_passive": kin.passive,
            "jacobian_inputs": kin.inputs,
            "velocity": kin.velocity,
            "sigma_min": kin.sigma_min,
            "condition": kin.condition,
        }
    return replace(part, **{name: value for name, value in more.items() if name in extras})


def _numpy_part(mech: Mechanism, values: np.ndarray, cga: bool, finder: ModeFinder) -> BatchResult:
    """One chunk through ``finder`` (the NumPy engine, or ``--certify``'s proof)."""
    P, u = mech.lines(values)
    d = np.broadcast_to(mech.d, (P.shape[0], 3))
    modes = finder(P, u, d, cga)
    t, l = mech.joints(modes.passive, values[:, None, :])
    return BatchResult(
        roots=modes.roots,
        n_real=modes.n_real,
        t=t,
        l=l,
        B=P[:, None] + modes.passive[..., None] * u[:, None],
        residual=modes.residual,
        degenerate=modes.degenerate,
        method=modes.method,
        certified=modes.certified,
        singular=modes.singular,
        undecided=modes.undecided,
    )


def _compiled_part(
    mech: Mechanism, context: np.ndarray, lead: int, cga: bool, threads: int, extras: tuple[str, ...]
) -> BatchResult:
    """One chunk, ``context[lead:]``, in C (lines, modes, joints and ``B`` together, over
    ``threads``; the ``lead`` rows before it are the earlier rows of its first block, for
    the sweep candidates); the rows the C solver leaves undecided go to the exact path."""
    values = context[lead:]
    w, z = mech.axes()
    fields_, status, _ = compiled.solve_inputs(
        mech.A,
        w,
        z,
        mech.d,
        mech.actuated == "t",
        cga,
        context,
        threads,
        wanted=("roots", "n_real", "t", "l", "B", "residual", *(e for e in extras if e in _FRAMES)),
        lead=lead,
    )
    part = BatchResult(
        roots=fields_["roots"],
        n_real=fields_["n_real"].astype(np.int64),
        t=fields_["t"],
        l=fields_["l"],
        B=fields_["B"],
        residual=fields_["residual"],
        degenerate=np.asarray(ROW_DEGENERATE)[status],
        method=np.full(len(values), "cga" if cga else "universal", dtype=object),
        certified=np.zeros(len(values), dtype=bool),
        singular=np.zeros(len(values), dtype=bool),
        undecided=unsolved(np.asarray(ROW_DEGENERATE)[status]),
        **{e: fields_[e] for e in extras if e in _FRAMES},
    )
    exact = np.flatnonzero(status == ROW_EXACT)
    if exact.size:
        sub = _numpy_part(
            mech, values[exact], cga, lambda P, u, d, cga: find_modes(P, u, d, cga, exact_rows=np.arange(exact.size))
        )
        sub = _with_extras(sub, mech, tuple(e for e in extras if e in _FRAMES))
        for f in fields(BatchResult):
            if getattr(part, f.name) is not None:
                getattr(part, f.name)[exact] = getattr(sub, f.name)
    return part


def _extra_names(extras: str | Sequence[str]) -> tuple[str, ...]:
    """The :data:`EXTRA_FIELDS` asked for: names, or one string of comma-separated names
    (as ``fields`` is read), never a string taken letter by letter; unknown names are refused."""
    if isinstance(extras, str):
        names: list[Any] = [n.strip() for n in extras.split(",") if n.strip()]
    elif isinstance(extras, Sequence | np.ndarray):
        names = list(extras)
    else:
        raise InputError(f"extras: expected field names, got {shown(extras)}")
    unknown = [e for e in names if not isinstance(e, str) or e not in EXTRA_FIELDS]
    if unknown:
        raise InputError(f"extras: unknown field {shown(unknown[0])}; choose from {', '.join(EXTRA_FIELDS)}")
    return tuple(names)


def _rows_of(inputs: Any) -> np.ndarray:
    """``inputs`` as rows of 3 finite values (:func:`as_inputs`); ragged rows too are refused
    in one line, not by NumPy's own error."""
    try:
        return as_inputs(inputs)
    except PpsfdaError:
        raise
    except (ValueError, TypeError) as exc:
        raise InputError(
            f"inputs: expected N rows of 3 numbers, got rows that do not make one array ({type(exc).__name__})"
        ) from None


def chunk_rows(chunk: int, engine: str = "auto") -> int:
    """The rows a chunk of :func:`iter_batch` holds: ``chunk``, rounded up to a multiple of
    ``BLOCK_ROWS`` on the compiled engine, whose sweep candidates come from fixed blocks of
    ``BLOCK_ROWS`` rows (a chunk that started inside a block would solve the block's earlier
    rows again, as context: ``chunk=1`` would cost 128 rows a row)."""
    return -(-chunk // BLOCK_ROWS) * BLOCK_ROWS if engine_in_use(engine) == "compiled" else chunk


def iter_batch(
    mech: Mechanism,
    inputs: np.ndarray,
    method: str = "auto",
    engine: str = "auto",
    chunk: int | None = CHUNK,
    threads: int | None = None,
    extras: str | Sequence[str] = (),
    lead: int = 0,
) -> Iterator[tuple[slice, BatchResult]]:
    """Solve ``inputs[lead:]`` (N, 3) chunk by chunk, yielding ``(rows, result of those
    rows)`` (rows of ``inputs[lead:]``), ``chunk`` rows at a time (:func:`chunk_rows`; None:
    all of them as one chunk).  The
    compiled engine splits each chunk over ``threads`` (default: every core); the result
    does not depend on ``threads`` or ``chunk``: the C solver's candidates come from the earlier rows of a row's block of
    ``BLOCK_ROWS`` rows (counted from row 0 of ``inputs``), which each chunk takes along.
    ``lead``: rows of context (fewer than ``BLOCK_ROWS``) before the rows to solve, for a
    part of a larger batch (dask's blocks): its rows' results are then those of the larger
    batch.  ``extras``: the :data:`EXTRA_FIELDS` to compute as well."""
    inputs = _rows_of(inputs)
    mech.check_resolution(inputs, "inputs")  # before the work: such rows would all be undecided
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1):
        raise InputError(f"chunk: must be a whole number of at least 1, got {shown(chunk)}")
    if isinstance(lead, bool) or not isinstance(lead, int | np.integer) or not 0 <= lead < BLOCK_ROWS:
        raise InputError(f"lead: must be a whole number from 0 to {BLOCK_ROWS - 1}, got {shown(lead)}")
    if lead > inputs.shape[0]:
        raise InputError(f"lead: {lead} rows of context, but inputs has only {inputs.shape[0]}")
    extras = _extra_names(extras)
    in_use = engine_in_use(engine)
    chunk = chunk_rows(chunk, in_use) if chunk is not None else max(inputs.shape[0] - lead, 1)
    n_threads = threads_in_use(threads)
    finder = mode_finder(engine)
    cga = cga_path.uses_cga(mech, method)  # refuses a method that cannot serve
    for start in range(lead, inputs.shape[0], chunk):
        stop = min(start + chunk, inputs.shape[0])
        if in_use == "compiled":
            back = start % BLOCK_ROWS  # the block's earlier rows, counted from row 0 of inputs
            part = _compiled_part(mech, inputs[start - back : stop], back, cga, n_threads, extras)
        else:
            part = _numpy_part(mech, inputs[start:stop], cga, finder)
        yield slice(start - lead, stop - lead), _with_extras(part, mech, extras) if extras else part


def solve_batch(
    mech: Mechanism,
    inputs: np.ndarray,
    method: str = "auto",
    engine: str = "auto",
    chunk: int | None = None,
    progress: Callable[[int], None] | None = None,
    threads: int | None = None,
    extras: str | Sequence[str] = (),
    lead: int = 0,
) -> BatchResult:
    """All roots and real modes for each row of ``inputs[lead:]`` (N, 3): the actuated ``l_i``
    (or ``t_i``); ``lead`` rows of context as in :func:`iter_batch`.  ``engine``: ``"compiled"`` (the C extension), ``"numpy"``, or
    ``"auto"`` (compiled when it is built).  ``progress`` is called with the number
    of rows done after each chunk.  ``chunk``: the rows of a chunk; by default
    :data:`CHUNK`, but on the compiled engine without ``progress`` or ``extras`` the whole
    batch at once (its result is all in memory anyway: chunks would only be copied into it
    once more, single-threaded, and held twice meanwhile; the extras' NumPy work arrays
    stay bounded by the chunk).  ``threads``: the compiled engine's threads (default:
    every core); results are the same for any number, and any ``chunk``.  ``extras``: the
    :data:`EXTRA_FIELDS` to compute as well (platform frames, Jacobians): names, or one
    string of comma-separated names.  Malformed inputs raise :class:`InputError`."""
    if chunk is None and (progress is not None or _extra_names(extras) or engine_in_use(engine) != "compiled"):
        chunk = CHUNK
    parts = []
    for rows, part in iter_batch(mech, inputs, method, engine, chunk, threads, extras, lead):
        parts.append(part)
        if progress is not None:
            progress(rows.stop)
    if not parts:
        raise InputError("inputs: no rows")
    if len(parts) == 1:
        return parts[0]
    merged: dict[str, Any] = {
        f.name: None if getattr(parts[0], f.name) is None else np.concatenate([getattr(p, f.name) for p in parts])
        for f in fields(BatchResult)
    }
    return BatchResult(**merged)
