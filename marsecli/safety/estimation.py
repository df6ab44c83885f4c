"""The supervisor's state estimate: which readings it trusts, and the prediction of the next
reading on the nominal model that replaces those it does not (the module docstring of
:mod:`marsecli.safety.supervisor`, "State estimate")."""

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.robot.arm import N_JOINTS
from marsecli.safety.events import EventLog
from marsecli.safety.kernels import lagged, predict, reading_counts, trusted_estimate
from marsecli.safety.settings import SafeLimits, SafetySettings

__all__ = ["StateEstimator"]


class StateEstimator:
    """Each period: the estimate (q, q̇) from a reading and the prediction, with the counts the
    checks use (``missing`` periods without a packet, ``same`` periods of an unchanged reading,
    ``replaced`` periods of implausible readings, ``frozen`` joints); then :meth:`advance`
    predicts the next reading from the torque the drives deliver (``delivered``)."""

    def __init__(
        self,
        model: pin.Model,
        data: pin.Data,
        reference: Reference,
        settings: SafetySettings,
        limits: SafeLimits,
        sequence: Callable[[], int] | None,
    ) -> None:
        self.model, self.data, self.reference = model, data, reference
        self.settings, self.limits, self.sequence = settings, limits, sequence
        self.dt = dt = reference.dt
        lag = settings.actuator_lag_s
        self._decay = float(np.exp(-dt / lag)) if lag > 0 else 0.0
        self._half = float(np.sqrt(self._decay))  # over half a period

    def reset(self) -> None:
        """Forget the readings: the next one is the first."""
        self._packet = None
        self.missing = 0
        self._last = np.zeros(N_JOINTS)  # the previous reading, for the frozen-encoder count
        self._read = False  # whether there was one
        self._counts = np.zeros((2, N_JOINTS), int)  # periods unchanged, periods replaced
        self.same, self.replaced = self._counts
        self._flags = np.zeros((3, N_JOINTS), bool)  # stuck, finite, frozen
        self._since = self.reference.q[0].copy()  # the reference when each reading last changed
        self._age = np.zeros(N_JOINTS, int)
        self._predicted: NDArray | None = None  # (2, 7): the next reading's q, q̇
        self._motor = np.zeros(N_JOINTS)  # the drives' torque, as the lag makes it
        # the torques delivered over the last delay + 1 periods, a ring: the oldest at _turn
        self._delivered = np.zeros((self.settings.delay_periods + 1, N_JOINTS))
        self._turn = 0
        self._out = np.empty((5, N_JOINTS))  # trusted_estimate's rows, overwritten each period

    @property
    def delivered(self) -> NDArray:
        """The torque (7,) the drives delivered over the period just measured, N m."""
        return self._delivered[self._turn]

    def estimate(
        self, k: int, q: NDArray, dq: NDArray, running: bool, log: EventLog
    ) -> tuple[NDArray, NDArray, NDArray]:
        """The state estimate (q, q̇) and which joints' readings it trusts; implausible readings
        are logged. A frozen encoder is told by the reference moving on only while
        ``running`` (the controller tracks it)."""
        t = k * self.dt
        packet = None if self.sequence is None else self.sequence()
        fresh = packet is None or packet != self._packet
        self._packet = packet
        self.missing = 0 if fresh else self.missing + 1
        q_d, _, _ = self.reference.at(k)
        travel, stale = self.limits.travel, self.settings.stale_periods
        flags, compare = self._flags, fresh and self._read
        reading_counts(
            q,
            dq,
            fresh,
            compare,
            q_d,
            running,
            travel,
            stale,
            self._counts,
            self._since,
            self._last,
            flags,
        )
        self._read = self._read or fresh
        finite, self.frozen = flags[1].copy(), flags[2].copy()
        if self._predicted is None:  # the first reading: nothing to compare it with
            self._anchor = np.where(finite, q, self.reference.q[0])
            return self._anchor.copy(), np.where(finite, dq, 0.0), finite
        out = self._out
        trusted_estimate(
            q,
            dq,
            fresh,
            finite,
            self.frozen,
            self.limits.vlimit,
            self.dt,
            self._anchor,
            self._age,
            self.replaced,
            self._predicted,
            out,
        )
        log.episodes(t, "implausible-reading", out[3], out[2])
        return out[0], out[1], out[4] != 0.0

    def advance(self, q: NDArray, dq: NDArray, tau: NDArray, brakes: NDArray) -> None:
        """The drives' torque through the lag, and the prediction of the next reading under the
        torque delivered over the period it spans (``delay`` periods back); a joint whose brake
        is engaged (``brakes`` (7,)) stays where it is."""
        ring, turn = self._delivered, self._turn  # over the period just commanded, in the
        lagged(tau, self._motor, self._half, self._decay, ring[turn])  # oldest's place
        self._turn = turn = (turn + 1) % len(ring)
        acc = pin.aba(self.model, self.data, q, dq, ring[turn])
        if self._predicted is None:
            self._predicted = np.empty((2, N_JOINTS))
        predict(q, dq, acc, brakes, self.dt, self.dt**2, self._predicted)
