"""marse faults and marse report: a small campaign runs every cell with and without the
supervisor, keeps each trial, and reports violations, stops and how the supervisor answered each
fault; its checks pass (no violation with the supervisor, violations without it for a spasm, a
spike and a drop-out); the report shows its table and one figure per fault."""

import contextlib
import io
import json
import re
from pathlib import Path

import typer

from marsecli.cli import app as cli_app
from marsecli.cli.app import run
from marsecli.sim.faults import FAULT_KINDS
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


#: Each fault kind's size unit (marsecli.sim.faults), as --faults' help and docs/commands.md say it.
SIZE_UNITS = {
    "spike": "rad",
    "spasm": "N m",
    "saturation": "share of the torque limits kept (0",
    "mismatch": "share of the link's mass added",
    "jitter": "rad (standard deviation)",
    "solver-cap": "pivots per solve",
}


def test_faults_help_and_docs_give_each_kinds_size_unit():
    simulate = typer.main.get_command(cli_app).get_command(None, "simulate")
    helped = next(p.help for p in simulate.params if p.name == "faults")
    docs = Path("docs/commands.md").read_text()
    said = docs[docs.index("`--faults kind:joint") :].split("`--duration`")[0]
    for text in (helped, re.sub(r"\s+", " ", said)):
        for kind, unit in SIZE_UNITS.items():
            assert f"{kind} {unit}" in text, (kind, text)
        unsized = text.split("take none")[0].rsplit(";", 1)[-1]
        assert all(k in unsized for k in FAULT_KINDS if k not in SIZE_UNITS), text
