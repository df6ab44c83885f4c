"""``marse live ... --wearer-model``: the identified wearer in the live controller's nominal
model (the plant stays the arm's own), read as ``simulate`` reads it."""

import numpy as np

from marsecli.live.loop import _nominal
from marsecli.robot.identify import WEARER_JOINTS
from marsecli.robot.model import build_model
from marsecli.stages.identify import read_wearer_model
from tests.live.conftest import wearer_toml


def test_the_nominal_model_carries_the_identified_wearer(arm, tmp_path):
    wearer = read_wearer_model(wearer_toml(arm, tmp_path / "wearer.toml"))
    nominal, bare = _nominal(arm, wearer), build_model(arm)
    assert _nominal(arm, None).inertias[WEARER_JOINTS[0]] == bare.inertias[WEARER_JOINTS[0]]
    for joint in WEARER_JOINTS:
        carried = nominal.inertias[joint]
        assert carried != bare.inertias[joint]
        assert np.isclose(carried.mass, bare.inertias[joint].mass + wearer[joint].mass)
