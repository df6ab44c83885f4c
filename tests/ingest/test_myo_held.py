"""Sample-and-hold rows (the UCI "EMG data for gestures" layout: a row every millisecond over a
slower signal): detected, said, and read as the real samples at their measured rate."""

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.ingest.myo import read_session
from marsecli.ingest.myo_held import find_hold
from tests.wrist.real_layouts import write_uci_series


def test_held_rows_are_read_as_the_real_samples_at_their_measured_rate(tmp_path):
    truth = write_uci_series(tmp_path / "1_raw_data_13-12_22.03.16.txt", np.random.default_rng(1))
    rec = read_session(tmp_path)
    band = rec.bands["forearm"]
    np.testing.assert_array_equal(band.emg, truth["samples"])
    # Each sample is held 5-15 rows at 1 ms: about 100 Hz, measured over the stamps.
    samples = len(truth["samples"])
    assert band.emg_clock.rate == pytest.approx((samples - 1) / (truth["rows"] / 1000), rel=0.02)
    assert 70 < band.emg_clock.rate < 200
    said = " ".join(band.notes)
    assert "sample-and-hold" in said and f"the {samples} real samples" in said
    assert f"{truth['rows'] - samples} of {truth['rows']} rows repeat" in said
    # Each real sample keeps its own class: the labelled runs hold the written classes.
    t, uci = band.emg_t, {0: 1, 1: 3, 2: 4, 3: 5, 4: 6}  # movement index -> UCI class number
    for start, end, c in zip(*rec.labels, strict=True):
        inside = (t >= start) & (t <= end)
        assert set(truth["classes"][inside]) == {uci[int(c)]}


def test_fast_rows_that_do_not_repeat_are_still_refused(tmp_path):
    rng = np.random.default_rng(2)
    truth = write_uci_series(tmp_path / "1_raw_data.txt", rng)
    text = (tmp_path / "1_raw_data.txt").read_text().splitlines()
    rows = [text[0]] + [  # one row per real sample, stamped every millisecond
        f"{k + 1}\t" + "\t".join(f"{v * 1e-5:g}" for v in x) + f"\t{c}"
        for k, (x, c) in enumerate(zip(truth["samples"], truth["classes"], strict=True))
    ]
    (tmp_path / "1_raw_data.txt").write_text("\n".join(rows) + "\n")
    with pytest.raises(InputError, match=r"advance 1 ms per sample.*held or resampled"):
        read_session(tmp_path)


def test_a_hold_needs_most_rows_repeated_and_rows_faster_than_the_rate():
    x = np.repeat(np.arange(50.0)[:, None], 8, 1)
    held = np.repeat(x, 10, axis=0)
    t = np.arange(len(held)) * 1e-3
    hold = find_hold(held, t, 200.0)
    assert hold is not None and hold.samples == 50 and hold.longest == 10
    assert hold.rate == pytest.approx(49 / 0.49)
    assert find_hold(x, np.arange(50) * 1e-3, 200.0) is None  # fast, never repeated
    assert find_hold(held, np.arange(len(held)) * 5e-3, 200.0) is None  # rows at the rate
