"""Compiled arithmetic of the plant's RK4 step (:meth:`marsecli.sim.plant.Plant.apply`), by Numba:
everything between the four calls of Pinocchio's ABA. Compiled once per machine (``cache=True``).
"""

import numpy as np
from numba import njit

__all__ = ["combine", "stage"]


@njit(cache=True)
def stage(q, v, dq, dv, c, torque, coulomb, viscous, inv_stribeck):
    """The stage state (q + c·dq, v + c·dv) and the joint torque there: ``torque`` minus the
    friction, Coulomb (smoothed by tanh over the Stribeck velocity) plus viscous."""
    n = q.size
    qs, vs, net = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        qs[i] = q[i] + c * dq[i]
        vs[i] = v[i] + c * dv[i]
        net[i] = torque[i] - coulomb[i] * np.tanh(vs[i] * inv_stribeck) - viscous[i] * vs[i]
    return qs, vs, net


@njit(cache=True)
def combine(q, v, v2, v3, v4, a1, a2, a3, a4, h):
    """The RK4 update of (q, v) from the four stages' velocities (v, v2, v3, v4) and
    accelerations (a1…a4) over a step h."""
    n = q.size
    qn, vn = np.empty(n), np.empty(n)
    for i in range(n):
        qn[i] = q[i] + h / 6 * (v[i] + 2 * v2[i] + 2 * v3[i] + v4[i])
        vn[i] = v[i] + h / 6 * (a1[i] + 2 * a2[i] + 2 * a3[i] + a4[i])
    return qn, vn
