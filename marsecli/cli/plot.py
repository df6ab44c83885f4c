"""``marse plot``: one figure of one trial or live log (:mod:`marsecli.stages.plot`)."""

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import JsonOption, RobotOption, app, echo_result, handles_errors
from marsecli.io.contracts import LIVE, TRIAL
from marsecli.io.outputs import claim_outputs
from marsecli.report.trial_plots import PLOTS
from marsecli.robot.arm import load_arm

What = StrEnum("What", {name: name for name in PLOTS})


@app.command()
@handles_errors
def plot(
    trial: Annotated[
        Path,
        typer.Argument(help=f"A trial ({TRIAL.schema}) or a live session's log ({LIVE.schema})."),
    ],
    out: Annotated[Path, typer.Option("--out", help="The PNG to write.")],
    what: Annotated[
        What,
        typer.Option(
            help="joints: each joint against its reference; torque: the commanded (and "
            "delivered) torque within its limits; spectrum: its power spectrum and share above "
            "50 Hz; swivel: the arm's swivel angle; supervisor: the safety supervisor's mode, "
            "events and how it shaped the command."
        ),
    ] = What.joints,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Draw one figure of a simulated trial or a live session's log as a PNG (the report's
    own figures, for one run)."""
    from marsecli.stages.plot import plot as run

    claim_outputs([out], inputs=[trial, robot])
    echo_result(run(load_arm(robot), trial, str(what), out), as_json)
