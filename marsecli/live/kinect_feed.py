"""The Kinect loop's feed (:mod:`marsecli.live.planner`): an LSL-Kinect skeleton stream
(:data:`~marsecli.live.lsl.LSL_KINECT`) through the swivel GP and the human-like IK
(:class:`~marsecli.live.kinect_stream.KinectStream`), recorded as LSL-Kinect's own CSV
(:func:`~marsecli.live.record.write_skeleton`)."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.live.kinect_stream import KinectStream, arm_channels, skeleton_frames
from marsecli.live.lsl import LSL_KINECT, StreamSpec
from marsecli.live.lsl_input import StreamInputs
from marsecli.live.planner import NO_ROWS
from marsecli.robot.arm import Arm

__all__ = ["KinectFeed", "KinectSource"]


@dataclass(frozen=True)
class KinectSource:
    """The skeleton stream (its name, channel count; LSL-Kinect's by default), the tracked
    ``arm`` (right or left), the swivel GP ``gp``, how long to wait for the stream and how long
    it may be silent (s)."""

    gp: Path
    stream: str = LSL_KINECT.name
    channels: int = LSL_KINECT.channels
    arm: str = "right"
    timeout: float = 5.0
    stall_s: float = 0.5
    waiting: str = "check that the skeleton stream flows with a body in view"
    pose: str = "starting pose (in the Kinect's view, the arm within the exercise's reach)"

    @property
    def spec(self) -> StreamSpec:
        return StreamSpec(self.stream, LSL_KINECT.kind, self.channels, LSL_KINECT.rate)

    def open(self, arm: Arm, limits: str) -> "KinectFeed":
        return KinectFeed(self, arm, limits)


class KinectFeed:
    """The stream opened, its arm's channels found by their labels, the reference built."""

    def __init__(self, source: KinectSource, arm: Arm, limits: str) -> None:
        from marsecli.swivel.store import load_gp

        model, _ = load_gp(Path(source.gp))
        self.inputs = StreamInputs({"skeleton": source.spec}, source.timeout, source.stall_s)
        self.labels = self.inputs.infos["skeleton"].get_channel_labels()
        self.channels = arm_channels(self.labels, source.arm)
        self.stream = KinectStream(arm, model, source.arm, limits)

    def poll(self) -> tuple[NDArray, NDArray, NDArray]:
        """The new skeleton samples through the stream: its new rows (q, q̇, q̈)."""
        chunks: list[tuple[NDArray, NDArray]] = []
        self.inputs.poll(lambda _, t, values: chunks.append((t, values)))
        rows = [self.stream.push(skeleton_frames(t, v, self.channels)) for t, v in chunks]
        if not rows:
            return NO_ROWS
        return tuple(np.vstack([r[k] for r in rows]) for k in range(3))

    def fault(self) -> str | None:
        return self.inputs.fault()

    def close(self) -> None:
        self.inputs.close()

    def summary(self) -> dict:
        return {
            "projected": self.stream.projected,
            "frames": self.stream.frames(),
            "counts": self.stream.counts,
        }

    def record(self, path: Path) -> list[str]:
        from marsecli.live.record import write_skeleton

        return write_skeleton(path, self.inputs.streams["skeleton"], self.labels)
