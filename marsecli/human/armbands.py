"""Human forward kinematics from two armbands (5.10)–(5.16), after a calibration pose (Fig. 5.3).

Each armband reports its orientation R = R_W R_seg R_mount in its own world frame W (z up,
against gravity; heading unknown) for the segment frame R_seg (x along the segment, in the
robot's base axes: x forward, y right, z down) and the armband's mounting R_mount (unknown).

Calibration: the recording starts with the arm extended to the front, still (the first
:data:`CALIBRATION_S` seconds), where the segment frames are known (:func:`front_frames`). There
both segments point forward, so the armbands' mean x axis, levelled, gives the heading of W;
then R_W = R_z(heading)·B (B the base → gravity-up axes) and each mounting follows as
R_mount = R_seg,frontᵀ R_Wᵀ R_front. Afterwards R_seg = R_Wᵀ R R_mountᵀ.

Forward kinematics (5.11)–(5.16), shoulder-relative: E = d_e·x_upper, W = E + d_w·x_forearm, and
R_f the forearm's frame, with the robot's segment lengths d_e, d_w (T5.3), so that the measured
directions map onto the exoskeleton's links.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from marsecli.errors import InputError
from marsecli.human.mirror import mirror_frame
from marsecli.human.motion import segment_frames
from marsecli.robot.arm import Arm

__all__ = [
    "BODY_TO_WORLD",
    "CALIBRATION_S",
    "FRONT_Q",
    "ArmbandRecording",
    "Calibration",
    "arm_points",
    "calibrate",
    "front_frames",
    "segment_orientations",
]


@dataclass(frozen=True)
class ArmbandRecording:
    """A recording of one arm by two armbands, as the mirror loop reads it: both segments'
    orientations on one clock, and the forearm's EMG on its own.

    Attributes
    ----------
    name
        The recording, for messages.
    imu_t
        ``(M,)`` the orientations' common clock, s.
    quat
        ``upperarm`` and ``forearm``: unit quaternions ``(M, 4)`` (x, y, z, w) on ``imu_t``.
    emg
        ``(N, 8)`` the forearm's raw EMG, counts.
    emg_t
        ``(N,)`` its sample times, s (the clock of ``imu_t``).
    emg_starts
        The first sample of each stretch of EMG without a gap.
    emg_rate
        The EMG's samples per second, Hz.
    """

    name: str
    imu_t: NDArray
    quat: dict[str, NDArray]
    emg: NDArray
    emg_t: NDArray
    emg_starts: NDArray
    emg_rate: float


#: Base frame (x forward, y right, z down) to a gravity-up world frame with heading 0.
BODY_TO_WORLD = np.diag([1.0, -1.0, -1.0])
#: The calibration pose (Fig. 5.3): shoulder flexed 90°, the arm straight to the front (rad).
FRONT_Q = np.radians([0.0, 90.0, 0.0, 0.0, 0.0, 0.0, 0.0])
#: Seconds of the recording's start held in the calibration pose.
CALIBRATION_S = 1.0
_STILL_DEG = 3.0


@dataclass(frozen=True)
class Calibration:
    """The armbands' world frame (base axes → W) and each armband's mounting."""

    world: NDArray
    mount: dict[str, NDArray]


def front_frames(arm: Arm, side: str) -> dict[str, NDArray]:
    """The segment frames of the calibration pose for the ``side`` ("left" or "right") arm."""
    frames = segment_frames(arm, FRONT_Q)
    if side == "left":
        frames = tuple(mirror_frame(f) for f in frames)
    return dict(zip(("upperarm", "forearm"), frames, strict=True))


def calibrate(quat: dict[str, NDArray], front: dict[str, NDArray]) -> Calibration:
    """The calibration from each armband's quaternions (n, 4) (x, y, z, w) in the still
    calibration pose and that pose's segment frames ``front``."""
    mean = {}
    for band, q in quat.items():
        rotations = Rotation.from_quat(q)
        centre = rotations.mean()
        spread = np.degrees((centre.inv() * rotations).magnitude().max())
        if spread > _STILL_DEG:
            raise InputError(
                f"the {band} armband turns by {spread:.1f} deg in the first {CALIBRATION_S:g} s; "
                "a recording must start with the arm still, extended to the front (Fig. 5.3)"
            )
        mean[band] = centre.as_matrix()
    forward = sum(m[:, 0] for m in mean.values())
    heading = float(np.arctan2(forward[1], forward[0]))
    world = Rotation.from_euler("z", heading).as_matrix() @ BODY_TO_WORLD
    mount = {band: front[band].T @ world.T @ m for band, m in mean.items()}
    return Calibration(world, mount)


def segment_orientations(calibration: Calibration, quat: dict[str, NDArray]) -> dict[str, NDArray]:
    """Each segment's frame (n, 3, 3) in the base axes from its armband's quaternions."""
    return {
        band: calibration.world.T @ Rotation.from_quat(q).as_matrix() @ calibration.mount[band].T
        for band, q in quat.items()
    }


def arm_points(upper: NDArray, forearm: NDArray, d_e: float, d_w: float) -> tuple[NDArray, NDArray]:
    """Shoulder-relative elbow E and wrist W (n, 3) of (5.11)–(5.16)."""
    elbow = d_e * upper[..., :, 0]
    return elbow, elbow + d_w * forearm[..., :, 0]
