"""The supervisor's torque shaping: the velocity barrier on the acceleration a command implies,
the allocation of a torque within the step's box nearest in M₀'s metric (a small QP), and the
protective stop's deceleration (the module docstring of :mod:`marsecli.safety.supervisor`,
actions 2 and 3)."""

import numpy as np
import quadprog
from numpy.linalg import _umath_linalg
from numpy.typing import NDArray

from marsecli.robot.arm import N_JOINTS
from marsecli.safety.events import EventLog
from marsecli.safety.kernels import barrier_bounds
from marsecli.safety.settings import SafeLimits

__all__ = ["Barrier"]

Box = tuple[NDArray, NDArray]


class Barrier:
    """The velocity barrier −v̄⁻ ≤ q̇ ≤ v̄⁺ at ``rate`` (1/s) within ``limits``, the allocation
    and the stop's deceleration."""

    def __init__(self, limits: SafeLimits, rate: float) -> None:
        self.limits, self.rate = limits, rate
        self._eye = np.eye(N_JOINTS)
        self._uncut = np.zeros(N_JOINTS, bool)
        self._bounds = np.empty((3, N_JOINTS))  # the bounds on ν and ν kept within them

    def limit(
        self,
        t: float,
        tau: NDArray,
        q: NDArray,
        dq: NDArray,
        mass: NDArray,
        bias: NDArray,
        torque: Box,
        log: EventLog,
    ) -> NDArray:
        """The command with its implied acceleration kept inside the velocity barrier, whose
        bound towards a limit is also the speed that half the joint's torque, over its own
        inertia, can still stop before the stop margin: √(2 a d); a cut is logged and the
        command allocated within the step's ``torque`` box (min, max)."""
        limits = self.limits
        nu = _umath_linalg.solve1(mass, tau - bias, signature="dd->d")  # np.linalg.solve's
        # own routine without its Python-side checks, a third of its time; a singular M₀ fills
        # ν with NaN there, refused here as np.linalg.solve refuses it (no NaN to the drives)
        if nu[0] != nu[0]:
            raise np.linalg.LinAlgError("Singular matrix")
        lo, hi, kept = self._bounds
        bounds = (limits.reach, limits.stop_lo, limits.stop_hi, limits.vbar, self.rate)
        if not barrier_bounds(nu, mass, q, dq, *bounds, lo, hi, kept):
            log.episodes(t, "velocity-limited", self._uncut, dq)
            return tau
        log.episodes(t, "velocity-limited", kept != nu, dq)
        return self.allocate(kept, mass, bias, torque, (lo, hi))

    def allocate(
        self, nu: NDArray, mass: NDArray, bias: NDArray, torque: Box, box: Box | None = None
    ) -> NDArray:
        """The torque M₀ν' + h₀ within the ``torque`` box (min, max: the limits within the slew
        of the last command) whose acceleration ν' is nearest to ``nu`` in M₀'s metric (and
        within ``box``, bounds on ν', when that can be met): a small QP, so a saturated joint
        does not turn M₀'s coupling into accelerations of the others; ``nu`` itself when its
        torque is within the box."""
        tau = mass @ nu + bias
        lo, hi = torque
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
            if box is not None:
                return self.allocate(nu, mass, bias, torque)
            return np.minimum(np.maximum(tau, lo), hi)
        return mass @ best + bias

    def braking(self, q: NDArray, dq: NDArray, mass: NDArray) -> NDArray:
        """The stop's deceleration: −q̇/τ_s, harder where that would not stop a joint before
        the limit it moves towards (v²/2d for the distance d left), and with half the joint's
        torque (over its own inertia) while it is faster than the barrier."""
        limits = self.limits
        room = np.where(dq > 0, limits.upper - q, q - limits.lower)
        needed = dq**2 / (2.0 * np.maximum(room, 1e-3))
        fast = np.where(np.abs(dq) > limits.vbar, limits.reach / np.diag(mass), 0.0)
        return -np.sign(dq) * np.maximum.reduce([limits.brake * np.abs(dq), needed, fast])
