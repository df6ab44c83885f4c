"""Time per online swivel query, warm: the one measurement behind T3.3 in ``marse eval-hik``
and the online-query rows of ``marse bench``.

A method's first calls compile its code (Numba) and fill its caches; timing them measures the
compiler, not the method. So a fresh estimator first answers ``warmup`` queries that are not
timed, then ``passes`` fresh estimators each answer every target (a sequence, as online, each
query warm-started from the previous one where the method does so), and the figure is the
median over the passes of the pass's time divided by its queries.
"""

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError

__all__ = ["METHOD", "PASSES", "QUERY_ROWS", "WARMUP", "QueryTime", "query_time"]

#: Untimed queries answered first (compilation, caches).
WARMUP = 20
#: Timed passes over the targets; the figure is their median.
PASSES = 5
#: Targets a pass answers (the first of the data).
QUERY_ROWS = 200


def _method(warmup: int, passes: int) -> str:
    return (
        f"warm queries: {warmup} untimed warm-up queries (compilation included), then the "
        f"median over {passes} passes of the time per query, each pass a fresh estimator "
        "answering every target in sequence"
    )


#: How T3.3 is measured, in words, with the default counts.
METHOD = _method(WARMUP, PASSES)


@dataclass(frozen=True)
class QueryTime:
    """Median time per warm query (s), the queries left untimed, those timed and how."""

    per_query_s: float
    warmup_calls: int
    timed_calls: int
    passes: int
    method: str


def query_time(
    make: Callable[[], Callable[[NDArray], object]],
    targets: NDArray,
    *,
    warmup: int = WARMUP,
    passes: int = PASSES,
    clock: Callable[[], float] = time.perf_counter,
) -> QueryTime:
    """Warm time per query of the estimators ``make()`` builds, over the rows of ``targets``
    (module docstring). ``clock`` reads seconds (``time.perf_counter``)."""
    rows = np.asarray(targets)
    if len(rows) == 0 or warmup < 0 or passes < 1:
        raise InputError("timing queries needs targets, warmup >= 0 and passes >= 1")
    first = make()
    for k in range(warmup):
        first(rows[k % len(rows)])
    per_pass = []
    for _ in range(passes):
        estimator = make()
        start = clock()
        for row in rows:
            estimator(row)
        per_pass.append((clock() - start) / len(rows))
    return QueryTime(
        float(np.median(per_pass)), warmup, passes * len(rows), passes, _method(warmup, passes)
    )
