"""The ``marse`` command line: a thin typer layer over :mod:`marsecli.stages`.

The application and its shared options are in :mod:`marsecli.cli.app`; each module below
registers the commands of one stage group when imported (the order is that of ``marse --help``).
Each command parses its options, calls one stage function and prints a short result (or JSON
with ``--json``). Known bad input ends in one ``error: …`` line on stderr and exit status 1.
"""

import sys

# The order of registration is the order of `marse --help`.
# isort: off
from marsecli.cli import inspect as _inspect  # noqa: F401
from marsecli.cli import kinect as _kinect  # noqa: F401
from marsecli.cli import myo as _myo  # noqa: F401
from marsecli.cli import kinematics as _kinematics  # noqa: F401
from marsecli.cli import model as _model  # noqa: F401
from marsecli.cli import swivel as _swivel  # noqa: F401
from marsecli.cli import bench as _bench  # noqa: F401
from marsecli.cli import mpc as _mpc  # noqa: F401
from marsecli.cli import trials as _trials  # noqa: F401
from marsecli.cli import faults as _faults  # noqa: F401
from marsecli.cli import disturbance as _disturbance  # noqa: F401
from marsecli.cli import emg as _emg  # noqa: F401
from marsecli.cli import evaluate as _evaluate  # noqa: F401
from marsecli.cli import sweep as _sweep  # noqa: F401
from marsecli.cli import report as _report  # noqa: F401
from marsecli.cli import view as _view  # noqa: F401
from marsecli.cli import live as _live  # noqa: F401

# isort: on
from marsecli.cli.app import app, run
from marsecli.io.outputs import install_signal_handlers

__all__ = ["app", "main"]


def main() -> None:
    """Console entry point."""
    install_signal_handlers()
    sys.exit(run())
