"""Compiled arithmetic of the plant's RK4 step (:meth:`marsecli.sim.plant.Plant.apply`), by Numba:
everything between the four calls of Pinocchio's ABA, each a single call on a few preallocated
arrays. Compiled once per machine (``cache=True``).

The arrays: ``state`` (4, n) holds q, v, the motor torque and the current loop's torque;
``stages`` (4, 4, n) holds per RK4 stage its (q, v, net joint torque, acceleration);
``forces`` (6, n) holds the applied torque at a step's start, middle and end, then the Coulomb
level, the viscous coefficient and 1/(Stribeck velocity) per joint.
"""

import numpy as np
from numba import njit

__all__ = ["combine", "first", "sense", "stage", "torques", "wearer"]


@njit(cache=True)
def _net(forces, row, i, vs):
    """Joint i's torque at velocity ``vs``: the applied torque ``forces[row]`` minus the
    friction, Coulomb (smoothed by tanh over the Stribeck velocity) plus viscous."""
    return forces[row, i] - forces[3, i] * np.tanh(vs * forces[5, i]) - forces[4, i] * vs


@njit(cache=True)
def first(state, stages, forces):
    """The first stage, (q, v) and the net torque at the step's start, into ``stages[0]``."""
    for i in range(state.shape[1]):
        stages[0, 0, i] = state[0, i]
        stages[0, 1, i] = state[1, i]
        stages[0, 2, i] = _net(forces, 0, i, state[1, i])


@njit(cache=True)
def stage(state, stages, forces, a, s, c):
    """Stage ``s`` (1–3) from the previous one, whose acceleration ``a`` it keeps in
    ``stages[s − 1, 3]``: (q + c·v_{s−1}, v + c·a_{s−1}) and the net torque there under the
    applied torque of the step's middle (stages 1, 2) or end (stage 3)."""
    row = (s + 1) // 2
    for i in range(state.shape[1]):
        stages[s - 1, 3, i] = a[i]
        stages[s, 0, i] = state[0, i] + c * stages[s - 1, 1, i]
        vs = state[1, i] + c * a[i]
        stages[s, 1, i] = vs
        stages[s, 2, i] = _net(forces, row, i, vs)


@njit(cache=True)
def combine(state, stages, a4, h):
    """The RK4 update of (q, v) in place from the four stages' velocities and accelerations
    (the last, ``a4``, given) over a step h; whether the result is finite."""
    finite = True
    for i in range(state.shape[1]):
        v2, v3, v4 = stages[1, 1, i], stages[2, 1, i], stages[3, 1, i]
        a1, a2, a3 = stages[0, 3, i], stages[1, 3, i], stages[2, 3, i]
        state[0, i] += h / 6 * (state[1, i] + 2 * v2 + 2 * v3 + v4)
        state[1, i] += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4[i])
        finite &= np.isfinite(state[0, i]) and np.isfinite(state[1, i])
    return finite


@njit(cache=True)
def torques(tau_cmd, limits, motor, decay, external, out):
    """The command saturated at ``limits`` (rows lower, upper), and the motor torque through the
    first-order lag over a step: at its start, middle and end (τ → command with factor ``decay``
    per step; no lag at all when it is 0), each plus the ``external`` torque, into the rows
    0–2 of ``out``; the motor torque ``motor`` advanced to the step's end in place."""
    half = np.sqrt(decay)
    for i in range(tau_cmd.size):
        command = min(max(tau_cmd[i], limits[0, i]), limits[1, i])
        out[0, i] = (command if decay == 0.0 else motor[i]) + external[i]
        out[1, i] = command + (motor[i] - command) * half + external[i]
        motor[i] = command + (motor[i] - command) * decay
        out[2, i] = motor[i] + external[i]


@njit(cache=True)
def sense(q, last, resolution, dt, noise, out):
    """The encoder's reading of q (quantised to ``resolution``) into ``out[0]`` and the
    velocity from its difference with the ``last`` reading, plus ``noise``, into ``out[1]``;
    ``last`` becomes this reading."""
    for i in range(q.size):
        reading = np.round(q[i] / resolution) * resolution
        out[0, i] = reading
        out[1, i] = (reading - last[i]) / dt + noise[i]
        last[i] = reading


@njit(cache=True)
def wearer(force, jac, r, out):
    """Into ``out`` the joint torques J_pᵀ f of the vertical force ``force`` (N) at a point
    ``r`` (world-aligned, from the joint's origin) of a joint whose Jacobian (6, n), world-aligned
    at its origin, is ``jac``: J_p = J_lin − [r]× J_ang, so J_pᵀ f = F (J_lin,z + r_y J_ang,x −
    r_x J_ang,y)."""
    for i in range(out.size):
        out[i] = force * (jac[2, i] + r[1] * jac[3, i] - r[0] * jac[4, i])
