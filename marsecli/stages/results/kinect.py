"""``marse synth kinect``'s and ``marse ingest kinect``'s results
(:mod:`marsecli.stages.kinect`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact, spread


@dataclass(frozen=True, kw_only=True)
class SynthKinectResult(Result):
    """A synthetic Kinect recording and its ground truth."""

    frames: int = fact()
    out: str = fact()
    truth: str = fact()


@dataclass(frozen=True, kw_only=True)
class IngestKinectResult(Result):
    """An ingested Kinect set: its frames read, dropped and kept (the readers' counts, which
    depend on the layout) and its splits' sizes, and what a mended CSV reader recovered."""

    out: str = fact()
    counts: dict = spread()
    recovered: list[str] | None = fact(optional=True)
