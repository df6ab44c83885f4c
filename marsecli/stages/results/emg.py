"""``marse train-emg``'s and ``marse eval-emg``'s results (:mod:`marsecli.stages.emg`,
:mod:`marsecli.stages.eval_emg`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact


@dataclass(frozen=True, kw_only=True)
class TrainEmgResult(Result):
    """T5.2: the wrist classifiers' accuracy per feature pair beside the thesis's, and the
    streaming CNN chosen."""

    out: str = fact()
    chosen: str = fact()
    synthetic: bool = fact()
    accuracy: dict = fact()
    thesis: dict = fact()


@dataclass(frozen=True, kw_only=True)
class EvalEmgResult(Result):
    """T5.2 on real recordings: one evaluation per data set."""

    real: bool = fact()
    datasets: list[dict] = fact()
