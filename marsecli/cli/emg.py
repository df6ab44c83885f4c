"""``marse train-emg``: the wrist classifiers of chapter 5 (:mod:`marsecli.stages.emg`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    SeedOption,
    SideResultOption,
    app,
    echo_result,
    echo_table,
    handles_errors,
)
from marsecli.io.contracts import EMG, EMG_MODEL
from marsecli.io.outputs import claim_outputs
from marsecli.io.results import EmgResult, write_json
from marsecli.report.tables import emg_table


@app.command("train-emg")
@handles_errors
def train_emg(
    windows: Annotated[Path, typer.Argument(help=f"EMG windows of `marse ingest` ({EMG.schema}).")],
    out: Annotated[Path, typer.Option("--out", help=f"Classifier model ({EMG_MODEL.schema}).")],
    iterations: Annotated[int, typer.Option(help="Adam iterations of each CNN.")] = 1000,
    seed: SeedOption = 0,
    summary: SideResultOption = None,
    as_json: JsonOption = False,
) -> None:
    """The CNN of Fig. 5.4 (313 parameters) and the GP/LDA/SVM baselines on T5.2's three
    feature pairs; prints T5.2 beside the thesis."""
    from marsecli.stages.emg import train as run

    claim_outputs([out, summary], inputs=[windows])
    result = run(windows, out, seed=seed, iterations=iterations)
    if summary is not None:
        write_json(summary, result)
    if as_json:
        echo_result(result, True)
        return
    typer.echo(f"out: {result['out']}, streaming CNN on {result['chosen']}")
    echo_table(emg_table(EmgResult.from_json(result)))
