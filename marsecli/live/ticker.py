"""A 1 kHz schedule on the monotonic clock, and what it kept of each tick.

Tick ``k`` owns the slot ``[start + k·T, start + (k + 1)·T)`` (T the period, 1 ms).
:meth:`Ticker.wait` sleeps until :data:`SPIN_NS` before the slot opens (``time.sleep`` overshoots
by up to a scheduler tick), then spins on ``time.perf_counter_ns`` to it; :meth:`Ticker.done`
marks the tick's control output published (the torque applied, its reference and state rows in
the outlets' buffer). The tick's **lateness** is how long after its slot's end that came (zero
when within the slot); a **deadline miss** is a tick with lateness above zero. A late tick
delays the next ones' starts, never their slots: lateness is measured against the fixed grid, so
a stall counts once for every slot it overruns.
"""

import os
import time

import numpy as np

__all__ = ["FINISH_BINS_MS", "SPIN_NS", "Ticker", "keep_off_loop_core", "loop_core"]

#: Histogram edges of when a tick's output was published, ms after its slot opened (past 1: late).
FINISH_BINS_MS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 5.0, np.inf)
#: The loop wakes this long before a slot opens and spins the rest, ns. Not longer: a FIFO
#: thread busy beyond the kernel's real-time budget (``sched_rt_runtime_us``) is stopped for the
#: rest of the budget's period (measured: 0.8 ms of spin on top of a tick's 0.3 ms of work gives
#: stalls of 50 ms; 0.3 ms none).
SPIN_NS = 300_000


def loop_core() -> int | None:
    """The core the 1 kHz loop ticks on: the last this process may use; None where it may use
    only one (or the system does not say)."""
    try:
        cores = sorted(os.sched_getaffinity(0))
    except (OSError, AttributeError):
        return None
    return cores[-1] if len(cores) > 1 else None


def keep_off_loop_core(pid: int = 0) -> int | None:
    """Keep process ``pid`` (0: this thread) off :func:`loop_core`, so that its work never
    delays a tick (the planner; the threads liblsl starts in the loop's process); the loop's
    core, or None where there is none or the system refuses."""
    core = loop_core()
    if core is None:
        return None
    try:
        os.sched_setaffinity(pid, os.sched_getaffinity(0) - {core})
    except OSError:
        return None
    return core


class Ticker:
    """Ticks every ``period`` s from :meth:`start`, for at most ``ticks`` ticks (module docstring).
    Each tick's publication time is kept in a preallocated array: nothing allocates per tick."""

    def __init__(self, ticks: int, period: float = 1e-3) -> None:
        self.period = period
        self._period_ns = round(period * 1e9)
        self._finish = np.zeros(ticks, np.int64)  # ns after the slot opened
        self._finish.fill(0)  # touched now, not as the ticks run
        self._ticks = 0
        self._origin = 0
        self._counted = self._missed = 0  # ticks looked at by :meth:`misses`, misses among them

    def start(self) -> None:
        self._origin = time.perf_counter_ns()

    def wait(self, k: int) -> None:
        """Block until tick ``k``'s slot opens."""
        due = self._origin + k * self._period_ns
        ahead = due - time.perf_counter_ns() - SPIN_NS
        if ahead > 0:
            time.sleep(ahead * 1e-9)
        while time.perf_counter_ns() < due:
            pass

    def done(self, k: int) -> None:
        """Tick ``k``'s output is published."""
        self._finish[k] = time.perf_counter_ns() - self._origin - k * self._period_ns
        self._ticks = k + 1

    @property
    def ticks(self) -> int:
        """Ticks published so far."""
        return self._ticks

    def misses(self) -> int:
        """Deadline misses so far, counted on from the last call (cheap at any rate)."""
        new = self._finish[self._counted : self._ticks]
        self._missed += int(np.count_nonzero(new > self._period_ns))
        self._counted = self._ticks
        return self._missed

    def summary(self) -> dict:
        """Ticks, deadline misses, the p99 and largest lateness (ms), the p50, p99 and latest
        publication (ms after the slot opened) and their histogram (module docstring)."""
        finish = self._finish[: self._ticks] * 1e-6
        period = 1e3 * self.period
        late = np.maximum(finish - period, 0.0)
        counts, _ = np.histogram(finish, bins=FINISH_BINS_MS)
        edges = zip(FINISH_BINS_MS[:-1], FINISH_BINS_MS[1:], counts, strict=True)

        def ms(values, q: float) -> float:
            return round(float(np.percentile(values, q)), 3) if len(values) else 0.0

        return {
            "ticks": self._ticks,
            "deadline_misses": int(np.count_nonzero(late)),
            "lateness_ms_p99": ms(late, 99),
            "lateness_ms_max": ms(late, 100),
            "publish_ms_p50": ms(finish, 50),
            "publish_ms_p99": ms(finish, 99),
            "publish_ms_max": ms(finish, 100),
            "publish_ms_histogram": {f"{a:g}-{b:g}": int(c) for a, b, c in edges},
        }
