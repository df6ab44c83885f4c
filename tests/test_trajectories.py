"""Polynomial segments meet their boundary conditions; the infinity exercise fits the limits."""

import numpy as np
import pytest

from marsecli.errors import InputError, JointLimitError
from marsecli.robot.kinematics import forward_kinematics
from marsecli.trajectories import (
    INFINITY_AS_PUBLISHED,
    InfinityExercise,
    cubic,
    infinity_exercise,
    piecewise,
    quintic,
    task_to_joint,
)

CASES = [
    (0.0, 2 * np.pi, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0),
    (0.3, -1.2, 1.0, 3.5, 0.4, -0.7, 2.0, -3.0),
    (
        [0.1, 0.2, 0.3],
        [1.0, -1.0, 0.5],
        0.5,
        0.9,
        [0.0, 1.0, -2.0],
        [3.0, 0.0, 1.0],
        [1.0, 2.0, 3.0],
        [0.0, -5.0, 4.0],
    ),
]


@pytest.mark.parametrize("case", CASES)
def test_quintic_boundary_conditions(case):
    q0, q1, t0, t1, v0, v1, a0, a1 = case
    pos, vel, acc = quintic(q0, q1, t0, t1, v0, v1, a0, a1).evaluate([t0, t1])
    for got, want in ((pos, (q0, q1)), (vel, (v0, v1)), (acc, (a0, a1))):
        np.testing.assert_allclose(got, np.broadcast_arrays(*map(np.atleast_1d, want)), atol=1e-10)


@pytest.mark.parametrize("case", CASES)
def test_cubic_boundary_conditions(case):
    q0, q1, t0, t1, v0, v1, _, _ = case
    pos, vel, _ = cubic(q0, q1, t0, t1, v0, v1).evaluate([t0, t1])
    np.testing.assert_allclose(pos, np.broadcast_arrays(*map(np.atleast_1d, (q0, q1))), atol=1e-10)
    np.testing.assert_allclose(vel, np.broadcast_arrays(*map(np.atleast_1d, (v0, v1))), atol=1e-10)


def test_derivatives_match_finite_differences():
    poly = quintic(0.3, -1.2, 1.0, 3.5, 0.4, -0.7, 2.0, -3.0)
    t = np.linspace(1.0, 3.5, 2001)
    pos, vel, acc = poly.evaluate(t)
    np.testing.assert_allclose(np.gradient(pos[:, 0], t)[1:-1], vel[1:-1, 0], atol=1e-5)
    np.testing.assert_allclose(np.gradient(vel[:, 0], t)[1:-1], acc[1:-1, 0], atol=1e-4)


def test_piecewise_rest_to_rest_through_waypoints():
    times, points = [0.0, 2.0, 4.0], [[0.0], [2 * np.pi], [0.0]]  # the example of Fig. 2.8
    pos, vel, acc = piecewise(times, points, np.array(times), order=5)
    np.testing.assert_allclose(pos[:, 0], [0.0, 2 * np.pi, 0.0], atol=1e-12)
    np.testing.assert_allclose(vel, 0.0, atol=1e-12)
    np.testing.assert_allclose(acc, 0.0, atol=1e-12)
    with pytest.raises(InputError, match="increase strictly"):
        piecewise([0.0, 0.0], [[0.0], [1.0]], [0.0])


def test_segment_must_have_positive_duration():
    with pytest.raises(InputError, match="end after it starts"):
        quintic(0, 1, 2.0, 2.0)


def test_infinity_shape_and_period(arm):
    t = np.linspace(0, 8, 801)
    traj = infinity_exercise(t, InfinityExercise(period=8.0))
    np.testing.assert_allclose(traj.wrist[0], traj.wrist[-1], atol=1e-12)
    # x spans (1/8)cos(pi/5)*2, y spans +-1/8.
    assert np.ptp(traj.wrist[:, 0]) == pytest.approx(0.25 * np.cos(np.pi / 5), rel=1e-6)
    assert np.ptp(traj.wrist[:, 1]) == pytest.approx(0.25, rel=1e-3)


def test_default_infinity_fits_the_workspace_and_retraces(arm):
    traj = infinity_exercise(np.linspace(0, 16, 4001))
    q = task_to_joint(arm, traj, limits_name="workspace")
    pose = forward_kinematics(arm, q)
    assert np.abs(pose.wrist - traj.wrist).max() < 1e-9


def test_published_infinity_leaves_the_workspace(arm):
    """docs/deviations.md: for every constant swivel angle, (2.44) as placed breaks q1 or q3."""
    t = np.linspace(0, 8, 801)
    for psi in np.radians(np.arange(-60, 61, 5)):
        exercise = InfinityExercise(period=8.0, offset=INFINITY_AS_PUBLISHED.offset, psi=psi)
        with pytest.raises(JointLimitError, match=r"joint [13] "):
            task_to_joint(arm, infinity_exercise(t, exercise), limits_name="workspace")
