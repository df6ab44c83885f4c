"""The ``marse`` command's first moments: until its own handlers are set
(:func:`marsecli.io.signals.install_signal_handlers`), SIGINT or SIGTERM end it at once in one
line. Nothing is written yet, and an interrupted import would surface anywhere, in any form
(13 to 44 lines of traceback). A library that imports marse keeps its handlers. A process the
command spawns (the live planner, a Dask worker) ignores SIGINT, which a terminal's Ctrl-C sends
it too: the command stops it, and says so in its one line."""

import os
import signal
import sys
import threading
from pathlib import Path

from marsecli.testpoint import pause

__all__ = ["is_the_command", "quiet_start"]


def _runs_marse() -> bool:
    """Whether ``sys.argv`` is the ``marse`` command's (a spawned child is given its parent's)."""
    script = Path(sys.argv[0])
    return script.name == "marse" or script.parts[-2:] == ("marsecli", "__main__.py")


def _spawned() -> bool:
    """Whether this process was spawned by multiprocessing (its own command line says so)."""
    return "--multiprocessing-fork" in sys.orig_argv


def is_the_command() -> bool:
    """Whether this process is the ``marse`` command (its console script or ``python -m
    marsecli``), not a library user or a worker process it started."""
    command = _runs_marse() or sys.orig_argv[1:3] == ["-m", "marsecli"]
    return command and not _spawned()


def _end(signum: int, frame: object) -> None:
    os.write(2, f"error: stopped by {signal.Signals(signum).name}\n".encode())
    os._exit(128 + signum)


def quiet_start() -> None:
    """In the marse command, make SIGINT and SIGTERM end it in one line (an ignored one stays
    ignored); in a process it spawned, ignore SIGINT (module docstring)."""
    if threading.current_thread() is not threading.main_thread():
        return
    if _spawned() and _runs_marse():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    elif is_the_command():
        for signum in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(signum) not in (None, signal.SIG_IGN):
                signal.signal(signum, _end)
        pause("loading")
