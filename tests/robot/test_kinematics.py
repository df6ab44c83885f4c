"""Forward kinematics: closed forms (3.8)-(3.9) against the chain (3.3) and Pinocchio."""

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import approx_fprime

from marsecli.robot.kinematics import (
    elbow_position,
    euler_to_rotation,
    forward_kinematics,
    link_transforms,
    position_jacobian,
    rotation_to_euler,
    wrist_position,
)
from marsecli.robot.model import build_model


def test_closed_form_equals_chain(arm, q_inside):
    frames = link_transforms(arm, q_inside)
    np.testing.assert_allclose(
        frames[:, 0, :3, 3], np.broadcast_to(arm.shoulder, (len(q_inside), 3)), atol=1e-15
    )
    np.testing.assert_allclose(frames[:, 2, :3, 3], elbow_position(arm, q_inside), atol=1e-14)
    np.testing.assert_allclose(frames[:, 6, :3, 3], wrist_position(arm, q_inside), atol=1e-14)


def test_wrist_equals_pinocchio_frame(arm, q_inside):
    model = build_model(arm)
    data = model.createData()
    frame = model.getFrameId("wrist")
    pose = forward_kinematics(arm, q_inside[:300])
    for k, q in enumerate(q_inside[:300]):
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(data.oMf[frame].translation, pose.wrist[k], atol=1e-14)
        np.testing.assert_allclose(data.oMf[frame].rotation, pose.rotation[k], atol=1e-14)


def test_conventions_of_the_base_frame(arm):
    """docs/robot.md: q2 = 90° puts the elbow forward (+x0); with q1 = 90°, to the right (+y0)."""
    forward = elbow_position(arm, [0, np.pi / 2, 0, 0, 0, 0, 0])
    right = elbow_position(arm, [np.pi / 2, np.pi / 2, 0, 0, 0, 0, 0])
    hanging = wrist_position(arm, np.zeros(7))
    np.testing.assert_allclose(forward, [arm.d_e, 0, arm.d_s], atol=1e-15)
    np.testing.assert_allclose(right, [0, arm.d_e, arm.d_s], atol=1e-15)
    np.testing.assert_allclose(hanging, [0, 0, arm.d_s + arm.d_e + arm.d_w], atol=1e-15)


def test_jacobian_matches_finite_differences(arm, q_inside):
    jac = position_jacobian(arm, q_inside[:50])
    for k, q in enumerate(q_inside[:50]):
        for row in range(3):
            numeric = approx_fprime(q[:4], lambda x, r=row: wrist_position(arm, x)[r], 1e-7)
            np.testing.assert_allclose(jac[k, row], numeric, atol=2e-6)


def test_jacobian_matches_pinocchio(arm, q_inside):
    model = build_model(arm)
    data = model.createData()
    frame = model.getFrameId("wrist")
    jac = position_jacobian(arm, q_inside[:100])
    for k, q in enumerate(q_inside[:100]):
        full = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(jac[k], full[:3, :4], atol=1e-13)


def test_euler_round_trip_and_order():
    rng = np.random.default_rng(3)
    angles = np.column_stack(
        [
            rng.uniform(-np.pi, np.pi, 2000),
            rng.uniform(-1.5, 1.5, 2000),
            rng.uniform(-np.pi, np.pi, 2000),
        ]
    )
    rot = euler_to_rotation(*angles.T)
    np.testing.assert_allclose(rotation_to_euler(rot), angles, atol=1e-12)
    # (3.24): O_d = Rz(gamma) Ry(beta) Rx(alpha); a pure alpha turns about x only.
    np.testing.assert_allclose(euler_to_rotation(0.3, 0, 0)[:, 0], [1, 0, 0], atol=1e-15)


@pytest.mark.parametrize("bad", [np.zeros(6), np.zeros((3, 8))])
def test_wrong_joint_count_is_refused(arm, bad):
    with pytest.raises(ValueError, match="last axis of length 7"):
        link_transforms(arm, bad)
