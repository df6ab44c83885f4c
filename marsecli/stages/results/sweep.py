"""``marse sweep``'s result (:func:`marsecli.stages.sweep.run_sweep`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact, quantity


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
class SweepResult(Result):
    """A sweep's summary (per controller the quartiles of the mean RMS, the supervisor's
    interventions, the worst wearer, the failures, the box plot) and this run's part in it."""

    out: str = fact()
    tasks: int = fact()
    supervised: bool = fact()
    controllers: dict[str, dict] = fact()
    failures: list[dict] = fact()
    plot: str | None = fact()
    simulated: bool = fact()
    ran: int = fact()
    skipped: int = fact()
    merged: dict = fact()
    torn_rows_dropped: int = fact()
    retry: str | None = fact()
    throughput: Throughput = fact()
