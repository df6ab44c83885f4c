"""marse faults and marse report: a small campaign runs every cell with and without the
supervisor, keeps each trial, and reports violations, stops and how the supervisor answered each
fault; its checks pass (no violation with the supervisor, violations without it for a spasm, a
spike and a drop-out); the report shows its table and one figure per fault."""

import contextlib
import io
import json

from marsecli.cli.app import run
from tests.test_defects import _error

SCENARIOS = ("spasm:4:2.0:0.3:12", "spike:2:2.0:0:0.5", "dropout:1:2.0:0.1:0")
CELL = ("--controllers", "fxt-sta-ppc", "--trajectories", "pick-and-place")
SETTING = ("--subject", "subject-1", "--config", "pipelines/chapter3.toml", "--duration", "3")


def _stdout(*args) -> str:
    """What the command line prints, run in this process (a subprocess adds only its start)."""
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert run([str(a) for a in args]) == 0
    return printed.getvalue()


def test_a_small_campaign_and_its_report(tmp_path):
    out = tmp_path / "campaign"
    assert "campaign checks: passed" in _stdout("faults", *SCENARIOS, *CELL, *SETTING, "--out", out)
    campaign = json.loads((out / "campaign.json").read_text())
    cells = {(c["scenario"], c["supervisor"]): c for c in campaign["cells"]}
    assert set(cells) == {(s, on) for s in ("none", *SCENARIOS) for on in (True, False)}
    assert all((out / f"{c['trial'].split('/')[-1]}").exists() for c in campaign["cells"])
    checks = campaign["checks"]
    assert checks["passed"] and checks["supervised_violation_steps"] == 0
    assert checks["unsupervised_violations_shown"] == {
        "spasm": True,
        "spike": True,
        "dropout": True,
    }
    spasm = cells[("spasm:4:2.0:0.3:12", True)]
    assert spasm["answered"] == "yes" and spasm["events"].get("external-torque", 0) >= 1
    assert spasm["still_after_s"] <= checks["stop_time_s"] and spasm["stop_torque_within_limits"]
    spike = cells[("spike:2:2.0:0:0.5", True)]
    assert spike["events"].get("implausible-reading", 0) >= 1 and spike["protective_stop_s"] is None
    assert cells[("dropout:1:2.0:0.1:0", True)]["events"].get("dropout") == 1
    assert cells[("none", True)]["answered"] is None and cells[("none", True)]["rms_ratio"] == 1.0

    report = tmp_path / "report"
    _stdout("report", "--faults", out / "campaign.json", "--out", report)
    page = (report / "index.html").read_text()
    assert "Safety: fault campaign (simulated)" in page and "<table>" in page
    assert page.count("data:image/png;base64,") == len(SCENARIOS)  # one figure per fault
    assert sorted(p.name for p in report.glob("*.png")) == [
        "fault-dropout.png",
        "fault-spasm.png",
        "fault-spike.png",
    ]
    assert "| fault | fxt-sta-ppc |" in (report / "report.md").read_text()


def test_bad_campaigns_and_reports_are_refused(tmp_path):
    assert "cramp" in _error(["faults", "cramp:1:0:1:1", "--out", tmp_path / "x"], tmp_path)
    assert "at least one result" in _error(["report", "--out", tmp_path / "r"], tmp_path)
    junk = tmp_path / "junk.json"
    junk.write_text("{not json")
    assert "not JSON" in _error(["report", "--faults", junk, "--out", tmp_path / "r"], tmp_path)
