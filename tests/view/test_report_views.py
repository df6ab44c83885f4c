"""The report's views: each chapter's representative trial is written beside the report as
view-<result>.html and named in its chapter's section; a chapter without a section gets none."""

from marsecli.io.trial import TrialRecord
from marsecli.report.document import Section
from marsecli.report.views import add_views, representative, representatives
from marsecli.robot.arm import ets_marse


def test_each_chapter_section_names_its_view(trial, page, tmp_path):
    results = {
        "ch5": {
            "trials": {"a.h5": {"controller": "smc"}, str(trial): {"controller": "fxt-sta-ppc"}}
        },
        "faults": {
            "cells": [
                {"trial": "off.h5", "supervisor": False, "protective_stop_s": 1.0},
                {"trial": "run.h5", "supervisor": True, "protective_stop_s": None},
                {"trial": str(trial), "supervisor": True, "protective_stop_s": 1.03},
            ]
        },
        "ch3": {"trials": {str(trial): {"controller": "mpc-ism", "subject": "subject-1"}}},
    }
    mirror = Section("Chapter 5: mirror therapy (simulated)", ["text"])
    safety = Section("Safety: fault campaign (simulated)", [])
    shown = representatives([mirror, safety], results)
    assert shown == [trial, trial]  # ch3 has no section here: its trial is not read
    add_views(ets_marse(), [mirror, safety], results, tmp_path, {trial: TrialRecord.read(trial)})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["view-ch5.html", "view-faults.html"]
    for name in ("view-ch5.html", "view-faults.html"):
        assert (tmp_path / name).read_text(encoding="utf-8") == page
    assert mirror.blocks[0] == "text" and mirror.blocks[1].href == "view-ch5.html"
    assert trial.name in safety.blocks[0].text and safety.blocks[0].href == "view-faults.html"


def test_the_representative_trial_of_each_chapter():
    trials = {
        "smc.h5": {"controller": "smc-erl", "subject": "subject-1"},
        "t1.h5": {"controller": "lbmpc-ism", "subject": "subject-ch45"},
        "t3.h5": {"controller": "lbmpc-ism", "subject": "subject-ch45"},
        "bare.h5": {"controller": "lbmpc-ism", "subject": "none"},
    }
    assert representative("ch4", {"trials": trials}).name == "t3.h5"  # the chain's last
    assert representative("ch3", {"trials": trials}).name == "t3.h5"  # no mpc-ism: any worn
    bare = {"bare.h5": trials["bare.h5"], "b2.h5": {"controller": "fxt-sta-ppc"}}
    assert representative("ch5", {"trials": bare}).name == "b2.h5"
    assert representative("ch5", {"trials": {}}) is None
    assert representative("faults", {"cells": [{"trial": "x", "supervisor": True}]}) is None
