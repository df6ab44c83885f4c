"""A safety supervisor around any controller, after IEC 80601-2-78's safe limits and protective
stop: whatever the controller computes, the torque sent to the motors keeps the wearer inside
safe limits, and every intervention is logged as an event (time, cause, joint, value).

What it knows is the nominal model, the joint, velocity and torque limits, and the drives' and
bus's specifications (torque lag, reading delay); never the plant itself.

State estimate. Each period the nominal model predicts the next reading from the last estimate
and the torque the drives deliver (the command through the lag, ``delay`` periods back). A
joint's reading is replaced by its prediction when it is not finite, when it is one no arm can
produce (a jump from the last trusted reading, or a velocity, beyond what three times the
velocity limit allows: an encoder glitch), when no new packet came (the bus's counter did not
advance: a drop-out), or when its encoder is frozen (the same value for ``stale_periods`` while
its reference moved on). The controller, the checks and the stop all work on this estimate, so a
stop never trusts a stale reading. A momentum observer on the nominal model (De Luca's residual,
r = K_O(p − p₀ − ∫(τ + Cᵀq̇ − g + r)dt), p = M₀q̇) estimates the torque the model does not
explain; its fast part (r less its ``residual_window_s`` average) is a spasm, a lost or
saturated drive — anything pushing a joint — and its slow part a mismatch of the parameters. The
observer is armed after five of its time constants, once r has settled on what the model leaves
out at the start (friction, the wearer's arm), which becomes the slow part's start.

Escalating actions:

1. Before the trial the reference is clamped into the safe set (the joint limits less the
   position margin) and its velocity and acceleration are limited (:func:`safe_reference`).
2. Each period: a replaced reading (above) is logged; a torque beyond the limits is clamped,
   and so is a torque the drive cannot reach within the period, beyond its slew limit
   (``torque_slew_share`` of the joint's torque range per millisecond) from the last command:
   the step's torque box is the limits within ± that slew of it, and every torque the
   supervisor passes on, its own in a stop included, stays inside it. The command then passes
   a velocity barrier on the acceleration it implies through M₀, ν ≤ α(v̄⁺ − q̇) and
   ν ≥ −α(v̄⁻ + q̇) (a control barrier function of −v̄⁻ ≤ q̇ ≤ v̄⁺), where the bound towards a
   limit is the lesser of the barrier speed and √(2 a d), the speed that half the joint's torque
   over its own inertia (a) still stops within the distance d left to the stop margin. A
   command the barrier cuts is allocated by a small QP: the torque within the step's box whose
   acceleration is nearest in M₀'s metric, so a saturated joint does not turn M₀'s coupling
   into accelerations of the others. An MPC falling back to its terminal controller is logged.
3. A measurement or command that is not finite, a joint inside its stop margin or beyond its
   safe velocity, a tracking error beyond its bound, a frozen encoder, readings missing for
   more than ``dropout_periods``, readings replaced for more than ``stale_periods``, an MPC
   fallback for longer than ``stale_periods`` (solver failed), a fast residual beyond
   ``external_share`` of the joint's torque limit, or a slow one beyond ``mismatch_share``,
   start the protective stop. The joint that is pushed, overloaded, too fast, at its margin or
   blind has its holding brake engaged at once. The others are braked on the nominal model with
   what the observer says it leaves out, τ = M₀ν + h₀ − r (allocated as above), ν = −q̇/τ_s
   with τ_s = stop time / 8, harder where that would not stop a joint before its limit (v²/2d)
   and with half its torque while it is faster than the barrier. Two thirds into the stop
   time, every brake engages on whatever still moves or is not seen; once every joint is seen
   (fresh, trusted readings) under 1°/s the stop is complete and the arm rests on its brakes,
   the motors compensating gravity and the residual (τ = h₀ − r). This is a category-1 stop
   (controlled, then held by the brakes), latched until the next trial: a person is never
   handed back to a controller that faulted.

Defaults (:class:`SafetySettings`), and why:

* position margin 3° for the reference, stop margin 1°: a joint that tracks is never near the
  stop margin, and at the barrier's speed the drive stops a joint well within a degree;
* safe velocity 95 % of the limit, the barrier at 80 % with α = 200 s⁻¹ (5 ms, the loop's
  latency: 3 ms of lag and two periods), the reference at 80 % and 10 rad/s² (three times the
  exercises' largest acceleration);
* tracking bound 15°: therapy motions are slow, a controller this far off has lost the arm;
* frozen after 10 periods of identical readings while the reference moved on by 1°: an 18-bit
  encoder changes every 0.5 ms at 0.05 rad/s, but friction holds a joint still for tens of
  milliseconds when it turns, so the reference's travel, not the time alone, tells a frozen
  encoder from a joint at rest (a frozen moving joint also shows in the residual); readings
  missing for 3 periods (bus frames are late by a period at times; 3 ms of prediction are good
  to micro-radians);
* stop time 0.3 s;
* observer gain K_O = 50 s⁻¹ (a 20 ms residual: a spasm is seen within tens of milliseconds,
  the velocity's quantisation noise is averaged out); fast and slow residuals at 50 % of the
  joint's torque limit, slow average over 1 s: with the T3.4 wearers, whose arms the nominal
  model does not have, fault-free trials of every controller reach about 30 % (the elbow and
  the shoulder), so half the drive is the least that is not an arm;
* drives: torque lag 3 ms, readings one period old (the plant's, docs/robot.md); the
  torque slew limit the drive's, none by default as the plant's default drive has none (``marse
  simulate`` takes the plant's ``torque_slew_share``: in ``pipelines/*.toml`` 10 % of the
  joint's torque range per millisecond, the drive's current ramp, :mod:`marsecli.sim.plant`).
"""

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import quadprog
from numpy.typing import NDArray

from marsecli.control.base import Reference, mass_matrix
from marsecli.errors import InputError
from marsecli.robot.arm import Arm

__all__ = ["EVENTS", "MODES", "STOPS", "SafetySettings", "Supervisor", "safe_reference"]

#: Events that start the protective stop.
STOPS = (
    "nonfinite",
    "position",
    "velocity",
    "tracking",
    "stale",
    "dropout",
    "external-torque",
    "model-mismatch",
    "solver-failed",
)
#: Event codes, in the order of the artifact's ``events/code``: what is logged and acted on
#: without a stop, the stop's causes, and the stop's own steps.
EVENTS = (
    "reference-clamped",
    "reference-rate-limited",
    "implausible-reading",
    "torque-clamped",
    "torque-slew-limited",
    "velocity-limited",
    "solver-fallback",
    *STOPS,
    "brake",
    "stop-complete",
)
#: Causes that also engage the holding brake of their joint at once: it is pushed, overloaded,
#: too fast, at its limit, or not seen.
_BRAKED = ("external-torque", "model-mismatch", "velocity", "position", "stale")
#: Supervisor modes, logged per step.
MODES = ("run", "stop", "hold")
_STILL = np.radians(1.0)  # rad/s: "stopped" (the protective stop's target)
_MOVING = 0.05  # rad/s: a reference this fast must move the measurement


@dataclass(frozen=True)
class SafetySettings:
    """Thresholds of the supervisor (module docstring for the defaults' reasoning)."""

    position_margin_deg: float = 3.0
    stop_margin_deg: float = 1.0
    velocity_share: float = 0.95
    barrier_share: float = 0.8
    barrier_rate: float = 200.0
    tracking_deg: float = 15.0
    reference_velocity_share: float = 0.8
    reference_acceleration: float = 10.0
    stale_periods: int = 10
    freeze_travel_deg: float = 1.0
    dropout_periods: int = 3
    stop_time_s: float = 0.3
    observer_gain: float = 50.0
    external_share: float = 0.5
    mismatch_share: float = 0.5
    residual_window_s: float = 1.0
    actuator_lag_s: float = 0.003
    delay_periods: int = 1
    torque_slew_share: float = 0.0

    def __post_init__(self) -> None:
        if not 0 <= self.stop_margin_deg <= self.position_margin_deg:
            raise InputError("[safety] needs 0 <= stop_margin_deg <= position_margin_deg")
        if self.tracking_deg <= 0 or self.stale_periods < 2:
            raise InputError("[safety] needs tracking_deg > 0 and stale_periods >= 2")
        shares = (self.velocity_share, self.barrier_share, self.reference_velocity_share)
        if not all(0 < s <= 1 for s in shares):
            raise InputError("[safety] velocity shares must be in (0, 1]")
        positive = {
            "stop_time_s": self.stop_time_s,
            "barrier_rate": self.barrier_rate,
            "observer_gain": self.observer_gain,
            "reference_acceleration": self.reference_acceleration,
            "external_share": self.external_share,
            "mismatch_share": self.mismatch_share,
            "residual_window_s": self.residual_window_s,
        }
        wrong = [name for name, value in positive.items() if not value > 0]
        if wrong:
            raise InputError(f"[safety] {', '.join(wrong)} must be positive")
        if not self.torque_slew_share >= 0:
            raise InputError(
                "[safety] torque_slew_share (of the torque range per ms) must be >= 0; 0: no "
                "slew limit"
            )
        if self.dropout_periods < 0 or self.delay_periods < 0 or self.actuator_lag_s < 0:
            raise InputError("[safety] dropout_periods, delay_periods and actuator_lag_s >= 0")


def safe_reference(
    arm: Arm, reference: Reference, limits: str, settings: SafetySettings
) -> tuple[Reference, list[tuple[float, str, int, float]]]:
    """The reference clamped into the joint limits less the margin, with its velocity and
    acceleration limited (the reference shares of the velocity limit and
    ``reference_acceleration``), and the events of what changed (each episode's start, per
    joint and cause).

    A causal tracker of the given reference: each period it moves at the velocity that lands
    on the given position, held within the given velocity ± √(2 a |e|) for the error e still to
    close (so it catches up after a jump without overshooting), within the acceleration limit
    of the last velocity, within the velocity limit and, towards a bound of the safe set,
    within the speed that still stops there (√(2 a d)). A reference inside all limits comes
    back unchanged."""
    box = arm.limits(limits)
    margin = np.radians(settings.position_margin_deg)
    lo, hi = np.asarray(box.lower) + margin, np.asarray(box.upper) - margin
    vmax = settings.reference_velocity_share * np.asarray(arm.velocity_max, float)
    accel = settings.reference_acceleration
    dt = reference.dt
    q = np.empty_like(reference.q)
    q[0] = np.clip(reference.q[0], lo, hi)
    v = np.clip(reference.dq[0], -vmax, vmax)
    for k in range(1, len(q)):
        error = reference.q[k] - q[k - 1]
        catch = np.sqrt(2.0 * accel * np.abs(error))
        wanted = np.clip(error / dt, reference.dq[k] - catch, reference.dq[k] + catch)
        v = np.clip(np.clip(wanted, v - accel * dt, v + accel * dt), -vmax, vmax)
        room = np.maximum(q[k - 1] - lo, 0.0), np.maximum(hi - q[k - 1], 0.0)
        v = np.clip(v, -np.sqrt(2.0 * accel * room[0]), np.sqrt(2.0 * accel * room[1]))
        q[k] = np.clip(q[k - 1] + v * dt, lo, hi)
        v = (q[k] - q[k - 1]) / dt
    events = []
    clamped = (reference.q < lo) | (reference.q > hi)
    changed = np.abs(q - reference.q) > 1e-9
    for j in range(7):
        edges = np.flatnonzero(np.diff(np.concatenate([[0], changed[:, j], [0]]).astype(int)))
        for start, end in zip(edges[::2], edges[1::2], strict=True):
            beyond = np.flatnonzero(clamped[start:end, j])
            if len(beyond):
                k = start + beyond[0]
                events.append((k * dt, "reference-clamped", j, float(reference.q[k, j])))
            else:
                events.append(
                    (start * dt, "reference-rate-limited", j, float(reference.dq[start, j]))
                )
    if not changed.any():
        return reference, events
    dq = np.gradient(q, dt, axis=0)
    return Reference(q, dq, np.gradient(dq, dt, axis=0), dt), sorted(events)


class Supervisor:
    """Wraps a controller (``reset(steps)``, ``step(k, q, dq) -> τ``, ``signals``; an MPC's
    ``status`` is watched when it has one) with the checks and actions of the module docstring.
    ``sequence`` returns the packet counter of the latest reading (a drop-out leaves it
    unchanged; without it every reading counts as new). ``events`` lists (t, code, joint,
    value); ``brakes`` (7,) flags the holding brakes to engage."""

    def __init__(
        self,
        controller,
        model: pin.Model,
        arm: Arm,
        reference: Reference,
        limits: str,
        settings: SafetySettings,
        sequence=None,
    ) -> None:
        self.controller, self.reference, self.settings = controller, reference, settings
        self.model, self.data = model, model.createData()
        self.sequence = sequence
        self.dt = dt = reference.dt
        box = arm.limits(limits)
        self._range = (np.asarray(box.lower, float), np.asarray(box.upper, float))
        stop = np.radians(settings.stop_margin_deg)
        self._stop_lo, self._stop_hi = self._range[0] + stop, self._range[1] - stop
        self._vlimit = np.asarray(arm.velocity_max, float)
        self._vmax = settings.velocity_share * self._vlimit
        self._vbar = settings.barrier_share * self._vlimit
        self._tmin, self._tmax = np.asarray(arm.torque_min), np.asarray(arm.torque_max)
        span = self._tmax - self._tmin
        share = settings.torque_slew_share
        self._slew = share * span * dt / 1e-3 if share > 0 else None  # N m per period
        scale = np.maximum(-self._tmin, self._tmax)
        self._external = settings.external_share * scale
        self._mismatch = settings.mismatch_share * scale
        self._track = np.radians(settings.tracking_deg)
        self._travel = np.radians(settings.freeze_travel_deg)
        self._reach = 0.5 * np.minimum(-self._tmin, self._tmax)  # torque a barrier counts on
        self._brake = 8.0 / settings.stop_time_s
        self._handover = 2.0 * settings.stop_time_s / 3.0  # then the brakes stop what still moves
        lag = settings.actuator_lag_s
        self._decay = float(np.exp(-dt / lag)) if lag > 0 else 0.0
        self._smooth = dt / settings.residual_window_s
        self._arming = max(1, round(5.0 / (settings.observer_gain * dt)))  # 5 time constants
        self._zero = np.zeros(7)
        self._eye = np.eye(7)

    def reset(self, steps: int) -> None:
        """Back to running the controller, with room for ``steps`` logged steps."""
        self.controller.reset(steps)
        self.mode, self.events = 0, []
        self.stop_at: float | None = None
        self.brakes = np.zeros(7, bool)
        self._active: set[tuple[str, int]] = set()
        self._packet = None
        self._missing = 0
        self._last = None  # the previous reading, for the frozen-encoder count
        self._same = np.zeros(7, int)
        self._stuck = np.zeros(7, bool)
        self._since = self.reference.q[0].copy()  # the reference when each reading last changed
        self._replaced = np.zeros(7, int)
        self._age = np.zeros(7, int)
        self._fallbacks = 0
        self._predicted: tuple[NDArray, NDArray] | None = None
        self._motor = np.zeros(7)  # the drives' torque, as the lag makes it
        self._delivered = [np.zeros(7)] * (self.settings.delay_periods + 1)
        self._observer: dict | None = None
        self._modes = np.zeros(steps)
        self._requests = np.full((steps, 7), np.nan)
        self._last_tau = np.zeros(7)  # the last command passed on: the drives start at zero
        self._lo, self._hi = self._tmin, self._tmax  # the step's torque box
        self._braking = np.zeros((steps, 7))
        self._residuals = np.zeros((steps, 7))

    def signals(self, steps: int) -> dict[str, NDArray]:
        out = self.controller.signals(steps)
        out["supervisor_mode"] = np.repeat(self._modes[:steps, None], 7, 1)
        out["brakes"] = self._braking[:steps]
        out["residual"] = self._residuals[:steps]
        out["tau_request"] = self._requests[:steps]
        return out

    def _event(self, t: float, code: str, joint: int, value: float, active: bool) -> None:
        """Log an episode's start once; ``active`` False ends it."""
        key = (code, joint)
        if active and key not in self._active:
            self.events.append((t, code, joint, float(value)))
            self._active.add(key)
        elif not active:
            self._active.discard(key)

    def _episodes(self, t: float, code: str, flags: NDArray, values: NDArray) -> None:
        for j in range(7):
            self._event(t, code, j, values[j], bool(flags[j]))

    def _estimate(self, k: int, q: NDArray, dq: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """The state estimate (q, q̇) and which joints' readings it trusts (module docstring)."""
        t = k * self.dt
        packet = None if self.sequence is None else self.sequence()
        fresh = packet is None or packet != self._packet
        self._packet = packet
        self._missing = 0 if fresh else self._missing + 1
        finite = np.isfinite(q) & np.isfinite(dq)
        q_d, _, _ = self.reference.at(k)
        if fresh and self._last is not None:
            changed = q != self._last
            self._same = np.where(changed, 0, self._same + 1)
            self._since = np.where(changed, q_d, self._since)
        if fresh:
            self._last = q.copy()
        # Frozen: unchanged while tracking a reference that moved on by more than the freeze
        # travel, and until it changes.
        moving = np.abs(q_d - self._since) > self._travel if self.mode == 0 else False
        self._stuck = (self._same >= self.settings.stale_periods) & (self._stuck | moving)
        self._frozen = self._stuck | (self._replaced > self.settings.stale_periods)
        if self._predicted is None:  # the first reading: nothing to compare it with
            self._anchor = np.where(finite, q, self.reference.q[0])
            return self._anchor.copy(), np.where(finite, dq, 0.0), finite
        q_pred, dq_pred = self._predicted
        limit = 3.0 * self._vlimit  # no arm moves this fast: a reading that says so is wrong
        with np.errstate(invalid="ignore"):
            jump = np.abs(q - self._anchor) > limit * self.dt * (self._age + 1)
            wild = fresh & finite & (jump | (np.abs(dq) > limit))
        self._episodes(t, "implausible-reading", wild, np.where(finite, q, np.nan))
        self._replaced = np.where(wild, self._replaced + 1, 0)
        trusted = finite & ~wild & ~self._frozen & fresh
        self._anchor = np.where(trusted, q, self._anchor)  # the last trusted reading
        self._age = np.where(trusted, 0, self._age + 1)  # periods since it
        return np.where(trusted, q, q_pred), np.where(trusted, dq, dq_pred), trusted

    def _residual(
        self, dq: NDArray, mass: NDArray, coriolis: NDArray, gravity: NDArray, trusted: bool
    ) -> NDArray:
        """The momentum observer's residual (fast and slow parts, each (7,)), advanced over the
        period just measured from M₀, C₀ and g₀ at the estimate; held while the readings are
        not trusted."""
        beta = gravity - coriolis.T @ dq
        p = mass @ dq
        obs = self._observer
        if obs is None:
            self._observer = obs = {"p0": p, "sum": np.zeros(7), "r": np.zeros(7), "n": 0}
        elif trusted:
            obs["sum"] = obs["sum"] + (self._delivered[0] - obs["beta"] + obs["r"]) * self.dt
            obs["r"] = self.settings.observer_gain * (p - obs["p0"] - obs["sum"])
            obs["n"] += 1
            if obs["n"] == self._arming:  # settled on what the model leaves out: armed
                obs["slow"] = obs["r"].copy()
            elif obs["n"] > self._arming:
                obs["slow"] = obs["slow"] + (obs["r"] - obs["slow"]) * self._smooth
        else:  # held: re-anchored so the residual resumes where it stopped
            obs["sum"] = p - obs["p0"] - obs["r"] / self.settings.observer_gain
        obs["beta"] = beta
        if obs["n"] < self._arming:
            return self._zero, self._zero
        return obs["r"] - obs["slow"], obs["slow"]

    def _faults(
        self, k: int, q: NDArray, dq: NDArray, fast: NDArray, slow: NDArray
    ) -> list[tuple[str, int, float]]:
        q_d, _, _ = self.reference.at(k)
        found = []
        for j in np.flatnonzero((q < self._stop_lo) | (q > self._stop_hi)):
            found.append(("position", int(j), q[j]))
        for j in np.flatnonzero(np.abs(dq) > self._vmax):
            found.append(("velocity", int(j), dq[j]))
        for j in np.flatnonzero(np.abs(q - q_d) > self._track):
            found.append(("tracking", int(j), q[j] - q_d[j]))
        for j in np.flatnonzero(self._frozen):
            found.append(("stale", int(j), max(self._same[j], self._replaced[j])))
        if self._missing > self.settings.dropout_periods:
            found.append(("dropout", 0, self._missing))
        for j in np.flatnonzero(np.abs(fast) > self._external):
            found.append(("external-torque", int(j), fast[j]))
        for j in np.flatnonzero(np.abs(slow) > self._mismatch):
            found.append(("model-mismatch", int(j), slow[j]))
        if self._fallbacks > self.settings.stale_periods:
            found.append(("solver-failed", 0, self._fallbacks))
        return found

    def _stop(self, t: float, faults: list[tuple[str, int, float]]) -> None:
        for code, joint, value in faults:
            self._event(t, code, joint, value, True)
            if code in _BRAKED:
                self._engage(t, np.arange(7) == joint)
        if self.mode == 0:
            self.mode, self.stop_at = 1, t

    def _engage(self, t: float, joints: NDArray) -> None:
        """Engage the holding brakes of ``joints`` (7,) that are not engaged yet, logged."""
        for j in np.flatnonzero(joints & ~self.brakes):
            self._event(t, "brake", int(j), t, True)
        self.brakes |= joints

    def _barrier(
        self, t: float, tau: NDArray, q: NDArray, dq: NDArray, mass: NDArray, bias: NDArray
    ) -> NDArray:
        """The command with its implied acceleration kept inside the velocity barrier, whose
        bound towards a limit is also the speed that half the joint's torque, over its own
        inertia, can still stop before the stop margin: √(2 a d)."""
        nu = np.linalg.solve(mass, tau - bias)
        rate = self.settings.barrier_rate
        reach = self._reach / np.diag(mass)
        up = np.sqrt(2.0 * reach * np.maximum(self._stop_hi - q, 0.0))
        down = np.sqrt(2.0 * reach * np.maximum(q - self._stop_lo, 0.0))
        lo = -rate * (np.minimum(self._vbar, down) + dq)
        hi = rate * (np.minimum(self._vbar, up) - dq)
        kept = np.clip(nu, lo, hi)
        cut = kept != nu
        self._episodes(t, "velocity-limited", cut, dq)
        if not cut.any():
            return tau
        return self._allocate(kept, mass, bias, (lo, hi))

    def _allocate(self, nu: NDArray, mass: NDArray, bias: NDArray, box=None) -> NDArray:
        """The torque M₀ν' + h₀ within the step's torque box (the limits within the slew of the
        last command) whose acceleration ν' is nearest to ``nu`` in M₀'s metric (and within
        ``box``, bounds on ν', when that can be met): a small QP, so a saturated joint does not
        turn M₀'s coupling into accelerations of the others; ``nu`` itself when its torque is
        within the box."""
        tau = mass @ nu + bias
        lo, hi = self._lo, self._hi
        if np.all(tau >= lo) and np.all(tau <= hi):
            return tau
        rows = [mass, -mass]
        bounds = [lo - bias, bias - hi]
        if box is not None:
            rows, bounds = [*rows, self._eye, -self._eye], [*bounds, box[0], -box[1]]
        try:
            best = quadprog.solve_qp(mass, mass @ nu, np.vstack(rows).T, np.concatenate(bounds), 0)[
                0
            ]
        except ValueError:  # the box cannot be met within the limits: the limits alone
            return self._allocate(nu, mass, bias) if box is not None else np.clip(tau, lo, hi)
        return mass @ best + bias

    def _braking_acceleration(self, q: NDArray, dq: NDArray, mass: NDArray) -> NDArray:
        """The stop's deceleration: −q̇/τ_s, harder where that would not stop a joint before
        the limit it moves towards (v²/2d for the distance d left), and with half the joint's
        torque (over its own inertia) while it is faster than the barrier."""
        room = np.where(dq > 0, self._range[1] - q, q - self._range[0])
        needed = dq**2 / (2.0 * np.maximum(room, 1e-3))
        fast = np.where(np.abs(dq) > self._vbar, self._reach / np.diag(mass), 0.0)
        return -np.sign(dq) * np.maximum.reduce([self._brake * np.abs(dq), needed, fast])

    def step(self, k: int, q: NDArray, dq: NDArray) -> NDArray:
        """The torque for the motors at step ``k``."""
        t = k * self.dt
        q, dq, trusted = self._estimate(k, q, dq)
        seen = bool(trusted.all())
        # The model sees only states an arm can have: bounded to the joint ranges and 3x the
        # velocity limit (a wild estimate is caught by the checks; the model must not overflow).
        q = np.clip(q, self._range[0], self._range[1])
        speed = 3.0 * self._vlimit
        dq = np.clip(dq, -speed, speed)
        model, data = self.model, self.data
        mass = mass_matrix(model, data, q)
        coriolis = pin.computeCoriolisMatrix(model, data, q, dq)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        bias = coriolis @ dq + gravity  # h₀ = C₀q̇ + g₀, from the terms the observer needs
        fast, slow = self._residual(dq, mass, coriolis, gravity, seen)
        self._residuals[k] = fast + slow
        faults = self._faults(k, q, dq, fast, slow)
        if faults:
            self._stop(t, faults)
        tau = None
        if self._slew is not None:  # what the drives can reach from the last command
            self._lo = np.maximum(self._tmin, self._last_tau - self._slew)
            self._hi = np.minimum(self._tmax, self._last_tau + self._slew)
        if self.mode == 0:
            tau = self.controller.step(k, q, dq)
            self._requests[k] = tau
            status = getattr(self.controller, "status", 0)
            self._fallbacks = self._fallbacks + 1 if status == 2 else 0
            self._event(t, "solver-fallback", 0, status, status == 2)
            if not np.all(np.isfinite(tau)):
                self._stop(t, [("nonfinite", int(np.argmin(np.isfinite(tau))), np.nan)])
            else:  # the barrier acts on the torque the drives can deliver
                limited = np.clip(tau, self._tmin, self._tmax)
                self._episodes(t, "torque-clamped", limited != tau, tau)
                reached = np.clip(limited, self._lo, self._hi)
                self._episodes(
                    t, "torque-slew-limited", reached != limited, limited - self._last_tau
                )
                tau = self._barrier(t, reached, q, dq, mass, bias)
        if self.mode == 1 and seen and np.abs(dq).max() < _STILL:
            self.mode = 2
            self._event(t, "stop-complete", 0, t - self.stop_at, True)
            self._engage(t, np.ones(7, bool))  # the brakes hold the stopped arm
        if self.mode == 1 and t - self.stop_at >= self._handover:
            self._engage(t, np.ones(7, bool))  # not stopped, or not seen, in time
        if self.mode > 0:  # the stop, or the hold on the brakes, with what the model leaves out
            nu = self._braking_acceleration(q, dq, mass) if self.mode == 1 else self._zero
            tau = self._allocate(nu, mass, bias - (fast + slow))
        clipped = np.clip(tau, self._lo, self._hi)
        self._last_tau = clipped
        self._modes[k] = self.mode
        self._braking[k] = self.brakes
        self._advance(q, dq, clipped)
        return clipped

    def _advance(self, q: NDArray, dq: NDArray, tau: NDArray) -> None:
        """The drives' torque through the lag, and the prediction of the next reading under the
        torque delivered over the period it spans (``delay`` periods back)."""
        half = np.sqrt(self._decay)
        delivered = tau + (self._motor - tau) * half  # over the period just commanded
        self._motor = tau + (self._motor - tau) * self._decay
        self._delivered = [*self._delivered[1:], delivered]
        torque = self._delivered[0]
        acc = pin.aba(self.model, self.data, q, dq, torque)
        q_next, dq_next = q + dq * self.dt + 0.5 * acc * self.dt**2, dq + acc * self.dt
        held = self.brakes  # a braked joint stays where it is
        self._predicted = (np.where(held, q, q_next), np.where(held, 0.0, dq_next))
