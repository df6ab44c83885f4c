"""How much of a learned disturbance the learning-based MPC (4.24), (4.34) acts on: set by its
cost, measured per joint as the share of a constant learned acceleration that the first input
cancels."""

import numpy as np
from numpy.typing import NDArray

from marsecli.control.mpc import MpcProblem, TubeMpc
from marsecli.disturbance.prediction import accumulate
from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS

__all__ = ["compensation"]


def compensation(problem: MpcProblem, omega: float = 1e-3) -> NDArray:
    """Per joint, −Δv₀/ω: the share of a constant learned acceleration ω on q̈ (the prediction's
    D of :func:`~marsecli.disturbance.prediction.accumulate`) that the learned MPC's first input
    cancels, at rest on the centre of the state box with no constraint active. 1 would cancel it
    outright; the weights Q, R, P and the horizon decide, since over N steps a disturbance moves
    the predicted velocity by only NΔtω and the position by ½(NΔt)²ω."""
    mpc = TubeMpc(problem, learned=True)
    n = problem.horizon
    zd = np.zeros((n + 1, N_JOINTS, 2))
    zd[:, :, 0] = 0.5 * (problem.z_lo[:, 0] + problem.z_hi[:, 0])
    z0 = zd[0].copy()
    rates = np.zeros((n, 2 * N_JOINTS))
    rates[:, N_JOINTS:] = omega
    base = mpc.solve(z0, zd, np.zeros((n, N_JOINTS, 2)))
    pushed = mpc.solve(z0, zd, accumulate(rates, problem.dt))
    if not (base.ok and pushed.ok):
        raise InputError("the MPC has no interior optimum at rest: check its input box")
    return -(pushed.v0 - base.v0) / omega
