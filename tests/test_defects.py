"""Issue 22's defects, one test each where no other test shows it (the others are in
tests/io/test_outputs.py, tests/test_kill.py, tests/test_fuzz_cli.py, tests/test_settings.py and
tests/cli/test_sweep_resume.py): nonsense is refused in one line naming the value, before any
work, and nothing is written."""

import contextlib
import io
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from marsecli.cli.app import run
from marsecli.errors import InputError
from marsecli.io.campaign import FaultCampaign
from marsecli.io.outputs import MANIFEST
from marsecli.stages import faults as faults_stage


def _error(args: list, root: Path) -> str:
    """Run the command line in-process; it must refuse in one line and write nothing."""
    before = sorted(root.rglob("*"))
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = run([str(a) for a in args])
    lines = stderr.getvalue().strip().splitlines()
    assert code == 1 and len(lines) == 1 and lines[0].startswith("error: "), stderr.getvalue()
    assert sorted(root.rglob("*")) == before
    return lines[0]


@pytest.fixture(scope="module")
def kinect(tmp_path_factory):
    root = tmp_path_factory.mktemp("kinect")
    recording = root / "k.csv"
    assert run(["synth", "kinect", "--duration", "20", "--out", str(recording)]) == 0
    swivel = root / "k.h5"
    assert (
        run(["ingest", "kinect", str(recording), "--out", str(swivel), "--split", "0.5,0.2"]) == 0
    )
    return recording, swivel


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["synth", "kinect", "--noise", "nan"], "noise .* finite number, not nan; .*--noise"),
        (["trajectory", "infinity", "--period", "nan"], r"period \(s\) must be a finite.*--period"),
        (["trajectory", "infinity", "--period", "1e6", "--rate", "1e5"],
         r"period \(s\) must be at most .*--period"),
        (["simulate", "--trajectory", "elbow-flexion", "--offset", "nan"], "--offset needs one"),
        (["simulate", "--trajectory", "elbow-flexion", "--scale", "0"], "scale .* greater th.*--scale"),  # noqa: E501
        (["simulate", "--trajectory", "elbow-flexion", "--scale", "-1"], "scale .* greater th.*--scale"),  # noqa: E501
        (["simulate", "--trajectory", "elbow-flexion", "--faults", "spasm:4:nan:1:5"],
         "start, duration and size must be finite"),
    ],
)  # fmt: skip
def test_nonsense_options_are_refused(tmp_path, args, message):
    out = tmp_path / (
        "k.csv" if args[0] == "synth" else "o.csv" if args[0] == "trajectory" else "t.h5"
    )
    line = _error([*args, "--out", out], tmp_path)
    assert re.search(message, line), line


def test_split_is_never_truncated(tmp_path, kinect):
    recording, _ = kinect
    for split, message in (("2.9,1.9", "--split as whole counts"), ("nan,1", "finite number")):
        assert message in _error(
            ["ingest", "kinect", recording, "--split", split, "--out", tmp_path / "w.h5"], tmp_path
        )


def test_an_empty_gp_is_refused(tmp_path, kinect):
    _, swivel = kinect
    line = _error(["train-gp", swivel, "--points", "0", "--out", tmp_path / "g.h5"], tmp_path)
    assert (
        "points must be at least 2, not 0; valid: >= 2 and <= 100000; give another --points" in line
    )


def test_configs_with_nonsense_are_refused(tmp_path):
    config = tmp_path / "c.toml"
    cases = {
        "[trail]\nlimits = 'exercise'\n": "unknown section [trail]; did you mean 'trial'",
        "[mpc]\nhorizon = 2.5\ndt = 0.001\nQ = [1]\nR = [1]\nK1 = [1]\nK2 = [1]\n": (
            "horizon must be a whole number, not 2.5"
        ),
        "[plant]\nstribeck_velocity = 0\n": "stribeck_velocity must be greater than 0",
        "[plant]\nencoder_bits = 2000\n": "encoder_bits must be at most 40",
        "[plant]\ndelay = 1e8\n": "delay must be at most 1000",
    }
    for text, message in cases.items():
        config.write_text(text)
        command = ["tune-mpc", "--config", config] if "[mpc]" in text else [
            "simulate", "--trajectory", "elbow-flexion", "--controller", "smc", "--config", config
        ]  # fmt: skip
        assert message in _error([*command, "--out", tmp_path / "o.h5"], tmp_path), text


def test_a_mat_file_with_text_emg_is_refused(tmp_path):
    path = tmp_path / "S1_E2_A1.mat"
    scipy.io.savemat(path, {"emg": np.array(["a", "b"]), "restimulus": np.zeros((2, 1))})
    line = _error(["ingest", "ninapro", path, "--out", tmp_path / "e.h5"], tmp_path)
    assert "variable 'emg' holds" in line and "not numbers" in line


def test_a_failed_campaign_leaves_the_previous_one(tmp_path, monkeypatch, arm):
    out = tmp_path / "faults"
    empty = FaultCampaign(str(out), "none", (), faults_stage._checks([], None))
    monkeypatch.setattr(faults_stage, "_run_cells", lambda *a: empty)
    faults_stage.campaign(arm, out, scenarios=["spasm:4:1:0.5:5"], controllers=["smc"],
                          trajectories=["elbow-flexion"])  # fmt: skip
    before = (out / "campaign.json").read_text()

    def fails(*args):
        raise InputError("a cell failed")

    monkeypatch.setattr(faults_stage, "_run_cells", fails)
    with pytest.raises(InputError, match="a cell failed"):
        faults_stage.campaign(arm, out, scenarios=["spasm:4:1:0.5:5"], controllers=["smc"],
                              trajectories=["elbow-flexion"])  # fmt: skip
    assert (out / "campaign.json").read_text() == before and (out / MANIFEST).is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["faults"]


def test_exercises_with_one_file_name_get_their_own_cells():
    labels = faults_stage._trajectory_labels(["a/ex.csv", "b/ex.csv", "elbow-flexion", "c/ex.csv"])
    assert labels == ["ex-1", "ex-2", "elbow-flexion", "ex-3"]


def test_malformed_report_inputs_are_refused(tmp_path):
    (tmp_path / "bad.json").write_text('{"rows": 3}')
    (tmp_path / "list.json").write_text("[1, 2]")
    (tmp_path / "broken.json").write_text("{")
    for option, name, message in (
        ("--ch3", "bad.json", "not the result file that `marse report --ch3` expects"),
        ("--faults", "bad.json", "not the result file that `marse report --faults` expects"),
        ("--faults", "list.json", "a JSON object is expected"),
        ("--hik", "broken.json", "not JSON"),
    ):
        line = _error(["report", option, tmp_path / name, "--out", tmp_path / "r"], tmp_path)
        assert message in line, line
