"""``marse view``: a trial in 3-D (MeshCat), as one self-contained HTML page or served on
127.0.0.1."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import JsonOption, RobotOption, app, echo_result, handles_errors
from marsecli.io.contracts import TRIAL
from marsecli.io.outputs import commit_outputs
from marsecli.robot.arm import load_arm


@app.command()
@handles_errors
def view(
    trial: Annotated[Path, typer.Argument(help=f"A trial ({TRIAL.schema}) of marse simulate.")],
    out: Annotated[
        Path | None,
        typer.Option("--out", help="The HTML page to write; default: the trial's name with .html."),
    ] = None,
    serve: Annotated[
        bool,
        typer.Option(
            "--serve",
            help="Serve the page on 127.0.0.1 until Ctrl-C instead of writing it (and write it "
            "too when --out is given).",
        ),
    ] = False,
    port: Annotated[
        int, typer.Option(help="Port for --serve (0: any free one).", min=0, max=65535)
    ] = 7000,
    fps: Annotated[
        float, typer.Option(help="Frames per second of the animation.", min=1.0, max=120.0)
    ] = 30.0,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """The exoskeleton and its wearer moving as in the trial, the reference and actual wrist
    paths, the swivel plane, and the safety supervisor's colour cue: one HTML page that opens
    without a server or a network (MeshCat's viewer inlined)."""
    from marsecli.view.files import render_view
    from marsecli.view.render import write_page
    from marsecli.view.serve import serve_page

    arm = load_arm(robot)
    page = render_view(arm, trial, fps)
    if out is not None or not serve:
        target = trial.with_suffix(".html") if out is None else out
        echo_result(write_page(page, target), as_json)
    if serve:
        commit_outputs()  # the page is there while it is served
        serve_page(page, port, lambda url: typer.echo(f"serving {url} (Ctrl-C stops)"))
        typer.echo("stopped serving")
