"""What the live loop tells its operator (marsecli/live/operator.py): the countdown, then
"calibrated", then status lines, at most one every QUIET_TICKS where a line cannot be rewritten
in place (a pipe, a log, this test's capture), in place on a terminal."""

import contextlib
import io

from marsecli.live.operator import QUIET_TICKS, REFRESH_TICKS, Operator
from marsecli.safety.modes import Mode


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _session(err: io.StringIO) -> str:
    operator = Operator(["myo-upperarm", "myo-forearm"], 12.0, "calibration pose")
    with contextlib.redirect_stderr(err):
        operator.wait()
        operator.waiting(opened=True)
        operator.calibrated()
        for ticks in range(REFRESH_TICKS, 12_001, REFRESH_TICKS):
            operator.status(ticks, 2, Mode.RUN)
        operator.end(12_001, 3, Mode.HOLD)
    return err.getvalue()


def test_a_pipe_gets_the_countdown_and_a_status_line_every_few_seconds():
    lines = _session(io.StringIO()).splitlines()
    assert lines[0] == "hold the calibration pose in 3…"
    assert lines[1] == "streams open (myo-upperarm, myo-forearm): calibrating"
    assert lines[2] == "calibrated: the loop starts"
    status = lines[3:]
    assert len(status) == len(range(REFRESH_TICKS, 12_001, QUIET_TICKS)) + 1  # and the last
    assert status[0] == (
        "live: myo-upperarm, myo-forearm · 500 ticks · deadline misses 2 · supervisor running"
        " · 0.5 s of 12 s"
    )
    last = "live: myo-upperarm, myo-forearm · 12001 ticks · deadline misses 3"
    assert status[-1].startswith(last)
    assert "supervisor on the brakes" in status[-1]
    assert "\r" not in "".join(lines)


def test_a_terminal_gets_one_status_line_rewritten_in_place():
    text = _session(_Terminal())
    *_, running, last = text.split("\n")[:-1]
    refreshes = running.split("\r")[1:]
    assert len(refreshes) == 12_000 // REFRESH_TICKS
    assert refreshes[-1].startswith("live: myo-upperarm, myo-forearm · 12000 ticks")
    assert last.startswith("live: myo-upperarm, myo-forearm · 12001 ticks")
