"""Faults injected into a simulated trial, scheduled in time (issue 8's fault campaigns): what the
real system meets, each a :class:`Fault` of one kind on one joint.

Kinds (``size`` in the unit given; whole-system kinds ignore the joint):

Sensors (:class:`FaultSchedule`, asked by the plant)

* ``dropout`` — no new sensor packets for ``duration`` s (a bus or Bluetooth drop-out): the
  readings repeat the last one and the packet counter (:attr:`Plant.sequence`) stops;
* ``freeze`` — the encoder of ``joint`` sticks at its reading for ``duration`` s while the
  packets keep coming;
* ``spike`` — the encoder of ``joint`` reads ``size`` rad off for one period at ``start``;

Arm, wearer and drives (:class:`FaultSchedule`)

* ``spasm`` — the wearer's muscles put ``size`` N m on ``joint`` for ``duration`` s;
* ``actuator-loss`` — the motor of ``joint`` delivers no torque for ``duration`` s;
* ``saturation`` — the drives' torque limits shrink to ``size`` (a share, 0–1) of their
  nominal values for ``duration`` s;
* ``mismatch`` — the mass and inertia of the link moved by ``joint`` grow by the share ``size``
  over ``duration`` s and stay so (the wearer relaxing that segment, or a payload taken up):
  the plant's parameters drift away from the nominal model's;

Reference streams (:func:`corrupt_reference`, before the controller sees the reference)

* ``myo-gap`` — the armbands' 50 ms updates stop for ``duration`` s: the reference holds its
  last value, then jumps to the current one;
* ``myo-duplicate`` — every update is delivered twice for ``duration`` s, so the reference
  plays at half speed, then jumps back to the current one;
* ``jitter`` — a motion-capture jitter burst: the reference of ``joint`` gets Gaussian noise of
  ``size`` rad (one draw per 30 Hz camera frame) for ``duration`` s;

Controller (:class:`SolverCap`)

* ``solver-cap`` — the MPC's solver may take at most ``size`` pivoting steps per solve for
  ``duration`` s; a solve that does not settle within them falls back to the saturated
  terminal controller (status ``fallback``).

A schedule is given as text, one fault per item, ``kind:joint:start:duration:size`` (joints
1–7), e.g. ``spasm:4:3.0:0.2:8``; :func:`parse_faults` reads it.
"""

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.control.protocol import Controller, MpcStatus
from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS

__all__ = [
    "FAULT_KINDS",
    "Fault",
    "FaultSchedule",
    "SolverCap",
    "check_within",
    "corrupt_reference",
    "parse_faults",
    "scaled_inertias",
]

FAULT_KINDS = (
    "dropout",
    "freeze",
    "spike",
    "spasm",
    "actuator-loss",
    "saturation",
    "mismatch",
    "myo-gap",
    "myo-duplicate",
    "jitter",
    "solver-cap",
)
REFERENCE_KINDS = ("myo-gap", "myo-duplicate", "jitter")
MYO_PERIOD_S = 0.05  # the armbands' orientation updates
CAMERA_PERIOD_S = 1 / 30  # Kinect v2 frames
#: The largest size of the kinds that have one, in their units: a spasm within the torques a
#: robot file admits (N m), a spike or jitter within a turn (rad), a mismatch of a hundred
#: times the link's mass, a solver cap of a million pivots.
MAX_SIZE = {
    "spasm": 1e4,
    "spike": 2 * math.pi,
    "jitter": 2 * math.pi,
    "mismatch": 100.0,
    "solver-cap": 1e6,
}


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
        if not 0 <= self.joint < N_JOINTS or self.start < 0 or self.duration < 0:
            raise InputError("a fault needs a joint 1-7, start >= 0 and duration >= 0")
        if not np.isfinite(self.size):
            raise InputError("a fault's size must be finite")
        if abs(self.size) > MAX_SIZE.get(self.kind, math.inf):
            raise InputError(
                f"a {self.kind} fault's size must be within ±{MAX_SIZE[self.kind]:g}, "
                f"not {self.size:g}"
            )
        if self.kind == "saturation" and not 0 <= self.size <= 1:
            raise InputError("a saturation fault's size is the share of the limits kept, 0-1")
        if self.kind == "mismatch" and self.size <= -1:
            raise InputError("a mismatch fault's size is a share > -1 of the link's mass")
        if self.kind == "solver-cap" and (self.size < 0 or self.size != int(self.size)):
            raise InputError("a solver-cap fault's size is a whole number of pivots >= 0")

    def active(self, t: float) -> bool:
        """Whether the fault acts at t: from its start for its duration (to within a
        nanosecond, so a window of whole periods holds exactly that many periods)."""
        begin = self.start - 1e-9
        return begin <= t < max(begin + self.duration, begin + 2e-9)


def parse_faults(text: str) -> tuple[Fault, ...]:
    """Faults from ``kind:joint:start:duration:size`` items separated by commas; the same fault
    given twice is refused (it would act twice and be counted twice)."""
    faults: list[Fault] = []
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
        if not all(math.isfinite(v) for v in (start, duration, size)):
            raise InputError(f"fault '{item}': start, duration and size must be finite numbers")
        fault = Fault(fields[0], joint - 1, start, duration, size)
        if fault in faults:
            raise InputError(f"fault '{item}' is given twice; give each fault once")
        faults.append(fault)
    return tuple(faults)


def check_within(faults: tuple[Fault, ...], length_s: float) -> None:
    """Refuse a fault that starts after the trial's last sample (``length_s`` s in): it would
    inject nothing."""
    for f in faults:
        if f.start >= length_s - 1e-9:
            raise InputError(
                f"the {f.kind} fault at {f.start:g} s starts after the trial's end: the trial "
                f"lasts {length_s:g} s; schedule it within that"
            )


def _of(faults: tuple[Fault, ...], *kinds: str) -> list[Fault]:
    return [f for f in faults if f.kind in kinds]


class FaultSchedule:
    """The faults of a trial, asked each period by the plant: the torque the motors deliver,
    the wearer's extra torque, the link parameters, and how the sensors' readings are
    corrupted."""

    def __init__(self, faults: tuple[Fault, ...], torque_min: NDArray, torque_max: NDArray):
        self.faults = faults
        self._limits = np.stack([torque_min, torque_max])
        self._mismatch = _of(faults, "mismatch")

    def limits(self, t: float) -> NDArray:
        """Torque limits (2, 7) in force at t."""
        limits = self._limits.copy()
        for f in _of(self.faults, "saturation"):
            if f.active(t):
                limits *= f.size
        return limits

    def delivered(self, tau: NDArray, t: float) -> NDArray:
        """The commanded torque as the motors deliver it (actuator losses)."""
        lost = [f.joint for f in _of(self.faults, "actuator-loss") if f.active(t)]
        if not lost:
            return tau
        out = tau.copy()
        out[lost] = 0.0
        return out

    def wearer(self, t: float) -> NDArray:
        """The spasms' joint torques at t."""
        out = np.zeros(N_JOINTS)
        for f in _of(self.faults, "spasm"):
            if f.active(t):
                out[f.joint] += f.size
        return out

    def mass_scale(self, t: float) -> NDArray | None:
        """The factor (7,) on each link's mass and inertia at t; None while all are nominal."""
        if not self._mismatch or t < min(f.start for f in self._mismatch):
            return None
        scale = np.ones(N_JOINTS)
        for f in self._mismatch:
            progress = np.clip((t - f.start) / max(f.duration, 1e-9), 0.0, 1.0)
            scale[f.joint] *= 1.0 + f.size * progress
        return scale

    def dropped(self, t: float) -> bool:
        """Whether no sensor packet arrives at t."""
        return any(f.active(t) for f in _of(self.faults, "dropout"))

    def frozen(self, t: float) -> list[int]:
        """The joints whose encoder is stuck at t."""
        return [f.joint for f in _of(self.faults, "freeze") if f.active(t)]

    def spike(self, t: float, dt: float) -> NDArray:
        """The encoder offsets (7,) of the reading taken at t."""
        out = np.zeros(N_JOINTS)
        for f in _of(self.faults, "spike"):
            if f.start <= t < f.start + dt:
                out[f.joint] += f.size
        return out


def scaled_inertias(model: pin.Model, nominal: list[pin.Inertia], scale: NDArray) -> None:
    """Set the inertia of each joint's link (joint j is Pinocchio joint j + 1) of ``model`` to
    its ``nominal`` one times ``scale[j]`` (mass and rotational inertia; centre unchanged)."""
    for j, factor in enumerate(scale):
        base = nominal[j + 1]
        model.inertias[j + 1] = pin.Inertia(base.mass * factor, base.lever, base.inertia * factor)


def corrupt_reference(reference: Reference, faults: tuple[Fault, ...], seed: int) -> Reference:
    """The reference as the controller receives it under the reference-stream faults (module
    docstring); velocity and acceleration by differences, as a streaming receiver has them.
    The jitter's draws come from ``seed``."""
    stream = _of(faults, *REFERENCE_KINDS)
    if not stream:
        return reference
    dt, n = reference.dt, len(reference.q)
    t = np.arange(n) * dt
    q = reference.q.copy()
    rng = np.random.default_rng(seed)
    for f in stream:
        window = (t >= f.start) & (t < f.start + f.duration)
        if not window.any():
            continue
        k0 = int(np.argmax(window))
        if f.kind == "myo-gap":
            q[window] = q[k0]
        elif f.kind == "myo-duplicate":
            played = f.start + 0.5 * (t[window] - f.start)
            index = np.minimum(np.round(played / dt).astype(int), n - 1)
            q[window] = reference.q[index]
        else:
            frames = np.floor((t[window] - f.start) / CAMERA_PERIOD_S).astype(int)
            q[window, f.joint] += rng.normal(0.0, f.size, frames[-1] + 1)[frames]
    dq = np.gradient(q, dt, axis=0)
    return Reference(q, dq, np.gradient(dq, dt, axis=0), dt)


class SolverCap(Controller):
    """A controller whose MPC runs under the ``solver-cap`` faults: before each step the cap
    in force is set on its solver (none without one). Everything else is the controller's
    own."""

    def __init__(self, controller: Controller, faults: tuple[Fault, ...], dt: float) -> None:
        controller.set_solver_cap(None)  # no cap before the first step; refused without an MPC
        self.controller, self.dt = controller, dt
        self.caps = _of(faults, "solver-cap")

    def reset(self, steps: int) -> None:
        self.controller.reset(steps)

    def signals(self, steps: int) -> dict[str, NDArray]:
        return self.controller.signals(steps)

    @property
    def mpc_status(self) -> MpcStatus:
        return self.controller.mpc_status

    @property
    def fallbacks(self) -> int:
        return self.controller.fallbacks

    @property
    def relaxed(self) -> int:
        return self.controller.relaxed

    @property
    def funnel_exits(self) -> int:
        return self.controller.funnel_exits

    def set_solver_cap(self, cap: int | None) -> None:
        self.controller.set_solver_cap(cap)

    def can_start(self, q0: NDArray, dq0: NDArray) -> bool:
        return self.controller.can_start(q0, dq0)

    def step(self, k: int, q: NDArray, dq: NDArray) -> NDArray:
        caps = [int(f.size) for f in self.caps if f.active(k * self.dt)]
        self.controller.set_solver_cap(min(caps) if caps else None)
        return self.controller.step(k, q, dq)
