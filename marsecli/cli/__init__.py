"""The ``marse`` command line: a thin typer layer over :mod:`marsecli.stages`.

The application and its shared options are in :mod:`marsecli.cli.app`; each module below
registers the commands of one stage group when imported (the order is that of ``marse --help``).
Each command parses its options, calls one stage function and prints a short result (or JSON
with ``--json``). Known bad input ends in one ``error: …`` line on stderr and exit status 1, a
malformed command line in its usage and one such line, exit status 2.
"""

import contextlib
import os
import signal
import sys

# The order of registration is the order of `marse --help`.
# isort: off
from marsecli.cli import inspect as _inspect  # noqa: F401
from marsecli.cli import kinect as _kinect  # noqa: F401
from marsecli.cli import myo as _myo  # noqa: F401
from marsecli.cli import synth as _synth  # noqa: F401
from marsecli.cli import kinematics as _kinematics  # noqa: F401
from marsecli.cli import model as _model  # noqa: F401
from marsecli.cli import swivel as _swivel  # noqa: F401
from marsecli.cli import bench as _bench  # noqa: F401
from marsecli.cli import mpc as _mpc  # noqa: F401
from marsecli.cli import trials as _trials  # noqa: F401
from marsecli.cli import identify as _identify  # noqa: F401
from marsecli.cli import faults as _faults  # noqa: F401
from marsecli.cli import disturbance as _disturbance  # noqa: F401
from marsecli.cli import emg as _emg  # noqa: F401
from marsecli.cli import evaluate as _evaluate  # noqa: F401
from marsecli.cli import sweep as _sweep  # noqa: F401
from marsecli.cli import report as _report  # noqa: F401
from marsecli.cli import view as _view  # noqa: F401
from marsecli.cli import plot as _plot  # noqa: F401
from marsecli.cli import live as _live  # noqa: F401

# isort: on
from marsecli.cli.app import app, run, signal_behind, stopped_line
from marsecli.io.signals import SIGNALS, Stopped, install_signal_handlers, last_signal
from marsecli.testpoint import pause

__all__ = ["app", "main"]


def main() -> None:
    """Console entry point. A signal once the command has ended is noted, not raised, and
    still gives one line (rather than a traceback, or a silent death in Python's exit)."""
    install_signal_handlers()
    late: list[int] = []
    try:
        code = run()
    except (KeyboardInterrupt, Stopped) as exc:  # outside the command's own handling
        code = stopped_line(signal_behind(exc) or signal.SIGINT)
    finally:
        for signum in SIGNALS:
            signal.signal(signum, lambda signum, frame: late.append(signum))
    pause("finished")
    for signum in SIGNALS:  # Python's exit sets the default handlers back: none can kill it
        signal.signal(signum, signal.SIG_IGN)
    if late and code == 0:
        code = stopped_line(late[0], "the command had finished: its outputs are complete")
    if late or last_signal() is not None:
        _exit_now(code)
    sys.exit(code)


def _exit_now(code: int) -> None:
    """Exit with ``code`` at once, the output flushed: once a KeyboardInterrupt has passed through
    code an extension ran with PyRun_String (a lazy import cut short), even one caught, Python's
    own exit kills the process by SIGINT (status -2) after the command's one line. The command's
    work is done and unwound by now."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)
