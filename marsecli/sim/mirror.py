"""Mirror therapy (§5.3): a two-armband recording of the healthy left arm → joint angles of the
exoskeleton on the right arm.

1. Calibrate on the recording's first second, the arm still and extended to the front, and
   read each segment's frame from its armband (:mod:`marsecli.human.armbands`).
2. Human forward kinematics (5.11)–(5.16) with the robot's segment lengths: elbow E, wrist W,
   forearm frame R_f (shoulder-relative).
3. Reflect them across the sagittal plane onto the right side (:mod:`marsecli.human.mirror`).
4. The wrist: the forearm EMG streamed through the CNN and the admittance filter (5.19)
   (:class:`~marsecli.wrist.stream.WristStream`) gives δ, held from one window to the next;
   the hand frame O from R_f and δ (5.20).
5. Human-type inverse kinematics (§5.3.3–5.3.4, :func:`human_type_ik`): θ₁, θ₂, θ₄ from E and
   W ((5.21), (5.24): the geometry of (3.19)–(3.23)), θ₃ from the upper arm's frame, θ₅…θ₇
   from O ((5.25)–(5.31)); c₆ ≥ 0 is taken, so |θ₆| ≤ π/2 (Remark 1).
6. Where that posture leaves the robot's joint limits (:func:`project_mirrored`; the trial's
   reference applies it after its low-pass filter,
   :func:`~marsecli.sim.references.mirror_reference`), the swivel angle ψ (3.31) — the elbow's
   turn about the shoulder–wrist axis, the one freedom the wrist pose leaves — is projected
   onto the feasible set of the posture's wrist pose (:mod:`marsecli.robot.feasible`), along
   the stream: the wrist goes where the mirrored arm puts it with the same orientation, the
   elbow as near the mirrored one as the limits allow. A wrist pose without a feasible ψ (out
   of the robot's reach, or an impossible orientation) is refused with its time and reason.

The joint angles come at the armbands' common 50 Hz clock
(:func:`~marsecli.ingest.myo.common_orientations`), the EMG on its own sample clock, streamed
segment by segment; :func:`mirror_joints` also returns them delayed
by the Myo's transport latency (50 ms, §5.5.4), which is what the controller receives.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import UnreachableError
from marsecli.human.armbands import (
    CALIBRATION_S,
    ArmbandRecording,
    arm_points,
    calibrate,
    front_frames,
    segment_orientations,
)
from marsecli.human.mirror import mirror_frame, mirror_point
from marsecli.human.motion import Z_TO_X, segment_frames
from marsecli.robot.arm import N_JOINTS, Arm, JointLimits
from marsecli.robot.feasible import MARGIN, REASONS, feasible_swivel, project_path
from marsecli.robot.hik import hik, limit_excess, orientation_joints, position_joints, swivel_angle
from marsecli.robot.kinematics import elbow_position, link_transforms, wrist_position
from marsecli.robot.mdh import rot_x
from marsecli.wrist.cnn import WristCnn
from marsecli.wrist.estimator import wrist_orientation
from marsecli.wrist.stream import WristStream

__all__ = [
    "LATENCY_S",
    "MirrorMotion",
    "MirrorSwivel",
    "hand_frame",
    "human_type_ik",
    "humeral_rotation",
    "mirror_joints",
    "project_mirrored",
]

#: The Myo's transport latency to the real-time controller (§5.5.4), s.
LATENCY_S = 0.05


@dataclass(frozen=True)
class MirrorSwivel:
    """Where the mirror loop's IK moved the swivel angle to keep the joints inside ``limits``.

    Attributes
    ----------
    limits
        Name of the joint limits kept.
    psi
        ψ (3.31) of the mirrored posture, ``(n,)`` rad.
    shift
        ψ used minus ``psi``, ``(n,)`` rad: 0 where the mirrored posture is inside the limits.
    jump
        Discontinuity of ψ arriving at each sample, ``(n,)`` rad (signed, 0 when none): the
        projected ψ left the feasible band of the previous sample for one not connected to it
        (:func:`~marsecli.robot.feasible.project_path`).
    projected
        ``(n,)`` booleans: the mirrored posture left the limits and ψ was projected.
    excess
        How far the mirrored posture was beyond the limits, per joint, ``(n, 7)`` rad.
    """

    limits: str
    psi: NDArray
    shift: NDArray
    jump: NDArray
    projected: NDArray
    excess: NDArray

    def summary(self, t: NDArray) -> dict:
        """The projections by name at sample times ``t`` (s): share and count of projected
        samples, their time spans, the joints the mirrored posture left (largest excess, deg),
        the largest shift of ψ and the discontinuities (count; time and size of the first 20)."""
        moved = np.flatnonzero(self.projected)
        edges = np.flatnonzero(np.diff(np.r_[0, self.projected.astype(np.int8), 0]))
        pairs = zip(edges[::2], edges[1::2], strict=True)
        spans = [[float(t[a]), float(t[b - 1])] for a, b in pairs]
        worst = self.excess.max(0) if len(self.excess) else np.zeros(N_JOINTS)
        k = int(np.argmax(np.abs(self.shift))) if len(moved) else None
        jumps = np.flatnonzero(self.jump)
        return {
            "limits": self.limits,
            "samples": len(self.psi),
            "projected": len(moved),
            "projected_share": len(moved) / max(len(self.psi), 1),
            "projected_spans_s": spans,
            "joints_left": {
                f"q{j + 1}": float(np.degrees(worst[j])) for j in np.flatnonzero(worst > 0)
            },
            "max_shift_rad": 0.0 if k is None else float(abs(self.shift[k])),
            "max_shift_t_s": None if k is None else float(t[k]),
            "discontinuities": len(jumps),
            "jumps": [{"t_s": float(t[j]), "size_rad": float(self.jump[j])} for j in jumps[:20]],
        }


@dataclass(frozen=True)
class MirrorMotion:
    """The right arm's joint angles (n, 7) at times t (s from the recording's start), the wrist
    angles δ (n, 3) and movement classes (n,) behind them, the latency to apply, and where the
    swivel angle was projected to keep the joints inside the limits (None: not asked for)."""

    t: NDArray
    q: NDArray
    delta: NDArray
    classes: NDArray
    latency: float
    swivel: MirrorSwivel | None = None


def hand_frame(arm: Arm, forearm: NDArray, delta: NDArray) -> NDArray:
    """Frame 7's orientation (…, 3, 3) for the forearm (ulna) frame and wrist angles δ: (5.20)
    followed by the constant turn from the forearm convention to the robot's frame 7."""
    zero = np.zeros(N_JOINTS)
    offset = segment_frames(arm, zero)[1].T @ link_transforms(arm, zero)[6, :3, :3]
    return wrist_orientation(forearm, delta) @ offset


def humeral_rotation(arm: Arm, q12: NDArray, upper: NDArray) -> NDArray:
    """θ₃ (…,) that turns the upper arm's frame to ``upper`` (…, 3, 3; x along the segment)
    given θ₁, θ₂ (…, 2): frame 3 = frame 2 · R_x(α₂)R_z(θ₃ + offset₃)."""
    q = np.zeros(q12.shape[:-1] + (N_JOINTS,))
    q[..., :2] = q12
    r02 = link_transforms(arm, q)[..., 1, :3, :3]
    turn = rot_x(arm.alpha[2]).T @ np.swapaxes(r02, -1, -2) @ upper @ Z_TO_X.T
    return np.arctan2(turn[..., 1, 0], turn[..., 0, 0]) - arm.theta_offset[2]


def human_type_ik(
    arm: Arm, elbow: NDArray, wrist: NDArray, hand: NDArray, upper: NDArray
) -> NDArray:
    """θ₁…θ₇ (…, 7) from the elbow and wrist positions (base frame), the upper arm's frame and
    frame 7's orientation: θ₁, θ₂ (5.21) and θ₄ (5.24) from E and W, θ₃ from the upper arm's
    frame — (5.23) reads it from W, which is singular when the elbow is straight, as in the
    calibration pose; both agree elsewhere — and θ₅…θ₇ (5.25)–(5.31) from O."""
    q14 = position_joints(arm, elbow, wrist)
    q14[..., 2] = humeral_rotation(arm, q14[..., :2], upper)
    return np.concatenate([q14, orientation_joints(arm, q14, hand)], -1)


def project_mirrored(
    arm: Arm, q: NDArray, t: NDArray, limits: JointLimits, margin: float = MARGIN
) -> tuple[NDArray, MirrorSwivel]:
    """Mirrored postures with the swivel angle projected where they leave ``limits``.

    Each posture q of :func:`human_type_ik` puts the wrist at w = FK(q) (3.9) with frame 7 at
    O = FK(q) and the elbow at ψ (3.31) about the shoulder–wrist axis; it is exactly the HIK
    (3.17)–(3.30) of (w, O, ψ). Where q leaves the limits, ψ moves to the feasible set of (w, O)
    (``margin`` rad inside an arc), in order along the stream with a step between unconnected
    arcs flagged as a jump (:func:`~marsecli.robot.feasible.project_path`), and the posture is
    the HIK at the projected ψ: the same wrist pose, the elbow moved. Postures inside the limits
    are kept as they are.

    Parameters
    ----------
    q
        Mirrored postures, ``(n, 7)`` rad.
    t
        Their times, ``(n,)`` s (to name a refused sample).
    limits
        The joint limits to keep.

    Returns
    -------
    q, swivel
        The postures, ``(n, 7)`` rad, and where ψ was projected.

    Raises
    ------
    UnreachableError
        A mirrored posture outside the limits whose wrist pose has no feasible ψ, named by its
        time and reason (its index in ``index``).
    """
    q = np.asarray(q, float)
    excess = limit_excess(q, limits)
    outside = np.any(excess > 0, -1)
    n = len(q)
    wrist = wrist_position(arm, q)
    psi = swivel_angle(arm.shoulder, elbow_position(arm, q), wrist, undefined=0.0)
    zero = np.zeros(n)
    if not np.any(outside):
        return q, MirrorSwivel(limits.name, psi, zero, zero.copy(), outside, excess)
    rotation = link_transforms(arm, q)[:, 6, :3, :3]
    sets = feasible_swivel(arm, wrist, rotation, limits)
    lost = outside & sets.empty
    if np.any(lost):
        i = int(np.flatnonzero(lost)[0])
        raise UnreachableError(
            f"the mirrored pose at t = {t[i]:.2f} s (from the recording's start) leaves the "
            f"joint limits and no swivel angle brings it back: {sets.why(i)} (unreachable, "
            f"{REASONS[int(sets.reason[i])]}; {int(lost.sum())} samples in all); keep the "
            "healthy arm's motion within the robot's range, or choose wider limits ([trial] "
            "limits in the config)",
            index=i,
        )
    path = project_path(sets, psi, margin=margin)
    out = q.copy()
    out[outside] = hik(arm, wrist[outside], rotation[outside], path.psi[outside])
    shift = np.where(outside, path.shift, 0.0)
    # A jump of the projection only: into, within or out of a projected stretch.
    near = outside | np.r_[False, outside[:-1]]
    jump = np.where(near, path.jump, 0.0)
    return out, MirrorSwivel(limits.name, psi, shift, jump, outside, excess)


def mirror_joints(
    arm: Arm,
    recording: ArmbandRecording,
    cnn: WristCnn,
    pair: str,
    window: int,
    step: int,
    limits: JointLimits | None = None,
    margin: float = MARGIN,
) -> MirrorMotion:
    """The right arm's joints mirroring a left arm's ``recording`` (module docstring); with
    ``limits`` the swivel angle is projected where the mirrored posture leaves them
    (:func:`project_mirrored`, ``margin`` rad inside)."""
    t = recording.imu_t - recording.imu_t[0]
    still = t < CALIBRATION_S
    calibration = calibrate(
        {band: q[still] for band, q in recording.quat.items()}, front_frames(arm, "left")
    )
    frames = segment_orientations(calibration, recording.quat)
    elbow, wrist = arm_points(frames["upperarm"], frames["forearm"], arm.d_e, arm.d_w)
    shoulder = np.asarray(arm.shoulder, float)
    elbow, wrist = shoulder + mirror_point(elbow), shoulder + mirror_point(wrist)
    upper, forearm = mirror_frame(frames["upperarm"]), mirror_frame(frames["forearm"])
    emg, emg_t = recording.emg, recording.emg_t
    # The forearm EMG streamed segment by segment (no window spans a gap in the recording), the
    # admittance filter carried across; window k (k ≥ 1; the first primes the pair) of a
    # segment starting at sample a ends at sample a + window − 1 + k·step.
    ends_list, class_list, delta_list, admittance = [], [], [], None
    starts = recording.emg_starts
    for a, b in zip(starts, np.r_[starts[1:], len(emg)], strict=True):
        stream = WristStream(cnn, pair, window, step, recording.emg_rate)
        if admittance is not None:
            stream.filter = admittance
        classes, delta = stream.push(emg[a:b])
        admittance = stream.filter
        class_list.append(classes)
        delta_list.append(delta)
        ends_list.append(emg_t[a + window - 1 + step * (1 + np.arange(len(classes)))])
    classes, delta = np.concatenate(class_list), np.concatenate(delta_list)
    ends = np.concatenate(ends_list) - recording.imu_t[0]
    held = np.searchsorted(ends, t, side="right") - 1  # the latest window done by then
    at = np.where(held >= 0, held, 0)
    d = np.where((held >= 0)[:, None], delta[at], 0.0)
    c = np.where(held >= 0, classes[at], 0)
    q = human_type_ik(arm, elbow, wrist, hand_frame(arm, forearm, d), upper)
    if limits is None:
        return MirrorMotion(t, q, d, c, LATENCY_S)
    q, swivel = project_mirrored(arm, q, t, limits, margin)
    return MirrorMotion(t, q, d, c, LATENCY_S, swivel)
