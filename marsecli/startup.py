"""The ``marse`` command's first moments: until its own handlers are set
(:func:`marsecli.io.signals.install_signal_handlers`), SIGINT or SIGTERM end it at once in one
line. Nothing is written yet, and an interrupted import would surface anywhere, in any form
(13 to 44 lines of traceback). A library that imports marse keeps its handlers."""

import os
import signal
import sys
import threading
from pathlib import Path

from marsecli.testpoint import pause

__all__ = ["is_the_command", "quiet_start"]


def is_the_command() -> bool:
    """Whether this process is the ``marse`` command (its console script or ``python -m
    marsecli``), not a library user or a worker process it started."""
    command = Path(sys.argv[0]).name == "marse" or sys.orig_argv[1:3] == ["-m", "marsecli"]
    started = sys.modules.get("multiprocessing")  # a child has it loaded (importing it takes long)
    return command and (started is None or started.parent_process() is None)


def _end(signum: int, frame: object) -> None:
    os.write(2, f"error: stopped by {signal.Signals(signum).name}\n".encode())
    os._exit(128 + signum)


def quiet_start() -> None:
    """In the marse command, make SIGINT and SIGTERM end it in one line (an ignored one stays
    ignored)."""
    if is_the_command() and threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(signum) not in (None, signal.SIG_IGN):
                signal.signal(signum, _end)
        pause("loading")
