"""Stage of ``marse sweep``: a grid of controller × trajectory × subject × seed trials run as
independent tasks, each a simulated trial reduced to its metrics; every finished task's row is
made durable in the sweep's journal before it counts, and the HDF5 table is built from the rows
at the end (:mod:`marsecli.io.sweeptable`), so a sweep stopped in any way (Ctrl-C, SIGTERM,
SIGKILL at any byte) resumes where it stopped when the same command is run again.

Resume rules. The journal's header records what the results depend on (the grid's tasks, the config
file's text, the MPC, disturbance, wearer, trajectory and robot files, ``duration``, the marse
version) and their hash. A run whose hash differs is refused, saying what changed (but not a
``retry_failed`` run that only gives an MPC or disturbance file no finished task used: the remedy
of tasks that failed for want of it), unless ``restart`` (the sweep's own table and journal are
then replaced; the old table stays until the new one is complete). Tasks with a row are not run
again; with ``retry_failed`` the failed ones are. A torn last row (a kill while it was written) is
dropped, counted, and its task runs again. A duplicate grid entry (``smc,smc``, seeds ``0-3,2-5``)
runs once, and the result says so.

Where the tasks run: ``scheduler="local"`` starts an embedded Dask cluster (``workers``
processes, one thread each), an address ``tcp://host:port`` uses a running Dask cluster, and
``"none"`` runs them one after the other in this process (no Dask needed: the path that always
works). A subject ``random`` draws a new wearer from each seed, so ``--subjects random --seeds
0-199`` is 200 random wearers. A task that fails is a row with its error, listed in the
summary with the command that runs the failed tasks again (``retry``); it does not stop the
sweep. The summary gives, per controller, the distribution of
the mean RMS over the grid (quartiles), the supervisor's interventions, the worst wearer with
the ``marse simulate`` command that replays it (its trial written beside the table, so the
report can show it), a box plot beside the table, and the run's throughput: the tasks it ran per
minute of wall time, the cluster's start-up included.

Every controller runs inside the safety supervisor unless ``supervised`` is false (a law
studied alone). Each worker builds a tuned MPC once and loads a disturbance model once, and
reuses them for every task it runs (:class:`~marsecli.stages.sweep_worker.WorkerState`).

Bounds checked before any work: at most :data:`MAX_TASKS` tasks in one grid, seeds between 0
and 2**63 - 1, ``workers`` (:func:`~marsecli.tasks.check_workers`), the scheduler
(:func:`~marsecli.tasks.check_scheduler`), a positive finite ``duration``.
"""

import time
from pathlib import Path

import numpy as np

from marsecli.errors import MarseError
from marsecli.io.outputs import atomic_path, claim_outputs, discard, reading_outputs
from marsecli.io.sweeptable import SweepJournal, SweepTable, journal_path
from marsecli.results.sweep import SweepResult, Throughput
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.stages.sweep_grid import sweep_grid
from marsecli.stages.sweep_journal import journal_header, resume
from marsecli.stages.sweep_summary import plot_path, retry_command, summarise, worst_path
from marsecli.stages.sweep_worker import WorkerState, replay_worst
from marsecli.stages.trial_request import (
    TrialRequest,
    check_duration,
    grid_mpc,
    learned_only,
)
from marsecli.tasks import check_scheduler, check_workers, run_tasks
from marsecli.testpoint import pause

__all__ = ["run_sweep"]


def _request(spec: dict, settings: dict) -> TrialRequest:
    """The trial of the grid task ``spec`` under the sweep's ``settings`` (its disturbance model
    only for a learning-based controller)."""
    subject = None if spec["subject"] == "none" else spec["subject"]
    given = {"trajectory": spec["trajectory"], "subject": subject, "seed": spec["seed"]}
    model = learned_only(spec["controller"], settings["disturbance"])
    settings = {**settings, "disturbance": model}
    return TrialRequest(spec["controller"], **given, **settings)


def _empty_row(spec: dict) -> dict:
    row = {**spec, "error": "", "rms_rad": np.full(N_JOINTS, np.nan)}
    row.update(mean_rms_rad=np.nan, chattering_index=np.nan, violation_steps=-1)
    row.update(interventions=-1, stop_s=np.nan)
    return row


def _task(arm: Arm, state: WorkerState, spec: dict, settings: dict) -> dict:
    """One task: the trial of ``spec`` reduced in memory to its row (an error row if it
    fails), on a worker whose ``state`` keeps what every task reuses."""
    start = time.perf_counter()
    row = _empty_row(spec)
    try:
        metrics = state.metrics(arm, _request(spec, settings))
        row.update(
            rms_rad=np.asarray(metrics["rms_rad"]),
            mean_rms_rad=metrics["mean_rms_rad"],
            chattering_index=metrics["chattering_index"],
            violation_steps=sum(metrics["violations"].values()),
            interventions=metrics["supervisor_events"],
            stop_s=np.nan if metrics["protective_stop_s"] is None else metrics["protective_stop_s"],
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
    row = _empty_row(spec)
    row.update(error=f"worker failed: {type(exc).__name__}: {exc}", elapsed_s=np.nan)
    return row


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
    disturbance: Path | None = None,
    wearer_model: Path | None = None,
    duration: float | None = None,
    supervised: bool = True,
    robot: Path | None = None,
    scheduler: str = "local",
    workers: int = 2,
    restart: bool = False,
    retry_failed: bool = False,
    progress=None,
) -> SweepResult:
    """Run the grid's tasks not yet finished in the sweep ``out`` (module docstring: resume
    rules) and return the summary; ``progress`` is called with each finished row, ``robot`` is
    the file ``arm`` was read from (None: the built-in arm), named in the replay commands;
    ``disturbance`` is the learning-based controllers' model, ``wearer_model`` the identified
    wearer every controller's nominal model carries.

    Everything is checked before a task runs. Ctrl-C or SIGTERM end the run
    (``KeyboardInterrupt`` / :class:`~marsecli.io.outputs.Stopped`) with every finished row
    kept in the journal; the table is then left as it was.
    """
    out = Path(out)
    grid, merged = sweep_grid(controllers, trajectories, subjects, seeds)
    check_workers(workers)
    check_scheduler(scheduler)
    check_duration(duration)
    journal, plot = journal_path(out), plot_path(out)
    mpc = grid_mpc(controllers, mpc)
    files = [config, mpc, disturbance, wearer_model, robot]
    files += map(Path, {s["trajectory"] for s in grid})
    worst = {c: worst_path(out, c) for c in dict.fromkeys(s["controller"] for s in grid)}
    claim_outputs([out, journal, plot, *worst.values()], inputs=files)
    models = {"disturbance": disturbance, "wearer_model": wearer_model}
    header = journal_header(arm, grid, config, mpc, duration, supervised, robot, **models)
    settings = {"config": config, "mpc": mpc, **models}
    settings.update(duration=duration, supervised=supervised)
    ran, kept, todo, wall = 0, {}, [], 0.0
    try:
        with atomic_path(out) as table:  # out checked now; the table is committed at the end
            with reading_outputs():  # this sweep's own table and journal, not its inputs
                kept, torn, journalled = resume(out, journal, header, restart, retry_failed)
            if retry_failed:
                kept = {task: row for task, row in kept.items() if not row["error"]}
            todo = [spec for spec in grid if spec["task"] not in kept]
            state = WorkerState()
            if not todo and not journalled and not torn and not restart:
                raise _Unchanged
            writer = SweepJournal(journal, header, kept.values(), shown=journal)

            def keep(row: dict) -> None:
                nonlocal ran
                kept[row["task"]] = writer.append(row)
                pause("sweep-row")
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
                    shared=(arm, state),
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
            SweepTable([kept[spec["task"]] for spec in grid], attrs).write(table)
            summary = summarise(table, plot, shown=out)
            replay_worst(arm, summary, worst, lambda spec: _request(spec, settings))
        discard(journal)  # compacted: its rows are the table's once it is committed
    except _Unchanged:
        torn, summary = 0, summarise(out, plot)
    return SweepResult(
        **summary,
        ran=ran,
        skipped=len(grid) - len(todo),
        merged=merged,
        torn_rows_dropped=torn,
        retry=retry_command(header["grid"], out, scheduler, workers)
        if summary["failures"]
        else None,
        throughput=_throughput(ran, wall, scheduler, workers, state),
    )


def _throughput(
    ran: int, wall: float, scheduler: str, workers: int, state: WorkerState
) -> Throughput:
    """This run's tasks per minute of wall time (the cluster's start-up included), where they
    ran, and the MPCs built and disturbance models loaded here (by the tasks run here; a
    cluster's workers count their own)."""
    return Throughput(
        mpc_builds_here=state.mpc_builds,
        disturbance_loads_here=state.disturbance_loads,
        tasks_run=ran,
        wall_s=wall,
        trials_per_minute=ran / wall * 60.0 if ran and wall > 0 else None,
        scheduler=scheduler,
        workers={"none": 1, "local": workers}.get(scheduler),  # a cluster's own: not known
    )
