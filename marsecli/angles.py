"""Angles on the circle: wrapping and the RMS of angular differences."""

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["wrap", "wrapped_rms"]


def wrap(angle: ArrayLike) -> np.ndarray:
    """Angles mapped to (−π, π]."""
    return np.angle(np.exp(1j * np.asarray(angle, float)))


def wrapped_rms(a: ArrayLike, b: ArrayLike) -> float:
    """RMS of the wrapped differences a − b, rad."""
    return float(np.sqrt(np.mean(wrap(np.asarray(a, float) - np.asarray(b, float)) ** 2)))
