"""A short supervised trial with a wearer and an injected spasm (a protective stop at about
1.03 s, then the brakes), simulated once for the view's tests, and its page."""

import base64
from pathlib import Path

import pytest
import umsgpack

from marsecli.robot.arm import ets_marse
from marsecli.sim.faults import parse_faults
from marsecli.stages.trial_request import TrialRequest
from marsecli.stages.trials import simulate
from marsecli.view.files import render_view

ROOT = Path(__file__).parents[2]
CALL = 'marse_command("'


@pytest.fixture(scope="session")
def trial(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "spasm.h5"
    request = TrialRequest(
        controller="fxt-sta-ppc",
        trajectory="elbow-flexion",
        subject="subject-1",
        config=ROOT / "pipelines" / "chapter5-realtime.toml",
        supervised=True,
        faults=parse_faults("spasm:2:1.0:0.3:40"),
        duration=2.0,
    )
    simulate(ets_marse(), out, request)
    return out


@pytest.fixture(scope="session")
def page(trial: Path) -> str:
    return render_view(ets_marse(), trial)


def decode_commands(page: str) -> list[dict]:
    """The MeshCat commands packed in a page, in order."""
    found, start = [], 0
    while (start := page.find(CALL, start)) != -1:
        start += len(CALL)
        end = page.index('"', start)
        found.append(umsgpack.unpackb(base64.b64decode(page[start:end])))
        start = end
    return found
