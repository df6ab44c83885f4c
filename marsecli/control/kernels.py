"""Compiled inner loops of the MPC solve (:mod:`marsecli.control.mpc`), by Numba.

Each kernel is the arithmetic of one step of :class:`~marsecli.control.mpc.TubeMpc` on arrays the
solver prepares (the per-active-set factors, the problem data); the algorithm and its
certificates are documented there. Compiled once per machine (``cache=True``).
"""

import numpy as np
from numba import njit

from marsecli.control.sliding import ism, ism_delivered

__all__ = [
    "CHANGED",
    "CONVERGED",
    "KKT_TOL",
    "MISSING",
    "MU_MAX",
    "REJECTED",
    "UNREACHABLE",
    "box_bound",
    "find_slots",
    "free_plan_leaves_states",
    "ism_command",
    "min_level",
    "multiplier",
    "pack",
    "pivot",
    "pivot_step",
    "set_keys",
    "share_torque",
]

#: Outcomes of :func:`pivot_step` and :func:`pivot` (MISSING: an active set is not factored).
CONVERGED, CHANGED, UNREACHABLE, REJECTED, MISSING = 0, 1, 2, 3, 4
#: Tolerance of the KKT certificate (relative) and the largest multiplier tried.
KKT_TOL = 1e-10
MU_MAX = 1e12


@njit(cache=True)
def pack(z0, zd, dd):
    """u = [z₀, z_d,0, …, z_d,N, D₁, …, D_M, 1] per joint from z₀ (7, 2), z_d (N + 1, 7, 2) and
    the learned offsets D (M, 7, 2), M = N or 0 (a nominal MPC)."""
    joints, steps, offsets = z0.shape[0], zd.shape[0], dd.shape[0]
    u = np.empty((joints, 2 * (steps + offsets) + 3))
    for j in range(joints):
        u[j, 0], u[j, 1] = z0[j, 0], z0[j, 1]
        for k in range(steps):
            u[j, 2 + 2 * k] = zd[k, j, 0]
            u[j, 3 + 2 * k] = zd[k, j, 1]
        for k in range(offsets):
            u[j, 2 + 2 * (steps + k)] = dd[k, j, 0]
            u[j, 3 + 2 * (steps + k)] = dd[k, j, 1]
        u[j, -1] = 1.0
    return u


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
def min_level(ct, c_map, u, mid, edge_a, edge_d, edge_dd):
    """Σⱼ of the squared distance from the origin to joint j's polygon of reachable terminal
    errors (w = Cᵀē coordinates), centred at Cᵀc + mid with c = c_map u."""
    total = 0.0
    joints, edges = edge_a.shape[0], edge_a.shape[1]
    width = c_map.shape[2]
    for j in range(joints):
        c0 = 0.0
        c1 = 0.0
        for i in range(width):
            c0 += c_map[j, 0, i] * u[j, i]
            c1 += c_map[j, 1, i] * u[j, i]
        w0 = ct[j, 0, 0] * c0 + ct[j, 0, 1] * c1 + mid[j, 0]
        w1 = ct[j, 1, 0] * c0 + ct[j, 1, 1] * c1 + mid[j, 1]
        inside = True
        best = np.inf
        for e in range(edges):
            a0 = edge_a[j, e, 0] + w0
            a1 = edge_a[j, e, 1] + w1
            d0, d1 = edge_d[j, e, 0], edge_d[j, e, 1]
            if d0 * a1 - d1 * a0 > 0:
                inside = False
            t = min(max(-(a0 * d0 + a1 * d1) / edge_dd[j, e], 0.0), 1.0)
            n0, n1 = a0 + t * d0, a1 + t * d1
            best = min(best, n0 * n0 + n1 * n1)
        if not inside:
            total += best
    return total


@njit(cache=True)
def _row(m, r, u):
    """Row r of the map m, stored u-major (width, rows), times u."""
    acc = 0.0
    for i in range(u.size):
        acc += m[i, r] * u[i]
    return acc


@njit(cache=True)
def _rows(m, u, rows, out):
    """The first ``rows`` rows of the map m, stored u-major (width, rows), times u into out:
    the sums of :func:`_row`, in its order, the inner loop over the rows."""
    out[:rows] = 0.0
    for i in range(u.size):
        ui = u[i]
        for r in range(rows):
            out[r] += m[i, r] * ui


@njit(cache=True)
def pivot_step(
    maps_s,
    d_xg_s,
    lam_s,
    uc_s,
    uc_inv_s,
    slots,
    p,
    u,
    lo,
    hi,
    bounds,
    gz,
    bz,
    bz_tol,
    alpha,
    terminal,
    mu_guess,
):
    """One block-pivoting step for a candidate active set (lo, hi): the plan, μ, the KKT check.

    The factors of each joint's set are read from the stores (7, slots, …) at ``slots``, the
    maps u-major; only the rows a check needs are evaluated (the gradient at the fixed inputs).
    Once the set has settled the predicted states z̄ = G_z x (``gz``: their 2N rows, stored
    x-major, 7 × N × 2N) are checked against the state box, whose bounds depend on u through z₀
    alone: ``bz`` (7, 4N, 3) holds each bound's coefficients of (z₀, 1), upper rows then lower.

    ``bounds`` rows are v_lo, v_hi, v_lo − tol, v_hi + tol (each (7, N)). Returns (outcome, x,
    μ): CONVERGED with the certified plan (clipped to its box), CHANGED with lo and hi updated in
    place, UNREACHABLE if this set keeps Ω_α out of reach, REJECTED if the settled plan breaks
    the terminal or a state bound.
    """
    joints, n = lo.shape
    x = np.empty((joints, n))
    y = np.empty((joints, 2))
    py = np.zeros((joints, 2))
    plan = np.empty(max(n + 2, gz.shape[2]))
    for j in range(joints):
        _rows(maps_s[j, slots[j]], u[j], n + 2, plan)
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
                grad = _row(mj, n + 2 + k, uj)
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
        if _leaves_states(gz[j], bz[j], bz_tol[j], x[j], u[j, 0], u[j, 1], plan):
            return REJECTED, x, mu
        for k in range(n):
            x[j, k] = min(max(x[j, k], bounds[0, j, k]), bounds[1, j, k])
    return CONVERGED, x, mu


@njit(cache=True)
def _leaves_states(gz, bz, bz_tol, x, z0, z1, buffer):
    """Whether one joint's predicted states G_z x (``gz`` x-major, N × 2N) leave its state box
    beyond ``bz_tol`` (the box's bounds ``bz`` (4N, 3) as coefficients of (z₀, 1), upper rows
    then lower; :func:`pivot_step`), with ``buffer`` (≥ 2N) for the states."""
    rows = gz.shape[1]
    _rows(gz, x, rows, buffer)
    for r in range(rows):
        if buffer[r] - box_bound(bz[r], z0, z1) > bz_tol[r]:
            return True
        if -buffer[r] - box_bound(bz[rows + r], z0, z1) > bz_tol[rows + r]:
            return True
    return False


@njit(cache=True)
def box_bound(coefficients, z0, z1):
    """A state-box bound from its coefficients of (z₀, 1) (``bz`` of :func:`pivot_step`)."""
    return coefficients[0] * z0 + coefficients[1] * z1 + coefficients[2]


@njit(cache=True)
def free_plan_leaves_states(maps_s, slots, u, bounds, gz, bz, bz_tol):
    """Whether some joint's plan with every input free (the set at ``slots`` in the stores)
    keeps its input box (``bounds`` rows 2, 3, with the tolerance; :func:`pivot_step`) and
    leaves its state box: that plan is then its optimum on the input bounds alone at μ = 0, so a
    state bound must be active in the solve (:mod:`~marsecli.control.mpc_route`)."""
    joints, n = bounds.shape[1], bounds.shape[2]
    plan = np.empty(n)
    states = np.empty(gz.shape[2])
    for j in range(joints):
        _rows(maps_s[j, slots[j]], u[j], n, plan)
        inside = True
        for k in range(n):
            inside &= bounds[2, j, k] <= plan[k] <= bounds[3, j, k]
        if inside and _leaves_states(gz[j], bz[j], bz_tol[j], plan, u[j, 0], u[j, 1], states):
            return True
    return False


@njit(cache=True)
def pivot(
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
    bz_tol,
    alpha,
    terminal,
    mu_guess,
    budget,
):
    """Up to ``budget`` steps of :func:`pivot_step` from the active set ``active`` (2, 7, N:
    inputs at their lower, upper bounds), updated in place. Returns (outcome, x, μ, steps
    taken); MISSING when a joint's set has no factors in the stores (slots by
    :func:`find_slots`), CHANGED when the budget ran out. On convergence the set shifted by
    one step, its last entry repeated (the next period's guess), is written into ``warm``
    (2, 7, N)."""
    lo, hi = active[0], active[1]
    x = np.zeros(lo.shape)
    for used in range(budget):
        slots = find_slots(lo, hi, keys, counts)
        if slots.min() < 0:
            return MISSING, x, 0.0, used
        outcome, x, mu = pivot_step(
            maps_s,
            d_xg_s,
            lam_s,
            uc_s,
            uc_inv_s,
            slots,
            p,
            u,
            lo,
            hi,
            bounds,
            gz,
            bz,
            bz_tol,
            alpha,
            terminal,
            mu_guess,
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


@njit(cache=True)
def ism_command(
    v_mpc,
    mass,
    bias,
    dq,
    rates,
    k,
    state,
    gains,
    dt,
    implicit,
    lag,
    horizon,
    limits,
    code,
    row,
):
    """The torque of v_mpc, M v_mpc + h (3.58) from the nominal ``mass`` and ``bias``, plus the
    ISM (:func:`~marsecli.control.sliding.ism` on the velocity error dq − q̇_d, its ``state``
    advanced in place; ``implicit``: the backward-Euler switching term looking ``horizon`` (s)
    ahead through the drive's ``lag``, s) shared within ``limits`` (rows min, max) by
    :func:`share_torque`. The reference's (q̇_d, q̈_d) at step ``k`` are ``rates[k]`` (T, 2, n),
    held at the last sample after its end. The step's signals go into ``row`` (5, n): v_mpc,
    the MPC status ``code``, the applied ν_ISM, ς and ν = v_mpc + ν_ISM."""
    now = rates[min(k, rates.shape[0] - 1)]
    tau_mpc = mass @ v_mpc + bias
    v_ism, sigma = ism(dq - now[0], state, v_mpc, now[1], dt, gains, implicit, lag, horizon)
    tau, v_ism = share_torque(tau_mpc, mass, v_ism, limits[0], limits[1])
    ism_delivered(state, v_ism, lag, dt)
    for i in range(v_mpc.size):
        row[0, i] = v_mpc[i]
        row[1, i] = code
        row[2, i] = v_ism[i]
        row[3, i] = sigma[i]
        row[4, i] = v_mpc[i] + v_ism[i]
    return tau


@njit(cache=True)
def share_torque(tau_mpc, mass, v_ism, lo, hi):
    """The ISM's torque M v_ism on top of the MPC's ``tau_mpc`` within the limits [lo, hi]
    (never tighter than tau_mpc itself): the command and the ν_ISM it applies.

    Each joint's ν_ISM is first limited to the acceleration its own torque headroom can deliver,
    (limit − tau_mpc)/M_ii, and only then multiplied by M, so that the coupling terms M_ij ν_j
    of the other rows compensate accelerations that are actually applied. (Clipping the torque
    of a saturated joint alone would leave its coupling terms acting on its neighbours as a
    false acceleration — on a light wrist joint, larger than its own ISM.) A joint whose
    torque the coupling still pushes past a limit is held at that limit by changing its own
    ν_ISM only, the others' kept, until no limit is passed (at most one round per joint)."""
    n = v_ism.size
    v = np.empty(n)
    low, high = np.empty(n), np.empty(n)
    for i in range(n):
        low[i], high[i] = min(lo[i], tau_mpc[i]), max(hi[i], tau_mpc[i])
        room_lo = (low[i] - tau_mpc[i]) / mass[i, i]
        room_hi = (high[i] - tau_mpc[i]) / mass[i, i]
        v[i] = min(max(v_ism[i], room_lo), room_hi)
    target = np.empty(n)
    held = np.zeros(n, np.bool_)
    total = np.empty(n)
    for _ in range(n):
        for i in range(n):
            total[i] = tau_mpc[i]
            for j in range(n):
                total[i] += mass[i, j] * v[j]
        passed = False
        for i in range(n):  # held joints sit at their limit (to rounding: clipped on return)
            if not held[i] and (total[i] > high[i] or total[i] < low[i]):
                target[i] = high[i] if total[i] > high[i] else low[i]
                held[i] = passed = True
        if not passed:
            return np.minimum(np.maximum(total, low), high), v
        index = np.flatnonzero(held)
        sub = np.empty((index.size, index.size))
        rhs = np.empty(index.size)
        for a in range(index.size):
            i = index[a]
            rhs[a] = target[i] - tau_mpc[i]
            for j in range(n):
                if not held[j]:
                    rhs[a] -= mass[i, j] * v[j]
            for b in range(index.size):
                sub[a, b] = mass[i, index[b]]
        solved = _solve_spd(sub, rhs)
        for a in range(index.size):
            v[index[a]] = solved[a]
    total = np.minimum(np.maximum(tau_mpc + mass @ v, low), high)
    return total, _solve_spd(mass.copy(), total - tau_mpc)


@njit(cache=True)
def _solve_spd(a, b):
    """a⁻¹b for a small symmetric positive definite a (a principal block of M), by Cholesky in
    place (a is overwritten)."""
    n = b.size
    for j in range(n):
        for k in range(j):
            a[j, j] -= a[j, k] * a[j, k]
        a[j, j] = np.sqrt(a[j, j])
        for i in range(j + 1, n):
            for k in range(j):
                a[i, j] -= a[i, k] * a[j, k]
            a[i, j] /= a[j, j]
    x = b.copy()
    for i in range(n):
        for k in range(i):
            x[i] -= a[i, k] * x[k]
        x[i] /= a[i, i]
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            x[i] -= a[k, i] * x[k]
        x[i] /= a[i, i]
    return x
