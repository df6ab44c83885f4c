"""The disturbance data (4.25)-(4.26), the GP model (4.27)-(4.33) against scikit-learn, the point
selection against a brute-force greedy, and the learned prediction against a plain rollout."""

import numpy as np
import pytest
from scipy.linalg import expm
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

from marsecli.control.base import joint_step
from marsecli.disturbance.data import DisturbanceData, disturbance_data, one_step
from marsecli.disturbance.model import DisturbanceGP, r_squared, select_points, train_disturbance
from marsecli.disturbance.prediction import (
    accumulate,
    accumulate_variance,
    learned_states,
)
from marsecli.errors import InputError
from marsecli.learning.gaussian_process import unpack


def _smooth_trial(dt=1e-3, steps=6000, seed=0):
    """Joint motions with a known acceleration, and an MPC control that misses it by ω(q)."""
    t = np.arange(steps) * dt
    phase = np.arange(7)[None, :]
    q = 0.3 * np.sin(0.8 * t[:, None] + phase)
    dq = 0.24 * np.cos(0.8 * t[:, None] + phase)
    ddq = -0.192 * np.sin(0.8 * t[:, None] + phase)
    omega = 2.0 * np.cos(3.0 * q)  # the uncertainty, a function of the state
    return t, q, dq, ddq, ddq - omega, omega


def test_disturbance_data_recovers_a_known_uncertainty():
    _, q, dq, _, v_mpc, omega = _smooth_trial()
    data = disturbance_data(q, dq, v_mpc, 1e-3, lead=0)
    half = (len(q) - len(data.xi)) // 2
    np.testing.assert_allclose(data.zeta[:, :7], q[half : half + len(data.xi)])
    np.testing.assert_allclose(data.xi[:, 7:], omega[half : half + len(data.xi)], atol=2e-3)
    assert np.abs(data.xi[:, :7]).max() < 1e-6  # q̇ is the derivative of q: nothing to learn


def test_disturbance_data_refuses_bad_input():
    _, q, dq, _, v, _ = _smooth_trial(steps=50)
    with pytest.raises(InputError, match="too short"):
        disturbance_data(q, dq, v, 1e-3, lead=2)
    with pytest.raises(InputError, match="same shape"):
        disturbance_data(q, dq[:, :6], v, 1e-3, lead=2)


def test_one_step_is_the_exact_discretisation():
    """∫₀^Δt e^{Aτ} dτ ξ per joint, against the matrix exponential of the augmented system."""
    xi = np.random.default_rng(0).normal(size=(5, 14))
    dt = 1e-3
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    augmented = np.zeros((4, 4))
    augmented[:2, :2], augmented[:2, 2:] = a, np.eye(2)
    integral = expm(augmented * dt)[:2, 2:]
    expected = np.einsum("ab,tjb->tja", integral, np.stack([xi[:, :7], xi[:, 7:]], -1))
    np.testing.assert_allclose(one_step(xi, dt), expected, rtol=1e-12, atol=1e-18)


def _random_model(rng, n=40, m=40):
    x = rng.normal(size=(n, 21))
    y = rng.normal(size=(n, 14))
    theta = np.concatenate(
        [
            np.log(rng.uniform(0.5, 2.0, (14, 1))),
            np.log(rng.uniform(2.0, 6.0, (14, 21))),
            np.log(rng.uniform(0.1, 0.5, (14, 1))),
        ],
        1,
    )
    pick = np.stack([rng.choice(n, m, replace=False) for _ in range(14)])
    scale = rng.uniform(0.5, 2.0, 14)
    model = DisturbanceGP.fit(x[pick], x, y, theta, np.zeros(21), np.ones(21), scale)
    return model, x, y, theta, scale


def test_with_every_sample_as_inducing_point_it_is_the_exact_gp_of_scikit_learn():
    """DTC with m = N is the full GP: mean and variance (noise included, as (4.29)) equal
    scikit-learn's GaussianProcessRegressor with the same kernel, output by output."""
    rng = np.random.default_rng(1)
    model, x, y, theta, scale = _random_model(rng)
    queries = rng.normal(size=(25, 21))
    mean, var = model.predict(queries, return_var=True)
    sf, ls, sn = unpack(theta)
    for k in range(14):
        kernel = ConstantKernel(sf[k] ** 2, "fixed") * RBF(ls[k], "fixed") + WhiteKernel(
            sn[k] ** 2, "fixed"
        )
        twin = GaussianProcessRegressor(kernel, alpha=0.0, optimizer=None).fit(x, y[:, k])
        ref_mean, ref_std = twin.predict(queries, return_std=True)
        np.testing.assert_allclose(mean[:, k], scale[k] * ref_mean, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(var[:, k], (scale[k] * ref_std) ** 2, rtol=1e-5, atol=1e-8)


def test_compiled_mean_matches_the_kernel_algebra():
    rng = np.random.default_rng(2)
    model, *_ = _random_model(rng, n=60, m=12)
    queries = rng.normal(size=(8, 3, 21))
    sf, ls, _ = unpack(model.theta)
    for k in range(14):
        d2 = np.sum(((queries[..., None, :] - model.points[k]) / ls[k]) ** 2, -1)
        expected = model.y_scale[k] * (sf[k] ** 2 * np.exp(-0.5 * d2)) @ model.beta[k]
        np.testing.assert_allclose(model.predict(queries)[..., k], expected, rtol=1e-10)


def test_point_selection_is_greedy_variance_reduction():
    """Each chosen point is the sample of largest posterior variance (noise-free) given the
    points chosen before it, computed directly."""
    rng = np.random.default_rng(3)
    x = rng.normal(size=(60, 21))
    theta = np.concatenate(
        [np.zeros((14, 1)), np.full((14, 21), np.log(4.0)), np.full((14, 1), np.log(0.1))], 1
    )
    theta[:, 1:-1] += rng.normal(0, 0.3, (14, 21))
    chosen = select_points(x, theta, 6)
    sf, ls, _ = unpack(theta)
    for k in range(14):
        kxx = sf[k] ** 2 * np.exp(-0.5 * np.sum(((x[:, None] - x[None]) / ls[k]) ** 2, -1))
        picked: list[int] = []
        for _ in range(6):
            if picked:
                kp = kxx[np.ix_(picked, picked)]
                kxp = kxx[:, picked]
                var = np.diag(kxx) - np.einsum("ij,ij->i", kxp @ np.linalg.inv(kp), kxp)
            else:
                var = np.diag(kxx).copy()
            var[picked] = -np.inf
            picked.append(int(np.argmax(var)))
        assert chosen[k].tolist() == picked


def test_training_predicts_held_out_uncertainty_better_than_zero():
    _, q, dq, _, v, _ = _smooth_trial(steps=8000)
    data = disturbance_data(q, dq, v, 1e-3, lead=0)
    noisy = DisturbanceData(
        data.zeta, data.xi + np.random.default_rng(4).normal(0, 0.05, data.xi.shape)
    )
    model, report = train_disturbance(noisy, np.random.default_rng(0), m=30, iterations=40)
    assert np.all(report.r2_greedy[7:] > 0.8), report.r2_greedy  # noisy held-out targets
    assert r_squared(model.predict(data.zeta), data.xi)[7:].min() > 0.95
    with pytest.raises(InputError, match="too few"):
        train_disturbance(
            DisturbanceData(data.zeta[:200], data.xi[:200]), np.random.default_rng(0), m=30
        )


def test_learned_prediction_kernels_against_a_rollout():
    rng = np.random.default_rng(5)
    dt, n = 1e-3, 10
    omega, var = rng.normal(size=(n, 14)), rng.uniform(0, 1, (n, 14))
    ad, bd = joint_step(dt)
    step = one_step(omega, dt)
    d, expected = np.zeros((7, 2)), []
    for k in range(n):
        d = d @ ad.T + step[k]
        expected.append(d)
    np.testing.assert_allclose(accumulate(omega, dt), np.array(expected), rtol=1e-12)
    # variance: the position part sums the velocity part's variance times Δt² each step
    v = accumulate_variance(var, dt)
    np.testing.assert_allclose(v[:, :, 1], np.cumsum(dt * dt * var[:, 7:], 0))
    z0, inputs = rng.normal(size=(7, 2)), rng.normal(size=(7, n))
    dd = accumulate(omega, dt)
    states = [z0]
    for k in range(n):
        states.append(states[-1] @ ad.T + inputs[:, k][:, None] * bd)
    nominal = np.array(states)
    nominal[1:] += dd
    np.testing.assert_allclose(learned_states(z0, inputs, dd, dt), nominal, rtol=1e-12)
