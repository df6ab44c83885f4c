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
* safe velocity 95 % of the limit, the reference at 80 % and 10 rad/s² (three times the
  exercises' largest acceleration), the barrier between them at 85 % with α = 100 s⁻¹ (10 ms,
  twice the loop's latency of 3 ms of lag and two periods). A controller tracking a reference at
  its fastest overshoots it by a few per cent: a barrier at the reference's own bound (80 %)
  with α = 200 s⁻¹ (one latency) cut in at every such peak and its cut ν = α(v̄ − q̇) rang with
  the drive's lag, so that the torque chattered (fxt-sta-ppc on elbow flexion, subject 1: 144
  cut steps, 2.7 % of the torque's power above 50 Hz, p99 slew 6.7 % of the range per ms; now
  22, 0.5 %, 3.3 %); 85 % with α = 200 s⁻¹ let a chattering explicit smc-erl on the encoder's
  readings reach the safe velocity (a protective stop), 90 % let a wrist driven flat out pass
  its limit;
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

The parts, one job each: :mod:`~marsecli.safety.settings` (the thresholds and the bounds
derived from them), :mod:`~marsecli.safety.reference` (action 1), :mod:`~marsecli.safety.
estimation` (the state estimate), :mod:`~marsecli.safety.observer` (the momentum observer),
:mod:`~marsecli.safety.barrier` (the barrier, the allocation, the stop's deceleration),
:mod:`~marsecli.safety.modes` (the mode machine) and :mod:`~marsecli.safety.events` (the
events), their per-joint arithmetic compiled in :mod:`~marsecli.safety.kernels`;
:class:`Supervisor` runs them each period.
"""

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.control.base import Reference, mass_matrix
from marsecli.control.protocol import Controller, MpcStatus
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.safety.barrier import Barrier
from marsecli.safety.estimation import StateEstimator
from marsecli.safety.events import EVENTS, STOPS, Event, EventLog
from marsecli.safety.kernels import shaped, slew_box, within
from marsecli.safety.modes import Mode, ModeMachine
from marsecli.safety.observer import MomentumObserver
from marsecli.safety.reference import safe_reference
from marsecli.safety.settings import SafeLimits, SafetySettings

__all__ = [
    "EVENTS",
    "STOPS",
    "Event",
    "Mode",
    "SafetySettings",
    "Supervisor",
    "safe_reference",
]


class Supervisor:
    """Wraps a controller (:class:`~marsecli.control.protocol.Controller`; its MPC's status is
    watched) with the checks and actions of the module docstring. ``sequence`` returns the
    packet counter of the latest reading (a drop-out leaves it unchanged; without it every
    reading counts as new). ``events`` lists (t, code, joint, value); ``brakes`` (7,) flags the
    holding brakes to engage; ``mode`` is the :class:`~marsecli.safety.modes.Mode`."""

    def __init__(
        self,
        controller: Controller,
        model: pin.Model,
        arm: Arm,
        reference: Reference,
        limits: str,
        settings: SafetySettings,
        sequence: Callable[[], int] | None = None,
    ) -> None:
        self.controller, self.reference, self.settings = controller, reference, settings
        self.model, self.data = model, model.createData()
        self.sequence = sequence
        self.dt = dt = reference.dt
        self.limits = bounds = SafeLimits.of(arm, limits, settings, dt)
        self.estimator = StateEstimator(model, self.data, reference, settings, bounds, sequence)
        self.observer = MomentumObserver(settings, dt)
        self.barrier = Barrier(bounds, settings.barrier_rate)
        self.machine = ModeMachine(settings, bounds)
        self._zero = np.zeros(N_JOINTS)
        speed = 3.0 * bounds.vlimit  # the model's velocity bound: 3x the limit
        self._speed = (-speed, speed)

    @property
    def mode(self) -> Mode:
        return self.machine.mode

    @property
    def stop_at(self) -> float | None:
        """When the protective stop started, s (None: no stop)."""
        return self.machine.stop_at

    @property
    def brakes(self) -> NDArray:
        return self.machine.brakes

    @property
    def events(self) -> list[Event]:
        return self.log.events

    def reset(self, steps: int) -> None:
        """Back to running the controller, with room for ``steps`` logged steps."""
        self.controller.reset(steps)
        self.machine.reset()
        self.log = EventLog()
        self.estimator.reset()
        self.observer.reset()
        self._fallbacks = 0
        self._modes = np.zeros(steps)
        self._requests = np.full((steps, N_JOINTS), np.nan)
        self._last_tau = np.zeros(N_JOINTS)  # the last command passed on: the drives start at zero
        self._box = np.stack([self.limits.tmin, self.limits.tmax])  # the step's torque box
        self._shaped = np.empty((5, N_JOINTS))  # the command as the limits shape it
        self._braking = np.zeros((steps, N_JOINTS))
        self._residuals = np.zeros((steps, N_JOINTS))

    def signals(self, steps: int) -> dict[str, NDArray]:
        out = self.controller.signals(steps)
        out["supervisor_mode"] = np.repeat(self._modes[:steps, None], N_JOINTS, 1)
        out["brakes"] = self._braking[:steps]
        out["residual"] = self._residuals[:steps]
        out["tau_request"] = self._requests[:steps]
        return out

    def step(self, k: int, q: NDArray, dq: NDArray) -> NDArray:
        """The torque for the motors at step ``k``."""
        t = k * self.dt
        limits, machine, log = self.limits, self.machine, self.log
        q, dq, trusted = self.estimator.estimate(k, q, dq, machine.mode == Mode.RUN, log)
        seen = np.count_nonzero(trusted) == N_JOINTS
        # The model sees only states an arm can have: bounded to the joint ranges and 3x the
        # velocity limit (a wild estimate is caught by the checks; the model must not overflow).
        q, dq = within(q, limits.lower, limits.upper), within(dq, *self._speed)
        model, data = self.model, self.data
        mass = mass_matrix(model, data, q)
        coriolis = pin.computeCoriolisMatrix(model, data, q, dq)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        bias = coriolis @ dq + gravity  # h₀ = C₀q̇ + g₀, from the terms the observer needs
        delivered = self.estimator.delivered
        fast, slow = self.observer.update(dq, mass, coriolis, gravity, seen, delivered)
        residual = self._residuals[k]  # the observer's r = fast + slow, stored for the log
        np.add(fast, slow, out=residual)
        q_d, _, _ = self.reference.at(k)
        faults = machine.faults(q, dq, q_d, fast, slow, self.estimator, self._fallbacks)
        if faults:
            machine.stop(t, faults, log)
        tau = None
        if limits.slew is not None:  # what the drives can reach from the last command
            slew_box(self._last_tau, limits.slew, limits.tmin, limits.tmax, self._box)
        lo, hi = box = self._box[0], self._box[1]
        if machine.mode == Mode.RUN:
            tau = self.controller.step(k, q, dq)
            self._requests[k] = tau
            status = self.controller.mpc_status
            failed = status == MpcStatus.FALLBACK
            self._fallbacks = self._fallbacks + 1 if failed else 0
            log.event(t, "solver-fallback", 0, status, failed)
            if np.count_nonzero(np.isfinite(tau)) < N_JOINTS:
                machine.stop(t, [("nonfinite", int(np.argmin(np.isfinite(tau))), np.nan)], log)
            else:  # the barrier acts on the torque the drives can deliver
                out = self._shaped  # limited, reached, where each changed it
                shaped(tau, limits.tmin, limits.tmax, lo, hi, self._last_tau, out)
                log.episodes(t, "torque-clamped", out[2], tau)
                log.episodes(t, "torque-slew-limited", out[3], out[4])
                tau = self.barrier.limit(t, out[1], q, dq, mass, bias, box, log)
        machine.settle(t, seen, dq, log)
        if machine.mode != Mode.RUN:  # the stop, or the hold on the brakes, with what the
            # model leaves out
            nu = self.barrier.braking(q, dq, mass) if machine.mode == Mode.STOP else self._zero
            tau = self.barrier.allocate(nu, mass, bias - residual, box)
        clipped = within(tau, lo, hi)
        self._last_tau = clipped
        self._modes[k] = machine.mode
        self._braking[k] = machine.brakes
        self.estimator.advance(q, dq, clipped, machine.brakes)
        return clipped
