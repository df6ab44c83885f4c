"""``marse train-disturbance``: the GP disturbance model of chapter 4
(:mod:`marsecli.stages.disturbance`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    RobotOption,
    SeedOption,
    app,
    echo_result,
    handles_errors,
)
from marsecli.io.contracts import DISTURBANCE, TRIAL
from marsecli.io.outputs import claim_outputs
from marsecli.robot.arm import load_arm


@app.command("train-disturbance")
@handles_errors
def train_disturbance(
    trials: Annotated[
        list[Path], typer.Argument(help=f"Trials of an MPC controller ({TRIAL.schema}).")
    ],
    out: Annotated[Path, typer.Option("--out", help=f"Disturbance model ({DISTURBANCE.schema}).")],
    points: Annotated[int, typer.Option(help="Inducing points m per GP (thesis: 30).")] = 30,
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """GP disturbance model (4.27)-(4.33) from one or more trials, for lbmpc-ism."""
    from marsecli.stages.disturbance import train as run

    claim_outputs([out], inputs=[*trials, robot])
    echo_result(run(load_arm(robot), trials, out, points=points, seed=seed), as_json)
