"""marse sweep: a grid of simulated trials journalled and built into one HDF5 table, here and on
a local Dask cluster; a second run does not repeat finished tasks, an interrupted one resumes
where it stopped, a failing task is a row with its error, and another grid on the same table is
refused (tests/cli/test_sweep_resume.py: kills, signals, edited configs, retries, bounds)."""

import html
import json
import shlex
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from marsecli.io.sweeptable import SweepTable, journal_path, read_journal
from marsecli.robot.arm import ets_marse
from marsecli.stages.mpc import tune_mpc
from tests.cli.test_cli import assert_one_line_error, marse
from tests.test_signals import stopped_at

CHAPTER3 = Path(__file__).parents[2] / "pipelines" / "chapter3.toml"

GRID = ("--controllers", "smc-erl,fxt-sta-ppc", "--trajectories", "elbow-flexion")


def test_a_sweep_here_resumes_and_lists_its_failures(tmp_path):
    out = tmp_path / "sweep.h5"
    args = ("sweep", *GRID, "--subjects", "random,nobody", "--seeds", "0-1", "--duration", "0.5")
    result = marse(*args, "--scheduler", "none", "--out", out, "--json")
    assert_one_line_error(result, "4 of 8 tasks failed")  # its table written, as it says
    summary = json.loads(result.stdout)
    assert summary["tasks"] == 8 and summary["ran"] == 8 and summary["skipped"] == 0
    speed = summary["throughput"]
    assert speed["tasks_run"] == 8 and speed["workers"] == 1 and speed["scheduler"] == "none"
    assert speed["trials_per_minute"] == pytest.approx(8 / speed["wall_s"] * 60)
    assert {f["task"].split("|")[2] for f in summary["failures"]} == {"nobody"}
    assert all("nobody" in f["error"] for f in summary["failures"])
    table = SweepTable.read(out).columns
    assert len(set(table["task"])) == 8
    ran = [e == "" for e in table["error"]]
    assert np.all(np.isfinite(np.asarray(table["mean_rms_rad"])[ran]))
    assert (tmp_path / "sweep.png").exists()  # the box plot
    again = marse(*args, "--scheduler", "none", "--out", out, "--json")
    assert_one_line_error(again, "4 of 8 tasks failed")
    again = json.loads(again.stdout)
    assert again["ran"] == 0 and again["skipped"] == 8
    assert again["throughput"] | {"wall_s": 0} == {
        **speed,
        "tasks_run": 0,
        "wall_s": 0,
        "trials_per_minute": None,
    }
    other = marse("sweep", *GRID, "--seeds", "5", "--scheduler", "none", "--out", out)
    assert_one_line_error(other, "another grid")
    assert "--restart" in other.stderr
    assert_one_line_error(marse("sweep", "--seeds", "x", "--out", tmp_path / "s.h5"), "--seeds")


def test_a_sweep_with_failed_tasks_exits_1_and_its_retry_line_runs_them_again(tmp_path):
    """lbmpc-ism without --disturbance fails at once: the table is written with its rows, the
    last line gives the command that retries them, and that command, run as written from the
    same folder, is the same sweep's and runs only the failed tasks (the folder holds the
    tuned MPC the learning-based controller needs, where the pipeline writes it)."""
    (tmp_path / "models").mkdir()
    tune_mpc(ets_marse(), CHAPTER3, tmp_path / "models" / "mpc.h5", repair=True)
    grid = ("--controllers", "lbmpc-ism,smc", "--trajectories", "elbow-flexion")
    args = ("sweep", *grid, "--seeds", "0-1", "--duration", "0.2", "--scheduler", "none")
    first = marse(*args, "--out", "s.h5", cwd=tmp_path)
    assert_one_line_error(first, "2 of 4 tasks failed (listed in the table)")
    table = SweepTable.read(tmp_path / "s.h5").columns
    assert sorted(bool(e) for e in table["error"]) == [False, False, True, True]
    assert first.stdout.count("failed: lbmpc-ism|elbow-flexion|") == 2
    words = shlex.split(first.stderr.split("once mended, run them again: ")[1])
    assert words[:2] == ["marse", "sweep"] and words[-1] == "--retry-failed"
    assert words[words.index("--seeds") + 1] == "0-1"  # each seed once
    retried = marse(*words[1:], "--json", cwd=tmp_path)
    assert_one_line_error(retried, "2 of 4 tasks failed")
    summary = json.loads(retried.stdout)
    assert summary["ran"] == 2 and summary["skipped"] == 2
    assert summary["retry"] == shlex.join(words)


def test_a_sweep_on_a_local_dask_cluster_resumes_after_an_interruption(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "sweep.h5"
    args = [sys.executable, "-m", "marsecli", "sweep", *GRID, "--subjects", "random"]
    args += ["--seeds", "0-5", "--duration", "1", "--workers", "2", "--out", str(out)]
    process = stopped_at("sweep-row", args[3:], signal.SIGINT, stops=3)  # Ctrl-C at the third row
    rest, errors = process.communicate(timeout=120)
    assert process.returncode == 130, errors
    assert errors.strip().splitlines() == [errors.strip()] and "SIGINT" in errors
    assert "run the same command again to resume" in rest
    assert not out.exists()  # the table is built only once the grid is done
    kept = len(read_journal(journal_path(out))[1])
    assert kept == 3
    resumed = subprocess.run([*args, "--json"], capture_output=True, text=True, check=False)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout)
    assert summary["skipped"] == kept and summary["ran"] == 12 - kept  # none repeated
    tasks = SweepTable.read(out).columns["task"]
    assert len(tasks) == len(set(tasks)) == 12
    assert not summary["failures"]
    assert not journal_path(out).exists()  # compacted into the table


def test_a_sweep_on_a_running_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "sweep.h5"
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        args = ("sweep", *GRID, "--seeds", "0", "--duration", "0.5", "--out", out, "--json")
        result = marse(*args, "--scheduler", cluster.scheduler_address)
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["tasks"] == 2 and summary["ran"] == 2 and not summary["failures"]
    bad = marse("sweep", "--seeds", "0", "--scheduler", "elsewhere", "--out", tmp_path / "b.h5")
    assert_one_line_error(bad, "tcp://host:port")


def test_a_sweep_is_supervised_by_default_and_names_its_worst_wearers(tmp_path):
    """Issue 32, Build 4: the supervisor on unless --supervisor false; per controller the worst
    wearer, its trial written beside the table, and a `marse simulate` line that replays it to
    the same mean RMS, bit for bit."""
    out = tmp_path / "sweep.h5"
    args = ("sweep", *GRID, "--seeds", "0-2", "--duration", "0.4", "--scheduler", "none")
    result = marse(*args, "--out", out, "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["supervised"] and json.loads(SweepTable.read(out).attrs["grid"])["supervised"]
    table = SweepTable.read(out).columns
    assert np.all(np.asarray(table["interventions"]) >= 0)
    shown = marse(*args, "--out", out).stdout  # nothing to run: the summary again
    for controller, entry in summary["controllers"].items():
        worst = entry["worst"]
        mine = [k for k, c in enumerate(table["controller"]) if c == controller]
        assert worst["mean_rms_rad"] == max(table["mean_rms_rad"][k] for k in mine)
        assert worst["replayed_rms_rad"] == worst["mean_rms_rad"]
        words = shlex.split(worst["command"])
        assert words[:2] == ["marse", "simulate"] and "--supervisor" in words
        assert words[words.index("--seed") + 1] == str(worst["seed"])
        assert words[-2:] == ["--out", str(tmp_path / f"sweep.worst-{controller}.h5")]
        replay = tmp_path / f"replay-{controller}.h5"
        ran = marse(*words[1:-2], "--out", replay, "--json")
        assert ran.returncode == 0, ran.stderr
        assert json.loads(ran.stdout)["mean_rms_rad"] == worst["mean_rms_rad"]
        assert f"worst {controller}: random seed {worst['seed']}" in shown
    report = marse("report", "--sweep", out, "--out", tmp_path / "rep")
    assert report.returncode == 0, report.stderr
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "inside the safety supervisor" in page and html.escape("supervisor's events") in page
    for controller, entry in summary["controllers"].items():
        assert html.escape(f"Worst wearer of {controller}: {entry['worst']['task']}") in page
        assert (tmp_path / "rep" / f"view-sweep-{controller}.html").exists()  # its 3-D view
    alone = tmp_path / "alone.h5"
    unsupervised = marse(*args, "--supervisor", "false", "--out", alone, "--json")
    assert unsupervised.returncode == 0, unsupervised.stderr
    summary = json.loads(unsupervised.stdout)
    assert not summary["supervised"]
    assert all("--supervisor" not in e["worst"]["command"] for e in summary["controllers"].values())
    assert set(SweepTable.read(alone).columns["interventions"]) == {0}
    bad = marse(*args, "--supervisor", "maybe", "--out", tmp_path / "x.h5")
    assert bad.returncode != 0 and "true or false" in bad.stderr
