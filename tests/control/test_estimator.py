"""The delay-compensating velocity observer (marsecli.control.estimator): its step is the
zero-order hold of the lagged double integrator, its error eigenvalues are where they are
asked, it recovers the present state from delayed readings exactly, and its velocity noise from
the encoder's quantisation is the one its error dynamics predict, far below the backward
difference's."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import solve_discrete_lyapunov

from marsecli.control.estimator import JointObserver, ObserverSettings, observer_matrices
from marsecli.errors import InputError

DT = 1e-3


@pytest.mark.parametrize("lag", [0.0, 0.003])
def test_step_is_the_zero_order_hold_of_the_lagged_double_integrator(lag):
    f, g, _ = observer_matrices(ObserverSettings(20.0, 1, lag), DT)
    x0, nu = np.array([0.1, -0.3, 2.0, 0.7]), 5.0

    def rhs(_, x):
        _, v, a, d = x
        acc = nu if lag == 0 else a
        return [v, acc + d, 0.0 if lag == 0 else (nu - a) / lag, 0.0]

    ref = solve_ivp(rhs, (0, DT), x0, rtol=1e-12, atol=1e-14).y[:, -1]
    step = f @ x0 + g * nu
    np.testing.assert_allclose(step[[0, 1, 3]], ref[[0, 1, 3]], rtol=1e-9, atol=1e-13)
    if lag > 0:
        np.testing.assert_allclose(step[2], ref[2], rtol=1e-9)


@pytest.mark.parametrize("bandwidth", [5.0, 15.0, 40.0])
def test_error_eigenvalues_are_where_asked(bandwidth):
    f, _, gain = observer_matrices(ObserverSettings(bandwidth, 1, 0.003), DT)
    idx = [0, 1, 3]
    error = (np.eye(3) - np.outer(gain[idx], [1.0, 0.0, 0.0])) @ f[np.ix_(idx, idx)]
    z = np.exp(-2 * np.pi * bandwidth * DT)
    np.testing.assert_allclose(np.poly(error), np.poly([z, z, z]), atol=1e-10)
    assert gain[2] == 0.0  # the lag's state is the known input's response


def _plant(delay, lag, steps, quantum=0.0, seed=0):
    """A joint q̈ = a + d, ȧ = (ν − a)/T_a, d = 1.5 rad/s², under ν = 3 sin(5t), stepped
    exactly; returns the true states and the readings delay periods old (quantised)."""
    f, g, _ = observer_matrices(ObserverSettings(20.0, delay, lag), DT)
    x = np.array([0.2, 0.0, 0.0, 1.5])
    states, readings, nus = [], [], []
    history = [x[0]] * (delay + 1)
    for k in range(steps):
        nu = 3.0 * np.sin(5.0 * k * DT)
        states.append(x.copy())
        y = history[0]
        readings.append(np.round(y / quantum) * quantum if quantum else y)
        nus.append(nu)
        x = f @ x + g * nu
        history = [*history[1:], x[0]]
    return np.array(states), np.array(readings), np.array(nus)


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_recovers_the_present_state_from_delayed_readings(delay):
    lag, steps = 0.003, 1500
    states, readings, nus = _plant(delay, lag, steps)
    obs = JointObserver(ObserverSettings(20.0, delay, lag), DT)
    obs.reset(np.zeros(7), np.zeros(7), np.zeros(7))  # 0.2 rad and 1.5 rad/s² off
    for k in range(steps):
        q, v = obs.estimate(np.full(7, readings[k]))
        obs.record(np.full(7, nus[k]))
    assert abs(q[0] - states[-1, 0]) < 1e-9 and abs(v[0] - states[-1, 1]) < 1e-7


def test_velocity_noise_from_quantisation_is_as_predicted_and_below_the_difference():
    quantum, lag, bandwidth, steps = 2 * np.pi / 2**18, 0.003, 15.0, 20000
    states, readings, nus = _plant(1, lag, steps, quantum)
    obs = JointObserver(ObserverSettings(bandwidth, 1, lag), DT)
    obs.reset(np.full(7, states[0, 0]), np.zeros(7), np.zeros(7))
    error = []
    for k in range(steps):
        _, v = obs.estimate(np.full(7, readings[k]))
        obs.record(np.full(7, nus[k]))
        error.append(v[0] - states[k, 1])
    measured = np.std(error[2000:])
    f, _, gain = observer_matrices(ObserverSettings(bandwidth, 1, lag), DT)
    idx = [0, 1, 3]
    a = (np.eye(3) - np.outer(gain[idx], [1.0, 0.0, 0.0])) @ f[np.ix_(idx, idx)]
    cov = solve_discrete_lyapunov(a, np.outer(gain[idx], gain[idx]) * quantum**2 / 12)
    predicted = np.sqrt((f[np.ix_(idx, idx)] @ cov @ f[np.ix_(idx, idx)].T)[1, 1])
    assert measured == pytest.approx(predicted, rel=0.25)
    difference = np.diff(readings) / DT - states[1:, 1]
    assert measured < 0.05 * np.std(difference)


def test_settings_are_checked():
    with pytest.raises(InputError, match="bandwidth > 0"):
        ObserverSettings(bandwidth=0.0)
    with pytest.raises(InputError, match="delay >= 0"):
        ObserverSettings(delay=-1)
