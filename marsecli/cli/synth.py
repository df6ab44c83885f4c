"""``marse synth remove``: synthetic recordings removed, never a file marse cannot prove it
wrote (what ``make clean`` calls for ``data/raw``)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import handles_errors, synth_app
from marsecli.io.synthetic import remove_synthetic


@synth_app.command("remove")
@handles_errors
def synth_remove(
    paths: Annotated[
        list[Path], typer.Argument(help="Kinect CSVs (with their .truth.h5) or Myo folders.")
    ],
) -> None:
    """Remove synthetic recordings marse wrote; keep, and name, anything else: a real recording,
    or a synthetic one changed since."""
    for path in paths:
        why = remove_synthetic(path)
        typer.echo(f"removed: {path}" if why is None else f"kept: {path} ({why})")
