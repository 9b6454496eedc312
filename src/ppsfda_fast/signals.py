"""Stopping a command: SIGINT, SIGTERM and SIGHUP end it with one line on stderr,
``error: interrupted by SIGINT; nothing was written``, and exit code ``128 + signal``.

Light on purpose (the standard library only), and first: the package's first statement
imports this module, whose first statements install :func:`_quit` when the process is the
command line (:func:`_command_line`), with only ``os``, ``sys`` and ``_signal`` imported
(the C module under ``signal``, which loads no ``enum``).  A signal while Python loads the
rest (NumPy, click) is then that one line too, not a ``KeyboardInterrupt`` traceback.
What remains before it is Python's own start-up (``site`` and the ``.pth`` files of the
installed packages, the console script's first line, the import system finding the package).
"""

# ruff: noqa: E402 (the handlers of the stop signals come before the other imports)
# (no ``from __future__ import annotations``: importing ``__future__`` would be an import
# before the handlers; the two annotations above the imports are strings)
import _signal
import os
import sys

#: the name of each signal a command is stopped by, where the platform has it
_NAMES = {getattr(_signal, name): name for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(_signal, name)}
#: the signals a command is stopped by
STOP_SIGNALS = tuple(_NAMES)


def interrupted_line(signum: int) -> str:
    """The one line a stopped command prints."""
    return f"error: interrupted by {_NAMES[signum]}; nothing was written"


def _install(handler: "Callable[[int, Any], None] | int") -> "Handlers":
    """``handler`` for every stop signal; the handlers it replaced (none off the main thread,
    where they cannot be set)."""
    previous: Handlers = {}
    handler = handler if callable(handler) else int(handler)  # _signal takes no enum
    try:
        for s in STOP_SIGNALS:
            previous[s] = _signal.signal(s, handler)
    except ValueError:  # not the main thread
        pass
    return previous


def _quit(signum: int, frame: object) -> None:
    os.write(2, (interrupted_line(signum) + "\n").encode())
    os._exit(128 + signum)


def _command_line() -> bool:
    """Whether this process is the ``ppsfda`` command line: its console script, or
    ``python -m ppsfda_fast`` (while the package loads, ``sys.argv[0]`` is ``-m``)."""
    argv = getattr(sys, "orig_argv", [])
    module = next((after for flag, after in zip(argv, argv[1:]) if flag == "-m"), None)
    script = os.path.basename(getattr(sys, "argv", [""])[0] or "")
    return script in ("ppsfda", "ppsfda.exe") or (module == "ppsfda_fast" and sys.argv[:1] == ["-m"])


#: whether this process is the command line; if so, the handlers replaced at its first statement
COMMAND_LINE = _command_line()
_STARTED = _install(_quit) if COMMAND_LINE else {}

import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

Handlers = dict[int, Any]


class Interrupted(BaseException):
    """SIGINT, SIGTERM or SIGHUP during a command.  A BaseException that click does not
    catch (click turns KeyboardInterrupt into an Abort after printing a blank line); the
    writers remove their partial files on any exception, so nothing is left behind."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
        self.name = _NAMES[signum]


def restore(previous: Handlers) -> None:
    """Put back the handlers :func:`_install` replaced."""
    for s, handler in previous.items():
        signal.signal(s, handler)


def quit_while_loading() -> Handlers:
    """Until :func:`restore` is called with what this returns, a stop signal prints its one
    line and ends the process at once: while modules load, nothing has been written yet, and
    an exception raised inside an import would end in a traceback.  On the command line
    the handlers returned are those from before its first statement (:data:`_STARTED`)."""
    previous = _install(_quit)
    previous.update(_STARTED)
    _STARTED.clear()
    return previous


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
