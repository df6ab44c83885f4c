"""The arm as data: an immutable description from an mDH table (docs/robot.md, T2.1/T3.1, T5.3).

:class:`Arm` holds what is known of a 7-DoF arm with the ETS-MARSE joint structure — its mDH
table, link masses, centres of mass and inertias, and its limits. Nothing here computes
kinematics; :mod:`marsecli.robot.kinematics` and :mod:`marsecli.robot.hik` do, from an ``Arm``.

Inertia assumption for the ETS-MARSE (:func:`ets_marse`)
--------------------------------------------------------
The thesis publishes masses and centre-of-mass distances (T5.3) but no inertia tensors. We model
each massive body as a uniform solid cylinder whose axis runs along the segment it belongs to and
whose centre is the published centre of mass:

========  ==============================  ======  ===========  ==========  ==========
body      segment                         mass    COM from     length (m)  radius (m)
========  ==============================  ======  ===========  ==========  ==========
1         base → shoulder (along z₀)      3.40    base, 0.0968  0.145       0.050
3         upper arm, shoulder → elbow     3.40    shoulder, 0.193  0.250    0.045
5         forearm, elbow → wrist          1.98    elbow, 0.164   0.267      0.040
6         wrist mechanism, past the wrist 0.78    wrist, 0.0417  0.0834     0.035
7         handle, past the wrist          0.50    wrist, 0.0622  0.1244     0.030
========  ==============================  ======  ===========  ==========  ==========

T5.3 puts a centre-of-mass value on rows 2 and 4, whose masses are 0, and 0 m on rows 3 and 5,
which carry the upper-arm and forearm masses. We read those two values as belonging to the
massive segments (0.193 m along the 0.25 m upper arm, 0.164 m along the 0.267 m forearm): the only
reading in which every published number describes a body that has mass. The hand bodies 6 and 7
extend beyond the wrist along the forearm axis with the wrist in its neutral pose (q₆ = q₇ = 0),
and their cylinders are twice as long as their centre-of-mass distance. Bodies 2 and 4 are
massless. The radii are our assumption (sizes of an exoskeleton link with its cuff).
"""

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import tomli_w
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.io.inputs import read_toml
from marsecli.io.outputs import use_arm
from marsecli.robot.mdh import mdh_transform

__all__ = [
    "ARMATURE",
    "ETS_ALPHA",
    "ETS_THETA_OFFSET",
    "Arm",
    "JointLimits",
    "arm_from_dict",
    "arm_from_toml",
    "arm_to_toml",
    "cylinder_inertia",
    "ets_marse",
    "load_arm",
]

N_JOINTS = 7
#: Link twists α_{i-1} of the ETS-MARSE joint structure (T3.1), rad.
ETS_ALPHA = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2)
#: θ_i = q_i + offset_i; only θ₆ = q₆ − π/2 is offset (T3.1).
ETS_THETA_OFFSET = (0.0, 0.0, 0.0, 0.0, 0.0, -math.pi / 2, 0.0)
#: Reflected rotor inertia, kg m²: brushless motors through 1:100 harmonic drives (inertia × ratio²)
#: — shoulder and elbow 2.6e-5 kg m² rotors (0.26), forearm and wrist 4e-6 kg m² rotors (0.04).
#: A stated assumption: the thesis does not publish its drive train.
ARMATURE = (0.26, 0.26, 0.26, 0.26, 0.04, 0.04, 0.04)
#: Indices of d_i that carry the shoulder, upper-arm and forearm lengths; the others are 0.
_LENGTH_INDEX = (0, 2, 4)


@dataclass(frozen=True)
class JointLimits:
    """A named box of joint positions, rad.

    Attributes
    ----------
    name
        ``"workspace"`` (the hardware range, T4.1) or ``"exercise"`` (chapter 3), or any other.
    lower, upper
        Bounds per joint, shape ``(7,)``, rad.
    """

    name: str
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self) -> None:
        _check_vector(self.lower, f"limits '{self.name}' lower")
        _check_vector(self.upper, f"limits '{self.name}' upper")
        bad = [i + 1 for i in range(N_JOINTS) if not self.lower[i] < self.upper[i]]
        if bad:
            raise InputError(
                f"limits '{self.name}': lower bound not below upper bound for joint(s) {bad}; "
                "swap or correct them"
            )


@dataclass(frozen=True)
class Arm:
    """A 7-DoF arm with the ETS-MARSE joint structure (T3.1), described by its own mDH table.

    Attributes
    ----------
    name
        Free text.
    d
        mDH offsets d_i, shape ``(7,)``, m. Only d₁ = d_s, d₃ = d_e and d₅ = d_w may be non-zero.
    mass
        Body masses, shape ``(7,)``, kg.
    com
        Centre of mass of body i in link frame i, shape ``(7, 3)``, m.
    inertia
        Inertia about the centre of mass in link-frame axes, shape ``(7, 6)`` as
        ``(ixx, iyy, izz, ixy, ixz, iyz)``, kg m².
    joint_limits
        Named joint-position boxes; the first one is the default for checks.
    velocity_max
        Symmetric joint velocity limit, shape ``(7,)``, rad/s.
    torque_min, torque_max
        Motor torque limits, shape ``(7,)``, N m.
    armature
        Reflected rotor inertia of each joint's motor through its gear, shape ``(7,)``, kg m².
    gravity
        Magnitude of gravity along +z₀, m/s² (z₀ points down the hanging arm).
    alpha, a, theta_offset
        The fixed parts of the mDH table; they must equal the ETS-MARSE structure, because the
        closed-form kinematics (3.8)–(3.30) depend on it.
    """

    name: str
    d: tuple[float, ...]
    mass: tuple[float, ...]
    com: tuple[tuple[float, float, float], ...]
    inertia: tuple[tuple[float, ...], ...]
    joint_limits: tuple[JointLimits, ...]
    velocity_max: tuple[float, ...]
    torque_min: tuple[float, ...]
    torque_max: tuple[float, ...]
    armature: tuple[float, ...] = (0.0,) * N_JOINTS
    gravity: float = 9.81
    alpha: tuple[float, ...] = ETS_ALPHA
    a: tuple[float, ...] = (0.0,) * N_JOINTS
    theta_offset: tuple[float, ...] = ETS_THETA_OFFSET

    def __post_init__(self) -> None:
        for label in (
            "d",
            "mass",
            "velocity_max",
            "torque_min",
            "torque_max",
            "alpha",
            "a",
            "armature",
        ):
            _check_vector(getattr(self, label), label)
        _check_vector(self.theta_offset, "theta_offset")
        if not np.allclose(self.alpha, ETS_ALPHA, atol=1e-9, rtol=0):
            raise InputError(
                "mDH alpha must be [0, -pi/2, pi/2, -pi/2, pi/2, -pi/2, -pi/2] (the ETS-MARSE "
                "joint structure); the closed-form kinematics do not apply to other structures"
            )
        if not np.allclose(self.a, 0.0, atol=1e-12, rtol=0):
            raise InputError("mDH a must be all zero for the ETS-MARSE joint structure")
        if not np.allclose(self.theta_offset, ETS_THETA_OFFSET, atol=1e-9, rtol=0):
            raise InputError("mDH theta_offset must be [0, 0, 0, 0, 0, -pi/2, 0]")
        extra = [i + 1 for i in range(N_JOINTS) if i not in _LENGTH_INDEX and self.d[i] != 0.0]
        if extra:
            raise InputError(f"mDH d must be 0 for joint(s) {extra}; only d1, d3, d5 carry lengths")
        if min(self.d[2], self.d[4]) <= 0 or self.d[0] < 0:
            raise InputError("mDH lengths must be positive: d3 (upper arm) and d5 (forearm) > 0")
        if min(self.mass) < 0:
            raise InputError("link masses must be non-negative")
        if min(self.armature) < 0:
            raise InputError("armature (reflected rotor inertia) must be non-negative")
        if np.shape(self.com) != (N_JOINTS, 3) or np.shape(self.inertia) != (N_JOINTS, 6):
            raise InputError("com must have shape (7, 3) and inertia (7, 6)")
        if not np.all(np.isfinite(self.com)) or not np.all(np.isfinite(self.inertia)):
            raise InputError("com and inertia must be finite numbers")
        for i, tensor in enumerate(self.inertia_matrices):
            if np.linalg.eigvalsh(tensor).min() < -1e-12:
                raise InputError(f"inertia of body {i + 1} is not positive semi-definite")
        if not self.joint_limits:
            raise InputError("at least one set of joint limits is needed")
        if np.any(np.asarray(self.velocity_max) <= 0):
            raise InputError("velocity limits must be positive")
        if np.any(np.asarray(self.torque_min) >= np.asarray(self.torque_max)):
            raise InputError("torque_min must be below torque_max for every joint")
        if np.any(np.asarray(self.torque_min) > 0) or np.any(np.asarray(self.torque_max) < 0):
            raise InputError("every joint's torque range must contain zero (min <= 0 <= max)")
        if not (math.isfinite(self.gravity) and self.gravity >= 0):
            raise InputError("gravity is a magnitude along +z0 and must be a finite number >= 0")

    # Lengths of the human-like chain (T5.3).
    @property
    def d_s(self) -> float:
        """Base-to-shoulder distance, m."""
        return self.d[0]

    @property
    def d_e(self) -> float:
        """Upper-arm length (shoulder to elbow), m."""
        return self.d[2]

    @property
    def d_w(self) -> float:
        """Forearm length (elbow to wrist), m."""
        return self.d[4]

    @property
    def shoulder(self) -> NDArray[np.float64]:
        """Shoulder position s in the base frame (3.7), m."""
        return np.array([0.0, 0.0, self.d_s])

    @cached_property
    def inertia_matrices(self) -> NDArray[np.float64]:
        """Inertia tensors about the centres of mass, shape ``(7, 3, 3)``, kg m²."""
        ixx, iyy, izz, ixy, ixz, iyz = np.asarray(self.inertia, dtype=float).T
        out = np.stack(
            [
                np.stack([ixx, ixy, ixz], -1),
                np.stack([ixy, iyy, iyz], -1),
                np.stack([ixz, iyz, izz], -1),
            ],
            -2,
        )
        out.flags.writeable = False
        return out

    def limits(self, name: str | None = None) -> JointLimits:
        """The joint limits called ``name`` (the first set when ``None``)."""
        if name is None:
            return self.joint_limits[0]
        for limits in self.joint_limits:
            if limits.name == name:
                return limits
        known = ", ".join(lim.name for lim in self.joint_limits)
        raise InputError(f"unknown joint limits '{name}'; this arm has: {known}")

    @cached_property
    def fingerprint(self) -> str:
        """A short hash of everything that defines the arm (its TOML text)."""
        return hashlib.sha256(arm_to_toml(self).encode()).hexdigest()[:16]

    def to_dict(self) -> dict:
        """Plain-data form (the TOML layout of :func:`arm_to_toml`)."""
        return {
            "arm": {
                "name": self.name,
                "gravity": self.gravity,
                "mdh": {
                    "alpha": list(self.alpha),
                    "a": list(self.a),
                    "d": list(self.d),
                    "theta_offset": list(self.theta_offset),
                },
                "links": {
                    "armature": list(self.armature),
                    "mass": list(self.mass),
                    "com": [list(c) for c in self.com],
                    "inertia": [list(i) for i in self.inertia],
                },
                "limits": {
                    "velocity_max": list(self.velocity_max),
                    "torque_min": list(self.torque_min),
                    "torque_max": list(self.torque_max),
                    "joint": {
                        lim.name: {"lower": list(lim.lower), "upper": list(lim.upper)}
                        for lim in self.joint_limits
                    },
                },
            }
        }


def cylinder_inertia(
    mass: float, length: float, radius: float, axis: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Inertia of a uniform solid cylinder about its centre, axis along unit vector ``axis``.

    Returns the ``(3, 3)`` tensor ``m[(3r² + L²)/12 (I − nnᵀ) + r²/2 nnᵀ]``, kg m².
    """
    n = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    nn = np.outer(n, n)
    return mass * ((3 * radius**2 + length**2) / 12 * (np.eye(3) - nn) + radius**2 / 2 * nn)


def _tensor_to_six(tensor: NDArray[np.float64]) -> tuple[float, ...]:
    return tuple(float(x) for x in tensor[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]])


def ets_marse() -> Arm:
    """The ETS-MARSE: parameters of T5.3, limits of docs/robot.md (assumptions: see the module)."""
    d_s, d_e, d_w = 0.145, 0.25, 0.267
    d = (d_s, 0.0, d_e, 0.0, d_w, 0.0, 0.0)
    mass = (3.4, 0.0, 3.4, 0.0, 1.98, 0.78, 0.5)
    # Forearm axis z5 in the frames of bodies 6 and 7 at q6 = q7 = 0 (hand in line with it).
    r56 = mdh_transform(ETS_ALPHA[5], 0.0, ETS_THETA_OFFSET[5], 0.0)[:3, :3]
    r67 = mdh_transform(ETS_ALPHA[6], 0.0, 0.0, 0.0)[:3, :3]
    z = np.array([0.0, 0.0, 1.0])
    hand6, hand7 = np.round(r56.T @ z, 12) + 0.0, np.round((r56 @ r67).T @ z, 12) + 0.0
    # (COM in link frame, cylinder axis, length, radius) for each massive body.
    geometry = {
        0: (np.array([0.0, 0.0, 0.0968 - d_s]), z, d_s, 0.050),
        2: (np.array([0.0, 0.0, 0.193 - d_e]), z, d_e, 0.045),
        4: (np.array([0.0, 0.0, 0.164 - d_w]), z, d_w, 0.040),
        5: (0.0417 * hand6, hand6, 2 * 0.0417, 0.035),
        6: (0.0622 * hand7, hand7, 2 * 0.0622, 0.030),
    }
    com, inertia = [], []
    for i in range(N_JOINTS):
        if i in geometry:
            c, axis, length, radius = geometry[i]
            tensor = cylinder_inertia(mass[i], length, radius, axis)
        else:
            c, tensor = np.zeros(3), np.zeros((3, 3))
        com.append(tuple(float(x) + 0.0 for x in np.round(c, 15)))
        inertia.append(_tensor_to_six(tensor))
    deg = math.radians
    workspace = JointLimits(
        "workspace",
        tuple(deg(x) for x in (0, 0, -85, 0, -85, -30, -50)),
        tuple(deg(x) for x in (140, 140, 75, 120, 85, 20, 60)),
    )
    exercise = JointLimits(
        "exercise",
        tuple(-deg(x) for x in (20, 5, 85, 5, 85, 25, 55)),
        tuple(deg(x) for x in (70, 120, 80, 115, 85, 20, 60)),
    )
    return Arm(
        name="ETS-MARSE",
        d=d,
        mass=mass,
        com=tuple(com),
        inertia=tuple(inertia),
        joint_limits=(workspace, exercise),
        velocity_max=(deg(100.0),) * N_JOINTS,
        torque_min=(-25.38, -16.92, -30.60, -17.62, -15.93, -6.37, -6.37),
        torque_max=(25.38, 50.76, 30.60, 17.62, 15.93, 6.37, 6.37),
        armature=ARMATURE,
    )


def arm_from_dict(data: Mapping, source: str = "arm description") -> Arm:
    """Build an :class:`Arm` from the layout of :meth:`Arm.to_dict`; refuse a malformed one."""
    try:
        arm = data["arm"]
        mdh, links, limits = arm["mdh"], arm["links"], arm["limits"]
        joint_limits = tuple(
            JointLimits(name, _floats(box["lower"]), _floats(box["upper"]))
            for name, box in limits["joint"].items()
        )
        return Arm(
            name=str(arm.get("name", "arm")),
            gravity=_floats([arm.get("gravity", 9.81)])[0],
            alpha=_floats(mdh.get("alpha", ETS_ALPHA)),
            a=_floats(mdh.get("a", (0.0,) * N_JOINTS)),
            d=_floats(mdh["d"]),
            theta_offset=_floats(mdh.get("theta_offset", ETS_THETA_OFFSET)),
            mass=_floats(links["mass"]),
            armature=_floats(links.get("armature", (0.0,) * N_JOINTS)),
            com=tuple(_floats(c) for c in links["com"]),
            inertia=tuple(_floats(i) for i in links.get("inertia", [[0.0] * 6] * N_JOINTS)),
            joint_limits=joint_limits,
            velocity_max=_floats(limits["velocity_max"]),
            torque_min=_floats(limits["torque_min"]),
            torque_max=_floats(limits["torque_max"]),
        )
    except KeyError as exc:
        raise InputError(f"{source}: missing entry {exc}", remedy="arm_layout") from None
    except (TypeError, AttributeError) as exc:
        raise InputError(f"{source}: malformed entry ({exc})", remedy="arm_layout") from None
    except InputError as exc:
        raise InputError(f"{source}: {exc}", remedy=exc.remedy) from None


def arm_from_toml(path: Path) -> Arm:
    """Read an arm from a TOML file in the layout that ``marse model show --toml`` prints."""
    path = Path(path)
    data, _ = read_toml(path, "arm file")
    return arm_from_dict(data, str(path))


def arm_to_toml(arm: Arm) -> str:
    """The TOML text of ``arm`` (SI units, radians); :func:`arm_from_toml` reads it back."""
    return tomli_w.dumps(arm.to_dict())


def load_arm(path: Path | None) -> Arm:
    """The arm described in ``path``, or the ETS-MARSE when ``path`` is ``None``; the running
    command works for it (its artifacts carry its fingerprint)."""
    arm = ets_marse() if path is None else arm_from_toml(path)
    use_arm(arm.name, arm.fingerprint)
    return arm


def _floats(values) -> tuple[float, ...]:
    """Numbers as written (a quoted "3.4" or a boolean is refused, never converted)."""
    if isinstance(values, str) or not hasattr(values, "__iter__"):
        raise InputError(f"expected a list of numbers, not {values!r}")
    bad = [v for v in values if isinstance(v, bool) or not isinstance(v, int | float)]
    if bad:
        raise InputError(f"{bad[0]!r} is not a number")
    return tuple(float(v) for v in values)


def _check_vector(values, label: str) -> None:
    if len(values) != N_JOINTS:
        raise InputError(f"{label} needs {N_JOINTS} values, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{label} must be finite numbers")
