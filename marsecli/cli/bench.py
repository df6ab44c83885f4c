"""``marse bench``: the performance figures (:mod:`marsecli.bench`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    app,
    handles_errors,
)
from marsecli.io.jsontext import dumps
from marsecli.io.project import BENCH_CONFIG


@app.command()
@handles_errors
def bench(
    as_json: JsonOption = False,
    quick: Annotated[bool, typer.Option(help="Fewer repetitions (for a smoke test).")] = False,
    config: Annotated[
        Path | None,
        typer.Option(
            help="Pipeline config with the \\[mpc] section to tune; default the project's "
            f"{BENCH_CONFIG.path}."
        ),
    ] = None,
) -> None:
    """Performance figures (docs/commands.md), each against a reference measured in the same run."""
    from marsecli.bench import run_bench

    result = run_bench(quick=quick, config=config)
    if as_json:
        typer.echo(dumps(result, indent=2))
        return
    for name, row in result.items():
        verdict = "ok" if row["pass"] else "MISSED"
        typer.echo(f"{name:28s} {row['summary']}  target {row['target']}  {verdict}")
