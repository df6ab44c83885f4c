"""marse faults: a small campaign runs every cell with and without the supervisor, keeps each
trial, and reports violations, stops and whether the supervisor answered each fault."""

import json

from tests.cli.test_cli import assert_one_line_error, marse


def test_a_small_campaign(tmp_path):
    out = tmp_path / "campaign"
    args = ("faults", "spike:4:1.0:0:0.3", "--config", "pipelines/chapter5-realtime.toml")
    result = marse(*args, "--out", out, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    cells = {(c["scenario"], c["supervisor"]): c for c in report["cells"]}
    assert set(cells) == {
        ("none", True),
        ("none", False),
        ("spike:4:1.0:0:0.3", True),
        ("spike:4:1.0:0:0.3", False),
    }
    assert all((out / f"{c['trial'].split('/')[-1]}").exists() for c in report["cells"])
    spiked = cells[("spike:4:1.0:0:0.3", True)]
    assert spiked["faults_met"] and spiked["events"].get("implausible-reading", 0) >= 1
    assert spiked["protective_stop_s"] is None and spiked["rms_ratio"] < 1.1  # glitch ridden out
    assert cells[("none", True)]["faults_met"] is None
    assert cells[("none", True)]["rms_ratio"] == 1.0
    unsupervised = cells[("spike:4:1.0:0:0.3", False)]
    assert unsupervised["violations"]["torque_steps"] > 0  # the campaign can fail
    assert spiked["violation_steps"] == 0
    text = marse(*args, "--out", tmp_path / "again").stdout
    assert "violation steps: supervisor on" in text
    assert_one_line_error(marse("faults", "cramp:1:0:1:1", "--out", tmp_path / "x"), "cramp")
