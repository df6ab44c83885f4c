"""The result of ``marse identify --summary`` typed (:mod:`marsecli.stages.identify`): the fit's
quality, the identified segments, the true ones of a simulated wearer, and the base parameters
with their truth. ``from_json`` names the first missing or mistyped field (as
:mod:`marsecli.results` does), so a file that is not this result is refused in one line."""

from dataclasses import dataclass
from typing import Any, Self

from marsecli.errors import InputError
from marsecli.io.jsontext import MAYBE, NUMBER, entries, field, numbers

__all__ = ["BaseParameters", "Identification", "SegmentParameters"]


@dataclass(frozen=True)
class SegmentParameters:
    """One segment: mass (kg), centre of mass (m, in its link's frame) and inertia about it
    (kg m²: Ixx, Iyy, Izz, Ixy, Ixz, Iyz)."""

    mass: float
    com: tuple[float, ...]
    inertia: tuple[float, ...]

    @classmethod
    def from_json(cls, value: Any) -> Self:
        com, inertia = field(value, "com", list), field(value, "inertia", list)
        if len(com) != 3 or len(inertia) != 6:
            raise InputError("'com' needs 3 numbers and 'inertia' 6")
        return cls(field(value, "mass", NUMBER), numbers(com, "com"), numbers(inertia, "inertia"))


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters (the combinations the torque reveals): each one's name, estimate,
    true value (None for a wearer not simulated), scale (what an error is relative to) and
    whether the data identify it."""

    names: tuple[str, ...]
    estimate: tuple[float, ...]
    truth: tuple[float, ...] | None
    scale: tuple[float, ...]
    identified: tuple[bool, ...]

    @classmethod
    def from_json(cls, value: Any) -> Self:
        names = tuple(str(n) for n in field(value, "names", list))
        truth = value.get("truth") if isinstance(value, dict) else None
        known = field(value, "identified", list)
        if not all(isinstance(k, bool) for k in known):
            raise InputError("'identified' is not a list of booleans")
        base = cls(
            names,
            numbers(field(value, "estimate", list), "estimate"),
            None if truth is None else numbers(truth, "truth"),
            numbers(field(value, "scale", list), "scale"),
            tuple(known),
        )
        lists = (base.estimate, base.scale, base.identified, base.truth or names)
        if any(len(x) != len(names) for x in lists):
            raise InputError("the base parameters' lists differ in length")
        return base


@dataclass(frozen=True)
class Identification:
    """What ``marse identify`` found: the trials fitted, the regressor's rank and condition
    number, the validation torque error (share of its RMS; None without a validation trial),
    the combinations the excitation leaves unidentified and the base parameters it identifies
    weakly, the simulated wearer (its subject and seed; None for another), the segments
    identified and (simulated wearer) true, and the base parameters."""

    trials: tuple[str, ...]
    rank: int
    condition_number: float
    validation_share: float | None
    unidentified: tuple[str, ...]
    weakly_identified: tuple[str, ...]
    wearer: str | None
    segments: dict[str, SegmentParameters]
    truth: dict[str, SegmentParameters] | None
    base: BaseParameters

    @classmethod
    def from_json(cls, value: Any) -> Self:
        fit = field(value, "fit", dict)
        true = field(value, "true", (dict, type(None)))
        return cls(
            tuple(str(t) for t in field(fit, "trials", list)),
            field(fit, "rank", int),
            field(fit, "condition_number", NUMBER),
            field(fit, "validation_share", MAYBE) if "validation_share" in fit else None,
            tuple(str(n) for n in field(fit, "unidentified", list)),
            tuple(str(n) for n in field(fit, "weakly_identified", list)),
            None
            if true is None
            else f"{field(true, 'subject', str)}, seed {field(true, 'seed', int)}",
            entries(value, "segments", SegmentParameters.from_json),
            None if true is None else entries(true, "segments", SegmentParameters.from_json),
            BaseParameters.from_json(field(value, "base", dict)),
        )
