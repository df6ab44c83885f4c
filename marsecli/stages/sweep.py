"""Stage of ``marse sweep``: a grid of controller × trajectory × subject × seed trials run as
independent tasks, each a simulated trial reduced to its metrics; every finished task's row is
made durable in the sweep's journal before it counts, and the HDF5 table is built from the rows
at the end (:mod:`marsecli.io.sweeptable`), so a sweep stopped in any way (Ctrl-C, SIGTERM,
SIGKILL at any byte) resumes where it stopped when the same command is run again.

Resume rules. The journal's header records what the results depend on (the grid's tasks, the
config file's text, the MPC, trajectory and robot files, ``duration``, the marse version) and
their hash. A run whose hash differs is refused, saying what changed, unless ``restart`` (the
sweep's own table and journal are then replaced; the old table stays until the new one is
complete). Tasks with a row are not run again; with ``retry_failed`` the failed ones are. A
torn last row (a kill while it was written) is dropped, counted, and its task runs again. A
duplicate grid entry (``smc,smc``, seeds ``0-3,2-5``) runs once, and the result says so.

Where the tasks run: ``scheduler="local"`` starts an embedded Dask cluster (``workers``
processes, one thread each), an address ``tcp://host:port`` uses a running Dask cluster, and
``"none"`` runs them one after the other in this process (no Dask needed: the path that always
works). A subject ``random`` draws a new wearer from each seed, so ``--subjects random --seeds
0-199`` is 200 random wearers. A task that fails is a row with its error, listed in the
summary; it does not stop the sweep. The summary gives, per controller, the distribution of
the mean RMS over the grid (quartiles) and a box plot beside the table, and the run's
throughput: the tasks it ran per minute of wall time, the cluster's start-up included.

Bounds checked before any work: at most :data:`MAX_TASKS` tasks in one grid, seeds between 0
and 2**63 - 1, ``workers`` (:func:`~marsecli.tasks.check_workers`), a positive finite
``duration``.
"""

import hashlib
import json
import math
import os
import time
from itertools import product
from pathlib import Path

import numpy as np

from marsecli import __version__
from marsecli.control.registry import ControllerSpec
from marsecli.errors import InputError, MarseError
from marsecli.io.contracts import SWEEP_JOURNAL
from marsecli.io.outputs import OutputError, atomic_path, note_input
from marsecli.io.sweeptable import (
    SweepJournal,
    journal_path,
    read_journal,
    read_sweep,
    rows_of_table,
    write_sweep,
)
from marsecli.report.figures import figure
from marsecli.robot.arm import Arm, arm_to_toml
from marsecli.stages.trials import simulated_metrics
from marsecli.tasks import check_workers, run_tasks

__all__ = ["MAX_SEED", "MAX_TASKS", "parse_seeds", "run_sweep", "summarise"]

#: The most tasks one sweep's grid may hold (split a larger study into several sweeps).
MAX_TASKS = 100_000
#: The largest seed (the table stores seeds as 64-bit integers).
MAX_SEED = 2**63 - 1


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``0,3,7`` and ranges ``0-199`` (inclusive), comma-separated, in order (a seed
    given twice is there twice: the grid merges it); at most :data:`MAX_TASKS` of them."""
    spans: list[tuple[int, int]] = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        first, dash, last = part.partition("-")
        try:
            low, high = int(first), int(last if dash else first)
        except ValueError:
            raise InputError(f"--seeds takes numbers and ranges like 0-199, not '{text}'") from None
        if high < low:
            raise InputError(f"--seeds: the range {part} runs backwards; write {high}-{low}")
        if high > MAX_SEED:
            raise InputError(f"--seeds: {high} is too large; seeds run from 0 to {MAX_SEED}")
        spans.append((low, high))
    if not spans:
        raise InputError("--seeds needs at least one seed")
    count = sum(high - low + 1 for low, high in spans)
    if count > MAX_TASKS:
        raise InputError(
            f"--seeds '{text}' gives {count} seeds; a sweep runs at most {MAX_TASKS} tasks "
            "(split it into several sweeps)"
        )
    return [seed for low, high in spans for seed in range(low, high + 1)]


def _task(arm: Arm, spec: dict, settings: dict) -> dict:
    """One task: the trial of ``spec`` reduced in memory to its row (an error row if it
    fails)."""
    start = time.perf_counter()
    row = {**spec, "error": "", "rms_rad": np.full(7, np.nan)}
    row.update(mean_rms_rad=np.nan, chattering_index=np.nan, violation_steps=-1)
    try:
        metrics = simulated_metrics(
            arm,
            controller=spec["controller"],
            trajectory=spec["trajectory"],
            subject=None if spec["subject"] == "none" else spec["subject"],
            seed=spec["seed"],
            **settings,
        )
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
    except (OSError, MemoryError) as exc:  # this task's resources; --retry-failed runs it again
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["elapsed_s"] = time.perf_counter() - start
    return row


def _failed(spec: dict, exc: BaseException) -> dict:
    """The row of a task whose worker failed (died, was cancelled) on a Dask cluster."""
    row = {**spec, "error": f"worker failed: {type(exc).__name__}: {exc}", "elapsed_s": np.nan}
    row.update(rms_rad=np.full(7, np.nan), mean_rms_rad=np.nan, chattering_index=np.nan)
    row["violation_steps"] = -1
    return row


def _unique(values: list) -> tuple[list, list]:
    """``values`` without repeats (first appearance kept) and the repeated ones."""
    seen: set = set()
    repeated = [v for v in values if v in seen or seen.add(v)]
    return list(dict.fromkeys(values)), list(dict.fromkeys(repeated))


def _grid(controllers, trajectories, subjects, seeds) -> tuple[list[dict], dict]:
    """The grid's tasks and the entries given more than once (merged: each runs once; repeated
    seeds as ranges)."""
    for controller in controllers:  # an unknown name is refused with the nearest
        ControllerSpec.parse(controller)
    if not (controllers and trajectories and subjects and seeds):
        raise InputError("a sweep needs at least one controller, trajectory, subject and seed")
    axes, merged = {}, {}
    for name, values in (
        ("controllers", controllers),
        ("trajectories", trajectories),
        ("subjects", subjects),
        ("seeds", seeds),
    ):
        axes[name], repeated = _unique(list(values))
        if repeated:
            merged[name] = _seed_text(repeated) if name == "seeds" else repeated
    size = math.prod(len(v) for v in axes.values())
    if size > MAX_TASKS:
        raise InputError(
            f"the grid has {size} tasks ({' x '.join(str(len(v)) for v in axes.values())}); a "
            f"sweep runs at most {MAX_TASKS} (split it into several sweeps)"
        )
    grid = [
        {
            "task": f"{c}|{t}|{s}|{seed}",
            "controller": c,
            "trajectory": t,
            "subject": s,
            "seed": seed,
        }
        for c, t, s, seed in product(*axes.values())
    ]
    return grid, merged


def _seed_text(seeds: list[int]) -> str:
    """Seeds as sorted ranges (``0-3,7``): the grid attribute stays small for any grid."""
    spans: list[list[int]] = []
    for seed in sorted(seeds):
        if spans and seed == spans[-1][1] + 1:
            spans[-1][1] = seed
        else:
            spans.append([seed, seed])
    return ",".join(str(a) if a == b else f"{a}-{b}" for a, b in spans)


def _is_file_name(trajectory: str) -> bool:
    """Whether a trajectory names a task-space CSV file (else one of the built-in exercises)."""
    return trajectory.lower().endswith(".csv")


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


_CHANGES = {
    "tasks": "another grid (other controllers, trajectories, subjects or seeds)",
    "config_text": "another config file text",
    "mpc": "another MPC file",
    "trajectory_files": "changed trajectory files",
    "robot": "another robot",
    "duration_s": "another --duration",
    "marse_version": "another marse version",
}


def _header(arm, grid, config, mpc, duration) -> dict:
    """The journal's header: the grid, what its rows depend on, and the hash of that."""
    specs = {key: sorted({spec[key] for spec in grid}) for key in ("controller", "trajectory")}
    config_text = Path(config).read_text() if config else ""
    files = {t: _sha256(Path(t).read_bytes()) for t in specs["trajectory"] if Path(t).is_file()}
    depends = {
        "tasks": _sha256("\n".join(sorted(spec["task"] for spec in grid)).encode()),
        "config_text": _sha256(config_text.encode()),
        "mpc": None if mpc is None else _sha256(Path(mpc).read_bytes()),
        "trajectory_files": files,
        "robot": _sha256(arm_to_toml(arm).encode()),
        "duration_s": duration,
        "marse_version": __version__,
    }
    return {
        "schema": SWEEP_JOURNAL.schema,
        "config_hash": _sha256(json.dumps(depends, sort_keys=True).encode()),
        "depends": depends,
        "grid": {
            "controllers": list(dict.fromkeys(s["controller"] for s in grid)),
            "trajectories": list(dict.fromkeys(s["trajectory"] for s in grid)),
            "subjects": list(dict.fromkeys(s["subject"] for s in grid)),
            "seeds": _seed_text([s["seed"] for s in grid]),
            "config": None if config is None else str(config),
            "mpc": None if mpc is None else str(mpc),
            "duration_s": duration,
        },
        "config_text": config_text,
    }


def _refuse_changed(out: Path, theirs: dict, ours: dict) -> None:
    """Refuse to resume a sweep whose rows depend on something else than this run's."""
    old = theirs.get("depends") or {}
    changed = [why for key, why in _CHANGES.items() if old.get(key) != ours["depends"][key]]
    what = "; ".join(changed) or "another configuration"
    if not old:
        what = "unknown settings (its table records no config hash: an older marse wrote it)"
    raise InputError(
        f"{out}: its finished tasks were run with {what}; give --restart to start this sweep "
        "over (its table is replaced when the new one is complete), or another --out"
    )


def _resume(out: Path, journal: Path, header: dict, restart: bool) -> tuple[dict, int, bool]:
    """The rows already finished (by task), the torn rows dropped, and whether anything but
    the table itself holds them (a journal)."""
    if journal.exists():
        theirs, rows, torn = read_journal(journal)
        if restart:
            return {}, torn, True
        if theirs.get("config_hash") != header["config_hash"]:
            _refuse_changed(out, theirs, header)
        return {row["task"]: row for row in rows}, torn, True  # a later row of a task wins
    if out.exists():
        if restart:
            return {}, 0, True
        table = read_sweep(out)
        attrs = table["attrs"]
        if attrs.get("config_hash") != header["config_hash"]:
            theirs = {"depends": json.loads(attrs.get("depends", "{}"))}
            _refuse_changed(out, theirs, header)
        return {row["task"]: row for row in rows_of_table(table["columns"])}, 0, False
    return {}, 0, True


class _Unchanged(Exception):
    """Nothing to run and the table is already the grid's: leave it untouched."""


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
    restart: bool = False,
    retry_failed: bool = False,
    inputs: tuple[Path, ...] = (),
    progress=None,
) -> dict:
    """Run the grid's tasks not yet finished in the sweep ``out`` (module docstring: resume
    rules) and return the summary; ``progress`` is called with each finished row, ``inputs``
    names further files the command reads (e.g. the robot's), which ``out`` must not be.

    Everything is checked before a task runs. Ctrl-C or SIGTERM end the run
    (``KeyboardInterrupt`` / :class:`~marsecli.io.outputs.Stopped`) with every finished row
    kept in the journal; the table is then left as it was.
    """
    out = Path(out)
    grid, merged = _grid(controllers, trajectories, subjects, seeds)
    check_workers(workers)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InputError(f"--duration must be a positive number of seconds, not {duration}")
    journal = journal_path(out)
    _check_outputs(
        out, journal, [config, mpc, *inputs, *map(Path, {s["trajectory"] for s in grid})]
    )
    header = _header(arm, grid, config, mpc, duration)
    settings = {"config": config, "mpc": mpc, "duration": duration}
    ran, kept, todo, wall = 0, {}, [], 0.0
    try:
        with atomic_path(out) as table:  # out checked now; the table is committed at the end
            kept, torn, journalled = _resume(out, journal, header, restart)
            if retry_failed:
                kept = {task: row for task, row in kept.items() if not row["error"]}
            todo = [spec for spec in grid if spec["task"] not in kept]
            if not todo and not journalled and not torn and not restart:
                raise _Unchanged
            writer = SweepJournal(journal, header, kept.values(), shown=journal)

            def keep(row: dict) -> None:
                nonlocal ran
                kept[row["task"]] = writer.append(row)
                ran += 1
                if progress:
                    progress(kept[row["task"]])

            try:
                tasks = [(spec, settings) for spec in todo]
                start = time.perf_counter()
                run_tasks(
                    _task,
                    tasks,
                    keep,
                    shared=(arm,),
                    scheduler=scheduler,
                    workers=workers,
                    fail=lambda task, exc: _failed(task[0], exc),
                )
                wall = time.perf_counter() - start
            finally:
                writer.close()
            attrs = {
                "grid": header["grid"],
                "config_text": header["config_text"],
                "config_hash": header["config_hash"],
                "depends": header["depends"],
            }
            write_sweep(table, [kept[spec["task"]] for spec in grid], attrs)
        journal.unlink(missing_ok=True)  # compacted: its rows are the table's now
    except _Unchanged:
        torn = 0
    return {
        **summarise(out),
        "ran": ran,
        "skipped": len(grid) - len(todo),
        "merged": merged,
        "torn_rows_dropped": torn,
        "throughput": _throughput(ran, wall, scheduler, workers),
    }


def _throughput(ran: int, wall: float, scheduler: str, workers: int) -> dict:
    """This run's tasks per minute of wall time (the cluster's start-up included), and where
    they ran."""
    return {
        "tasks_run": ran,
        "wall_s": wall,
        "trials_per_minute": ran / wall * 60.0 if ran and wall > 0 else None,
        "scheduler": scheduler,
        "workers": {"none": 1, "local": workers}.get(scheduler),  # a cluster's own: not known
    }


def _check_outputs(out: Path, journal: Path, inputs: list) -> None:
    """Refuse a table or journal that is one of the sweep's inputs (before any work)."""
    given = [Path(p) for p in inputs if p is not None and Path(p).exists()]
    for path in given:
        note_input(path)
    for output in (out, journal):
        if not output.exists():
            continue
        info = os.stat(output)
        for path in given:
            other = os.stat(path)
            if (other.st_dev, other.st_ino) == (info.st_dev, info.st_ino):
                raise OutputError(
                    f"{output}: is also an input of this command ({path}); give another --out"
                )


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
