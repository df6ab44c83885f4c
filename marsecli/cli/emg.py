"""``marse train-emg``: the wrist classifiers of chapter 5 (:mod:`marsecli.stages.emg`)."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    SeedOption,
    app,
    echo_result,
    handles_errors,
)


@app.command("train-emg")
@handles_errors
def train_emg(
    windows: Annotated[Path, typer.Argument(help="EMG windows of `marse ingest` (marse.emg/1).")],
    out: Annotated[Path, typer.Option("--out", help="Classifier model (marse.emg_model/1).")],
    iterations: Annotated[int, typer.Option(help="Adam iterations of each CNN.")] = 1000,
    seed: SeedOption = 0,
    as_json: JsonOption = False,
) -> None:
    """The CNN of Fig. 5.4 (313 parameters) and the GP/LDA/SVM baselines on T5.2's three
    feature pairs; prints T5.2 beside the thesis."""
    from marsecli.stages.emg import train as run
    from marsecli.wrist.thesis import MOVEMENT_PAIRS

    result = run(windows, out, seed=seed, iterations=iterations)
    if as_json:
        echo_result(result, True)
        return
    typer.echo(f"out: {result['out']}, streaming CNN on {result['chosen']}")
    kind = "synthetic EMG" if result["synthetic"] else "EMG"
    typer.echo(
        f"T5.2 test accuracy on {kind}, % (ours / thesis): flexion-extension, ulnar-radial, "
        "pronation-supination; all seven classes"
    )
    for name, pairs in result["accuracy"].items():
        for pair, ours in pairs.items():
            thesis = result["thesis"].get(name, {}).get(pair, {})
            cells = ", ".join(
                f"{ours[m]:.2f} / " + (f"{thesis[m]:.2f}" if m in thesis else "-")
                for m in MOVEMENT_PAIRS
            )
            typer.echo(f"  {name:4s} {pair:8s} {cells}; {ours['all']:.2f}")
