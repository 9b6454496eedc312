"""A dask worker preload for the local cluster of ``ppsfda batch --scheduler local``
(:func:`ppsfda_fast.api.distributed.client_for`): its worker processes never write to the
user's terminal.  They inherit the client's stdout and stderr, and a worker being started
while the cluster closes (a restart after a worker died, say) can end in a traceback that
``multiprocessing`` prints there, before the client's one line.  As each worker starts,
before the other preloads, its standard output and error file descriptors go to
``os.devnull``.  Nothing happens on import: only dask calls :func:`dask_setup`.
"""

from __future__ import annotations

import os


def dask_setup(worker: object) -> None:
    """Point file descriptors 1 and 2 (and so ``sys.stdout``, ``sys.stderr`` and whatever
    C code writes) of this worker process at ``os.devnull``."""
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in (1, 2):
            os.dup2(null, fd)
    finally:
        os.close(null)
