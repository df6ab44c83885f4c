"""The MPC's feasible region on a grid (Fig. 3.9): it holds the terminal region Ω_α, and ends
inside the grid."""

import numpy as np

from marsecli.control.regions import feasible_grid


def test_the_feasible_region_holds_the_terminal_region_and_ends_inside_the_grid(arm, problem):
    box = arm.limits("exercise")
    grid = feasible_grid(problem, 0.5 * (np.asarray(box.lower) + np.asarray(box.upper)), 3, 21)
    assert grid.feasible.shape == (21, 21) and grid.e[10] == 0 and grid.de[10] == 0
    states = np.stack(np.meshgrid(grid.e, grid.de), -1)
    level = np.einsum("...i,ij,...j->...", states, problem.p[3], states)
    assert grid.feasible[level <= problem.alpha].all()
    assert not grid.feasible[[0, -1]][:, [0, -1]].any()  # the corners, 3 half-widths out
    assert grid.feasible.sum() > (level <= problem.alpha).sum()
