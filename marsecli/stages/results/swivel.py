"""``marse train-gp``'s, ``tune-discomfort``'s, ``eval-hik``'s and ``eval-swivel``'s results
(:mod:`marsecli.stages.swivel`, :mod:`marsecli.stages.swivel_loso`). Swivel-angle errors are
in rad; T3.2's keys (kept as the models' attributes spell them) carry no unit of their own."""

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


@dataclass(frozen=True, kw_only=True)
class HikEvaluation(Result):
    """T3.6 and T3.3 on test motions, and T3.6 again with each estimate projected."""

    t3_6_rms_rad: dict = quantity("rad", "T3.6 RMS", key="T3.6_rms_rad")
    t3_6_projected: dict = fact("T3.6 projected", key="T3.6_projected")
    t3_3_per_query_ms: dict = quantity("ms", "T3.3 per query", key="T3.3_per_query_ms")
    t3_3_method: str = fact("T3.3 method", key="T3.3_method")
    t3_2_training: dict = fact("T3.2 training", key="T3.2_training")
    ranking_holds: bool = fact()
    ranking_holds_projected: bool = fact()
    synthetic_data: bool = fact()
    samples: int = fact()
    swivel_series_rad: dict = quantity("rad", "swivel series")
    feasible_band_rad: dict = quantity("rad", "feasible band")


@dataclass(frozen=True, kw_only=True)
class LosoEvaluation(Result):
    """T3.6 leave-one-subject-out: per held-out subject, overall and on average."""

    evaluation: str = fact()
    dataset: str | None = fact()
    synthetic_data: bool = fact()
    real_data: bool = fact()
    subjects: dict = fact()
    overall_rms_rad: dict[str, float] = quantity("rad", "overall RMS")
    mean_rms_rad: dict[str, float] = quantity("rad", "mean RMS")
    ranking_holds: bool = fact()
    ranking_holds_overall: bool = fact()
    settings: dict = fact()
    thesis_t3_6_rms_rad: dict = quantity("rad", "thesis T3.6 RMS", key="thesis_T3.6_rms_rad")
    inputs: list[str] = fact()
