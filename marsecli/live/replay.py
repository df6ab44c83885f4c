"""A recording published as LSL streams at its real rate (``marse replay --as-lsl``).

* A Myo session: each armband becomes the two streams a Myo→LSL bridge publishes
  (:func:`~marsecli.live.lsl.myo_streams`), EMG and orientation, every sample stamped with its
  time on the recording's sample clock (:mod:`marsecli.ingest.myo_clock`, Unix s), so ``marse
  live mirror`` sees the numbers ``simulate --trajectory mirror`` sees.
* A Kinect recording (any layout ``ingest kinect`` reads): LSL-Kinect's skeleton stream
  (:data:`~marsecli.live.lsl.LSL_KINECT`), one sample per frame as ``ingest kinect`` reads it,
  stamped with the frame's time (Unix s, its ``Timestamp`` channel the same in ms); the tracked
  arm's shoulder, elbow, wrist and hand at their joints' channels, every other joint not
  tracked (zeros: a reader keeps only those four), so ``marse live kinect`` sees the frames
  ``ingest kinect`` sees.

Every stream says its stamps are on the Unix clock in its description
(``<marse><clock>unix</clock></marse>``); each sample is pushed when its time comes round again.
"""

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.ingest.kinect_read import KinectFrames
from marsecli.ingest.kinect_sdk import ARM_JOINTS, JOINT_NAMES
from marsecli.ingest.myo import MyoSession
from marsecli.live.lsl import LSL_KINECT, StreamSpec, myo_streams, pylsl
from marsecli.live.results import ReplayResult

__all__ = ["QUATERNION_ORDERS", "Track", "kinect_track", "myo_tracks", "replay"]

#: Component orders of an orientation stream, and the index of x, y, z, w in each.
QUATERNION_ORDERS = {"wxyz": [1, 2, 3, 0], "xyzw": [0, 1, 2, 3]}
_TICK_S = 0.002  # how often the replay pushes what is due


@dataclass(frozen=True)
class Track:
    """One stream to publish: its spec, sample stamps (s) and values (n, channels), its
    channels' labels (none: unlabelled) and LSL channel format."""

    spec: StreamSpec
    t: NDArray
    values: NDArray
    labels: tuple[str, ...] = ()
    format: str = "float32"


def myo_tracks(session: MyoSession, names: dict[str, str], order: str = "wxyz") -> list[Track]:
    """The EMG and orientation tracks of each armband of ``session`` named in ``names``
    (armband → stream name prefix), quaternions in ``order``."""
    tracks = []
    back = np.argsort(QUATERNION_ORDERS[order])  # x, y, z, w → the stream's order
    for band, stream in session.bands.items():
        emg, orientation = myo_streams(names[band])
        tracks.append(Track(emg, stream.emg_t, stream.emg))
        tracks.append(Track(orientation, stream.imu_clock.t, stream.quat[:, back]))
    return tracks


def kinect_track(frames: KinectFrames, side: str, name: str = LSL_KINECT.name) -> Track:
    """The skeleton stream ``name`` of one arm's ``frames`` (module docstring)."""
    from marsecli.live.kinect_stream import skeleton_labels

    spec = StreamSpec(name, LSL_KINECT.kind, LSL_KINECT.channels, LSL_KINECT.rate)
    values = np.zeros((len(frames.t), spec.channels))
    values[:, 0] = frames.t * 1000.0
    for k, joint in enumerate(ARM_JOINTS):
        at = 1 + 4 * JOINT_NAMES.index(joint + side.capitalize())
        values[:, at : at + 3] = frames.positions[:, k]
        values[:, at + 3] = frames.state[:, k] / 2.0
    return Track(spec, frames.t, values, tuple(skeleton_labels()), "double64")


def replay(
    tracks: list[Track],
    duration: float | None = None,
    linger: float = 1.0,
    wait: float = 120.0,
) -> ReplayResult:
    """Publish ``tracks`` in real time from their earliest stamp, the first ``duration`` s
    (all by default), once every stream has a consumer (at most ``wait`` s: LSL gives a
    consumer only what is pushed after it connected); the outlets stay up ``linger`` s after
    the last sample (then the streams vanish, as a bridge that quits). Returns what was
    sent."""
    lsl = pylsl()
    outlets = []
    for track in tracks:
        spec = track.spec
        info = lsl.StreamInfo(
            spec.name, spec.kind, spec.channels, spec.rate, track.format, spec.name
        )
        if track.labels:
            info.set_channel_labels(list(track.labels))
        info.desc().append_child("marse").append_child_value("clock", "unix")
        outlets.append(lsl.StreamOutlet(info))
    waited = time.monotonic()
    for out in outlets:
        if not out.wait_for_consumers(max(wait - (time.monotonic() - waited), 0.0)):
            raise InputError(f"no consumer of the replay's streams within {wait:g} s")
    first = min(float(track.t[0]) for track in tracks)
    end = max(float(track.t[-1]) for track in tracks) - first
    if duration is not None:
        end = min(end, duration)
    stamps = [track.t - first for track in tracks]
    sent = [0] * len(tracks)
    origin = time.monotonic()
    while True:
        now = time.monotonic() - origin
        for k, (track, out) in enumerate(zip(tracks, outlets, strict=True)):
            due = int(np.searchsorted(stamps[k], min(now, end), side="right"))
            if due > sent[k]:
                out.push_chunk(track.values[sent[k] : due], track.t[sent[k] : due].tolist())
                sent[k] = due
        if now >= end:
            break
        time.sleep(_TICK_S)
    time.sleep(linger)
    return ReplayResult(
        streams={t.spec.name: n for t, n in zip(tracks, sent, strict=True)},
        seconds=round(end, 3),
    )
