"""Where a joint's active-set solve starts (:mod:`~marsecli.control.mpc.active_set`), compiled.

A joint starts from its active set of the previous solve, shifted by one step (the warm start,
:func:`shift_sets`); the set's factors come from a cache when it holds them
(:func:`factor_start_set`, :func:`new_cache`).

A joint whose start set holds no state bound starts instead from a tail run of velocity bounds
when its unconstrained plan breaks the last step's (:func:`tail_start`): the joint at its speed
limit over the horizon's end, the set the state-bounded optima hold almost always. Adding those
up to N constraints one by one was most of a cold solve. The 2N runs of each joint are factored
once, with the maps (N_AᵀH⁻¹N_A)⁻¹ from their residuals to their multipliers
(:func:`factor_tail_runs`), so that the longest run whose multipliers are all nonnegative is
found by bisection on its first step at a matrix-vector product a probe; the active-set method
then corrects the start as it would any.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from marsecli.control.mpc.constraints import (
    add_constraint,
    bound_of,
    normal_sign,
    row_bands,
    row_dot,
    scaled_violation,
    times_normal,
)

__all__ = ["SetCache", "factor_start_set", "new_cache", "shift_sets", "tail_start"]


class SetCache(NamedTuple):
    """Factors of active sets at μ = 0, per joint (:func:`new_cache`): the 2N tail runs first
    (kept for good), then a ring of warm sets; slots hold a set's key, size, constraints and
    factors Jᵀ, R."""

    keys: np.ndarray  #: (7, slots, 3) each set's bit mask (:func:`set_mask`)
    sizes: np.ndarray  #: (7, slots) its size
    acts: np.ndarray  #: (7, slots, N) its constraints
    jts: np.ndarray  #: (7, slots, N, N) its Jᵀ
    rs: np.ndarray  #: (7, slots, N, N) its R
    meta: np.ndarray  #: (7, 3) [sets held, next slot, first slot of the ring]
    bands: np.ndarray  #: (7, 3N, 2) each row's nonzero columns (:func:`row_bands`)
    rows_t: np.ndarray  #: (7, N, 3N) the rows transposed
    grams: np.ndarray  #: (7, 2N, N, N) each tail run's map (N_AᵀH⁻¹N_A)⁻¹


@njit(cache=True)
def set_mask(act, q):
    """The set act[:q] as a bit mask (three words: constraints 0…191)."""
    key = np.zeros(3, np.int64)
    for a in range(q):
        key[act[a] // 64] |= np.int64(1) << np.int64(act[a] % 64)
    return key


@njit(cache=True)
def factor_start_set(jt, rmat, rows, band, scale, act, q, held):
    """Factor the warm set act[:q] (its independent constraints) into jt and rmat, or copy the
    factors from the cache when it holds them (``held`` = one joint's keys, sizes, acts, jts, rs
    and meta of the :class:`SetCache`; meta = [sets held, next slot, first slot of the ring]);
    a newly factored set is stored when the cache is given (meta.size > 0), in the ring after the
    tail runs (:func:`new_cache`). Returns the number of constraints factored."""
    keys, sizes, acts, jts, rs, meta = held
    n = jt.shape[0]
    key = set_mask(act, q)
    for slot in range(meta[0] if meta.size else 0):
        if keys[slot, 0] == key[0] and keys[slot, 1] == key[1] and keys[slot, 2] == key[2]:
            jt[:] = jts[slot]
            rmat[:] = rs[slot]
            size = sizes[slot]
            act[:size] = acts[slot, :size]
            return size
    d = np.empty(n)
    kept = 0
    for a in range(q):
        times_normal(jt, rows, band, act[a], d)
        tail = 0.0
        for i in range(kept, n):
            tail += d[i] * d[i]
        if kept < n and tail > 1e-20 * scale[act[a] // 2] ** 2:
            add_constraint(jt, rmat, kept, d)
            act[kept] = act[a]
            kept += 1
    if meta.size:
        slot = meta[1]
        keys[slot] = key
        sizes[slot] = kept
        acts[slot, :kept] = act[:kept]
        jts[slot] = jt
        rs[slot] = rmat
        meta[0] = max(meta[0], slot + 1)
        meta[1] = slot + 1 if slot + 1 < keys.shape[0] else meta[2]
    return kept


def new_cache(j0: np.ndarray, rows: np.ndarray, scale: np.ndarray, slots: int = 32) -> SetCache:
    """The cache of factored sets at μ = 0 for
    :func:`~marsecli.control.mpc.state_bounded.solve_joints`, from every joint's Jᵀ at
    μ = 0, constraint rows and row norms: the rows' bands and transpose (:func:`row_bands`), the
    factors of the 2N tail runs of velocity bounds (:func:`factor_tail_runs`, kept for good) with
    the maps from their residuals to their multipliers, and a ring of ``slots`` warm sets after
    them."""
    joints, n = j0.shape[:2]
    total = 2 * n + slots
    cache = SetCache(
        np.zeros((joints, total, 3), np.int64),
        np.zeros((joints, total), np.int64),
        np.zeros((joints, total, n), np.int64),
        np.zeros((joints, total, n, n)),
        np.zeros((joints, total, n, n)),
        np.zeros((joints, 3), np.int64),
        np.zeros((joints, 3 * n, 2), np.int64),
        np.zeros((joints, n, 3 * n)),
        np.zeros((joints, 2 * n, n, n)),
    )
    factor_tail_runs(j0, rows, scale, cache)
    return cache


@njit(cache=True)
def tail_run(n, side, k0, act):
    """Tail run (``side`` 0: upper bounds, 1: lower) of the velocity bounds of steps k0 + 1…N
    into act, the last step's first: its size. Rows are the N inputs, then two a step (z̄'s
    position, velocity)."""
    for k in range(n - 1, k0 - 1, -1):
        act[n - 1 - k] = 2 * (n + 2 * k + 1) + side
    return n - k0


@njit(cache=True)
def factor_tail_runs(j0, rows, scale, cache):
    """Each joint's bands (:func:`row_bands`) and the factors of its tail runs (:func:`tail_run`)
    into the cache's first 2N slots (side s, first step k0 at slot sN + k0; the ring follows), and
    each run's map (N_AᵀH⁻¹N_A)⁻¹ = R⁻¹R⁻ᵀ from the residuals b_A − N_Aᵀx to the multipliers of
    its equality-constrained plan from x (:func:`tail_start`)."""
    keys, sizes, acts, jts, rs, meta, bands, rows_t, grams = cache
    joints, n = j0.shape[:2]
    act = np.empty(n, np.int64)
    for j in range(joints):
        row_bands(rows[j], bands[j], rows_t[j])
        for side in range(2):
            for k0 in range(n):
                q = tail_run(n, side, k0, act)
                jt, rmat = j0[j].copy(), np.zeros((n, n))
                held = (keys[j], sizes[j], acts[j], jts[j], rs[j], meta[j])
                factor_start_set(jt, rmat, rows[j], bands[j], scale[j], act, q, held)
                inv = np.linalg.inv(rmat[:q, :q])
                grams[j, side * n + k0, :q, :q] = inv @ inv.T
        meta[j, 2] = meta[j, 1] = 2 * n


@njit(cache=True)
def unconstrained_plan(j0, f):
    """x₀ = −H⁻¹f = −L⁻ᵀL⁻¹f, the plan without constraints, from Jᵀ = L⁻¹ (lower triangular)."""
    n = j0.shape[0]
    d = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for k in range(i + 1):
            acc += j0[i, k] * f[k]
        d[i] = acc
    x0 = np.zeros(n)
    for i in range(n):
        di = d[i]
        for k in range(i + 1):
            x0[k] -= j0[i, k] * di
    return x0


@njit(cache=True)
def tail_start(j0, f, cons, act, q, runs):
    """The start set of a joint whose start set ``act[:q]`` holds no state bound: the tail run
    of velocity bounds (:func:`tail_run`) its unconstrained plan x₀ = −H⁻¹f breaks at the horizon's
    end, from its first broken step on, shortened to the longest run whose multipliers
    (N_AᵀH⁻¹N_A)⁻¹(b_A − N_Aᵀx₀) are all nonnegative (the run from the first broken step, else
    bisection on the run's first step; ``runs`` = (sizes, acts, those maps) from the cache);
    ``act[:q]`` as it is when x₀ keeps the last step's velocity bounds or a state bound is
    already in the set. Returns the start set's size. Only a start: the active-set method then
    drops and adds what it must. ``cons``: the joint's
    :class:`~marsecli.control.mpc.constraints.JointRows`."""
    rows, band, upper, lower, scale = cons.rows, cons.band, cons.upper, cons.lower, cons.scale
    n = j0.shape[0]
    for a in range(q):
        if act[a] // 2 >= n:
            return q
    x0 = unconstrained_plan(j0, f)
    last = 3 * n - 1  # the last step's velocity row
    value = row_dot(rows, band, last, x0)
    if scaled_violation(value, upper, lower, scale, 2 * last) < 0.0:
        side = 0
    elif scaled_violation(value, upper, lower, scale, 2 * last + 1) < 0.0:
        side = 1
    else:
        return q
    sizes, acts, grams = runs
    whole = acts[side * n]  # the run of every step on that side, the last step's first
    residual = np.empty(n)  # b − nᵀx₀ of each of its bounds, in its order
    first = n - 1
    for a in range(n):
        c = whole[a]
        residual[a] = bound_of(upper, lower, c) - normal_sign(c) * row_dot(rows, band, c // 2, x0)
        if residual[a] > 0.0:
            first = n - 1 - a
    u = np.empty(n)
    lo, hi = first, n - 1  # the last step's bound alone has a positive multiplier
    mid = first
    while lo < hi:
        size = n - mid
        gram = grams[side * n + mid]
        u[:size] = 0.0
        for b in range(size):
            rb = residual[b]
            for a in range(size):
                u[a] += gram[b, a] * rb
        if u[:size].min() >= 0.0:
            hi = mid
        else:
            lo = mid + 1
        mid = (lo + hi) // 2
    slot = side * n + lo
    act[: sizes[slot]] = acts[slot, : sizes[slot]]
    return sizes[slot]


@njit(cache=True)
def shift_sets(sets, counts, n):
    """The active sets moved one step on (the next solve's warm start). Rows are the N inputs
    then the states z̄₁…z̄_N (two rows a step): a constraint of step k becomes step k − 1's,
    step 0's are dropped, the last step's are kept as well. Returns whether a state bound was
    active."""
    state = False
    for j in range(counts.size):
        out = np.empty(2 * counts[j], np.int64)
        kept = 0
        for a in range(counts[j]):
            c = sets[j, a]
            row = c // 2
            state |= row >= n
            width = 1 if row < n else 2
            step = row if row < n else (row - n) // 2
            if step > 0:
                out[kept] = c - 2 * width
                kept += 1
            if step == n - 1:
                out[kept] = c
                kept += 1
        counts[j] = min(kept, sets.shape[1])
        sets[j, : counts[j]] = out[: counts[j]]
    return state
