"""``marse trajectory excitation`` and ``marse identify``: an excitation for identifying the
wearer, and the wearer identified from its trials (:mod:`marsecli.stages.excitation`,
:mod:`marsecli.stages.identify`)."""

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
    trajectory_app,
)
from marsecli.io.outputs import claim_outputs
from marsecli.robot.arm import load_arm


@trajectory_app.command("excitation")
@handles_errors
def trajectory_excitation(
    out: Annotated[Path, typer.Option("--out", help="Task-space CSV to write.")],
    period: Annotated[float, typer.Option(help="Period of the Fourier series, s.")] = 10.0,
    periods: Annotated[int, typer.Option(help="Periods written.")] = 2,
    harmonics: Annotated[int, typer.Option(help="Harmonics per joint.")] = 5,
    rate: Annotated[float, typer.Option(help="Samples per second.")] = 100.0,
    limits: Annotated[
        str, typer.Option("--limits", help="Joint limits to stay in: exercise or workspace.")
    ] = "exercise",
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """A periodic excitation for `marse identify`: a Fourier series per joint inside the joint,
    velocity and torque limits, chosen for a well-conditioned regressor of the wearer."""
    from marsecli.stages.excitation import write_excitation

    claim_outputs([out], inputs=[robot])
    result = write_excitation(
        load_arm(robot),
        out,
        period=period,
        periods=periods,
        harmonics=harmonics,
        rate=rate,
        limits=limits,
        seed=seed,
    )
    echo_result(result, as_json)


@app.command()
@handles_errors
def identify(
    trials: Annotated[
        list[Path],
        typer.Argument(help="Trial artifacts of one wearer; with two or more the last validates."),
    ],
    out: Annotated[Path, typer.Option("--out", help="Wearer TOML to write (for --wearer-model).")],
    summary: Annotated[
        Path | None,
        typer.Option(help="JSON of the fit, identified against true values (marse report)."),
    ] = None,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """The wearer's segment masses, centres of mass and inertias by least squares on the
    joint-torque regressor, each segment physically consistent (an LMI); the fit's quality."""
    from marsecli.stages.identify import identify as run

    claim_outputs([out, summary], inputs=[*trials, robot])
    result = run(load_arm(robot), trials, out, summary)
    if as_json:
        echo_result(result, True)
        return
    typer.echo(
        f"{result.rows} rows, rank {result.rank} of 30, condition number "
        f"{result.condition_number:.2f} -> {out}"
    )
    if result.validation_share is not None:
        typer.echo(f"validation: torque error {100 * result.validation_share:.2f} % of its RMS")
    for name in result.unidentified:
        typer.echo(f"unidentified: {name}")
    for name in result.weakly_identified:
        typer.echo(f"weakly identified: {name}")
