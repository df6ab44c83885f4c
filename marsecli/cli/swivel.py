"""``marse train-gp``, ``marse tune-discomfort``, ``marse eval-hik`` and ``marse eval-swivel``:
the swivel-angle models of chapter 3 (:mod:`marsecli.stages.swivel`,
:mod:`marsecli.stages.swivel_loso`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    ResultOption,
    RobotOption,
    SeedOption,
    app,
    echo_result,
    echo_table,
    handles_errors,
)
from marsecli.cli.show import saved_or_dumped, yes_no
from marsecli.io import project
from marsecli.io.contracts import DISCOMFORT, KINECT, SWIVEL_GP
from marsecli.io.outputs import claim_outputs
from marsecli.report.tables import projected_table, query_time_table, swivel_table, training_table
from marsecli.robot.arm import load_arm

PointsOption = Annotated[int, typer.Option(help="Training points p of the GP (T3.2: 20).")]
# The elite search of the GP and of the discomfort weights (T3.2): random initial models, the
# best of them refined by gradient steps.
InitialOption = Annotated[int, typer.Option(help="Random initial models (GPs or weight sets).")]
EliteOption = Annotated[int, typer.Option(help="Best initial models refined.")]
IterationsOption = Annotated[int, typer.Option(help="Gradient iterations per elite model.")]


def _swivel_stages():
    """The swivel stages, imported on first use (they load torch)."""
    from marsecli.stages import swivel

    return swivel


@app.command("train-gp")
@handles_errors
def train_gp(
    data: Annotated[
        Path, typer.Argument(help=f"Ingested Kinect set ({KINECT.schema}) with splits.")
    ],
    out: Annotated[Path, typer.Option("--out", help=f"GP model to write ({SWIVEL_GP.schema}).")],
    points: PointsOption = 20,
    initial: InitialOption = 100,
    elite: EliteOption = 4,
    iterations: IterationsOption = 500,
    seed: SeedOption = 0,
    as_json: JsonOption = False,
) -> None:
    """Train the GP swivel model (3.47)-(3.54): multi-start, elite, LML gradient ascent (T3.2)."""
    claim_outputs([out], inputs=[data])
    result = _swivel_stages().train_gp(
        data, out, seed=seed, points=points, initial=initial, elite=elite, iterations=iterations
    )
    echo_result(result, as_json)


@app.command("tune-discomfort")
@handles_errors
def tune_discomfort(
    data: Annotated[
        Path, typer.Argument(help=f"Ingested Kinect set ({KINECT.schema}) with splits.")
    ],
    out: Annotated[Path, typer.Option("--out", help=f"Weights to write ({DISCOMFORT.schema}).")],
    points: Annotated[int, typer.Option(help="Training targets used (T3.2: 300).")] = 300,
    initial: InitialOption = 100,
    elite: EliteOption = 4,
    iterations: IterationsOption = 500,
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Fit the discomfort-index weights E1, E2, E3, psi_n (3.42)-(3.45) to measured swivel."""
    claim_outputs([out], inputs=[data, robot])
    result = _swivel_stages().tune_discomfort_weights(
        data,
        out,
        load_arm(robot),
        seed=seed,
        points=points,
        initial=initial,
        elite=elite,
        iterations=iterations,
    )
    echo_result(result, as_json)


@app.command("eval-hik")
@handles_errors
def eval_hik(
    motions: Annotated[
        list[Path], typer.Argument(help=f"Ingested test motions ({KINECT.schema}).")
    ],
    gp: Annotated[
        Path | None, typer.Option(help=f"GP model; default the project's {project.SWIVEL_GP.path}.")
    ] = None,
    discomfort: Annotated[
        Path | None,
        typer.Option(help=f"Discomfort weights; default the project's {project.DISCOMFORT.path}."),
    ] = None,
    out: ResultOption = None,
    robot: RobotOption = None,
    limits: Annotated[
        str, typer.Option("--limits", help="Joint limits of the feasible swivel sets.")
    ] = "workspace",
    as_json: JsonOption = False,
) -> None:
    """T3.6 and T3.3: RMS swivel error per motion, time per query: GP, discomfort, Jacobian;
    T3.6 again with each estimate projected onto its target's feasible swivel set."""
    gp, discomfort = (
        gp or project.find_default(project.SWIVEL_GP),
        discomfort or project.find_default(project.DISCOMFORT),
    )
    claim_outputs([out], inputs=[*motions, gp, discomfort, robot])
    result = _swivel_stages().evaluate_hik(motions, gp, discomfort, load_arm(robot), limits)
    if saved_or_dumped(result, out, as_json):
        return
    if result.synthetic_data:
        typer.echo(f"synthetic recordings, {result.samples} test frames")
    for table in (training_table(result), query_time_table(result), swivel_table(result)):
        echo_table(table)
    holds = yes_no(result.ranking_holds)
    typer.echo(f"ranking GP < discomfort < Jacobian on every motion: {holds}")
    if result.projected:
        echo_table(projected_table(result))
        typer.echo(
            "ranking GP < discomfort < Jacobian with projection on every motion: "
            f"{yes_no(result.ranking_holds_projected)}"
        )


@app.command("eval-swivel")
@handles_errors
def eval_swivel(
    sets: Annotated[
        list[Path],
        typer.Argument(help=f"Ingested Kinect sets ({KINECT.schema}), one per subject (its stem)."),
    ],
    out: ResultOption = None,
    dataset: Annotated[
        str | None, typer.Option(help="Name of the data set(s), said in the table and report.")
    ] = None,
    points: PointsOption = 20,
    discomfort_points: Annotated[
        int, typer.Option(help="Training targets of the discomfort weights (T3.2: 300).")
    ] = 300,
    initial: InitialOption = 100,
    elite: EliteOption = 4,
    iterations: IterationsOption = 500,
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """T3.6 leave-one-subject-out: for each subject, the GP and the discomfort weights trained
    on the other subjects, the three methods scored on the held-out one; per subject, overall."""
    claim_outputs([out], inputs=[*sets, robot])
    from marsecli.report.swivel_real import loso_table
    from marsecli.stages.swivel_loso import evaluate_loso

    result = evaluate_loso(
        sets,
        load_arm(robot),
        dataset=dataset,
        seed=seed,
        gp_points=points,
        discomfort_points=discomfort_points,
        initial=initial,
        elite=elite,
        iterations=iterations,
    )
    if saved_or_dumped(result, out, as_json):
        return
    echo_table(loso_table(result))
    typer.echo(
        "ranking GP < discomfort < Jacobian on every held-out subject: "
        f"{yes_no(result.ranking_holds)}"
    )
