"""Fault injection in the plant: each kind acts where and when it is scheduled, and a plant
without faults is the plant it was."""

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.robot.model import build_model
from marsecli.sim.faults import Fault, FaultSchedule, parse_faults
from marsecli.sim.plant import Plant, PlantSettings


@pytest.fixture(scope="module")
def model(arm):
    return build_model(arm)


def _readings(arm, model, faults, steps=400, tau=None):
    plant = Plant(model, PlantSettings(delay=0), arm.torque_min, arm.torque_max, faults=faults)
    q0 = np.radians([30.0, 40.0, 0.0, 60.0, 0.0, 0.0, 0.0])
    plant.reset(q0)
    hold = np.zeros(7) if tau is None else tau
    out, true = [], []
    for _ in range(steps):
        plant.apply(hold)
        out.append(plant.measure()[0])
        true.append(plant.q.copy())
    return np.array(out), np.array(true)


def test_spike_and_dropout_corrupt_only_their_readings(arm, model):
    clean, _ = _readings(arm, model, ())
    spiked, _ = _readings(arm, model, (Fault("spike", 3, 0.1, 0.0, 0.3),))
    diff = spiked - clean
    assert np.count_nonzero(np.abs(diff) > 1e-9) == 1 and np.isclose(diff.max(), 0.3, atol=1e-4)
    frozen, true = _readings(arm, model, (Fault("dropout", 0, 0.1, 0.05, 0.0),))
    during = slice(102, 147)  # 0.1–0.15 s, a period's rounding either side left out
    assert np.all(frozen[during] == frozen[101]) and not np.all(true[during] == true[101])
    assert np.allclose(frozen[200], clean[200])  # the sensors resume


def test_spasm_loss_and_saturation_act_on_the_torque(arm, model):
    schedule = FaultSchedule(
        (
            Fault("spasm", 1, 1.0, 0.5, 20.0),
            Fault("actuator-loss", 3, 0.0, 10.0, 0.0),
            Fault("saturation", 0, 2.0, 1.0, 0.5),
        ),
        np.asarray(arm.torque_min),
        np.asarray(arm.torque_max),
    )
    assert schedule.wearer(1.2)[1] == 20.0 and schedule.wearer(1.6)[1] == 0.0
    tau = schedule.delivered(np.ones(7), 0.5)
    assert tau[3] == 0.0 and tau.sum() == 6.0
    assert np.allclose(schedule.limits(2.5)[1], 0.5 * np.asarray(arm.torque_max))
    assert np.allclose(schedule.limits(3.5)[1], arm.torque_max)
    _, pushed = _readings(arm, model, (Fault("spasm", 1, 0.0, 1.0, 20.0),), steps=200)
    _, calm = _readings(arm, model, (), steps=200)
    assert pushed[-1, 1] - calm[-1, 1] > 0.01  # the spasm moved joint 2 its way


def test_schedules_parse_and_refuse():
    faults = parse_faults("spasm:2:3.0:0.2:15, spike:4:1:0:0.3")
    assert faults[0] == Fault("spasm", 1, 3.0, 0.2, 15.0) and faults[1].joint == 3
    assert parse_faults("") == ()
    for bad, match in (
        ("cramp:1:0:1:1", "unknown fault"),
        ("spasm:8:0:1:1", "joint 1-7"),
        ("spasm:1:0:1", "kind:joint"),
        ("saturation:1:0:1:2", "share"),
        ("spasm:x:0:1:1", "numbers"),
    ):
        with pytest.raises(InputError, match=match):
            parse_faults(bad)
