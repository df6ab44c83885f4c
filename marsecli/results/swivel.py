"""``marse eval-hik``'s and ``marse eval-swivel``'s results, typed (as
:mod:`marsecli.results.evaluation` tells): T3.2, T3.3 and T3.6 on test motions, and T3.6
leave-one-subject-out. Swivel-angle errors are in rad."""

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Self

from marsecli.errors import InputError
from marsecli.io.jsontext import MAYBE, NUMBER, field, plain
from marsecli.io.results import METHODS
from marsecli.results import Result, fact, quantity

__all__ = ["HikResult", "LosoResult", "LosoSubject", "ProjectedRms", "SwivelRms"]


@dataclass(frozen=True)
class SwivelRms:
    """T3.6 for one motion: RMS swivel error per method, the thesis's where it has the motion."""

    rms: dict[str, float]
    thesis: dict[str, float]
    ranking_as_thesis: bool

    @classmethod
    def from_json(cls, value: Any) -> Self:
        thesis = value.get("thesis", {}) if isinstance(value, Mapping) else {}
        return cls(
            {m: field(value, m, NUMBER) for m in METHODS},
            {m: field(thesis, m, NUMBER) for m in METHODS if m in thesis},
            field(value, "ranking_as_thesis", bool),
        )


@dataclass(frozen=True)
class ProjectedRms:
    """T3.6 with projection for one motion: per method the RMS before and after (None: no
    frame reachable) and the share of frames projected."""

    before: dict[str, float | None]
    after: dict[str, float | None]
    projected_share: dict[str, float]
    ranking_as_thesis: bool

    @classmethod
    def from_json(cls, value: Any) -> Self:
        rows = {m: field(value, m, dict) for m in METHODS}
        return cls(
            {m: field(r, "rms_before", MAYBE) for m, r in rows.items()},
            {m: field(r, "rms_after", MAYBE) for m, r in rows.items()},
            {m: field(r, "projected_share", NUMBER) for m, r in rows.items()},
            field(value, "ranking_as_thesis", bool),
        )


@dataclass(frozen=True, kw_only=True)
class HikResult(Result):
    """``marse eval-hik``: T3.6 per test motion without and with each estimate projected, T3.3
    (ms per warm query and how it was timed), T3.2 (training, ours and the thesis's), the
    rankings, and the frame-by-frame series the report plots (measured swivel angle, each
    estimate, the feasible band). Results written before T3.3's method and the projection
    were kept lack them (``None``)."""

    t3_6_rms_rad: dict = quantity("rad", "T3.6 RMS", key="T3.6_rms_rad")
    t3_6_projected: dict | None = fact("T3.6 projected", key="T3.6_projected", optional=True)
    t3_3_per_query_ms: dict = quantity("ms", "T3.3 per query", key="T3.3_per_query_ms")
    t3_3_method: str | None = fact("T3.3 method", key="T3.3_method", optional=True)
    t3_2_training: dict = fact("T3.2 training", key="T3.2_training")
    ranking_holds: bool = fact()
    ranking_holds_projected: bool | None = fact(optional=True)
    synthetic_data: bool = fact()
    samples: int = fact()
    swivel_series_rad: dict | None = quantity("rad", "swivel series", optional=True)
    feasible_band_rad: dict | None = quantity("rad", "feasible band", optional=True)

    @classmethod
    def from_json(cls, value: Any) -> Self:
        projected = isinstance(value, Mapping) and "T3.6_projected" in value
        method = isinstance(value, Mapping) and "T3.3_method" in value
        result = cls(
            t3_6_rms_rad=field(value, "T3.6_rms_rad", dict),
            t3_6_projected=field(value, "T3.6_projected", dict) if projected else None,
            t3_3_per_query_ms=field(value, "T3.3_per_query_ms", dict),
            t3_3_method=field(value, "T3.3_method", str) if method else None,
            t3_2_training=field(value, "T3.2_training", dict),
            ranking_holds=field(value, "ranking_holds", bool),
            ranking_holds_projected=field(value, "ranking_holds_projected", bool)
            if projected
            else None,
            synthetic_data=field(value, "synthetic_data", bool),
            samples=field(value, "samples", int),
            swivel_series_rad=value.get("swivel_series_rad"),
            feasible_band_rad=value.get("feasible_band_rad"),
        )
        for view in ("training", "per_query_ms", "t3_6", "projected"):
            getattr(result, view)
        return result

    @cached_property
    def training(self) -> dict[str, tuple[Mapping[str, Any], Mapping[str, Any]]]:
        """T3.2 per model (``gp``, ``discomfort``): (ours, the thesis's)."""
        t32 = plain(self.t3_2_training)
        ours, theirs = field(t32, "ours", dict), field(t32, "thesis", dict)
        return {m: (field(ours, m, dict), field(theirs, m, dict)) for m in ("gp", "discomfort")}

    @cached_property
    def per_query_ms(self) -> dict[str, tuple[float, float]]:
        """T3.3 per method: ms per warm query, (ours, the thesis's)."""
        t33 = plain(self.t3_3_per_query_ms)
        fast, slow = field(t33, "ours", dict), field(t33, "thesis", dict)
        return {m: (field(fast, m, NUMBER), field(slow, m, NUMBER)) for m in METHODS}

    @cached_property
    def t3_6(self) -> dict[str, SwivelRms]:
        """T3.6 per motion."""
        return {n: SwivelRms.from_json(v) for n, v in plain(self.t3_6_rms_rad).items()}

    @cached_property
    def projected(self) -> dict[str, ProjectedRms]:
        """T3.6 with projection per motion (none in results written before it was kept)."""
        return {n: ProjectedRms.from_json(v) for n, v in plain(self.t3_6_projected or {}).items()}

    @property
    def query_method(self) -> str | None:
        """How T3.3 was timed (``None`` in results written before it was kept)."""
        return self.t3_3_method

    @cached_property
    def series(self) -> Mapping[str, Mapping[str, list]]:
        """Per motion, the measured swivel angle and each method's estimate, frame by frame."""
        return plain(self.swivel_series_rad or {})

    @cached_property
    def bands(self) -> Mapping[str, Mapping[str, list]]:
        """Per motion, the feasible band (lower, upper) of every frame."""
        return plain(self.feasible_band_rad or {})


@dataclass(frozen=True)
class LosoSubject:
    """One held-out subject: its frames, the subjects trained on, RMS per method (rad)."""

    frames: int
    trained_on: tuple[str, ...]
    rms: dict[str, float]
    ranking_as_thesis: bool

    @classmethod
    def from_json(cls, value: Any) -> Self:
        rms = field(value, "rms_rad", dict)
        return cls(
            field(value, "frames", int),
            tuple(field(value, "trained_on", list)),
            {m: field(rms, m, NUMBER) for m in METHODS},
            field(value, "ranking_as_thesis", bool),
        )


@dataclass(frozen=True, kw_only=True)
class LosoResult(Result):
    """``marse eval-swivel``: T3.6 leave-one-subject-out, per held-out subject (typed:
    :attr:`held_out`), pooled over them and their mean, labelled real or synthetic with the
    data set's name."""

    evaluation: str = fact()
    dataset: str | None = fact()
    synthetic_data: bool = fact()
    real_data: bool = fact()
    subjects: dict = fact()
    overall_rms_rad: dict[str, float] = quantity("rad", "overall RMS")
    mean_rms_rad: dict[str, float] = quantity("rad", "mean RMS")
    ranking_holds: bool = fact()
    ranking_holds_overall: bool | None = fact(optional=True)
    settings: dict | None = fact(optional=True)
    thesis_t3_6_rms_rad: dict | None = quantity(
        "rad", "thesis T3.6 RMS", key="thesis_T3.6_rms_rad", optional=True
    )
    inputs: list[str] | None = fact(optional=True)

    @classmethod
    def from_json(cls, value: Any) -> Self:
        if field(value, "evaluation", str) != "leave-one-subject-out":
            raise InputError("not a leave-one-subject-out evaluation")
        dataset = value.get("dataset")
        result = cls(
            evaluation="leave-one-subject-out",
            dataset=dataset if isinstance(dataset, str) else None,
            synthetic_data=field(value, "synthetic_data", bool),
            real_data=field(value, "real_data", bool),
            subjects=field(value, "subjects", dict),
            overall_rms_rad=field(value, "overall_rms_rad", dict),
            mean_rms_rad=field(value, "mean_rms_rad", dict),
            ranking_holds=field(value, "ranking_holds", bool),
            ranking_holds_overall=value.get("ranking_holds_overall"),
            settings=value.get("settings"),
            thesis_t3_6_rms_rad=value.get("thesis_T3.6_rms_rad"),
            inputs=value.get("inputs"),
        )
        for view in ("held_out", "overall", "mean"):
            getattr(result, view)
        return result

    @cached_property
    def held_out(self) -> dict[str, LosoSubject]:
        """Per held-out subject, typed."""
        return {n: LosoSubject.from_json(v) for n, v in plain(self.subjects).items()}

    @cached_property
    def overall(self) -> dict[str, float]:
        """RMS per method over every held-out frame (rad)."""
        overall = plain(self.overall_rms_rad)
        return {m: field(overall, m, NUMBER) for m in METHODS}

    @cached_property
    def mean(self) -> dict[str, float]:
        """RMS per method averaged over the held-out subjects (rad)."""
        mean = plain(self.mean_rms_rad)
        return {m: field(mean, m, NUMBER) for m in METHODS}

    @property
    def thesis(self) -> Mapping[str, Mapping[str, float]]:
        """The thesis's T3.6 per motion (none in results written before it was kept)."""
        return self.thesis_t3_6_rms_rad or {}

    @property
    def label(self) -> str:
        """Real, synthetic or mixed, with the data set's name."""
        real, synthetic = self.real_data, self.synthetic_data
        kind = "real" if real else "synthetic" if synthetic else "real and synthetic"
        return f"{kind}: {self.dataset}" if self.dataset else kind
