"""How the compiled solve reads its inputs: u per joint and the state box's bounds."""

import numpy as np
from numba import njit

__all__ = ["box_bound", "pack"]


@njit(cache=True)
def pack(z0, zd, dd):
    """u = [z₀, z_d,0, …, z_d,N, D₁, …, D_M, 1] per joint from z₀ (7, 2), z_d (N + 1, 7, 2) and
    the learned offsets D (M, 7, 2), M = N or 0 (a nominal MPC)."""
    joints, steps, offsets = z0.shape[0], zd.shape[0], dd.shape[0]
    u = np.empty((joints, 2 * (steps + offsets) + 3))
    for j in range(joints):
        u[j, 0], u[j, 1] = z0[j, 0], z0[j, 1]
        for k in range(steps):
            u[j, 2 + 2 * k] = zd[k, j, 0]
            u[j, 3 + 2 * k] = zd[k, j, 1]
        for k in range(offsets):
            u[j, 2 + 2 * (steps + k)] = dd[k, j, 0]
            u[j, 3 + 2 * (steps + k)] = dd[k, j, 1]
        u[j, -1] = 1.0
    return u


@njit(cache=True)
def box_bound(coefficients, z0, z1):
    """A state-box bound from its coefficients of (z₀, 1) (``bz`` of
    :func:`~marsecli.control.mpc.pivoting.pivot_step`)."""
    return coefficients[0] * z0 + coefficients[1] * z1 + coefficients[2]
