"""``marse train-emg``'s and ``marse eval-emg``'s results, typed (:mod:`marsecli.stages.emg`
and :mod:`marsecli.stages.eval_emg` return them, the report reads them back with
``from_json``)."""

from dataclasses import dataclass
from typing import Any, Self

from marsecli.errors import InputError
from marsecli.io.jsontext import MAYBE, field
from marsecli.results import Result, fact

__all__ = ["EmgResult", "RealEmgResult"]


@dataclass(frozen=True, kw_only=True)
class EmgResult(Result):
    """``marse train-emg``: T5.2, test accuracy (%) per model, feature pair and movement pair
    (and ``all`` seven classes) beside the thesis's, and the feature pair the streaming CNN
    uses."""

    out: str = fact()
    chosen: str = fact()
    synthetic: bool = fact()
    accuracy: dict = fact()
    thesis: dict = fact()

    @classmethod
    def from_json(cls, value: Any) -> Self:
        accuracy = field(value, "accuracy", dict)
        chosen = field(value, "chosen", str)
        field(field(accuracy, "cnn", dict), chosen, dict)
        return cls(
            out=field(value, "out", str),
            chosen=chosen,
            synthetic=field(value, "synthetic", bool),
            accuracy=accuracy,
            thesis=field(value, "thesis", dict),
        )


@dataclass(frozen=True, kw_only=True)
class RealEmgResult(Result):
    """``marse eval-emg``: T5.2 on real recordings; per data set (its name, subjects, window),
    per split (``within``, ``cross``) and classifier, the mean accuracy and balanced accuracy
    (%)."""

    real: bool = fact()
    datasets: list[dict] = fact()

    @classmethod
    def from_json(cls, value: Any) -> Self:
        if field(value, "real", bool) is not True:
            raise InputError("'real' is not true")
        found = field(value, "datasets", list)
        for entry in found:
            for key, kind in (("dataset", str), ("subjects", int), ("classes", list)):
                field(entry, key, kind)
            for split in field(entry, "results", dict).values():
                for scores in split.values():
                    field(scores, "accuracy", MAYBE)
                    field(scores, "balanced_accuracy", MAYBE)
        return cls(real=True, datasets=found)
