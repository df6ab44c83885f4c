"""A sweep's summary (:mod:`marsecli.stages.sweep`): per controller the quartiles of the mean
RMS over its finished tasks, the failures, and their box plot."""

from pathlib import Path

import numpy as np

from marsecli.io.outputs import file_named
from marsecli.io.sweeptable import read_sweep
from marsecli.report.figures import figure

__all__ = ["plot_path", "summarise"]


def plot_path(table: Path) -> Path:
    """Where ``marse sweep`` draws the box plot of the table ``table``: beside it."""
    return file_named(table).with_suffix(".png")


def summarise(path: Path, plot: Path, *, shown: Path | None = None) -> dict:
    """Per controller the quartiles of the mean RMS over the finished tasks of the table
    ``path`` (``shown`` is its name in the summary, ``path`` by default), the failures, and
    their box plot drawn into ``plot`` (none when no task finished)."""
    table = read_sweep(path)
    columns = table["columns"]
    controllers = list(dict.fromkeys(columns["controller"]))
    names = np.asarray(columns["controller"])
    ok = np.array([e == "" for e in columns["error"]], bool)
    rms = np.asarray(columns["mean_rms_rad"])
    per = {}
    for controller in controllers:
        mine = ok & (names == controller)
        values = rms[mine]
        per[controller] = {
            "tasks": int(np.sum(names == controller)),
            "finished": int(mine.sum()),
            "mean_rms_rad_quartiles": np.percentile(values, [0, 25, 50, 75, 100]).tolist()
            if len(values)
            else None,
            "violation_steps": int(np.asarray(columns["violation_steps"])[mine].sum()),
        }
    drawn = any(v["finished"] for v in per.values())
    if drawn:
        with figure(plot, size=(7.0, 4.0)) as axes:
            ax = axes[0, 0]
            shown = [c for c in controllers if per[c]["finished"]]
            values = [rms[ok & (names == c)] * 1e4 for c in shown]
            ax.boxplot(values, tick_labels=shown)
            ax.set_ylabel("mean RMS tracking error (1e-4 rad)")
            ax.set_title(f"sweep of {len(rms)} simulated trials")
    failures = [
        {"task": t, "error": e} for t, e in zip(columns["task"], columns["error"], strict=True) if e
    ]
    return {
        "out": str(shown or path),
        "tasks": len(rms),
        "controllers": per,
        "failures": failures,
        "plot": str(plot) if drawn else None,
        "simulated": True,
    }
