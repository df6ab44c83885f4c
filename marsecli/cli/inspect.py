"""``marse inspect``: what a recording is, what ingest would make of it, and how to run it."""

import shlex
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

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
from marsecli.cli.remedies import error_message
from marsecli.cli.show import result_lines
from marsecli.errors import InputError, MarseError
from marsecli.ingest.describe import REFUSES
from marsecli.io.csvtable import read_text_lines
from marsecli.io.jsontext import dumps
from marsecli.io.outputs import claim_outputs
from marsecli.io.paths import exists, files_in, is_file
from marsecli.io.textout import write_new_text
from marsecli.robot.arm import Arm, load_arm

TemplateOption = Annotated[
    Path | None,
    typer.Option(
        "--layout-template",
        help="Write a starting layout description of the file here (TOML to edit, then give "
        "as --layout; docs/formats.md). An existing file is kept.",
        dir_okay=False,
    ),
]

if TYPE_CHECKING:
    from marsecli.ingest.describe import Description
    from marsecli.ingest.kinect_read import ReadOptions
    from marsecli.ingest.layout import Layout


@app.command()
@handles_errors
def inspect(
    paths: Annotated[
        list[Path],
        typer.Argument(help="Recordings: Kinect CSV files, Myo files or folders, NinaPro .mat."),
    ],
    arm: Annotated[str, typer.Option(help="right or left (Kinect).")] = "right",
    rate: RateOption = None,
    time_unit: TimeUnitOption = None,
    body: BodyOption = None,
    state_threshold: ThresholdOption = None,
    layout: LayoutFileOption = None,
    layout_template: TemplateOption = None,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Recognise each recording's layout and say how; its rate, duration, units, gaps, tracking
    or saturation; what ingest would keep and drop; and the ingest command. Writes nothing
    (but the --layout-template). A recording ingest would refuse gets its refusal, as ingest
    says it, and exit 1 (after the descriptions of the others)."""
    claim_outputs([layout_template], inputs=[*paths, layout, robot])
    myo, layout = _myo_layout(layout)
    options = read_options(arm, rate, time_unit, body, state_threshold, layout)
    model = load_arm(robot)
    extra = [] if robot is None else ["--robot", str(robot)]
    if layout_template is not None:
        _template(paths, layout_template, model, options, extra, as_json)
        return
    entries: list[dict] = []
    for path in paths:
        try:
            d = _describe(path, model, options, myo)
        except MarseError as exc:
            entries.append(_refusal(path, exc))
            continue
        entry = d.as_dict()
        if d.command:
            entry["command"] = _command(d, extra)
        else:
            entry.update(refused=True, error=_refused(d))
        entries.append(entry)
    if as_json:
        typer.echo(dumps(entries, indent=2))
        if any(e.get("refused") for e in entries):
            raise typer.Exit(1)
        return
    for d in entries:
        if "family" in d:  # else a refusal: said as the error line below
            _say(d)
    refused = [e for e in entries if e.get("refused")]
    if refused:
        first = refused[0]
        raise InputError(
            first["error"] if "family" not in first else f"ingest would refuse {first['error']}"
        )


def _say(d: dict) -> None:
    """One description as text: the layout and its evidence, the facts, what ingest would give,
    the warnings and the command (none when ingest would refuse)."""
    typer.echo(f"{d['path']}: {d['layout']} ({d['family']}), recognised by {d['evidence']}")
    for line in result_lines(d["facts"], indent=2):
        typer.echo(line)
    typer.echo("  ingest would give:")
    for line in result_lines(d["ingest"], indent=4):
        typer.echo(line)
    for warning in d["warnings"]:
        if d["command"] or not warning.startswith(REFUSES):  # else it is the error line
            typer.echo(f"  warning: {warning}")
    if d["command"]:
        typer.echo(f"  run: {d['command']}")


def _myo_layout(path: Path | None) -> tuple["Layout | None", Path | None]:
    """A ``--layout`` that describes Myo files (``device = "myo"``), loaded, and the path left
    for the Kinect reader (None when it was a Myo one)."""
    from marsecli.ingest.layout import load_layout
    from marsecli.io.inputs import read_toml

    if path is None or read_toml(path, "layout description")[0].get("device") != "myo":
        return None, path
    return load_layout(path, "myo"), None


def _describe(
    path: Path, model: Arm, options: "ReadOptions", myo: "Layout | None" = None
) -> "Description":
    """The description of one recording, or the InputError that says why it is none marse reads
    (the same line, field and cause as ingest gives)."""
    from marsecli.ingest.kinect_describe import describe_kinect, unrecognised
    from marsecli.ingest.myo_describe import describe_myo, unrecognised_file, unrecognised_folder
    from marsecli.ingest.ninapro_describe import describe_ninapro, is_ninapro_path

    if not exists(path):
        raise InputError(f"{path}: no such file or folder")
    if is_file(path) and is_ninapro_path(path):
        return describe_ninapro(path)  # or ingest ninapro's refusal
    found = describe_kinect(path, model, options) if is_file(path) and myo is None else None
    found = found or describe_myo(path, layout=myo)
    if found is not None:
        return found
    if is_file(path):
        why = unrecognised_file(path, myo) or unrecognised(path, options.arm)
    else:
        why = unrecognised_folder(path, myo)
    raise why  # as ingest says it: the file, the line and the cause


def _template(
    paths: list[Path], out: Path, model: Arm, options: "ReadOptions", extra: list, as_json: bool
) -> None:
    """``--layout-template OUT``: write a starting layout description of one file to ``out``
    (:mod:`marsecli.ingest.layout_template`), then describe the file as ingest would read it
    with that description (``--layout OUT``, and any option it had to assume). The template is
    the command's output: a refusal of the file under it is said (and no command), exit 0."""
    from marsecli.ingest.layout import layout_from_table

    if len(paths) != 1 or not is_file(paths[0]):
        raise InputError(
            "--layout-template describes one recording file: give one (of a Myo folder, the "
            "file to describe)"
        )
    path = paths[0]
    try:
        text, fill_in, layout = _made(path, out, model, options)
    except MarseError as refused:
        if not as_json:
            raise
        typer.echo(dumps(_refusal(path, refused), indent=2))
        raise typer.Exit(1) from None
    write_new_text(out, text, "--layout-template")
    entry: dict = {"path": str(path), "layout_template": str(out), "fill_in": fill_in}
    try:
        if isinstance(layout, dict):  # the template's tables, read as --layout reads it
            layout = layout_from_table(layout, str(out))
        if layout.device == "myo":
            d = _describe(path, model, options, layout)
        else:
            d = _describe(path, model, replace(options, layout=layout))
        if not d.command:
            raise InputError(_refused(d))
    except MarseError as exc:
        entry["with_template"] = _refusal(path, exc)
    else:
        entry["with_template"] = d.as_dict()
        entry["with_template"]["command"] = _command(d, extra)
    if as_json:
        typer.echo(dumps(entry, indent=2))
        return
    typer.echo(f"{out}: a starting layout description of {path}")
    for what in entry["fill_in"]:
        typer.echo(f"  fill in: {what}")
    described = entry["with_template"]
    if described.get("refused"):
        typer.echo(f"  with it, ingest would refuse: {described['error']}")
    else:
        _say(described)


def _made(path: Path, out: Path, model: Arm, options: "ReadOptions"):
    """The template of ``path``: its text, what it leaves to fill in, and its tables (or, for
    a built-in's, its layout as read from ``out``); from the file's text, or, when that tells
    too little, the description of the built-in layout that reads the file; else the text's
    refusal."""
    from marsecli.ingest.layout_template import builtin_template, layout_template

    try:
        made = layout_template(
            read_text_lines(path), str(path), path.name,
            rate=options.rate, time_unit=options.time_unit, arm=options.arm,
            unread=_unread(path),
        )  # fmt: skip
    except InputError as exc:
        try:
            d = _describe(path, model, options)
        except MarseError:
            raise exc from None
        known = builtin_template(d.family, d.layout, str(path), str(exc))
        if known is None:
            raise exc from None
        return known[0], [], replace(known[1], source=str(out), builtin=False)
    return made.text(path.name), made.fill_in(), made.table()


def _unread(path: Path) -> list[str]:
    """The names of the files beside ``path`` that no built-in Myo layout reads or ignores."""
    from marsecli.ingest.myo_layouts import recognise

    def unknown(other: Path) -> bool:
        try:
            return recognise(other) is None
        except InputError:
            return True

    return [p.name for p in files_in(path.parent) if p.name != path.name and unknown(p)]


def _command(d: "Description", extra: list[str]) -> str:
    """The description's ingest command with inspect's ``extra`` options (``--robot``), which
    only ``ingest kinect`` takes (the robot's limits decide the frames it keeps)."""
    return shlex.join([*shlex.split(d.command), *extra]) if d.family == "kinect" else d.command


def _refused(d: "Description") -> str:
    """The refusal a description holds (it has no command), as ingest says it."""
    return next(w for w in d.warnings if w.startswith(REFUSES)).removeprefix(REFUSES)


def _refusal(path: Path, exc: MarseError) -> dict:
    """A refusal as JSON: the path, the one-line error as ingest prints it, and its remedy."""
    return {"path": str(path), "refused": True, "error": error_message(exc), "remedy": exc.remedy}
