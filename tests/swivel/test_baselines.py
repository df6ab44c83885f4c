"""The Jacobian and discomfort-index baselines, checked against direct computations."""

import numpy as np
import pytest

from marsecli.robot.hik import swivel_angle
from marsecli.robot.kinematics import euler_to_rotation, forward_kinematics, wrist_position
from marsecli.swivel.discomfort import GRID, DiscomfortIK, DiscomfortWeights, discomfort
from marsecli.swivel.discomfort_tuning import tune_discomfort
from marsecli.swivel.jacobian import JacobianIK

TRUE = DiscomfortWeights((1.0, 0.5, 2.0, 0.3, 0.2, 1.0, 0.1), 0.05, 3.0, -0.8)


def _targets(arm, n, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(
        np.radians([10, 30, -40, 30, -20, -10, -20]),
        np.radians([60, 90, 20, 100, 20, 10, 20]),
        (n, 7),
    )
    pose = forward_kinematics(arm, q)
    euler = np.column_stack([np.full(n, np.pi), rng.uniform(-0.3, 0.3, (n, 2))])
    return np.column_stack([pose.wrist, euler])


def test_jacobian_newton_step_reaches_the_target(arm):
    """With a full step (α_w = 1) Newton–Raphson with J⁺ (3.40) converges to the target."""
    target = wrist_position(arm, np.radians([30, 60, -20, 70, 0, 0, 0]))
    solver = JacobianIK(arm, gain=1.0, tolerance=1e-13, max_iterations=50)
    q = solver.solve(target)
    assert np.linalg.norm(wrist_position(arm, q) - target) < 1e-12
    solver.reset()
    np.testing.assert_allclose(solver.q14, np.radians([5, 5, 0, 90]))


def test_jacobian_with_the_thesis_gain_moves_towards_the_target(arm):
    target = wrist_position(arm, np.radians([30, 60, -20, 70, 0, 0, 0]))
    solver = JacobianIK(arm)
    errors = []
    for _ in range(5):
        errors.append(np.linalg.norm(wrist_position(arm, solver.solve(target)) - target))
    assert np.all(np.diff(errors) < 0)
    rotation = euler_to_rotation(np.pi, 0.1, 0.1)
    q = solver.joints(target, rotation)
    np.testing.assert_allclose(forward_kinematics(arm, q).rotation, rotation, atol=1e-9)


def test_discomfort_matches_its_definition(arm):
    h = _targets(arm, 1)[0]
    psi = -0.4
    from marsecli.robot.hik import hik

    q = hik(arm, h[:3], euler_to_rotation(*h[3:]), psi)
    theta_m = np.radians([5, 5, 0, 90, 0, 0, 0])
    direct = (
        np.dot(TRUE.e1, (q - theta_m) ** 2)
        + TRUE.e2 * 5.0 * 9.81 * -(arm.d_s + arm.d_e * np.cos(q[1]))
        + TRUE.e3 * (TRUE.psi_n - psi) ** 2
    )
    assert discomfort(arm, TRUE, h, psi) == pytest.approx(direct, rel=1e-12)


def test_online_descent_finds_the_minimum(arm):
    h = _targets(arm, 5, seed=3)
    for row in h:
        values = discomfort(arm, TRUE, np.broadcast_to(row, (len(GRID), 6)), GRID)
        best = GRID[np.argmin(values)]
        solver = DiscomfortIK(arm, TRUE, step=0.05, max_iterations=3000)
        solver.psi = best + 0.05
        assert solver.swivel(row) == pytest.approx(best, abs=np.radians(2.0))


def test_tuning_recovers_a_known_index(arm):
    """Swivel angles chosen by a known discomfort index are fitted far better than a constant."""
    h = _targets(arm, 160, seed=5)
    grid_h = np.broadcast_to(h[:, None], (len(h), len(GRID), 6))
    psi = GRID[np.argmin(discomfort(arm, TRUE, grid_h, GRID), 1)]
    weights, info = tune_discomfort(
        arm, h[:120], psi[:120], h[120:], psi[120:], np.random.default_rng(0)
    )
    spread = np.sqrt(
        np.mean(np.angle(np.exp(1j * (psi - np.angle(np.mean(np.exp(1j * psi)))))) ** 2)
    )
    assert info["validation_rms"] < 0.5 * spread
    estimate = GRID[np.argmin(discomfort(arm, weights, grid_h[120:], GRID), 1)]
    assert np.sqrt(np.mean(np.angle(np.exp(1j * (estimate - psi[120:]))) ** 2)) == pytest.approx(
        info["validation_rms"], abs=1e-9
    )


def test_jacobian_swivel_is_read_off_its_posture(arm):
    target = wrist_position(arm, np.radians([30, 60, -20, 70, 0, 0, 0]))
    solver = JacobianIK(arm, gain=1.0, tolerance=1e-13, max_iterations=50)
    psi = solver.swivel(np.r_[target, np.pi, 0.0, 0.0])
    q = solver.q14
    pose = forward_kinematics(arm, np.r_[q, 0, 0, 0])
    assert psi == pytest.approx(float(swivel_angle(pose.shoulder, pose.elbow, pose.wrist)))
