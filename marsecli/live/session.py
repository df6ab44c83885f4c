"""The stages of ``marse live mirror``, ``marse live kinect`` and ``marse replay --as-lsl``:
inputs read and checked, the loop run (:func:`~marsecli.live.loop.run_live`), its log written
as a live artifact (``contracts.LIVE``) and its streams recorded (:mod:`marsecli.live.record`)."""

import contextlib
import dataclasses
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from marsecli.errors import InputError
from marsecli.ingest.kinect_read import ReadOptions, read_kinect, recognise
from marsecli.ingest.myo import read_session
from marsecli.io.artifacts import Artifact, input_records, write_artifact
from marsecli.io.contracts import LIVE
from marsecli.io.outputs import atomic_dir, atomic_path
from marsecli.io.paths import is_file
from marsecli.live.kinect_feed import KinectSource
from marsecli.live.loop import LIVE_LIMITS, LiveLog, LiveSettings, run_live
from marsecli.live.lsl import LSL_KINECT
from marsecli.live.mirror_stream import delay_s
from marsecli.live.myo_feed import MyoSource
from marsecli.live.operator import Operator
from marsecli.live.planner import Source
from marsecli.live.replay import kinect_track, myo_tracks, replay
from marsecli.live.results import LiveResult, ReplayResult
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.settings import number
from marsecli.stages.identify import read_wearer_model

__all__ = [
    "KINECT_MARGIN_S",
    "is_kinect_recording",
    "live_kinect",
    "live_mirror",
    "replay_kinect",
    "replay_session",
]

#: The Kinect loop's margin before its first tick, s: two frame periods of LSL-Kinect's 15 Hz
#: and a poll's slack (a row is final once the frame after it has come).
KINECT_MARGIN_S = 2.0 / LSL_KINECT.rate + 0.05
#: The longest live session, s (:class:`~marsecli.live.loop.LiveSettings`).
LONGEST_S = LiveSettings.longest_s


def live_mirror(
    arm: Arm,
    names: dict[str, str],
    *,
    emg: Path,
    controller: str,
    duration: float | None = None,
    out: Path | None = None,
    record: Path | None = None,
    order: str = "wxyz",
    emg_suffix: str = "-EMG",
    orientation_suffix: str = "-Orientation",
    timeout: float = 5.0,
    stall_s: float = 0.5,
    wearer_model: Path | None = None,
) -> LiveResult:
    """One live mirror session (:mod:`marsecli.live.loop`) from the armbands' streams ``names``
    (upperarm/forearm → LSL name prefix), the wrist from the CNN of ``emg``, the controller's
    nominal model carrying the identified wearer of ``wearer_model`` when given; its log into
    ``out`` and its streams into ``record`` (Myo Data Capture layout) when given."""
    _live_times(duration, timeout, stall_s)
    if not is_file(emg):
        raise InputError(f"{emg}: no wrist classifier; train one with `marse train-emg`")
    wearer = _Wearer.read(wearer_model)
    source = MyoSource(names, Path(emg), order, emg_suffix, orientation_suffix, timeout, stall_s)
    settings = LiveSettings(duration=duration)
    streams = {"upperarm": names["upperarm"], "forearm": names["forearm"]}
    delay = delay_s() + settings.margin_s
    return _session(arm, source, controller, settings, out, record, streams, delay, wearer)


def live_kinect(
    arm: Arm,
    stream: str = LSL_KINECT.name,
    *,
    gp: Path,
    controller: str,
    duration: float | None = None,
    out: Path | None = None,
    record: Path | None = None,
    side: str = "right",
    channels: int = LSL_KINECT.channels,
    timeout: float = 5.0,
    stall_s: float = 0.5,
    wearer_model: Path | None = None,
) -> LiveResult:
    """One live Kinect session (:mod:`marsecli.live.loop`) from the skeleton stream ``stream``
    (:mod:`marsecli.live.kinect_stream`), the swivel angle from the GP ``gp``, the controller's
    nominal model carrying the identified wearer of ``wearer_model`` when given; its log into
    ``out`` (with each frame's swivel angles and joints) and its stream into ``record``
    (LSL-Kinect's CSV) when given."""
    _live_times(duration, timeout, stall_s)
    number(channels, "the channel count", integer=True, min=1, max=10_000, remedy="channels")
    if side not in ("right", "left"):
        raise InputError(f"the arm is right or left, not {side}", remedy="arm")
    if not is_file(gp):
        raise InputError(f"{gp}: no swivel GP; train one with `marse train-gp`")
    wearer = _Wearer.read(wearer_model)
    source = KinectSource(Path(gp), stream, channels, side, timeout, stall_s)
    settings = LiveSettings(duration=duration, margin_s=KINECT_MARGIN_S)
    streams = {"skeleton": stream}
    return _session(
        arm, source, controller, settings, out, record, streams, settings.margin_s, wearer
    )


@dataclass(frozen=True)
class _Wearer:
    """The identified wearer of the controllers' nominal model (joint → inertia; None: the
    arm's own) and its file's provenance records (``{"path", "sha256"}``, taken as it is read)."""

    inertias: dict | None = None
    inputs: tuple = ()

    @classmethod
    def read(cls, path: Path | None) -> "_Wearer":
        """The wearer TOML at ``path`` (``marse identify``) read and checked, refused in one
        line before any stream opens; none without a path."""
        if path is None:
            return cls()
        records = tuple(input_records([Path(path)])) if is_file(path) else ()
        return cls(read_wearer_model(Path(path)), records)


def _live_times(duration: float | None, timeout: float, stall_s: float) -> None:
    """Refuse a live session's length beyond :data:`LONGEST_S` (its reference is reserved in
    shared memory for the whole length before it starts), and a stream timeout or stall that is
    not a positive number of seconds (a negative timeout would wait for ever)."""
    if duration is not None:
        number(duration, "the duration (s)", above=0.0, remedy="duration")
        if duration > LONGEST_S:
            raise InputError(
                f"the duration must be at most {LONGEST_S:g} s, not {duration:g}: the session's "
                f"reference is reserved in shared memory for its whole length before it starts "
                f"({3 * N_JOINTS * 8:d} kB per second)",
                remedy="duration",
            )
    number(timeout, "the stream timeout (s)", above=0.0, max=600.0, remedy="timeout")
    number(stall_s, "the stall (s)", above=0.0, max=60.0, remedy="stall")


def _replay_times(duration: float | None, linger: float, wait: float) -> None:
    """Refuse a replay's length, linger or wait for consumers that is not a finite number of
    seconds (positive, but a linger of 0), each at most an hour."""
    if duration is not None:
        number(duration, "the duration (s)", above=0.0, remedy="duration")
    number(linger, "the linger (s)", min=0.0, max=3600.0, remedy="linger")
    number(wait, "the wait for consumers (s)", above=0.0, max=3600.0, remedy="wait")


def _session(
    arm: Arm,
    source: Source,
    controller: str,
    settings: LiveSettings,
    out: Path | None,
    record: Path | None,
    streams: dict[str, str],
    delay: float,
    wearer: _Wearer,
) -> LiveResult:
    """Run the loop on ``source`` with ``controller``, the operator told how it goes (stderr);
    the result, the log written to ``out``. The planner records the streams into a temporary of
    this command's outputs, committed with them (never when the session fails or is stopped)."""
    record = None if record is None else Path(record)
    operator = Operator(list(streams.values()), settings.duration, source.pose)
    with _recording(record, isinstance(source, MyoSource)) as into:
        log = run_live(
            arm,
            source,
            controller,
            settings,
            record=into,
            wearer=wearer.inertias,
            operator=operator,
        )
        if record is not None and (log.record_error or log.recorded is None):
            raise InputError(log.record_error or f"{record}: the live planner ended unrecorded")
    if not len(log.q_ref):
        log = dataclasses.replace(log, cause=_before_first_row(log))
    result = {
        "ticks": log.timing,
        "delay_s": round(delay, 3),
        "reference_held_ticks": int(log.held.sum()),
        "projected_samples": log.feed.get("projected", 0),
        "protective_stop_s": log.stop_at,
        "stop_cause": log.cause,
        "events": dict(Counter(code for _, code, _, _ in log.events)),
    }
    frames = log.feed.get("frames")
    if frames is not None:
        result["frames"] = len(frames["t"])
        result["frame_counts"] = log.feed.get("counts", {})
    if wearer.inputs:
        result["wearer_model"] = wearer.inputs[0]["path"]
    if out is not None:
        _write_log(Path(out), log, controller, streams, result, frames, wearer)
        result["out"] = str(out)
    if record is not None:
        result["recorded"] = log.recorded or [record.name]
        result["record"] = str(record)
    return LiveResult(**result)


def _before_first_row(log: LiveLog) -> str:
    """What ended a session before its first tick, and why no reference row had come where
    the feed can say (a Kinect's frames: none kept, or none with a feasible swivel angle)."""
    frames = log.feed.get("frames")
    why = ""
    if frames is not None:
        kept = len(frames["t"])
        why = (
            f" (none of its {kept} kept frames has a feasible swivel angle in the exercise limits)"
            if kept
            else " (no skeleton frame was kept: see the log's frame counts)"
        )
    return f"{log.cause}, before the reference's first row{why}: the arm was never driven"


def _recording(record: Path | None, folder: bool) -> contextlib.AbstractContextManager:
    """The temporary folder or file the session's streams are recorded into (None: none)."""
    if record is None:
        return contextlib.nullcontext(None)
    return atomic_dir(record) if folder else atomic_path(record)


def _write_log(
    out: Path,
    log: LiveLog,
    controller: str,
    streams: dict,
    result: dict,
    frames: dict | None,
    wearer: _Wearer,
) -> None:
    """The session's log (``contracts.LIVE``; docs/artifacts.md), with the wearer model's path
    and hash when one was given (``wearer_model``, ``wearer_model_sha256``)."""
    n = len(log.q_ref)
    data = {
        "t": np.arange(n) * 1e-3,
        "q_ref": log.q_ref,
        "dq_ref": log.dq_ref,
        "q": log.q,
        "q_meas": log.q_meas,
        "tau_cmd": log.tau,
        "held": log.held.astype(np.int8),
        "supervisor_mode": log.mode,
    }
    units = {
        "t": "s (from the recording's start)",
        "q_ref": "rad",
        "dq_ref": "rad/s",
        "q": "rad",
        "q_meas": "rad",
        "tau_cmd": "N m",
        "held": "1 where the reference held its last row (the streams late)",
        "supervisor_mode": "0 run, 1 protective stop, 2 hold",
    }
    if frames is not None:
        data.update({f"frames/{key}": value for key, value in frames.items()})
        units.update(_FRAME_UNITS)
    attrs = {
        **result,
        "controller": controller,
        "limits": LIVE_LIMITS,
        "streams": streams,
        "event_log": [[float(t), code, int(j) + 1, float(v)] for t, code, j, v in log.events],
        "wearer_model": wearer.inputs[0]["path"] if wearer.inputs else None,
        "wearer_model_sha256": wearer.inputs[0]["sha256"] if wearer.inputs else None,
    }
    artifact = Artifact(LIVE.schema, data, units, attrs=attrs, inputs=list(wearer.inputs))
    write_artifact(out, artifact)


_FRAME_UNITS = {
    "frames/t": "s (from the first solved frame)",
    "frames/psi_measured": "rad (the skeleton's swivel angle)",
    "frames/psi_gp": "rad (the swivel GP's estimate)",
    "frames/psi_std": "rad (the GP's standard deviation)",
    "frames/solved": "1 where the frame was solved, 0 where no swivel angle is feasible",
    "frames/psi": "rad (the GP's estimate projected onto the feasible interval; NaN: skipped)",
    "frames/q": "rad (human-like IK; NaN where skipped)",
}


def replay_session(
    path: Path,
    names: dict[str, str],
    *,
    session: str | None = None,
    duration: float | None = None,
    linger: float = 1.0,
    order: str = "wxyz",
    wait: float = 120.0,
) -> ReplayResult:
    """Publish the Myo recording at ``path`` (any layout ingest reads) as LSL streams
    (:mod:`marsecli.live.replay`)."""
    _replay_times(duration, linger, wait)
    recording = read_session(Path(path), session=session)
    missing = [band for band in recording.bands if recording.bands[band].quat is None]
    if missing:
        raise InputError(f"{path}: no orientation stream for the {', '.join(missing)} armband")
    return replay(myo_tracks(recording, names, order), duration, linger, wait)


def replay_kinect(
    path: Path,
    stream: str = LSL_KINECT.name,
    *,
    read: ReadOptions | None = None,
    duration: float | None = None,
    linger: float = 1.0,
    wait: float = 120.0,
) -> ReplayResult:
    """Publish the Kinect recording at ``path`` (any layout ingest reads) as an LSL-Kinect
    skeleton stream (:mod:`marsecli.live.replay`)."""
    _replay_times(duration, linger, wait)
    read = read or ReadOptions()
    frames = read_kinect(Path(path), read)
    return replay([kinect_track(frames, read.arm, stream)], duration, linger, wait)


def is_kinect_recording(path: Path, side: str = "right") -> bool:
    """Whether ``path`` is a file in a Kinect layout ``ingest kinect`` recognises by its content
    (else it is taken for a Myo recording)."""
    if not is_file(path):
        return False
    try:
        recognise(Path(path), side)
    except InputError:
        return False
    return True
