"""The per-joint MPC against CVXPY + Clarabel on the same problem, against its active-set path,
its KKT certificate, the feasibility certificate, dual mode and fallback."""

import warnings

import numpy as np
import pytest

from marsecli.bench.mpc_reference import ReferenceMpc, reference_solve
from marsecli.control.base import joint_step
from marsecli.control.mpc import TubeMpc
from marsecli.control.mpc.packing import pack


def mpc_case(problem, rng, at_limit=False, spread=2.0):
    """A reference that accelerates (inputs near their bounds) and a start near the terminal set
    (its level up to ``spread`` × α: outside it too when ``spread`` > 1)."""
    steps = np.arange(problem.horizon + 1) * problem.dt
    acc = rng.uniform(-1.3, 1.3, 7) * problem.v_hi
    base = rng.uniform(problem.z_lo[:, 0] + 0.05, problem.z_hi[:, 0] - 0.05)
    vel = rng.uniform(-0.5, 0.5, 7)
    if at_limit:  # a reference speeding past the velocity limit: state constraints bind
        vel = problem.z_hi[:, 1] - 5e-3
        acc = np.full(7, 2.0)
    zd = np.zeros((len(steps), 7, 2))
    zd[:, :, 0] = base + vel * steps[:, None] + 0.5 * acc * steps[:, None] ** 2
    zd[:, :, 1] = vel + acc * steps[:, None]
    e = rng.normal(size=(7, 2))
    level = sum(e[j] @ problem.p[j] @ e[j] for j in range(7))
    e *= np.sqrt(problem.alpha * rng.uniform(0.05, spread) / level)
    return zd[0] + e, zd


def _offsets(problem, rng):
    """Offsets D₁…D_N (N, 7, 2) of a learned prediction: a random disturbance of up to 30 rad/s²
    per joint, integrated along the horizon."""
    ad, bd = joint_step(problem.dt)
    omega = rng.uniform(-30.0, 30.0, (problem.horizon, 7))
    dd, d = np.zeros((problem.horizon, 7, 2)), np.zeros((7, 2))
    for k in range(problem.horizon):
        d = d @ ad.T + omega[k][:, None] * bd
        dd[k] = d
    return dd


def _compare(problem, count, seed, learned=False):
    mpc = TubeMpc(problem, learned=learned)
    reference = ReferenceMpc(problem, learned=learned)
    rng = np.random.default_rng(seed)
    compared = active_input = active_state = with_mu = failures = 0
    for trial in range(count):
        z0, zd = mpc_case(problem, rng, at_limit=trial % 5 == 0)
        dd = _offsets(problem, rng) if learned else None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                pi_ref, cost_ref = reference.solve(z0, zd, dd)
            except ValueError as exc:
                ours = mpc.solve(z0, zd, dd)
                if "infeasible" in str(exc):  # both see an infeasible state, or a borderline one
                    assert not ours.ok or _level(mpc, ours, z0, zd) >= problem.alpha * (1 - 1e-6)
                else:
                    failures += 1  # Clarabel stalled: no reference for this state
                continue
        ours = mpc.solve(z0, zd, dd)
        assert ours.ok
        assert abs(ours.cost - cost_ref) <= 1e-6 * abs(cost_ref)
        v0_ref = np.einsum("ja,ja->j", problem.k, z0 - zd[0]) + pi_ref[:, 0]
        assert np.abs(ours.v0 - v0_ref).max() <= 1e-6 * (1 + np.abs(v0_ref).max())
        with_mu += ours.mu > 0
        compared += 1
        n = problem.horizon
        _, _, bounds, _ = mpc.data(z0, zd)
        for j, jq in enumerate(mpc.joints):
            slack = bounds[j] - jq.g @ ours.pi[j]
            active_input += bool(np.any(slack[: 2 * n] < 1e-7))
            active_state += bool(np.any(slack[2 * n :] < 1e-7))
    assert failures <= count // 100, f"the reference failed on {failures} of {count} states"
    return compared, active_input, active_state, with_mu


def test_learned_mpc_same_optimum_as_cvxpy_clarabel(problem):
    """The learning-based MPC (cost along z̄ + D, constraints on z̄) against the same problem in
    CVXPY + Clarabel, compared as the nominal one."""
    compared, active_input, active_state, with_mu = _compare(problem, 40, seed=4, learned=True)
    assert compared >= 15 and active_input >= 1 and active_state >= 1 and with_mu >= 2, (
        compared,
        active_input,
        active_state,
        with_mu,
    )


def test_learned_offsets_change_the_plan_but_not_the_constraints(problem):
    """With D = 0 the learned MPC is the nominal one; with D ≠ 0 its plan differs and still
    meets the nominal constraints and terminal condition."""
    nominal, learned = TubeMpc(problem), TubeMpc(problem, learned=True)
    rng = np.random.default_rng(5)
    for _ in range(10):
        z0, zd = mpc_case(problem, rng)
        a, b = nominal.solve(z0, zd), learned.solve(z0, zd, np.zeros((problem.horizon, 7, 2)))
        assert a.status == b.status
        if a.ok:
            np.testing.assert_allclose(b.v0, a.v0, rtol=1e-9, atol=1e-9)
    z0, zd = mpc_case(problem, np.random.default_rng(6))
    dd = _offsets(problem, rng)
    shifted = learned.solve(z0, zd, dd)
    assert shifted.ok and np.abs(shifted.v0 - nominal.solve(z0, zd).v0).max() > 1e-3
    assert _level(learned, shifted, z0, zd) <= problem.alpha * (1 + 1e-9)


def _level(mpc, solution, z0, zd):
    """Terminal level Σⱼ ē_N,ⱼᵀPⱼē_N,ⱼ of a solution's plan."""
    offsets, _, _, _ = mpc.data(z0, zd)
    n = mpc.problem.horizon
    level = 0.0
    for j, jq in enumerate(mpc.joints):
        e_n = jq.gam[n] @ solution.pi[j] + offsets[j][n]
        level += e_n @ jq.pj @ e_n
    return level


def test_same_optimum_as_cvxpy_clarabel(problem):
    """Same cost to 1e-6 and same first input to 1e-6 as Clarabel's plan polished on its
    active set (:func:`~marsecli.control.mpc.polish`), bounds and terminal ellipsoid active."""
    compared, active_input, active_state, with_mu = _compare(problem, 40, seed=0)
    assert compared >= 15 and active_input >= 1 and active_state >= 1 and with_mu >= 2, (
        compared,
        active_input,
        active_state,
        with_mu,
    )


@pytest.mark.slow
@pytest.mark.timeout(3600)  # learned: 27 min alone on a quiet 2-core machine (CVXPY recompiles)
@pytest.mark.parametrize("learned", [False, True])
def test_same_optimum_on_three_thousand_states(problem, learned):
    compared, active_input, active_state, with_mu = _compare(problem, 3000, 1, learned)
    assert compared >= 1500 and active_input >= 150 and active_state >= 150 and with_mu >= 150


def test_solution_is_kkt_certified(problem):
    """Ours satisfies every constraint, and the terminal constraint is tight when μ > 0."""
    mpc = TubeMpc(problem)
    rng = np.random.default_rng(3)
    for _ in range(20):
        z0, zd = mpc_case(problem, rng)
        s = mpc.solve(z0, zd)
        if not s.ok:
            continue
        _, _, bounds, _ = mpc.data(z0, zd)
        for j, jq in enumerate(mpc.joints):
            assert np.all(jq.g @ s.pi[j] <= bounds[j] + 1e-9)
        level = _level(mpc, s, z0, zd)
        assert level <= problem.alpha * (1 + 1e-9)
        if s.mu > 0:
            assert level == pytest.approx(problem.alpha, rel=1e-9)


def test_infeasible_state_falls_back_to_the_saturated_terminal_controller(problem):
    mpc = TubeMpc(problem)
    zd = np.zeros((problem.horizon + 1, 7, 2))
    zd[:, :, 0] = 0.5 * (problem.z_lo[:, 0] + problem.z_hi[:, 0])
    z0 = zd[0] + np.column_stack([np.full(7, 0.3), np.zeros(7)])  # far outside the feasible region
    s = mpc.solve(z0, zd)
    assert not s.ok and s.status == "fallback"
    expected = np.clip(np.einsum("ja,ja->j", problem.k, z0 - zd[0]), problem.v_lo, problem.v_hi)
    np.testing.assert_allclose(s.v0, expected)


def _condensed_cost(qp, v):
    return 0.5 * np.einsum("jk,jkl,jl->", v, qp.h, v) + np.sum(qp.f * v) + qp.const


def test_pivoting_agrees_with_the_active_set_method(problem):
    """Two algorithms on the problem in v (block pivoting on the input bounds with the secular
    equation; the dual active-set method on every bound, μ by the sets' secular equation) give
    the same plan, each from a cold start."""
    mpc, other = TubeMpc(problem), TubeMpc(problem)
    rng = np.random.default_rng(5)
    checked = with_mu = 0
    for _ in range(100):
        z0, zd = mpc_case(problem, rng)
        mpc.reset()
        ours = mpc.solve(z0, zd, relax=True)
        if ours.status == "fallback":
            continue
        other.reset()
        status, (v, mu) = other._state_bounded(
            pack(z0, zd, np.zeros((0, 7, 2))), None, "optimal", True
        )
        assert status == ours.status
        scale = 1 + np.abs(v).max()
        np.testing.assert_allclose(ours.inputs, v, atol=1e-7 * scale)
        assert mu == pytest.approx(ours.mu, rel=1e-6, abs=1e-9)
        qp = mpc.condensed(z0, zd)
        assert ours.cost == pytest.approx(_condensed_cost(qp, v), rel=1e-9)
        if mu > 0:  # the ellipsoid active: the terminal level at α
            y = np.einsum("jak,jk->ja", qp.t, v) + qp.c
            level = np.einsum("ja,jab,jb->", y, qp.p, y)
            assert level == pytest.approx(problem.alpha, rel=1e-9)
        checked += 1
        with_mu += ours.mu > 0
    assert checked >= 20 and with_mu >= 5, (checked, with_mu)


def test_feasibility_certificate_against_brute_force(problem):
    """The least terminal level any input plan reaches (zonotope distance) equals CVXPY's."""
    import cvxpy as cp

    mpc = TubeMpc(problem)
    rng = np.random.default_rng(6)
    n = problem.horizon
    for _ in range(5):
        z0, zd = mpc_case(problem, rng)
        u = pack(z0, zd, np.zeros((0, 7, 2)))
        c = (mpc._c_map @ u[:, :-1, None])[..., 0]
        v = cp.Variable((7, n))
        level = sum(cp.quad_form(mpc._t[j] @ v[j] + c[j], problem.p[j]) for j in range(7))
        box = [v <= problem.v_hi[:, None], v >= problem.v_lo[:, None]]
        best = cp.Problem(cp.Minimize(level), box)
        best.solve(solver=cp.CLARABEL)
        assert mpc._min_level(u) == pytest.approx(best.value, rel=1e-6, abs=1e-12)


def test_dual_mode_solves_the_problem_without_the_terminal_constraint(problem):
    mpc = TubeMpc(problem)
    rng = np.random.default_rng(8)
    relaxed = 0
    for _ in range(40):
        z0, zd = mpc_case(problem, rng)
        s = mpc.solve(z0, zd, relax=True)
        if s.status != "relaxed":
            continue
        assert mpc.solve(z0, zd).status == "fallback"  # without dual mode: the fallback
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _, cost_ref = reference_solve(problem, z0, zd, terminal=False)
        assert s.cost == pytest.approx(cost_ref, rel=1e-6)
        assert np.all(s.v0 <= problem.v_hi + 1e-9) and np.all(s.v0 >= problem.v_lo - 1e-9)
        relaxed += 1
        if relaxed == 5:
            break
    assert relaxed >= 3
