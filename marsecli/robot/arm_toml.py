"""An arm's TOML layout (the one ``marse model show --toml`` prints and ``--robot FILE`` reads):
the :class:`~marsecli.robot.description.Arm` to and from its text, every entry checked."""

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import tomli_w

from marsecli.errors import InputError
from marsecli.io.inputs import read_toml
from marsecli.robot.description import ETS_ALPHA, ETS_THETA_OFFSET, N_JOINTS, Arm, JointLimits
from marsecli.settings import bounded, build_settings, check_sections

__all__ = ["arm_from_dict", "arm_from_toml", "arm_to_toml", "toml_fingerprint"]

_ZEROS = (0.0,) * N_JOINTS
# Physical bounds of an arm worn by a person (SI units, radians), far beyond any real one: they
# refuse only nonsense (gravity 1e308, a length of kilometres, an angle of many turns).
_ANGLE = {"min": -2 * math.pi, "max": 2 * math.pi}
_LENGTH = {"min": -10.0, "max": 10.0}


@dataclass(frozen=True)
class _ArmTable:
    """``[arm]``: the arm's name and gravity (m/s², along +z0)."""

    name: str = "arm"
    gravity: float = bounded(9.81, min=0.0, max=100.0)


@dataclass(frozen=True)
class _MdhTable:
    """``[arm.mdh]``: the modified Denavit–Hartenberg table (rad, m)."""

    d: tuple[float, ...] = bounded(**_LENGTH)
    alpha: tuple[float, ...] = bounded(ETS_ALPHA, **_ANGLE)
    a: tuple[float, ...] = bounded(_ZEROS, **_LENGTH)
    theta_offset: tuple[float, ...] = bounded(ETS_THETA_OFFSET, **_ANGLE)


@dataclass(frozen=True)
class _LinksTable:
    """``[arm.links]``: masses (kg), centres of mass (m), inertias (kg m²), armatures (kg m²)."""

    mass: tuple[float, ...] = bounded(min=0.0, max=100.0)
    com: tuple[tuple[float, float, float], ...] = bounded(**_LENGTH)
    inertia: tuple[tuple[float, float, float, float, float, float], ...] = bounded(
        ((0.0,) * 6,) * N_JOINTS, min=-100.0, max=100.0
    )
    armature: tuple[float, ...] = bounded(_ZEROS, min=0.0, max=100.0)


@dataclass(frozen=True)
class _LimitsTable:
    """``[arm.limits]``: speed (rad/s) and torque (N m) limits; ``[arm.limits.joint.*]`` apart."""

    velocity_max: tuple[float, ...] = bounded(above=0.0, max=100.0)
    torque_min: tuple[float, ...] = bounded(min=-10_000.0, max=10_000.0)
    torque_max: tuple[float, ...] = bounded(min=-10_000.0, max=10_000.0)


@dataclass(frozen=True)
class _JointBox:
    """``[arm.limits.joint.NAME]``: a box of joint positions (rad)."""

    lower: tuple[float, ...] = bounded(**_ANGLE)
    upper: tuple[float, ...] = bounded(**_ANGLE)


_TABLES = {"mdh": _MdhTable, "links": _LinksTable, "limits": _LimitsTable}


def arm_from_dict(data: Mapping, source: str = "arm description") -> Arm:
    """Build an :class:`Arm` from the layout of :meth:`Arm.to_dict`; refuse a malformed one:
    an unknown key (with the nearest known one), a value of the wrong type, a quantity outside
    its physical bounds."""
    try:
        check_sections(data, ("arm",), source)
        if "arm" not in data:
            raise InputError(f"{source}: missing table [arm]")
        arm_data = data["arm"]
        arm = build_settings(_ArmTable, arm_data, f"{source}: [arm]", extra=_TABLES)
        tables = {}
        for key, cls in _TABLES.items():
            if key not in arm_data:
                raise InputError(f"{source}: missing table [arm.{key}]")
            extra = ("joint",) if key == "limits" else ()
            tables[key] = build_settings(cls, arm_data[key], f"{source}: [arm.{key}]", extra=extra)
        boxes = arm_data["limits"].get("joint", {})
        if not isinstance(boxes, Mapping):
            raise InputError(f"{source}: [arm.limits.joint] must be a table of named boxes")
        joint_limits = []
        for name, box in boxes.items():
            checked = build_settings(_JointBox, box, f"{source}: [arm.limits.joint.{name}]")
            joint_limits.append(JointLimits(name, checked.lower, checked.upper))
        # The tables' fields are the Arm's own (its checks of sense run on them).
        fields = {k: v for table in (arm, *tables.values()) for k, v in vars(table).items()}
        return Arm(**fields, joint_limits=tuple(joint_limits))
    except InputError as exc:
        message = str(exc)
        prefix = "" if message.startswith(source) else f"{source}: "
        raise InputError(prefix + message, remedy="arm_layout") from None


def arm_from_toml(path: Path) -> Arm:
    """Read an arm from a TOML file in the layout that ``marse model show --toml`` prints."""
    path = Path(path)
    data, _ = read_toml(path, "arm file")
    return arm_from_dict(data, str(path))


def arm_to_toml(arm: Arm) -> str:
    """The TOML text of ``arm`` (SI units, radians); :func:`arm_from_toml` reads it back."""
    return tomli_w.dumps(arm.to_dict())


def toml_fingerprint(arm: Arm) -> str:
    """A short hash of everything that defines the arm (its TOML text)."""
    return hashlib.sha256(arm_to_toml(arm).encode()).hexdigest()[:16]
