"""The live loop's planner, in a process of its own beside the 1 kHz loop (two cores, and no
interpreter lock shared with the loop): it opens its **feed** (:class:`Source`, :class:`Feed`:
the Myo armbands' streams through the mirror reference, :mod:`marsecli.live.myo_feed`, or an
LSL-Kinect skeleton through the swivel GP and the human-like IK, :mod:`marsecli.live.kinect_feed`)
and polls it every :data:`POLL_S` without blocking, passes each new block of 1 kHz rows through
the supervisor's reference guard (:func:`~marsecli.safety.supervisor.safe_reference`, continued
from the last row, so a block inside the safe set comes back as given) and writes it into the
reference the loop reads, in shared memory (:class:`SharedReference`).

It tells the loop (its queue): ``("started", None)`` once the streams are open, ``("error",
text)`` when they cannot be (before the loop starts) or the feed refuses a pose, ``("fault",
text)`` when a stream goes away or stalls (:meth:`Feed.fault`), and at the end ``("done",
summary)``: the guard's events, the feed's summary, the recording's files. The loop reads
them with :func:`started` (before its first tick), :func:`fault_word` and :func:`finished`.
"""

import time
from dataclasses import dataclass
from multiprocessing.shared_memory import SharedMemory
from pathlib import Path
from queue import Empty
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.errors import InputError, MarseError
from marsecli.live.operator import Operator
from marsecli.robot.arm import N_JOINTS
from marsecli.safety.supervisor import SafetySettings, safe_reference

__all__ = [
    "NO_ROWS",
    "POLL_S",
    "Feed",
    "PlannerJob",
    "SharedReference",
    "Source",
    "fault_word",
    "finished",
    "last_word",
    "plan",
    "started",
]

#: How often the planner polls the streams, s.
POLL_S = 0.01
#: A feed's answer when no row is final yet: (q, q̇, q̈), each (0, N_JOINTS).
NO_ROWS = (np.zeros((0, N_JOINTS)),) * 3


class SharedReference:
    """A reference of ``steps`` rows at ``dt`` in shared memory: q, q̇, q̈ and the count of rows
    written (``ready``) and a fault flag, seen by both processes."""

    def __init__(self, steps: int, dt: float, name: str | None = None) -> None:
        size = (3 * steps * N_JOINTS + 2) * 8
        self.memory = SharedMemory(name=name, create=name is None, size=size)
        self.steps, self.dt = steps, dt
        buf = np.ndarray((3 * steps * N_JOINTS + 2,), float, self.memory.buf)
        self._flags = buf[-2:]
        rows = buf[:-2].reshape(3, steps, N_JOINTS)
        self.reference = Reference(rows[0], rows[1], rows[2], dt)
        if name is None:
            buf[:] = 0.0

    @property
    def ready(self) -> int:
        return int(self._flags[0])

    @ready.setter
    def ready(self, value: int) -> None:
        self._flags[0] = value

    @property
    def faulted(self) -> bool:
        return bool(self._flags[1])

    def fault(self) -> None:
        self._flags[1] = 1.0

    def close(self, unlink: bool = False) -> None:
        del self.reference, self._flags
        self.memory.close()
        if unlink:
            self.memory.unlink()


class Feed(Protocol):
    """Streams in, reference rows out: what the planner polls."""

    def poll(self) -> tuple[NDArray, NDArray, NDArray]:
        """The streams' new samples taken in: the new final rows (q, q̇, q̈) at 1 kHz."""

    def fault(self) -> str | None:
        """A stream gone or stalled, in words, or None."""

    def close(self) -> None:
        """Close the streams."""

    def summary(self) -> dict:
        """What the session's log keeps of the feed (picklable)."""

    def record(self, path: Path) -> list[str]:
        """Write what the streams delivered to ``path`` (a temporary of the command's outputs);
        the files written inside it."""


class Source(Protocol):
    """A feed's settings (picklable): how long to wait for its streams (s), what to check when
    no reference comes, the pose the wearer holds as the streams open, and how to open it
    (refused with a :class:`MarseError`)."""

    timeout: float
    waiting: str
    pose: str

    def open(self, arm, limits: str) -> Feed: ...


@dataclass(frozen=True)
class PlannerJob:
    """What the planner process needs (picklable): the arm, the feed's source, the limits and
    safety settings, the shared reference's name and size, where to record."""

    arm: object
    source: Source
    limits: str
    safety: SafetySettings
    memory: str
    steps: int
    dt: float
    record: Path | None


def plan(job: PlannerJob, queue, stop) -> None:
    """The planner process (module docstring); ends when ``stop`` is set."""
    shared = SharedReference(job.steps, job.dt, job.memory)
    try:
        feed = job.source.open(job.arm, job.limits)
    except MarseError as exc:
        queue.put(("error", str(exc)))
        shared.close()
        return
    queue.put(("started", None))
    guard = _Guard(shared, job.arm, job.limits, job.safety)
    failed = False
    while not stop.is_set():
        if not failed:
            try:
                guard.append(*feed.poll())
            except MarseError as exc:
                failed = True
                shared.fault()
                queue.put(("error" if shared.ready == 0 else "fault", str(exc)))
            fault = feed.fault()
            if fault and not failed:
                failed = True
                shared.fault()
                queue.put(("fault", fault))
        time.sleep(POLL_S)
    feed.close()
    summary = {"events": guard.events, **feed.summary(), "recorded": None}
    if job.record is not None:
        try:
            summary["recorded"] = feed.record(job.record)
        except MarseError as exc:
            summary["record_error"] = str(exc)
    queue.put(("done", summary))
    shared.close()


class _Guard:
    """New rows through the reference guard into the shared reference (module docstring)."""

    def __init__(self, shared: SharedReference, arm, limits: str, safety: SafetySettings):
        self.shared, self.arm, self.limits, self.safety = shared, arm, limits, safety
        self.events: list = []
        self._first: tuple | None = None  # a lone first row, held until the next ones come

    def append(self, q: NDArray, dq: NDArray, ddq: NDArray) -> None:
        shared = self.shared
        ref, at = shared.reference, shared.ready
        room = len(ref.q) - at
        if not len(q) or room <= 0:
            return
        if at == 0:  # the guard differentiates its block: a first row alone waits for more
            if self._first is not None:
                held = zip(self._first, (q, dq, ddq), strict=True)
                q, dq, ddq = (np.vstack(pair) for pair in held)
                self._first = None
            if len(q) < 2:
                self._first = (q, dq, ddq)
                return
        q, dq, ddq = q[:room], dq[:room], ddq[:room]
        # The last row leads the block, with the guard's own velocity after it (a difference;
        # after the first row, the reference's), so the guard continues where it was.
        lead = 1 if at else 0
        moved = (ref.q[at - 1] - ref.q[at - 2]) / ref.dt if at >= 2 else ref.dq[0]
        block = Reference(
            np.vstack([ref.q[at - lead : at], q]),
            np.vstack([np.reshape(moved, (1, N_JOINTS))[:lead], dq]),
            np.vstack([ref.ddq[at - lead : at], ddq]),
            ref.dt,
        )
        guarded, events = safe_reference(self.arm, block, self.limits, self.safety)
        shift = (at - lead) * ref.dt
        self.events += [(t + shift, *rest) for t, *rest in events]
        ref.q[at : at + len(q)] = guarded.q[lead:]
        ref.dq[at : at + len(q)] = guarded.dq[lead:]
        ref.ddq[at : at + len(q)] = guarded.ddq[lead:]
        shared.ready = at + len(q)


def started(
    planner,
    queue,
    shared: SharedReference,
    timeout: float,
    waiting: str,
    operator: Operator | None = None,
) -> str | None:
    """Wait for the planner's streams and the reference's first row, counting the ``operator``
    down to the starting pose; refuse in one line what stops them before the streams are open.
    A stream's fault once they are open (it went away or stalled before any row came) ends the
    session before its first tick: that fault, in words (None: the first row came)."""
    deadline = time.monotonic() + timeout
    opened = False
    if operator is not None:
        operator.wait()
    try:
        while shared.ready == 0:
            try:
                kind, text = queue.get(timeout=0.01)
            except Empty:
                kind, text = None, None
            if kind == "fault" and opened:
                return text
            if kind in ("error", "fault"):
                raise InputError(text)
            opened = opened or kind == "started"
            if operator is not None:
                operator.waiting(opened)
            if not planner.is_alive():
                last_word(queue)
                raise InputError("the live planner stopped before the first reference row")
            if time.monotonic() > deadline:
                raise InputError(f"no reference within {timeout:g} s: {waiting}")
    finally:
        if operator is not None:
            operator.close()
    if operator is not None:
        operator.calibrated()
    return None


def last_word(queue) -> None:
    """Raise the error a planner that has just ended sent (its queue may still be flushing)."""
    while True:
        try:
            kind, text = queue.get(timeout=1.0)
        except Empty:
            return
        if kind in ("error", "fault"):
            raise InputError(text)


def finished(planner, queue) -> dict:
    """The planner's summary once it has closed the streams and written the recording."""
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and (planner.is_alive() or not queue.empty()):
        try:
            kind, payload = queue.get(timeout=0.1)
        except Empty:
            continue
        if kind == "done":
            planner.join(timeout=5.0)
            return payload
    planner.join(timeout=1.0)
    return {}


def fault_word(queue) -> str:
    """The planner's word on its fault (it sends it as it raises the flag)."""
    try:
        _, text = queue.get(timeout=0.05)
    except Empty:
        return "the planner reports a fault"
    return text
