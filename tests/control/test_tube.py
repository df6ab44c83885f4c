"""The tube: it contains its data; Pontryagin differences match a brute-force check."""

import numpy as np
import pytest

from marsecli.control.tube import joint_tubes, mismatch, tightened
from marsecli.errors import InputError


def _samples(seed=0, n=400):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 7, 2)) * np.array([1e-5, 3e-3]) + rng.uniform(-1e-6, 1e-6, (1, 7, 2))


def test_hull_and_ellipse_contain_the_data():
    psi = _samples()
    for j, tube in enumerate(joint_tubes(psi)):
        pts = psi[:, j]
        assert np.all(pts @ tube.equations[:, :2].T + tube.equations[:, 2] <= 1e-12)
        assert np.all(np.linalg.norm(pts @ tube.ellipse_a.T + tube.ellipse_b, axis=1) <= 1 + 1e-6)


def test_pontryagin_differences_against_brute_force():
    psi = _samples(1)
    tubes = joint_tubes(psi)
    k = np.column_stack([-np.full(7, 200.0), -np.full(7, 20.0)])
    z_lo, z_hi = np.tile([-1.0, -2.0], (7, 1)), np.tile([1.0, 2.0], (7, 1))
    v_lo, v_hi = np.full(7, -10.0), np.full(7, 10.0)
    tz_lo, tz_hi, tv_lo, tv_hi = tightened(tubes, k, z_lo, z_hi, v_lo, v_hi)
    rng = np.random.default_rng(2)
    for j, tube in enumerate(tubes):
        for _ in range(200):
            p = rng.uniform(z_lo[j] - 0.01, z_hi[j] + 0.01)
            inside = np.all((p + tube.vertices >= z_lo[j]) & (p + tube.vertices <= z_hi[j]))
            assert inside == bool(np.all((p >= tz_lo[j]) & (p <= tz_hi[j])))
            u = rng.uniform(v_lo[j] - 1, v_hi[j] + 1)
            shifted = u + tube.vertices @ k[j]
            assert bool(np.all((shifted >= v_lo[j]) & (shifted <= v_hi[j]))) == bool(
                tv_lo[j] <= u <= tv_hi[j]
            )


def test_mismatch_is_zero_on_the_nominal_model():
    dt = 1e-3
    t = np.arange(50) * dt
    nu = np.tile(np.sin(t)[:, None], (1, 7))
    q, dq = np.zeros((50, 7)), np.zeros((50, 7))
    for k in range(49):
        q[k + 1] = q[k] + dt * dq[k] + 0.5 * dt * dt * nu[k]
        dq[k + 1] = dq[k] + dt * nu[k]
    assert np.abs(mismatch(q, dq, nu, dt)).max() < 1e-15


def test_degenerate_and_oversized_tubes():
    with pytest.raises(InputError, match="collinear"):
        joint_tubes(np.zeros((10, 7, 2)))
    tubes = joint_tubes(_samples() * 1e4)
    with pytest.raises(
        InputError, match="larger than the constraint sets: nothing is left of joint 1"
    ):
        tightened(
            tubes,
            np.ones((7, 2)),
            np.full((7, 2), -0.01),
            np.full((7, 2), 0.01),
            np.full(7, -1.0),
            np.full(7, 1.0),
        )
