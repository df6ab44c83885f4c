"""A stream's silence as the planner sees it (marsecli/live/lsl_input.py): the time the planner
spends on what it pulled is not the stream's silence, and a stream that is silent is a stall.
One outlet and one inlet in this process, on this machine only (marsecli/live/lsl_api.cfg)."""

import time

import pytest

from marsecli.live.lsl import LSL_KINECT, StreamSpec, pylsl
from marsecli.live.lsl_input import StreamInputs
from tests.live.conftest import name

pytestmark = pytest.mark.xdist_group("cores")

#: The stall of these tests, s.
STALL_S = 0.2


def _first(inputs: StreamInputs, outlet) -> None:
    """Push until the inlet has its first sample (a new inlet may miss the first pushes)."""
    got: list = []
    for _ in range(500):
        outlet.push_sample([0.0] * LSL_KINECT.channels)
        inputs.poll(lambda key, t, values: got.append(t))
        if got:
            return
        time.sleep(0.01)
    raise AssertionError("the inlet never received a sample")


def test_the_planners_own_work_is_not_a_stall_and_silence_is():
    lsl = pylsl()
    stream = name("silence")
    spec = StreamSpec(stream, LSL_KINECT.kind, LSL_KINECT.channels, LSL_KINECT.rate)
    info = lsl.StreamInfo(stream, spec.kind, spec.channels, spec.rate, "double64", stream)
    outlet = lsl.StreamOutlet(info)
    inputs = StreamInputs({"skeleton": spec}, timeout=10.0, stall_s=STALL_S)
    try:
        _first(inputs, outlet)

        def slow(key, t, values) -> None:  # the planner's first IK: a sample comes meanwhile
            outlet.push_sample([1.0] * LSL_KINECT.channels)
            time.sleep(2 * STALL_S)

        outlet.push_sample([0.5] * LSL_KINECT.channels)
        time.sleep(0.05)
        inputs.poll(slow)
        assert inputs.fault() is None  # what came while it computed waits in the inlet
        came: list = []
        inputs.poll(lambda key, t, values: came.append(values))
        assert came and came[0][0][0] == 1.0
        time.sleep(3 * STALL_S)  # nothing pushed: the stream is silent
        inputs.poll(lambda key, t, values: None)
        assert "stalled" in (inputs.fault() or "")
    finally:
        inputs.close()
