"""Named points where a test can stop a command to signal it there, deterministically.

When ``$MARSE_TEST_PAUSE`` names a point, the process stops itself (SIGSTOP) each time it
reaches it; the test waits for the stop (``os.waitpid(pid, os.WUNTRACED)``), sends its signal
and continues the process (SIGCONT), so the signal lands exactly there. Unset, nothing happens.

The points: ``loading`` (the command line's modules are being imported), ``parsing`` (typer
is reading the command line, outside any command's error handling), ``sweep-row`` (a
sweep's row is in its journal; on a Dask cluster too), ``commit`` (an output's renames are about
to be done, signals held), ``committed`` (they are done) and ``finished`` (the command has ended,
its exit status known).
"""

import os
import signal

__all__ = ["VARIABLE", "pause"]

VARIABLE = "MARSE_TEST_PAUSE"


def pause(point: str) -> None:
    """Stop this process at ``point`` if ``$MARSE_TEST_PAUSE`` names it."""
    if os.environ.get(VARIABLE) == point:
        os.kill(os.getpid(), signal.SIGSTOP)
