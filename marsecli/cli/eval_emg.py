"""``marse eval-emg``: T5.2 on real recordings (:mod:`marsecli.stages.eval_emg`)."""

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
from marsecli.io.outputs import claim_outputs
from marsecli.io.results import RealEmgResult, write_json
from marsecli.report.real_emg import real_emg_table


@app.command("eval-emg")
@handles_errors
def eval_emg(
    recordings: Annotated[
        list[Path],
        typer.Argument(help="Folders of real recordings, a data set each, a folder per subject."),
    ],
    window_ms: Annotated[float, typer.Option(help="Window length, ms.")] = 200.0,
    step_ms: Annotated[float, typer.Option(help="Window step, ms.")] = 50.0,
    classes: Annotated[
        str, typer.Option(help="t52 (rest, flexion/extension, radial/ulnar) or all.")
    ] = "t52",
    iterations: Annotated[int, typer.Option(help="Adam iterations of each CNN.")] = 500,
    max_train: Annotated[
        int, typer.Option(help="Most training windows per fold (a stratified draw, all models).")
    ] = 10_000,
    name: Annotated[
        str | None, typer.Option(help="The data sets' names in the tables, comma-separated.")
    ] = None,
    seed: SeedOption = 0,
    summary: SideResultOption = None,
    as_json: JsonOption = False,
) -> None:
    """The CNN of Fig. 5.4 and Hudgins' TD features with LDA and SVM on real recordings:
    within-subject and leave-one-subject-out accuracy, balanced accuracy and confusion."""
    from marsecli.stages.eval_emg import eval_emg_sets as run

    claim_outputs([summary], inputs=recordings)
    result = run(
        recordings,
        None if name is None else [n.strip() for n in name.split(",")],
        window_ms=window_ms,
        step_ms=step_ms,
        class_set=classes,
        seed=seed,
        iterations=iterations,
        max_train=max_train,
        progress=None if as_json else lambda text: typer.echo(f"fold: {text}", err=True),
    )
    if summary is not None:
        write_json(summary, result)
    if as_json:
        echo_result(result, True)
        return
    for d in result["datasets"]:
        typer.echo(
            f"{d['dataset']} (real): {d['subjects']} subjects, {d['series']} series, "
            f"{d['windows']} windows of {d['window_samples']} samples every "
            f"{d['step_samples']} at {d['rate_hz']} Hz"
        )
    echo_table(real_emg_table(RealEmgResult.from_json(result)))
