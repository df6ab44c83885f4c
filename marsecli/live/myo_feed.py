"""The mirror loop's feed (:mod:`marsecli.live.planner`): two Myo armbands' LSL streams (EMG
and orientation each, :func:`~marsecli.live.lsl.myo_streams`) through the streaming mirror
reference (:class:`~marsecli.live.mirror_stream.MirrorStream`), recorded in the Myo Data
Capture layout (:mod:`marsecli.live.record`)."""

from dataclasses import dataclass
from pathlib import Path

from numpy.typing import NDArray

from marsecli.live.lsl import myo_streams
from marsecli.live.lsl_input import StreamInputs
from marsecli.live.mirror_stream import BANDS
from marsecli.live.replay import QUATERNION_ORDERS
from marsecli.robot.arm import Arm

__all__ = ["MyoFeed", "MyoSource"]


@dataclass(frozen=True)
class MyoSource:
    """The armbands' streams (``names``: upperarm/forearm → LSL name prefix, their suffixes,
    quaternion ``order``), how long to wait for them and how long one may be silent (s), the
    wrist CNN ``emg``."""

    names: dict[str, str]
    emg: Path
    order: str = "wxyz"
    emg_suffix: str = "-EMG"
    orientation_suffix: str = "-Orientation"
    timeout: float = 5.0
    stall_s: float = 0.5
    waiting: str = "check that all four streams flow (both armbands' EMG and orientation)"
    pose: str = "calibration pose (the arm still, extended to the front)"

    def open(self, arm: Arm, limits: str) -> "MyoFeed":
        return MyoFeed(self, arm, limits)


class MyoFeed:
    """The streams opened and the mirror reference built from them (the planner's feed)."""

    def __init__(self, source: MyoSource, arm: Arm, limits: str) -> None:
        import torch

        from marsecli.live.mirror_stream import MirrorStream
        from marsecli.stages.emg import load_wrist_cnn

        torch.set_num_threads(1)
        cnn, pair, attrs = load_wrist_cnn(source.emg)
        self._order = QUATERNION_ORDERS[source.order]
        specs = {}
        for band in BANDS:
            for spec in myo_streams(
                source.names[band], source.emg_suffix, source.orientation_suffix
            ):
                specs[(band, spec.kind)] = spec
        self.inputs = StreamInputs(specs, source.timeout, source.stall_s)
        self.stream = MirrorStream(arm, cnn, pair, attrs["window"], attrs["step"], limits)

    def poll(self) -> tuple[NDArray, NDArray, NDArray]:
        """Every stream's new samples into the mirror reference: its new rows (q, q̇, q̈)."""
        stream = self.stream

        def sink(key, t: NDArray, values: NDArray) -> None:
            band, kind = key
            if kind == "EMG":
                stream.push_emg(band, t, values)
            else:
                stream.push_orientation(band, t, values[:, self._order])

        self.inputs.poll(sink)
        return stream.update()

    def fault(self) -> str | None:
        return self.inputs.fault()

    def close(self) -> None:
        self.inputs.close()

    def summary(self) -> dict:
        return {"projected": self.stream.projected}

    def record(self, path: Path) -> list[str]:
        from marsecli.live.record import write_capture

        return write_capture(path, self.inputs.streams, self.inputs.unix_offset(), self._order)
