"""Rows held by a logger over a slower EMG signal (sample-and-hold): a file stamped every
millisecond whose 8 channels change only every few rows (the UCI "EMG data for gestures" set,
Lobov et al. 2018: about 1 kHz of rows over about 100 Hz of samples).

Such a file is told by two facts together: its stamps advance less than half a sample period
per row, and most rows repeat the previous row exactly in all 8 channels (:data:`MIN_HELD`).
Each run of identical rows is one real sample, kept at its first row (stamp, label); the
stream's rate is then the real samples' rate, measured over the stamps. A file that advances
too fast without repeating rows is no hold, and the clock refuses it as before."""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["MIN_HELD", "Hold", "find_hold"]

#: Share of rows repeating their predecessor above which fast rows are a hold.
MIN_HELD = 0.5


@dataclass(frozen=True)
class Hold:
    """The real samples of a held file: ``keep`` (rows that start a run), the measured
    ``rate`` (Hz), the ``rows`` read and their rate (Hz), and the longest run."""

    keep: NDArray[np.bool_]
    rate: float
    rows: int
    row_rate: float
    longest: int

    @property
    def samples(self) -> int:
        return int(self.keep.sum())

    def note(self, name: str) -> str:
        """What the ingest says of the hold."""
        return (
            f"{name}: sample-and-hold: {self.rows - self.samples} of {self.rows} rows repeat the "
            f"previous row (rows at about {self.row_rate:.0f} Hz, runs of 1-{self.longest}); "
            f"windowed on the {self.samples} real samples at their measured rate {self.rate:.1f} Hz"
        )


def find_hold(values: NDArray, seconds: NDArray, rate: float) -> Hold | None:
    """The hold of EMG rows ``values`` (n, 8) stamped ``seconds`` (n,), or None when the rows
    advance at about ``rate`` or do not repeat (module docstring)."""
    n = len(values)
    if n < 3:
        return None
    span = float(seconds[-1] - seconds[0])
    if span <= 0 or span / (n - 1) >= 0.5 / rate:
        return None
    repeat = np.all(values[1:] == values[:-1], axis=1)
    if repeat.mean() < MIN_HELD:
        return None
    keep = np.r_[True, ~repeat]
    starts = np.flatnonzero(keep)
    runs = np.diff(np.r_[starts, n])
    kept = seconds[keep]
    measured = (len(kept) - 1) / float(kept[-1] - kept[0])
    return Hold(keep, measured, n, (n - 1) / span, int(runs.max()))
