"""A 1 kHz schedule on the monotonic clock: sleep until shortly before each tick, spin to it,
and count the ticks that end after their deadline (the next tick's start)."""

import time

import numpy as np

__all__ = ["LATE_BINS_MS", "Ticker"]

#: Histogram edges of how long each tick's work took, ms (the last bin: beyond a period).
LATE_BINS_MS = (0.0, 0.25, 0.5, 0.75, 1.0, 2.0, 5.0, np.inf)
_SPIN_S = 2e-4  # woken this long before a tick, the rest is spun


class Ticker:
    """Ticks every ``period`` s from :meth:`start`; :meth:`wait` blocks until tick ``k``
    begins, :meth:`done` records that its work ended (a miss when after tick ``k + 1``'s
    start)."""

    def __init__(self, period: float = 1e-3) -> None:
        self.period = period
        self.misses = 0
        self.ticks = 0
        self.worst = 0.0
        self._counts = np.zeros(len(LATE_BINS_MS) - 1, int)

    def start(self) -> None:
        self.origin = time.monotonic()

    def wait(self, k: int) -> None:
        due = self.origin + k * self.period
        ahead = due - time.monotonic() - _SPIN_S
        if ahead > 0:
            time.sleep(ahead)
        while time.monotonic() < due:
            pass
        self._begun = due

    def done(self, k: int) -> None:
        took = time.monotonic() - self._begun
        self.ticks += 1
        self.worst = max(self.worst, took)
        if took > self.period:
            self.misses += 1
        self._counts[np.searchsorted(LATE_BINS_MS, 1e3 * took, side="right") - 1] += 1

    def summary(self) -> dict:
        """Ticks, deadline misses, the longest tick (ms) and the histogram of tick times."""
        edges = LATE_BINS_MS
        return {
            "ticks": self.ticks,
            "deadline_misses": self.misses,
            "longest_tick_ms": round(1e3 * self.worst, 3),
            "tick_ms_histogram": {
                f"{a:g}-{b:g}": int(c)
                for a, b, c in zip(edges[:-1], edges[1:], self._counts, strict=True)
            },
        }
