"""Visual geometry of the exoskeleton and its wearer, from the arm description (pure numerics).

Every body is a primitive (cylinder, sphere or box) fixed in one mDH link frame i (0 for the
base), placed by a constant transform in that frame; the link frames themselves move with the
joints, ``0_iT`` of (3.3) (:func:`marsecli.robot.kinematics.link_transforms`). Along the chain
(T3.1): frame 1 sits at the shoulder, d_s past the base along z₀; frame 3 at the elbow, d_e along
z₃ from the shoulder; frame 5 at the wrist, d_w along z₅ from the elbow; frames 2, 4, 6 and 7
share those origins. The exoskeleton is drawn as thin bars along these segments, an actuator
along each joint axis and a cuff around each limb; the wearer's upper arm, forearm and hand as
cylinders whose lengths are the robot's links (the cuffs align the person's joints with the
robot's, as in :mod:`marsecli.sim.wearer`) and whose radii are those of a uniform cylinder of
the subject's segment mass at tissue density.
"""

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.human.anthropometry import Subject
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.kinematics import link_transforms

__all__ = [
    "ALARM_COLOURS",
    "ROBOT_COLOUR",
    "TISSUE_DENSITY",
    "Body",
    "hand_axis",
    "robot_bodies",
    "segment_radius",
    "wearer_bodies",
]

#: The exoskeleton's links and cuffs (green), its actuators (dark grey), the wearer's skin.
ROBOT_COLOUR = 0x2FA04F
ACTUATOR_COLOUR = 0x3C3C46
SKIN_COLOUR = 0xE6B48C
#: The robot's colour while the safety supervisor acts (:func:`marsecli.view.motion.severity`):
#: an event in the frame (amber), a protective stop (red), holding on the brakes (dark red).
ALARM_COLOURS = {1: 0xFFB000, 2: 0xE0201C, 3: 0x8C1010}
#: Density of the arm's soft tissue for the segment radii, kg/m³.
TISSUE_DENSITY = 1050.0
#: Visual sizes of the exoskeleton, m: bar radius, actuator radius and length, cuff width and
#: clearance around the limb, cuff radius when no wearer is drawn, base plate.
BAR_RADIUS = 0.012
ACTUATOR_RADIUS = 0.03
ACTUATOR_LENGTH = 0.07
CUFF_WIDTH = 0.05
CUFF_CLEARANCE = 0.008
CUFF_RADIUS = 0.05
BASE_PLATE = (0.16, 0.16, 0.02)


@dataclass(frozen=True)
class Body:
    """One visual primitive fixed in a link frame.

    Attributes
    ----------
    name
        Unique within its link, e.g. ``"bar"``.
    link
        mDH frame it is fixed in: 0 (base) to 7.
    shape
        ``"cylinder"`` (size: radius, length; along the local y axis, as MeshCat draws it),
        ``"sphere"`` (size: radius) or ``"box"`` (size: x, y, z extents).
    size
        Dimensions, m.
    placement
        Transform of the primitive in its link frame, shape ``(4, 4)``.
    colour
        ``0xRRGGBB``.
    opacity
        1 for opaque.
    robot
        Part of the exoskeleton (its colour shows the supervisor's cue), not of the wearer.
    """

    name: str
    link: int
    shape: str
    size: tuple[float, ...]
    placement: NDArray[np.float64]
    colour: int
    opacity: float = 1.0
    robot: bool = True


def _along(axis: NDArray[np.float64], start: float, end: float) -> NDArray[np.float64]:
    """Placement of a y-axis cylinder spanning ``start``…``end`` along unit vector ``axis``."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(axis, helper)
    x /= np.linalg.norm(x)
    out = np.eye(4)
    out[:3, :3] = np.column_stack([x, axis, np.cross(x, axis)])
    out[:3, 3] = axis * (start + end) / 2
    return out


def hand_axis(arm: Arm) -> NDArray[np.float64]:
    """The forearm's direction in link frame 7 with the wrist neutral (q₆ = q₇ = 0): the hand
    extends along it past the wrist, as the hand bodies of the ETS-MARSE (T5.3)."""
    frames = link_transforms(arm, np.zeros(N_JOINTS))
    axis = frames[6, :3, :3].T @ frames[4, :3, 2]
    return np.round(axis, 12) + 0.0


def segment_radius(subject: Subject, name: str) -> float:
    """Radius of a uniform cylinder with the subject's segment mass and length at
    :data:`TISSUE_DENSITY`, m."""
    return math.sqrt(subject.mass(name) / (TISSUE_DENSITY * math.pi * subject.length(name)))


def _cuff_radii(subject: Subject | None) -> tuple[float, float]:
    if subject is None:
        return CUFF_RADIUS, CUFF_RADIUS
    upper, fore = (segment_radius(subject, n) for n in ("upper_arm", "forearm"))
    return upper + CUFF_CLEARANCE, fore + CUFF_CLEARANCE


def robot_bodies(arm: Arm, subject: Subject | None = None) -> list[Body]:
    """The exoskeleton: a base plate, the bars along the base column, upper arm, forearm and
    handle, an actuator on every joint axis z_i, and the upper-arm and forearm cuffs (sized to
    the ``subject``'s limbs when given)."""
    z = np.array([0.0, 0.0, 1.0])
    hand = hand_axis(arm)
    handle = arm.d_w / 3
    upper_cuff, fore_cuff = _cuff_radii(subject)
    base = np.eye(4)
    base[2, 3] = -BASE_PLATE[2] / 2
    bodies = [
        Body("plate", 0, "box", BASE_PLATE, base, ACTUATOR_COLOUR, robot=False),
        Body("bar", 1, "cylinder", (BAR_RADIUS, arm.d_s), _along(z, -arm.d_s, 0), ROBOT_COLOUR),
        Body("bar", 3, "cylinder", (BAR_RADIUS, arm.d_e), _along(z, -arm.d_e, 0), ROBOT_COLOUR),
        Body("bar", 5, "cylinder", (BAR_RADIUS, arm.d_w), _along(z, -arm.d_w, 0), ROBOT_COLOUR),
        Body("bar", 7, "cylinder", (BAR_RADIUS, handle), _along(hand, 0, handle), ROBOT_COLOUR),
        Body(
            "cuff",
            3,
            "cylinder",
            (upper_cuff, CUFF_WIDTH),
            _along(z, -arm.d_e / 2 - CUFF_WIDTH / 2, -arm.d_e / 2 + CUFF_WIDTH / 2),
            ROBOT_COLOUR,
        ),
        Body(
            "cuff",
            5,
            "cylinder",
            (fore_cuff, CUFF_WIDTH),
            _along(z, -arm.d_w / 2 - CUFF_WIDTH / 2, -arm.d_w / 2 + CUFF_WIDTH / 2),
            ROBOT_COLOUR,
        ),
    ]
    half = ACTUATOR_LENGTH / 2
    for link in range(1, 8):
        bodies.append(
            Body(
                "actuator",
                link,
                "cylinder",
                (ACTUATOR_RADIUS, ACTUATOR_LENGTH),
                _along(z, -half, half),
                ACTUATOR_COLOUR,
            )
        )
    return bodies


def wearer_bodies(arm: Arm, subject: Subject) -> list[Body]:
    """The wearer's upper arm (on link 3), forearm (link 5) and hand (link 7, along
    :func:`hand_axis`), and spheres at the shoulder, elbow and wrist; translucent, so that the
    robot's bars show through."""
    z = np.array([0.0, 0.0, 1.0])
    upper, fore, palm = (segment_radius(subject, n) for n in ("upper_arm", "forearm", "hand"))
    hand = subject.length("hand")
    alpha = 0.55

    def skin(name: str, link: int, shape: str, size: tuple, placement) -> Body:
        return Body(name, link, shape, size, placement, SKIN_COLOUR, alpha, robot=False)

    return [
        skin("upper-arm", 3, "cylinder", (upper, arm.d_e), _along(z, -arm.d_e, 0)),
        skin("forearm", 5, "cylinder", (fore, arm.d_w), _along(z, -arm.d_w, 0)),
        skin("hand", 7, "cylinder", (palm, hand), _along(hand_axis(arm), 0, hand)),
        skin("shoulder", 1, "sphere", (upper,), np.eye(4)),
        skin("elbow", 3, "sphere", (fore,), np.eye(4)),
        skin("wrist", 5, "sphere", (palm,), np.eye(4)),
    ]
