"""The report states the identified wearer against the true one: ``marse identify --summary``
writes the fit, the segments identified and true and the base parameters as JSON, and
``marse report --identify`` turns it into the section "Wearer identification (simulated)"."""

import html
import json
from pathlib import Path

from tests.cli.test_cli import assert_one_line_error, marse
from tests.cli.test_identify_cli import _identified, _trajectories

TITLE = "Wearer identification (simulated)"


def _segment(mass: float) -> dict:
    return {"mass": mass, "com": [0.0, 0.0, 0.1], "inertia": [0.02, 0.02, 0.002, 0, 0, 0]}


def _result() -> dict:
    """A small result as `marse identify --summary` writes it: two base parameters, one weakly
    identified, and a combination left unidentified."""
    fit = {
        "trials": ["fit.h5"],
        "rank": 27,
        "condition_number": 6.5,
        "validation_share": 0.0123,
        "unidentified": ["upper_arm.m - hand.m"],
        "weakly_identified": ["hand.Ixx"],
    }
    base = {
        "names": ["forearm.mcz", "hand.Ixx"],
        "estimate": [0.204, 0.0011],
        "truth": [0.2, 0.001],
        "scale": [0.2, 0.01],
        "identified": [True, False],
    }
    segments = {
        name: _segment(m) for name, m in (("upper_arm", 2.1), ("forearm", 1.2), ("hand", 0.5))
    }
    truth = {name: _segment(m) for name, m in (("upper_arm", 2.0), ("forearm", 1.2), ("hand", 0.4))}
    true = {"subject": "random", "seed": 7, "segments": truth}
    return {"fit": fit, "segments": segments, "base": base, "true": true, "simulated": True}


def _page(folder: Path) -> str:
    return html.unescape((folder / "index.html").read_text())


def test_the_section_states_identified_against_true_values(tmp_path):
    result = tmp_path / "identified.json"
    result.write_text(json.dumps(_result()))
    out = tmp_path / "report"
    made = marse("report", "--identify", result, "--out", out)
    assert made.returncode == 0, made.stderr
    page = _page(out)
    assert TITLE in page and "random, seed 7" in page
    assert "5.0 %" in page  # the upper arm's mass: 2.1 kg against 2.0
    assert "25.0 %" in page  # the hand's: 0.5 against 0.4
    assert "2.0 %" in page  # forearm.mcz: 0.204 against 0.2, of its scale 0.2
    assert "upper_arm.m - hand.m" in page and "weakly" in page
    assert "1.23 % of its RMS" in page
    for field in ("fit", "segments", "base", "rank", "mass"):
        broken = _result()
        if field == "rank":
            del broken["fit"]["rank"]
        elif field == "mass":
            del broken["true"]["segments"]["hand"]["mass"]
        else:
            del broken[field]
        result.write_text(json.dumps(broken))
        refused = marse("report", "--identify", result, "--out", tmp_path / "bad")
        assert_one_line_error(refused, f"no '{field}'")
        assert str(result) in refused.stderr
        assert not (tmp_path / "bad").exists()


def test_identify_writes_the_summary_the_report_reads(tmp_path):
    fit, check = _trajectories(tmp_path, 4.0, 2)
    summary = tmp_path / "identified.json"
    shown, _ = _identified(tmp_path, 7, fit, check, "--summary", summary)
    written = json.loads(summary.read_text())
    assert written["fit"]["validation_share"] == shown["validation_share"]
    assert written["true"]["seed"] == 7 and set(written["segments"]) == set(
        written["true"]["segments"]
    )
    assert written["base"]["truth"] and len(written["fit"]["unidentified"]) == 3
    made = marse("report", "--identify", summary, "--out", tmp_path / "report")
    assert made.returncode == 0, made.stderr
    page = _page(tmp_path / "report")
    assert TITLE in page
    for name in written["fit"]["unidentified"]:
        assert name in page
