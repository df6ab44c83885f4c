"""``marse plot``: one figure of one simulated trial or live session's log
(:mod:`marsecli.io.runs`), drawn by :mod:`marsecli.report.trial_plots` to a PNG."""

from pathlib import Path

from marsecli.io.runs import read_run
from marsecli.report.trial_plots import plot_trial
from marsecli.robot.arm import Arm
from marsecli.stages.results.report import PlotResult

__all__ = ["plot"]


def plot(arm: Arm, path: Path, what: str, out: Path) -> PlotResult:
    """Draw the figure ``what`` of the trial or live log ``path`` to ``out`` (PNG)."""
    run = read_run(path, min_steps=2)
    kind = "live session" if run.live else "simulated trial"
    plot_trial(arm, run.series, run.attrs, what, out, run.events, kind)
    return PlotResult(out=str(out), what=what, source=str(path), of=kind)
