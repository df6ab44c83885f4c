"""The MPC's feasible region (Fig. 3.9): the states of one joint's (e, ė) plane from which a plan
reaches the terminal region Ω_α within the horizon, found by solving on a grid."""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.control.mpc import MpcProblem, TubeMpc
from marsecli.robot.arm import N_JOINTS

__all__ = ["FeasibleGrid", "feasible_grid"]


@dataclass(frozen=True)
class FeasibleGrid:
    """Joint ``joint``'s errors ``e`` (n,) rad and rates ``de`` (n,) rad/s, and ``feasible``
    (n, n) booleans: row a, column b is the state (e[b], de[a]) about ``centre``."""

    joint: int
    e: NDArray
    de: NDArray
    feasible: NDArray


def feasible_grid(
    problem: MpcProblem, centre: NDArray, joint: int = 3, points: int = 61
) -> FeasibleGrid:
    """Solve the MPC from every state of a ``points`` × ``points`` grid spanning three times
    Ω_α's half-widths in joint ``joint``'s (e, ė) plane, the arm at rest on ``centre`` (7,) rad
    otherwise and the reference held there; a state is feasible where the solve is optimal."""
    solver = TubeMpc(problem)
    horizon = np.zeros((problem.horizon + 1, N_JOINTS, 2))
    horizon[:, :, 0] = centre
    p = problem.p[joint]
    reach = np.sqrt(problem.alpha * np.diag(np.linalg.inv(p)))  # the ellipse's half-widths
    e = np.linspace(-3 * reach[0], 3 * reach[0], points)
    de = np.linspace(-3 * reach[1], 3 * reach[1], points)
    feasible = np.zeros((len(de), len(e)), bool)
    for a, rate in enumerate(de):
        for b, err in enumerate(e):
            z0 = np.column_stack([centre, np.zeros(N_JOINTS)])
            z0[joint] += (err, rate)
            solver.reset()
            feasible[a, b] = solver.solve(z0, horizon).ok
    return FeasibleGrid(joint, e, de, feasible)
