"""T3.3's warm timing: warm-up queries are answered but never timed (no timed assertion: the
clock is a counter the estimator advances)."""

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.swivel.timing import METHOD, query_time


class _Ticks:
    """A clock the estimators advance: a compiling first call costs 1000 ticks, a warm one 1."""

    def __init__(self) -> None:
        self.now = 0.0
        self.calls = 0

    def __call__(self) -> float:
        return self.now

    def estimator(self):
        def answer(row):
            self.calls += 1
            self.now += 1000.0 if self.calls == 1 else 1.0
            return 0.0

        return answer


def test_warm_up_queries_are_answered_but_not_timed():
    ticks = _Ticks()
    timed = query_time(ticks.estimator, np.zeros((10, 6)), warmup=3, passes=4, clock=ticks)
    assert ticks.calls == 3 + 4 * 10
    assert timed.per_query_s == 1.0  # the compiling first call fell in the warm-up
    assert (timed.warmup_calls, timed.timed_calls, timed.passes) == (3, 40, 4)


def test_without_warm_up_the_first_call_is_what_is_timed():
    """The measurement eval-hik made before: the compiling call inside the timed queries."""
    ticks = _Ticks()
    timed = query_time(ticks.estimator, np.zeros((10, 6)), warmup=0, passes=1, clock=ticks)
    assert timed.per_query_s == pytest.approx(100.9)


def test_the_figure_is_the_median_of_the_passes():
    ticks = _Ticks()
    slow = iter([5.0, 1.0, 1.0, 9.0, 1.0])  # one slow pass, another very slow

    def make():
        cost = next(slow)

        def answer(row):
            ticks.now += cost

        return answer

    timed = query_time(make, np.zeros((2, 6)), warmup=0, passes=4, clock=ticks)
    assert timed.per_query_s == 1.0  # passes of 1, 1, 9 and 1 after the untimed warm-up one


def test_the_method_is_said_and_nonsense_refused():
    assert "warm-up" in METHOD and "median" in METHOD and "compilation" in METHOD
    with pytest.raises(InputError):
        query_time(lambda: lambda row: 0.0, np.zeros((0, 6)))
