"""A sweep's summary as ``marse sweep`` prints it and ``report --sweep`` reads it, typed
(:mod:`marsecli.stages.sweep_summary` computes it from the table), and ``marse sweep``'s result:
the summary and this run's part in it (:func:`marsecli.stages.sweep.run_sweep`)."""

from dataclasses import dataclass
from functools import cached_property
from typing import Any, Self

from marsecli.io.jsontext import field, numbers, plain
from marsecli.results import Result, fact, quantity

__all__ = ["ControllerSpread", "SweepResult", "SweepSummary", "Throughput"]


@dataclass(frozen=True)
class ControllerSpread:
    """A controller over a sweep: tasks finished, the mean RMS's min / q1 / median / q3 / max
    (None: none finished), its violation steps, the supervisor's interventions (events, the
    trials with any, the protective stops), and its worst wearer (task, mean RMS, the command
    that replays it; None: none finished)."""

    finished: int
    tasks: int
    quartiles: tuple[float, ...] | None
    violation_steps: int
    interventions: int
    trials_with_interventions: int
    protective_stops: int
    worst: tuple[str, float, str] | None

    @classmethod
    def from_json(cls, value: Any) -> Self:
        q = field(value, "mean_rms_rad_quartiles", (list, type(None)))
        worst = field(value, "worst", (dict, type(None)))
        return cls(
            field(value, "finished", int),
            field(value, "tasks", int),
            None if q is None else numbers(q, "mean_rms_rad_quartiles"),
            field(value, "violation_steps", int),
            field(value, "interventions", int),
            field(value, "trials_with_interventions", int),
            field(value, "protective_stops", int),
            None
            if worst is None
            else (
                field(worst, "task", str),
                field(worst, "mean_rms_rad", (int, float)),
                field(worst, "command", str),
            ),
        )


@dataclass(frozen=True, kw_only=True)
class SweepSummary(Result):
    """A sweep's table summarised (its name ``out``): per controller the quartiles of the mean
    RMS, the supervisor's interventions and the worst wearer (typed: :attr:`spreads`), the
    failed tasks (:attr:`failed`), the box plot."""

    out: str = fact()
    tasks: int = fact()
    supervised: bool = fact()
    controllers: dict[str, dict] = fact()
    failures: list[dict] = fact()
    plot: str | None = fact()
    simulated: bool = fact()

    @classmethod
    def from_json(cls, value: Any) -> Self:
        result = cls(
            out=field(value, "out", str),
            tasks=field(value, "tasks", int),
            supervised=field(value, "supervised", bool),
            controllers=field(value, "controllers", dict),
            failures=field(value, "failures", list),
            plot=field(value, "plot", (str, type(None))),
            simulated=field(value, "simulated", bool),
        )
        for view in ("spreads", "failed"):
            getattr(result, view)
        return result

    @cached_property
    def spreads(self) -> dict[str, ControllerSpread]:
        """Per controller, its spread over the sweep."""
        return {n: ControllerSpread.from_json(v) for n, v in plain(self.controllers).items()}

    @cached_property
    def failed(self) -> tuple[tuple[str, str], ...]:
        """The failed tasks: (task, error)."""
        return tuple((field(f, "task", str), field(f, "error", str)) for f in plain(self.failures))


@dataclass(frozen=True, kw_only=True)
class Throughput(Result):
    """A sweep run's pace: its tasks per minute of wall time, where they ran, and the models
    built or loaded here."""

    mpc_builds_here: int = fact("MPC builds here")
    disturbance_loads_here: int = fact()
    tasks_run: int = fact()
    wall_s: float = quantity("s")
    trials_per_minute: float | None = fact()
    scheduler: str = fact()
    workers: int | None = fact()


@dataclass(frozen=True, kw_only=True)
class SweepResult(SweepSummary):
    """``marse sweep``: the sweep's summary and this run's part in it (tasks run and skipped,
    duplicate grid entries merged, torn journal rows dropped, the command that runs the failed
    tasks again, the pace)."""

    ran: int = fact()
    skipped: int = fact()
    merged: dict = fact()
    torn_rows_dropped: int = fact()
    retry: str | None = fact()
    throughput: Throughput = fact()
