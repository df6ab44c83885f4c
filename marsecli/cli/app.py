"""The ``marse`` application, its sub-command groups, shared options and error handling.

Command modules (:mod:`marsecli.cli.kinect`, :mod:`marsecli.cli.myo`, …) register their commands
on these objects. Known bad input (:class:`~marsecli.errors.MarseError`, unreadable files) ends
in one ``error: …`` line on stderr and exit status 1, never a traceback; a malformed command
line is a usage error, exit status 2 (:func:`usage_error`).
"""

import functools
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
from typer.exceptions import TyperException

from marsecli import __version__
from marsecli.cli.remedies import error_message
from marsecli.cli.show import echo_result, echo_table
from marsecli.errors import MarseError
from marsecli.io.outputs import command_scope
from marsecli.io.signals import Stopped, last_signal
from marsecli.io.textout import one_line
from marsecli.settings import MAX_SEED
from marsecli.tasks import SCHEDULER_HELP
from marsecli.testpoint import pause

__all__ = [
    "JsonOption",
    "LimitsOption",
    "ResultOption",
    "RobotOption",
    "SeedOption",
    "SideResultOption",
    "SubjectOption",
    "app",
    "echo_result",
    "echo_table",
    "fail",
    "handles_errors",
    "ingest_app",
    "model_app",
    "number_pair",
    "run",
    "signal_behind",
    "stopped_line",
    "synth_app",
    "trajectory_app",
    "usage_error",
]

app = typer.Typer(
    name="marse",
    help="Learning-based upper-limb rehabilitation: kinematics, models, controllers, trials.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
model_app = typer.Typer(help="The robot model: show it, check it, export it.", no_args_is_help=True)
trajectory_app = typer.Typer(
    help="Write reference exercises as task-space CSV.", no_args_is_help=True
)
synth_app = typer.Typer(
    help="Write synthetic recordings in the real file layouts.", no_args_is_help=True
)
ingest_app = typer.Typer(help="Read recordings into HDF5 training sets.", no_args_is_help=True)
app.add_typer(model_app, name="model")
app.add_typer(trajectory_app, name="trajectory")
app.add_typer(synth_app, name="synth")
app.add_typer(ingest_app, name="ingest")

RobotOption = Annotated[
    Path | None,
    typer.Option(
        "--robot", help="TOML file describing another arm (layout: `marse model show --toml`)."
    ),
]
LimitsOption = Annotated[
    str | None,
    typer.Option(
        "--limits", help="Joint limits to enforce: 'workspace' (T4.1, default) or 'exercise'."
    ),
]
JsonOption = Annotated[bool, typer.Option("--json", help="Print the result as JSON.")]
ResultOption = Annotated[
    Path | None,
    typer.Option("--out", help="Also write the result as JSON here (atomically).", dir_okay=False),
]
SideResultOption = Annotated[
    Path | None,
    typer.Option(
        "--result", help="Also write the result as JSON here (atomically).", dir_okay=False
    ),
]


def fail(message: str) -> None:
    """Print ``error: message`` on stderr, on one line (:func:`one_line`), and exit with
    status 1."""
    typer.echo(f"error: {one_line(message)}", err=True)
    raise typer.Exit(1)


def handles_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Run ``command`` as one command of the output layer (its inputs are never its outputs);
    turn known bad input into ``error: …`` and exit 1, and a signal into one line and exit
    130 (SIGINT) or 143 (SIGTERM), leaving any output being written as it was."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            with command_scope():
                return command(*args, **kwargs)
        except MarseError as exc:
            fail(error_message(exc))
        except BrokenPipeError:
            raise typer.Exit(141) from None  # the reader of our output went away (| head)
        except OSError as exc:
            where = exc.filename or "a file"
            fail(f"{where}: {exc.strerror or exc}")
        except typer.Exit:
            raise
        except BaseException as exc:
            signum = signal_behind(exc)
            if signum is None:
                raise
            raise typer.Exit(stopped_line(signum, STOPPED_NOTE)) from None

    return wrapper


#: What a signal leaves: an output is replaced only when complete (docs/files.md).
STOPPED_NOTE = "any output not yet complete was left as it was"


_said: list[int] = []  # the signals stopped_line has told of


def stopped_line(signum: int, note: str = "") -> int:
    """Print the one line of a command stopped by signal ``signum`` and give its exit status,
    128 + ``signum`` (130 for SIGINT, 143 for SIGTERM)."""
    name = signal.Signals(signum).name
    typer.echo(f"error: stopped by {name}" + (f"; {note}" if note else ""), err=True)
    _said.append(signum)
    return 128 + signum


def signal_behind(exc: BaseException | None) -> int | None:
    """The signal that ``exc`` stands for: SIGINT for a KeyboardInterrupt, a
    :class:`~marsecli.io.outputs.Stopped`'s own, also as the cause or context of another
    exception (Numba's dispatcher reports a signal in a compiled call as a SystemError); and
    once a signal has been received, any exception: an extension module whose initialisation
    it interrupted raises ImportError('initialization failed') with no trace of it."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return signal.SIGINT
        if isinstance(exc, Stopped):
            return exc.signum
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return last_signal()


def run(args: list[str] | None = None) -> int:
    """Run the command line and give its exit status; a usage error (an unknown option or
    command, a missing argument, a value of the wrong type, choice or range) prints the
    command's usage and one ``error: …`` line, exit 2 (:func:`usage_error`)."""
    said = len(_said)
    try:
        code = app(args, standalone_mode=False, prog_name="marse")
        if code == 130 and len(_said) == said:  # typer's silent exit for Ctrl-C as it parses
            return stopped_line(signal.SIGINT)
    except TyperException as exc:
        return usage_error(exc, sys.argv[1:] if args is None else args)
    except typer.Abort:
        return stopped_line(signal.SIGINT)
    except SystemExit:
        raise
    except BaseException as exc:  # a signal outside the command
        signum = signal_behind(exc)
        if signum is None:
            raise
        return stopped_line(signum)
    return int(code or 0)


def usage_error(exc: TyperException, args: list[str]) -> int:
    """Tell of an error the parser raised on the command line ``args`` and give its exit
    status: click's usage errors (exit status 2) print the usage line(s) of the command they
    are in, then one ``error: …`` line naming its ``--help``; a command group given no command
    has printed its help, and ends there. Any other (exit status 1) is one ``error: …`` line."""
    status = getattr(exc, "exit_code", 1)
    message = one_line(exc.format_message())
    if not message.strip():  # NoArgsIsHelpError: the help it formats is printed already
        return status
    ctx = getattr(exc, "ctx", None) or _context_of(args)
    if status == 2:
        typer.echo(ctx.get_usage(), err=True)
    typer.echo(f"error: {message} (see {ctx.command_path} --help)", err=True)
    return status


def _context_of(args: list[str]) -> typer.Context:
    """The context of the (sub-)command that the leading words of ``args`` name, for an error
    the parser raised without one (an option missing its value)."""
    command = typer.main.get_command(app)
    ctx = typer.Context(command, info_name="marse")
    for word in args:
        commands = getattr(command, "commands", None)
        if commands is None or (word not in commands and not word.startswith("-")):
            break
        if word in commands:
            command = commands[word]
            ctx = typer.Context(command, info_name=word, parent=ctx)
    return ctx


def _version(value: bool) -> None:
    if value:
        typer.echo(f"marse {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """marse — from recordings of a healthy arm to simulated therapy trials on the ETS-MARSE."""
    pause("parsing")


SeedOption = Annotated[
    int, typer.Option(min=0, max=MAX_SEED, help="Random seed (recorded in every output).")
]
SchedulerOption = Annotated[str, typer.Option(help=f"Where the tasks run: {SCHEDULER_HELP}")]
ControllersOption = Annotated[str, typer.Option(help="Controllers, comma-separated.")]
ExercisesOption = Annotated[str, typer.Option(help="Exercises, comma-separated.")]
WorkersOption = Annotated[int, typer.Option(help="Workers of an embedded Dask cluster.")]
DurationOption = Annotated[
    float | None, typer.Option(help="Keep only the exercise's first seconds (short trials).")
]
SubjectOption = Annotated[
    str,
    typer.Option(help="subject-1, subject-2, subject-3 (T3.4), subject-ch45 (ch. 4-5) or random."),
]


def number_pair(text: str, name: str) -> tuple[float, float]:
    """Two comma-separated numbers of option ``name``."""
    try:
        a, b = (float(x) for x in text.split(","))
    except ValueError:
        fail(f"{name} takes two numbers separated by a comma, e.g. 333,300 or 0.7,0.15")
    return a, b
