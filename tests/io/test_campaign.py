"""The fault campaign's typed result: written and read back unchanged, key for key, and a file
that is not a campaign refused in one line naming what is wrong."""

import json

import pytest

from marsecli.errors import InputError
from marsecli.io.campaign import CampaignChecks, FaultCampaign, FaultCell, ViolationSteps
from marsecli.io.jsontext import dumps, loads
from marsecli.io.results import read_json
from tests.test_defects import _error


def _cell(scenario: str, supervisor: bool) -> FaultCell:
    stopped = supervisor and scenario != "none"
    return FaultCell(
        controller="smc",
        trajectory="elbow-flexion",
        scenario=scenario,
        kinds=() if scenario == "none" else ("spasm",),
        supervisor=supervisor,
        trial=f"faults/smc_{scenario}_{'on' if supervisor else 'off'}.h5",
        violations=ViolationSteps(0, 0 if supervisor else 12, 1),
        violation_steps=1 if supervisor else 13,
        beyond_baseline_steps=0 if supervisor else 12,
        stop_causes=("external-torque",) if stopped else (),
        protective_stop_s=2.04 if stopped else None,
        still_after_s=0.12 if stopped else None,
        stop_torque_within_limits=True if stopped else None,
        events={"external-torque": 2} if stopped else {},
        answered=("yes" if scenario != "none" else None) if supervisor else None,
        rms_ratio=1.5,
        duration_s=3.0,
    )


CAMPAIGN = FaultCampaign(
    out="faults",
    subject="subject-1",
    cells=tuple(_cell(s, on) for s in ("none", "spasm:4:2.0:0.3:12") for on in (True, False)),
    checks=CampaignChecks(
        supervised_violation_steps=2,
        unsupervised_violation_steps=26,
        unanswered=(),
        after_stop=(),
        stops=1,
        stops_late=(),
        stop_time_s=0.6,
        unsupervised_violations_shown={"spasm": True},
        kinds=("spasm",),
        passed=False,
    ),
)


def test_a_campaign_reads_back_as_it_was_written(tmp_path):
    text = dumps(CAMPAIGN.to_json(), indent=2) + "\n"
    path = tmp_path / "campaign.json"
    path.write_text(text)
    back = FaultCampaign.from_json(read_json(path))
    assert back == CAMPAIGN
    assert dumps(back.to_json(), indent=2) + "\n" == text  # the same bytes, key for key
    assert list(loads(text)["cells"][0]) == list(FaultCell.__dataclass_fields__)


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda v: v.pop("checks"), "no 'checks'"),
        (lambda v: v["cells"][0].update(answered="maybe"), "'answered' is none of"),
        (lambda v: v["cells"][1]["violations"].update(torque_steps=1.5), "'torque_steps' is not"),
        (lambda v: v["cells"][2].update(events={"dropout": True}), "'events' has 'dropout'"),
        (lambda v: v["checks"].update(kinds="spasm"), "'kinds' is not list"),
    ],
)
def test_a_malformed_campaign_is_refused_in_one_line(tmp_path, damage, message):
    value = CAMPAIGN.to_json()
    damage(value)
    with pytest.raises(InputError, match=message):
        FaultCampaign.from_json(json.loads(dumps(value)))
    path = tmp_path / "campaign.json"
    path.write_text(dumps(value))
    line = _error(["report", "--faults", path, "--out", tmp_path / "report"], tmp_path)
    assert line.startswith(f"error: {path}: not the result file") and message in line
