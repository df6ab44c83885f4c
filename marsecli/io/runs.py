"""A run read alike whether it was simulated or live: a trial (``contracts.TRIAL``) or a live
session's log (``contracts.LIVE``), with its series under one set of names and its safety
supervisor's events as (time, name), for the commands that show or measure one run (plot,
view, evaluate)."""

from dataclasses import dataclass
from pathlib import Path

from numpy.typing import NDArray

from marsecli.errors import InputError, SchemaError
from marsecli.io.artifacts import Artifact
from marsecli.io.contracts import LIVE, TRIAL, read_either
from marsecli.io.jsontext import field

__all__ = ["NEEDED", "Run", "read_run"]

#: What every run holds: time, joints, their reference and the commanded torque.
NEEDED = ("t", "q", "q_ref", "tau_cmd")


@dataclass(frozen=True)
class Run:
    """A run as read: its ``artifact``, its ``series`` (a trial's ``signals/`` without the
    prefix, so that ``supervisor_mode`` is found in both kinds), its supervisor's ``events``
    (time s, name) and whether it was ``live``."""

    artifact: Artifact
    series: dict[str, NDArray]
    events: list[tuple[float, str]]
    live: bool


def read_run(path: Path, needed: tuple[str, ...] = NEEDED) -> Run:
    """The trial or live log at ``path``; any other file, or a run without the datasets
    ``needed`` or whose events do not match their names, is refused in one line."""
    path = Path(path)
    artifact = read_either(path, TRIAL, LIVE)
    series = {k.removeprefix("signals/"): v for k, v in artifact.data.items()}
    missing = [name for name in needed if name not in series]
    if missing:
        raise InputError(f"{path}: no dataset {missing[0]!r}; not a complete trial or live log")
    live = artifact.schema == LIVE.schema
    if live and "t" in series and not len(series["t"]):
        raise InputError(
            f"{path}: a live session that ended before its first tick, nothing to show "
            f"(its stop: {artifact.attrs.get('stop_cause') or 'not logged'})"
        )
    if live:  # the loop's log keeps its events as [t, name, joint, value]
        events = [(float(e[0]), str(e[1])) for e in artifact.attrs.get("event_log", [])]
    else:
        events = _trial_events(artifact, path)
    return Run(artifact, series, events, live)


def _trial_events(artifact: Artifact, path: Path) -> list[tuple[float, str]]:
    """A supervised trial's events as (time, name), its codes, times and names checked against
    each other (every code names an event; one time per code); none without a supervisor."""
    if "events/code" not in artifact.data:
        return []
    try:
        names = field(artifact.attrs, "events", list)
    except InputError as exc:
        raise SchemaError(f"{path}: its supervisor's attributes are malformed ({exc})") from None
    codes, times = artifact.data["events/code"], artifact.data.get("events/t")
    if (
        not all(isinstance(name, str) for name in names)
        or times is None
        or codes.ndim != 1
        or codes.shape != times.shape
        or codes.dtype.kind not in "iu"
        or (codes.size and not 0 <= codes.min() <= codes.max() < len(names))
    ):
        raise SchemaError(f"{path}: its supervisor's event codes, times and names do not match")
    return [(float(t), names[int(c)]) for t, c in zip(times, codes, strict=True)]
