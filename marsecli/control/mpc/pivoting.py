"""Block principal pivoting on the input bounds, the MPC's first route, compiled by Numba.

For each candidate active set (inputs at their lower or upper bounds, per joint) the plan is an
affine map of u = [z₀, z_d, (D), 1] whose factors :class:`~marsecli.control.mpc.TubeMpc` stores
once per set, with the eigen-factors that turn the terminal condition into a scalar secular
equation for μ (:func:`multiplier`). A step (:func:`pivot_step`) evaluates the plan, μ and the
KKT check, and moves the inputs that break them in or out of the set; :func:`pivot` repeats it
from a warm start. The algorithm and its certificates: :mod:`marsecli.control.mpc.solver`.
"""

from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from marsecli.control.mpc.packing import box_bound
from marsecli.control.mpc.tolerances import KKT_TOL, MU_MAX

__all__ = [
    "CHANGED",
    "CONVERGED",
    "MISSING",
    "REJECTED",
    "UNREACHABLE",
    "PivotingData",
    "SetFactors",
    "find_slots",
    "free_plan_leaves_states",
    "multiplier",
    "pivot",
    "pivot_step",
    "set_factors",
    "set_keys",
]

#: Outcomes of :func:`pivot_step` and :func:`pivot` (MISSING: an active set is not factored).
CONVERGED, CHANGED, UNREACHABLE, REJECTED, MISSING = 0, 1, 2, 3, 4


class SetFactors(NamedTuple):
    """The stores of the pivoting's factored sets, each (7, slots, …), a set's slot found by its
    key (:func:`find_slots`); :class:`~marsecli.control.mpc.set_store.SetStore` fills them."""

    maps: np.ndarray  #: the plan's affine maps of ũ = [u, 1], u-major: x₀ (N), y₀ (2), gradient (N)
    d_xg: np.ndarray  #: the μ-corrections of (x, gradient) per unit 2μPy
    lam: np.ndarray  #: the eigenvalues λ of G = CᵀSC
    uc: np.ndarray  #: UᵀCᵀ, G's eigenvectors in the level's metric
    uc_inv: np.ndarray  #: its inverse


class PivotingData(NamedTuple):
    """What the pivoting reads besides u and the factors: the sets' keys, their state and the
    problem's bounds."""

    keys: np.ndarray  #: (7, slots) the key of each stored set (:func:`set_keys`)
    counts: np.ndarray  #: (7,) sets stored per joint
    p: np.ndarray  #: (7, 2, 2) terminal penalty blocks
    warm: np.ndarray  #: (2, 7, N) the warm start: inputs at their lower, upper bounds
    active: np.ndarray  #: (2, 7, N) the set being pivoted, updated in place
    bounds: np.ndarray  #: (4, 7, N) v_lo, v_hi, v_lo − tol, v_hi + tol
    gz: np.ndarray  #: (7, N, 2N) the predicted states' rows, x-major
    bz: np.ndarray  #: (7, 4N, 3) each state bound's coefficients of (z₀, 1), upper then lower
    bz_tol: np.ndarray  #: (7, 4N) the state bounds' tolerance


def set_factors(
    h: NDArray,
    t: NDArray,
    chol: NDArray,
    f_map: NDArray,
    c_map: NDArray,
    v_lo: NDArray,
    v_hi: NDArray,
    lo: NDArray,
    hi: NDArray,
) -> SetFactors:
    """The factors of each joint's active set (inputs at their lower/upper bounds ``lo``, ``hi``,
    each (7, N)) for all joints at once, as :func:`pivot_step` reads them: from the Hessian in v
    (7, N, N), T (7, 2, N), P's Cholesky factors (7, 2, 2), the maps of f and c (u last) and the
    input box (7, N)."""
    joints = h.shape[0]
    fixed = lo | hi
    free = ~fixed
    tt = np.swapaxes(t, 1, 2)
    hm = np.where(free[:, :, None] & free[:, None, :], h, 0.0)
    inv = np.linalg.inv(hm + fixed[:, :, None] * np.eye(h.shape[1]))
    xc = np.where(lo, v_lo, np.where(hi, v_hi, 0.0))
    # rhs = free: −f_v − H x_c, fixed: x_c, with f_v = F ũ (no constant term)
    f_aug = np.concatenate([f_map, np.zeros((joints, f_map.shape[1], 1))], 2)
    rhs = np.where(free[..., None], -f_aug, 0.0)
    rhs[..., -1] += np.where(free, -(h @ xc[..., None])[..., 0], xc)
    x_map = inv @ rhs
    c_aug = np.concatenate([c_map, np.zeros((joints, 2, 1))], 2)
    y_map = t @ x_map + c_aug
    g_map = h @ x_map + f_aug
    xu = inv @ np.where(free[:, :, None], tt, 0.0)
    d_xg = np.concatenate([xu, tt - h @ xu], 1)
    s = t @ xu
    lam, vec = np.linalg.eigh(np.swapaxes(chol, 1, 2) @ s @ chol)
    uc = np.swapaxes(vec, 1, 2) @ np.swapaxes(chol, 1, 2)
    maps = np.ascontiguousarray(np.swapaxes(np.concatenate([x_map, y_map, g_map], 1), 1, 2))
    return SetFactors(maps, d_xg, lam, uc, np.linalg.inv(uc))


@njit(cache=True)
def set_keys(lo, hi):
    """One integer per joint naming its active set: bit k for an input at its lower bound,
    bit N + k for one at its upper bound."""
    joints, n = lo.shape
    keys = np.zeros(joints, np.int64)
    for j in range(joints):
        for k in range(n):
            if lo[j, k]:
                keys[j] |= 1 << k
            if hi[j, k]:
                keys[j] |= 1 << (n + k)
    return keys


@njit(cache=True)
def find_slots(lo, hi, keys, counts):
    """Each joint's slot of its active set among the ``counts[j]`` sets named in ``keys[j]``
    (:func:`set_keys`), −1 where the set is not there."""
    names = set_keys(lo, hi)
    slots = np.full(names.size, -1, np.int64)
    for j in range(names.size):
        for s in range(counts[j]):
            if keys[j, s] == names[j]:
                slots[j] = s
                break
    return slots


@njit(cache=True)
def multiplier(lam, beta, alpha, mu):
    """μ ≥ 0 with Σ βᵢ/(1 + 2μλᵢ)² = α by safeguarded Newton on 1/√level from ``mu``; −1 if no
    μ reaches α (the terms with λ = 0 alone exceed it)."""
    lam, beta = lam.ravel(), beta.ravel()
    floor = 0.0
    top = lam.max()
    for i in range(lam.size):
        if lam[i] <= 1e-12 * top:
            floor += beta[i]
    if floor >= alpha:
        return -1.0
    lo, hi = 0.0, MU_MAX
    for _ in range(60):
        level = 0.0
        slope = 0.0
        for i in range(lam.size):
            inv = 1.0 / (1.0 + 2.0 * mu * lam[i])
            term = beta[i] * inv * inv
            level += term
            slope -= 4.0 * lam[i] * term * inv
        if abs(level - alpha) <= 1e-12 * alpha:
            return mu
        if level > alpha:
            lo = mu
        else:
            hi = mu
        step = (level**-0.5 - alpha**-0.5) / (-0.5 * level**-1.5 * slope)
        mu = mu - step if lo < mu - step < hi else 0.5 * (lo + hi)
    return mu


@njit(cache=True)
def map_row(m, r, u):
    """Row r of the map m, stored u-major (width, rows), times u."""
    acc = 0.0
    for i in range(u.size):
        acc += m[i, r] * u[i]
    return acc


@njit(cache=True)
def map_rows(m, u, rows, out):
    """The first ``rows`` rows of the map m, stored u-major (width, rows), times u into out:
    the sums of :func:`map_row`, in its order, the inner loop over the rows."""
    out[:rows] = 0.0
    for i in range(u.size):
        ui = u[i]
        for r in range(rows):
            out[r] += m[i, r] * ui


@njit(cache=True)
def pivot_step(factors, slots, pivoting, u, lo, hi, bz_tol, alpha, terminal, mu_guess):
    """One block-pivoting step for a candidate active set (lo, hi): the plan, μ, the KKT check.

    The factors of each joint's set are read from the stores (:class:`SetFactors`) at
    ``slots``, the maps u-major; only the rows a check needs are evaluated (the gradient at
    the fixed inputs). Once the set has settled the predicted states z̄ = G_z x (``gz``: their 2N
    rows, stored x-major, 7 × N × 2N) are checked against the state box, whose bounds depend on u
    through z₀ alone: ``bz`` (7, 4N, 3) holds each bound's coefficients of (z₀, 1), upper rows then
    lower, met to ``bz_tol`` (7, 4N; the cautious margin taken off). ``pivoting``
    (:class:`PivotingData`) gives P, ``bounds``, ``gz`` and ``bz``.

    ``bounds`` rows are v_lo, v_hi, v_lo − tol, v_hi + tol (each (7, N)). Returns (outcome, x,
    μ): CONVERGED with the certified plan (clipped to its box), CHANGED with lo and hi updated in
    place, UNREACHABLE if this set keeps Ω_α out of reach, REJECTED if the settled plan breaks
    the terminal or a state bound.
    """
    maps_s, d_xg_s, lam_s, uc_s, uc_inv_s = factors
    p, bounds, gz, bz = pivoting.p, pivoting.bounds, pivoting.gz, pivoting.bz
    joints, n = lo.shape
    x = np.empty((joints, n))
    y = np.empty((joints, 2))
    py = np.zeros((joints, 2))
    plan = np.empty(max(n + 2, gz.shape[2]))
    for j in range(joints):
        map_rows(maps_s[j, slots[j]], u[j], n + 2, plan)
        x[j] = plan[:n]
        y[j, 0], y[j, 1] = plan[n], plan[n + 1]
    level = 0.0
    for j in range(joints):
        py[j, 0] = p[j, 0, 0] * y[j, 0] + p[j, 0, 1] * y[j, 1]
        py[j, 1] = p[j, 1, 0] * y[j, 0] + p[j, 1, 1] * y[j, 1]
        level += y[j, 0] * py[j, 0] + y[j, 1] * py[j, 1]
    mu = 0.0
    if terminal and level > alpha:
        w0 = np.empty((joints, 2))
        lam = np.empty((joints, 2))
        for j in range(joints):
            sj = slots[j]
            w0[j, 0] = uc_s[j, sj, 0, 0] * y[j, 0] + uc_s[j, sj, 0, 1] * y[j, 1]
            w0[j, 1] = uc_s[j, sj, 1, 0] * y[j, 0] + uc_s[j, sj, 1, 1] * y[j, 1]
            lam[j] = lam_s[j, sj]
        mu = multiplier(lam, w0 * w0, alpha, mu_guess)
        if mu < 0:
            return UNREACHABLE, x, 0.0
        level = 0.0
        for j in range(joints):
            sj = slots[j]
            s0 = w0[j, 0] / (1.0 + 2.0 * mu * lam[j, 0])
            s1 = w0[j, 1] / (1.0 + 2.0 * mu * lam[j, 1])
            y[j, 0] = uc_inv_s[j, sj, 0, 0] * s0 + uc_inv_s[j, sj, 0, 1] * s1
            y[j, 1] = uc_inv_s[j, sj, 1, 0] * s0 + uc_inv_s[j, sj, 1, 1] * s1
            py[j, 0] = p[j, 0, 0] * y[j, 0] + p[j, 0, 1] * y[j, 1]
            py[j, 1] = p[j, 1, 0] * y[j, 0] + p[j, 1, 1] * y[j, 1]
            level += y[j, 0] * py[j, 0] + y[j, 1] * py[j, 1]
            for k in range(n):
                x[j, k] -= (
                    2 * mu * (d_xg_s[j, sj, k, 0] * py[j, 0] + d_xg_s[j, sj, k, 1] * py[j, 1])
                )
    changed = False
    for j in range(joints):
        mj, uj, dj = maps_s[j, slots[j]], u[j], d_xg_s[j, slots[j]]
        for k in range(n):
            if lo[j, k] or hi[j, k]:
                grad = map_row(mj, n + 2 + k, uj)
                grad += 2 * mu * (dj[n + k, 0] * py[j, 0] + dj[n + k, 1] * py[j, 1])
                tol = KKT_TOL * (1 + abs(grad))
                if (lo[j, k] and grad < -tol) or (hi[j, k] and grad > tol):
                    lo[j, k] = hi[j, k] = False
                    changed = True
            elif x[j, k] < bounds[2, j, k]:
                lo[j, k] = changed = True
            elif x[j, k] > bounds[3, j, k]:
                hi[j, k] = changed = True
    if changed:
        return CHANGED, x, mu
    if terminal and level > alpha * (1 + 1e-9):
        return REJECTED, x, mu
    for j in range(joints):
        if leaves_states(gz[j], bz[j], bz_tol[j], x[j], u[j, 0], u[j, 1], plan):
            return REJECTED, x, mu
        for k in range(n):
            x[j, k] = min(max(x[j, k], bounds[0, j, k]), bounds[1, j, k])
    return CONVERGED, x, mu


@njit(cache=True)
def leaves_states(gz, bz, bz_tol, x, z0, z1, buffer):
    """Whether one joint's predicted states G_z x (``gz`` x-major, N × 2N) leave its state box
    beyond ``bz_tol`` (the box's bounds ``bz`` (4N, 3) as coefficients of (z₀, 1), upper rows
    then lower; :func:`pivot_step`), with ``buffer`` (≥ 2N) for the states."""
    rows = gz.shape[1]
    map_rows(gz, x, rows, buffer)
    for r in range(rows):
        if buffer[r] - box_bound(bz[r], z0, z1) > bz_tol[r]:
            return True
        if -buffer[r] - box_bound(bz[rows + r], z0, z1) > bz_tol[rows + r]:
            return True
    return False


@njit(cache=True)
def free_plan_leaves_states(maps_s, slots, u, bounds, gz, bz, bz_tol):
    """Whether some joint's plan with every input free (the set at ``slots`` in the stores)
    keeps its input box (``bounds`` rows 2, 3, with the tolerance; :func:`pivot_step`) and
    leaves its state box: that plan is then its optimum on the input bounds alone at μ = 0, so a
    state bound must be active in the solve (:mod:`~marsecli.control.mpc.route`)."""
    joints, n = bounds.shape[1], bounds.shape[2]
    plan = np.empty(n)
    states = np.empty(gz.shape[2])
    for j in range(joints):
        map_rows(maps_s[j, slots[j]], u[j], n, plan)
        inside = True
        for k in range(n):
            inside &= bounds[2, j, k] <= plan[k] <= bounds[3, j, k]
        if inside and leaves_states(gz[j], bz[j], bz_tol[j], plan, u[j, 0], u[j, 1], states):
            return True
    return False


@njit(cache=True)
def pivot(factors, pivoting, u, bz_tol, alpha, terminal, mu_guess, budget):
    """Up to ``budget`` steps of :func:`pivot_step` from the active set ``pivoting.active``
    (2, 7, N: inputs at their lower, upper bounds), updated in place. Returns (outcome, x, μ, steps
    taken); MISSING when a joint's set has no factors in the stores (slots by
    :func:`find_slots`), CHANGED when the budget ran out. On convergence the set shifted by
    one step, its last entry repeated (the next period's guess), is written into ``warm``
    (2, 7, N)."""
    keys, counts, warm, active = pivoting.keys, pivoting.counts, pivoting.warm, pivoting.active
    lo, hi = active[0], active[1]
    x = np.zeros(lo.shape)
    for used in range(budget):
        slots = find_slots(lo, hi, keys, counts)
        if slots.min() < 0:
            return MISSING, x, 0.0, used
        outcome, x, mu = pivot_step(
            factors, slots, pivoting, u, lo, hi, bz_tol, alpha, terminal, mu_guess
        )
        if outcome == CONVERGED:
            n = lo.shape[1]
            for side in range(2):
                for j in range(lo.shape[0]):
                    for k in range(n - 1):
                        warm[side, j, k] = active[side, j, k + 1]
                    warm[side, j, n - 1] = active[side, j, n - 1]
        if outcome != CHANGED:
            return outcome, x, mu, used + 1
    return CHANGED, x, 0.0, budget
