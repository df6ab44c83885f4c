"""Kinect v2 skeletons → swivel-angle training data in the robot base frame (§3.4.1).

From the raw frames of one arm (:func:`~marsecli.ingest.kinect_read.read_kinect`, any layout of
docs/formats.md), per frame:

1. drops the frame if one of them is NotTracked (or Inferred, unless accepted), counting it;
2. maps camera space to the base frame with the default rotation of docs/robot.md (x₀ = −z_cam,
   y₀ = x_cam, z₀ = −y_cam) or a calibration, translating the measured shoulder onto the robot's
   shoulder point s = (0, 0, d_s); a left arm is mirrored across the sagittal plane (y₀ → −y₀) so
   that it looks like the right arm the robot is built for;
3. measures the swivel angle ψ (3.31)–(3.34) from shoulder, elbow and wrist — a property of the
   posture, independent of the person's segment lengths — and the elbow flexion angle;
4. builds the robot's wrist target that keeps the person's posture: along the person's
   shoulder→wrist direction, at the distance the robot's d_e and d_w give for the person's elbow
   flexion, so that HIK(w, o, ψ) on the robot reproduces arm plane, elbow angle and hand direction;
5. takes o from (3.35) with the measured wrist and hand, and h = [w, o];
6. discards frames whose HIK posture (joints 1–4) leaves the joint limits (Fig. 3.1: the chapter-3
   exercise limits by default), counting them. Joints 5–7 are not checked: (3.35) gives an input
   feature built from the hand direction, not a frame the robot's wrist should reach.

"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import MarseError
from marsecli.ingest.kinect_read import KinectFrames
from marsecli.ingest.kinect_sdk import CAMERA_FROM_BODY, INFERRED, NOT_TRACKED
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.hik import hik, kinect_orientation, limit_excess, swivel_angle
from marsecli.robot.kinematics import euler_to_rotation

__all__ = ["KinectSet", "process_frames"]


@dataclass(frozen=True)
class KinectSet:
    """Ingested swivel data in the robot base frame (see module docstring); arrays per kept frame.

    ``counts`` holds frames read, dropped as NotTracked or Inferred, discarded outside the joint
    limits, and kept; ``split`` maps ``train``/``val``/``test`` to frame indices.
    """

    t: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    elbow: NDArray[np.float64]
    wrist: NDArray[np.float64]
    hand: NDArray[np.float64]
    psi: NDArray[np.float64]
    flexion: NDArray[np.float64]
    target: NDArray[np.float64]
    o: NDArray[np.float64]
    q: NDArray[np.float64]
    line: NDArray[np.int64]
    counts: dict[str, int]


def process_frames(
    frames: KinectFrames,
    robot: Arm,
    *,
    arm: str = "right",
    accept_inferred: bool = False,
    camera_rotation: NDArray[np.float64] | None = None,
    limits: str = "exercise",
) -> KinectSet:
    """Steps 1–6 of the module docstring on raw frames."""
    state = frames.state
    untracked = np.any(state == NOT_TRACKED, axis=1)
    inferred = ~untracked & np.any(state == INFERRED, axis=1)
    keep = ~untracked & (~inferred if not accept_inferred else np.ones_like(inferred))
    counts = {
        "frames_read": len(frames.t),
        "dropped_not_tracked": int(untracked.sum()),
        "dropped_inferred": int(0 if accept_inferred else inferred.sum()),
        "kept_inferred": int(inferred.sum() if accept_inferred else 0),
    }
    rotation = CAMERA_FROM_BODY.T if camera_rotation is None else np.asarray(camera_rotation, float)
    cam = frames.positions[keep]
    base = (cam - cam[:, :1]) @ rotation.T + robot.shoulder
    if arm == "left":
        base[..., 1] = 2 * robot.shoulder[1] - base[..., 1]
    s, e, w, m = (base[:, k] for k in range(4))
    t = frames.t[keep]
    try:
        psi = swivel_angle(s, e, w)
    except MarseError as exc:
        line = frames.lines[np.flatnonzero(keep)[exc.index]] if len(frames.lines) else "?"
        raise type(exc)(f"line {line} (t = {t[exc.index]:.3f} s): {exc}") from None
    upper, fore = e - s, w - e
    cos_flex = np.sum(upper * fore, -1) / (
        np.linalg.norm(upper, axis=-1) * np.linalg.norm(fore, axis=-1)
    )
    flexion = np.arccos(np.clip(cos_flex, -1.0, 1.0))
    reach = np.sqrt(robot.d_e**2 + robot.d_w**2 + 2 * robot.d_e * robot.d_w * np.cos(flexion))
    direction = (w - s) / np.linalg.norm(w - s, axis=-1)[:, None]
    target = robot.shoulder + reach[:, None] * direction
    o = kinect_orientation(w, m)
    if not len(t):
        q = np.empty((0, N_JOINTS))
    else:
        q = hik(robot, target, euler_to_rotation(*o.T), psi)
    inside = limit_excess(q, robot.limits(limits))[:, :4].max(-1) <= 1e-12
    counts["discarded_outside_limits"] = int((~inside).sum())
    counts["kept"] = int(inside.sum())
    pick = inside
    return KinectSet(
        t=t[pick],
        shoulder=s[pick],
        elbow=e[pick],
        wrist=w[pick],
        hand=m[pick],
        psi=psi[pick],
        flexion=flexion[pick],
        target=target[pick],
        o=o[pick],
        q=q[pick],
        line=frames.lines[keep][pick],
        counts=counts,
    )
