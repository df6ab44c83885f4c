"""``marse bench``: the performance figures (:mod:`marsecli.bench`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    app,
    handles_errors,
)
from marsecli.cli.show import echo_table, saved_or_dumped
from marsecli.io.project import BENCH_CONFIG
from marsecli.report.document import Table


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
    if saved_or_dumped(result, None, as_json):
        return
    rows = [
        [name, "ok" if row.passed else "MISSED", row.target, row.summary]
        for name, row in result.rows.items()
    ]
    echo_table(Table(["figure", "verdict", "target", "summary"], rows, "marse bench"))
