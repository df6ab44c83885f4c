"""A bench row: our time beside a reference's, the target and whether it was met."""

import time
from collections.abc import Callable

__all__ = ["best_time", "row"]


def best_time(fn: Callable[[], object], repeats: int) -> float:
    """The shortest of ``repeats`` wall times of ``fn()``, s."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def row(ours: float, reference: float, target: str, passed: bool, summary: str) -> dict:
    """One row of ``marse bench``: times in s, ratio = reference / ours."""
    return {
        "ours_s": ours,
        "reference_s": reference,
        "ratio": reference / ours,
        "target": target,
        "pass": bool(passed),
        "summary": summary,
    }
