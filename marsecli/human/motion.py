"""Natural arm motions of a synthetic subject, sampled finely in time.

A motion is a sequence of waypoint postures joined by rest-to-rest quintic segments in joint space
(2.42). These nominal postures give the wrist path and the hand frame; the elbow's swivel then
follows the subject's :class:`SwivelPolicy` plus motor noise. The joint angles come from the
human-like IK (3.17)–(3.30) on the subject's own arm, so every posture is exactly consistent with
its wrist, hand and swivel. Positions are in a body frame with
the base frame's axes (x forward, y right, z down) and the shoulder at the origin.

Motions:

* ``reaching`` — the thesis's data collection (§3.4.1): random reaches that combine elbow
  flexion/extension with shoulder internal/external rotation, waypoint postures drawn at random,
  resampled when the natural range of motion would be left;
* ``pick-and-place``, ``diagonal-reaching``, ``elbow-flexion`` — the three test motions of
  Fig. 3.11, from fixed waypoint postures (listed in :data:`TEST_MOTIONS`).
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError, MarseError
from marsecli.human.anthropometry import Subject, human_arm
from marsecli.human.swivel_policy import SwivelPolicy, ou_noise
from marsecli.robot.arm import Arm
from marsecli.robot.hik import hik, limit_excess, swivel_angle
from marsecli.robot.kinematics import forward_kinematics, link_transforms
from marsecli.trajectories import quintic

__all__ = [
    "MOTIONS",
    "TEST_MOTIONS",
    "Z_TO_X",
    "ArmMotion",
    "Step",
    "generate_motion",
    "scripted_motion",
    "segment_frames",
]

#: Waypoint postures (deg, robot joint coordinates) and segment durations (s) of the test motions.
#: Each stays at least 5 deg inside the chapter-3 exercise limits with a peak speed of at most
#: 80 % of the velocity limit, the margin a tracking controller needs (the thesis gives no
#: numbers for Fig. 3.11's motions).
TEST_MOTIONS: dict[str, tuple[tuple[tuple[float, ...], ...], tuple[float, ...]]] = {
    "pick-and-place": (
        (
            (30, 35, -20, 80, 0, 0, 0),
            (20, 65, -10, 45, 10, 0, 10),
            (30, 70, -15, 75, 20, 0, 0),
            (60, 60, -35, 60, 30, -5, 10),
            (55, 50, -30, 40, 20, 0, 20),
            (30, 35, -20, 80, 0, 0, 0),
        ),
        (1.6, 1.0, 1.6, 1.0, 1.8),
    ),
    "diagonal-reaching": (
        (
            (65, 25, 0, 30, 0, 0, 0),
            (15, 105, -40, 45, -20, 0, 10),
            (65, 25, 0, 30, 0, 0, 0),
            (15, 105, -40, 45, -20, 0, 10),
            (65, 25, 0, 30, 0, 0, 0),
        ),
        (2.0, 2.0, 2.0, 2.0),
    ),
    "elbow-flexion": (
        (
            (40, 20, -20, 10, 0, 0, 0),
            (40, 25, -20, 110, 10, 0, 0),
            (40, 20, -20, 10, 0, 0, 0),
            (40, 25, -20, 110, 10, 0, 0),
            (40, 20, -20, 10, 0, 0, 0),
        ),
        (2.5, 2.5, 2.5, 2.5),
    ),
}
MOTIONS = ("reaching", *TEST_MOTIONS)

#: Ranges (deg) of the random waypoint postures of ``reaching``.
_REACH_LOW = (0, 20, -60, 10, -60, -20, -30)
_REACH_HIGH = (90, 110, 40, 115, 60, 15, 40)
#: First postures tried before a reaching motion is given up: some admit no reach that stays
#: inside the subject's range of motion.
_STARTS = 20
#: Postures drawn for a first one the arm holds inside its range of motion (about 85 % do).
_POSTURES = 1000
# Columns that turn a link frame (z along the segment) into a segment frame with x along it.
Z_TO_X = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


@dataclass(frozen=True)
class ArmMotion:
    """A sampled motion of a subject's arm (body frame, shoulder at the origin).

    Attributes
    ----------
    t
        Times, shape ``(T,)``, s.
    q
        Joint angles in the robot's joint coordinates, shape ``(T, 7)``, rad.
    elbow, wrist, hand
        Positions, shape ``(T, 3)``, m (the hand point at the hand length along κ).
    rotation
        Hand frame (frame 7), shape ``(T, 3, 3)``; its x axis is the hand direction κ.
    psi
        Swivel angle actually taken (policy + motor noise), shape ``(T,)``, rad.
    psi_policy
        The policy's noise-free swivel angle, shape ``(T,)``, rad.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    elbow: NDArray[np.float64]
    wrist: NDArray[np.float64]
    hand: NDArray[np.float64]
    rotation: NDArray[np.float64]
    psi: NDArray[np.float64]
    psi_policy: NDArray[np.float64]


def segment_frames(arm: Arm, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Upper-arm and forearm orientations, each ``(..., 3, 3)``, with x along the segment
    (shoulder → elbow, elbow → wrist): the convention of (5.11) and (5.14). The forearm frame is
    that of the proximal forearm (the ulna), which pronation (q₅) does not turn: where the
    thesis's forearm armband sits, so that pronation is left to the EMG estimator ((5.20))."""
    frames = link_transforms(arm, q)
    ulna = np.array(q, float, copy=True)
    ulna[..., 4] = 0.0
    return frames[..., 2, :3, :3] @ Z_TO_X, link_transforms(arm, ulna)[..., 4, :3, :3] @ Z_TO_X


def _joint_path(start: tuple, end: tuple, duration: float, rate: float) -> NDArray[np.float64]:
    """Nominal postures along a rest-to-rest quintic in joint space, ``(n, 7)`` rad."""
    n = max(round(duration * rate), 2)
    q, _, _ = quintic(np.radians(start), np.radians(end), 0.0, duration).evaluate(
        np.arange(n) / rate
    )
    return q


def generate_motion(
    subject: Subject,
    motion: str,
    rng: np.random.Generator,
    *,
    duration: float = 60.0,
    rate: float = 100.0,
    policy: SwivelPolicy | None = None,
) -> ArmMotion:
    """Sample ``motion`` (one of :data:`MOTIONS`) for ``subject`` at ``rate`` Hz.

    ``duration`` applies to ``reaching`` (the test motions have their own length). The subject's
    swivel policy is drawn from ``rng`` unless given.
    """
    if motion not in MOTIONS:
        raise InputError(f"unknown motion '{motion}'; choose one of {', '.join(MOTIONS)}")
    arm = human_arm(subject)
    policy = policy or SwivelPolicy.for_subject(rng, arm.d_e + arm.d_w)
    if motion == "reaching":
        paths = _reaches(arm, policy, rng, duration, rate)
    else:
        paths = []
        postures, spans = TEST_MOTIONS[motion]
        for start, end, span in zip(postures[:-1], postures[1:], spans, strict=True):
            paths.append(_joint_path(start, end, span, rate))
    nominal = forward_kinematics(arm, np.concatenate(paths))
    wrist, rotation = nominal.wrist, nominal.rotation
    t = np.arange(len(wrist)) / rate
    psi_policy = policy(wrist, rotation[:, :, 0])
    psi = psi_policy + ou_noise(rng, len(t), 1.0 / rate)
    q = hik(arm, wrist, rotation, psi)
    if motion != "reaching":
        excess = limit_excess(q, arm.limits()).max()
        if excess > 0:
            raise MarseError(
                f"motion '{motion}' leaves the natural range of motion of {subject.name} by "
                f"{np.degrees(excess):.1f} deg"
            )
    pose = forward_kinematics(arm, q)
    hand = pose.wrist + subject.length("hand") * pose.rotation[:, :, 0]
    return ArmMotion(t, q, pose.elbow, pose.wrist, hand, pose.rotation, psi, psi_policy)


def _reaches(
    arm: Arm, policy: SwivelPolicy, rng: np.random.Generator, duration: float, rate: float
) -> list[NDArray[np.float64]]:
    """The nominal joint paths of ``reaching``, until ``duration`` (s): reaches from posture to
    random posture, each inside the range of motion (:func:`_fits`). The first posture is one
    the arm can hold inside it (:func:`_start`), drawn again if no reach leaves it; from a later
    posture that no reach leaves the arm goes back the way it came (the last reach reversed,
    which fits as it did), so the walk never ends in a dead end."""
    current, starts = _start(arm, policy, rng), 1
    paths: list[NDArray[np.float64]] = []
    came_from: tuple[tuple[float, ...], float] = (current, 0.0)  # the last reach's start, span
    total = 0.0
    while total < duration:
        reach = _reach(arm, policy, rng, current, rate)
        if reach is None and not paths:
            if starts == _STARTS:
                raise MarseError("could not draw a reach inside the natural range of motion")
            current, starts = _start(arm, policy, rng), starts + 1
            continue
        if reach is None:  # a dead end: back along the last reach
            (target, span), path = came_from, paths[-1][::-1]
        else:
            target, span, path = reach
        paths.append(path)
        came_from = (current, span)
        current, total = target, total + span
    return paths


def _start(arm: Arm, policy: SwivelPolicy, rng: np.random.Generator) -> tuple[float, ...]:
    """A first posture of ``reaching`` (deg) that the arm, with the policy's swivel, holds inside
    its range of motion (up to :data:`_POSTURES` drawn)."""
    for _ in range(_POSTURES):
        posture = _posture(rng)
        if _fits(arm, policy, np.radians([posture, posture])):
            return posture
    raise MarseError("could not draw a posture inside the natural range of motion")


def _reach(
    arm: Arm, policy: SwivelPolicy, rng: np.random.Generator, start: tuple, rate: float
) -> tuple[tuple[float, ...], float, NDArray[np.float64]] | None:
    """A reach from ``start`` (deg) to a random posture over a random span that fits (its
    target, span in s, and nominal path), up to 200 drawn; None if none does."""
    for _ in range(200):
        target = _posture(rng)
        span = float(rng.uniform(0.8, 2.0))
        path = _joint_path(start, target, span, rate)
        if _fits(arm, policy, path):
            return target, span, path
    return None


def _posture(rng: np.random.Generator) -> tuple[float, ...]:
    """A random waypoint posture of ``reaching`` (deg)."""
    return tuple(float(v) for v in rng.uniform(_REACH_LOW, _REACH_HIGH))


def _fits(arm: Arm, policy: SwivelPolicy, nominal: NDArray[np.float64]) -> bool:
    """Whether a nominal joint path, once the policy sets its swivel, stays reachable, smooth and
    inside the range of motion with 8° of margin for the motor noise."""
    pose = forward_kinematics(arm, nominal)
    try:
        q = hik(arm, pose.wrist, pose.rotation, policy(pose.wrist, pose.rotation[:, :, 0]))
    except MarseError:
        return False
    margin = np.radians(8.0)
    inside = np.all(q >= np.asarray(arm.limits().lower) + margin) and np.all(
        q <= np.asarray(arm.limits().upper) - margin
    )
    return bool(inside and np.abs(np.diff(q, axis=0)).max() < 0.2)


@dataclass(frozen=True)
class Step:
    """One step of a scripted motion: move to ``posture`` (deg) in ``move`` s, hold for the rest
    of ``duration`` s; ``label`` names the wrist movement performed (a name of
    :data:`~marsecli.wrist.emg.MOVEMENTS`)."""

    duration: float
    posture: tuple[float, ...]
    label: str
    move: float = 0.4


def scripted_motion(
    subject: Subject, steps: list[Step], rate: float
) -> tuple[ArmMotion, NDArray[np.float64], list[str]]:
    """Sample a scripted joint-space motion; return it with each step's start time and label.

    Postures move by rest-to-rest quintics (2.42); the swivel is whatever the posture gives.
    """
    arm = human_arm(subject)
    current = steps[0].posture
    parts, starts, labels, clock = [], [], [], 0.0
    for step in steps:
        if not 0 < step.move <= step.duration:
            raise InputError("a step must move in a positive time no longer than the step")
        moving = _joint_path(current, step.posture, step.move, rate)
        hold = np.repeat(
            np.radians(step.posture)[None], max(round((step.duration - step.move) * rate), 0), 0
        )
        parts += [moving, hold]
        starts.append(clock)
        labels.append(step.label)
        clock += len(moving) / rate + len(hold) / rate
        current = step.posture
    q = np.concatenate(parts)
    pose = forward_kinematics(arm, q)
    excess = limit_excess(q, arm.limits()).max()
    if excess > 1e-9:
        raise MarseError(
            f"scripted motion leaves the natural range of motion by {np.degrees(excess):.1f} deg"
        )
    hand = pose.wrist + subject.length("hand") * pose.rotation[:, :, 0]
    psi = swivel_angle(pose.shoulder, pose.elbow, pose.wrist, undefined=0.0)
    motion = ArmMotion(
        np.arange(len(q)) / rate, q, pose.elbow, pose.wrist, hand, pose.rotation, psi, psi
    )
    return motion, np.asarray(starts), labels
