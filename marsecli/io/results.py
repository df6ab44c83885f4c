"""The stages' JSON result files, typed: a frozen dataclass per result kind (what the command
line and the report read, each field named once), and the one reader and atomic writer of those
files (docs/files.md). ``from_json`` names the first missing or mistyped field and its reader
the file (``marse report``), so a file that is not the result expected is refused in one line."""

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self, TypeVar

from marsecli.errors import InputError
from marsecli.io.inputs import read_text
from marsecli.io.jsontext import MAYBE, NUMBER, dumps, entries, field, loads, numbers
from marsecli.io.outputs import atomic_path

T = TypeVar("T")

__all__ = [
    "METHODS",
    "Cautious",
    "ComparedController",
    "EmgResult",
    "Evaluation",
    "HikResult",
    "LearningChain",
    "MirrorTable",
    "ProjectedRms",
    "RealEmgResult",
    "RmsColumn",
    "SwivelRms",
    "T44Cell",
    "T44Entry",
    "read_json",
    "write_json",
]

#: Three swivel-angle methods, in the order of T3.3 and T3.6.
METHODS = ("jacobian", "discomfort", "gp")


@dataclass(frozen=True)
class RmsColumn:
    """One column of T3.8/T3.9: per controller, the mean RMS of seven joints (1e-4 rad), ours
    and the thesis's, with the chapter's checks."""

    rms: dict[str, tuple[float, float | None]]
    ranking: tuple[str, ...]
    ranking_holds: bool
    mpc_violation_steps: int
    smc_chatters_most: bool | None

    @classmethod
    def from_json(cls, value: Any) -> Self:
        rms = {
            c: (field(v, "ours", NUMBER), field(v, "thesis", MAYBE))
            for c, v in field(value, "rms_1e-4_rad", dict).items()
        }
        chatter = value.get("smc_chatters_most") if isinstance(value, Mapping) else None
        return cls(
            rms,
            tuple(field(value, "ranking", list)),
            field(value, "ranking_holds", bool),
            field(value, "mpc_violation_steps", int),
            chatter if chatter is None else field(value, "smc_chatters_most", bool),
        )


@dataclass(frozen=True)
class T44Cell:
    """One controller's row of T4.4."""

    rms_rad: tuple[float, ...]
    mean_rad: float
    normalised: float
    step_ms: float

    @classmethod
    def from_json(cls, value: Any) -> Self:
        return cls(
            numbers(field(value, "rms_rad", list), "rms_rad"),
            *(field(value, k, NUMBER) for k in ("mean_rad", "normalised", "step_ms")),
        )


@dataclass(frozen=True)
class ComparedController:
    """A T4.4 row, ours and the thesis's."""

    ours: T44Cell
    thesis: T44Cell


@dataclass(frozen=True)
class T44Entry:
    """T4.4 for one wearer: the learned controller against the SMC baselines."""

    controllers: dict[str, ComparedController]
    ranking: tuple[str, ...]
    ranking_holds: bool
    learned_violation_steps: int

    @classmethod
    def from_json(cls, value: Any) -> Self:
        return cls(
            entries(
                value,
                "controllers",
                lambda v: ComparedController(
                    T44Cell.from_json(field(v, "ours")), T44Cell.from_json(field(v, "thesis"))
                ),
            ),
            tuple(field(value, "ranking", list)),
            field(value, "ranking_holds", bool),
            field(value, "learned_violation_steps", int),
        )


@dataclass(frozen=True)
class LearningChain:
    """Fig. 4.10 for one chain: the mean RMS of each trial T1, T2, …"""

    trials: tuple[str, ...]
    mean_rms_rad: tuple[float, ...]
    falls_trial_to_trial: bool
    violation_steps: tuple[int, ...]
    compensation: tuple[float, ...] | None

    @classmethod
    def from_json(cls, value: Any) -> Self:
        share = field(value, "compensation", (list, type(None)))
        return cls(
            tuple(field(value, "trials", list)),
            numbers(field(value, "mean_rms_rad", list), "mean_rms_rad"),
            field(value, "falls_trial_to_trial", bool),
            numbers(field(value, "violation_steps", list), "violation_steps", (int,)),
            None if share is None else numbers(share, "compensation"),
        )


@dataclass(frozen=True)
class Cautious:
    """A cautious learned trial beside the plain one learned from as many trials: mean RMS and
    the closest approach to the position and velocity limits, (plain, cautious)."""

    k: float
    mean_rms_rad: tuple[float, float]
    position_margin_rad: tuple[float, float]
    velocity_margin_rad_s: tuple[float, float]

    @classmethod
    def from_json(cls, value: Any) -> Self:
        margins = field(value, "margins", list)
        if len(margins) != 2:
            raise InputError("'margins' is not a pair")
        return cls(
            field(value, "k", NUMBER),
            numbers(field(value, "mean_rms_rad", list), "mean_rms_rad"),
            tuple(field(m, "position_rad", NUMBER) for m in margins),
            tuple(field(m, "velocity_rad_s", NUMBER) for m in margins),
        )


@dataclass(frozen=True)
class MirrorTable:
    """T5.4 or T5.5: per quantity, per joint, ours (None: not reached) and the thesis's, with
    the funnel's checks; T5.4 also the offset joints and whether they settle in their bound."""

    ours: dict[str, tuple[float | None, ...]]
    thesis: dict[str, tuple[float, ...]]
    outside_steps: int
    inside_after_settling: bool
    offset_joints: tuple[int, ...] | None
    settles_within_bound: bool | None

    @classmethod
    def from_json(cls, value: Any) -> Self:
        ours = {k: numbers(v, k, MAYBE) for k, v in field(value, "ours", dict).items()}
        thesis = {k: numbers(v, k) for k, v in field(value, "thesis", dict).items()}
        if set(ours) - set(thesis):
            raise InputError(f"no thesis figure for '{sorted(set(ours) - set(thesis))[0]}'")
        offset = "offset_joints" in value
        return cls(
            ours,
            thesis,
            field(value, "outside_steps", int),
            field(value, "inside_after_settling", bool),
            tuple(field(value, "offset_joints", list)) if offset else None,
            field(value, "settles_within_bound", bool) if offset else None,
        )


@dataclass(frozen=True)
class Evaluation:
    """``marse evaluate``: the metrics of every trial (by file; the per-trial fields of
    docs/formats.md, as :func:`marsecli.sim.metrics.trial_metrics` names them) and the tables
    the trials cover (T3.8, T3.9, T4.4, Fig. 4.10, the cautious trials, T5.4, T5.5)."""

    trials: dict[str, Mapping[str, Any]]
    t3_8: dict[str, RmsColumn]
    t3_9: dict[str, RmsColumn]
    t4_4: dict[str, T44Entry]
    fig4_10: dict[str, LearningChain]
    cautious: dict[str, Cautious]
    mirror: dict[str, MirrorTable]

    @classmethod
    def from_json(cls, value: Any) -> Self:
        trials = field(value, "trials", dict)
        for row in trials.values():
            for key in ("controller", "trajectory", "subject"):
                field(row, key, str)
        tables = field(value, "tables", dict)

        def part(name: str, parse: Callable[[Any], T]) -> dict[str, T]:
            return entries(tables, name, parse) if name in tables else {}

        return cls(
            trials,
            part("T3.8", RmsColumn.from_json),
            part("T3.9", RmsColumn.from_json),
            part("T4.4", T44Entry.from_json),
            part("Fig4.10", LearningChain.from_json),
            part("cautious", Cautious.from_json),
            {n: MirrorTable.from_json(tables[n]) for n in ("T5.4", "T5.5") if n in tables},
        )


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


@dataclass(frozen=True)
class HikResult:
    """``marse eval-hik``: T3.2 (training, ours and the thesis's), T3.3 (ms per warm query and
    how it was timed), T3.6
    per motion without and with projection, the rankings, and the frame-by-frame series the
    report plots (measured swivel angle, each estimate, the feasible band)."""

    training: dict[str, tuple[Mapping[str, Any], Mapping[str, Any]]]
    per_query_ms: dict[str, tuple[float, float]]
    t3_6: dict[str, SwivelRms]
    t3_6_projected: dict[str, ProjectedRms]
    ranking_holds: bool
    ranking_holds_projected: bool | None
    synthetic_data: bool
    samples: int
    series: Mapping[str, Mapping[str, list]]
    bands: Mapping[str, Mapping[str, list]]
    query_method: str | None = None  # how T3.3 was timed; None in results written before

    @classmethod
    def from_json(cls, value: Any) -> Self:
        t32, t33 = field(value, "T3.2_training", dict), field(value, "T3.3_per_query_ms", dict)
        ours, theirs = field(t32, "ours", dict), field(t32, "thesis", dict)
        fast, slow = field(t33, "ours", dict), field(t33, "thesis", dict)
        projected = "T3.6_projected" in value
        return cls(
            {m: (field(ours, m, dict), field(theirs, m, dict)) for m in ("gp", "discomfort")},
            {m: (field(fast, m, NUMBER), field(slow, m, NUMBER)) for m in METHODS},
            entries(value, "T3.6_rms_rad", SwivelRms.from_json),
            entries(value, "T3.6_projected", ProjectedRms.from_json) if projected else {},
            field(value, "ranking_holds", bool),
            field(value, "ranking_holds_projected", bool) if projected else None,
            field(value, "synthetic_data", bool),
            field(value, "samples", int),
            value.get("swivel_series_rad", {}),
            value.get("feasible_band_rad", {}),
            field(value, "T3.3_method", str) if "T3.3_method" in value else None,
        )


@dataclass(frozen=True)
class EmgResult:
    """``marse train-emg``: test accuracy (%) per model, feature pair and movement pair (and
    ``all`` seven classes), the thesis's T5.2, the feature pair the streaming CNN uses."""

    out: str
    chosen: str
    synthetic: bool
    accuracy: dict[str, dict[str, Mapping[str, float]]]
    thesis: dict[str, dict[str, Mapping[str, float]]]

    @classmethod
    def from_json(cls, value: Any) -> Self:
        accuracy = field(value, "accuracy", dict)
        chosen = field(value, "chosen", str)
        field(field(accuracy, "cnn", dict), chosen, dict)
        return cls(
            field(value, "out", str),
            chosen,
            field(value, "synthetic", bool),
            accuracy,
            field(value, "thesis", dict),
        )


@dataclass(frozen=True)
class RealEmgResult:
    """``marse eval-emg``: per real data set (its name, subjects, window), per split
    (``within``, ``cross``) and classifier, the mean accuracy and balanced accuracy (%)."""

    datasets: list[dict[str, Any]]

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
        return cls(found)


def read_json(path: Path, what: str = "result file") -> dict:
    """A stage's JSON result (through the input layer), which must be a JSON object."""
    try:
        value = loads(read_text(Path(path), what))
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not JSON ({exc.msg})") from None
    if not isinstance(value, dict):
        raise InputError(f"{path}: not a result of a marse stage (a JSON object is expected)")
    return value


def write_json(path: Path, value: Mapping[str, Any]) -> None:
    """Write a stage's result as indented strict JSON, atomically (docs/files.md)."""
    with atomic_path(Path(path)) as tmp:
        tmp.write_text(dumps(value, indent=2) + "\n", encoding="utf-8")
