"""Facts of the Kinect v2 skeleton (Kinect for Windows SDK 2.0) shared by synthesis and ingest."""

import numpy as np

__all__ = [
    "ARM_JOINTS",
    "CAMERA_FROM_BODY",
    "INFERRED",
    "JOINT_NAMES",
    "NOT_TRACKED",
    "TRACKED",
    "arm_joint_indices",
]

#: ``JointType`` order of the SDK.
JOINT_NAMES = (
    "SpineBase", "SpineMid", "Neck", "Head", "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
    "ShoulderRight", "ElbowRight", "WristRight", "HandRight", "HipLeft", "KneeLeft", "AnkleLeft",
    "FootLeft", "HipRight", "KneeRight", "AnkleRight", "FootRight", "SpineShoulder",
    "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight",
)  # fmt: skip
NOT_TRACKED, INFERRED, TRACKED = 0, 1, 2
#: The joints of one arm that ingest needs, in this order.
ARM_JOINTS = ("Shoulder", "Elbow", "Wrist", "Hand")

#: Rotation from the body frame (x forward, y right, z down: the robot base frame's axes) to the
#: camera frame of a sensor the subject faces (docs/robot.md): x_cam = y₀, y_cam = −z₀, z_cam = −x₀.
CAMERA_FROM_BODY = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])


def arm_joint_indices(arm: str) -> tuple[int, ...]:
    """Indices of Shoulder, Elbow, Wrist, Hand of the ``"right"`` or ``"left"`` arm."""
    side = arm.capitalize()
    return tuple(JOINT_NAMES.index(f"{joint}{side}") for joint in ARM_JOINTS)
