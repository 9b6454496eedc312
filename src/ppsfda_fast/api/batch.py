"""Many inputs of one mechanism at once, in chunks (bounded memory)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, fields

import numpy as np

from ppsfda_fast.engine import cga_path, compiled
from ppsfda_fast.engine.choice import ModeFinder, engine_in_use, mode_finder, threads_in_use
from ppsfda_fast.engine.modes import find_modes
from ppsfda_fast.errors import InputError
from ppsfda_fast.generated.contracts import ROW_DEGENERATE, ROW_EXACT
from ppsfda_fast.model.mechanism import Mechanism

#: rows solved together; about 25 kB of working memory per row
CHUNK = 20_000


@dataclass(frozen=True)
class BatchResult:
    """``N`` rows of inputs; slots are real modes first, NaN where a slot has no real mode."""

    roots: np.ndarray  # (N, 8) complex
    n_real: np.ndarray  # (N,) int
    t: np.ndarray  # (N, 8, 3)
    l: np.ndarray  # (N, 8, 3)
    B: np.ndarray  # (N, 8, 3, 3)
    residual: np.ndarray  # (N, 8)
    degenerate: np.ndarray  # (N,) int, a DEGENERATE_* code of ppsfda_fast.generated.contracts
    method: np.ndarray  # (N,) str


def as_inputs(values: np.ndarray, name: str = "inputs") -> np.ndarray:
    """Validate an ``(N, 3)`` array of finite inputs."""
    raw = np.asarray(values)
    if raw.dtype.kind not in "iuf":
        raise InputError(f"{name}: expected real numbers, got an array of {raw.dtype}")
    a = raw.astype(float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"{name}: expected N rows of 3 values, got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
    if bad.size:
        raise InputError(f"{name}: row {bad[0]} is not finite ({a[bad[0]].tolist()})")
    return a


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
    )


def _compiled_part(mech: Mechanism, values: np.ndarray, cga: bool, threads: int) -> BatchResult:
    """One chunk in C (lines, modes, joints and ``B`` together, over ``threads``); the rows
    the C solver leaves undecided go to the exact path."""
    w, z = mech.axes()
    fields_, status, _ = compiled.solve_inputs(
        mech.A,
        w,
        z,
        mech.d,
        mech.actuated == "t",
        cga,
        values,
        threads,
        wanted=("roots", "n_real", "t", "l", "B", "residual"),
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
    )
    exact = np.flatnonzero(status == ROW_EXACT)
    if exact.size:
        sub = _numpy_part(
            mech, values[exact], cga, lambda P, u, d, cga: find_modes(P, u, d, cga, exact_rows=np.arange(exact.size))
        )
        for f in fields(BatchResult):
            getattr(part, f.name)[exact] = getattr(sub, f.name)
    return part


def iter_batch(
    mech: Mechanism,
    inputs: np.ndarray,
    method: str = "auto",
    engine: str = "auto",
    chunk: int = CHUNK,
    threads: int | None = None,
) -> Iterator[tuple[slice, BatchResult]]:
    """Solve ``inputs`` (N, 3) chunk by chunk, yielding ``(rows, result of those rows)``.
    The compiled engine splits each chunk over ``threads`` (default: every core); the
    result does not depend on ``threads`` or ``chunk``."""
    inputs = as_inputs(inputs)
    in_use = engine_in_use(engine)
    n_threads = threads_in_use(threads)
    finder = mode_finder(engine)
    cga = cga_path.uses_cga(mech, method)  # refuses a method that cannot serve
    for start in range(0, inputs.shape[0], chunk):
        rows = slice(start, min(start + chunk, inputs.shape[0]))
        values = inputs[rows]
        if in_use == "compiled":
            yield rows, _compiled_part(mech, values, cga, n_threads)
        else:
            yield rows, _numpy_part(mech, values, cga, finder)


def solve_batch(
    mech: Mechanism,
    inputs: np.ndarray,
    method: str = "auto",
    engine: str = "auto",
    chunk: int = CHUNK,
    progress: Callable[[int], None] | None = None,
    threads: int | None = None,
) -> BatchResult:
    """All roots and real modes for each row of ``inputs`` (N, 3): the actuated ``l_i``
    (or ``t_i``).  ``engine``: ``"compiled"`` (the C extension), ``"numpy"``, or
    ``"auto"`` (compiled when it is built).  ``progress`` is called with the number
    of rows done after each chunk.  ``threads``: the compiled engine's threads (default:
    every core); results are the same for any number."""
    parts = []
    for rows, part in iter_batch(mech, inputs, method, engine, chunk, threads):
        parts.append(part)
        if progress is not None:
            progress(rows.stop)
    if not parts:
        raise InputError("inputs: no rows")
    return BatchResult(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(BatchResult)))
