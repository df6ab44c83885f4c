"""The bench's referee where the terminal ellipsoid is active (:mod:`marsecli.bench.mpc`,
:func:`marsecli.bench.mpc_reference.lagrangian_solve`): on a state on the edge of the feasible
region, where Clarabel's interior point leaves the first input 1e-5 loose, it must side with the
optimum, not with the looser plan."""

import numpy as np
import pytest

from marsecli.bench.mpc import (
    ClarabelPeer,
    _at_boundary,
    _cost,
    _reference,
    _reference_agrees,
    _State,
)
from marsecli.bench.mpc_reference import lagrangian_solve
from marsecli.control.mpc import MpcSolution, TubeMpc


@pytest.fixture(scope="module")
def edge_state(problem):
    """marse, the state, its solution, the condensed problem and Clarabel's plan at a class-B
    state (seed 1: Clarabel's first input 3e-5 from marse's, its cost within 1e-8)."""
    mpc = TubeMpc(problem)
    rng = np.random.default_rng(1)
    zd = _reference(problem, rng, problem.horizon + 1, False)
    z0 = _at_boundary(mpc, zd, rng)
    solution = mpc.solve(z0, zd, relax=True)
    qp = mpc.condensed(z0, zd)
    return mpc, _State(z0, zd, True), solution, qp, ClarabelPeer(qp, True).solve(qp)


def _level(qp, v):
    e = np.einsum("jak,jk->ja", qp.t, v) + qp.c
    return float(np.einsum("ja,jab,jb->", e, qp.p, e))


def test_the_referee_finds_the_optimum(edge_state):
    """Feasible, no costlier than Clarabel's plan, the ellipsoid binding (μ > 0)."""
    _, _, solution, qp, clarabel = edge_state
    assert solution.status == "optimal" and solution.mu > 0
    assert np.abs(clarabel[:, 0] - solution.v0).max() > 1e-6  # the case the referee decides
    v = lagrangian_solve(qp)
    assert _level(qp, v) <= qp.alpha * (1 + 1e-12)
    assert _level(qp, v) == pytest.approx(qp.alpha, rel=1e-9)
    z = np.einsum("jmk,jk->jm", qp.g, v)
    assert np.all(z <= qp.z_hi + 1e-9) and np.all(z >= qp.z_lo - 1e-9)
    assert np.all(v <= qp.v_hi + 1e-12) and np.all(v >= qp.v_lo - 1e-12)
    assert _cost(qp, v) <= _cost(qp, clarabel) + 1e-12 * abs(_cost(qp, clarabel))


def test_the_verdict_sides_with_the_optimum(edge_state):
    """marse's optimum is judged right, Clarabel's looser plan (as if it were marse's) wrong."""
    mpc, state, solution, qp, clarabel = edge_state
    loose = MpcSolution(clarabel[:, 0], solution.mu, "optimal", None, clarabel)
    assert _reference_agrees(mpc, {}, state, solution, qp)
    assert not _reference_agrees(mpc, {}, state, loose, qp)
