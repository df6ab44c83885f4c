"""marse sweep survives anything: killed (SIGKILL) at random moments, also while its table is
built, stopped by SIGTERM or SIGINT, it resumes to the table an uninterrupted run writes and
leaves no temporary file; an edited config is refused unless --restart; --retry-failed runs
failures again; duplicate grid entries run once; nonsensical bounds are refused before work."""

import errno
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from marsecli.io.sweeptable import ROW_FIELDS, SweepTable, journal_path, read_journal
from marsecli.stages import sweep as sweep_stage
from marsecli.stages import sweep_worker
from marsecli.stages.sweep_grid import parse_seeds, sweep_grid
from marsecli.stages.sweep_journal import journal_header
from marsecli.testpoint import VARIABLE
from tests.cli.test_cli import assert_one_line_error, marse
from tests.test_signals import stopped_at

GRID = dict(controllers=["smc-erl", "fxt-sta-ppc"], trajectories=["elbow-flexion"])
SEEDS = "0-2"
ARGS = (
    "sweep",
    "--controllers",
    ",".join(GRID["controllers"]),
    "--trajectories",
    "elbow-flexion",
    "--subjects",
    "random",
    "--seeds",
    SEEDS,
    "--duration",
    "0.05",
    "--scheduler",
    "none",
)
COMPARED = [name for name in ROW_FIELDS if name != "elapsed_s"]


def _command(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "marsecli", *ARGS, "--out", str(out), *extra]


def _content(path: Path) -> dict:
    """The table's columns but the run times, and its config hash."""
    table = SweepTable.read(path)
    columns = {name: table.columns[name] for name in COMPARED}
    return {**columns, "config_hash": table.attrs["config_hash"]}


def _assert_same(got: dict, want: dict) -> None:
    assert got.keys() == want.keys()
    for name in want:
        a, b = got[name], want[name]
        if isinstance(b, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=name)
        else:
            assert list(a) == list(b) if not isinstance(b, str) else a == b, name


def _leftovers(folder: Path) -> list[str]:
    """Anything but the table, its box plot and the config files the tests write."""
    return sorted(p.name for p in folder.iterdir() if p.suffix not in (".h5", ".png", ".toml"))


@pytest.fixture(scope="module")
def reference(arm, tmp_path_factory) -> dict:
    """The table of an uninterrupted run (in this process: the same code the command runs)."""
    out = tmp_path_factory.mktemp("reference") / "sweep.h5"
    sweep_stage.run_sweep(
        arm,
        out,
        subjects=["random"],
        seeds=parse_seeds(SEEDS),
        duration=0.05,
        scheduler="none",
        **GRID,
    )
    return _content(out)


def _kill_when(out: Path, ready, timeout: float = 60.0) -> int | None:
    """Start the sweep, SIGKILL it as soon as ``ready(folder)`` holds (an int: once that many
    rows are journalled, at the test point), return its exit status (None if it was killed, the
    status if it ended first)."""
    if isinstance(ready, int):
        env = {**os.environ, VARIABLE: "sweep-row"}
        process = subprocess.Popen(_command(out), env=env, stdout=subprocess.DEVNULL)
        for k in range(1, ready + 1):
            _, status = os.waitpid(process.pid, os.WUNTRACED)
            if not os.WIFSTOPPED(status):  # fewer rows were left to run
                return os.waitstatus_to_exitcode(status)
            process.send_signal(signal.SIGKILL if k == ready else signal.SIGCONT)
        process.wait()
        return None
    process = subprocess.Popen(_command(out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    end = time.monotonic() + timeout
    while process.poll() is None and time.monotonic() < end:
        if ready(out.parent):
            process.send_signal(signal.SIGKILL)
            process.wait()
            return None
        time.sleep(0.002)
    process.communicate(timeout=timeout)
    return process.returncode


def _building(folder: Path) -> bool:
    return any(p.name.startswith(".sweep.h5.marse-") for p in folder.iterdir())


def _journal_written(folder: Path) -> bool:
    return any(p.name.startswith(".sweep.h5.journal.marse-") for p in folder.iterdir())


def _after(seconds: float):
    start = time.monotonic()
    return lambda folder: time.monotonic() - start >= seconds


def _kill_and_resume(tmp_path: Path, reference: dict, moments: list) -> int:
    """Kill the sweep at each moment (a moment it ends before is not a failure), resume it, and
    check its table; the number of kills that happened."""
    out = tmp_path / "sweep.h5"
    kills = 0
    for ready in moments:
        status = _kill_when(out, ready)
        assert status in (None, 0)
        kills += status is None
    final = subprocess.run(_command(out, "--json"), capture_output=True, text=True, check=False)
    assert final.returncode == 0, final.stderr
    summary = json.loads(final.stdout)
    assert summary["tasks"] == 6 and not summary["failures"]
    _assert_same(_content(out), reference)
    assert _leftovers(tmp_path) == []  # no journal, no temporary file
    return kills


@pytest.mark.slow  # timing-dependent on a loaded machine; CI runs the SIGTERM/SIGINT resume
def test_a_sweep_killed_at_random_moments_resumes_to_the_uninterrupted_table(tmp_path, reference):
    """Killed while its journal is written, after a random number of rows, and while its
    table is built (the slow test below adds kills after random delays)."""
    moments = [_journal_written, 1, _building]
    # The journal's and the table's temporary files live for milliseconds: a kill may miss
    # them; the one at the first row (the test point) does not.
    assert _kill_and_resume(tmp_path, reference, moments) >= 1


@pytest.mark.slow
def test_a_sweep_killed_many_times_resumes_to_the_uninterrupted_table(tmp_path, reference):
    rng = random.Random()
    moments = [_after(rng.uniform(0.5, 5.0)) for _ in range(8)]
    moments += [1, 2, 4] + [_building, _journal_written] * 2
    rng.shuffle(moments)
    _kill_and_resume(tmp_path, reference, moments)


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_sigterm_and_sigint_end_a_sweep_in_one_line_and_it_resumes(
    tmp_path, reference, signum, status
):
    out = tmp_path / "sweep.h5"
    process = stopped_at("sweep-row", [*ARGS, "--out", out], signum)  # the first row is kept
    rest, errors = process.communicate(timeout=60)
    assert process.returncode == status, errors
    assert len(errors.strip().splitlines()) == 1 and errors.startswith("error: stopped by")
    assert "run the same command again to resume" in rest
    kept = len(read_journal(journal_path(out))[1])
    assert kept == 1
    again = subprocess.run(_command(out, "--json"), capture_output=True, text=True, check=False)
    assert again.returncode == 0, again.stderr
    summary = json.loads(again.stdout)
    assert summary["skipped"] == kept and summary["ran"] == 6 - kept
    _assert_same(_content(out), reference)
    assert _leftovers(tmp_path) == []


def test_an_edited_config_is_refused_on_resume_and_accepted_with_restart(tmp_path):
    out, config = tmp_path / "sweep.h5", tmp_path / "trial.toml"
    config.write_text("# first protocol\n")
    args = (*ARGS, "--seeds", "0", "--config", config, "--out", out, "--json")
    first = marse(*args)
    assert first.returncode == 0, first.stderr
    config.write_text("# second protocol\n")
    refused = marse(*args)
    assert_one_line_error(refused, "another config file text")
    assert "--restart" in refused.stderr and str(out) in refused.stderr
    assert SweepTable.read(out).attrs["config_text"] == "# first protocol\n"  # left as it was
    restarted = marse(*args, "--restart")
    assert restarted.returncode == 0, restarted.stderr
    assert json.loads(restarted.stdout)["ran"] == 2
    assert SweepTable.read(out).attrs["config_text"] == "# second protocol\n"
    assert _leftovers(tmp_path) == []


def test_retry_failed_runs_the_failed_tasks_again(arm, tmp_path, reference, monkeypatch):
    """A task that hit a full disk is a failure row; a plain resume keeps it, --retry-failed
    runs it again, and the table is then the uninterrupted one."""
    real = sweep_worker.simulated_metrics
    calls = []

    def disk_full_once(arm, request, *sources):
        calls.append(request.seed)
        if request.seed == 1 and calls.count(1) == 1:
            raise OSError(errno.ENOSPC, "No space left on device", str(request.mpc))
        return real(arm, request, *sources)

    monkeypatch.setattr(sweep_worker, "simulated_metrics", disk_full_once)
    out = tmp_path / "sweep.h5"
    run = dict(subjects=["random"], seeds=[0, 1, 2], duration=0.05, scheduler="none", **GRID)
    first = sweep_stage.run_sweep(arm, out, **run)
    assert [f["task"] for f in first["failures"]] == ["smc-erl|elbow-flexion|random|1"]
    assert "No space left" in first["failures"][0]["error"]
    again = sweep_stage.run_sweep(arm, out, **run)
    assert again["ran"] == 0 and len(again["failures"]) == 1
    retried = sweep_stage.run_sweep(arm, out, retry_failed=True, **run)
    assert retried["ran"] == 1 and not retried["failures"]
    _assert_same(_content(out), reference)


def test_retry_failed_on_the_command_line_and_duplicates_merged(tmp_path):
    out = tmp_path / "sweep.h5"
    args = ("sweep", "--controllers", "smc-erl,smc-erl", "--trajectories", "elbow-flexion")
    args += ("--subjects", "random,nobody", "--seeds", "0-1,1-2", "--duration", "0.05")
    args += ("--scheduler", "none", "--out", out)
    first = marse(*args)
    assert_one_line_error(first, "3 of 6 tasks failed")
    assert "duplicate grid entries run once: controllers smc-erl; seeds 1" in first.stdout
    table = SweepTable.read(out).columns["task"]
    assert len(table) == len(set(table)) == 6  # 1 controller x 2 subjects x 3 seeds
    retried = json.loads(marse(*args, "--retry-failed", "--json").stdout)
    assert retried["ran"] == 3 and retried["skipped"] == 3  # the three 'nobody' tasks
    assert retried["merged"] == {"controllers": ["smc-erl"], "seeds": "1"}


def test_nonsensical_bounds_and_outputs_are_refused_before_any_work(tmp_path, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError("work started")

    monkeypatch.setattr(sweep_stage, "_task", no_work)
    monkeypatch.setattr("marsecli.tasks._client", no_work)  # no Dask cluster either
    out = tmp_path / "sweep.h5"
    start = time.monotonic()
    local = marse("sweep", "--workers", "0", "--scheduler", "local", "--out", out)
    assert_one_line_error(local, "workers must number 1 to")
    assert_one_line_error(marse(*ARGS[:-2], "--workers", "0", "--out", out), "--workers")
    huge = marse(*ARGS[:-2], "--seeds", "0-100000000", "--out", out)
    assert_one_line_error(huge, "at most 100000 tasks")
    grid = marse("sweep", "--seeds", "0-99999", "--subjects", "random,none", "--out", out)
    assert_one_line_error(grid, "at most 100000")
    config = tmp_path / "trial.toml"
    config.write_text("")
    same = marse(*ARGS, "--config", config, "--out", config)
    assert_one_line_error(same, str(config))
    assert "input" in same.stderr
    assert time.monotonic() - start < 10  # refused at once: no cluster, no trial
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trial.toml"]
    assert config.read_text() == ""


def test_a_damaged_journal_line_is_refused_and_a_torn_last_one_dropped(arm, tmp_path, reference):
    out = tmp_path / "sweep.h5"
    run = dict(subjects=["random"], seeds=[0, 1, 2], duration=0.05, scheduler="none", **GRID)
    journal = journal_path(out)
    for text in ("", "my notes\n"):  # a file where the journal goes: not a journal, kept
        journal.write_text(text)
        for restart in (False, True):
            with pytest.raises(ValueError, match="journal, so marse did not write it") as refused:
                sweep_stage.run_sweep(arm, out, **run, restart=restart)
            assert refused.value.remedy is None and journal.read_text() == text
    journal.unlink()
    sweep_stage.run_sweep(arm, out, **run)
    header = json.dumps(_journal_header(arm, run))
    lines = [header] + [json.dumps(r) for r in SweepTable.read(out).rows]
    text = "\n".join(lines) + "\n"
    out.unlink()
    journal.write_text(text[: len(text) - 17])  # cut inside its last row
    summary = sweep_stage.run_sweep(arm, out, **run)
    assert summary["torn_rows_dropped"] == 1 and summary["ran"] == 1
    _assert_same(_content(out), reference)
    damaged = lines[:2] + ["{not json"] + lines[2:]
    journal.write_text("\n".join(damaged) + "\n")
    with pytest.raises(ValueError, match="line 3 is damaged") as refused:
        sweep_stage.run_sweep(arm, out, **run)
    assert os.path.exists(out) and refused.value.remedy == "restart"
    sweep_stage.run_sweep(arm, out, **run, restart=True)  # the remedy it names works
    _assert_same(_content(out), reference)


def _journal_header(arm, run: dict) -> dict:
    grid, _ = sweep_grid(run["controllers"], run["trajectories"], run["subjects"], run["seeds"])
    return journal_header(arm, grid, None, None, run["duration"])
