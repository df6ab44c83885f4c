"""Stage of ``marse sweep``: a grid of controller × trajectory × subject × seed trials run as
independent tasks, each a simulated trial reduced to its metrics, streamed into one HDF5 table
(:mod:`marsecli.io.sweeptable`) as tasks finish; tasks already in the table are not run again.

Where the tasks run: ``scheduler="local"`` starts an embedded Dask cluster (``workers``
processes, one thread each), an address ``tcp://host:port`` uses a running Dask cluster, and
``"none"`` runs them one after the other in this process (no Dask needed: the path that always
works). A subject ``random`` draws a new wearer from each seed, so ``--subjects random --seeds
0-199`` is 200 random wearers. A task that fails is a row with its error, listed in the
summary; it does not stop the sweep. The summary gives, per controller, the distribution of
the mean RMS over the grid (quartiles) and a box plot beside the table.
"""

import tempfile
import time
from itertools import product
from pathlib import Path

import numpy as np

from marsecli.control.controllers import CONTROLLERS
from marsecli.errors import InputError, MarseError
from marsecli.io.sweeptable import SweepTable, read_sweep
from marsecli.report.figures import figure
from marsecli.robot.arm import Arm
from marsecli.stages.trials import evaluate, simulate
from marsecli.tasks import run_tasks

__all__ = ["parse_seeds", "run_sweep", "summarise"]


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``0,3,7`` and ranges ``0-199`` (inclusive), comma-separated."""
    seeds: list[int] = []
    try:
        for part in filter(None, (p.strip() for p in text.split(","))):
            first, _, last = part.partition("-")
            seeds.extend(range(int(first), int(last or first) + 1))
    except ValueError:
        raise InputError(f"--seeds takes numbers and ranges like 0-199, not '{text}'") from None
    if not seeds:
        raise InputError("--seeds needs at least one seed")
    return seeds


def _task(arm: Arm, spec: dict, settings: dict) -> dict:
    """One task: the trial of ``spec`` reduced to its row (an error row if it fails)."""
    start = time.perf_counter()
    row = {**spec, "error": "", "rms_rad": np.full(7, np.nan)}
    row.update(mean_rms_rad=np.nan, chattering_index=np.nan, violation_steps=-1)
    try:
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "trial.h5"
            simulate(
                arm,
                path,
                controller=spec["controller"],
                trajectory=spec["trajectory"],
                subject=None if spec["subject"] == "none" else spec["subject"],
                seed=spec["seed"],
                **settings,
            )
            metrics = evaluate(arm, [path])["trials"][str(path)]
        row.update(
            rms_rad=np.asarray(metrics["rms_rad"]),
            mean_rms_rad=metrics["mean_rms_rad"],
            chattering_index=metrics["chattering_index"],
            violation_steps=sum(metrics["violations"].values()),
            error="diverged" if metrics["diverged"] else "",
        )
    except MarseError as exc:  # a task's own bad input is its result, not the sweep's end
        row["error"] = str(exc)
    except FloatingPointError as exc:
        row["error"] = f"diverged: {exc}"
    row["elapsed_s"] = time.perf_counter() - start
    return row


def _grid(controllers, trajectories, subjects, seeds) -> list[dict]:
    unknown = [c for c in controllers if c not in CONTROLLERS]
    if unknown:
        raise InputError(f"unknown controller '{unknown[0]}'; available: {', '.join(CONTROLLERS)}")
    if not (controllers and trajectories and subjects and seeds):
        raise InputError("a sweep needs at least one controller, trajectory, subject and seed")
    return [
        {
            "task": f"{c}|{t}|{s}|{seed}",
            "controller": c,
            "trajectory": t,
            "subject": s,
            "seed": seed,
        }
        for c, t, s, seed in product(controllers, trajectories, subjects, seeds)
    ]


def run_sweep(
    arm: Arm,
    out: Path,
    *,
    controllers: list[str],
    trajectories: list[str],
    subjects: list[str],
    seeds: list[int],
    config: Path | None = None,
    mpc: Path | None = None,
    duration: float | None = None,
    scheduler: str = "local",
    workers: int = 2,
    progress=None,
) -> dict:
    """Run the grid's tasks not yet in the table ``out`` and return the summary; ``progress``
    is called with each finished row."""
    grid = _grid(controllers, trajectories, subjects, seeds)
    settings = {"config": config, "mpc": mpc, "duration": duration}
    attrs = {
        "grid": {
            "controllers": controllers,
            "trajectories": trajectories,
            "subjects": subjects,
            "seeds": seeds,
            "config": None if config is None else str(config),
            "mpc": None if mpc is None else str(mpc),
            "duration_s": duration,
        },
        "config_text": Path(config).read_text() if config else "",
    }
    table = SweepTable(Path(out), attrs)
    done = table.done()
    todo = [spec for spec in grid if spec["task"] not in done]
    ran, interrupted = 0, False

    def keep(row: dict) -> None:
        nonlocal ran
        table.append(row)
        ran += 1
        if progress:
            progress(row)

    try:
        tasks = [(spec, settings) for spec in todo]
        run_tasks(_task, tasks, keep, shared=(arm,), scheduler=scheduler, workers=workers)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        table.close()
    return {
        **summarise(Path(out)),
        "ran": ran,
        "skipped": len(grid) - len(todo),
        "interrupted": interrupted,
    }


def summarise(path: Path) -> dict:
    """Per controller the quartiles of the mean RMS over its finished tasks, the failures, and
    a box plot (``<table>.png`` beside the table)."""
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
    plot = Path(path).with_suffix(".png")
    if any(v["finished"] for v in per.values()):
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
        "out": str(path),
        "tasks": len(rms),
        "controllers": per,
        "failures": failures,
        "plot": str(plot) if plot.exists() else None,
        "simulated": True,
    }
