"""Fault injection: each kind acts where and when it is scheduled (in the plant, on the
reference, on the MPC's solver), a plant without faults is the plant it was, and the joints'
brakes hold within their torque and slip beyond it."""

import numpy as np
import pytest

from marsecli.control.base import Reference
from marsecli.errors import InputError
from marsecli.robot.model import build_model
from marsecli.sim.faults import Fault, FaultSchedule, corrupt_reference, parse_faults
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
    stuck, true = _readings(arm, model, (Fault("freeze", 3, 0.1, 0.05, 0.0),))
    assert np.all(stuck[during, 3] == stuck[101, 3]) and np.ptp(true[during, 3]) > 1e-3
    assert np.array_equal(stuck[during, :3], clean[during, :3])  # only its own encoder


def test_the_packet_counter_stops_in_a_dropout_only(arm, model):
    plant = Plant(
        model,
        PlantSettings(delay=1),
        arm.torque_min,
        arm.torque_max,
        faults=(Fault("dropout", 0, 0.05, 0.02, 0.0), Fault("spike", 1, 0.1, 0.0, 0.2)),
    )
    plant.reset(np.radians([30.0, 40.0, 0.0, 60.0, 0.0, 0.0, 0.0]))
    counts = []
    for _ in range(150):
        plant.apply(np.zeros(7))
        counts.append(plant.sequence)
    steps = np.diff(counts)
    assert np.all(steps[(np.arange(149) < 48) | (np.arange(149) > 72)] == 1)
    assert np.count_nonzero(steps == 0) in (19, 20, 21)  # 20 ms without a packet


def test_a_mismatch_grows_the_links_mass_over_its_duration(arm, model):
    schedule = FaultSchedule(
        (Fault("mismatch", 6, 1.0, 2.0, 3.0),), np.asarray(arm.torque_min), arm.torque_max
    )
    assert schedule.mass_scale(0.5) is None
    assert np.allclose(schedule.mass_scale(2.0), [1, 1, 1, 1, 1, 1, 2.5])
    assert np.allclose(schedule.mass_scale(9.0), [1, 1, 1, 1, 1, 1, 4.0])
    _, heavy = _readings(arm, model, (Fault("mismatch", 6, 0.0, 0.0, 3.0),), steps=200)
    _, calm = _readings(arm, model, (), steps=200)
    assert np.abs(heavy[-1] - calm[-1]).max() > 1e-3  # a heavier hand falls otherwise
    assert model.inertias[7].mass == build_model(arm).inertias[7].mass  # the model is untouched


def test_reference_faults_hold_slow_and_shake_the_reference():
    t = np.arange(3000) * 1e-3
    q = np.column_stack([np.sin(t)] * 7)
    reference = Reference(q, np.cos(q), -q, 1e-3)
    gap = corrupt_reference(reference, (Fault("myo-gap", 0, 1.0, 0.5, 0.0),), 0)
    assert np.all(gap.q[1000:1500] == q[1000]) and np.array_equal(gap.q[1500:], q[1500:])
    slow = corrupt_reference(reference, (Fault("myo-duplicate", 0, 1.0, 1.0, 0.0),), 0)
    assert np.allclose(slow.q[1800], q[1400]) and np.array_equal(slow.q[2000:], q[2000:])
    shaken = corrupt_reference(reference, (Fault("jitter", 2, 1.0, 1.0, 0.05),), 0)
    noise = shaken.q[1000:2000, 2] - q[1000:2000, 2]
    assert 0.03 < noise.std() < 0.07 and len(np.unique(noise.round(12))) in range(29, 32)
    assert np.array_equal(np.delete(shaken.q, 2, 1), np.delete(q, 2, 1))
    assert corrupt_reference(reference, (Fault("spasm", 0, 1.0, 1.0, 5.0),), 0) is reference


def test_a_brake_holds_within_its_torque_and_slips_beyond(arm, model):
    q0 = np.radians([30.0, 40.0, 0.0, 60.0, 0.0, 0.0, 0.0])
    brakes = np.zeros(7, bool)
    brakes[1] = True  # the shoulder, with no torque against gravity
    for share, holds in ((2.0, True), (0.05, False)):
        plant = Plant(model, PlantSettings(brake_share=share), arm.torque_min, arm.torque_max)
        plant.reset(q0)
        for _ in range(300):
            plant.apply(np.zeros(7), brakes)
        moved = abs(plant.q[1] - q0[1])
        assert (moved < 1e-6) == holds and (moved > 1e-2) != holds
        assert np.abs(plant.q[[0, 2, 3]] - q0[[0, 2, 3]]).max() > 1e-3  # the others fall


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
        ("mismatch:1:0:1:-1", "share"),
        ("solver-cap:1:0:1:2.5", "whole number"),
        ("spasm:1:0:1:nan", "finite"),
    ):
        with pytest.raises(InputError, match=match):
            parse_faults(bad)
