"""Trial references: the rest posture, the infinity exercise without a start-up spike, and
task-space references whose preferred swivel angle leaves the joint limits (projected, or
refused where the projection would leap between feasible bands)."""

import re

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.sim.references import make_reference
from marsecli.stages.trial_config import trial_reference


def test_rest_holds_a_posture(arm):
    reference = make_reference(arm, "rest")
    assert len(reference.q) == 3001
    assert np.ptp(reference.q, 0).max() == 0 and not reference.dq.any() and not reference.ddq.any()


def test_infinity_is_a_smooth_closed_path(arm):
    """The exercise closes on itself, so its spline is periodic: no clamped end forcing q̇ = 0
    onto a moving path (which put ~10² rad/s² spikes at the start)."""
    reference = make_reference(arm, "infinity")
    np.testing.assert_allclose(reference.q[0], reference.q[-1], atol=1e-9)
    np.testing.assert_allclose(reference.dq[0], reference.dq[-1], atol=1e-6)
    assert np.abs(reference.ddq).max() < 5.0
    assert np.abs(reference.dq[0]).max() > 0.1  # it is moving at the start


def _write_targets(path, t, pose, psi):
    """A task-space CSV (docs/commands.md, ik) of wrist poses with a preferred swivel column."""
    from marsecli.robot.kinematics import rotation_to_euler

    euler = rotation_to_euler(pose.rotation)
    rows = [
        ",".join(repr(float(v)) for v in (t[i], *pose.wrist[i], *euler[i], psi[i]))
        for i in range(len(t))
    ]
    path.write_text("t,wx,wy,wz,alpha,beta,gamma,psi\n" + "\n".join(rows) + "\n")


def test_a_task_space_swivel_outside_the_limits_is_projected(arm, tmp_path):
    """A slow reach inside the exercise limits, its preferred ψ bumped 1.5 rad away mid-way so
    that the HIK at it leaves them (joints 3 and 6): the reference stays inside the limits,
    every sample 1e-3 rad in, and at the targets' times its FK is the targets to 1e-9."""
    from marsecli.robot.hik import check_joint_limits, hik, limit_excess, swivel_angle
    from marsecli.robot.kinematics import forward_kinematics

    box = arm.limits("exercise")
    t = np.arange(0.0, 3.0 + 1e-9, 0.02)
    s = 0.5 - 0.5 * np.cos(np.pi * t / t[-1])
    a, b = np.radians([30, 60, 20, 80, 10, 0, 10.0]), np.radians([50, 80, -10, 60, -20, 5, 20.0])
    pose = forward_kinematics(arm, a + s[:, None] * (b - a))
    psi = swivel_angle(arm.shoulder, pose.elbow, pose.wrist) + 1.5 * np.sin(np.pi * t / t[-1]) ** 2
    outside = np.any(limit_excess(hik(arm, pose.wrist, pose.rotation, psi), box) > 0, -1)
    assert 20 < outside.sum() < len(t)  # the preference leaves the limits for a stretch
    path = tmp_path / "reach.csv"
    _write_targets(path, t, pose, psi)
    reference = trial_reference(arm, str(path))
    check_joint_limits(reference.q, box)
    lower, upper = np.asarray(box.lower), np.asarray(box.upper)
    knots = np.rint(t / reference.dt).astype(int)
    q = reference.q[knots]
    assert np.all(q >= lower + 1e-3 - 1e-9) and np.all(q <= upper - 1e-3 + 1e-9)
    got = forward_kinematics(arm, q)
    np.testing.assert_allclose(got.wrist, pose.wrist, atol=1e-9)
    np.testing.assert_allclose(got.rotation, pose.rotation, atol=1e-9)
    # Where the preference is feasible the reference takes it: the projection moves only ψ.
    used = swivel_angle(arm.shoulder, got.elbow, got.wrist)
    np.testing.assert_allclose(used[~outside][[0, -1]], psi[~outside][[0, -1]], atol=1e-9)
    assert np.all(np.abs(used[outside] - psi[outside]) > 1e-3)


def test_a_task_space_swivel_crossing_a_gap_is_refused_by_time_and_size(arm, tmp_path):
    """A wrist pose held still whose feasible set (workspace limits) is two arcs, the preferred
    ψ sweeping from the middle of one to the middle of the other through the gap: the
    projection would leap across the gap where the nearer arc changes, and the reference is
    refused naming that time and the leap's size (the gap, 1e-3 rad narrower arcs each side)."""
    from marsecli.robot.arm import JointLimits
    from marsecli.robot.feasible import MARGIN, feasible_swivel
    from marsecli.robot.kinematics import forward_kinematics

    q = np.radians([88.0, 75.1, -21.7, 94.9, 63.5, -21.0, -35.0])
    pose = forward_kinematics(arm, q)
    box = arm.limits("workspace")
    inner = JointLimits(
        "inner", tuple(v + 1e-3 for v in box.lower), tuple(v - 1e-3 for v in box.upper)
    )
    sets = feasible_swivel(arm, pose.wrist[None], pose.rotation[None], inner)
    (a0, a1), (b0, b1) = sets.arcs(0)
    psi = np.linspace(0.5 * (a0 + a1), 0.5 * (b0 + b1), 41)
    t = 0.05 * np.arange(len(psi))
    k = int(np.flatnonzero(psi > 0.5 * (a1 + b0))[0])  # the first target nearer the far arc
    held = forward_kinematics(arm, np.repeat(q[None], len(t), 0))
    path = tmp_path / "gap.csv"
    _write_targets(path, t, held, psi)
    size = b0 - a1 + 2 * MARGIN
    message = (
        f"jumps between feasible bands at t = {t[k]:.3f} s (by {size:.3f} rad, 1 jumps in all)"
    )
    with pytest.raises(InputError, match=re.escape(message)):
        trial_reference(arm, str(path), limits="workspace")


def test_a_reference_leaves_a_limit_it_rested_on_without_a_corner(arm, tmp_path):
    """The infinity exercise at 1 kHz with a swivel angle of -20 deg throughout: the HIK at it
    leaves the exercise limits over stretches, where ψ is projected and a joint rests on its
    limit. A projection alone leaves that limit with a corner (a velocity jump, which the spline
    made an acceleration of 3·10^2 rad/s^2 at one sample here, and the controllers' feedforward
    a torque spike): the shift is smoothed and the reference's acceleration stays within that of
    the exercise's own motion, and inside the limits."""
    from marsecli.robot.hik import check_joint_limits
    from marsecli.targets import write_targets
    from marsecli.trajectories import TaskTrajectory, infinity_exercise

    t = np.arange(0.0, 8.0 + 1e-9, 0.001)
    task = infinity_exercise(t)
    path = tmp_path / "infinity.csv"
    write_targets(path, TaskTrajectory(t, task.wrist, task.euler, np.full(len(t), -0.35)))
    projected = trial_reference(arm, str(path))
    free = make_reference(arm, "infinity")  # the exercise inside its limits, ψ = -10 deg
    check_joint_limits(projected.q, arm.limits("exercise"))
    assert np.abs(projected.ddq).max() < 10 * np.abs(free.ddq).max()
    assert np.abs(projected.ddq).max() < 50.0  # rad/s^2
