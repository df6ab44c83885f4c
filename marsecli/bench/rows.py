"""A bench row: our time beside a reference's, the target and whether it was met; the rows
together are ``marse bench``'s result."""

import time
from collections.abc import Callable
from dataclasses import dataclass

from marsecli.results import Result, fact, quantity, spread

__all__ = ["BenchResult", "BenchRow", "best_time", "row"]


@dataclass(frozen=True, kw_only=True)
class BenchRow(Result):
    """One figure of ``marse bench``: our time and the reference's (s), their ratio
    (reference / ours), the target, whether it was met, and the figure in words."""

    ours_s: float = quantity("s", "ours")
    reference_s: float = quantity("s", "reference")
    ratio: float = fact()
    target: str = fact()
    passed: bool = fact("met", key="pass")
    summary: str = fact()


@dataclass(frozen=True, kw_only=True)
class BenchResult(Result):
    """Every figure of ``marse bench``, each a :class:`BenchRow` under its name."""

    rows: dict[str, BenchRow] = spread()


def best_time(fn: Callable[[], object], repeats: int) -> float:
    """The shortest of ``repeats`` wall times of ``fn()``, s."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def row(ours: float, reference: float, target: str, passed: bool, summary: str) -> BenchRow:
    """One row of ``marse bench``: times in s, ratio = reference / ours."""
    return BenchRow(
        ours_s=ours,
        reference_s=reference,
        ratio=reference / ours,
        target=target,
        passed=bool(passed),
        summary=summary,
    )
