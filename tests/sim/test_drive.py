"""The drive (current loop, slew limit, lag) against an ODE solver, and the plant with it."""

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from marsecli.errors import InputError
from marsecli.robot.model import build_model
from marsecli.sim import drive
from marsecli.sim.plant import Plant, PlantSettings

Q0 = np.radians([30, 60, -20, 60, 10, 5, 10])


def _reference(start, command, seconds, tc, slew, lag):
    """(τ_i, τ_m) of the drive's equations by a tight-tolerance ODE solver (module docstring)."""

    def rates(_, y):
        di = np.clip((command - y[0]) / tc, -slew, slew) if tc > 0 else 0.0
        return [di, (y[0] - y[1]) / lag]

    sol = solve_ivp(rates, (0.0, seconds), start, rtol=1e-11, atol=1e-13, max_step=2e-6)
    return sol.y[:, -1]


@pytest.mark.parametrize(
    ("tc", "slew", "lag"),
    [
        (1 / (2 * np.pi * 1000), 5000.0, 0.003),  # the pipelines' drive on a 10 N m step
        (1 / (2 * np.pi * 1000), 5000.0, 1 / (2 * np.pi * 1000)),  # equal time constants
        (1e-3, 2000.0, 0.003),  # a step the slew limits all along
        (1 / (2 * np.pi * 1000), np.inf, 0.003),  # no slew limit: two lags
    ],
)
def test_the_drive_matches_an_ode_solver(tc, slew, lag):
    start = np.array([-2.0, 1.0])
    state = tuple(start)
    for k, seconds in enumerate((0.5e-3, 1.5e-3, 4e-3)):
        previous = 0.0 if k == 0 else (0.5e-3, 1.5e-3)[k - 1]
        state = drive.advance(*state, 10.0, seconds - previous, tc, slew, lag)
        np.testing.assert_allclose(
            state, _reference(start, 10.0, seconds, tc, slew, lag), atol=1e-8
        )


def test_the_slew_and_the_bandwidth_are_what_they_say():
    tc = 1 / (2 * np.pi * 1000)
    # Without lag or slew the loop is first order: 1 − 1/e of a step after T_c.
    current, _ = drive.advance(0.0, 0.0, 1.0, tc, tc, np.inf, 0.0)
    assert current == pytest.approx(1 - np.exp(-1))
    # An ideal loop with a slew limit ramps at the slew: 5 N m/ms for 1 ms of a 20 N m step.
    current, motor = drive.advance(0.0, 0.0, 20.0, 1e-3, 0.0, 5000.0, 0.0)
    assert current == pytest.approx(5.0) and motor == pytest.approx(5.0)
    # Its bandwidth: a sinusoid at f_c (held every µs) comes out at 1/√2 of its amplitude.
    state, out = (0.0, 0.0), []
    for t in np.arange(40000) * 1e-6:
        state = drive.advance(*state, np.sin(2 * np.pi * 1000 * t), 1e-6, tc, np.inf, 0.0)
        out.append(state[0])
    tail = np.asarray(out)[20000:]  # 20 periods after the transient
    assert np.sqrt(2) * tail.std() == pytest.approx(1 / np.sqrt(2), rel=2e-3)


def _run(arm, settings, commands):
    model = build_model(arm)
    plant = Plant(model, settings, arm.torque_min, arm.torque_max)
    plant.reset(Q0)
    delivered, q = [], []
    for tau in commands:
        plant.apply(tau)
        delivered.append(plant.tau.copy())
        q.append(plant.q.copy())
    return np.asarray(delivered), np.asarray(q)


def _commands(arm, steps=300):
    """Gravity at Q0 with a full-range square wave on joint 2 every 50 ms (a chattering
    controller's worst)."""
    model = build_model(arm)
    gravity = pin.computeGeneralizedGravity(model, model.createData(), Q0)
    wave = np.where((np.arange(steps) // 50) % 2, arm.torque_max[1], arm.torque_min[1])
    commands = np.repeat(gravity[None], steps, 0)
    commands[:, 1] = wave
    return commands


def test_the_plant_without_the_drive_is_unchanged(arm):
    """Both settings at 0 take the lagged path bit for bit; a drive with an infinitely fast
    loop and no slew limit is the same lag, to rounding."""
    commands = _commands(arm)
    base, q_base = _run(arm, PlantSettings(), commands)
    off, q_off = _run(arm, PlantSettings(current_bandwidth=0.0, torque_slew_share=0.0), commands)
    assert np.array_equal(base, off) and np.array_equal(q_base, q_off)
    fast, q_fast = _run(arm, PlantSettings(current_bandwidth=1e9), commands)
    np.testing.assert_allclose(fast, base, atol=1e-4)
    np.testing.assert_allclose(q_fast, q_base, atol=1e-8)


def test_the_plant_delivers_within_the_drive_slew(arm):
    settings = PlantSettings(current_bandwidth=1000.0, torque_slew_share=0.1, actuator_lag=0.0)
    delivered, _ = _run(arm, settings, _commands(arm))
    span = np.asarray(arm.torque_max) - np.asarray(arm.torque_min)
    slew = np.abs(np.diff(delivered, axis=0))  # N m per 1 ms step
    assert np.all(slew <= 0.1 * span + 1e-9)
    assert slew[:, 1].max() == pytest.approx(0.1 * span[1])  # the square wave hits it
    # Full range in 10 ms, then the loop's exponential tail: settled after 12 ms.
    assert delivered[61, 1] == pytest.approx(arm.torque_max[1], abs=1e-3)


def test_the_drive_settings_are_checked():
    with pytest.raises(InputError, match="current_bandwidth"):
        PlantSettings(current_bandwidth=-1.0)
    with pytest.raises(InputError, match="torque_slew_share"):
        PlantSettings(torque_slew_share=-0.1)
