"""``marse synth kinect`` and ``marse ingest kinect``: Kinect v2 skeleton recordings."""

from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import (
    JsonOption,
    RobotOption,
    SeedOption,
    SubjectOption,
    echo_result,
    handles_errors,
    ingest_app,
    number_pair,
    synth_app,
)
from marsecli.io.contracts import KINECT
from marsecli.io.outputs import claim_outputs
from marsecli.robot.arm import load_arm


def _stages():
    """The Kinect stages, imported on first use (SciPy's signal module is slow to load and the
    other commands do not need it)."""
    from marsecli.stages import kinect

    return kinect


@synth_app.command("kinect")
@handles_errors
def synth_kinect(
    out: Annotated[
        Path, typer.Option("--out", help="CSV to write; ground truth goes to <stem>.truth.h5.")
    ],
    subject: SubjectOption = "subject-1",
    motion: Annotated[
        str,
        typer.Option(
            help="reaching (data collection), pick-and-place, diagonal-reaching, elbow-flexion."
        ),
    ] = "reaching",
    seed: SeedOption = 0,
    duration: Annotated[
        float, typer.Option(help="Seconds of reaching (test motions have their own).")
    ] = 240.0,
    layout: Annotated[
        str,
        typer.Option(
            help="kinect-wide, lsl-kinect, kinect-log, kinect-text, kinect-positional, "
            "kinect-positional-filtered, dump-kinect-skeleton, kinect-two-row-header, "
            "kinect-whitespace-pose, kinect-joint-groups, kinect-time-joint-xyz, "
            "kinect-decimal-comma, kinect-tab or kinect-skeletontools (docs/formats.md)."
        ),
    ] = "kinect-wide",
    noise: Annotated[
        float, typer.Option(help="Scale of the Kinect v2 position noise (0: exact).")
    ] = 1.0,
    as_json: JsonOption = False,
) -> None:
    """A synthetic Kinect v2 skeleton recording of a subject's right arm, with its ground truth."""
    result = _stages().synth_kinect(
        out,
        subject=subject,
        motion=motion,
        seed=seed,
        duration=duration,
        layout=layout,
        noise=noise,
    )
    echo_result(result, as_json)


RateOption = Annotated[
    float | None,
    typer.Option(help="Frames per second, when the file has no usable time (Kinect v2: 30)."),
]
TimeUnitOption = Annotated[
    str | None,
    typer.Option("--time-unit", help="Unit of the time column: s, ms, us, ticks or datetime."),
]
BodyOption = Annotated[
    str | None, typer.Option(help="Body id to keep (default: the one tracked longest).")
]
ThresholdOption = Annotated[
    float | None,
    typer.Option(
        "--state-threshold",
        help="Map filtered (non-integer) tracking states back: Tracked at or above this "
        "fraction of Tracked's level, Inferred at half of it.",
    ),
]
LayoutFileOption = Annotated[
    Path | None,
    typer.Option(
        "--layout", help="TOML layout description of another logger's file (docs/formats.md)."
    ),
]


def read_options(
    arm: str,
    rate: float | None,
    time_unit: str | None,
    body: str | None,
    state_threshold: float | None,
    layout: Path | None,
):
    """The Kinect reader's options from the command line's."""
    from marsecli.ingest.kinect_read import ReadOptions
    from marsecli.ingest.layout import load_layout

    spec = None if layout is None else load_layout(layout, "kinect")
    return ReadOptions(arm, rate, time_unit, body, state_threshold, spec)


@ingest_app.command("kinect")
@handles_errors
def ingest_kinect(
    files: Annotated[
        list[Path],
        typer.Argument(help="Kinect v2 skeleton CSV files (any layout of docs/formats.md)."),
    ],
    out: Annotated[Path, typer.Option("--out", help=f"{KINECT.schema} HDF5 to write.")],
    arm: Annotated[
        str, typer.Option(help="right or left (mirrored onto the right-arm robot).")
    ] = "right",
    accept_inferred: Annotated[
        bool, typer.Option("--accept-inferred", help="Keep frames with Inferred joints.")
    ] = False,
    split: Annotated[
        str,
        typer.Option(
            help="Training,validation sizes, the rest for testing: counts (333,300) or fractions "
            "< 1 (0.6,0.2); or none: no split, every frame a test frame (a held-out recording, "
            "e.g. one subject for eval-swivel; train-gp and tune-discomfort need training frames).",
        ),
    ] = "333,300",
    seed: SeedOption = 0,
    limits: Annotated[
        str, typer.Option(help="Joint limits that frames must respect (Fig. 3.1: exercise).")
    ] = "exercise",
    calibration: Annotated[
        Path | None, typer.Option(help="TOML with \\[camera] rotation = 3x3 camera-to-base matrix.")
    ] = None,
    rate: RateOption = None,
    time_unit: TimeUnitOption = None,
    body: BodyOption = None,
    state_threshold: ThresholdOption = None,
    layout: LayoutFileOption = None,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """Kinect skeletons -> swivel angles and robot wrist targets in the base frame, split (3.38)."""
    claim_outputs([out], inputs=[*files, calibration, layout, robot])
    stages = _stages()
    rotation = None if calibration is None else stages.read_calibration(calibration)
    result = stages.ingest_kinect(
        files,
        out,
        load_arm(robot),
        read=read_options(arm, rate, time_unit, body, state_threshold, layout),
        accept_inferred=accept_inferred,
        split=None if split == "none" else number_pair(split, "--split"),
        seed=seed,
        limits=limits,
        camera_rotation=rotation,
    )
    echo_result(result, as_json)
