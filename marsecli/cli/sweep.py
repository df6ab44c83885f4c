"""``marse sweep``: a grid of simulated trials as resumable tasks (:mod:`marsecli.stages.sweep`)."""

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
    WorkersOption,
    app,
    echo_result,
    echo_table,
    fail,
    handles_errors,
)
from marsecli.cli.trials import (
    DisturbanceOption,
    MpcOption,
    TrialConfigOption,
    WearerModelOption,
)
from marsecli.control import catalogue
from marsecli.io.outputs import Stopped, commit_outputs
from marsecli.report.tables import sweep_table
from marsecli.results.sweep import SweepResult
from marsecli.robot.arm import load_arm

_ON = {"true": True, "on": True, "yes": True, "1": True}
_OFF = {"false": False, "off": False, "no": False, "0": False}


def on_off(text: str) -> bool:
    """``true``/``false`` (also on/off, yes/no, 1/0) as a bool."""
    word = text.strip().lower()
    if word not in _ON | _OFF:
        raise ValueError(f"true or false, not {text!r}")
    return (_ON | _OFF)[word]


#: The controllers a sweep runs when given none (the catalogue's).
_CONTROLLERS = ",".join(catalogue.defaults("sweep"))


@app.command()
@handles_errors
def sweep(
    out: Annotated[
        Path, typer.Option("--out", help="The sweep's HDF5 table (resumed if it exists).")
    ] = Path("reports/sweep/sweep.h5"),
    controllers: ControllersOption = _CONTROLLERS,
    trajectories: ExercisesOption = "elbow-flexion,pick-and-place",
    subjects: Annotated[
        str,
        typer.Option(help="Wearers: none, subject-1..3, subject-ch45, random (one per seed)."),
    ] = "random",
    seeds: Annotated[
        str, typer.Option(help="Seeds: 0,1,5 or ranges 0-199 (at most 100000 tasks in a grid).")
    ] = "0-3",
    config: TrialConfigOption = None,
    mpc: MpcOption = None,
    disturbance: DisturbanceOption = None,
    wearer_model: WearerModelOption = None,
    duration: DurationOption = None,
    supervisor: Annotated[
        str,
        typer.Option(
            "--supervisor",
            parser=on_off,
            metavar="true|false",
            help="Run every controller inside the safety supervisor (the config's \\[safety]); "
            "false studies a law alone.",
        ),
    ] = "true",
    scheduler: SchedulerOption = "local",
    workers: WorkersOption = 2,
    restart: Annotated[
        bool,
        typer.Option(
            "--restart",
            help="Start over when the finished tasks were run with another config or grid "
            "(the table is replaced once the new one is complete).",
        ),
    ] = False,
    retry_failed: Annotated[
        bool, typer.Option("--retry-failed", help="Run the failed tasks again.")
    ] = False,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """A grid of simulated trials (controller x exercise x wearer x seed) as independent tasks,
    supervised unless --supervisor false; each finished task is journalled beside the table, so
    a sweep stopped in any way resumes when run again (finished tasks are not run again); the
    table is built at the end, and each controller's worst wearer is replayed beside it."""
    from marsecli.io.sweeptable import journal_path
    from marsecli.stages.sweep import run_sweep
    from marsecli.stages.sweep_grid import parse_seeds

    def progress(row: dict) -> None:
        if not as_json:
            outcome = row["error"] or f"mean RMS {row['mean_rms_rad'] * 1e4:.1f}e-4 rad"
            typer.echo(f"  {row['task']}: {outcome} ({row['elapsed_s']:.1f} s)")

    try:
        result = run_sweep(
            load_arm(robot),
            out,
            controllers=[c for c in controllers.split(",") if c],
            trajectories=[t for t in trajectories.split(",") if t],
            subjects=[s for s in subjects.split(",") if s],
            seeds=parse_seeds(seeds),
            config=config,
            mpc=mpc,
            disturbance=disturbance,
            wearer_model=wearer_model,
            duration=duration,
            supervised=supervisor,
            robot=robot,
            scheduler=scheduler,
            workers=workers,
            restart=restart,
            retry_failed=retry_failed,
            progress=progress,
        )
    except (KeyboardInterrupt, Stopped):
        if not as_json:
            typer.echo(
                f"sweep interrupted: the finished tasks are kept in {journal_path(out)}; run "
                "the same command again to resume"
            )
        raise
    if as_json:
        echo_result(result, True)
        _failed(result)
        return
    if result.torn_rows_dropped:
        typer.echo(
            f"warning: {journal_path(out)}: dropped its last row, cut short by a killed run; "
            "that task ran again",
            err=True,
        )
    merged = "; ".join(
        f"{k} {v if isinstance(v, str) else ', '.join(v)}" for k, v in result.merged.items()
    )
    typer.echo(
        f"sweep (simulated): {result.tasks} tasks in {out} ({result.ran} run now, "
        f"{result.skipped} already there)"
        + (f"; duplicate grid entries run once: {merged}" if merged else "")
    )
    echo_table(sweep_table(result, out.name))
    for controller, entry in result.controllers.items():
        if entry["worst"] is not None:
            worst = entry["worst"]
            typer.echo(
                f"  worst {controller}: {worst['subject']} seed {worst['seed']}, mean RMS "
                f"{worst['mean_rms_rad'] * 1e4:.1f}e-4 rad; replay: {worst['command']}"
            )
    for failure in result.failures:
        typer.echo(f"  failed: {failure['task']}: {failure['error']}")
    if result.plot:
        typer.echo(f"  box plot: {result.plot}")
    pace = result.throughput
    if pace.trials_per_minute is not None:
        typer.echo(
            f"  throughput: {pace.trials_per_minute:.1f} trials/min ({pace.tasks_run} in "
            f"{pace.wall_s:.0f} s, scheduler {pace.scheduler})"
        )
    _failed(result)


def _failed(result: SweepResult) -> None:
    """End a sweep with failed tasks in one ``error: …`` line that gives the command running
    them again, and exit status 1, its table and the rest of its outputs committed first."""
    if result.failures:
        commit_outputs()
        fail(
            f"{len(result.failures)} of {result.tasks} tasks failed (listed in the table); "
            f"once mended, run them again: {result.retry}"
        )
