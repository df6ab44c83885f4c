"""The plant: integrator accuracy, wearer bodies, friction, lag, sensors."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from marsecli.human.anthropometry import subject_by_name
from marsecli.robot.model import build_model
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.wearer import add_wearer, scale_model

Q0 = np.radians([30, 60, -20, 60, 10, 5, 10])


def _energy_drift(arm, model: pin.Model, seconds: float, substeps: int) -> float:
    """Relative drift of the total energy of the unforced arm on the frictionless plant
    (RK4, ``substeps`` per millisecond) over ``seconds``."""
    settings = dataclasses.replace(PlantSettings.ideal(), substeps=substeps)
    plant = Plant(model, settings, arm.torque_min, arm.torque_max)
    plant.reset(Q0)
    data = model.createData()

    def energy() -> float:
        kinetic = pin.computeKineticEnergy(model, data, plant.q, plant.v)
        return kinetic + pin.computePotentialEnergy(model, data, plant.q)

    e0 = energy()
    for _ in range(round(seconds / plant.dt)):
        plant.apply(np.zeros(7))
    return abs(energy() - e0) / abs(e0)


def test_energy_is_conserved_on_the_unforced_frictionless_arm(arm):
    model = add_wearer(build_model(arm), arm, subject_by_name("subject-1"))
    drift = [_energy_drift(arm, model, 2.0, substeps) for substeps in (1, 2, 4)]
    assert drift[0] < 1e-9
    assert drift[2] < drift[1] < drift[0]  # RK4 converges as the step shrinks


def test_substeps_converge_in_a_forced_trial(arm):
    model = add_wearer(build_model(arm), arm, subject_by_name("subject-1"))
    data = build_model(arm).createData()
    nominal = build_model(arm)
    finals = []
    for substeps in (1, 8):
        plant = Plant(
            model,
            PlantSettings(wearer_force=10.0, substeps=substeps),
            arm.torque_min,
            arm.torque_max,
        )
        plant.reset(Q0)
        for _ in range(500):
            plant.apply(pin.computeGeneralizedGravity(nominal, data, plant.q))
        finals.append(plant.q.copy())
    assert np.abs(finals[0] - finals[1]).max() < 1e-6


def test_the_wearer_adds_the_subjects_segments(arm):
    subject = subject_by_name("subject-3")
    nominal = build_model(arm)
    worn = add_wearer(nominal, arm, subject)
    added = sum(worn.inertias[j].mass - nominal.inertias[j].mass for j in range(1, 8))
    expected = sum(subject.mass(s) for s in ("upper_arm", "forearm", "hand"))
    assert added == pytest.approx(expected)
    heavy = scale_model(nominal, 1.6)
    assert heavy.inertias[3].mass == pytest.approx(1.6 * nominal.inertias[3].mass)
    np.testing.assert_allclose(heavy.armature, 1.6 * np.asarray(nominal.armature))


def test_gravity_compensation_holds_the_nominal_arm(arm):
    model = build_model(arm)
    data = model.createData()
    plant = Plant(
        model,
        PlantSettings(coulomb=(0.0,) * 7, viscous=(0.0,) * 7, actuator_lag=0.0),
        arm.torque_min,
        arm.torque_max,
    )
    plant.reset(Q0)
    for _ in range(300):
        plant.apply(pin.computeGeneralizedGravity(model, data, plant.q))
    assert np.abs(plant.q - Q0).max() < 1e-9


def test_actuator_lag_and_saturation(arm):
    model = build_model(arm)
    settings = PlantSettings(actuator_lag=0.003)
    plant = Plant(model, settings, arm.torque_min, arm.torque_max)
    plant.reset(Q0)
    command = np.full(7, 100.0)
    plant.apply(command)
    expected = np.asarray(arm.torque_max) * (1 - np.exp(-1e-3 / 0.003))
    np.testing.assert_allclose(plant.tau, expected, rtol=1e-12)


def test_sensors_quantise_and_delay(arm):
    model = build_model(arm)
    data = model.createData()
    plant = Plant(model, PlantSettings(delay=2, velocity_noise=0.0), arm.torque_min, arm.torque_max)
    plant.reset(Q0)
    first, _ = plant.measure()
    resolution = 2 * np.pi / 2**18
    np.testing.assert_allclose(first / resolution, np.round(first / resolution), atol=1e-6)
    plant.apply(pin.computeGeneralizedGravity(model, data, plant.q) + 5.0)
    q_now = plant.q.copy()
    delayed, _ = plant.measure()
    np.testing.assert_allclose(delayed, first)  # two periods old
    plant.apply(np.zeros(7))
    plant.apply(np.zeros(7))
    assert np.abs(plant.measure()[0] - q_now).max() <= resolution


def test_friction_dissipates(arm):
    model = build_model(arm)
    plant = Plant(model, PlantSettings(), arm.torque_min, arm.torque_max)
    data = model.createData()
    plant.reset(Q0, v=np.full(7, 0.5))
    for _ in range(800):
        plant.apply(pin.computeGeneralizedGravity(model, data, plant.q))
    assert np.abs(plant.v).max() < 0.05


def test_wearer_force_torque_is_the_gradient_of_its_work(arm):
    """τ = J_pᵀ f for the force f = (0, 0, F) at the forearm's centre of mass equals the
    derivative of F·z_com(q), by central differences."""
    model = add_wearer(build_model(arm), arm, subject_by_name("subject-1", 0))
    plant = Plant(model, PlantSettings(wearer_force=10.0), arm.torque_min, arm.torque_max)
    data = model.createData()

    def work(q):
        pin.forwardKinematics(model, data, q)
        placement = data.oMi[plant._forearm]
        return 10.0 * (placement.translation + placement.rotation @ plant._lever)[2]

    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-1, 1, 7)
        step = 1e-6
        numeric = [(work(q + step * e) - work(q - step * e)) / (2 * step) for e in np.eye(7)]
        torque = plant.wearer_torque(q, 0.0)
        assert np.abs(torque).max() > 0.1
        np.testing.assert_allclose(torque, numeric, atol=1e-6)
