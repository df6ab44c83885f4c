"""``marse evaluate``'s result, typed (:func:`marsecli.stages.evaluate.evaluate` returns it,
the report reads it back with :meth:`Evaluation.from_json`): its fields are the JSON's, the
tables' typed views (:attr:`Evaluation.t3_8`, …) are parsed from them."""

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Self, TypeVar

from marsecli.errors import InputError
from marsecli.io.jsontext import MAYBE, NUMBER, entries, field, numbers, plain
from marsecli.results import Result, fact

T = TypeVar("T")

__all__ = [
    "Cautious",
    "ComparedController",
    "Evaluation",
    "LearningChain",
    "MirrorTable",
    "RmsColumn",
    "T44Cell",
    "T44Entry",
]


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


@dataclass(frozen=True, kw_only=True)
class Evaluation(Result):
    """``marse evaluate``: the metrics of every trial or live session (by its path; the
    per-trial fields of docs/formats.md, as :func:`marsecli.sim.metrics.trial_metrics` names
    them) and the tables the trials cover, typed by the views below (T3.8, T3.9, T4.4,
    Fig. 4.10, the cautious trials, T5.4, T5.5)."""

    trials: dict[str, dict] = fact()
    tables: dict = fact()

    @classmethod
    def from_json(cls, value: Any) -> Self:
        trials = field(value, "trials", dict)
        for row in trials.values():
            for key in ("controller", "trajectory", "subject"):
                field(row, key, str)
        result = cls(trials=trials, tables=field(value, "tables", dict))
        for view in ("t3_8", "t3_9", "t4_4", "fig4_10", "cautious", "mirror"):
            getattr(result, view)
        return result

    @cached_property
    def _tables(self) -> dict[str, Any]:
        """The tables as plain JSON values, converted once for every view."""
        return plain(self.tables)

    def _part(self, name: str, parse: Callable[[Any], T]) -> dict[str, T]:
        tables = self._tables
        return entries(tables, name, parse) if name in tables else {}

    @cached_property
    def t3_8(self) -> dict[str, RmsColumn]:
        """T3.8 per column."""
        return self._part("T3.8", RmsColumn.from_json)

    @cached_property
    def t3_9(self) -> dict[str, RmsColumn]:
        """T3.9 per column."""
        return self._part("T3.9", RmsColumn.from_json)

    @cached_property
    def t4_4(self) -> dict[str, T44Entry]:
        """T4.4 per wearer."""
        return self._part("T4.4", T44Entry.from_json)

    @cached_property
    def fig4_10(self) -> dict[str, LearningChain]:
        """Fig. 4.10 per learning chain."""
        return self._part("Fig4.10", LearningChain.from_json)

    @cached_property
    def cautious(self) -> dict[str, Cautious]:
        """The cautious learned trials."""
        return self._part("cautious", Cautious.from_json)

    @cached_property
    def mirror(self) -> dict[str, MirrorTable]:
        """T5.4 and T5.5, those the trials cover."""
        tables = self._tables
        return {n: MirrorTable.from_json(tables[n]) for n in ("T5.4", "T5.5") if n in tables}
