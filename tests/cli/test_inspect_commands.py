"""``marse inspect``'s printed ingest command runs as printed, with every option inspect was given
that ingest takes (and none it does not), for Kinect, Myo and NinaPro recordings."""

import json
import shlex

import pytest
from typer.testing import CliRunner

from marsecli.cli import app
from marsecli.io.artifacts import read_artifact
from marsecli.stages.kinect import synth_kinect
from marsecli.stages.myo import synth_myo
from tests.ingest.test_ninapro import _db5


def _run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def _described(*args) -> dict:
    shown = _run("inspect", *args, "--json")
    assert shown.exit_code == 0, shown.output
    (described,) = json.loads(shown.output)
    return described


def _ran(command: str, out) -> None:
    """Run a printed command as it is, its output moved to ``out``."""
    words = shlex.split(command)
    assert words[0] == "marse"
    words[words.index("--out") + 1] = str(out)
    ran = _run(*words[1:])
    assert ran.exit_code == 0, (command, ran.output)


@pytest.fixture
def robot(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(_run("model", "show", "--toml").stdout)
    return path


def test_the_kinect_command_keeps_rate_threshold_layout_and_robot(tmp_path, robot):
    path = tmp_path / "k.csv"
    synth_kinect(path, subject="subject-1", motion="reaching", seed=3, duration=15,
                 layout="kinect-positional-filtered")  # fmt: skip
    given = ["--rate", "30", "--state-threshold", "0.8", "--robot", str(robot)]
    described = _described(path, *given)
    for flag, value in zip(given[::2], given[1::2], strict=True):
        assert f"{flag} {value}" in described["command"]
    _ran(described["command"], tmp_path / "a.h5")
    kept = read_artifact(tmp_path / "a.h5", "marse.kinect/1").attrs["counts"]["kept"]
    assert kept == described["ingest"]["kept"]
    layout = tmp_path / "mine.toml"
    assert _run("inspect", path, "--rate", "30", "--layout-template", layout).exit_code == 0
    described = _described(path, "--layout", layout, "--rate", "30", "--state-threshold", "0.8")
    assert f"--layout {layout}" in described["command"]
    _ran(described["command"], tmp_path / "b.h5")


def test_the_myo_and_ninapro_commands_run_with_inspects_robot(tmp_path, robot):
    session = tmp_path / "session"
    synth_myo(session, subject="subject-ch45", script="emg-training", seed=0, repetitions=1)
    mat = tmp_path / "S1_E2_A1.mat"
    _db5(mat)
    for path, out in ((session, "emg.h5"), (mat, "ninapro.h5")):
        described = _described(path, "--robot", robot)
        assert "--robot" not in described["command"]  # ingest myo and ninapro take none
        _ran(described["command"], tmp_path / out)


def test_inspect_describes_a_ninapro_file_and_refuses_a_bad_one_as_ingest(tmp_path):
    mat = tmp_path / "S1_E2_A1.mat"
    _db5(mat)
    described = _described(mat)
    assert (described["family"], described["layout"]) == ("ninapro", "ninapro-db5")
    _ran(described["command"], tmp_path / "n.h5")
    written = read_artifact(tmp_path / "n.h5", "marse.emg/1")
    assert described["ingest"]["windows"] == len(written.data["windows/label"])
    junk = tmp_path / "junk.mat"
    junk.write_bytes(b"hello")
    said = _run("inspect", junk)
    ingest = _run("ingest", "ninapro", junk, "--out", tmp_path / "j.h5")
    assert said.exit_code == 1 and said.output == ingest.output
    assert "MATLAB" in said.output
