"""``marse synth myo``'s, ``marse ingest myo``'s and ``marse ingest ninapro``'s results
(:mod:`marsecli.stages.myo`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact, quantity


@dataclass(frozen=True, kw_only=True)
class SynthMyoResult(Result):
    """A synthetic Myo session folder."""

    folder: str = fact()
    layout: str = fact()
    sessions: list[str] = fact()
    emg_samples: int = fact()
    imu_samples: int = fact()
    seconds: float = quantity("s", "duration")
    steps: int = fact()


@dataclass(frozen=True, kw_only=True)
class EmgSetResult(Result):
    """An EMG window set: its windows, those labelled, per class, and its splits' sizes."""

    out: str = fact()
    windows: int = fact()
    labelled: int = fact()
    per_class: dict[str, int] = fact()
    train: int = fact()
    val: int = fact()
    test: int = fact()


@dataclass(frozen=True, kw_only=True)
class IngestMyoResult(EmgSetResult):
    """An EMG set of Myo recordings, with the windows dropped, the recordings left out, each
    recording's clock (in the JSON; a person reads it on stderr) and the EMG's saturation."""

    dropped: dict[str, int] = fact()
    left_out: list[str] | None = fact(optional=True)
    recordings: list[dict] = fact(json_only=True)
    emg_saturated_s: list[dict[str, float]] = quantity("s", "EMG saturated")
