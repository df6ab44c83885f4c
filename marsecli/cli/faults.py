"""``marse faults``: a fault campaign (:mod:`marsecli.stages.faults`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    ControllersOption,
    DurationOption,
    ExercisesOption,
    JsonOption,
    RobotOption,
    SchedulerOption,
    SeedOption,
    WorkersOption,
    app,
    echo_result,
    handles_errors,
)
from marsecli.cli.trials import DisturbanceOption, MpcOption, WearerModelOption
from marsecli.control import catalogue
from marsecli.io.outputs import claim_outputs
from marsecli.report.faults import checks_sentence
from marsecli.robot.arm import load_arm

#: The controllers a campaign runs when given none (the catalogue's).
_CONTROLLERS = ",".join(catalogue.defaults("faults"))


@app.command()
@handles_errors
def faults(
    scenarios: Annotated[
        list[str] | None,
        typer.Argument(
            help="Fault schedules, each kind:joint:start:duration:size[,...]; default: one of "
            "every kind (marsecli.stages.faults.DEFAULT_SCENARIOS)."
        ),
    ] = None,
    out: Annotated[
        Path, typer.Option("--out", help="Folder for the campaign's trials and campaign.json.")
    ] = Path("reports/faults"),
    controllers: ControllersOption = _CONTROLLERS,
    trajectories: ExercisesOption = "elbow-flexion,pick-and-place",
    subject: Annotated[
        str | None,
        typer.Option(help="Wearer (subject-1..3, subject-ch45, random); none if absent."),
    ] = None,
    config: Annotated[Path | None, typer.Option(help="TOML config for every cell.")] = None,
    mpc: MpcOption = None,
    disturbance: DisturbanceOption = None,
    wearer_model: WearerModelOption = None,
    duration: DurationOption = None,
    scheduler: SchedulerOption = "none",
    workers: WorkersOption = 2,
    seed: SeedOption = 0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """A fault campaign: every scenario x controller x exercise, with the supervisor and without
    (simulated); limit violations, protective stops and events per cell, and the checks that no
    violation gets through the supervisor, written to OUT/campaign.json."""
    from marsecli.stages.faults import DEFAULT_SCENARIOS, campaign

    exercises = [Path(t) for t in trajectories.split(",") if t]
    given = [config, mpc, disturbance, wearer_model, robot]
    claim_outputs(folders=[out], inputs=[*given, *exercises])
    result = campaign(
        load_arm(robot),
        out,
        scenarios=scenarios or DEFAULT_SCENARIOS,
        controllers=[c for c in controllers.split(",") if c],
        trajectories=[t for t in trajectories.split(",") if t],
        subject=subject,
        config=config,
        mpc=mpc,
        disturbance=disturbance,
        wearer_model=wearer_model,
        seed=seed,
        duration=duration,
        scheduler=scheduler,
        workers=workers,
    )
    if as_json:
        echo_result(result.to_json(), True)
        return
    typer.echo(
        f"fault campaign (simulated, subject {result.subject}): scenario | controller | "
        "exercise | supervisor | violation steps pos/vel/torque (beyond baseline) | protective "
        "stop (under 1 deg/s after) | fault answered | RMS x baseline"
    )
    for cell in result.cells:
        v = cell.violations
        stop, still = cell.protective_stop_s, cell.still_after_s
        stopped = "-" if stop is None else f"{stop:.3f} s"
        if stop is not None:
            stopped += " (never)" if still is None else f" ({still:.3f} s)"
        typer.echo(
            f"  {cell.scenario} | {cell.controller} | {cell.trajectory} | "
            f"{'on' if cell.supervisor else 'off'} | {v.position_steps}/"
            f"{v.velocity_steps}/{v.torque_steps} ({cell.beyond_baseline_steps}) | "
            f"{stopped} | {cell.answered or '-'} | {cell.rms_ratio:.2f}"
        )
    typer.echo(checks_sentence(result.checks))
    typer.echo(
        f"campaign checks: {'passed' if result.checks.passed else 'FAILED'} -> "
        f"{out / 'campaign.json'}"
    )
