"""T3.6 leave-one-subject-out (``marse eval-swivel``): the typed result, its table and its
report section, labelled real or synthetic with the data set's name, beside the synthetic
T3.6 of ``marse eval-hik`` when that is given."""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Self

from marsecli.errors import InputError
from marsecli.io.jsontext import NUMBER, entries, field
from marsecli.io.results import METHODS, HikResult
from marsecli.report.document import Section, Table
from marsecli.report.tables import holds

__all__ = ["LosoResult", "loso_section", "loso_table"]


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


@dataclass(frozen=True)
class LosoResult:
    """``marse eval-swivel``: T3.6 per held-out subject, pooled over them and their mean."""

    dataset: str | None
    synthetic: bool
    real: bool
    subjects: dict[str, LosoSubject]
    overall: dict[str, float]
    mean: dict[str, float]
    ranking_holds: bool
    thesis: Mapping[str, Mapping[str, float]]

    @classmethod
    def from_json(cls, value: Any) -> Self:
        if field(value, "evaluation", str) != "leave-one-subject-out":
            raise InputError("not a leave-one-subject-out evaluation")
        overall, mean = field(value, "overall_rms_rad", dict), field(value, "mean_rms_rad", dict)
        dataset = value.get("dataset")
        return cls(
            dataset if isinstance(dataset, str) else None,
            field(value, "synthetic_data", bool),
            field(value, "real_data", bool),
            entries(value, "subjects", LosoSubject.from_json),
            {m: field(overall, m, NUMBER) for m in METHODS},
            {m: field(mean, m, NUMBER) for m in METHODS},
            field(value, "ranking_holds", bool),
            value.get("thesis_T3.6_rms_rad", {}),
        )

    @property
    def label(self) -> str:
        """Real, synthetic or mixed, with the data set's name."""
        kind = "real" if self.real else "synthetic" if self.synthetic else "real and synthetic"
        return f"{kind}: {self.dataset}" if self.dataset else kind


def _mean(rms: Mapping[str, Mapping[str, float]], method: str) -> float:
    return sum(row[method] for row in rms.values()) / len(rms)


def loso_table(result: LosoResult, hik: HikResult | None = None) -> Table:
    """T3.6's RMS per held-out subject and method, pooled and averaged, beside the synthetic
    T3.6 (ours, when ``hik`` is given) and the thesis's, each the mean over its motions."""
    rows = [
        [
            subject,
            str(row.frames),
            ", ".join(row.trained_on),
            *(f"{row.rms[m]:.4f}" for m in METHODS),
            holds(row.ranking_as_thesis),
        ]
        for subject, row in result.subjects.items()
    ]
    frames = str(sum(row.frames for row in result.subjects.values()))
    rows.append(["overall (every held-out frame)", frames, "-", *_cells(result.overall), "-"])
    rows.append(["mean over the subjects", frames, "-", *_cells(result.mean), "-"])
    if hik is not None and hik.t3_6:
        ours = {name: row.rms for name, row in hik.t3_6.items()}
        synthetic = {m: _mean(ours, m) for m in METHODS}
        label = "synthetic T3.6, ours (mean of its motions)"
        rows.append([label, "-", "-", *_cells(synthetic), "-"])
    if result.thesis:
        published = {m: _mean(result.thesis, m) for m in METHODS}
        rows.append(["thesis T3.6 (mean of its motions)", "-", "-", *_cells(published), "-"])
    return Table(
        ["held-out subject", "frames", "trained on", *METHODS, "ranking as the thesis"],
        rows,
        f"T3.6 leave-one-subject-out ({result.label}): RMS swivel error (rad) on each held-out "
        "subject, the GP and the discomfort weights trained on the other subjects",
    )


def _cells(rms: Mapping[str, float]) -> list[str]:
    return [f"{rms[m]:.4f}" for m in METHODS]


def loso_section(result: LosoResult, hik: HikResult | None) -> Section:
    """The section: what was done, the table, and the ranking stated plainly."""
    kind = "real" if result.real else "synthetic" if result.synthetic else "mixed"
    return Section(
        f"Chapter 3: swivel models on {kind} people, leave one subject out ({result.label})",
        [
            f"{len(result.subjects)} subjects ({result.label}). For each subject in turn, the GP "
            "swivel model and the discomfort weights were trained on the other subjects' "
            "recordings and the three methods scored on every frame of the held-out one. "
            "Ranking gp < discomfort < jacobian on every held-out subject: "
            f"{holds(result.ranking_holds)}.",
            loso_table(result, hik),
        ],
    )
