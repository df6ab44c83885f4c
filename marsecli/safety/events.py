"""The supervisor's events: their codes (:data:`EVENTS`, the stop's causes :data:`STOPS`) and
the log that records each episode's start once (:class:`EventLog`)."""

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

    def event(self, t: float, code: str, joint: int, value: float, active: bool) -> None:
        """Log an episode's start once; ``active`` False ends it."""
        key = (code, joint)
        if active and key not in self._active:
            self.events.append((t, code, joint, float(value)))
            self._active.add(key)
        elif not active:
            self._active.discard(key)

    def episodes(self, t: float, code: str, flags: NDArray, values: NDArray) -> None:
        """:meth:`event` for each joint: ``flags`` (7,) whether it is active, ``values`` (7,)."""
        for j in range(N_JOINTS):
            self.event(t, code, j, values[j], bool(flags[j]))
