"""Batches on a dask cluster: the same solver, block by block, on many machines.

Each block of rows is solved by :func:`ppsfda_fast.api.batch.solve_batch` on a worker,
so the results are the same bytes as a local batch of the same rows, whatever the
blocks, the workers or their threads.  Two ways in:

- :func:`solve_dask`: dask arrays of the fields (lazy; one solve per block, shared by
  every field), to reduce or store as you like;
- :func:`write_zarr_dask` (``ppsfda batch --scheduler ADDRESS|local``): each block is
  solved and written into its chunks of one Zarr store by the worker that solved it
  (nothing goes back to the client); the store is the one :mod:`ppsfda_fast.api.output`
  writes locally, renamed into place at the end (workers and client must see the same
  file system).

Everything refusable is refused on the client before a cluster is started or a task
sent: the inputs (a ``.npy`` is checked block by block, as the local batch checks them:
:func:`ppsfda_fast.model.readers.as_inputs`), the output (its folder, by making the
hidden partial store) and the scheduler's address (a TCP connect of at most
:data:`CONNECT_SECONDS`, then dask's handshake, answered within :data:`HANDSHAKE_SECONDS`:
another protocol or a silent peer is refused too).  A cluster left without any worker for
:data:`WORKERLESS_SECONDS` fails the write in one line, and so do workers dying on a
block (dask's ``KilledWorker``); nothing is left behind.

dask and distributed (the ``[dask]`` extra) are imported inside the functions only: the
runtime imports without them.
"""

from __future__ import annotations

import asyncio
import logging
import secrets
import socket
import time
import warnings
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import AbstractContextManager, contextmanager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ppsfda_fast.api import output
from ppsfda_fast.api.batch import CHUNK, solve_batch
from ppsfda_fast.engine import cga_path
from ppsfda_fast.engine.choice import default_threads, engine_in_use, threads_in_use
from ppsfda_fast.errors import InputError, cut
from ppsfda_fast.generated.contracts import BLOCK_ROWS
from ppsfda_fast.model.mechanism import Mechanism
from ppsfda_fast.model.readers import as_inputs, check_npy

if TYPE_CHECKING:
    import dask.array as da
    from distributed import Client

DASK_EXTRA = "pip install 'ppsfda[dask]'"

#: how long an interrupted write waits for the blocks still running on the workers before
#: it removes the partial store
DRAIN_SECONDS = 120.0
#: the longest wait for a TCP connection to a ``--scheduler`` address, on the client, before
#: anything else (a closed port is refused at once; an unreachable host after this)
CONNECT_SECONDS = 3.0
#: the longest wait, after that connect, for a ``--scheduler`` address to answer dask's
#: handshake: a port that accepts and stays silent is refused after this (dask's own
#: handshake waits for ever)
HANDSHAKE_SECONDS = 5.0
#: a write whose cluster has had no worker at all for this long fails (all workers lost,
#: or none started): a local cluster restarts a dead worker within seconds
WORKERLESS_SECONDS = 60.0
#: how often a running write looks at the cluster's workers
POLL_SECONDS = 0.5
#: the local cluster's workers log nothing below CRITICAL, from their start to their exit
#: (restarts too: set in their environment before each is spawned)
_QUIET_WORKERS = {"distributed.nanny.pre-spawn-environ.DASK_LOGGING__DISTRIBUTED": "critical"}
#: the first preload of every local worker: its stdout and stderr go to ``os.devnull``
QUIET_PRELOAD = "ppsfda_fast.api.quiet_worker"


def _dask(flag: str = "--scheduler") -> Any:
    """``dask.array``, or a one-line refusal naming the extra."""
    try:
        import dask  # noqa: F401, PLC0415 (an optional extra, loaded when used)
        import dask.array as da  # noqa: PLC0415
    except ImportError:
        raise InputError(f"{flag}: running on dask needs dask and distributed: {DASK_EXTRA}") from None
    return da


def _distributed(flag: str = "--scheduler") -> Any:
    _dask(flag)
    try:
        import distributed  # noqa: PLC0415
    except ImportError:
        raise InputError(f"{flag}: running on dask needs dask and distributed: {DASK_EXTRA}") from None
    return distributed


def _quiet_preloads() -> dict[str, Any]:
    """The local workers' preloads: :data:`QUIET_PRELOAD` first, then those of the dask
    configuration (with their arguments)."""
    import dask  # noqa: PLC0415

    preload = dask.config.get("distributed.worker.preload")
    argv = dask.config.get("distributed.worker.preload-argv")
    if argv and not isinstance(argv[0], str):  # one list of arguments a preload
        argv = [[], *argv]
    return {"preload": [QUIET_PRELOAD, *([preload] if isinstance(preload, str) else preload)], "preload_argv": argv}


def require() -> None:
    """Refuse in one line, before any work, when dask, distributed or zarr is missing."""
    _distributed()
    output.zarr_module()


def _block_values(block: Any, start: int) -> np.ndarray:
    """A block of inputs validated, its bad rows named by their row in the whole input."""
    return as_inputs(np.asarray(block), "inputs", start)


def _solve_block(
    mech: Mechanism,
    block: Any,
    start: int,
    method: str,
    engine: str,
    threads: int,
    fields: Sequence[str],
    context: Any = None,
) -> dict[str, np.ndarray]:
    """One block of rows through :func:`solve_batch`: the ``fields`` asked for.  ``context``:
    the rows before ``start`` in its block of ``BLOCK_ROWS`` (:func:`_context`), so that
    every row's result is the one it has in a local batch."""
    values = _block_values(block, start)
    lead = 0 if context is None else len(context)
    if lead:
        values = np.concatenate([_block_values(context, start - lead), values])
    result = solve_batch(mech, values, method, engine, threads=threads, extras=output.extras_of(fields), lead=lead)
    return {name: output.field_rows(result, name) for name in fields}


def _context(inputs: da.Array, start: int) -> da.Array | None:
    """The rows of ``inputs`` before ``start`` in its block of ``BLOCK_ROWS`` (None when
    ``start`` begins a block)."""
    lead = start % BLOCK_ROWS
    return inputs[start - lead : start] if lead else None


def _store_block(
    mech: Mechanism,
    block: Any,
    start: int,
    method: str,
    engine: str,
    threads: int,
    fields: Sequence[str],
    store: str,
    context: Any = None,
) -> int:
    """Solve one block and write its rows into the Zarr store at ``store`` (on the worker)."""
    solved = _solve_block(mech, block, start, method, engine, threads, fields, context)
    group = output.zarr_module().open_group(store, mode="r+")
    for name, rows in solved.items():
        group[name][start : start + len(rows)] = rows
    return len(next(iter(solved.values())))


def _read_npy_rows(path: str, start: int, stop: int) -> np.ndarray:
    """Rows ``start:stop`` of a ``.npy`` (memory-mapped: only those rows are read), checked
    again where they are read (the file may have changed since the client checked it)."""
    return as_inputs(np.load(path, mmap_mode="r", allow_pickle=False)[start:stop], "--inputs", start)


def inputs_from_npy(path: Path | str, chunk: int = CHUNK, mech: Mechanism | None = None) -> da.Array:
    """The rows of a ``.npy`` as a dask array of blocks of ``chunk`` rows, each block read
    from the file where it is solved (the file must be on a file system the workers see).
    Every row is checked here first, ``chunk`` rows at a time (memory-mapped: the memory
    of one block), as a local batch checks its inputs (with ``mech``, their scale too:
    :meth:`Mechanism.check_resolution`), and again where it is read."""
    _dask()
    import dask  # noqa: PLC0415
    import dask.array as da  # noqa: PLC0415

    check_npy(Path(path))  # a regular file, its header: before it is mapped
    path = Path(path).resolve()
    try:
        mapped = np.load(path, mmap_mode="r", allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise InputError(
            f"--inputs: cannot read {cut(str(path))} ({exc.__class__.__name__}: {cut(str(exc))})"
        ) from None
    if not isinstance(mapped, np.ndarray):
        raise InputError(f"--inputs: {cut(str(path))} does not hold one array")
    as_inputs(mapped[:0], "--inputs")  # the dtype and the shape, before reading the rows
    n = mapped.shape[0]
    if n == 0:
        raise InputError("--inputs: no rows")
    for s in range(0, n, chunk):
        rows = as_inputs(mapped[s : s + chunk], "--inputs", s)
        if mech is not None:
            mech.check_resolution(rows, "--inputs", s)
    token = dask.base.tokenize(str(path), path.stat().st_mtime_ns, n, chunk)
    read = dask.delayed(_read_npy_rows, pure=True)
    blocks = [
        da.from_delayed(
            read(str(path), s, min(s + chunk, n), dask_key_name=f"ppsfda-read-{token}-{k}"),
            shape=(min(s + chunk, n) - s, 3),
            dtype=float,
        )
        for k, s in enumerate(range(0, n, chunk))
    ]
    return da.concatenate(blocks, axis=0)


def _as_dask_inputs(mech: Mechanism, inputs: Any, chunk: int | None) -> da.Array:
    """``inputs`` as a dask array of ``chunk`` rows a block; rows in memory are checked here,
    on the client, scale included (a dask array's blocks are checked where they are solved)."""
    da = _dask("inputs")
    if not isinstance(inputs, da.Array):
        rows = as_inputs(inputs)
        mech.check_resolution(rows, "inputs")
        inputs = da.from_array(rows, chunks=(chunk or CHUNK, 3))
    if inputs.ndim != 2 or inputs.shape[1] != 3:
        raise InputError(f"inputs: expected N rows of 3 values, got shape {inputs.shape}")
    if inputs.dtype.kind not in "iuf":
        raise InputError(f"inputs: expected real numbers, got an array of {inputs.dtype}")
    if inputs.shape[0] == 0:
        raise InputError("inputs: no rows")
    return inputs.rechunk((inputs.chunks[0] if chunk is None else chunk, 3))  # itself when already so


def _checked(mech: Mechanism, method: str, engine: str, threads: int | None) -> int:
    engine_in_use(engine)
    cga_path.uses_cga(mech, method)
    return 1 if threads is None else threads_in_use(threads)


def solve_dask(
    mech: Mechanism,
    inputs: da.Array | np.ndarray,
    method: str = "auto",
    engine: str = "auto",
    threads: int | None = None,
    fields: str | Sequence[str] | None = None,
) -> dict[str, da.Array]:
    """``fields`` (default all of :data:`ppsfda_fast.api.output.FIELDS`) of every row of
    ``inputs`` (a dask array (N, 3), chunked along the rows; a NumPy array is cut in
    blocks of ``CHUNK`` rows) as dask arrays, lazily.  Each block is solved once, by
    :func:`solve_batch` (the same bytes as a local batch), and every field is cut from that
    one solve.  ``threads``: the compiled engine's threads per block (default 1: the
    cluster's workers are the parallelism)."""
    da = _dask("inputs")
    import dask  # noqa: PLC0415

    names = output.parse_fields(fields)
    n_threads = _checked(mech, method, engine, threads)
    inputs = _as_dask_inputs(mech, inputs, None)
    solve = dask.delayed(_solve_block, pure=True)
    pieces: dict[str, list] = {name: [] for name in names}
    start = 0
    for block, rows in zip(inputs.to_delayed().ravel(), inputs.chunks[0]):
        part = solve(mech, block, start, method, engine, n_threads, names, _context(inputs, start))
        for name in names:
            tail, dtype = output.LAYOUT[name]
            pieces[name].append(da.from_delayed(part[name], shape=(rows, *tail), dtype=dtype))
        start += rows
    return {name: da.concatenate(pieces[name], axis=0) for name in names}


@contextmanager
def client_for(scheduler: str) -> Iterator[Client]:
    """A ``distributed.Client`` of the cluster at ``scheduler`` (an address such as
    ``tcp://10.0.0.1:8786``), or of a new ``LocalCluster`` (``"local"``: one single-threaded
    worker process per core, whose output goes to ``os.devnull``:
    :mod:`ppsfda_fast.api.quiet_worker`), closed at the end.  An address is first tried by a plain TCP
    connect of at most :data:`CONNECT_SECONDS`; every failure to reach or start a cluster
    is one line naming ``--scheduler``."""
    distributed = _distributed()
    if scheduler == "local":
        import dask  # noqa: PLC0415

        try:
            with warnings.catch_warnings(), dask.config.set(_QUIET_WORKERS):
                warnings.filterwarnings("ignore", message="Port .* is already in use")  # it takes another, says nothing
                cluster = distributed.LocalCluster(
                    n_workers=default_threads(),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.CRITICAL,  # a refused row is one line from the client, not a worker's traceback
                    **_quiet_preloads(),  # nor anything else a worker prints, as it starts or stops
                )
        except (OSError, RuntimeError, TimeoutError) as exc:
            raise InputError(
                f"--scheduler: the local cluster did not start ({exc.__class__.__name__}: {cut(str(exc))})"
            ) from None
        with cluster, distributed.Client(cluster) as client:
            yield client
        return
    _reachable(scheduler)
    try:
        client = distributed.Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(
            f"--scheduler: cannot connect to {cut(scheduler)} ({exc.__class__.__name__}: {cut(str(exc))})"
        ) from None
    with client:
        yield client


def _reachable(scheduler: str) -> None:
    """Refuse in one line a TCP (or TLS) scheduler address that takes no connection (within
    :data:`CONNECT_SECONDS`) or that does not answer dask's handshake (within
    :data:`HANDSHAKE_SECONDS`: another protocol, or a peer that accepts and stays silent);
    other transports are left to dask."""
    from distributed.comm import parse_address, parse_host_port  # noqa: PLC0415

    try:
        scheme, location = parse_address(scheduler)
        if scheme not in ("tcp", "tls"):
            return
        host, port = parse_host_port(location)
        socket.create_connection((host, port), timeout=CONNECT_SECONDS).close()
    except (OSError, ValueError) as exc:
        raise InputError(
            f"--scheduler: cannot connect to {cut(scheduler)} ({exc.__class__.__name__}: {cut(str(exc))})"
        ) from None
    with ThreadPoolExecutor(1) as pool:  # its own event loop, even where one runs (a notebook)
        try:
            pool.submit(asyncio.run, _handshake(scheduler)).result()
        except TimeoutError:
            raise InputError(
                f"--scheduler: {cut(scheduler)} took the connection but sent no dask handshake within "
                f"{HANDSHAKE_SECONDS:g} s (not a dask scheduler?)"
            ) from None
        except MemoryError:  # dask read another protocol's first bytes as a frame length
            raise InputError(
                f"--scheduler: {cut(scheduler)} does not speak dask's protocol (not a dask scheduler?)"
            ) from None
        except Exception as exc:  # noqa: BLE001 (whatever the peer sent, it is not a scheduler's handshake)
            raise InputError(
                f"--scheduler: {cut(scheduler)} did not answer dask's handshake "
                f"({exc.__class__.__name__}: {cut(str(exc))})"
            ) from None


async def _handshake(scheduler: str) -> None:
    """Connect to ``scheduler`` as a client does (its security settings from the dask
    configuration), exchange dask's handshake, within :data:`HANDSHAKE_SECONDS`, and close."""
    from distributed.comm import connect  # noqa: PLC0415
    from distributed.security import Security  # noqa: PLC0415

    args = Security().get_connection_args("client")
    comm = await asyncio.wait_for(connect(scheduler, timeout=CONNECT_SECONDS, **args), HANDSHAKE_SECONDS)
    await comm.close()


def _running(prefix: str) -> Any:
    def keys(dask_worker: Any) -> int:
        return sum(str(ts.key).startswith(prefix) for ts in dask_worker.state.executing)

    return keys


def _drain(client: Client, futures: list, prefix: str) -> None:
    """Cancel ``futures`` and wait until no worker still runs one of them: a running task
    cannot be stopped.  (A block that ends after the partial store is removed cannot open
    it, mode ``r+``, and writes nothing; this closes the window between its open and its
    writes.)"""
    try:
        client.cancel(futures)
        deadline = time.monotonic() + DRAIN_SECONDS
        while time.monotonic() < deadline and any(client.run(_running(prefix)).values()):
            time.sleep(0.1)
    except Exception:  # noqa: BLE001 (the cluster is gone: nothing runs there any more)
        pass


def _gathered(client: Client, futures: list) -> int:
    """The sum of ``futures``' results (the rows written), waited for while the cluster has
    a worker: one line when it has had none for :data:`WORKERLESS_SECONDS`, or when workers
    died running a block (dask gives up on it after a few deaths)."""
    distributed = _distributed()
    workerless_since = None
    while True:
        try:
            distributed.wait(futures, timeout=POLL_SECONDS)
            break
        except TimeoutError:
            if any(future.status == "error" for future in futures):
                break  # gathered now, not after the other blocks
        now = time.monotonic()
        if client.nthreads():
            workerless_since = None
        elif workerless_since is None:
            workerless_since = now
        elif now - workerless_since > WORKERLESS_SECONDS:
            raise InputError(
                f"--scheduler: no worker left on the cluster for {WORKERLESS_SECONDS:g} s (all lost, or none "
                "started); nothing written"
            )
    try:
        return sum(client.gather(futures))
    except distributed.KilledWorker:
        raise InputError(
            "--scheduler: the workers running a block died, time after time (dask's KilledWorker); nothing written"
        ) from None


def write_zarr_dask(
    mech: Mechanism,
    inputs: da.Array | np.ndarray,
    path: Path | str,
    client: Client | str,
    method: str = "auto",
    engine: str = "auto",
    chunk: int = CHUNK,
    threads: int | None = None,
    fields: str | Sequence[str] | None = None,
) -> int:
    """Solve ``inputs`` on ``client``'s cluster, ``chunk`` rows a task, and write ``fields``
    to the Zarr store at ``path`` (chunked by ``chunk`` rows), atomically: the same store
    as :func:`ppsfda_fast.api.output.write_zarr` of the same rows.  Each worker writes the
    blocks it solved, so ``path``'s folder must be shared by the client and the workers.
    ``client`` is a ``distributed.Client``, or a scheduler address (or ``"local"``) for
    :func:`client_for`, connected only once everything else is checked and the partial
    store is made.  On any failure or interrupt the blocks still running are waited for
    and the partial store is removed.  Returns the number of rows."""
    import dask  # noqa: PLC0415

    path = Path(path)
    if output.output_kind(path) != "zarr":
        raise InputError(f"--out: {cut(str(path))} must end in .zarr when the work goes to a dask scheduler")
    names = output.parse_fields(fields)
    output.zarr_module()
    output._check_target(path, "zarr")
    if isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1:
        raise InputError(f"chunk: must be a whole number of at least 1, got {chunk!r}")
    n_threads = _checked(mech, method, engine, threads)
    inputs = _as_dask_inputs(mech, inputs, chunk)
    n = inputs.shape[0]
    attributes = output.zarr_attributes(mech, method, cga_path.uses_cga(mech, method), names, n, chunk)
    prefix = f"ppsfda-store-{secrets.token_hex(6)}"
    store = dask.delayed(_store_block, pure=False)
    connected: AbstractContextManager[Client] = client_for(client) if isinstance(client, str) else nullcontext(client)
    with output.atomic_path(path, directory=True) as partial:
        output.create_zarr(partial, names, n, chunk, attributes)  # the output is writable before a cluster starts
        with connected as live:
            tasks, start = [], 0
            for k, (block, rows) in enumerate(zip(inputs.to_delayed().ravel(), inputs.chunks[0])):
                tasks.append(
                    store(
                        mech, block, start, method, engine, n_threads, names, str(partial.resolve()),
                        _context(inputs, start), dask_key_name=f"{prefix}-{k}",
                    )
                )  # fmt: skip
                start += rows
            futures = live.compute(tasks)
            try:
                done = _gathered(live, futures)
            except BaseException:
                _drain(live, futures, prefix)
                raise
        if done != n:
            raise RuntimeError(f"{done} of {n} rows written")
    return n
