"""The command line run in this process: the same parsing, errors and exit codes as
``python -m marsecli`` without an interpreter's start-up per call (start-up itself and signals
need a subprocess: :func:`tests.cli.test_cli.marse`)."""

import subprocess


def marse(*args) -> subprocess.CompletedProcess:
    """Run ``marse ARGS…`` in this process; its exit code, stdout and stderr."""
    from typer.testing import CliRunner

    from marsecli.cli import app

    result = CliRunner().invoke(app, [str(a) for a in args])
    return subprocess.CompletedProcess(args, result.exit_code, result.stdout, result.stderr)
