"""LSL streams in: resolved and checked before anything starts, polled without blocking, every
sample kept for the session's recording, and their faults named.

Stamps: a stream's stamps are the times its samples were taken, on the sender's clock (LSL's
``local_clock`` for a bridge or LSL-Kinect, the recording's Unix clock for ``marse replay``,
which says so in the stream's description, ``<marse><clock>unix</clock></marse>``); the live
loops compute on them, never on arrival times.

Faults (:meth:`StreamInputs.fault`): a stream that goes away (its outlet closed: the sender quit
or the device was lost) and a stream that stalls, no sample for ``stall_s`` (a drop-out longer
than the loop bridges), end the session with a protective stop.
"""

import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from marsecli.live.lsl import StreamSpec, inlet, pylsl

__all__ = ["Received", "StreamInputs"]


@dataclass
class Received:
    """Everything one stream delivered: stamps (s) and values, in arrival order."""

    spec: StreamSpec
    t: list = field(default_factory=list)
    values: list = field(default_factory=list)
    unix: bool = False  # stamps on the Unix clock (a replay) rather than LSL's
    last_arrival: float | None = None

    def arrays(self) -> tuple[NDArray, NDArray]:
        return np.asarray(self.t, float), np.asarray(self.values, float).reshape(
            -1, self.spec.channels
        )


class StreamInputs:
    """The streams ``specs`` (key → spec), each resolved within ``timeout`` s and its channel
    count checked (:func:`~marsecli.live.lsl.inlet`)."""

    def __init__(
        self, specs: dict[Hashable, StreamSpec], timeout: float = 5.0, stall_s: float = 0.5
    ) -> None:
        self.stall_s = stall_s
        self.streams: dict[Hashable, Received] = {}
        self.inlets = {}
        self.infos = {}
        for key, spec in specs.items():
            stream = inlet(spec, timeout)
            info = stream.info(timeout)
            clock = info.desc().child("marse").child_value("clock")
            self.inlets[key], self.infos[key] = stream, info
            self.streams[key] = Received(spec, unix=clock == "unix")
        self._lost: str | None = None
        self._clock = pylsl().local_clock
        self._pulled: float | None = None  # when the streams were last pulled

    def poll(self, sink: Callable[[Hashable, NDArray, NDArray], None]) -> None:
        """Pull what every stream has without waiting; hand each chunk to ``sink(key, stamps,
        values)``."""
        lsl = pylsl()
        now = self._pulled = self._clock()
        for key, stream in self.inlets.items():
            try:
                values, stamps = stream.pull_chunk(timeout=0.0, max_samples=512, as_numpy=True)
            except lsl.util.LostError:
                self._lost = self._lost or self.streams[key].spec.name
                continue
            if stamps is None or not len(stamps):
                continue
            got = self.streams[key]
            stamps, values = np.asarray(stamps, float), np.asarray(values, float)
            got.t.extend(stamps.tolist())
            got.values.extend(values)
            got.last_arrival = now
            sink(key, stamps, values)

    def fault(self) -> str | None:
        """What ends the session, in words, or None: a stream gone, or one that stalled, silent
        for ``stall_s`` when it was last pulled (the time the samples then pulled took to
        compute is not the stream's silence: what came meanwhile waits in its inlet)."""
        if self._lost:
            return f"LSL stream '{self._lost}' went away (its outlet closed)"
        now = self._pulled
        for got in self.streams.values():
            if got.last_arrival is not None and now - got.last_arrival > self.stall_s:
                return f"LSL stream '{got.spec.name}' stalled: no sample for {self.stall_s:g} s"
        return None

    def close(self) -> None:
        for stream in self.inlets.values():
            stream.close_stream()

    @staticmethod
    def unix_offset() -> float:
        """Unix time less LSL's clock, s (to write LSL-clock stamps as Unix ones)."""
        return time.time() - pylsl().local_clock()
