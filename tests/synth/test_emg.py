"""The forearm EMG model: int8 raw signal, distinct spatial patterns, fatigue."""

import numpy as np

from marsecli.synth.emg import FOREARM_MUSCLES, EmgModel
from marsecli.wrist.emg import MOVEMENTS, window_features


def _session(seed, shift=0.0, hold=800):
    labels = np.repeat(np.tile(np.arange(len(MOVEMENTS)), 3), hold)
    raw = EmgModel(FOREARM_MUSCLES, shift).raw(labels, np.random.default_rng(seed))
    return labels, raw


def test_raw_is_int8_at_realistic_levels():
    labels, raw = _session(0)
    assert raw.dtype == np.int8
    active = np.abs(raw[labels != 0].astype(float)).mean()
    rest = np.abs(raw[labels == 0].astype(float)).mean()
    assert 15 < active < 80 and rest < 6


def test_movements_have_separable_spatial_patterns():
    """A nearest-centroid classifier on MAV, trained on one session, recognises another
    session (a different electrode shift) well: the patterns are distinct but not trivial."""
    centroids = []
    labels, raw = _session(1)
    mav, _ = window_features(raw, 40, 10)
    window_label = labels[np.arange(len(mav)) * 10 + 39]
    for k in range(len(MOVEMENTS)):
        centroids.append(np.log(mav[window_label == k]).mean(0))
    labels2, raw2 = _session(2, shift=8.0)
    mav2, _ = window_features(raw2, 40, 10)
    truth = labels2[np.arange(len(mav2)) * 10 + 39]
    guess = np.argmin(((np.log(mav2)[:, None] - np.array(centroids)[None]) ** 2).sum(-1), 1)
    accuracy = (guess == truth).mean()
    assert 0.8 < accuracy < 1.0


def test_fatigue_raises_the_amplitude():
    labels = np.full(200 * 600, MOVEMENTS.index("wrist_flexion"))
    raw = EmgModel(FOREARM_MUSCLES, 0.0).raw(labels, np.random.default_rng(0)).astype(float)
    early, late = np.abs(raw[: 200 * 30]).mean(), np.abs(raw[-200 * 30 :]).mean()
    assert late > 1.1 * early
