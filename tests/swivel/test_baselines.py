"""The Jacobian and discomfort-index baselines, checked against direct computations."""

import numpy as np
import pytest

from marsecli.angles import wrap
from marsecli.errors import MarseError
from marsecli.robot.compiled_kinematics import mdh_table
from marsecli.robot.hik import swivel_angle
from marsecli.robot.kinematics import (
    elbow_position,
    euler_to_rotation,
    forward_kinematics,
    position_jacobian,
    wrist_position,
)
from marsecli.swivel.compiled import _discomfort as compiled_discomfort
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


def _newton_reference(arm, q, target, gain=0.01, tolerance=1e-15, iterations=30):
    """The Newton–Raphson of (3.39)–(3.41) on the batched kinematics, step by step."""
    for _ in range(iterations):
        error = target - wrist_position(arm, q)
        if np.linalg.norm(error) < tolerance:
            break
        jac = position_jacobian(arm, q)
        q = q + gain * jac.T @ np.linalg.solve(jac @ jac.T, error)
    return q


def _descent_reference(arm, weights, h, psi, step=0.1, tolerance=1e-6, iterations=30, delta=1e-6):
    """The descent (3.46) on the batched discomfort (3.42), step by step."""
    pair = np.broadcast_to(h, (2, 6))
    for _ in range(iterations):
        try:
            lo, hi = discomfort(arm, weights, pair, np.array([psi - delta, psi + delta]))
        except MarseError:
            break
        move = step * (hi - lo) / (2 * delta)
        psi = float(wrap(psi - move))
        if abs(move) < tolerance:
            break
    return psi


def test_compiled_jacobian_equals_the_batched_kinematics(arm):
    """Each call of the compiled Newton–Raphson gives the posture and swivel angle the same
    algorithm on the batched kinematics gives from the same start, to 1e-12, along a sequence of
    reachable targets (each warm-started from the previous solution)."""
    jac = JacobianIK(arm)
    for row in _targets(arm, 300, seed=11):
        q = _newton_reference(arm, jac.q14, row[:3])
        psi = swivel_angle(arm.shoulder, elbow_position(arm, q), wrist_position(arm, q))
        assert jac.swivel(row) == pytest.approx(float(psi), abs=1e-12)
        np.testing.assert_allclose(jac.q14, q, atol=1e-12, rtol=0)


def test_compiled_descent_equals_the_batched_discomfort(arm):
    """The compiled discomfort equals (3.42) on the batched HIK to 1e-12 (relative), and each
    call of the compiled descent gives what the same algorithm gives from the same start, with
    unreachable targets among them (which stop it where it is). The descent's f' is a central
    difference over ±1e-6 rad: one rounding of f (2e-16 |f|, |f| < 10 here) moves a step
    α_ψ f' by up to 1e-10, so over at most 30 steps of a converging descent (the weights scaled
    as the tuning scales them, α_ψ f'' < 1; with larger weights the iteration oscillates and
    amplifies any rounding) the descents agree to 3e-9, not to the last bit."""
    h = _targets(arm, 300, seed=11)
    psi = np.random.default_rng(2).uniform(-1.5, 0.5, len(h))
    table, weights, q = mdh_table(arm), TRUE.as_vector(), np.empty(7)
    values = discomfort(arm, TRUE, h, psi)
    assert np.all(np.abs(values) < 10)
    compiled = [
        compiled_discomfort(table, weights, row[:3], euler_to_rotation(*row[3:]), angle, q)
        for row, angle in zip(h, psi, strict=True)
    ]
    np.testing.assert_allclose(compiled, values, rtol=1e-12, atol=0)
    h[::50, :3] *= 3.0  # beyond the arm's reach
    tuned = DiscomfortWeights.from_vector(np.r_[0.2 * weights[:9], weights[9]])
    dis = DiscomfortIK(arm, tuned)
    for row in h:
        expected = _descent_reference(arm, tuned, row, dis.psi)
        assert abs(dis.swivel(row) - expected) <= 30 * 1e-10
