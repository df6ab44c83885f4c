"""``marse live mirror``, ``marse live kinect`` and ``marse replay``: the therapy loop on Lab
Streaming Layer streams, and a recording published as such streams (:mod:`marsecli.live`)."""

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer

from marsecli.cli.app import JsonOption, RobotOption, app, echo_result, handles_errors
from marsecli.cli.trials import WearerModelOption
from marsecli.control import catalogue
from marsecli.io.contracts import LIVE
from marsecli.io.outputs import claim_outputs
from marsecli.io.project import EMG_CNN, SWIVEL_GP, find_default
from marsecli.live.results import LiveResult

live_app = typer.Typer(
    help="Run the therapy loop live from Lab Streaming Layer streams (this machine only).",
    no_args_is_help=True,
)
app.add_typer(live_app, name="live")

UpperOption = Annotated[
    str, typer.Option("--myo-upper", help="Upper-arm armband: its LSL streams' name prefix.")
]
ForeOption = Annotated[
    str, typer.Option("--myo-fore", help="Forearm armband: its LSL streams' name prefix.")
]
EmgSuffixOption = Annotated[
    str, typer.Option(help="Suffix of an armband's EMG stream (8 channels, 200 Hz).")
]
OrientationSuffixOption = Annotated[
    str, typer.Option(help="Suffix of an armband's orientation stream (4 channels, 50 Hz).")
]
StreamOption = Annotated[
    str,
    typer.Option(
        "--stream", help="The LSL-Kinect skeleton stream's name (LSL-Kinect's own by default)."
    ),
]
ArmOption = Annotated[str, typer.Option("--arm", help="The tracked arm: right or left.")]
DurationOption = Annotated[
    float | None,
    typer.Option(help="Seconds of therapy (default: until a stream stops, at most 300)."),
]
OutOption = Annotated[
    Path | None, typer.Option(help=f"Write the session's log ({LIVE.schema}, HDF5).")
]
TimeoutOption = Annotated[float, typer.Option(help="Seconds to wait for each stream.")]
StallOption = Annotated[
    float, typer.Option(help="A stream silent this long (s) stops the session.")
]
ControllerOption = Annotated[
    str, typer.Option(help=f"The controller: {', '.join(catalogue.live_names())}.")
]
OrderOption = Annotated[
    str, typer.Option("--quaternion-order", help="Orientation channels: wxyz or xyzw.")
]
EmgOption = Annotated[
    Path | None,
    typer.Option(help=f"Wrist classifier (marse train-emg); default the project's {EMG_CNN.path}."),
]
GpOption = Annotated[
    Path | None,
    typer.Option(help=f"Swivel GP (marse train-gp); default the project's {SWIVEL_GP.path}."),
]
RecordMyoOption = Annotated[
    Path | None, typer.Option(help="Record the armbands' streams (Myo Data Capture folder).")
]
RecordKinectOption = Annotated[
    Path | None, typer.Option(help="Record the skeleton stream (LSL-Kinect CSV).")
]
ChannelsOption = Annotated[
    int, typer.Option(help="The stream's channel count (LSL-Kinect: a time, then 25 joints x 4).")
]
RecordingArgument = Annotated[
    Path, typer.Argument(help="A Myo or Kinect recording (any layout ingest reads).")
]
AsLslOption = Annotated[
    bool, typer.Option("--as-lsl", help="Publish it as LSL streams at its real rate.")
]
StampOption = Annotated[str | None, typer.Option("--session", help="Which session of the folder.")]
FirstSecondsOption = Annotated[
    float | None, typer.Option(help="Publish only the first seconds, then stop.")
]
LingerOption = Annotated[
    float, typer.Option(help="Seconds the streams stay up after the last sample.")
]
WaitOption = Annotated[float, typer.Option(help="Seconds to wait for every stream's consumer.")]


def _names(upper: str, fore: str) -> dict[str, str]:
    return {"upperarm": upper, "forearm": fore}


def _order(order: str) -> str:
    from marsecli.errors import InputError
    from marsecli.live.replay import QUATERNION_ORDERS

    if order not in QUATERNION_ORDERS:
        raise InputError(
            f"--quaternion-order is one of {', '.join(QUATERNION_ORDERS)}, not {order}"
        )
    return order


#: The controller a live session runs when given none (the catalogue's first live one).
_CONTROLLER = catalogue.live_names()[0]


@live_app.command("mirror")
@handles_errors
def live_mirror(
    myo_upper: UpperOption = "myo-upperarm",
    myo_fore: ForeOption = "myo-forearm",
    emg: EmgOption = None,
    controller: ControllerOption = _CONTROLLER,
    duration: DurationOption = None,
    out: OutOption = None,
    record: RecordMyoOption = None,
    emg_suffix: EmgSuffixOption = "-EMG",
    orientation_suffix: OrientationSuffixOption = "-Orientation",
    quaternion_order: OrderOption = "wxyz",
    timeout: TimeoutOption = 5.0,
    stall: StallOption = 0.5,
    wearer_model: WearerModelOption = None,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """The mirror loop live: two armbands' streams drive the exoskeleton's reference and the
    controller on the simulated plant at 1 kHz; reference and state published as LSL streams
    marse-reference and marse-state."""
    from marsecli.live.session import live_mirror as run

    emg = emg or find_default(EMG_CNN)
    claim_outputs([out], folders=[record], inputs=[emg, wearer_model, robot])
    common = _Common(
        controller, duration, out, record, timeout, stall, wearer_model, robot, as_json
    )
    source = {"emg": emg, "emg_suffix": emg_suffix, "orientation_suffix": orientation_suffix}
    common.run(run, _names(myo_upper, myo_fore), order=_order(quaternion_order), **source)


@live_app.command("kinect")
@handles_errors
def live_kinect(
    stream: StreamOption = "EuroMov-Mocap-Kinect",
    gp: GpOption = None,
    controller: ControllerOption = _CONTROLLER,
    duration: DurationOption = None,
    out: OutOption = None,
    record: RecordKinectOption = None,
    arm: ArmOption = "right",
    channels: ChannelsOption = 101,
    timeout: TimeoutOption = 5.0,
    stall: StallOption = 0.5,
    wearer_model: WearerModelOption = None,
    robot: RobotOption = None,
    as_json: JsonOption = False,
) -> None:
    """The swivel-GP loop live: an LSL-Kinect skeleton stream gives the swivel estimates and the
    joint reference (human-like IK) of the controller on the simulated plant at 1 kHz;
    reference and state published as LSL streams marse-reference and marse-state."""
    from marsecli.live.session import live_kinect as run

    gp = gp or find_default(SWIVEL_GP)
    claim_outputs([out, record], inputs=[gp, wearer_model, robot])
    common = _Common(
        controller, duration, out, record, timeout, stall, wearer_model, robot, as_json
    )
    common.run(run, stream, gp=gp, side=arm, channels=channels)


@dataclass(frozen=True)
class _Common:
    """The options every live command has."""

    controller: str
    duration: float | None
    out: Path | None
    record: Path | None
    timeout: float
    stall: float
    wearer_model: Path | None
    robot: Path | None
    as_json: bool

    def run(self, stage: Callable[..., LiveResult], streams, **source) -> None:
        """Run the session ``stage`` on ``streams``; its result, a protective stop said in one
        warning line."""
        from marsecli.robot.arm import load_arm

        result = stage(
            load_arm(self.robot),
            streams,
            controller=self.controller,
            duration=self.duration,
            out=self.out,
            record=self.record,
            timeout=self.timeout,
            stall_s=self.stall,
            wearer_model=self.wearer_model,
            **source,
        )
        if result.protective_stop_s is not None:
            typer.echo(
                f"warning: protective stop at t = {result.protective_stop_s:.3f} s: "
                f"{result.stop_cause}",
                err=True,
            )
        echo_result(result, as_json=self.as_json)


@app.command("replay")
@handles_errors
def replay(
    session: RecordingArgument,
    as_lsl: AsLslOption = False,
    myo_upper: UpperOption = "myo-upperarm",
    myo_fore: ForeOption = "myo-forearm",
    stamp: StampOption = None,
    duration: FirstSecondsOption = None,
    linger: LingerOption = 1.0,
    wait: WaitOption = 120.0,
    quaternion_order: OrderOption = "wxyz",
    stream: StreamOption = "EuroMov-Mocap-Kinect",
    arm: ArmOption = "right",
    as_json: JsonOption = False,
) -> None:
    """Publish a recorded session as the streams a Myo bridge gives, or a Kinect recording as
    the skeleton stream LSL-Kinect gives, for marse live."""
    from marsecli.errors import InputError
    from marsecli.ingest.kinect_read import ReadOptions
    from marsecli.live.session import is_kinect_recording, replay_kinect, replay_session

    if not as_lsl:
        raise InputError("marse replay publishes over LSL only: give --as-lsl")
    if is_kinect_recording(session, arm):
        result = replay_kinect(
            session,
            stream,
            read=ReadOptions(arm=arm),
            duration=duration,
            linger=linger,
            wait=wait,
        )
        echo_result(result, as_json)
        return
    result = replay_session(
        session,
        _names(myo_upper, myo_fore),
        session=stamp,
        duration=duration,
        linger=linger,
        order=_order(quaternion_order),
        wait=wait,
    )
    echo_result(result, as_json)
