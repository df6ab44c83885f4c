"""A run read alike whether it was simulated or live: a trial (:class:`~marsecli.io.trial.
TrialRecord`) or a live session's log (``contracts.LIVE``), with its series under one set of
names and its safety supervisor's events as (time, name), for the commands that show or
measure one run (plot, view, evaluate)."""

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.io.contracts import LIVE, TRIAL, read_either
from marsecli.io.series import checked_series
from marsecli.io.trial import TrialRecord

__all__ = ["NEEDED", "Run", "read_run"]

#: What every run holds: time, joints, their reference and the commanded torque.
NEEDED = ("t", "q", "q_ref", "tau_cmd")


@dataclass(frozen=True)
class Run:
    """A run as read: its ``series`` (a trial's series and ``signals/`` without the prefix, so
    that ``supervisor_mode`` is found in both kinds; those of :data:`NEEDED` checked), its
    supervisor's ``events`` (time s, name), its ``attrs``, whether it was ``live``, and a
    simulated trial's whole ``trial`` record (None for a live log)."""

    series: dict[str, NDArray]
    events: list[tuple[float, str]]
    attrs: Mapping[str, Any]
    live: bool
    trial: TrialRecord | None = None

    @classmethod
    def of_trial(cls, trial: TrialRecord) -> "Run":
        """The run of a simulated trial."""
        return cls({**trial.series, **trial.signals}, trial.event_list(), trial.attrs, False, trial)


def read_run(path: Path, min_steps: int = 1) -> Run:
    """The trial or live log at ``path``, its series checked (at least ``min_steps`` steps:
    :func:`~marsecli.io.series.checked_series`); any other file, or a run without the datasets
    :data:`NEEDED` (a trial: every series) or whose events do not match their names, is refused
    in one line."""
    path = Path(path)
    artifact = read_either(path, TRIAL, LIVE)
    if artifact.schema == TRIAL.schema:
        return Run.of_trial(TrialRecord.of_artifact(artifact, path, min_steps))
    series = {k.removeprefix("signals/"): v for k, v in artifact.data.items()}
    missing = [name for name in NEEDED if name not in series]
    if missing:
        raise InputError(f"{path}: no dataset {missing[0]!r}; not a complete trial or live log")
    if not len(series["t"]):
        raise InputError(
            f"{path}: a live session that ended before its first tick, nothing to show "
            f"(its stop: {artifact.attrs.get('stop_cause') or 'not logged'})"
        )
    # its sample period is that of its first two ticks
    checked_series({name: series[name] for name in NEEDED}, path, max(min_steps, 2))
    # the loop's log keeps its events as [t, name, joint, value]
    events = [(float(e[0]), str(e[1])) for e in artifact.attrs.get("event_log", [])]
    return Run(series, events, artifact.attrs, True)
