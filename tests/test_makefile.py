"""The Makefile's graph (issue 9): with every artifact in place a second `make reproduce-thesis`
runs nothing, touching one config re-runs only what depends on it, and every recording has the
rule meant for it. Checked with `make -t` (touch the artifacts in order without running) and
`make -n` (print what would run) in a scratch tree beside the sources."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
FOLDERS = (
    "data/raw/kinect",
    "data/raw/myo/emg-training",
    "data/raw/myo/mirror",
    "data/processed/motions",
    "models",
    "reports/trials/ch3",
    "reports/trials/ch3-offset",
    "reports/trials/ch3-explicit",
    "reports/trials/ch4",
    "reports/trials/ch4-explicit",
    "reports/trials/ch5",
    "reports/faults",
    "reports/sweep",
    "reports/thesis",
)


@pytest.fixture
def tree(tmp_path):
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    (tmp_path / "marsecli").symlink_to(ROOT / "marsecli")
    (tmp_path / "pyproject.toml").symlink_to(ROOT / "pyproject.toml")
    shutil.copytree(ROOT / "pipelines", tmp_path / "pipelines")  # the test touches these
    for folder in FOLDERS:
        (tmp_path / folder).mkdir(parents=True)
    stamp = tmp_path / "stamp"
    stamp.touch()
    return tmp_path, [f"VENV={Path(sys.prefix)}", f"STAMP={stamp}"]


def _make(tree, *args) -> list[str]:
    folder, variables = tree
    result = subprocess.run(
        ["make", "-f", str(ROOT / "Makefile"), *args, *variables],
        cwd=folder,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return [line for line in result.stdout.splitlines() if "/marse " in line]


def test_a_second_run_is_a_no_op_and_a_config_reruns_only_its_descendants(tree):
    everything = _make(tree, "-n", "reproduce-thesis")
    assert any("marse report" in line for line in everything)
    # every stage writes its own result file; none is captured from its output
    assert not any(">" in line for line in everything if "marse " in line and "--json" in line)
    evaluations = [line for line in everything if "marse evaluate" in line]
    assert len(evaluations) == 6 and all(" --out reports/trials_" in x for x in evaluations)
    _make(tree, "-t", "reproduce-thesis")  # every artifact in place, in order
    assert _make(tree, "-n", "reproduce-thesis") == []
    folder, _ = tree
    config = folder / "pipelines" / "chapter4.toml"
    later = time.time() + 10  # newer than every artifact just touched
    os.utime(config, (later, later))
    rerun = _make(tree, "-n", "reproduce-thesis")
    outputs = [line.split("--out ")[-1].split()[0] for line in rerun if "--out " in line]
    assert "models/mpc_ch4.h5" in outputs and "reports/trials/ch4/T1.h5" in outputs
    assert "models/tube_ch4.h5" in outputs and "reports/thesis" in outputs
    others = ("reports/trials/ch3", "reports/trials/ch5", "data/")
    assert not any(o.startswith(others) for o in outputs)
    assert not any("models/mpc.h5" == o or "models/swivel_gp.h5" == o for o in outputs)
    assert any("trials_ch4.json" in line for line in rerun)


def test_every_recording_has_its_own_rule(tree):
    commands = _make(
        tree,
        "-n",
        "data/raw/kinect/subject-1_reaching.csv",
        "data/raw/kinect/subject-1_elbow-flexion.csv",
    )
    reaching, motion = commands
    assert "--motion reaching" in reaching and "--duration 60 --seed 1" in reaching
    assert "--motion elbow-flexion" in motion and "--seed 11" in motion


def test_a_real_recording_with_an_older_time_is_never_planned_over(tree):
    """A real CSV put where a synthetic one goes, with the old modification time `cp -p` or
    `tar -x` leave, is used as it is: make plans no `synth` over it (issue 31, finding 8)."""
    folder, _ = tree
    real = folder / "data/raw/kinect/subject-1_reaching.csv"
    real.write_text("a real recording\n")
    os.utime(real, (1_000_000, 1_000_000))  # 1970: older than every source and the stamp
    session = folder / "data/raw/myo/mirror/labels.csv"
    session.write_text("a real session\n")
    os.utime(session, (1_000_000, 1_000_000))
    planned = _make(tree, "-n", "data/processed/swivel.h5", "data/processed/mirror.h5")
    assert not any("synth" in line and "subject-1_reaching" in line for line in planned)
    assert not any("synth myo" in line and "mirror" in line for line in planned)
    assert any("synth kinect --subject subject-2" in line for line in planned)  # still missing


def test_clean_removes_synthetic_recordings_and_keeps_real_ones(tree):
    """`make clean` deletes what marse generated, and of data/raw only the recordings marse can
    prove it synthesised: a real recording put where a synthetic one goes stays."""
    folder, variables = tree
    marse = Path(sys.prefix) / "bin" / "marse"
    kinect = folder / "data/raw/kinect"
    real = kinect / "subject-2_reaching.csv"
    real.write_text("a real recording\n")
    synthetic = kinect / "subject-1_reaching.csv"
    subprocess.run([marse, "synth", "kinect", "--duration", "1", "--out", synthetic], check=True)
    mirror = folder / "data/raw/myo/mirror"
    mirror.rmdir()
    subprocess.run([marse, "synth", "myo", "--script", "mirror", "--out", mirror], check=True)
    (folder / "models/mpc.h5").write_text("generated")
    result = subprocess.run(
        ["make", "-f", str(ROOT / "Makefile"), "clean", *variables],
        cwd=folder,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert real.read_text() == "a real recording\n"
    assert f"kept: {real.relative_to(folder)}" in result.stdout
    assert not synthetic.exists() and not (kinect / "subject-1_reaching.truth.h5").exists()
    assert not mirror.exists() and not (folder / "models/mpc.h5").exists()
