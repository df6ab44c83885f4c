"""EMG window features against a direct computation of (5.17) and (5.18)."""

import numpy as np
import pytest

from marsecli.wrist.emg import feature_pairs, window_features, window_starts


@pytest.mark.parametrize(("length", "step"), [(40, 10), (20, 20), (7, 3)])
def test_features_match_the_definitions(length, step):
    x = np.random.default_rng(0).integers(-128, 128, (1003, 8)).astype(float)
    mav, wl = window_features(x, length, step)
    for k, start in enumerate(window_starts(len(x), length, step)):
        w = x[start : start + length]
        np.testing.assert_allclose(mav[k], np.abs(w).sum(0) / length, rtol=1e-12)
        np.testing.assert_allclose(
            wl[k], np.abs(np.diff(w, axis=0)).sum(0) / length, rtol=1e-9, atol=1e-9
        )


def test_pairs_are_current_and_previous_windows():
    mav, wl = np.arange(24.0).reshape(3, 8), -np.arange(24.0).reshape(3, 8)
    pairs = feature_pairs(mav, wl)
    assert pairs["wl_wl"].shape == (2, 16)
    np.testing.assert_array_equal(pairs["wl_wl"][0], np.r_[wl[1], wl[0]])
    np.testing.assert_array_equal(pairs["mav_mav"][1], np.r_[mav[2], mav[1]])
    np.testing.assert_array_equal(pairs["wl_mav"][0], np.r_[wl[1], mav[1]])


def test_short_recordings_have_no_windows():
    assert window_starts(10, 40, 10).size == 0
    with pytest.raises(ValueError, match="window length"):
        window_starts(100, 1, 1)
