"""Compiled arithmetic of the plant's RK4 step (:meth:`marsecli.sim.plant.Plant.apply`), by Numba:
everything between the four calls of Pinocchio's ABA. Compiled once per machine (``cache=True``).

The stage buffers are arrays (3, n) of (q, v, net joint torque); ``friction`` is (3, n): the
Coulomb level, the viscous coefficient and 1/(Stribeck velocity) per joint.
"""

import numpy as np
from numba import njit

__all__ = ["combine", "sense", "stage", "torques"]


@njit(cache=True)
def stage(q, v, dq, dv, c, torque, friction, out):
    """The stage state (q + c·dq, v + c·dv) into out[0], out[1], and the joint torque there into
    out[2]: ``torque`` minus the friction, Coulomb (smoothed by tanh over the Stribeck velocity)
    plus viscous."""
    for i in range(q.size):
        out[0, i] = q[i] + c * dq[i]
        vs = v[i] + c * dv[i]
        out[1, i] = vs
        out[2, i] = torque[i] - friction[0, i] * np.tanh(vs * friction[2, i]) - friction[1, i] * vs


@njit(cache=True)
def combine(q, v, v2, v3, v4, a1, a2, a3, a4, h):
    """The RK4 update of (q, v) in place from the four stages' velocities (v, v2, v3, v4) and
    accelerations (a1…a4) over a step h; whether the result is finite."""
    finite = True
    for i in range(q.size):
        q[i] += h / 6 * (v[i] + 2 * v2[i] + 2 * v3[i] + v4[i])
        v[i] += h / 6 * (a1[i] + 2 * a2[i] + 2 * a3[i] + a4[i])
        finite &= np.isfinite(q[i]) and np.isfinite(v[i])
    return finite


@njit(cache=True)
def torques(tau_cmd, limits, motor, decay, external, out):
    """The command saturated at ``limits`` (rows lower, upper), and the motor torque through the
    first-order lag over a step: at its start, middle and end (τ → command with factor ``decay``
    per step; no lag at all when it is 0), each plus the ``external`` torque, into the rows of
    ``out`` (3, n); the motor torque ``motor`` advanced to the step's end in place."""
    half = np.sqrt(decay)
    for i in range(tau_cmd.size):
        command = min(max(tau_cmd[i], limits[0, i]), limits[1, i])
        out[0, i] = (command if decay == 0.0 else motor[i]) + external[i]
        out[1, i] = command + (motor[i] - command) * half + external[i]
        motor[i] = command + (motor[i] - command) * decay
        out[2, i] = motor[i] + external[i]


@njit(cache=True)
def sense(q, last, resolution, dt, noise):
    """The encoder's reading of q (quantised to ``resolution``) and the velocity from its
    difference with the ``last`` reading, plus ``noise``."""
    n = q.size
    reading, velocity = np.empty(n), np.empty(n)
    for i in range(n):
        reading[i] = np.round(q[i] / resolution) * resolution
        velocity[i] = (reading[i] - last[i]) / dt + noise[i]
    return reading, velocity
