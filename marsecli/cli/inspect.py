"""``marse inspect``: what a recording is, what ingest would make of it, and how to run it."""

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
from marsecli.io.jsontext import dumps
from marsecli.io.paths import exists, is_file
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
        if not exists(path):
            raise InputError(f"{path}: no such file or folder")
        found = describe_kinect(path, load_arm(robot), options) if is_file(path) else None
        found = found or describe_myo(path)
        if found is None:
            raise InputError(
                f"{path}: not a recording marse reads (a Kinect v2 skeleton CSV or a Myo "
                "recording; docs/formats.md lists the layouts; --layout describes another "
                "Kinect logger)"
            )
        described.append(found)
    if as_json:
        typer.echo(dumps([d.as_dict() for d in described], indent=2))
        return
    for d in described:
        typer.echo(f"{d.path}: {d.layout} ({d.family}), recognised by {d.evidence}")
        for line in _outline(d.facts, 1):
            typer.echo(line)
        typer.echo("  ingest would give:")
        for line in _outline(d.ingest, 2):
            typer.echo(line)
        for warning in d.warnings:
            typer.echo(f"  warning: {warning}")
        typer.echo(f"  run: {d.command}")


def _outline(value: dict, depth: int) -> list[str]:
    """Nested facts as indented ``key: value`` lines (short lists and scalars on one line)."""
    lines = []
    for key, item in value.items():
        pad = "  " * depth
        if isinstance(item, dict) and item:
            lines.append(f"{pad}{key}:")
            lines += _outline(item, depth + 1)
        elif isinstance(item, list) and any(isinstance(x, dict | list) for x in item):
            lines.append(f"{pad}{key}:")
            lines += [f"{pad}  - {dumps(x)}" for x in item]
        elif isinstance(item, list) and len(item) > 3:
            lines.append(f"{pad}{key}:")
            lines += [f"{pad}  - {x}" for x in item]
        else:
            lines.append(
                f"{pad}{key}: {', '.join(map(str, item)) if isinstance(item, list) else item}"
            )
    return lines
