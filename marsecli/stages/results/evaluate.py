"""``marse evaluate``'s result (:func:`marsecli.stages.evaluate.evaluate`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact


@dataclass(frozen=True, kw_only=True)
class EvaluationResult(Result):
    """Every trial's or live session's metrics (by its path) and the tables they cover."""

    trials: dict[str, dict] = fact()
    tables: dict = fact()
