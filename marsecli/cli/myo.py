"""``marse synth myo``, ``marse ingest myo`` and ``marse ingest ninapro``: EMG recordings."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    SeedOption,
    SubjectOption,
    echo_result,
    fail,
    handles_errors,
    ingest_app,
    number_pair,
    synth_app,
)
from marsecli.io.contracts import EMG
from marsecli.io.outputs import claim_outputs

MyoLayoutOption = Annotated[
    Path | None,
    typer.Option(
        "--layout",
        help="TOML layout description of another recorder's Myo files (docs/formats.md), "
        "tried before the built-in layouts.",
    ),
]


def _stages():
    """The EMG stages, imported on first use."""
    from marsecli.stages import myo

    return myo


@synth_app.command("myo")
@handles_errors
def synth_myo(
    out: Annotated[
        Path,
        typer.Option("--out", help="Folder to write (upperarm/, forearm/, labels.csv, truth.h5)."),
    ],
    subject: SubjectOption = "subject-ch45",
    script: Annotated[
        str, typer.Option(help="emg-training (classifier data) or mirror (20 s, ch. 5).")
    ] = "emg-training",
    seed: SeedOption = 0,
    repetitions: Annotated[
        int, typer.Option(help="Repetitions of each wrist movement (emg-training).")
    ] = 9,
    layout: Annotated[
        str,
        typer.Option(
            help="myo-data-capture (Myo SDK logger), myo-raw (jonpas/myo-raw), myo-python "
            "(gesture recorder: one file per gesture with a meta.yaml), myo-sdk-sample (the SDK's "
            "emg-data-sample as a CSV), myo-python-collector (timestamp;ch0;…;label), "
            "myo-python-savetxt (numpy.savetxt of EMG and quaternion per repetition), "
            "myo-getmyoemg (emg.txt, accel.txt, gyro.txt, orient.txt), myo-labelled-capture "
            "(stamp, label, EMG clips) or "
            "myo-gesture-set (header-less EMG and label files) (docs/formats.md)."
        ),
    ] = "myo-data-capture",
    armbands: Annotated[
        int | None,
        typer.Option(
            help="2 (upperarm/ and forearm/) or 1 (the forearm's, in the folder); default 2, or "
            "1 for the layouts that hold one armband."
        ),
    ] = None,
    sessions: Annotated[int, typer.Option(help="Sessions written into the one folder.")] = 1,
    stamps: Annotated[
        str,
        typer.Option(
            help="regular (a pair every 10 ms) or real (bursty packets, stamps of four, a lost "
            "stretch, a duplicate IMU stamp: as the Myo SDK delivers them)."
        ),
    ] = "regular",
    extra_imu: Annotated[
        bool,
        typer.Option(
            "--extra-imu/--no-extra-imu",
            help="Also write orientationEuler-, accelerometer- and gyro- files (Data Capture).",
        ),
    ] = True,
    extras: Annotated[
        bool,
        typer.Option(
            "--extras/--no-extras",
            help="Also write the files a myo-python recorder writes that marse does not read "
            "(<name>-pose.csv, <name>-euler.csv).",
        ),
    ] = False,
    as_json: JsonOption = False,
) -> None:
    """Synthetic Myo recordings in a real recorder's layout, with their ground truth."""
    echo_result(
        _stages().synth_myo(
            out,
            subject=subject,
            script=script,
            seed=seed,
            repetitions=repetitions,
            layout=layout,
            armbands=armbands,
            sessions=sessions,
            stamps=stamps,
            extra_imu=extra_imu,
            extras=extras,
        ),
        as_json,
    )


def _mapping(text: str | None) -> dict[str, str] | None:
    """``NAME=MOVEMENT,…`` of --gestures."""
    if not text:
        return None
    out = {}
    for part in text.split(","):
        name, sep, movement = part.partition("=")
        if not sep or not name.strip() or not movement.strip():
            fail(f"--gestures takes NAME=MOVEMENT pairs separated by commas, not '{part}'")
        out[name.strip().lower().replace("-", "_")] = movement.strip()
    return out


@ingest_app.command("myo")
@handles_errors
def ingest_myo(
    folders: Annotated[
        list[Path],
        typer.Argument(
            help="Recordings: session folders (upperarm/ and forearm/, or one armband's files, "
            "taken as the forearm's), gesture-recorder folders, or single Myo files."
        ),
    ],
    out: Annotated[Path, typer.Option("--out", help=f"{EMG.schema} HDF5 to write.")],
    window: Annotated[int, typer.Option(help="Window length in EMG samples (200 Hz).")] = 40,
    step: Annotated[int, typer.Option(help="Window increment in EMG samples.")] = 10,
    split: Annotated[
        str, typer.Option(help="Training,validation fractions per class.")
    ] = "0.7,0.15",
    seed: SeedOption = 0,
    session: Annotated[
        str | None,
        typer.Option(
            help="The session (Unix-seconds stamp of its file names) of a folder with several."
        ),
    ] = None,
    max_gap: Annotated[
        float,
        typer.Option(
            help="Longest gap in the EMG (lost samples, s) that splits the stream into segments "
            "(windows never span one); a longer one is refused."
        ),
    ] = 1.0,
    gestures: Annotated[
        str | None,
        typer.Option(help="Gesture names of the files -> movements: NAME=MOVEMENT,…"),
    ] = None,
    classes: Annotated[
        str | None,
        typer.Option(help="Your own label set instead of the seven movements: NAME,NAME,…"),
    ] = None,
    layout: MyoLayoutOption = None,
    as_json: JsonOption = False,
) -> None:
    """Myo recordings -> forearm EMG windows: MAV (5.17), WL (5.18), T5.2 pairs, labels, split."""
    claim_outputs([out], inputs=[*folders, layout])
    own = tuple(c.strip() for c in classes.split(",") if c.strip()) if classes else None
    result = _stages().ingest_myo(
        folders,
        out,
        window=window,
        step=step,
        seed=seed,
        split=number_pair(split, "--split"),
        session=session,
        max_gap=max_gap,
        gestures=_mapping(gestures),
        layout=layout,
        **({"classes": own} if own else {}),
    )
    echo_result(result, as_json)  # a person reads the recordings' notes on stderr
    report_recordings(result.recordings)
    warn_saturation([r["recording"] for r in result.recordings], result.emg_saturated_s)


def report_recordings(recordings: list[dict]) -> None:
    """Say on stderr, per recording, what was dropped and why, the gaps, and the files ignored."""
    for r in recordings:
        w = r["windows"]
        gaps = ", ".join(
            f"{band}: {n} gap(s), {r['lost_samples'][band]} samples lost"
            for band, n in r["gaps"].items()
            if n
        )
        typer.echo(
            f"note: {r['recording']} ({r['layout']}): {w['kept']} windows kept "
            f"({w['labelled']} labelled, {w['unlabelled']} unlabelled); "
            f"dropped {w['crosses_gap']} that would cross a gap, "
            f"{w['primes_pair']} that only prime a T5.2 pair" + (f"; {gaps}" if gaps else ""),
            err=True,
        )
        for item in r["ignored"]:
            typer.echo(f"note: ignored {item['path']}: {item['reason']}", err=True)
        for note in r["notes"]:
            typer.echo(f"note: {r['recording']}: {note}", err=True)


def warn_saturation(folders: list, saturated: list[dict[str, float]]) -> None:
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
    out: Annotated[Path, typer.Option("--out", help=f"{EMG.schema} HDF5 to write.")],
    armband: Annotated[int, typer.Option(help="1 (EMG columns 1-8) or 2 (columns 9-16).")] = 1,
    window: Annotated[int, typer.Option(help="Window length in EMG samples (200 Hz).")] = 40,
    step: Annotated[int, typer.Option(help="Window increment in EMG samples.")] = 10,
    seed: SeedOption = 0,
    as_json: JsonOption = False,
) -> None:
    """NinaPro DB5 -> EMG windows of the seven wrist classes, split by repetition."""
    claim_outputs([out], inputs=files)
    result = _stages().ingest_ninapro(
        files, out, armband=armband, window=window, step=step, seed=seed
    )
    echo_result(result, as_json)
