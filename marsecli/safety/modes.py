"""The supervisor's mode machine: running the controller, the protective stop, the hold on the
brakes (:class:`Mode`, latched until the next trial), what starts the stop and which brakes
engage (the module docstring of :mod:`marsecli.safety.supervisor`, action 3)."""

from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from marsecli.robot.arm import N_JOINTS
from marsecli.safety.estimation import StateEstimator
from marsecli.safety.events import BRAKED, EventLog
from marsecli.safety.kernels import (
    EXTERNAL,
    MISMATCH,
    POSITION,
    STALE,
    TRACKING,
    VELOCITY,
    fault_flags,
)
from marsecli.safety.settings import SafeLimits, SafetySettings

__all__ = ["Mode", "ModeMachine"]

_STILL = np.radians(1.0)  # rad/s: "stopped" (the protective stop's target)

Fault = tuple[str, int, float]


class Mode(IntEnum):
    """The supervisor's mode, logged per step (``supervisor_mode``)."""

    RUN = 0
    STOP = 1
    HOLD = 2


class ModeMachine:
    """The mode, the protective stop's start ``stop_at`` (s; None before one) and the holding
    brakes engaged (``brakes`` (7,), one array for the whole trial)."""

    def __init__(self, settings: SafetySettings, limits: SafeLimits) -> None:
        self.settings, self.limits = settings, limits
        self._flags = np.zeros((6, N_JOINTS), bool)  # the per-joint checks' findings

    def reset(self) -> None:
        """Back to running, no brake engaged."""
        self.mode = Mode.RUN
        self.stop_at: float | None = None
        self.brakes = np.zeros(N_JOINTS, bool)

    def faults(
        self,
        q: NDArray,
        dq: NDArray,
        q_d: NDArray,
        fast: NDArray,
        slow: NDArray,
        estimator: StateEstimator,
        fallbacks: int,
    ) -> list[Fault]:
        """What starts the stop at the estimate (q, q̇) with the reference's q_d, the
        residual's fast and slow parts, the estimator's counts and the MPC's consecutive
        ``fallbacks``: (cause, joint, value) each."""
        limits, flags = self.limits, self._flags
        found = []
        counts = estimator.missing > self.settings.dropout_periods or (
            fallbacks > self.settings.stale_periods
        )
        joints = (q, dq, q_d, fast, slow, estimator.frozen, limits.stop_lo, limits.stop_hi)
        if (
            not fault_flags(
                *joints, limits.vmax, limits.track, limits.external, limits.mismatch, flags
            )
            and not counts
        ):
            return found  # most periods: nothing to look at joint by joint
        for row, code, values in (
            (POSITION, "position", q),
            (VELOCITY, "velocity", dq),
            (TRACKING, "tracking", q - q_d),
            (STALE, "stale", np.maximum(estimator.same, estimator.replaced)),
        ):
            found += [(code, int(j), values[j]) for j in np.flatnonzero(flags[row])]
        if estimator.missing > self.settings.dropout_periods:
            found.append(("dropout", 0, estimator.missing))
        for row, code, values in (
            (EXTERNAL, "external-torque", fast),
            (MISMATCH, "model-mismatch", slow),
        ):
            found += [(code, int(j), values[j]) for j in np.flatnonzero(flags[row])]
        if fallbacks > self.settings.stale_periods:
            found.append(("solver-failed", 0, fallbacks))
        return found

    def stop(self, t: float, faults: list[Fault], log: EventLog) -> None:
        """Log the ``faults``, engage the brakes of the joints they brake, and start the stop
        (if running)."""
        for code, joint, value in faults:
            log.event(t, code, joint, value, True)
            if code in BRAKED:
                self.engage(t, np.arange(N_JOINTS) == joint, log)
        if self.mode == Mode.RUN:
            self.mode, self.stop_at = Mode.STOP, t

    def engage(self, t: float, joints: NDArray, log: EventLog) -> None:
        """Engage the holding brakes of ``joints`` (7,) that are not engaged yet, logged."""
        for j in np.flatnonzero(joints & ~self.brakes):
            log.event(t, "brake", int(j), t, True)
        self.brakes |= joints

    def settle(self, t: float, seen: bool, dq: NDArray, log: EventLog) -> None:
        """In the stop: hold once every joint is ``seen`` under 1°/s (the stop complete, every
        brake engaged); engage every brake once the handover time is up."""
        if self.mode == Mode.STOP and seen and np.abs(dq).max() < _STILL:
            self.mode = Mode.HOLD
            log.event(t, "stop-complete", 0, t - self.stop_at, True)
            self.engage(t, np.ones(N_JOINTS, bool), log)  # the brakes hold the stopped arm
        if self.mode == Mode.STOP and t - self.stop_at >= self.limits.handover:
            self.engage(t, np.ones(N_JOINTS, bool), log)  # not stopped, or not seen, in time
