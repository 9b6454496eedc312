"""Running a command with a pseudo-terminal as its stdout and stderr."""

from __future__ import annotations

import os
import pty
import select
import sys


def run_on_a_terminal(args: list[str], timeout: float = 60.0) -> tuple[int, bytes]:
    """Exit code and everything written by ``python args...`` on a pseudo-terminal."""
    pid, fd = pty.fork()
    if pid == 0:  # the child: stdout and stderr on the pseudo-terminal
        os.execv(sys.executable, [sys.executable, *args])
    seen = b""
    while select.select([fd], [], [], timeout)[0]:
        try:
            data = os.read(fd, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        seen += data
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status), seen
