"""The MPC solve of :class:`~marsecli.control.mpc.TubeMpc` as one compiled call, by Numba.

The route from the measured state to a certified plan, with no Python between its steps: the
feasibility certificate (the least terminal level, :func:`~marsecli.control.kernels.min_level`)
first, so that a state outside the feasible region is never pivoted with the terminal
constraint; the block pivoting on the input bounds (:func:`~marsecli.control.kernels.pivot`),
with the terminal constraint or, outside, without it (dual mode); where a state bound is active
or the pivoting does not settle, the dual active-set method on every bound
(:func:`~marsecli.control.active_set.state_bounded`), started from the pivoting's last input set
when it has no warm start of its own. A solve with no warm start at all in which some joint's
plan without constraints keeps its input box and leaves its state box
(:func:`~marsecli.control.kernels.free_plan_leaves_states`) goes to that method at once: the
pivoting could only end in a plan that breaks a state bound, after touching the factors of every
input set it tried. The steps and their certificates are documented in
:mod:`marsecli.control.mpc`; this module only orders them.

:func:`solve_ism` follows the solve with the ISM's command on the plan's first input
(:func:`~marsecli.control.kernels.ism_command`), so that a step of the nominal MPC + ISM
controller is one compiled call.

The arrays that outlive a solve (the factors, the problem's data, the warm starts) reach the
call as one :class:`RouteData`, a Numba structure passed by reference: unpacking some forty
arrays per call would cost more than a typical solve's arithmetic.
"""

import numpy as np
from numba import njit
from numba.core import types
from numba.experimental import structref

from marsecli.control import active_set, kernels

__all__ = ["FALLBACK", "MISSING", "OPTIMAL", "PIVOTS", "RELAXED", "RouteData", "solve", "solve_ism"]

#: Outcomes of :func:`solve` (MISSING: an active set of the pivoting is not factored yet).
OPTIMAL, RELAXED, FALLBACK, MISSING = 0, 1, 2, 3
#: Pivoting steps allowed from each start.
PIVOTS = 30


@structref.register
class _RouteType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(kind)) for name, kind in fields)


class RouteData(structref.StructRefProxy):
    """What :func:`solve` reads besides the state: ``RouteData(alpha, store, pivoting,
    zonotope, bounded, warm_sets)`` (the fields as :func:`solve` documents them). It holds the
    arrays themselves, not copies: what the route updates in place, the caller sees."""


structref.define_proxy(
    RouteData, _RouteType, ["alpha", "store", "pivoting", "zonotope", "bounded", "warm_sets"]
)


@njit(cache=True)
def _pivot(store, pivoting, u, bz_cut, alpha, terminal, mu_guess, cap):
    """Block pivoting from the previous plan's active set shifted by one step (``warm``), and
    once more from every input free if that start does not settle (or settles on a set that
    keeps Ω_α out of reach): (outcome, plan, μ) with outcome CONVERGED, MISSING (the set in
    ``active`` needs factors) or REJECTED."""
    maps_s, d_xg_s, lam_s, uc_s, uc_inv_s = store
    keys, counts, p, warm, active, bounds, gz, bz = pivoting
    active[:] = warm
    cold = not active.any()
    budget = PIVOTS if cap < 0 else cap
    while True:
        outcome, x, mu, used = kernels.pivot(
            maps_s,
            d_xg_s,
            lam_s,
            uc_s,
            uc_inv_s,
            keys,
            counts,
            p,
            u,
            warm,
            active,
            bounds,
            gz,
            bz,
            bz_cut,
            alpha,
            terminal,
            mu_guess,
            budget,
        )
        budget -= used
        # a settled set that breaks a state bound (REJECTED) is the optimum without them, which
        # any start reaches again: only a start that did not settle is tried once more
        if outcome != kernels.CHANGED and outcome != kernels.UNREACHABLE:
            return outcome, x, mu
        if cold:
            return kernels.REJECTED, x, mu
        active[:] = False
        cold = True
        budget = PIVOTS if cap < 0 else cap


@njit(cache=True)
def _seed(active, sets, counts):
    """The active-set method's start from the pivoting's input set (inputs at their lower
    bound: constraint 2k + 1, at their upper bound: 2k) when no joint has a warm start."""
    if counts.sum() > 0:
        return
    lo, hi = active[0], active[1]
    for j in range(lo.shape[0]):
        q = 0
        for k in range(lo.shape[1]):
            if lo[j, k]:
                sets[j, q] = 2 * k + 1
                q += 1
            elif hi[j, k]:
                sets[j, q] = 2 * k
                q += 1
        counts[j] = q


@njit(cache=True)
def solve(z0, zd, dd, margin, relax, cap, data):
    """One MPC solve (module docstring): (outcome, plans v (7, N), μ).

    z₀ (7, 2), z_d (N + 1, 7, 2) and the learned offsets ``dd`` (N or 0, 7, 2) give u
    (:func:`~marsecli.control.kernels.pack`); ``margin`` (7, 4N) moves the state bounds inwards;
    ``cap`` ≥ 0 limits the pivoting steps (and forbids the active-set method), −1 for none.
    ``data`` (:class:`RouteData`) holds the terminal level α; ``store`` holds the factors of the
    pivoting's sets, ``pivoting`` = (their keys and counts, P, the warm and the current input
    sets, the input bounds, the state rows and bounds, their tolerance), ``zonotope`` the data
    of :func:`~marsecli.control.kernels.min_level`,
    ``bounded`` that of :func:`~marsecli.control.active_set.state_bounded`; ``warm_sets`` = (its
    sets, counts, cache, state [μ, a state bound was active, a plan was made since the
    last reset]), updated in place."""
    alpha, store, pivoting, zonotope = data.alpha, data.store, data.pivoting, data.zonotope
    bounded, warm_sets = data.bounded, data.warm_sets
    u = kernels.pack(z0, zd, dd)
    bz_cut = pivoting[8] - margin
    ct, c_map, mid, edge_a, edge_d, edge_dd = zonotope
    least = kernels.min_level(ct, c_map, u[:, :-1], mid, edge_a, edge_d, edge_dd)
    outside = least > alpha
    sets, counts, cache, state = warm_sets
    bounded_first = state[1] > 0 and cap < 0  # state bounds come in runs
    pivots = pivoting[:8]
    if outside and not relax:
        return FALLBACK, np.zeros((margin.shape[0], 1)), 0.0
    status = RELAXED if outside else OPTIMAL
    cold = cap < 0 and state[2] == 0.0  # the first solve since a reset: no warm start at all
    state[2] = 1.0
    if cold:
        free = kernels.find_slots(pivots[3][0], pivots[3][1], pivoting[0], pivoting[1])
        if free.min() >= 0:
            maps, bounds, gz, bz = store[0], pivoting[5], pivoting[6], pivoting[7]
            bounded_first = kernels.free_plan_leaves_states(maps, free, u, bounds, gz, bz, bz_cut)
    if not bounded_first:
        outcome, x, mu = _pivot(store, pivots, u, bz_cut, alpha, not outside, state[0], cap)
        if outcome == kernels.MISSING:
            if cold:
                state[2] = 0.0  # still the first solve once its factors are there
            return MISSING, x, mu
        if outcome == kernels.CONVERGED:
            if mu > 0:
                state[0] = mu
            return status, x, mu
        if cap >= 0:
            return FALLBACK, x, mu  # a capped solver has no slower path to turn to
        _seed(pivots[4], sets, counts)
    vectors = active_set.problem_data(u, margin, bounded)
    found, terminal, x, mu = active_set.state_bounded(
        vectors, not outside, relax, least, alpha, bounded, sets, counts, cache, state
    )
    if not found:
        return FALLBACK, x, mu
    return (OPTIMAL if terminal else RELAXED), x, mu


@njit(cache=True)
def solve_ism(z0, zd, dd, margin, relax, cap, ism, data):
    """:func:`solve`, then on an optimal or relaxed plan the torque of its first input plus the
    ISM's (:func:`~marsecli.control.kernels.ism_command` with the outcome as the status code;
    ``ism`` holds that function's other arguments in its order, the status code left out):
    (outcome, τ (7,)); for FALLBACK and MISSING τ is empty and the ISM untouched."""
    outcome, v, _ = solve(z0, zd, dd, margin, relax, cap, data)
    if outcome == FALLBACK or outcome == MISSING:
        return outcome, np.empty(0)
    tau = kernels.ism_command(v[:, 0].copy(), *ism[:-1], outcome, ism[-1])
    return outcome, tau
