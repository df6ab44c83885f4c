"""The sample clock of a Myo stream: the sample index at the device's rate, anchored to the
host's stamps, with the drift between them measured and the gaps where samples were lost.

Myo recorders stamp each sample with the host's receipt time of its packet: the SDK delivers
EMG in BLE notifications of two samples (pairs share a stamp, 2–4 % of stamps hold four), and
packets reach the host in bursts 1–40 ms apart. A stamp is therefore not a sample's time, only
an upper bound on it (a sample is measured before it is received). The clock used instead:

* sample ``i`` (its index ``n_i``: the row number, or a recorder's own sample counter) lies at
  ``t_i = a_s + n_i / rate`` in its clock segment ``s``;
* the offset ``o_i = stamp_i − n_i / rate`` is how far the stamp runs ahead of the index clock.
  Its suffix minimum ``m_i = min_{j ≥ i} o_j`` is the latest anchor that keeps samples ``i…``
  no later than their stamps. Receipt jitter leaves ``m`` flat (later packets come back to the
  floor latency); lost samples raise it for good. A rise of ``m`` by more than the stream's
  tolerance at one place is a **gap**: the stamps say about ``rise × rate`` samples were lost;
* each segment's anchor is ``a_s = m`` at its first sample: no sample is later than its stamp,
  and at least one sample of the segment is exactly at it (the bound is tight). Time therefore
  increases strictly, across gaps too;
* rises below the tolerance (single lost packets hidden in the jitter, or drift) accumulate in a
  segment's ``slip``: its last samples may be up to ``slip`` earlier than the stamps would put
  them. It is reported, never hidden;
* the drift is the least-squares slope of ``o`` against ``n / rate`` with one intercept per
  segment, in ppm (the host's clock against the armband's);
* a rise within the stream's last :data:`CONFIRM_S` cannot be told from the last packets'
  latency: it is left in the slip, not called a gap;
* a sample counter that skips ``k`` values is a gap of ``k − 1`` lost samples, known exactly.

Gaps split the stream into segments; windows of EMG features never cross one (see
:func:`marsecli.ingest.myo.segment_windows`). A gap longer than ``max_gap`` is refused.
"""

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError

__all__ = [
    "CONFIRM_S",
    "GAP_TOLERANCE_S",
    "UNIT_SECONDS",
    "SampleClock",
    "sample_clock",
    "stamp_seconds",
]

#: Rise of the stamps over the index clock at one place that is a gap, s (EMG: 4 samples, two
#: packets; IMU: 1.5 samples). Real receipt jitter moves the floor by well under 1 ms.
GAP_TOLERANCE_S = {"EMG": 0.02, "IMU": 0.03}
#: Stream needed after a rise for it to count as a gap (before the end of a file), s.
CONFIRM_S = 0.2
#: Seconds per stamp unit a layout may state, and the units as the terminal shows them.
UNIT_SECONDS = {"us": 1e-6, "ms": 1e-3, "s": 1.0, "ticks": 1e-7}
_SHOWN = {"us": "µs", "ms": "ms", "s": "s", "ticks": "100 ns ticks"}


@dataclass(frozen=True)
class SampleClock:
    """A stream's clock (module docstring).

    Attributes
    ----------
    t
        ``(n,)`` sample times, s (the stamps' epoch).
    segment
        ``(n,)`` segment of each sample (0, 1, …); a new segment starts after every gap.
    rate
        Samples per second of the index clock.
    anchors
        Per segment, the time of its index 0, s.
    gaps
        One record per gap: file ``line`` of the first sample after it, ``seconds`` lost,
        ``samples`` lost, ``kind`` ("stamps" or "index").
    rows_per_stamp
        How many stamps are shared by 1, 2, 4, … rows (Myo EMG: pairs, some fours).
    stamp_rate_hz
        The rate the stamps give: samples (by the index) per second of stamps, first to last.
    stamp_unit
        The stamps' unit as written (``us``, ``ms``, ``s``, ``ticks``), ``""`` without stamps.
    """

    t: NDArray[np.float64]
    segment: NDArray[np.int64]
    rate: float
    anchors: tuple[float, ...]
    slip_s: tuple[float, ...]
    drift_ppm: float
    rows_per_stamp: dict[int, int]
    tolerance_s: float
    gaps: tuple[dict, ...] = field(default_factory=tuple)
    stamp_rate_hz: float = 0.0
    stamp_unit: str = "us"

    @property
    def said(self) -> str:
        """How the clock was made, in words."""
        if not self.stamp_unit:
            return f"index at {self.rate:g} Hz (the file has no time stamps)"
        return f"index at {self.rate:g} Hz anchored to the stamps ({_SHOWN[self.stamp_unit]})"

    @property
    def lost_samples(self) -> int:
        return int(sum(g["samples"] for g in self.gaps))

    @property
    def starts(self) -> NDArray[np.int64]:
        """First sample of every segment."""
        return np.r_[0, np.flatnonzero(np.diff(self.segment)) + 1].astype(np.int64)

    def summary(self) -> dict:
        """JSON-ready description for the artifact and the terminal."""
        n = len(self.t)
        return {
            "rate_hz": self.rate,
            "stamp_rate_hz": round(self.stamp_rate_hz, 3) if self.stamp_unit else None,
            "stamps": self.stamp_unit or "none",
            "samples": n,
            "first_s": float(self.t[0]) if n else None,
            "duration_s": float(self.t[-1] - self.t[0]) if n else 0.0,
            "anchor_s": [round(a, 6) for a in self.anchors],
            "drift_ppm": round(self.drift_ppm, 1),
            "segments": len(self.anchors),
            "segment_samples": np.diff(np.r_[self.starts, n]).tolist(),
            "slip_s": [round(s, 4) for s in self.slip_s],
            "gap_tolerance_s": self.tolerance_s,
            "gaps": list(self.gaps),
            "lost_samples": self.lost_samples,
            "rows_per_stamp": {str(k): v for k, v in self.rows_per_stamp.items()},
        }


def stamp_seconds(
    path,
    stamps: NDArray,
    lines: NDArray,
    rate: float,
    unit: str | None = None,
    column: str = "timestamp",
    run: int = 20,
) -> tuple[NDArray, str]:
    """Stamps in seconds and their unit, after refusing stamps that go back: in ``unit`` when
    the layout states one (refused when they then advance less than half or more than twice
    ``1 / rate`` per row, the median over runs of ``run`` rows: rows that are not one per
    sample, or a wrong unit or rate),
    else chosen from their mean spacing (µs in the Myo SDK and myo-python, s in myo_raw; ms
    accepted)."""
    back = np.flatnonzero(np.diff(stamps) < 0)
    if len(back):
        k = int(back[0]) + 1
        raise InputError(
            f"{path}:{lines[k]}: column {column}: {stamps[k]:.16g} is before the previous "
            f"{stamps[k - 1]:.16g}; the stamps must not go back (re-export the file unsorted?)"
        )
    spacing = (stamps[-1] - stamps[0]) / max(len(stamps) - 1, 1)
    if len(stamps) >= 10 and spacing == 0:
        raise InputError(
            f"{path}:{lines[0]}: column {column}: every stamp is {stamps[0]:.16g}; the stamps "
            "must advance with the samples (is it a time column?)"
        )
    if unit is not None:
        if unit not in UNIT_SECONDS:
            raise InputError(f"{path}: [time] unit = {unit!r} is not read for Myo stamps")
        span = min(run, len(stamps) - 1)
        if span >= 1:  # the median over runs of rows: bursts and gaps left out
            spacing = float(np.median((stamps[span:] - stamps[:-span]) / span))
        fits = 0.5 / rate <= spacing * UNIT_SECONDS[unit] <= 2 / rate
        if len(stamps) >= 3 and not fits:
            raise InputError(
                f"{path}:{lines[0]}: column {column}: the stamps advance {spacing:g} "
                f"{_SHOWN[unit]} per sample, not about {1 / rate / UNIT_SECONDS[unit]:g} at "
                f"{rate:g} samples per second: its rows are not one per sample (held or "
                "resampled), or the layout's [time] unit or rate is wrong"
            )
        return stamps * UNIT_SECONDS[unit], unit
    for scale, name in ((1e-6, "us"), (1e-3, "ms"), (1.0, "s")):
        if 0.1 / rate <= spacing * scale <= 10 / rate:
            return stamps * scale, name
    if len(stamps) < 3 or spacing == 0:
        return stamps * 1e-6, "us"
    raise InputError(
        f"{path}:{lines[0]}: column {column}: the stamps advance {spacing:g} units per sample; "
        f"expected µs (Myo SDK), ms or s at about {rate:g} samples per second"
    )


def sample_clock(
    t_stamp: NDArray,
    rate: float,
    *,
    stream: str,
    lines: NDArray,
    path,
    index: NDArray | None = None,
    max_gap: float = 1.0,
    unit: str = "us",
) -> SampleClock:
    """The clock of one stream from its stamps ``(n,)`` in seconds (module docstring).

    ``index`` is the recorder's sample counter, when it writes one (default: the row number);
    ``unit`` the stamps' unit as written (``""``: the file has none, the times are the index's).
    """
    t_stamp = np.asarray(t_stamp, float)
    n = len(t_stamp)
    tolerance = GAP_TOLERANCE_S[stream]
    if index is None:
        index = np.arange(n)
    else:
        index = np.asarray(index, float)
        step = np.diff(index)
        bad = np.flatnonzero((step <= 0) | (step != np.rint(step)))
        if len(bad):
            k = int(bad[0]) + 1
            raise InputError(
                f"{path}:{lines[k]}: column index: {index[k]:g} after {index[k - 1]:g}; the "
                "sample counter must increase by whole numbers"
            )
        index = (index - index[0]).astype(np.int64)
    offset = t_stamp - index / rate
    floor = np.minimum.accumulate(offset[::-1])[::-1]
    rise = np.diff(floor)
    confirmed = (t_stamp[-1] - t_stamp[1:]) >= CONFIRM_S
    stamp_breaks = np.flatnonzero((rise > tolerance) & confirmed) + 1
    index_breaks = np.flatnonzero(np.diff(index) > 1) + 1
    clock_starts = np.r_[0, stamp_breaks].astype(np.int64)
    clock_segment = np.zeros(n, np.int64)
    clock_segment[stamp_breaks] = 1
    clock_segment = np.cumsum(clock_segment)
    anchors = floor[clock_starts]
    t = anchors[clock_segment] + index / rate
    gaps = []
    for k in np.union1d(stamp_breaks, index_breaks).astype(int):
        skipped = int(index[k] - index[k - 1] - 1)
        if k in stamp_breaks:
            # The anchors on either side are both tight: their difference is the time lost.
            lost = float(anchors[clock_segment[k]] - anchors[clock_segment[k] - 1])
            seconds = lost + skipped / rate
            samples, kind = round(lost * rate) + skipped, "stamps"
        else:
            seconds, samples, kind = skipped / rate, skipped, "index"
        if seconds > max_gap:
            raise InputError(
                f"{path}:{lines[k]}: the {stream} stamps run {seconds:.3f} s ahead of the "
                f"{rate:g} Hz sample clock here (about {samples} samples lost), more than "
                f"the longest gap allowed, {max_gap:g} s",
                remedy="max_gap",
            )
        gaps.append(
            {"line": int(lines[k]), "seconds": round(seconds, 4), "samples": samples, "kind": kind}
        )
    breaks = np.union1d(stamp_breaks, index_breaks).astype(np.int64)
    segment = np.zeros(n, np.int64)
    segment[breaks] = 1
    segment = np.cumsum(segment)
    ends = np.r_[clock_starts[1:], n] - 1
    slip = []
    for s, e in zip(clock_starts, ends, strict=True):
        # The rise over the segment, less its last CONFIRM_S (the last packets' latency).
        settled = s + np.searchsorted(t_stamp[s : e + 1], t_stamp[e] - CONFIRM_S, "right") - 1
        slip.append(float(floor[max(settled, s)] - floor[s]))
    span = float(t_stamp[-1] - t_stamp[0]) if n else 0.0
    _, runs = np.unique(t_stamp, return_counts=True)
    sizes, how_many = np.unique(runs, return_counts=True)
    return SampleClock(
        t,
        segment,
        float(rate),
        tuple(float(a) for a in anchors),
        tuple(slip),
        _drift_ppm(index / rate, offset, clock_segment),
        {int(a): int(b) for a, b in zip(sizes, how_many, strict=True)},
        tolerance,
        tuple(gaps),
        float(index[-1]) / span if span > 0 else 0.0,
        unit,
    )


def _drift_ppm(x: NDArray, offset: NDArray, segment: NDArray) -> float:
    """Least-squares slope of ``offset`` against ``x``, one intercept per segment, in ppm."""
    counts = np.bincount(segment)
    mean_x = np.bincount(segment, x) / counts
    mean_o = np.bincount(segment, offset) / counts
    dx, do = x - mean_x[segment], offset - mean_o[segment]
    denominator = float(dx @ dx)
    return float(dx @ do / denominator * 1e6) if denominator > 0 else 0.0
