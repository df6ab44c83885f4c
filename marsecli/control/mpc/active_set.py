"""One joint's QP at a fixed terminal multiplier μ by the dual active-set method, compiled.

For a fixed μ each joint's problem in its inputs v (N) is a dense QP,
``min ½vᵀH_μv + f_μᵀv`` with ``H_μ = H + 2μTᵀPT``, ``f_μ = f + 2μTᵀPc``, subject to the input box
and the state box of the predicted z̄₁…z̄_N (rows G, two-sided). It is solved by the method of
Goldfarb and Idnani (1983) (:func:`goldfarb_idnani`): from the start set's equality-constrained
plan (:mod:`~marsecli.control.mpc.start`), constraints with negative multipliers are dropped,
then the most violated constraint is added until none is, a constraint whose multiplier would
turn negative leaving on the way (the factors: :mod:`~marsecli.control.mpc.constraints`).
"""

import numpy as np
from numba import njit

from marsecli.control.mpc.constraints import (
    add_constraint,
    all_rows,
    back_substitute,
    drop_constraint,
    equality_plan,
    normal_sign,
    row_dot,
    scaled_violation,
    times_normal,
)
from marsecli.control.mpc.start import factor_start_set

__all__ = ["goldfarb_idnani"]

_SET_CHANGES = 400  # active-set changes per joint and μ


@njit(cache=True)
def is_active(act, q, c):
    """Whether constraint c is among the q active ones."""
    for a in range(q):
        if act[a] == c:
            return True
    return False


@njit(cache=True)
def goldfarb_idnani(jt, rmat, f, cons, act, q, x, u, cache):
    """Goldfarb–Idnani on the constraints ``cons``
    (:class:`~marsecli.control.mpc.constraints.JointRows`) from the active set act[:q] (module
    docstring), its factors from
    ``cache`` (:func:`~marsecli.control.mpc.start.factor_start_set`). Returns the final q, or
    −1 if the constraints are inconsistent or the iteration does not settle."""
    rows, band, rows_t, upper, lower, scale = cons
    n, m = jt.shape[0], rows.shape[0]
    q = factor_start_set(jt, rmat, rows, band, scale, act, q, cache)
    d = np.empty(n)
    equality_plan(jt, rmat, q, act, cons, f, x, u)
    while q > 0:
        worst, pos = 0.0, -1
        for a in range(q):
            if u[a] < worst:
                worst, pos = u[a], a
        if pos < 0:
            break
        drop_constraint(jt, rmat, q, pos, act, u)
        q -= 1
        equality_plan(jt, rmat, q, act, cons, f, x, u)
    z = np.empty(n)
    r = np.empty(n)
    rx = np.empty(m)
    cand = np.empty(2 * m, np.int64)
    depth = np.empty(2 * m)
    held = taken = 0
    for _ in range(_SET_CHANGES):
        # the next violated constraint (slack per unit row norm): the last scan's, most violated
        # first, while it still is; else the most violated of a new scan
        best, p = 0.0, -1
        while taken < held and p < 0:
            c = cand[taken]
            taken += 1
            best = scaled_violation(row_dot(rows, band, c // 2, x), upper, lower, scale, c)
            if best < 0.0 and not is_active(act, q, c):
                p = c
        if p < 0:
            all_rows(rows_t, x, rx)
            held = taken = 0
            for i in range(m):
                for c in (2 * i, 2 * i + 1):
                    v = scaled_violation(rx[i], upper, lower, scale, c)
                    if v < 0.0 and not is_active(act, q, c):
                        k = held
                        while k > 0 and depth[k - 1] > v:
                            depth[k], cand[k] = depth[k - 1], cand[k - 1]
                            k -= 1
                        depth[k], cand[k] = v, c
                        held += 1
            if held == 0:
                return q
            best, p = depth[0], cand[0]
            taken = 1
        slack = best * scale[p // 2]
        up = 0.0
        added = False
        for _ in range(_SET_CHANGES):
            times_normal(jt, rows, band, p, d)
            z[:] = 0.0
            for i in range(q, n):
                for k in range(n):
                    z[k] += jt[i, k] * d[i]
            back_substitute(rmat, q, d, r)
            t1, drop = np.inf, -1
            for a in range(q):
                if r[a] > 0 and u[a] / r[a] < t1:
                    t1, drop = u[a] / r[a], a
            zn = normal_sign(p) * row_dot(rows, band, p // 2, z)
            t2 = -slack / zn if zn > 1e-14 * scale[p // 2] ** 2 else np.inf
            if t1 == np.inf and t2 == np.inf:
                return -1
            t = min(t1, t2)
            for a in range(q):
                u[a] -= t * r[a]
            up += t
            if t2 < np.inf:
                for k in range(n):
                    x[k] += t * z[k]
                slack += t * zn
            if t2 <= t1:
                add_constraint(jt, rmat, q, d)
                act[q], u[q] = p, up
                q += 1
                added = True
                break
            drop_constraint(jt, rmat, q, drop, act, u)
            q -= 1
        if not added:
            return -1
    return -1
