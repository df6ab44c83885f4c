"""``marse train-gp``'s and ``tune-discomfort``'s results (:mod:`marsecli.stages.swivel`;
``eval-hik``'s and ``eval-swivel``'s, which the report reads back, are in
:mod:`marsecli.results.swivel`). Swivel-angle errors
are in rad; T3.2's keys (kept as the models' attributes spell them) carry no unit of their own."""

from dataclasses import dataclass

from marsecli.results import Result, fact, quantity


@dataclass(frozen=True, kw_only=True)
class _Trained(Result):
    """A swivel model trained for T3.2: where it is, how long it took, its validation error."""

    out: str = fact()
    training_s: float = quantity("s")
    validation_rms: float = quantity("rad", "validation RMS")


@dataclass(frozen=True, kw_only=True)
class GpResult(_Trained):
    """The GP swivel model (T3.2, right column) beside the thesis's."""

    test_rms: float = quantity("rad", "test RMS")
    elite_validation_rms: list[float] = quantity("rad", "elite validation RMS")
    lml: float = fact("LML")
    points: int = fact()
    initial: int = fact()
    elite: int = fact()
    iterations: int = fact()
    seed: int = fact()
    synthetic_data: bool = fact()
    thesis: dict = quantity("rad")  # T3.2: errors in rad, times in the unit their key names


@dataclass(frozen=True, kw_only=True)
class DiscomfortResult(_Trained):
    """The discomfort-index weights (T3.2, left column) beside the thesis's."""

    training_rms: float = quantity("rad", "training RMS")
    elite_validation_rms: list[float] = quantity("rad", "elite validation RMS")
    points: int = fact()
    seed: int = fact()
    synthetic_data: bool = fact()
    e1: list[float] = fact("E1")
    e2: float = fact("E2")
    e3: float = fact("E3")
    psi_n: float = quantity("rad", "psi n")
    thesis: dict = quantity("rad")  # as GpResult's
