"""The schedule's deadline misses as marsecli/live/ticker.py defines them: lateness against the
fixed 1 ms slot grid."""

import time

from marsecli.live.ticker import FINISH_BINS_MS, Ticker


def test_a_tick_published_after_its_slot_is_a_miss_by_its_lateness():
    ticker = Ticker(2)
    ticker.start()
    ticker.wait(0)
    time.sleep(2.5e-3)  # the first tick's output comes at least 1.5 ms after its slot's end
    ticker.done(0)
    ticker.wait(1)  # already open: the late tick delayed this one's start, not its slot,
    ticker.done(1)  # so this one is late too (0.5 ms at least)
    summary = ticker.summary()
    assert summary["ticks"] == 2 and summary["deadline_misses"] == 2
    assert summary["lateness_ms_max"] >= 1.5
    assert summary["publish_ms_max"] >= 2.5
    assert sum(summary["publish_ms_histogram"].values()) == 2
    assert len(summary["publish_ms_histogram"]) == len(FINISH_BINS_MS) - 1
