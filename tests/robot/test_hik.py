"""Human-like IK by the swivel angle (3.10)-(3.35): round trips and the errors it raises."""

import numpy as np
import pytest

from marsecli.errors import InputError, JointLimitError, UnreachableError
from marsecli.robot.hik import (
    check_joint_limits,
    elbow_on_circle,
    hik,
    kinect_orientation,
    swivel_angle,
    swivel_circle,
)
from marsecli.robot.kinematics import euler_to_rotation, forward_kinematics


def test_fk_of_hik_reproduces_the_target(arm, q_inside):
    pose = forward_kinematics(arm, q_inside)
    psi = swivel_angle(pose.shoulder, pose.elbow, pose.wrist)
    q = hik(arm, pose.wrist, pose.rotation, psi, arm.limits("workspace"))
    back = forward_kinematics(arm, q)
    assert np.abs(back.wrist - pose.wrist).max() < 1e-9
    assert np.abs(back.rotation - pose.rotation).max() < 1e-9
    # Inside T4.1 the branch choice of (3.20), (3.23), (3.30) recovers the configuration itself.
    assert np.abs(q - q_inside).max() < 1e-8


def test_swivel_of_elbow_on_circle_is_psi(arm, q_inside):
    wrist = forward_kinematics(arm, q_inside).wrist
    psi = np.random.default_rng(11).uniform(-np.pi + 1e-3, np.pi - 1e-3, len(wrist))
    circle = swivel_circle(arm, wrist)
    elbow = elbow_on_circle(circle, psi)
    np.testing.assert_allclose(np.linalg.norm(elbow - arm.shoulder, axis=-1), arm.d_e, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(wrist - elbow, axis=-1), arm.d_w, atol=1e-12)
    got = swivel_angle(np.broadcast_to(arm.shoulder, wrist.shape), elbow, wrist)
    assert np.abs(np.angle(np.exp(1j * (got - psi)))).max() < 1e-9


def test_swivel_matches_the_published_triple_products(arm, q_inside):
    """(3.33)-(3.34) written out literally give the same angle as our dot-product form."""
    pose = forward_kinematics(arm, q_inside[:500])
    s, e, w = pose.shoulder, pose.elbow, pose.wrist
    circle = swivel_circle(arm, w)
    eta, u, v = circle.eta, circle.u, circle.v
    up = (e - circle.center) / np.linalg.norm(e - circle.center, axis=-1)[:, None]
    ex, ey, ez = eta.T
    ux, uy, uz = u.T
    vx, vy, vz = v.T
    px, py, pz = up.T
    s_psi = ex * pz * uy - ey * pz * ux - ex * py * uz + ez * py * ux + ey * px * uz - ez * px * uy
    c_psi = ex * pz * vy - ey * pz * vx - ex * py * vz + ez * py * vx + ey * px * vz - ez * px * vy
    d_psi = ex * uy * vz - ex * uz * vy - ey * ux * vz + ey * uz * vx + ez * ux * vy - ez * uy * vx
    literal = np.arctan2(s_psi / d_psi, -c_psi / d_psi)
    np.testing.assert_allclose(swivel_angle(s, e, w), literal, atol=1e-12)


def test_chapter_two_convention_is_the_mirror(arm, q_inside):
    """(2.23)-(2.28): axis from wrist to shoulder, reference -z_a; its angle is -psi."""
    pose = forward_kinematics(arm, q_inside[:500])
    s, e, w = pose.shoulder, pose.elbow, pose.wrist
    z_sw = (s - w) / np.linalg.norm(s - w, axis=-1)[:, None]
    z_a = np.array([0.0, 0.0, -1.0])
    x_sw = -z_a + (z_sw @ z_a)[:, None] * z_sw
    x_sw /= np.linalg.norm(x_sw, axis=-1)[:, None]
    y_sw = np.cross(z_sw, x_sw)
    rel = e - s
    phi = np.arctan2(np.sum(rel * y_sw, -1), np.sum(rel * x_sw, -1))
    psi = swivel_angle(s, e, w)
    assert np.abs(np.angle(np.exp(1j * (phi + psi)))).max() < 1e-9


def test_natural_right_elbow_has_negative_swivel(arm):
    """Wrist in front of the shoulder, elbow out to the right (+y0): psi < 0 (docs/robot.md)."""
    s = arm.shoulder
    w = s + np.array([0.4, 0.0, 0.0])
    e = s + np.array([0.2, 0.1, 0.05])
    assert swivel_angle(s, e, w) < 0


def test_unreachable_and_singular_targets(arm):
    rot = np.broadcast_to(np.eye(3), (3, 3, 3))
    far = np.array([[0.3, 0.1, 0.3], [0.9, 0.0, 0.2], [0.3, 0.0, 0.3]])
    with pytest.raises(UnreachableError, match="reaches") as info:
        hik(arm, far, rot, np.zeros(3))
    assert info.value.index == 1
    near = np.array([[0.0, 0.01, arm.d_s + 0.005]])
    with pytest.raises(UnreachableError, match="closer than the folded arm"):
        hik(arm, near, rot[:1], np.zeros(1))
    below = np.array([[0.0, 0.0, arm.d_s + 0.4]])
    with pytest.raises(UnreachableError, match="vertical axis through the shoulder"):
        hik(arm, below, rot[:1], np.zeros(1))
    with pytest.raises(InputError, match="NaN"):
        hik(arm, np.array([[np.nan, 0, 0.3]]), rot[:1], np.zeros(1))


def test_joint_limit_error_names_joint_and_amount(arm):
    q = np.zeros((2, 7))
    q[1, 3] = np.radians(130.0)
    with pytest.raises(JointLimitError, match=r"joint 4 = 130.00 deg is 10.00 deg outside") as info:
        check_joint_limits(q, arm.limits("workspace"))
    assert info.value.index == 1


def test_swivel_undefined_value_on_the_vertical(arm):
    s = arm.shoulder[None]
    w = s + [[0.0, 0.0, 0.5]]
    e = s + [[0.0, 0.0, 0.25]]
    with pytest.raises(UnreachableError):
        swivel_angle(s, e, w)
    assert swivel_angle(s, e, w, undefined=0.0)[0] == 0.0


def test_kinect_orientation_as_published():
    """(3.35): gamma from the hand direction's azimuth, beta from its x-z angle, alpha = pi."""
    wrist = np.array([[0.3, 0.1, 0.3]])
    hand = wrist + [[0.06, 0.06, 0.0]]
    alpha, beta, gamma = kinect_orientation(wrist, hand)[0]
    assert alpha == pytest.approx(np.pi)
    assert gamma == pytest.approx(np.pi / 4)
    assert beta == pytest.approx(0.0)
    with pytest.raises(InputError, match="coincide"):
        kinect_orientation(wrist, wrist)


def test_hik_on_a_given_orientation(arm):
    """The wrist frame reaches an orientation built from Euler angles (3.24)."""
    rot = euler_to_rotation(np.pi, np.radians(5), np.radians(5))
    w = np.array([0.35, 0.15, 0.35])
    q = hik(arm, w, rot, np.radians(-10))
    pose = forward_kinematics(arm, q)
    np.testing.assert_allclose(pose.wrist, w, atol=1e-12)
    np.testing.assert_allclose(pose.rotation, rot, atol=1e-12)
