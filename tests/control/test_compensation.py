"""How much of a learned disturbance the learned MPC cancels (:func:`compensation`), against the
CVXPY + Clarabel reference and the limits of its weights."""

import dataclasses

import numpy as np
import pytest

from marsecli.bench.mpc_reference import ReferenceMpc
from marsecli.control.compensation import compensation
from marsecli.disturbance.prediction import accumulate


def test_the_thesis_weights_cancel_part_of_a_learned_disturbance(problem):
    share = compensation(problem, omega=1.0)
    assert np.all(share > 0.05) and np.all(share < 0.95)


@pytest.mark.filterwarnings("ignore::UserWarning")  # CVXPY: the learned problem is not DPP
def test_the_share_matches_the_reference_solver(problem):
    omega = 1.0
    n = problem.horizon
    zd = np.zeros((n + 1, 7, 2))
    zd[:, :, 0] = 0.5 * (problem.z_lo[:, 0] + problem.z_hi[:, 0])
    rates = np.zeros((n, 14))
    rates[:, 7:] = omega
    reference = ReferenceMpc(problem, learned=True)
    base, _ = reference.solve(zd[0], zd, np.zeros((n, 7, 2)))
    pushed, _ = reference.solve(zd[0], zd, accumulate(rates, problem.dt))
    expected = -(pushed[:, 0] - base[:, 0]) / omega  # v₀ = Π₀ on the reference
    assert np.allclose(compensation(problem, omega), expected, rtol=1e-6, atol=1e-8)


def test_a_free_input_cancels_it_and_a_dear_one_hardly(problem):
    assert np.allclose(compensation(dataclasses.replace(problem, r=problem.r * 1e-6)), 1, atol=1e-3)
    shares = [compensation(dataclasses.replace(problem, r=problem.r * s)) for s in (0.1, 1, 10)]
    assert np.all(shares[0] > shares[1]) and np.all(shares[1] > shares[2])
