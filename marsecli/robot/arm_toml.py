"""An arm's TOML layout (the one ``marse model show --toml`` prints and ``--robot FILE`` reads):
the :class:`~marsecli.robot.description.Arm` to and from its text, every entry checked."""

import hashlib
from collections.abc import Mapping
from pathlib import Path

import tomli_w

from marsecli.errors import InputError
from marsecli.io.inputs import read_toml
from marsecli.robot.description import ETS_ALPHA, ETS_THETA_OFFSET, N_JOINTS, Arm, JointLimits

__all__ = ["arm_from_dict", "arm_from_toml", "arm_to_toml", "toml_fingerprint"]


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


def toml_fingerprint(arm: Arm) -> str:
    """A short hash of everything that defines the arm (its TOML text)."""
    return hashlib.sha256(arm_to_toml(arm).encode()).hexdigest()[:16]


def _floats(values) -> tuple[float, ...]:
    """Numbers as written (a quoted "3.4" or a boolean is refused, never converted)."""
    if isinstance(values, str) or not hasattr(values, "__iter__"):
        raise InputError(f"expected a list of numbers, not {values!r}")
    bad = [v for v in values if isinstance(v, bool) or not isinstance(v, int | float)]
    if bad:
        raise InputError(f"{bad[0]!r} is not a number")
    return tuple(float(v) for v in values)
