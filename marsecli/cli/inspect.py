"""``marse inspect``: what a recording is, what ingest would make of it, and how to run it."""

import json
from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import JsonOption, RobotOption, app, handles_errors
from marsecli.cli.kinect import (
    BodyOption,
    LayoutFileOption,
    RateOption,
    ThresholdOption,
    TimeUnitOption,
    read_options,
)
from marsecli.errors import InputError
from marsecli.robot.arm import load_arm


@app.command()
@handles_errors
def inspect(
    paths: Annotated[
        list[Path], typer.Argument(help="Recordings: Kinect CSV files, Myo files or folders.")
    ],
    arm: Annotated[str, typer.Option(help="right or left (Kinect).")] = "right",
    rate: RateOption = None,
    time_unit: TimeUnitOption = None,
    body: BodyOption = None,
    state_threshold: ThresholdOption = None,
    layout: LayoutFileOption = None,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Recognise each recording's layout and say how; its rate, duration, units, gaps, tracking
    or saturation; what ingest would keep and drop; and the ingest command. Writes nothing."""
    from marsecli.ingest.kinect_describe import describe_kinect
    from marsecli.ingest.myo_describe import describe_myo

    options = read_options(arm, rate, time_unit, body, state_threshold, layout)
    described = []
    for path in paths:
        if not path.exists():
            raise InputError(f"{path}: no such file or folder")
        found = describe_kinect(path, load_arm(robot), options) if path.is_file() else None
        found = found or describe_myo(path)
        if found is None:
            raise InputError(
                f"{path}: not a recording marse reads (a Kinect v2 skeleton CSV or a Myo "
                "recording; docs/formats.md lists the layouts; --layout describes another "
                "Kinect logger)"
            )
        described.append(found)
    if as_json:
        typer.echo(json.dumps([d.as_dict() for d in described], indent=2))
        return
    for d in described:
        typer.echo(f"{d.path}: {d.layout} ({d.family}), recognised by {d.evidence}")
        for key, value in d.facts.items():
            shown = json.dumps(value) if isinstance(value, dict | list) else value
            typer.echo(f"  {key}: {shown}")
        kept = {k: v for k, v in d.ingest.items() if isinstance(v, int) and "kept" in k}
        dropped = {
            k: v
            for k, v in d.ingest.items()
            if isinstance(v, int) and v and k.startswith(("dropped", "discarded", "lost"))
        }
        typer.echo(
            "  ingest would keep: "
            + (", ".join(f"{k} {v}" for k, v in kept.items()) or json.dumps(d.ingest))
        )
        typer.echo(
            "  and drop: " + (", ".join(f"{k} {v}" for k, v in dropped.items()) or "nothing")
        )
        for warning in d.warnings:
            typer.echo(f"  warning: {warning}")
        typer.echo(f"  run: {d.command}")
