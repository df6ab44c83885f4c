"""The constraint rows of one joint's QP and the factors of its active set, compiled by Numba.

A joint's constraints are its rows (M, N) — the N inputs, then the predicted states z̄₁…z̄_N, two
rows a step — each bounded above and below; constraint c = 2i is row i's upper bound, c = 2i + 1
its lower bound, in the ≥ form nᵀx ≥ b (:func:`normal_sign`). The active set's factors are those
of Goldfarb and Idnani (1983): J = L⁻ᵀQ (H = LLᵀ, QR of L⁻¹N_A) kept as Jᵀ, and R; a constraint
is added by a Householder reflection (:func:`add_constraint`), dropped by Givens rotations
(:func:`drop_constraint`). Rows are read over their band of nonzero columns (:func:`row_bands`).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from marsecli.control.mpc.tolerances import KKT_TOL

__all__ = [
    "JointRows",
    "add_constraint",
    "all_rows",
    "back_substitute",
    "bound_of",
    "drop_constraint",
    "equality_plan",
    "forward_residual",
    "inverse_factor",
    "normal_sign",
    "row_bands",
    "row_dot",
    "scaled_violation",
    "times_normal",
]


class JointRows(NamedTuple):
    """One joint's constraints as the active-set method reads them (M = 3N rows)."""

    rows: np.ndarray  #: (M, N) the rows: the N inputs, then z̄₁…z̄_N, two a step
    band: np.ndarray  #: (M, 2) each row's nonzero columns [first, last) (:func:`row_bands`)
    rows_t: np.ndarray  #: (N, M) the rows transposed
    upper: np.ndarray  #: (M,) the rows' upper bounds
    lower: np.ndarray  #: (M,) and lower bounds
    scale: np.ndarray  #: (M,) the rows' norms


@njit(cache=True)
def inverse_factor(h):
    """Jᵀ = L⁻¹ for H = LLᵀ (rows of the result are the columns of J = L⁻ᵀ); None-free: a
    matrix that is not positive definite gives NaN."""
    n = h.shape[0]
    low = np.zeros((n, n))
    for j in range(n):
        acc = h[j, j]
        for k in range(j):
            acc -= low[j, k] * low[j, k]
        low[j, j] = np.sqrt(acc) if acc > 0 else np.nan
        for i in range(j + 1, n):
            acc = h[i, j]
            for k in range(j):
                acc -= low[i, k] * low[j, k]
            low[i, j] = acc / low[j, j]
    inv = np.zeros((n, n))
    for i in range(n):
        inv[i, i] = 1.0 / low[i, i]
        for j in range(i):
            acc = 0.0
            for k in range(j, i):
                acc += low[i, k] * inv[k, j]
            inv[i, j] = -acc / low[i, i]
    return inv


@njit(cache=True)
def row_bands(rows, bands, rows_t):
    """Each row's nonzero columns [first, last) into ``bands`` (M, 2), and the rows transposed
    into ``rows_t`` (N, M): the inputs' rows are unit vectors, a state's row ends at its step,
    so products over the band alone are exact and cheaper."""
    n = rows.shape[1]
    rows_t[:] = rows.T
    for i in range(rows.shape[0]):
        first, last = 0, 0
        for k in range(n):
            if rows[i, k] != 0.0:
                first = k
                break
        for k in range(n - 1, -1, -1):
            if rows[i, k] != 0.0:
                last = k + 1
                break
        bands[i, 0], bands[i, 1] = min(first, last), last


@njit(cache=True)
def row_dot(rows, band, i, x):
    """Row i of the constraints times x, over its band."""
    acc = 0.0
    for k in range(band[i, 0], band[i, 1]):
        acc += rows[i, k] * x[k]
    return acc


@njit(cache=True)
def all_rows(rows_t, x, out):
    """out = every constraint row times x (column by column: the same sums as
    :func:`row_dot`, in the same order)."""
    out[:] = 0.0
    for k in range(rows_t.shape[0]):
        xk = x[k]
        if xk != 0.0:
            for i in range(rows_t.shape[1]):
                out[i] += rows_t[k, i] * xk


@njit(cache=True)
def normal_sign(c):
    """The constraint c in the ≥ form nᵀx ≥ b: c = 2i for row i's upper bound (n = −row),
    c = 2i + 1 for its lower bound (n = row)."""
    return 1.0 if c % 2 else -1.0


@njit(cache=True)
def times_normal(jt, rows, band, c, d):
    """d = Jᵀn for the normal n of constraint c (:func:`normal_sign`)."""
    i = c // 2
    sign = normal_sign(c)
    lo, hi = band[i, 0], band[i, 1]
    n = jt.shape[0]
    r = 0
    while r + 4 <= n:  # four sums at once, each in its own order: latency, not rounding
        a0 = a1 = a2 = a3 = 0.0
        for k in range(lo, hi):
            rk = rows[i, k]
            a0 += jt[r, k] * rk
            a1 += jt[r + 1, k] * rk
            a2 += jt[r + 2, k] * rk
            a3 += jt[r + 3, k] * rk
        d[r], d[r + 1], d[r + 2], d[r + 3] = sign * a0, sign * a1, sign * a2, sign * a3
        r += 4
    for rest in range(r, n):
        acc = 0.0
        for k in range(lo, hi):
            acc += jt[rest, k] * rows[i, k]
        d[rest] = sign * acc


@njit(cache=True)
def bound_of(upper, lower, c):
    """The bound b of constraint c in the ≥ form nᵀx ≥ b (:func:`normal_sign`)."""
    i = c // 2
    return lower[i] if c % 2 else -upper[i]


@njit(cache=True)
def scaled_violation(value, upper, lower, scale, c):
    """Constraint c's slack per unit row norm at a row value, if it is violated beyond the
    tolerance; else 0."""
    i = c // 2
    bound = lower[i] if c % 2 else upper[i]
    slack = (value - bound) if c % 2 else (bound - value)
    return slack / scale[i] if slack < -KKT_TOL * (1 + abs(bound)) else 0.0


@njit(cache=True)
def add_constraint(jt, rmat, q, d):
    """Append the constraint with d = Jᵀn to the factors: one Householder reflection on rows
    q… of Jᵀ takes d[q:] to a multiple of its first unit vector (a sum per row of Jᵀ, in
    order, then an update of each)."""
    n = jt.shape[0]
    if q < n - 1:
        norm = 0.0
        for i in range(q, n):
            norm += d[i] * d[i]
        norm = np.sqrt(norm)
        if norm > 0.0:
            head = d[q] + (norm if d[q] >= 0.0 else -norm)  # v = d[q:] + sign(d_q)‖d[q:]‖e₁
            vv = head * head
            for i in range(q + 1, n):
                vv += d[i] * d[i]
            w = np.zeros(n)
            for k in range(n):
                w[k] = head * jt[q, k]
            for i in range(q + 1, n):
                di = d[i]
                for k in range(n):
                    w[k] += di * jt[i, k]
            scale = 2.0 / vv
            for k in range(n):
                w[k] *= scale
            for k in range(n):
                jt[q, k] -= head * w[k]
            for i in range(q + 1, n):
                di = d[i]
                for k in range(n):
                    jt[i, k] -= di * w[k]
            d[q] = -norm if d[q] >= 0.0 else norm
            for i in range(q + 1, n):
                d[i] = 0.0
    for i in range(q + 1):
        rmat[i, q] = d[i]


@njit(cache=True)
def drop_constraint(jt, rmat, q, pos, act, u):
    """Remove the active constraint at position ``pos`` (of q) from the factors, the list and
    the multipliers."""
    n = jt.shape[0]
    for col in range(pos, q - 1):
        for i in range(col + 2):
            rmat[i, col] = rmat[i, col + 1]
        act[col], u[col] = act[col + 1], u[col + 1]
    for i in range(q):
        rmat[i, q - 1] = 0.0
    for i in range(pos, q - 1):
        a, b = rmat[i, i], rmat[i + 1, i]
        if b == 0.0:
            continue
        h = np.hypot(a, b)
        cs, sn = a / h, b / h
        for col in range(i, q - 1):
            x, y = rmat[i, col], rmat[i + 1, col]
            rmat[i, col] = cs * x + sn * y
            rmat[i + 1, col] = -sn * x + cs * y
        rmat[i + 1, i] = 0.0
        for k in range(n):
            x, y = jt[i, k], jt[i + 1, k]
            jt[i, k] = cs * x + sn * y
            jt[i + 1, k] = -sn * x + cs * y


@njit(cache=True)
def back_substitute(rmat, q, d, out):
    """out = R⁻¹d (R upper triangular, q × q)."""
    for i in range(q - 1, -1, -1):
        acc = d[i]
        for k in range(i + 1, q):
            acc -= rmat[i, k] * out[k]
        out[i] = acc / rmat[i, i]


@njit(cache=True)
def equality_plan(jt, rmat, q, act, cons, f, x, u):
    """The plan with the q active constraints (of the :class:`JointRows` ``cons``) as
    equalities and their multipliers: x = x₀ + J₁R⁻ᵀr, u = R⁻¹R⁻ᵀr, r = b_A − N_Aᵀx₀,
    x₀ = −JJᵀf."""
    n = jt.shape[0]
    d = np.empty(n)
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc += jt[i, k] * f[k]
        d[i] = acc
    x[:] = 0.0
    for i in range(n):
        for k in range(n):
            x[k] -= jt[i, k] * d[i]
    if q == 0:
        return
    w = np.empty(q)
    forward_residual(rmat, q, act, cons, x, w)
    for i in range(q):
        for k in range(n):
            x[k] += jt[i, k] * w[i]
    back_substitute(rmat, q, w, u)


@njit(cache=True)
def forward_residual(rmat, q, act, cons, x0, w):
    """w = R⁻ᵀr with r = b_A − N_Aᵀx₀ (forward substitution; :func:`equality_plan`)."""
    rows, band, upper, lower = cons.rows, cons.band, cons.upper, cons.lower
    for a in range(q):
        i, sign = act[a] // 2, normal_sign(act[a])
        acc = bound_of(upper, lower, act[a])
        for k in range(band[i, 0], band[i, 1]):
            acc -= sign * rows[i, k] * x0[k]
        for i in range(a):
            acc -= rmat[i, a] * w[i]
        w[a] = acc / rmat[a, a]
