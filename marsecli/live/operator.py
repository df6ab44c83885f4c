"""What the live loop tells its operator, on stderr (a command's result stays on stdout): while it
waits for its streams, a countdown to the pose the session starts from ("hold the calibration
pose in 3… 2… 1…"), then "calibrated" once the reference's first row has come; while it ticks,
one status line (streams, ticks, deadline misses, the supervisor's mode, elapsed of the
session's length).

The loop asks for a status every :data:`REFRESH_TICKS` ticks and the line costs one short write:
on a terminal it is rewritten in place (a carriage return); on any other stream (a pipe, a log
file, a test's capture) a line is written only every :data:`QUIET_TICKS` ticks, and once at the
end, so that logs stay short."""

import sys
import time

from marsecli.safety.modes import Mode

__all__ = ["COUNTDOWN_S", "QUIET_TICKS", "REFRESH_TICKS", "Operator"]

#: The countdown to the pose, s (one number a second).
COUNTDOWN_S = 3
#: How often the loop refreshes its status, ticks (0.5 s at 1 kHz).
REFRESH_TICKS = 500
#: How often a status line is written where it cannot be rewritten in place, ticks (5 s).
QUIET_TICKS = 5000

_MODES = {Mode.RUN: "running", Mode.STOP: "protective stop", Mode.HOLD: "on the brakes"}


class Operator:
    """The operator's lines for a session on ``streams`` (their names) lasting ``duration`` s
    (None: until a stream stops), the pose held while it waits described by ``pose``."""

    def __init__(self, streams: list[str], duration: float | None, pose: str) -> None:
        self.streams, self.duration, self.pose = ", ".join(streams), duration, pose
        self._start = 0.0
        self._count = 0  # the countdown's last number written (0: done)
        self._opened = False  # the streams' opening said
        self._open = False  # a line written without its end
        self._last = -QUIET_TICKS

    def wait(self) -> None:
        """The wait for the streams begins: the countdown's first words."""
        self._start, self._count = time.monotonic(), COUNTDOWN_S
        self._write(f"hold the {self.pose} in {COUNTDOWN_S}…")

    def waiting(self, opened: bool) -> None:
        """Called while the loop waits (often): the countdown's next number when due; the
        streams' opening said once (``opened``)."""
        due = COUNTDOWN_S - int(time.monotonic() - self._start)
        if self._count and due < self._count:
            self._count = max(due, 0)
            self._write(f" {due}…" if due > 0 else " now\n")
        if opened and not self._opened:
            self._opened, self._count = True, 0
            self._line_of_its_own(f"streams open ({self.streams}): calibrating")

    def calibrated(self) -> None:
        """The reference's first row has come: the loop starts."""
        self._count = 0
        self._line_of_its_own("calibrated: the loop starts")

    def status(self, ticks: int, misses: int, mode: int) -> None:
        """The session's status after ``ticks`` ticks (``misses`` deadline misses, the
        supervisor's ``mode``): rewritten in place on a terminal, else every
        :data:`QUIET_TICKS`."""
        if _terminal():
            self._write(f"\r{self._status(ticks, misses, mode)}\x1b[K")
        elif ticks - self._last >= QUIET_TICKS:
            self._last = ticks
            self._write(f"{self._status(ticks, misses, mode)}\n")

    def end(self, ticks: int, misses: int, mode: int) -> None:
        """The session's last status, on a line of its own."""
        self._line_of_its_own(self._status(ticks, misses, mode))

    def close(self) -> None:
        """End a line left open (before an error line or the result)."""
        if self._open:
            self._write("\n")

    def _status(self, ticks: int, misses: int, mode: int) -> str:
        length = "until a stream stops" if self.duration is None else f"of {self.duration:g} s"
        return (
            f"live: {self.streams} · {ticks} ticks · deadline misses {misses} · "
            f"supervisor {_MODES.get(mode, str(mode))} · {ticks * 1e-3:.1f} s {length}"
        )

    def _line_of_its_own(self, text: str) -> None:
        self.close()
        self._write(f"{text}\n")

    def _write(self, text: str) -> None:
        stream = sys.stderr
        stream.write(text)
        stream.flush()
        self._open = not text.endswith("\n")


def _terminal() -> bool:
    """Whether stderr is a terminal (a line can be rewritten in place)."""
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty and isatty())
