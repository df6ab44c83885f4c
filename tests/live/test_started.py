"""The live loop's wait for its planner: a planner that ends with an error is reported by that
error, even when the message reaches the queue only after the planner has gone."""

from queue import Empty

import pytest

from marsecli.errors import InputError
from marsecli.live.planner import started


class _LateQueue:
    """A queue whose one message arrives on the second read (a dead process's feeder flushing)."""

    def __init__(self) -> None:
        self.reads = 0

    def get(self, timeout: float) -> tuple[str, str]:
        self.reads += 1
        if self.reads == 1:
            raise Empty
        if self.reads == 2:
            return "error", "no stream named upperarm-EMG"
        raise Empty


class _Ended:
    def is_alive(self) -> bool:
        return False


class _NotReady:
    ready = 0


def test_an_ended_planners_late_error_is_the_reason_given():
    with pytest.raises(InputError, match="no stream named upperarm-EMG"):
        started(_Ended(), _LateQueue(), _NotReady(), 5.0, "waiting")
