"""The arm as data: an immutable description from an mDH table (docs/robot.md, T2.1/T3.1).

:class:`Arm` holds what is known of a 7-DoF arm with the ETS-MARSE joint structure — its mDH
table, link masses, centres of mass and inertias, and its limits — and checks it for physical
sense. Nothing here computes kinematics (:mod:`marsecli.robot.kinematics`,
:mod:`marsecli.robot.hik`), reads a file (:mod:`marsecli.robot.arm_toml`) or holds the
ETS-MARSE's numbers (:mod:`marsecli.robot.ets_marse`).
"""

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.io.series import N_JOINTS

__all__ = ["ETS_ALPHA", "ETS_THETA_OFFSET", "N_JOINTS", "Arm", "JointLimits"]

#: Link twists α_{i-1} of the ETS-MARSE joint structure (T3.1), rad.
ETS_ALPHA = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2)
#: θ_i = q_i + offset_i; only θ₆ = q₆ − π/2 is offset (T3.1).
ETS_THETA_OFFSET = (0.0, 0.0, 0.0, 0.0, 0.0, -math.pi / 2, 0.0)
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
            raise InputError(f"com must have shape ({N_JOINTS}, 3) and inertia ({N_JOINTS}, 6)")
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

    def to_dict(self) -> dict:
        """Plain-data form (the TOML layout of :func:`~marsecli.robot.arm_toml.arm_to_toml`)."""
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


def _check_vector(values, label: str) -> None:
    if len(values) != N_JOINTS:
        raise InputError(f"{label} needs {N_JOINTS} values, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{label} must be finite numbers")
