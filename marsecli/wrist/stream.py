"""Streaming wrist estimation (Fig. 5.4 online): raw forearm EMG in, one movement class and the
wrist angles δ out per window increment, with the same features as ingest
(:func:`~marsecli.wrist.emg.window_features`, :func:`~marsecli.wrist.emg.feature_pairs`)."""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.wrist.cnn import WristCnn
from marsecli.wrist.emg import feature_pairs, window_features
from marsecli.wrist.estimator import A1, A2, Admittance

__all__ = ["WristClassifier", "WristStream"]


@dataclass(frozen=True)
class WristClassifier:
    """A trained CNN with the feature pair it reads and the EMG windows it was trained on:
    ``window`` samples, one every ``step``."""

    model: WristCnn
    pair: str
    window: int
    step: int


class WristStream:
    """``push(samples)`` with any number of new 8-channel samples returns, for every window
    completed (``window`` samples, every ``step``), its class and δ after it, as (classes (k,),
    δ (k, 3)). The first window only primes the pair (its predecessor is needed)."""

    def __init__(
        self, model: WristCnn, pair: str, window: int, step: int, rate: float, a1=A1, a2=A2
    ) -> None:
        self.model, self.pair, self.window, self.step = model, pair, window, step
        self.filter = Admittance(step / rate, a1, a2)
        self._buffer = np.zeros((0, 8))
        self._previous: tuple[NDArray, NDArray] | None = None
        self._next_end = window  # samples needed in the buffer for the next window

    def push(self, samples: NDArray) -> tuple[NDArray, NDArray]:
        self._buffer = np.concatenate([self._buffer, np.asarray(samples, float).reshape(-1, 8)])
        inputs = []
        while len(self._buffer) >= self._next_end:
            chunk = self._buffer[self._next_end - self.window : self._next_end]
            mav, wl = window_features(chunk, self.window, self.window)
            if self._previous is not None:
                pairs = feature_pairs(
                    np.vstack([self._previous[0], mav]), np.vstack([self._previous[1], wl])
                )
                inputs.append(pairs[self.pair][0])
            self._previous = (mav, wl)
            self._next_end += self.step
        drop = self._next_end - self.window  # samples no later window needs
        self._buffer, self._next_end = self._buffer[drop:], self._next_end - drop
        if not inputs:
            return np.zeros(0, np.int64), np.zeros((0, 3))
        classes = self.model.predict(np.array(inputs))
        return classes, np.array([self.filter.update(int(c)) for c in classes])
