"""EMG facts and features shared by synthesis, ingest and the classifiers (chapter 5).

The seven wrist movements of Fig. 5.5 and T5.2, and the window features MAV (5.17) and WL (5.18)
computed per channel over sliding windows, and the three feature pairs of T5.2.
"""

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "FEATURE_PAIRS",
    "MOVEMENTS",
    "feature_pairs",
    "saturated_seconds",
    "window_features",
    "window_starts",
]

#: Class order used everywhere (label k ↔ MOVEMENTS[k]).
MOVEMENTS = (
    "rest",
    "wrist_flexion",
    "wrist_extension",
    "radial_deviation",
    "ulnar_deviation",
    "pronation",
    "supination",
)
#: The feature pairs of T5.2: [WL_i, WL_{i-1}], [MAV_i, MAV_{i-1}], [WL_i, MAV_i].
FEATURE_PAIRS = ("wl_wl", "mav_mav", "wl_mav")


def window_starts(n_samples: int, length: int, step: int) -> NDArray[np.int64]:
    """First sample of every full window of ``length`` samples, every ``step`` samples."""
    if length < 2 or step < 1:
        raise ValueError("window length must be >= 2 samples and the increment >= 1")
    if n_samples < length:
        return np.empty(0, dtype=np.int64)
    return np.arange(0, n_samples - length + 1, step)


def window_features(
    emg: ArrayLike, length: int, step: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """MAV (5.17) and WL (5.18) of every window, each ``(n_windows, channels)``.

    MAV = (1/N) Σ |x_i|; WL = (1/N) Σ |x_i − x_{i−1}| over the N samples of a window (the first
    difference uses the window's own samples only).
    """
    x = np.asarray(emg, dtype=float)
    starts = window_starts(len(x), length, step)
    if len(starts) == 0:
        return np.empty((0, x.shape[1])), np.empty((0, x.shape[1]))
    # Running sums make every window O(1) and keep memory O(samples).
    zero = np.zeros((1, x.shape[1]))
    level = np.concatenate([zero, np.cumsum(np.abs(x), axis=0)])
    change = np.concatenate([zero, np.cumsum(np.abs(np.diff(x, axis=0)), axis=0)])
    mav = (level[starts + length] - level[starts]) / length
    wl = (change[starts + length - 1] - change[starts]) / length
    return mav, wl


def feature_pairs(mav: ArrayLike, wl: ArrayLike) -> dict[str, NDArray[np.float64]]:
    """The three 16-value inputs of T5.2 for windows 1…n−1 (window i with its predecessor i−1)."""
    mav, wl = np.asarray(mav, float), np.asarray(wl, float)
    return {
        "wl_wl": np.concatenate([wl[1:], wl[:-1]], axis=1),
        "mav_mav": np.concatenate([mav[1:], mav[:-1]], axis=1),
        "wl_mav": np.concatenate([wl[1:], mav[1:]], axis=1),
    }


def saturated_seconds(emg: ArrayLike, rate: float, min_run: float = 0.25) -> float:
    """Seconds spent in stretches of at least ``min_run`` s during which some channel sits on the
    int8 rails (−128 or 127): a saturated armband (too tight, or a loose electrode), whose
    features no longer follow the muscle's activity."""
    x = np.asarray(emg, float)
    railed = np.any((x <= -128) | (x >= 127), axis=1).astype(np.int8)
    edges = np.diff(np.concatenate([[0], railed, [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    runs = ends - starts
    return float(runs[runs >= min_run * rate].sum() / rate)
