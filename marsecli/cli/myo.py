"""``marse synth myo``, ``marse ingest myo`` and ``marse ingest ninapro``: EMG recordings."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    SeedOption,
    SubjectOption,
    echo_result,
    handles_errors,
    ingest_app,
    number_pair,
    synth_app,
)


def _stages():
    """The EMG stages, imported on first use."""
    from marsecli.stages import myo

    return myo


@synth_app.command("myo")
@handles_errors
def synth_myo(
    out: Annotated[
        Path,
        typer.Option("--out", help="Session folder to write (upperarm/, forearm/, labels.csv)."),
    ],
    subject: SubjectOption = "subject-ch45",
    script: Annotated[
        str, typer.Option(help="emg-training (classifier data) or mirror (20 s, ch. 5).")
    ] = "emg-training",
    seed: SeedOption = 0,
    repetitions: Annotated[
        int, typer.Option(help="Repetitions of each wrist movement (emg-training).")
    ] = 9,
    as_json: JsonOption = False,
) -> None:
    """A synthetic two-armband Myo session (Myo Data Capture layout) with its ground truth."""
    echo_result(
        _stages().synth_myo(
            out, subject=subject, script=script, seed=seed, repetitions=repetitions
        ),
        as_json,
    )


@ingest_app.command("myo")
@handles_errors
def ingest_myo(
    folders: Annotated[
        list[Path], typer.Argument(help="Session folders with upperarm/ and forearm/.")
    ],
    out: Annotated[Path, typer.Option("--out", help="marse.emg/1 HDF5 to write.")],
    window: Annotated[int, typer.Option(help="Window length in EMG samples (200 Hz).")] = 40,
    step: Annotated[int, typer.Option(help="Window increment in EMG samples.")] = 10,
    split: Annotated[
        str, typer.Option(help="Training,validation fractions per class.")
    ] = "0.7,0.15",
    seed: SeedOption = 0,
    as_json: JsonOption = False,
) -> None:
    """Myo sessions -> forearm EMG windows with MAV (5.17), WL (5.18), T5.2 pairs, labels, split."""
    result = _stages().ingest_myo(
        folders, out, window=window, step=step, seed=seed, split=number_pair(split, "--split")
    )
    echo_result(result, as_json)
    warn_saturation(folders, result["emg_saturated_s"])


def warn_saturation(folders: list[Path], saturated: list[dict[str, float]]) -> None:
    """Warn about EMG that sits on the int8 rails, per recording and armband."""
    for folder, bands in zip(folders, saturated, strict=True):
        for band, seconds in bands.items():
            if seconds > 0:
                typer.echo(
                    f"warning: {folder}: the {band} EMG sits on the int8 rails (+-128) for "
                    f"{seconds:.2f} s in stretches of 0.25 s or more; its features there do not "
                    "follow the muscles (armband too tight or an electrode loose)",
                    err=True,
                )


@ingest_app.command("ninapro")
@handles_errors
def ingest_ninapro(
    files: Annotated[list[Path], typer.Argument(help="NinaPro DB5 exercise-2 .mat files.")],
    out: Annotated[Path, typer.Option("--out", help="marse.emg/1 HDF5 to write.")],
    armband: Annotated[int, typer.Option(help="1 (EMG columns 1-8) or 2 (columns 9-16).")] = 1,
    window: Annotated[int, typer.Option(help="Window length in EMG samples (200 Hz).")] = 40,
    step: Annotated[int, typer.Option(help="Window increment in EMG samples.")] = 10,
    seed: SeedOption = 0,
    as_json: JsonOption = False,
) -> None:
    """NinaPro DB5 -> EMG windows of the seven wrist classes, split by repetition."""
    result = _stages().ingest_ninapro(
        files, out, armband=armband, window=window, step=step, seed=seed
    )
    echo_result(result, as_json)
