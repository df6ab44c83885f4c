"""The MPC solve of :class:`~marsecli.control.mpc.TubeMpc` as one compiled call, by Numba.

The route from the measured state to a certified plan, with no Python between its steps: the
feasibility certificate (the least terminal level,
:func:`~marsecli.control.mpc.feasibility.min_level`) first, so that a state outside the feasible
region is never pivoted with the terminal constraint; the block pivoting on the input bounds
(:func:`~marsecli.control.mpc.pivoting.pivot`), with the terminal constraint or, outside, without
it (dual mode); where a state bound is active or the pivoting does not settle, the dual
active-set method on every bound (:func:`~marsecli.control.mpc.state_bounded.state_bounded`),
started from the pivoting's last input set when it has no warm start of its own. A solve with no
warm start at all in which some joint's plan without constraints keeps its input box and leaves its
state box (:func:`~marsecli.control.mpc.pivoting.free_plan_leaves_states`) goes to that method at
once: the pivoting could only end in a plan that breaks a state bound, after touching the factors of
every input set it tried. The steps and their certificates are documented in
:mod:`marsecli.control.mpc.solver`; this module only orders them.

:func:`solve_ism` follows the solve with the ISM's command on the plan's first input
(:func:`~marsecli.control.mpc.ism_step.ism_command`), so that a step of the nominal MPC + ISM
controller is one compiled call.

The arrays that outlive a solve (the factors, the problem's data, the warm starts) reach the
call as one :class:`RouteData`, a Numba structure passed by reference: unpacking some forty
arrays per call would cost more than a typical solve's arithmetic. Its fields are the named
bundles of the stages (:class:`~marsecli.control.mpc.pivoting.SetFactors`,
:class:`~marsecli.control.mpc.pivoting.PivotingData`,
:class:`~marsecli.control.mpc.feasibility.Zonotope`,
:class:`~marsecli.control.mpc.state_bounded.BoundedData`,
:class:`~marsecli.control.mpc.state_bounded.WarmSets`), which compiled code passes on as they
are.
"""

import numpy as np
from numba import njit
from numba.core import types
from numba.experimental import structref

from marsecli.control.mpc import pivoting
from marsecli.control.mpc.feasibility import min_level
from marsecli.control.mpc.ism_step import ism_command
from marsecli.control.mpc.packing import pack
from marsecli.control.mpc.state_bounded import problem_data, state_bounded

__all__ = [
    "FALLBACK",
    "MISSING",
    "OPTIMAL",
    "PIVOTS",
    "RELAXED",
    "RouteData",
    "route_data",
    "solve",
    "solve_ism",
]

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
def route_data(alpha, store, pivoting, zonotope, bounded, warm_sets):
    """A :class:`RouteData` of these fields, built by compiled code that Numba caches: the
    proxy's own constructor (``RouteData(...)`` from Python) is compiled anew in every process,
    seconds that each sweep worker and each ``marse simulate`` of an MPC would spend."""
    return RouteData(alpha, store, pivoting, zonotope, bounded, warm_sets)


@njit(cache=True)
def _pivot(store, pivots, u, bz_cut, alpha, terminal, mu_guess, cap):
    """Block pivoting from the previous plan's active set shifted by one step (``warm``), and
    once more from every input free if that start does not settle (or settles on a set that
    keeps Ω_α out of reach): (outcome, plan, μ) with outcome CONVERGED, MISSING (the set in
    ``active`` needs factors) or REJECTED; ``store`` and ``pivots`` as :func:`solve` has them."""
    warm, active = pivots.warm, pivots.active
    active[:] = warm
    cold = not active.any()
    budget = PIVOTS if cap < 0 else cap
    while True:
        outcome, x, mu, used = pivoting.pivot(
            store, pivots, u, bz_cut, alpha, terminal, mu_guess, budget
        )
        budget -= used
        # a settled set that breaks a state bound (REJECTED) is the optimum without them, which
        # any start reaches again: only a start that did not settle is tried once more
        if outcome != pivoting.CHANGED and outcome != pivoting.UNREACHABLE:
            return outcome, x, mu
        if cold:
            return pivoting.REJECTED, x, mu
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
    (:func:`~marsecli.control.mpc.packing.pack`); ``margin`` (7, 4N) moves the state bounds inwards;
    ``cap`` ≥ 0 limits the pivoting steps (and forbids the active-set method), −1 for none.
    ``data`` (:class:`RouteData`) holds the terminal level α; ``store`` the factors of the
    pivoting's sets (:class:`~marsecli.control.mpc.pivoting.SetFactors`), ``pivoting`` their
    keys, the warm and the current input sets and the bounds
    (:class:`~marsecli.control.mpc.pivoting.PivotingData`), ``zonotope`` the polygons of
    :func:`~marsecli.control.mpc.feasibility.min_level`, ``bounded`` the matrices of
    :func:`~marsecli.control.mpc.state_bounded.state_bounded` and ``warm_sets`` its warm start
    (:class:`~marsecli.control.mpc.state_bounded.WarmSets`: sets, counts, cache, state [μ, a
    state bound was active, a plan was made since the last reset]), updated in place."""
    alpha, store, pivots, zonotope = data.alpha, data.store, data.pivoting, data.zonotope
    bounded, warm_sets = data.bounded, data.warm_sets
    u = pack(z0, zd, dd)
    bz_cut = pivots.bz_tol - margin
    least = min_level(zonotope, u[:, :-1])
    outside = least > alpha
    state = warm_sets.state
    bounded_first = state[1] > 0 and cap < 0  # state bounds come in runs
    if outside and not relax:
        return FALLBACK, np.zeros((margin.shape[0], 1)), 0.0
    status = RELAXED if outside else OPTIMAL
    cold = cap < 0 and state[2] == 0.0  # the first solve since a reset: no warm start at all
    state[2] = 1.0
    if cold:
        free = pivoting.find_slots(pivots.warm[0], pivots.warm[1], pivots.keys, pivots.counts)
        if free.min() >= 0:
            bounded_first = pivoting.free_plan_leaves_states(
                store.maps, free, u, pivots.bounds, pivots.gz, pivots.bz, bz_cut
            )
    if not bounded_first:
        outcome, x, mu = _pivot(store, pivots, u, bz_cut, alpha, not outside, state[0], cap)
        if outcome == pivoting.MISSING:
            if cold:
                state[2] = 0.0  # still the first solve once its factors are there
            return MISSING, x, mu
        if outcome == pivoting.CONVERGED:
            if mu > 0:
                state[0] = mu
            return status, x, mu
        if cap >= 0:
            return FALLBACK, x, mu  # a capped solver has no slower path to turn to
        _seed(pivots.active, warm_sets.sets, warm_sets.counts)
    vectors = problem_data(u, margin, bounded)
    found, terminal, x, mu = state_bounded(
        vectors, not outside, relax, least, alpha, bounded, warm_sets
    )
    if not found:
        return FALLBACK, x, mu
    return (OPTIMAL if terminal else RELAXED), x, mu


@njit(cache=True)
def solve_ism(z0, zd, dd, margin, relax, cap, step, law, data):
    """:func:`solve`, then on an optimal or relaxed plan the torque of its first input plus the
    ISM's (:func:`~marsecli.control.mpc.ism_step.ism_command` of ``step`` and ``law`` with the
    outcome as the status code): (outcome, τ (7,)); for FALLBACK and MISSING τ is empty and
    the ISM untouched."""
    outcome, v, _ = solve(z0, zd, dd, margin, relax, cap, data)
    if outcome == FALLBACK or outcome == MISSING:
        return outcome, np.empty(0)
    tau = ism_command(v[:, 0].copy(), step, law, outcome)
    return outcome, tau
