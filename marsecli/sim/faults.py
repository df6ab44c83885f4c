"""Faults injected into the simulated plant and its sensors, scheduled in time (issue 8's fault
campaigns): what the real system meets, each a :class:`Fault` of one kind on one joint.

Kinds (``size`` in the unit given):

* ``dropout`` — the sensors stop updating for ``duration`` s: every reading repeats the last
  one (a Bluetooth or bus drop-out);
* ``spike`` — the encoder of ``joint`` reads ``size`` rad off for one period at ``start``;
* ``spasm`` — the wearer's muscles put ``size`` N m on ``joint`` for ``duration`` s;
* ``actuator-loss`` — the motor of ``joint`` delivers no torque from ``start`` on, for
  ``duration`` s;
* ``saturation`` — the drives' torque limits shrink to ``size`` (a share, 0–1) of their
  nominal values for ``duration`` s.

A schedule is given as text, one fault per item, ``kind:joint:start:duration:size`` (joints
1–7), e.g. ``spasm:2:3.0:0.2:15``; :func:`parse_faults` reads it.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError

__all__ = ["FAULT_KINDS", "Fault", "FaultSchedule", "parse_faults"]

FAULT_KINDS = ("dropout", "spike", "spasm", "actuator-loss", "saturation")


@dataclass(frozen=True)
class Fault:
    """One fault: its kind, the joint (0-based), when it starts and lasts (s), and its size."""

    kind: str
    joint: int
    start: float
    duration: float
    size: float

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise InputError(f"unknown fault '{self.kind}'; known: {', '.join(FAULT_KINDS)}")
        if not 0 <= self.joint < 7 or self.start < 0 or self.duration < 0:
            raise InputError("a fault needs a joint 1-7, start >= 0 and duration >= 0")
        if self.kind == "saturation" and not 0 <= self.size <= 1:
            raise InputError("a saturation fault's size is the share of the limits kept, 0-1")

    def active(self, t: float) -> bool:
        return self.start <= t < self.start + max(self.duration, 1e-9)


def parse_faults(text: str) -> tuple[Fault, ...]:
    """Faults from ``kind:joint:start:duration:size`` items separated by commas."""
    faults = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        fields = item.split(":")
        if len(fields) != 5:
            raise InputError(f"fault '{item}': expected kind:joint:start:duration:size")
        try:
            joint, start, duration, size = int(fields[1]), *map(float, fields[2:])
        except ValueError:
            raise InputError(
                f"fault '{item}': joint, start, duration and size are numbers"
            ) from None
        faults.append(Fault(fields[0], joint - 1, start, duration, size))
    return tuple(faults)


class FaultSchedule:
    """The faults of a trial, asked each period by the plant: the torque the motors deliver,
    the wearer's extra torque, and whether and how the sensors' readings are corrupted."""

    def __init__(self, faults: tuple[Fault, ...], torque_min: NDArray, torque_max: NDArray):
        self.faults = faults
        self._limits = np.stack([torque_min, torque_max])

    def limits(self, t: float) -> NDArray:
        """Torque limits (2, 7) in force at t."""
        limits = self._limits.copy()
        for f in self.faults:
            if f.kind == "saturation" and f.active(t):
                limits *= f.size
        return limits

    def delivered(self, tau: NDArray, t: float) -> NDArray:
        """The commanded torque as the motors deliver it (actuator losses)."""
        lost = [f.joint for f in self.faults if f.kind == "actuator-loss" and f.active(t)]
        if not lost:
            return tau
        out = tau.copy()
        out[lost] = 0.0
        return out

    def wearer(self, t: float) -> NDArray:
        """The spasms' joint torques at t."""
        out = np.zeros(7)
        for f in self.faults:
            if f.kind == "spasm" and f.active(t):
                out[f.joint] += f.size
        return out

    def frozen(self, t: float) -> bool:
        return any(f.kind == "dropout" and f.active(t) for f in self.faults)

    def spike(self, t: float, dt: float) -> NDArray:
        """The encoder offsets (7,) of the reading taken at t."""
        out = np.zeros(7)
        for f in self.faults:
            if f.kind == "spike" and f.start <= t < f.start + dt:
                out[f.joint] += f.size
        return out
