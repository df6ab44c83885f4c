"""Hudgins' time-domain features against a hand computation on a tiny signal."""

import numpy as np

from marsecli.wrist.td import td_features


def test_mav_wl_zc_ssc_of_a_tiny_signal_by_hand():
    x = np.array([3.0, -2.0, -1.0, 4.0, 4.0, -5.0])
    emg = np.stack([x, 10 * x], axis=1)  # a second channel ten times larger
    got = td_features(emg, [0], 6, threshold=2.0)
    # MAV: (3+2+1+4+4+5)/6 = 19/6; WL: 5+1+5+0+9 = 20.
    # ZC: 3→-2 (|Δ|=5 ≥ 2) yes, -2→-1 no sign change, -1→4 (5) yes, 4→4 no, 4→-5 (9) yes: 3.
    # SSC at -2 (Δ left -5, right -1: product 5 > 0, max 5 ≥ 2) yes; at -1 (1, -5) no;
    # at 4 (5, 0) no; at 4 (0, 9) no: 1.
    np.testing.assert_allclose(got[0, :4], [19 / 6, 20, 3, 1])
    # ×10: MAV and WL scale, the counts do not (every |Δ| already passes the threshold).
    np.testing.assert_allclose(got[0, 4:], [190 / 6, 200, 3, 1])


def test_the_threshold_drops_small_crossings_and_slope_changes():
    x = np.array([1.0, -1.0, 1.0, -1.0])[:, None].repeat(8, 1)
    loose, strict = td_features(x, [0], 4, 1.0), td_features(x, [0], 4, 3.0)
    assert loose[0, 2] == 3 and loose[0, 3] == 2  # |Δ| = 2 ≥ 1
    assert strict[0, 2] == 0 and strict[0, 3] == 0  # |Δ| = 2 < 3


def test_windows_start_where_asked():
    x = np.arange(20.0)[:, None].repeat(8, 1) - 10
    got = td_features(x, [0, 5, 10], 5)
    np.testing.assert_allclose(got[:, 0], [np.abs(x[s : s + 5, 0]).mean() for s in (0, 5, 10)])
    np.testing.assert_allclose(got[:, 1], 4.0)  # WL of a unit ramp over 5 samples
