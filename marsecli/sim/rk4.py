"""Compiled arithmetic of the plant's RK4 step (:meth:`marsecli.sim.plant.Plant.apply`), by Numba:
everything between the four calls of Pinocchio's ABA, each a single call on a few preallocated
arrays. Compiled once per machine (``cache=True``).

The arrays live in one workspace ``work`` (:data:`ROWS`, n), so that each compiled call takes
one array for them: rows 0–3 the state (q, v, the motor torque, the current loop's torque),
then per RK4 stage s its (q, v, net joint torque, acceleration) from row ``STAGES + 4 s``, then
the applied torque at a step's start, middle and end and the Coulomb level, the viscous
coefficient and 1/(Stribeck velocity) per joint from row ``FORCES``.
"""

import numpy as np
from numba import njit

__all__ = ["FORCES", "ROWS", "STAGES", "combine", "first", "sense", "stage", "torques", "wearer"]

#: The workspace's first stage row, first force row, and its rows.
STAGES, FORCES, ROWS = 4, 20, 26


@njit(cache=True)
def _net(work, row, i, vs):
    """Joint i's torque at velocity ``vs``: the applied torque of force row ``row`` minus the
    friction, Coulomb (smoothed by tanh over the Stribeck velocity) plus viscous."""
    return (
        work[FORCES + row, i]
        - work[FORCES + 3, i] * np.tanh(vs * work[FORCES + 5, i])
        - work[FORCES + 4, i] * vs
    )


@njit(cache=True)
def first(work):
    """The first stage, (q, v) and the net torque at the step's start."""
    for i in range(work.shape[1]):
        work[STAGES, i] = work[0, i]
        work[STAGES + 1, i] = work[1, i]
        work[STAGES + 2, i] = _net(work, 0, i, work[1, i])


@njit(cache=True)
def stage(work, a, s, c):
    """Stage ``s`` (1–3) from the previous one, whose acceleration ``a`` it keeps: (q + c·v_{s−1},
    v + c·a_{s−1}) and the net torque there under the applied torque of the step's middle
    (stages 1, 2) or end (stage 3)."""
    row = (s + 1) // 2
    this, last = STAGES + 4 * s, STAGES + 4 * (s - 1)
    for i in range(work.shape[1]):
        work[last + 3, i] = a[i]
        work[this, i] = work[0, i] + c * work[last + 1, i]
        vs = work[1, i] + c * a[i]
        work[this + 1, i] = vs
        work[this + 2, i] = _net(work, row, i, vs)


@njit(cache=True)
def combine(work, a4, h):
    """The RK4 update of (q, v) in place from the four stages' velocities and accelerations
    (the last, ``a4``, given) over a step h; whether the result is finite."""
    finite = True
    for i in range(work.shape[1]):
        v2, v3, v4 = work[STAGES + 5, i], work[STAGES + 9, i], work[STAGES + 13, i]
        a1, a2, a3 = work[STAGES + 3, i], work[STAGES + 7, i], work[STAGES + 11, i]
        work[0, i] += h / 6 * (work[1, i] + 2 * v2 + 2 * v3 + v4)
        work[1, i] += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4[i])
        finite &= np.isfinite(work[0, i]) and np.isfinite(work[1, i])
    return finite


@njit(cache=True)
def torques(tau_cmd, limits, decay, external, work):
    """The command saturated at ``limits`` (rows lower, upper), and the motor torque (row 2)
    through the first-order lag over a step: at its start, middle and end (τ → command with
    factor ``decay`` per step; no lag at all when it is 0), each plus the ``external`` torque,
    into the applied rows; the motor torque advanced to the step's end in place."""
    half = np.sqrt(decay)
    for i in range(tau_cmd.size):
        command = min(max(tau_cmd[i], limits[0, i]), limits[1, i])
        motor = work[2, i]
        work[FORCES, i] = (command if decay == 0.0 else motor) + external[i]
        work[FORCES + 1, i] = command + (motor - command) * half + external[i]
        work[2, i] = command + (motor - command) * decay
        work[FORCES + 2, i] = work[2, i] + external[i]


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
