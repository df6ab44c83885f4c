"""A model a command needs and was not given is found wherever the command runs: under the
current folder, else the project holding it (its Makefile and pipelines/), else marse's checkout;
else refused in one line with the option to pass and the command that makes it."""

import json
from pathlib import Path

import pytest

from marsecli.io.artifacts import read_artifact
from tests.cli.test_cli import TARGET_HEADER, assert_one_line_error, marse

CONFIG = Path("pipelines/chapter3.toml").resolve()


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    """A project of one's own: a Makefile, pipelines/ and the MPC its pipeline tunes."""
    root = tmp_path_factory.mktemp("project")
    (root / "Makefile").write_text("all:\n")
    (root / "pipelines").mkdir()
    (root / "models").mkdir()
    made = marse("tune-mpc", "--config", CONFIG, "--repair", "--out", root / "models" / "mpc.h5")
    assert made.returncode == 0, made.stderr
    return root


def _simulate(*extra, cwd: Path) -> object:
    return marse(
        "simulate",
        "--controller",
        "mpc-ism",
        "--trajectory",
        "rest",
        "--duration",
        "0.02",
        "--config",
        CONFIG,
        "--json",
        *extra,
        cwd=cwd,
    )


def test_simulate_finds_the_projects_mpc_from_a_subfolder(project):
    below = project / "sessions" / "monday"
    below.mkdir(parents=True)
    result = _simulate("--out", "trial.h5", cwd=below)
    assert result.returncode == 0, result.stderr
    trial = read_artifact(below / "trial.h5", "marse.trial/1")
    used = str((project / "models" / "mpc.h5").resolve())
    assert trial.attrs["mpc_file"] == used
    assert used in [record["path"] for record in trial.inputs]


def test_simulate_without_an_mpc_anywhere_says_what_to_do(tmp_path, bare_checkout):
    result = _simulate("--out", "trial.h5", cwd=tmp_path)
    assert_one_line_error(
        result,
        f"no tuned MPC given and none at models/mpc.h5 (looked in {tmp_path.resolve()}, "
        f"{bare_checkout}); pass --mpc FILE, or make one with "
        "`marse tune-mpc --config pipelines/chapter3.toml --repair --out models/mpc.h5`",
    )
    assert not (tmp_path / "trial.h5").exists()


def test_a_task_csv_without_psi_in_simulate_is_told_what_simulate_can_do(tmp_path, bare_checkout):
    (tmp_path / "t.csv").write_text(TARGET_HEADER + "\n0,0.3,0.1,0.3,3.14,0,0\n")
    result = marse("simulate", "--trajectory", "t.csv", "--out", "trial.h5", cwd=tmp_path)
    assert_one_line_error(result, "t.csv: no psi column, and no swivel GP given")
    assert "--swivel" not in result.stderr
    assert "add a psi column to the CSV" in result.stderr and "marse train-gp" in result.stderr


@pytest.mark.parametrize(
    ("command", "model", "words"),
    [
        (["live", "mirror"], "models/emg_cnn.h5", "no wrist classifier given"),
        (["live", "kinect"], "models/swivel_gp.h5", "no swivel GP given"),
    ],
)
def test_live_without_its_model_says_what_to_do(tmp_path, command, model, words, bare_checkout):
    option = "--emg" if "emg" in model else "--gp"
    result = marse(*command, "--duration", "1", cwd=tmp_path)
    assert_one_line_error(result, f"{words} and none at {model}")
    assert f"pass {option} FILE, or make one with `marse train-" in result.stderr


def test_eval_hik_finds_neither_model_and_says_so(tmp_path, bare_checkout):
    result = marse("eval-hik", "motion.h5", cwd=tmp_path)
    assert_one_line_error(result, "no swivel GP given and none at models/swivel_gp.h5")
    assert f"(looked in {tmp_path.resolve()}" in result.stderr


def test_a_sweep_of_mpc_trials_without_an_mpc_is_refused_before_any_task(tmp_path, bare_checkout):
    grid = ["--controllers", "smc-erl,mpc-ism", "--trajectories", "rest", "--subjects", "none"]
    result = marse("sweep", *grid, "--seeds", "0", "--scheduler", "none", cwd=tmp_path)
    assert_one_line_error(result, "no tuned MPC given and none at models/mpc.h5")
    assert "pass --mpc FILE" in result.stderr
    assert not (tmp_path / "reports").exists()


def test_a_sweep_run_in_a_projects_subfolder_reads_the_projects_mpc(project):
    below = project / "sweeps"
    below.mkdir(exist_ok=True)
    grid = ["--controllers", "mpc-ism", "--trajectories", "rest", "--subjects", "none"]
    run = ["--seeds", "0", "--duration", "0.02", "--scheduler", "none", "--config", CONFIG]
    result = marse("sweep", *grid, *run, "--out", "s.h5", "--json", cwd=below)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["controllers"]["mpc-ism"]["finished"] == 1
