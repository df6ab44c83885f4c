"""Hudgins' time-domain features (Hudgins, Parker & Scott 1993, "A new strategy for
multifunction myoelectric control", IEEE Trans. Biomed. Eng. 40(1):82-94), the classic
baseline of EMG pattern recognition, per channel over windows of raw samples:

* MAV = (1/N) Σ |x_i|;
* WL = Σ |x_i − x_{i−1}| (waveform length);
* ZC = #{i : x_i · x_{i+1} < 0 and |x_i − x_{i+1}| ≥ T} (zero crossings);
* SSC = #{i : (x_i − x_{i−1})(x_i − x_{i+1}) > 0 and
  max(|x_i − x_{i−1}|, |x_i − x_{i+1}|) ≥ T} (slope sign changes),

with the small threshold T (:data:`THRESHOLD`, in the signal's units) against noise."""

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["TD_FEATURES", "THRESHOLD", "td_features"]

#: ZC/SSC threshold, EMG counts (the Myo's int8 quantum is 1).
THRESHOLD = 2.0
#: Feature order of each channel block of :func:`td_features`.
TD_FEATURES = ("mav", "wl", "zc", "ssc")


def td_features(
    emg: ArrayLike, starts: ArrayLike, length: int, threshold: float = THRESHOLD
) -> NDArray[np.float64]:
    """MAV, WL, ZC, SSC (module docstring) of the windows of ``length`` samples starting at
    ``starts`` of ``emg`` (n, channels): ``(windows, 4 · channels)``, the four features of
    channel 1, then of channel 2, …"""
    x = np.asarray(emg, float)
    starts = np.asarray(starts, np.int64)
    w = x[starts[:, None] + np.arange(length)]  # (windows, length, channels)
    d = np.diff(w, axis=1)
    mav = np.abs(w).mean(1)
    wl = np.abs(d).sum(1)
    zc = ((w[:, 1:] * w[:, :-1] < 0) & (np.abs(d) >= threshold)).sum(1)
    left, right = d[:, :-1], -d[:, 1:]  # x_i − x_{i−1}, x_i − x_{i+1}
    ssc = ((left * right > 0) & (np.maximum(np.abs(left), np.abs(right)) >= threshold)).sum(1)
    return np.stack([mav, wl, zc, ssc], axis=2).reshape(len(starts), -1).astype(float)
