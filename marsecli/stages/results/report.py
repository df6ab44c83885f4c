"""``marse plot``'s and ``marse report``'s results (:mod:`marsecli.stages.plot`,
:mod:`marsecli.stages.report`)."""

from dataclasses import dataclass

from marsecli.results import Result, fact


@dataclass(frozen=True, kw_only=True)
class PlotResult(Result):
    """A figure of an artifact."""

    out: str = fact()
    what: str = fact()
    source: str = fact()
    of: str = fact()


@dataclass(frozen=True, kw_only=True)
class ReportResult(Result):
    """The report's folder, its pages and its sections."""

    out: str = fact()
    index: str = fact()
    markdown: str = fact()
    sections: list[str] = fact()
