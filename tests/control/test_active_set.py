"""The state-bounded MPC solve (:mod:`marsecli.control.mpc.state_bounded`) against CVXPY +
Clarabel and the pivoting path, warm-started along closed-loop sequences, and the bench's peers
(:mod:`marsecli.bench.mpc`) on the same problem."""

import warnings

import cvxpy as cp
import numpy as np
import pytest

from marsecli.bench.mpc import ClarabelPeer, DaqpPeer, agreement, state_sequences
from marsecli.bench.mpc_reference import reference_solve
from marsecli.control.mpc import TubeMpc
from marsecli.control.mpc.active_set import goldfarb_idnani
from marsecli.control.mpc.certificates import no_pins
from marsecli.control.mpc.constraints import JointRows
from marsecli.control.mpc.packing import pack
from marsecli.control.mpc.pivoting import find_slots, free_plan_leaves_states
from marsecli.control.mpc.start import new_cache, shift_sets, tail_start
from marsecli.control.mpc.state_bounded import problem_data, solve_at_mu


def _pack(z0, zd):
    return pack(z0, zd, np.zeros((0, 7, 2)))


@pytest.fixture(scope="module")
def sequences(problem):
    mpc = TubeMpc(problem)
    states, qps = state_sequences(mpc, 16, 6, seed=3)
    return mpc, states, qps


def test_every_state_class_is_drawn(sequences):
    _, states, _ = sequences
    kinds = {state.kind for state in states}
    assert kinds >= {"A", "C", "D"}, kinds


def test_state_bounded_solves_match_cvxpy_clarabel(problem, sequences):
    """Cold and warm solves where state bounds are active: the CVXPY reference's cost and
    first input, the plan inside every bound."""
    mpc, states, qps = sequences
    checked = 0
    for warm in (False, True):
        for state, qp in zip(states, qps, strict=True):
            if state.start or not warm:
                mpc.reset()
            solution = mpc.solve(state.z0, state.zd, relax=True)
            if state.kind != "D" or checked >= 16:
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                pi_ref, cost_ref = reference_solve(
                    problem, state.z0, state.zd, terminal=solution.status == "optimal"
                )
            assert solution.cost == pytest.approx(cost_ref, rel=1e-6)
            v0 = np.einsum("ja,ja->j", problem.k, state.z0 - state.zd[0]) + pi_ref[:, 0]
            np.testing.assert_allclose(solution.v0, v0, atol=1e-6 * (1 + np.abs(v0).max()))
            z = np.einsum("jmk,jk->jm", qp.g, solution.inputs)
            assert np.all(z <= qp.z_hi + 1e-9) and np.all(z >= qp.z_lo - 1e-9)
            checked += 1
    assert checked >= 8, checked


def test_warm_and_cold_starts_give_the_same_plan(sequences):
    mpc, states, _ = sequences
    warm_plans, cold_plans = [], []
    for state in states:
        if state.start:
            mpc.reset()
        warm_plans.append(mpc.solve(state.z0, state.zd, relax=True).inputs)
    for state in states:
        mpc.reset()
        cold_plans.append(mpc.solve(state.z0, state.zd, relax=True).inputs)
    for warm, cold in zip(warm_plans, cold_plans, strict=True):
        np.testing.assert_allclose(warm, cold, atol=1e-7 * (1 + np.abs(cold).max()))


def test_unreachable_terminal_set_is_reported(problem):
    """Far outside the feasible region, with the active-set method first: without dual mode
    the solver falls back, with it the problem without the terminal constraint is solved."""
    mpc = TubeMpc(problem)
    zd = np.zeros((problem.horizon + 1, 7, 2))
    zd[:, :, 0] = 0.5 * (problem.z_lo[:, 0] + problem.z_hi[:, 0])
    z0 = zd[0] + np.column_stack([np.full(7, 0.3), np.zeros(7)])
    assert mpc._state_bounded(_pack(z0, zd), None, "optimal", False) == ("optimal", None)
    status, (v, mu) = mpc._state_bounded(_pack(z0, zd), None, "optimal", True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, cost_ref = reference_solve(problem, z0, zd, terminal=False)
    qp = mpc.condensed(z0, zd)
    cost = 0.5 * np.einsum("jk,jkl,jl->", v, qp.h, v) + np.sum(qp.f * v) + qp.const
    assert status == "relaxed" and mu == 0 and cost == pytest.approx(cost_ref, rel=1e-6)


def test_shifted_sets_move_one_step():
    n = 4
    sets = np.zeros((1, 24), np.int64)
    # input 0 at its upper bound, input 3 at its lower, the velocity of z̄₂ at its upper bound
    sets[0, :3] = [2 * 0, 2 * 3 + 1, 2 * (n + 2 * 1 + 1)]
    counts = np.array([3])
    assert shift_sets(sets, counts, n)
    assert sorted(sets[0, : counts[0]]) == sorted([2 * 2 + 1, 2 * 3 + 1, 2 * (n + 1)])


def test_the_peers_solve_the_same_problem(sequences):
    """DAQP (the QP without the ellipsoid, where it is inactive) and Clarabel (the SOCP) reach
    marse's optimum: DAQP's first input to 1e-6 and cost to 1e-8, Clarabel's cost to 1e-8."""
    mpc, states, qps = sequences
    daqp_peer = DaqpPeer(qps[0])
    cone, plain = ClarabelPeer(qps[0], True), ClarabelPeer(qps[0], False)
    compared = 0
    for state, qp in zip(states, qps, strict=True):
        mpc.reset()
        solution = mpc.solve(state.z0, state.zd, relax=True)
        if solution.mu == 0:
            first, cost, gap = agreement(qp, solution.inputs, daqp_peer.solve(qp, False))
            assert first and cost, (state.kind, gap)
            compared += 1
        peer = plain if solution.status == "relaxed" else cone
        assert agreement(qp, solution.inputs, peer.solve(qp))[1], state.kind
    assert compared >= 20


def _floors_and_least(mpc, z0, zd):
    """Each joint's bound of its least terminal level after the μ = 0 solve (the certificate
    of :func:`~marsecli.control.mpc.certificates.level_floor`), and that least level from CVXPY
    + Clarabel."""
    data = mpc._bounded_data
    j0, t, chol, rows, scale = data.j0, data.t, data.chol, data.rows, data.scale
    vectors = problem_data(_pack(z0, zd), mpc._no_margin, data)
    f, c, upper, lower = vectors
    joints, n = f.shape
    cache = new_cache(j0, rows, scale)
    sets, counts = np.zeros((joints, 6 * n), np.int64), np.zeros(joints, np.int64)
    x, y, s_mat = np.zeros((joints, n)), np.zeros((joints, 2)), np.zeros((joints, 2, 2))
    floors = np.zeros(joints)
    work = (sets, counts, x, y, s_mat, cache, no_pins(joints, n), floors)
    assert solve_at_mu(0.0, data, vectors, work, True)
    least = np.empty(joints)
    for j in range(joints):
        v = cp.Variable(n)
        level = cp.sum_squares(chol[j].T @ (t[j] @ v + c[j]))
        rows_v = rows[j] @ v
        cp.Problem(cp.Minimize(level), [rows_v <= upper[j], rows_v >= lower[j]]).solve("CLARABEL")
        least[j] = level.value
    return floors, least


def test_the_least_level_bound_holds_and_decides_where_the_terminal_set_is_out_of_reach(
    problem, sequences
):
    """Below every joint's least terminal level (CVXPY) in the state-bounded states; within 1 %
    of it, and so beyond α, far outside the feasible region (where it replaces a second solve)."""
    mpc, states, _ = sequences
    for state in [s for s in states if s.kind == "D"][:12]:
        floors, least = _floors_and_least(mpc, state.z0, state.zd)
        assert np.all(floors <= least + 1e-7 * (1 + least)), (floors, least)
    zd = np.zeros((problem.horizon + 1, 7, 2))
    zd[:, :, 0] = 0.5 * (problem.z_lo[:, 0] + problem.z_hi[:, 0])
    z0 = zd[0] + np.column_stack([np.full(7, 0.3), np.zeros(7)])
    floors, least = _floors_and_least(mpc, z0, zd)
    assert np.all(floors <= least + 1e-7 * (1 + least))
    assert floors.sum() >= 0.99 * least.sum() and floors.sum() > problem.alpha


def test_the_tail_runs_are_factored_with_their_multiplier_maps(sequences):
    """Each of the cache's first 2N slots holds the run of velocity bounds from its step to the
    horizon's end on its side, and the map from residuals to multipliers (N_AᵀH⁻¹N_A)⁻¹ of it,
    checked against numpy's inverse of H and of that Gram matrix."""
    mpc = sequences[0]
    h0, rows = mpc._bounded_data.h, mpc._bounded_data.rows
    n = mpc.problem.horizon
    sizes, acts, grams = mpc._cache.sizes, mpc._cache.acts, mpc._cache.grams
    for j in (0, 3, 6):
        h_inv = np.linalg.inv(h0[j])
        for side in (0, 1):
            for k0 in (0, 7, n - 1):
                slot = side * n + k0
                act = acts[j, slot, : sizes[j, slot]]
                steps = [(c // 2 - n - 1) // 2 for c in act]
                assert sorted(steps) == list(range(k0, n)), (j, side, k0)
                assert {c % 2 for c in act} == {side} and all((c // 2 - n) % 2 for c in act)
                normals = (1.0 if side else -1.0) * rows[j][act // 2]
                gram = np.linalg.inv(normals @ h_inv @ normals.T)
                size = len(act)
                np.testing.assert_allclose(grams[j, slot, :size, :size], gram, rtol=1e-7)


def test_the_tail_start_is_the_optimal_set_of_the_state_bounded_joints(sequences):
    """On the state-bounded states, every joint whose μ = 0 optimum (from no start at all)
    holds a run of velocity bounds to the horizon's end starts from that set itself in at least
    nine cases of ten; a joint whose unconstrained plan breaks no state bound keeps its start."""
    mpc, states, _ = sequences
    data, cache = mpc._bounded_data, mpc._cache
    h0, j0, rows, scale = data.h, data.j0, data.rows, data.scale
    sizes, acts, grams = cache.sizes, cache.acts, cache.grams
    bands, rows_t = cache.bands, cache.rows_t
    n = mpc.problem.horizon
    runs = right = kept = 0
    for state in [s for s in states if s.kind == "D"]:
        f, _, upper, lower = problem_data(
            _pack(state.z0, state.zd), mpc._no_margin, mpc._bounded_data
        )
        for j in range(7):
            cons = JointRows(rows[j], bands[j], rows_t[j], upper[j], lower[j], scale[j])
            start = np.array([3, 5] + [0] * (6 * n - 2))  # two inputs at their upper bounds
            size = tail_start(j0[j], f[j], cons, start, 2, (sizes[j], acts[j], grams[j]))
            act, x, u = np.zeros(6 * n, np.int64), np.zeros(n), np.zeros(n)
            held = tuple(a[j] for a in cache[:5]) + (cache[5][j, :0],)
            q = goldfarb_idnani(j0[j].copy(), np.zeros((n, n)), f[j], cons, act, 0, x, u, held)
            optimum = sorted(act[:q])
            x0 = -np.linalg.solve(h0[j], f[j])
            values = rows[j][n:] @ x0
            if np.all(values <= upper[j][n:] + 1e-9) and np.all(values >= lower[j][n:] - 1e-9):
                kept += size == 2 and list(start[:2]) == [3, 5]
                continue
            if optimum and all(c // 2 >= n and (c // 2 - n) % 2 for c in optimum):
                if (optimum[-1] // 2 - n - 1) // 2 == n - 1:
                    runs += 1
                    right += sorted(start[:size]) == optimum
    assert runs >= 20 and right >= 0.9 * runs, (runs, right)
    assert kept > 0


def _free_plan_leaves_states(mpc, state, bounds=None, bz_tol=None):
    """The route's test (:func:`~marsecli.control.mpc.pivoting.free_plan_leaves_states`) on a
    state, as the route
    calls it with no warm start (the bounds and tolerances the solver's unless given)."""
    free = np.zeros((7, mpc.problem.horizon), bool)
    slots = find_slots(free, free, mpc._sets.keys, mpc._sets.count)
    u = _pack(np.ascontiguousarray(state.z0), np.ascontiguousarray(state.zd))
    return free_plan_leaves_states(
        mpc._sets.store[0],
        slots,
        u,
        mpc._bounds if bounds is None else bounds,
        mpc._gz_rows,
        mpc._bz_lin,
        mpc._bz_tol if bz_tol is None else bz_tol,
    )


def test_cold_solves_go_straight_to_the_active_set_method_only_where_state_bounds_bind(
    sequences,
):
    """True for nine in ten of the state-bounded states, never where the optimum holds no state
    bound (classes A–C: in dual mode a joint's free plan may leave both boxes, and the input
    bounds bring it back)."""
    mpc, states, _ = sequences
    flagged: dict[str, list[bool]] = {}
    for state in states:
        flagged.setdefault(state.kind, []).append(bool(_free_plan_leaves_states(mpc, state)))
    assert not any(flagged.get("A", []) + flagged.get("B", []) + flagged.get("C", []))
    assert np.mean(flagged["D"]) >= 0.9, np.mean(flagged["D"])


def test_a_free_plan_that_leaves_both_boxes_does_not_send_the_solve_past_the_pivoting(sequences):
    """One joint's free plan leaving its state box alone flags the state; leaving its input box
    as well does not (the input bounds may bring its states back)."""
    mpc, states, _ = sequences
    state = next(s for s in states if s.kind == "D" and _free_plan_leaves_states(mpc, s))
    for j in range(7):  # the joint whose states alone flag it
        bz_tol = np.full_like(mpc._bz_tol, np.inf)
        bz_tol[j] = mpc._bz_tol[j]
        if _free_plan_leaves_states(mpc, state, bz_tol=bz_tol):
            break
    bounds = mpc._bounds.copy()
    bounds[2:, j, 0] = bounds[3, j, 0] + 1e3, bounds[3, j, 0] + 2e3  # its first input's box moved
    assert not _free_plan_leaves_states(mpc, state, bounds, bz_tol)
    assert _free_plan_leaves_states(mpc, state, mpc._bounds.copy(), bz_tol)
