"""A sweep's summary (:mod:`marsecli.stages.sweep`): per controller the quartiles of the mean
RMS over its finished tasks, the supervisor's interventions, the worst wearer and the command
that replays it, the failures and the command that runs them again, and their box plot."""

import json
import shlex
from pathlib import Path

import numpy as np

from marsecli.control import catalogue
from marsecli.io.outputs import file_named
from marsecli.io.sweeptable import SweepTable
from marsecli.report.figures import figure

__all__ = ["logarithmic", "plot_path", "replay_command", "retry_command", "summarise", "worst_path"]


def plot_path(table: Path) -> Path:
    """Where ``marse sweep`` draws the box plot of the table ``table``: beside it."""
    return file_named(table).with_suffix(".png")


def worst_path(table: Path, controller: str) -> Path:
    """Where ``marse sweep`` writes the trial of ``controller``'s worst wearer: beside the
    table ``table``, which names it."""
    table = file_named(table)
    return table.with_name(f"{table.stem}.worst-{controller}.h5")


def replay_command(grid: dict, task: dict, out: Path) -> str:
    """The ``marse simulate`` command that runs the sweep task ``task`` (its controller,
    trajectory, subject and seed) of the sweep whose ``grid`` attribute is given, with that
    sweep's config, MPC, disturbance model, wearer model, duration, supervisor and robot,
    writing ``out``."""
    words = ["marse", "simulate", "--controller", task["controller"]]
    words += ["--trajectory", task["trajectory"]]
    if task["subject"] != "none":
        words += ["--subject", task["subject"]]
    words += ["--seed", str(task["seed"])]
    given = [("--config", "config"), ("--duration", "duration_s"), ("--robot", "robot")]
    given.append(("--wearer-model", "wearer_model"))
    entry = catalogue.entry(task["controller"])
    if entry.uses_mpc:
        given.append(("--mpc", "mpc"))
    if entry.learned:
        given.append(("--disturbance", "disturbance"))
    words += _given_words(grid, given)
    if grid.get("supervised", True):
        words.append("--supervisor")
    return shlex.join([*words, "--out", str(out)])


def retry_command(grid: dict, out: Path, scheduler: str, workers: int) -> str:
    """The ``marse sweep … --retry-failed`` command that runs the failed tasks of the sweep
    ``out`` again, where they ran (``scheduler``, ``workers``): its grid, config, model files,
    duration, supervisor and robot as its ``grid`` attribute records them, so that the sweep
    accepts it as its own."""
    words = ["marse", "sweep", "--out", str(out)]
    for option, key in (("--controllers", "controllers"), ("--trajectories", "trajectories")):
        words += [option, ",".join(grid[key])]
    words += ["--subjects", ",".join(grid["subjects"]), "--seeds", str(grid["seeds"])]
    given = [("--config", "config"), ("--mpc", "mpc"), ("--disturbance", "disturbance")]
    given += [("--wearer-model", "wearer_model"), ("--duration", "duration_s")]
    words += _given_words(grid, [*given, ("--robot", "robot")])
    if not grid.get("supervised", True):
        words += ["--supervisor", "false"]
    words += ["--scheduler", scheduler]
    if scheduler == "local":
        words += ["--workers", str(workers)]
    return shlex.join([*words, "--retry-failed"])


def _given_words(grid: dict, options: list[tuple[str, str]]) -> list[str]:
    """The command-line words of each (option, key) the sweep's ``grid`` record holds a value
    for, in the order given."""
    return [
        word
        for option, key in options
        if grid.get(key) is not None
        for word in (option, str(grid[key]))
    ]


def summarise(path: Path, plot: Path, *, shown: Path | None = None) -> dict:
    """Per controller the quartiles of the mean RMS over the finished tasks of the table
    ``path`` (``shown`` is its name in the summary, ``path`` by default), the supervisor's
    interventions, the worst wearer (its task and replay command), the failures, and their box
    plot drawn into ``plot`` (none when no task finished)."""
    table = SweepTable.read(path)
    name = shown or path
    columns = table.columns
    grid = json.loads(table.attrs.get("grid", "{}"))
    controllers = list(dict.fromkeys(columns["controller"]))
    names = np.asarray(columns["controller"])
    ok = np.array([e == "" for e in columns["error"]], bool)
    rms = np.asarray(columns["mean_rms_rad"])
    interventions = np.asarray(columns["interventions"])
    stops = np.isfinite(np.asarray(columns["stop_s"]))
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
            "interventions": int(interventions[mine].sum()),
            "trials_with_interventions": int(np.sum(interventions[mine] > 0)),
            "protective_stops": int(np.sum(stops & mine)),
            "worst": _worst(columns, np.flatnonzero(mine), grid, worst_path(name, controller)),
        }
    drawn = any(v["finished"] for v in per.values())
    if drawn:
        with figure(plot, size=(7.0, 4.0)) as axes:
            ax = axes[0, 0]
            shown = [c for c in controllers if per[c]["finished"]]
            values = [rms[ok & (names == c)] * 1e4 for c in shown]
            ax.boxplot(values, tick_labels=shown)
            if logarithmic(values):
                ax.set_yscale("log")
            ax.set_ylabel("mean RMS tracking error (1e-4 rad)")
            ax.set_title(f"sweep of {len(rms)} simulated trials")
    failures = [
        {"task": t, "error": e} for t, e in zip(columns["task"], columns["error"], strict=True) if e
    ]
    return {
        "out": str(name),
        "tasks": len(rms),
        "supervised": bool(grid.get("supervised", False)),
        "controllers": per,
        "failures": failures,
        "plot": str(plot) if drawn else None,
        "simulated": True,
    }


def logarithmic(values: list[np.ndarray]) -> bool:
    """Whether a box plot of ``values`` (one array per controller) needs a logarithmic axis:
    every value positive and the controllers' medians more than a decade apart, where a linear
    axis would flatten the better controllers' boxes to a line."""
    finite = [v[np.isfinite(v)] for v in values]
    if not all(len(v) for v in finite) or any(np.any(v <= 0) for v in finite):
        return False
    medians = [float(np.median(v)) for v in finite]
    return max(medians) > 10 * min(medians)


def _worst(columns: dict, rows: np.ndarray, grid: dict, out: Path) -> dict | None:
    """The task of ``rows`` with the largest mean RMS, and the command that replays it."""
    if not len(rows):
        return None
    k = int(rows[np.argmax(np.asarray(columns["mean_rms_rad"])[rows])])
    keys = ("task", "controller", "trajectory", "subject", "seed", "mean_rms_rad")
    task = {key: columns[key][k] for key in keys}
    task["seed"], task["mean_rms_rad"] = int(task["seed"]), float(task["mean_rms_rad"])
    task["interventions"] = int(columns["interventions"][k])
    return {**task, "command": replay_command(grid, task, out)}
