"""``marse live mirror``'s, ``marse live kinect``'s and ``marse replay``'s results
(:mod:`marsecli.live.session`, :mod:`marsecli.live.replay`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact, quantity


@dataclass(frozen=True, kw_only=True)
class LiveResult(Result):
    """One live session: its ticks' timing, the reference held, the supervisor's stop and
    events; its frames (a Kinect session), the wearer model, the log and the recording."""

    ticks: dict = fact()
    delay_s: float = quantity("s")
    reference_held_ticks: int = fact()
    projected_samples: int = fact()
    protective_stop_s: float | None = quantity("s")
    stop_cause: str | None = fact()
    events: dict[str, int] = fact()
    frames: int | None = fact(optional=True)
    frame_counts: dict | None = fact(optional=True)
    wearer_model: str | None = fact(optional=True)
    out: str | None = fact(optional=True)
    recorded: list[str] | None = fact(optional=True)
    record: str | None = fact(optional=True)


@dataclass(frozen=True, kw_only=True)
class ReplayResult(Result):
    """A recording replayed: the samples sent per stream and how long it took."""

    streams: dict[str, int] = fact()
    seconds: float = quantity("s", "duration")
