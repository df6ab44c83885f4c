"""The per-joint MPC against CVXPY + Clarabel on the same problem, its KKT certificate, fallback."""

import warnings

import numpy as np
import pytest

from marsecli.control.mpc import MpcProblem, TubeMpc, reference_solve
from marsecli.control.terminal import terminal_ingredients

K1 = -np.array([253, 547, 99, 492, 252, 70, 31.0])
K2 = -np.array([30, 33, 14, 32, 23, 12, 8.0])
Q = np.array([660, 3100, 100, 2500, 650, 50, 10] + [1] * 7, float)
R = np.full(7, 0.01)
NU = np.array([7.5, 5.0, 23.0, 13.0, 124.0, 49.0, 52.0])


@pytest.fixture(scope="module")
def problem(arm):
    t = terminal_ingredients(K1, K2, Q, R, NU, eta=3.6)
    box = arm.limits("exercise")
    z_lo = np.column_stack([box.lower, -np.asarray(arm.velocity_max)])
    z_hi = np.column_stack([box.upper, np.asarray(arm.velocity_max)])
    return MpcProblem.from_ingredients(t.k, t.q, t.r, t.p, t.alpha, t.nu_max, z_lo, z_hi, 10, 1e-3)


def _case(problem, rng, at_limit=False):
    """A reference that accelerates (inputs near their bounds) and a start near the terminal set."""
    steps = np.arange(problem.horizon + 1) * problem.dt
    acc = rng.uniform(-1.3, 1.3, 7) * problem.v_hi
    base = rng.uniform(problem.z_lo[:, 0] + 0.05, problem.z_hi[:, 0] - 0.05)
    vel = rng.uniform(-0.5, 0.5, 7)
    if at_limit:  # heading into the position limit: state constraints bind
        base, vel = problem.z_hi[:, 0] - 2e-3, np.full(7, 0.4)
        acc = np.zeros(7)
    zd = np.zeros((len(steps), 7, 2))
    zd[:, :, 0] = base + vel * steps[:, None] + 0.5 * acc * steps[:, None] ** 2
    zd[:, :, 1] = vel + acc * steps[:, None]
    e = rng.normal(size=(7, 2))
    level = sum(e[j] @ problem.p[j] @ e[j] for j in range(7))
    e *= np.sqrt(problem.alpha * rng.uniform(0.05, 4.0) / level)
    return zd[0] + e, zd


def _compare(problem, count, seed):
    mpc = TubeMpc(problem)
    rng = np.random.default_rng(seed)
    compared = active_input = active_state = 0
    for trial in range(count):
        z0, zd = _case(problem, rng, at_limit=trial % 5 == 0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                pi_ref, cost_ref = reference_solve(problem, z0, zd)
            except ValueError:
                assert not mpc.solve(z0, zd).ok  # both see an infeasible state
                continue
        ours = mpc.solve(z0, zd)
        assert ours.ok
        assert abs(ours.cost - cost_ref) <= 1e-6 * abs(cost_ref)
        # R Δt = 1e-5 makes the cost flat in Π: Clarabel's plan is 1e-8-optimal in cost but only
        # ~1e-3 rad/s² accurate in the input of the lightly weighted joints.
        assert np.abs(
            ours.v0 - (np.einsum("ja,ja->j", problem.k, z0 - zd[0]) + pi_ref[:, 0])
        ).max() < 1e-3 * (1 + np.abs(ours.v0).max())
        compared += 1
        n = problem.horizon
        _, _, bounds, _ = mpc.data(z0, zd)
        for j, jq in enumerate(mpc.joints):
            slack = bounds[j] - jq.g @ ours.pi[j]
            active_input += bool(np.any(slack[: 2 * n] < 1e-7))
            active_state += bool(np.any(slack[2 * n :] < 1e-7))
    return compared, active_input, active_state


def test_same_optimum_as_cvxpy_clarabel(problem):
    compared, active_input, active_state = _compare(problem, 40, seed=0)
    assert compared >= 8 and active_input >= 1, (compared, active_input, active_state)


@pytest.mark.slow
def test_same_optimum_on_a_thousand_states(problem):
    compared, _, _ = _compare(problem, 1000, seed=1)
    assert compared >= 200


def test_solution_is_kkt_certified(problem):
    """Ours satisfies every constraint, and the terminal constraint is tight when μ > 0."""
    mpc = TubeMpc(problem)
    rng = np.random.default_rng(3)
    for _ in range(20):
        z0, zd = _case(problem, rng)
        s = mpc.solve(z0, zd)
        if not s.ok:
            continue
        level = 0.0
        offsets, _, bounds, _ = mpc.data(z0, zd)
        for j, jq in enumerate(mpc.joints):
            r, b = offsets[j], bounds[j]
            assert np.all(jq.g @ s.pi[j] <= b + 1e-9)
            e_n = jq.gam[jq.n] @ s.pi[j] + r[jq.n]
            level += e_n @ jq.pj @ e_n
        assert level <= problem.alpha * (1 + 1e-9)
        if s.mu > 0:
            assert level == pytest.approx(problem.alpha, rel=1e-9)


def test_infeasible_state_falls_back_to_the_saturated_terminal_controller(problem):
    mpc = TubeMpc(problem)
    zd = np.zeros((problem.horizon + 1, 7, 2))
    zd[:, :, 0] = 0.5 * (problem.z_lo[:, 0] + problem.z_hi[:, 0])
    z0 = zd[0] + np.column_stack([np.full(7, 0.3), np.zeros(7)])  # far outside the feasible region
    s = mpc.solve(z0, zd)
    assert not s.ok
    expected = np.clip(np.einsum("ja,ja->j", problem.k, z0 - zd[0]), problem.v_lo, problem.v_hi)
    np.testing.assert_allclose(s.v0, expected)
