"""``marse train-emg``: the wrist classifiers of chapter 5 (:mod:`marsecli.stages.emg`); ``marse
eval-emg``: T5.2 on real recordings (:mod:`marsecli.stages.eval_emg`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    SeedOption,
    SideResultOption,
    app,
    echo_table,
    handles_errors,
)
from marsecli.cli.show import quantity, saved_or_dumped
from marsecli.io.contracts import EMG, EMG_MODEL
from marsecli.io.outputs import claim_outputs
from marsecli.report.real_emg import real_emg_table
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
    if saved_or_dumped(result, summary, as_json, indent=None):
        return
    typer.echo(f"out: {result.out}, streaming CNN on {result.chosen}")
    echo_table(emg_table(result))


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
    if saved_or_dumped(result, summary, as_json, indent=None):
        return
    for d in result.datasets:
        typer.echo(
            f"{d['dataset']} (real): {d['subjects']} subjects, {d['series']} series, "
            f"{d['windows']} windows of {d['window_samples']} samples every "
            f"{d['step_samples']} at {quantity(d['rate_hz'], 'Hz')}"
        )
    echo_table(real_emg_table(result))
