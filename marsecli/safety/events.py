"""The supervisor's events: their codes (:data:`EVENTS`, the stop's causes :data:`STOPS`) and
the log that records each episode's start once (:class:`EventLog`)."""

import numpy as np
from numpy.typing import NDArray

from marsecli.robot.arm import N_JOINTS

__all__ = ["BRAKED", "EVENTS", "STOPS", "Event", "EventLog"]

#: An event: (t (s), code, joint (0-based), value).
Event = tuple[float, str, int, float]

#: Events that start the protective stop.
STOPS = (
    "nonfinite",
    "position",
    "velocity",
    "tracking",
    "stale",
    "dropout",
    "external-torque",
    "model-mismatch",
    "solver-failed",
)
#: Event codes, in the order of the artifact's ``events/code``: what is logged and acted on
#: without a stop, the stop's causes, and the stop's own steps.
EVENTS = (
    "reference-clamped",
    "reference-rate-limited",
    "implausible-reading",
    "torque-clamped",
    "torque-slew-limited",
    "velocity-limited",
    "solver-fallback",
    *STOPS,
    "brake",
    "stop-complete",
)
#: Causes that also engage the holding brake of their joint at once: it is pushed, overloaded,
#: too fast, at its limit, or not seen.
BRAKED = ("external-torque", "model-mismatch", "velocity", "position", "stale")


class EventLog:
    """A trial's events (``events``, in the order logged), each episode logged at its start."""

    def __init__(self) -> None:
        self.events: list[Event] = []
        self._active: set[tuple[str, int]] = set()
        self._open: dict[str, int] = {}  # the active episodes per code

    def event(self, t: float, code: str, joint: int, value: float, active: bool) -> None:
        """Log an episode's start once; ``active`` False ends it."""
        key = (code, joint)
        if active and key not in self._active:
            self.events.append((t, code, joint, float(value)))
            self._active.add(key)
            self._open[code] = self._open.get(code, 0) + 1
        elif not active and key in self._active:
            self._active.discard(key)
            self._open[code] -= 1

    def episodes(self, t: float, code: str, flags: NDArray, values: NDArray) -> None:
        """:meth:`event` for each joint: ``flags`` (7,) whether it is active (nonzero),
        ``values`` (7,); at once when no joint's episode is active or starts (most periods)."""
        if not self._open.get(code) and not np.count_nonzero(flags):
            return
        for j in range(N_JOINTS):
            self.event(t, code, j, values[j], bool(flags[j]))
