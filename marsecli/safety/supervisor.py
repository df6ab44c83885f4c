"""A safety supervisor around any controller, after IEC 80601-2-78's safe limits and protective
stop: whatever the controller computes, the torque sent to the motors keeps the wearer inside
safe limits, and every intervention is logged as an event (time, cause, joint, value).

Escalating actions:

1. Before the trial, the reference is clamped into the safe set (the joint limits less a margin)
   and its velocity limited (:func:`safe_reference`).
2. Each period, a reading no arm can produce — a position jump or a velocity beyond three times
   the velocity limit's — is replaced by the last plausible one for the controller (an encoder
   glitch); readings replaced for longer than ``stale_periods`` count as stale. A commanded
   torque beyond the torque limits is clamped to them.
3. A measurement or command that is not finite, a joint inside its position margin or beyond
   its safe velocity, a tracking error beyond its bound, or a stale measurement (unchanged for
   ``stale_periods`` while the reference moves) starts the protective stop: the nominal model
   brakes every joint, τ = M₀(−q̇/τ_s) + h₀ within the torque limits, τ_s = stop time / 6, so a
   velocity decays to e⁻⁶ (0.25 %) of itself within the stop time; once every joint is below
   1°/s, a gravity-compensated hold keeps the arm where it stopped, τ = M₀(K_p(q_s − q) − K_d q̇)
   + h₀, q_s clamped into the safe set (a joint that stopped beyond its margin is brought back
   inside). Both are latched until the next trial: a person is never handed back to a
   controller that faulted.

Defaults (:class:`SafetySettings`), and why:

* position margin 3°: at the velocity limit (≤ 2 rad/s) the 1 ms delay, the 3 ms torque lag and
  the braking leave a joint well under a degree past the point it was seen at;
* safe velocity 90 % of the limit: room for the stop's first millisecond;
* tracking bound 15°: therapy motions are slow, a controller this far off has lost the arm;
* reference velocity 80 % of the limit;
* stale after 10 periods of identical readings while the reference moves faster than
  0.05 rad/s: an 18-bit encoder then changes every 0.5 ms, so 10 ms without a change is about 20
  missed counts (at rest identical readings are legitimate);
* stop time 0.3 s; hold gains K_p = 100 s⁻², K_d = 20 s⁻¹ (critically damped, 0.1 s).
"""

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.control.base import FeedbackLinearisation, Reference
from marsecli.errors import InputError
from marsecli.robot.arm import Arm

__all__ = ["EVENTS", "MODES", "SafetySettings", "Supervisor", "safe_reference"]

#: Event codes, in the order of the artifact's ``events/code``.
EVENTS = (
    "reference-clamped",
    "reference-rate-limited",
    "implausible-reading",
    "torque-clamped",
    "nonfinite",
    "position",
    "velocity",
    "tracking",
    "stale",
    "stop-complete",
)
#: Supervisor modes, logged per step.
MODES = ("run", "stop", "hold")
_STILL = np.radians(1.0)  # rad/s: "stopped" (the protective stop's target)
_MOVING = 0.05  # rad/s: a reference this fast must move the measurement


@dataclass(frozen=True)
class SafetySettings:
    """Thresholds of the supervisor (module docstring for the defaults' reasoning)."""

    position_margin_deg: float = 3.0
    velocity_share: float = 0.9
    tracking_deg: float = 15.0
    reference_velocity_share: float = 0.8
    stale_periods: int = 10
    stop_time_s: float = 0.3
    hold_kp: float = 100.0
    hold_kd: float = 20.0

    def __post_init__(self) -> None:
        if self.position_margin_deg < 0 or self.tracking_deg <= 0 or self.stale_periods < 2:
            raise InputError("[safety] needs margin >= 0, tracking_deg > 0, stale_periods >= 2")
        if not (0 < self.velocity_share <= 1 and 0 < self.reference_velocity_share <= 1):
            raise InputError("[safety] velocity shares must be in (0, 1]")
        if self.stop_time_s <= 0 or self.hold_kp <= 0 or self.hold_kd <= 0:
            raise InputError("[safety] stop_time_s, hold_kp and hold_kd must be positive")


def safe_reference(
    arm: Arm, reference: Reference, limits: str, settings: SafetySettings
) -> tuple[Reference, list[tuple[float, str, int, float]]]:
    """The reference clamped into the joint limits less the margin, its velocity limited to
    the reference share of the velocity limit (integrated, so position and velocity agree),
    and the events of what changed (the first time per joint and cause)."""
    box = arm.limits(limits)
    margin = np.radians(settings.position_margin_deg)
    lo, hi = np.asarray(box.lower) + margin, np.asarray(box.upper) - margin
    vmax = settings.reference_velocity_share * np.asarray(arm.velocity_max, float)
    dt = reference.dt
    q = np.empty_like(reference.q)
    q[0] = np.clip(reference.q[0], lo, hi)
    for k in range(1, len(q)):
        step = np.clip(reference.q[k] - q[k - 1], -vmax * dt, vmax * dt)
        q[k] = np.clip(q[k - 1] + step, lo, hi)
    events = []
    clamped = (reference.q < lo) | (reference.q > hi)
    changed = np.abs(q - reference.q) > 1e-12
    for j in range(7):
        if clamped[:, j].any():
            k = int(np.argmax(clamped[:, j]))
            events.append((k * dt, "reference-clamped", j, float(reference.q[k, j])))
        elif changed[:, j].any():
            k = int(np.argmax(changed[:, j]))
            events.append((k * dt, "reference-rate-limited", j, float(reference.dq[k, j])))
    if not changed.any():
        return reference, events
    dq = np.gradient(q, dt, axis=0)
    return Reference(q, dq, np.gradient(dq, dt, axis=0), dt), events


class Supervisor:
    """Wraps a controller (``reset(steps)``, ``step(k, q, dq) -> τ``, ``signals``) with the
    checks and actions of the module docstring; ``events`` lists (t, code, joint, value)."""

    def __init__(
        self,
        controller,
        model: pin.Model,
        arm: Arm,
        reference: Reference,
        limits: str,
        settings: SafetySettings,
    ) -> None:
        self.controller, self.reference, self.settings = controller, reference, settings
        self.fl = FeedbackLinearisation(model)
        box = arm.limits(limits)
        margin = np.radians(settings.position_margin_deg)
        self._lo, self._hi = np.asarray(box.lower) + margin, np.asarray(box.upper) - margin
        self._vlimit = np.asarray(arm.velocity_max, float)
        self._vmax = settings.velocity_share * self._vlimit
        self._range = (np.asarray(box.lower, float), np.asarray(box.upper, float))
        self._tmin, self._tmax = np.asarray(arm.torque_min), np.asarray(arm.torque_max)
        self._track = np.radians(settings.tracking_deg)
        self._brake = 6.0 / settings.stop_time_s

    def reset(self, steps: int) -> None:
        """Back to running the controller, with room for ``steps`` logged steps."""
        self.controller.reset(steps)
        self.mode, self.events = 0, []
        self.stop_at: float | None = None
        self._active: set[tuple[str, int]] = set()
        self._last = None
        self._same = 0
        self._good: tuple[NDArray, NDArray] | None = None
        self._replaced = 0
        self._hold = np.zeros(7)
        self._modes = np.zeros(steps)

    def signals(self, steps: int) -> dict[str, NDArray]:
        out = self.controller.signals(steps)
        out["supervisor_mode"] = np.repeat(self._modes[:steps, None], 7, 1)
        return out

    def _event(self, t: float, code: str, joint: int, value: float, active: bool) -> None:
        """Log an episode's start once; ``active`` False ends it."""
        key = (code, joint)
        if active and key not in self._active:
            self.events.append((t, code, joint, float(value)))
            self._active.add(key)
        elif not active:
            self._active.discard(key)

    def _plausible(self, t: float, q: NDArray, dq: NDArray) -> tuple[NDArray, NDArray, bool]:
        """The reading, or the last plausible one in its place; and whether it was replaced."""
        limit = 3.0 * self._vmax / self.settings.velocity_share
        finite = np.all(np.isfinite(q)) and np.all(np.isfinite(dq))
        if self._good is None or not finite:
            return q, dq, False
        periods = self._replaced + self._same + 1  # since the reading last changed
        jump = np.abs(q - self._good[0]) > limit * self.reference.dt * periods
        wild = jump | (np.abs(dq) > limit)
        self._event(t, "implausible-reading", int(np.argmax(wild)), q[np.argmax(wild)], wild.any())
        if wild.any():
            self._replaced += 1
            return self._good[0], self._good[1], True
        self._replaced = 0
        return q, dq, False

    def _faults(self, k: int, q: NDArray, dq: NDArray) -> list[tuple[str, int, float]]:
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            return [("nonfinite", int(np.argmin(np.isfinite(q) & np.isfinite(dq))), np.nan)]
        q_d, dq_d, _ = self.reference.at(k)
        found = []
        for j in np.flatnonzero((q < self._lo) | (q > self._hi)):
            found.append(("position", int(j), q[j]))
        for j in np.flatnonzero(np.abs(dq) > self._vmax):
            found.append(("velocity", int(j), dq[j]))
        for j in np.flatnonzero(np.abs(q - q_d) > self._track):
            found.append(("tracking", int(j), q[j] - q_d[j]))
        self._same = (
            self._same + 1 if self._last is not None and np.array_equal(q, self._last) else 0
        )
        self._last = q.copy()
        if self._same >= self.settings.stale_periods and np.abs(dq_d).max() > _MOVING:
            found.append(("stale", int(np.argmax(np.abs(dq_d))), self._same))
        if self._replaced > self.settings.stale_periods:
            found.append(("stale", 0, self._replaced))
        return found

    def step(self, k: int, q: NDArray, dq: NDArray) -> NDArray:
        """The torque for the motors at step ``k``."""
        t = k * self.reference.dt
        q, dq, replaced = self._plausible(t, q, dq)
        if not replaced and np.all(np.isfinite(q)) and np.all(np.isfinite(dq)):
            self._good = (q.copy(), dq.copy())
        faults = self._faults(k, q, dq)
        if self.mode == 0 and faults:
            for code, joint, value in faults:
                self._event(t, code, joint, value, True)
            self.mode, self.stop_at = 1, t
        if self.mode == 0:
            tau = self.controller.step(k, q, dq)
            if not np.all(np.isfinite(tau)):
                self._event(t, "nonfinite", int(np.argmin(np.isfinite(tau))), np.nan, True)
                self.mode, self.stop_at = 1, t
            else:
                clipped = np.clip(tau, self._tmin, self._tmax)
                for j in range(7):
                    self._event(t, "torque-clamped", j, tau[j], clipped[j] != tau[j])
                self._modes[k] = 0
                return clipped
        # The fallback's model sees only readings an arm can have: non-finite ones replaced (the
        # hold position, rest), the rest bounded to the joint ranges and 3x the velocity limit.
        finite_q = np.clip(np.where(np.isfinite(q), q, self._hold), self._range[0], self._range[1])
        speed = 3.0 * self._vlimit
        finite_dq = np.clip(np.where(np.isfinite(dq), dq, 0.0), -speed, speed)
        if self.mode == 1 and np.abs(finite_dq).max() < _STILL:
            self.mode, self._hold = 2, np.clip(finite_q, self._lo, self._hi)
            self._event(t, "stop-complete", 0, t - self.stop_at, True)
        if self.mode == 1:
            nu = -self._brake * finite_dq
        else:
            nu = self.settings.hold_kp * (self._hold - finite_q) - self.settings.hold_kd * finite_dq
        self._modes[k] = self.mode
        return np.clip(self.fl.torque(finite_q, finite_dq, nu), self._tmin, self._tmax)
