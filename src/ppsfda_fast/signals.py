"""Stopping a command: SIGINT, SIGTERM and SIGHUP end it with one line on stderr,
``error: interrupted by SIGINT; nothing was written``, and exit code ``128 + signal``.

Light on purpose (the standard library only): the command line's entry points install
:func:`quit_while_loading` before they import NumPy, click and the rest, so that a signal
in the first second is that one line too, not a ``KeyboardInterrupt`` traceback.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

#: the signals a command is stopped by, where the platform has them
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))

Handlers = dict[int, Any]


def interrupted_line(signum: int) -> str:
    """The one line a stopped command prints."""
    return f"error: interrupted by {signal.Signals(signum).name}; nothing was written"


class Interrupted(BaseException):
    """SIGINT, SIGTERM or SIGHUP during a command.  A BaseException that click does not
    catch (click turns KeyboardInterrupt into an Abort after printing a blank line); the
    writers remove their partial files on any exception, so nothing is left behind."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
        self.name = signal.Signals(signum).name


def _install(handler: Callable[[int, Any], None] | int) -> Handlers:
    """``handler`` for every stop signal; the handlers it replaced (none off the main thread,
    where they cannot be set)."""
    previous: Handlers = {}
    try:
        for s in STOP_SIGNALS:
            previous[s] = signal.signal(s, handler)
    except ValueError:  # not the main thread
        pass
    return previous


def restore(previous: Handlers) -> None:
    """Put back the handlers :func:`_install` replaced."""
    for s, handler in previous.items():
        signal.signal(s, handler)


def _quit(signum: int, frame: object) -> None:
    os.write(2, (interrupted_line(signum) + "\n").encode())
    os._exit(128 + signum)


def quit_while_loading() -> Handlers:
    """Until :func:`restore` is called with what this returns, a stop signal prints its one
    line and ends the process at once: while modules load, nothing has been written yet, and
    an exception raised inside an import would end in a traceback."""
    return _install(_quit)


@contextmanager
def interrupts_as_exceptions(restore_after: bool = True) -> Iterator[None]:
    """Within the block, the first of :data:`STOP_SIGNALS` raises :class:`Interrupted` (in
    the main thread; elsewhere the handlers cannot be set and the defaults stay).  From then
    on every stop signal is ignored, through the writers' cleanup and to the end of the
    process: a second Ctrl-C cannot cut a cleanup short nor print a second message.  When
    the block ends without a signal the previous handlers come back, or, without
    ``restore_after`` (the command line as the process: only its exit follows), the stop
    signals are ignored: the work is done, and the exit is not turned into a traceback."""

    stopped = []

    def stop(signum: int, frame: object) -> None:
        _install(signal.SIG_IGN)
        stopped.append(signum)
        raise Interrupted(signum)

    previous = _install(stop)
    try:
        yield
    finally:
        if not stopped and restore_after:  # once stopped, the signals stay ignored: the process is about to exit
            restore(previous)
        elif not stopped:
            _install(signal.SIG_IGN)


@contextmanager
def signals_held() -> Iterator[None]:
    """Within the block, a stop signal is held, and handled as it would have been once the
    block ends.  Around a call that must not be cut in the middle: zarr 3 runs each write
    on an event loop of its own thread, and an exception raised in the main thread while
    it waits leaves the write running into a store that is being removed (a partial store
    left behind, "coroutine was never awaited", "Task was destroyed" at exit).  In the main
    thread only; elsewhere the block runs as it is."""
    held: list[tuple[int, Any]] = []
    previous = _install(lambda signum, frame: held.append((signum, frame)))
    try:
        yield
    finally:
        restore(previous)
        for signum, frame in held[:1]:
            handler = previous[signum]
            if callable(handler):
                handler(signum, frame)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(signum)
