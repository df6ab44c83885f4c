"""Forward kinematics of the ETS-MARSE structure, batched over configurations.

Implements the chain (3.1)–(3.3), the closed-form shoulder, elbow and wrist positions
(3.7)–(3.9), the ZYX Euler orientation (3.24) and its inverse, and the positional Jacobian of the
wrist with respect to the first four joints (3.41). Every function takes joint angles of shape
``(..., 7)`` (or ``(..., 4)`` where stated) and returns arrays with the same leading shape.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.mdh import mdh_transform, rot_x, rot_y, rot_z

__all__ = [
    "ArmPose",
    "elbow_position",
    "euler_to_rotation",
    "forward_kinematics",
    "link_transforms",
    "position_jacobian",
    "rotation_to_euler",
    "wrist_position",
]


@dataclass(frozen=True)
class ArmPose:
    """Key points of the arm in the base frame, m, and the wrist orientation.

    Attributes
    ----------
    shoulder, elbow, wrist
        Positions s, e, w, shape ``(..., 3)``.
    rotation
        Orientation of frame 7 in the base frame, ``0_7R``, shape ``(..., 3, 3)``.
    """

    shoulder: NDArray[np.float64]
    elbow: NDArray[np.float64]
    wrist: NDArray[np.float64]
    rotation: NDArray[np.float64]


def _joints(q: ArrayLike, n: int = N_JOINTS) -> NDArray[np.float64]:
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (n,):
        raise ValueError(f"joint angles need a last axis of length {n}, got shape {q.shape}")
    return q


def link_transforms(arm: Arm, q: ArrayLike) -> NDArray[np.float64]:
    """Transforms of every link frame in the base frame, ``0_iT`` for i = 1…7 (3.3).

    Parameters
    ----------
    q
        Joint angles, shape ``(..., 7)``, rad.

    Returns
    -------
    ndarray, shape ``(..., 7, 4, 4)``
    """
    q = _joints(q)
    out = np.empty(q.shape + (4, 4))
    pose = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4))
    for i in range(N_JOINTS):
        step = mdh_transform(arm.alpha[i], arm.a[i], q[..., i] + arm.theta_offset[i], arm.d[i])
        pose = pose @ step
        out[..., i, :, :] = pose
    return out


def elbow_position(arm: Arm, q: ArrayLike) -> NDArray[np.float64]:
    """Elbow position e of (3.8), shape ``(..., 3)``, m; uses only q₁, q₂."""
    q = np.asarray(q, dtype=float)
    c1, s1, c2, s2 = np.cos(q[..., 0]), np.sin(q[..., 0]), np.cos(q[..., 1]), np.sin(q[..., 1])
    return np.stack([arm.d_e * c1 * s2, arm.d_e * s1 * s2, arm.d_s + arm.d_e * c2], -1)


def wrist_position(arm: Arm, q: ArrayLike) -> NDArray[np.float64]:
    """Wrist position w of (3.9), shape ``(..., 3)``, m; uses only q₁…q₄."""
    q = np.asarray(q, dtype=float)
    c1, c2, c3, c4 = (np.cos(q[..., i]) for i in range(4))
    s1, s2, s3, s4 = (np.sin(q[..., i]) for i in range(4))
    de, dw = arm.d_e, arm.d_w
    return np.stack(
        [
            -dw * (s4 * (-c1 * c2 * c3 + s1 * s3) - c1 * s2 * c4) + de * c1 * s2,
            dw * (s4 * (c1 * s3 + s1 * c2 * c3) + s1 * s2 * c4) + de * s1 * s2,
            arm.d_s + dw * (c2 * c4 - s2 * c3 * s4) + de * c2,
        ],
        -1,
    )


def forward_kinematics(arm: Arm, q: ArrayLike) -> ArmPose:
    """Shoulder, elbow and wrist positions (3.7)–(3.9) and the wrist frame (3.3).

    Parameters
    ----------
    q
        Joint angles, shape ``(..., 7)``, rad.
    """
    q = _joints(q)
    frames = link_transforms(arm, q)
    shoulder = np.broadcast_to(arm.shoulder, q.shape[:-1] + (3,)).copy()
    return ArmPose(
        shoulder=shoulder,
        elbow=elbow_position(arm, q),
        wrist=wrist_position(arm, q),
        rotation=frames[..., 6, :3, :3],
    )


def position_jacobian(arm: Arm, q: ArrayLike) -> NDArray[np.float64]:
    """Jacobian ∂w/∂θ₁…θ₄ of the wrist position (3.41), shape ``(..., 3, 4)``.

    Computed geometrically: column i is ``z_i × (w − p_i)`` with ``z_i`` and ``p_i`` the axis and
    origin of joint i in the base frame (every joint is revolute about its own z).

    Parameters
    ----------
    q
        Joint angles, shape ``(..., 4)`` or ``(..., 7)`` (only the first four are used), rad.
    """
    q = np.asarray(q, dtype=float)
    q7 = np.zeros(q.shape[:-1] + (N_JOINTS,))
    q7[..., :4] = q[..., :4]
    frames = link_transforms(arm, q7)
    wrist = frames[..., 4, :3, 3]
    axes = frames[..., :4, :3, 2]
    origins = frames[..., :4, :3, 3]
    return np.swapaxes(np.cross(axes, wrist[..., None, :] - origins), -1, -2)


def euler_to_rotation(alpha: ArrayLike, beta: ArrayLike, gamma: ArrayLike) -> NDArray[np.float64]:
    """Orientation ``O_d = R_z(γ) R_y(β) R_x(α)`` of (3.24), shape ``S + (3, 3)``."""
    return (
        rot_z(np.asarray(gamma, float))
        @ rot_y(np.asarray(beta, float))
        @ rot_x(np.asarray(alpha, float))
    )


def rotation_to_euler(rotation: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`euler_to_rotation`: angles ``(α, β, γ)``, shape ``S + (3,)``, rad.

    Uses ZYX extraction (the inverse of (2.3)) with β in [−π/2, π/2]; at β = ±π/2 (gimbal lock)
    α is set to 0 and γ absorbs the rotation.
    """
    r = np.asarray(rotation, dtype=float)
    cos_beta = np.hypot(r[..., 0, 0], r[..., 1, 0])
    beta = np.arctan2(-r[..., 2, 0], cos_beta)
    regular = cos_beta > 1e-12
    alpha = np.where(regular, np.arctan2(r[..., 2, 1], r[..., 2, 2]), 0.0)
    gamma = np.where(
        regular,
        np.arctan2(r[..., 1, 0], r[..., 0, 0]),
        np.arctan2(-r[..., 0, 1], r[..., 1, 1]),
    )
    return np.stack([alpha, beta, gamma], -1)
