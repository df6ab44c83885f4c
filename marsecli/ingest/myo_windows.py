"""EMG windows of a Myo armband: MAV (5.17) and WL (5.18) on the raw samples of one clock
segment, never across a gap, with the T5.2 pairs, labels, and the windows dropped by cause."""

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.ingest.myo_streams import ArmbandStream
from marsecli.settings import number
from marsecli.wrist.emg import feature_pairs, window_features, window_starts

__all__ = ["check_windows", "emg_windows", "segment_windows"]

#: The longest window and step, EMG samples: 10 s at the armbands' 200 Hz.
MAX_WINDOW = 2000


def check_windows(length: int, step: int) -> None:
    """Refuse a window length (at least 2 samples: WL needs a difference) or step that is not a
    whole number of EMG samples up to :data:`MAX_WINDOW`."""
    number(length, "the window (EMG samples)", integer=True, min=2, max=MAX_WINDOW, remedy="window")
    number(
        step, "the window step (EMG samples)", integer=True, min=1, max=MAX_WINDOW, remedy="step"
    )


def emg_windows(
    t: NDArray,
    emg: NDArray,
    labels: tuple[NDArray, NDArray, NDArray] | None,
    length: int,
    step: int,
) -> dict[str, NDArray]:
    """Windows of one contiguous EMG stream: end times, MAV/WL and the T5.2 pairs for windows
    1…n−1, and each window's label (−1 when a window, or its predecessor, is not inside one
    label)."""
    mav, wl = window_features(emg, length, step)
    if len(mav) < 2:
        raise InputError(f"the recording is shorter than two windows of {length} samples")
    begin = t[np.arange(len(mav)) * step]
    end = t[np.arange(len(mav)) * step + length - 1]
    label = np.full(len(mav), -1)
    if labels is not None:
        starts, ends, classes = labels
        inside = (begin[:, None] >= starts[None] - 1e-9) & (end[:, None] <= ends[None] + 1e-9)
        has = inside.any(1)
        label[has] = classes[inside[has].argmax(1)]
    pair_label = np.where(label[1:] == label[:-1], label[1:], -1)
    return {
        "t": end[1:],
        "mav": mav[1:],
        "wl": wl[1:],
        "label": pair_label,
        **feature_pairs(mav, wl),
    }


def segment_windows(
    band: ArmbandStream,
    labels: tuple[NDArray, NDArray, NDArray] | None,
    length: int,
    step: int,
) -> tuple[dict[str, NDArray] | None, dict[str, int]]:
    """Windows of one armband's EMG within each clock segment (never across a gap), with the
    first sample of each window (``start``, an index into the file's samples), and the counts
    of windows kept and dropped by cause:

    * ``crosses_gap`` — windows the samples would give if they were contiguous, less those
      that fit in a segment;
    * ``primes_pair`` — each segment's first window (it has no predecessor for T5.2's pairs);
    * ``kept`` (in the artifact), which is ``labelled`` plus ``unlabelled`` (label -1: outside
      the labels or across a label change).
    """
    starts = band.emg_clock.starts
    ends = np.r_[starts[1:], len(band.emg)]
    contiguous = len(window_starts(len(band.emg), length, step))
    parts, fitted, primes = [], 0, 0
    for a, b in zip(starts, ends, strict=True):
        n = len(window_starts(int(b - a), length, step))
        fitted += n
        if n >= 1:
            primes += 1
        if n >= 2:
            w = emg_windows(band.emg_t[a:b], band.emg[a:b], labels, length, step)
            w["start"] = a + step * np.arange(1, n)
            parts.append(w)
    kept = sum(len(p["t"]) for p in parts)
    unlabelled = sum(int((p["label"] < 0).sum()) for p in parts)
    counts = {
        "kept": kept,
        "labelled": kept - unlabelled,
        "unlabelled": unlabelled,
        "crosses_gap": contiguous - fitted,
        "primes_pair": primes,
    }
    if not parts:
        return None, counts
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}, counts
