"""``marse ik``, ``marse fk`` and ``marse trajectory infinity``: the arm's kinematics
(:mod:`marsecli.stages.kinematics`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    LimitsOption,
    RobotOption,
    SideResultOption,
    app,
    handles_errors,
    trajectory_app,
)
from marsecli.cli.show import echo_result, saved_or_dumped
from marsecli.io import project
from marsecli.io.outputs import claim_outputs
from marsecli.robot.arm import load_arm
from marsecli.stages import kinematics as kin_stage
from marsecli.swivel.store import STD_MAX


@app.command()
@handles_errors
def ik(
    targets: Annotated[
        Path, typer.Argument(help="CSV with t,wx,wy,wz,alpha,beta,gamma[,psi] (s, m, rad).")
    ],
    out: Annotated[Path, typer.Option("--out", help="Joint trajectory t,q1..q7 (.csv, or .h5).")],
    swivel: Annotated[
        str | None,
        typer.Option(
            "--swivel",
            help="Radians, a column name, gp:MODEL.h5, discomfort:MODEL.h5 or jacobian; default: "
            f"the psi column, else the project's GP {project.SWIVEL_GP.path}.",
        ),
    ] = None,
    std_max: Annotated[
        float, typer.Option(help="Flag targets whose GP swivel std exceeds this (rad).")
    ] = STD_MAX,
    on_infeasible: Annotated[
        str,
        typer.Option(
            "--on-infeasible",
            help="A preferred swivel angle outside the limits: 'project' it to the nearest "
            "feasible one, 'refuse' the file, or 'skip' the target. Unreachable targets are "
            "refused, or skipped with 'skip'.",
        ),
    ] = "project",
    swivel_rate: Annotated[
        float | None,
        typer.Option(
            "--swivel-rate",
            help="Smooth the projected swivel angle inside the feasible set: at most this "
            "rate (rad/s); a step it cannot keep is flagged as a discontinuity.",
        ),
    ] = None,
    robot: RobotOption = None,
    limits: LimitsOption = None,
    summary_out: SideResultOption = None,
    as_json: JsonOption = False,
) -> None:
    """Human-like inverse kinematics (3.17)-(3.30): task-space targets to joint angles, each
    swivel angle projected onto the feasible set of its target; status per target."""
    claim_outputs([out, summary_out], inputs=[targets, robot])
    summary = kin_stage.inverse(
        load_arm(robot), targets, out, swivel, limits, std_max, on_infeasible, swivel_rate
    )
    if not saved_or_dumped(summary, summary_out, as_json, indent=None):
        echo_result(summary, False)
    for name, what in (
        ("discontinuity", "jump between feasible swivel bands"),
        ("skipped", "left out"),
    ):
        rows = [row for row in summary.targets if name in row["status"]]
        if rows:
            where = ", ".join(
                str(row.get("line", row.get("sample")))
                + (f" ({row['reason']})" if "reason" in row else "")
                for row in rows[:10]
            )
            typer.echo(f"warning: {len(rows)} targets {what}, first: {where}", err=True)
    if summary.flagged:
        lines = ", ".join(map(str, summary.flagged_lines))
        typer.echo(
            f"warning: {summary.flagged} targets have a GP swivel std above {std_max} rad "
            f"(outside the training data), first lines: {lines}",
            err=True,
        )


@app.command()
@handles_errors
def fk(
    joints: Annotated[Path, typer.Argument(help="Joint trajectory t,q1..q7 (rad), .csv or .h5.")],
    out: Annotated[
        Path, typer.Option("--out", help="Task-space CSV t,wx,wy,wz,alpha,beta,gamma,psi.")
    ],
    robot: RobotOption = None,
    limits: LimitsOption = None,
    as_json: JsonOption = False,
) -> None:
    """Forward kinematics (3.3)-(3.9): joint angles to wrist pose and swivel angle."""
    claim_outputs([out], inputs=[joints, robot])
    echo_result(kin_stage.forward(load_arm(robot), joints, out, limits), as_json)


@trajectory_app.command("infinity")
@handles_errors
def trajectory_infinity(
    out: Annotated[Path, typer.Option("--out", help="Task-space CSV to write.")],
    period: Annotated[
        float, typer.Option(help="Period T_sim in seconds (8 in ch. 2, 16 in ch. 4).")
    ] = 16.0,
    rate: Annotated[float, typer.Option(help="Samples per second.")] = 1000.0,
    as_published: Annotated[
        bool,
        typer.Option("--as-published", help="Use (2.44) unshifted (it leaves the T4.1 workspace)."),
    ] = False,
    swivel: Annotated[
        str | None,
        typer.Option(help="Let a model choose psi: gp:MODEL.h5, discomfort:MODEL.h5 or jacobian."),
    ] = None,
    on_infeasible: Annotated[
        str | None,
        typer.Option(
            "--on-infeasible",
            help="project, refuse or skip a psi outside the limits; default: project a "
            "model's psi, refuse the exercise's own.",
        ),
    ] = None,
    swivel_rate: Annotated[
        float | None,
        typer.Option("--swivel-rate", help="Bound on the projected swivel rate (rad/s)."),
    ] = None,
    robot: RobotOption = None,
    limits: LimitsOption = None,
) -> None:
    """The infinity-shaped exercise (2.44), checked against the joint limits before writing."""
    targets, solution = kin_stage.write_infinity(
        load_arm(robot),
        out,
        period,
        rate,
        as_published,
        limits,
        swivel,
        on_infeasible,
        swivel_rate,
    )
    typer.echo(f"{len(targets.t)} targets over {period:g} s -> {out}")
    moved = int((solution.status[solution.kept] & 1).sum())
    jumps = int((solution.jump != 0).sum())
    if moved or jumps:
        typer.echo(
            f"{moved} swivel angles projected onto the feasible set (largest "
            f"{float(abs(solution.shift[solution.kept]).max()):.4f} rad), {jumps} discontinuities"
        )
