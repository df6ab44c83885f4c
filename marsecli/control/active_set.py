"""The MPC with its state bounds (3.76): a dual active-set method per joint, μ by the secular
equation of the active sets, compiled by Numba.

For a fixed terminal multiplier μ each joint's problem in its inputs v (N) is a dense QP,
``min ½vᵀH_μv + f_μᵀv`` with ``H_μ = H + 2μTᵀPT``, ``f_μ = f + 2μTᵀPc``, subject to the input box
and the state box of the predicted z̄₁…z̄_N (rows G, two-sided). It is solved by the method of
Goldfarb and Idnani (1983): from the unconstrained minimum, the most violated constraint is added
until none is, a constraint whose multiplier would turn negative leaving on the way; the
factors J = L⁻ᵀQ (H_μ = LLᵀ, QR of L⁻¹N_A) and R are updated by a Householder reflection when a
constraint is added, by Givens rotations when one is dropped. A joint starts from its active set
of the previous solve, shifted by one step (the warm start): the set's equality-constrained plan
is computed, constraints with negative multipliers are dropped, and the iteration goes on from
there.

A joint whose start set holds no state bound starts instead from a tail run of velocity bounds
when its unconstrained plan breaks the last step's (:func:`_tail_start`): the joint at its speed
limit over the horizon's end, the set the state-bounded optima hold almost always. Adding those
up to N constraints one by one was most of a cold solve. The 2N runs of each joint are factored
once, with the maps (N_AᵀH⁻¹N_A)⁻¹ from their residuals to their multipliers, so that the
longest run whose multipliers are all nonnegative is found by bisection on its first step at a
matrix-vector product a probe; the active-set method then corrects the start as it would any.

The joints are coupled by μ only. For fixed active sets the terminal errors follow
``y(μ′) = (I + 2(μ′ − μ)SP)⁻¹ y(μ)`` with ``S = TJ₂J₂ᵀTᵀ`` (J₂ the null-space columns of J), so μ
solves a scalar secular equation; the QPs are solved again at that μ from their sets, until the
sets no longer change and the terminal level is α (or μ = 0 and the level is below it), the root
kept inside a bracket of μ where the level is known to be above and below α.

A joint whose N active constraints fix its plan is pinned when the gradient g = 2TᵀPy of its
terminal level lies in the cone of their normals (N_A s = g, s ≥ 0): its multipliers at any
larger μ are u + (μ′ − μ)s, so its plan stays optimal and is only certified again, not solved.

Ω_α is out of reach once a lower bound of the least terminal level over the feasible plans
exceeds α (:func:`_floor`), or the level at μ = MU_MAX does; the μ = 0 solve met on the way (the
terminal constraint inactive) is then dual mode's optimum. Per joint, with w = Cᵀy its terminal
error in the level's metric (P = CCᵀ) and e = Cw/‖w‖, every feasible plan's level is at least
φ² for φ = min eᵀ(Tv + c) ≥ 0 over the feasible plans (Cauchy–Schwarz); φ, a linear program, is
bounded below by its Lagrangian with the multipliers of the current active set on the state rows
and the input box kept (a closed form). The bound holds for any multipliers; it is tight at the
plan of least level, so a vertex near it (the μ = 0 solve, most often) decides.

The result is certified before it is returned (:func:`_certified`): every constraint met and the
multipliers nonnegative to the KKT tolerance, stationarity ``H_μv + f_μ = N_A u`` to it, the
terminal level ≤ α(1 + 1e-9) and equal to α when μ > 0.
"""

import numpy as np
from numba import njit

from marsecli.control.kernels import KKT_TOL, MU_MAX, box_bound

__all__ = [
    "CONVERGED",
    "FAILED",
    "RELAXED",
    "UNREACHABLE",
    "inverse_factor",
    "new_cache",
    "no_pins",
    "problem_data",
    "shift_sets",
    "solve_joints",
    "state_bounded",
]

#: Outcomes of :func:`solve_joints` (RELAXED: Ω_α is out of reach, and the plan is the optimum
#: without the terminal constraint, the μ = 0 solve met on the way).
CONVERGED, UNREACHABLE, FAILED, RELAXED = 0, 1, 2, 3
_OUTER = 60  # μ iterations
_INNER = 400  # active-set changes per joint and μ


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
def _bands(rows, bands, rows_t):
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
def _row_dot(rows, band, i, x):
    """Row i of the constraints times x, over its band."""
    acc = 0.0
    for k in range(band[i, 0], band[i, 1]):
        acc += rows[i, k] * x[k]
    return acc


@njit(cache=True)
def _all_rows(rows_t, x, out):
    """out = every constraint row times x (column by column: the same sums as
    :func:`_row_dot`, in the same order)."""
    out[:] = 0.0
    for k in range(rows_t.shape[0]):
        xk = x[k]
        if xk != 0.0:
            for i in range(rows_t.shape[1]):
                out[i] += rows_t[k, i] * xk


@njit(cache=True)
def _sign(c):
    """The constraint c in the ≥ form nᵀx ≥ b: c = 2i for row i's upper bound (n = −row),
    c = 2i + 1 for its lower bound (n = row)."""
    return 1.0 if c % 2 else -1.0


@njit(cache=True)
def _times_normal(jt, rows, band, c, d):
    """d = Jᵀn for the normal n of constraint c (:func:`_sign`)."""
    i = c // 2
    sign = _sign(c)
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
def _rhs(upper, lower, c):
    i = c // 2
    return lower[i] if c % 2 else -upper[i]


@njit(cache=True)
def _add(jt, rmat, q, d):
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
def _drop(jt, rmat, q, pos, act, u):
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
def _back(rmat, q, d, out):
    """out = R⁻¹d (R upper triangular, q × q)."""
    for i in range(q - 1, -1, -1):
        acc = d[i]
        for k in range(i + 1, q):
            acc -= rmat[i, k] * out[k]
        out[i] = acc / rmat[i, i]


@njit(cache=True)
def _equality(jt, rmat, q, act, rows, band, upper, lower, f, x, u):
    """The plan with the q active constraints as equalities and their multipliers:
    x = x₀ + J₁R⁻ᵀr, u = R⁻¹R⁻ᵀr, r = b_A − N_Aᵀx₀, x₀ = −JJᵀf."""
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
    _forward(rmat, q, act, rows, band, upper, lower, x, w)
    for i in range(q):
        for k in range(n):
            x[k] += jt[i, k] * w[i]
    _back(rmat, q, w, u)


@njit(cache=True)
def _forward(rmat, q, act, rows, band, upper, lower, x0, w):
    """w = R⁻ᵀr with r = b_A − N_Aᵀx₀ (forward substitution; :func:`_equality`)."""
    for a in range(q):
        i, sign = act[a] // 2, _sign(act[a])
        acc = _rhs(upper, lower, act[a])
        for k in range(band[i, 0], band[i, 1]):
            acc -= sign * rows[i, k] * x0[k]
        for i in range(a):
            acc -= rmat[i, a] * w[i]
        w[a] = acc / rmat[a, a]


@njit(cache=True)
def _key(act, q):
    """The set act[:q] as a bit mask (three words: constraints 0…191)."""
    key = np.zeros(3, np.int64)
    for a in range(q):
        key[act[a] // 64] |= np.int64(1) << np.int64(act[a] % 64)
    return key


@njit(cache=True)
def _warm(jt, rmat, rows, band, scale, act, q, keys, sizes, acts, jts, rs, meta):
    """Factor the warm set act[:q] (its independent constraints) into jt and rmat, or copy the
    factors from the cache (keys, sizes, acts, jts, rs; meta = [sets held, next slot, first slot
    of the ring]) when it holds them; a newly factored set is stored when the cache is given
    (meta.size > 0), in the ring after the tail runs (:func:`new_cache`). Returns the number of
    constraints factored."""
    n = jt.shape[0]
    key = _key(act, q)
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
        _times_normal(jt, rows, band, act[a], d)
        tail = 0.0
        for i in range(kept, n):
            tail += d[i] * d[i]
        if kept < n and tail > 1e-20 * scale[act[a] // 2] ** 2:
            _add(jt, rmat, kept, d)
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


@njit(cache=True)
def _violation(value, upper, lower, scale, c):
    """Constraint c's slack per unit row norm at a row value, if it is violated beyond the
    tolerance; else 0."""
    i = c // 2
    bound = lower[i] if c % 2 else upper[i]
    slack = (value - bound) if c % 2 else (bound - value)
    return slack / scale[i] if slack < -KKT_TOL * (1 + abs(bound)) else 0.0


@njit(cache=True)
def _active(act, q, c):
    """Whether constraint c is among the q active ones."""
    for a in range(q):
        if act[a] == c:
            return True
    return False


@njit(cache=True)
def _qp(jt, rmat, f, rows, band, rows_t, upper, lower, scale, act, q, x, u, cache):
    """Goldfarb–Idnani from the active set act[:q] (module docstring), its factors from
    ``cache`` (:func:`_warm`). Returns the final q, or −1 if the constraints are inconsistent
    or the iteration does not settle."""
    n, m = jt.shape[0], rows.shape[0]
    q = _warm(jt, rmat, rows, band, scale, act, q, *cache)
    d = np.empty(n)
    _equality(jt, rmat, q, act, rows, band, upper, lower, f, x, u)
    while q > 0:
        worst, pos = 0.0, -1
        for a in range(q):
            if u[a] < worst:
                worst, pos = u[a], a
        if pos < 0:
            break
        _drop(jt, rmat, q, pos, act, u)
        q -= 1
        _equality(jt, rmat, q, act, rows, band, upper, lower, f, x, u)
    z = np.empty(n)
    r = np.empty(n)
    rx = np.empty(m)
    cand = np.empty(2 * m, np.int64)
    depth = np.empty(2 * m)
    held = taken = 0
    for _ in range(_INNER):
        # the next violated constraint (slack per unit row norm): the last scan's, most violated
        # first, while it still is; else the most violated of a new scan
        best, p = 0.0, -1
        while taken < held and p < 0:
            c = cand[taken]
            taken += 1
            best = _violation(_row_dot(rows, band, c // 2, x), upper, lower, scale, c)
            if best < 0.0 and not _active(act, q, c):
                p = c
        if p < 0:
            _all_rows(rows_t, x, rx)
            held = taken = 0
            for i in range(m):
                for c in (2 * i, 2 * i + 1):
                    v = _violation(rx[i], upper, lower, scale, c)
                    if v < 0.0 and not _active(act, q, c):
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
        for _ in range(_INNER):
            _times_normal(jt, rows, band, p, d)
            z[:] = 0.0
            for i in range(q, n):
                for k in range(n):
                    z[k] += jt[i, k] * d[i]
            _back(rmat, q, d, r)
            t1, drop = np.inf, -1
            for a in range(q):
                if r[a] > 0 and u[a] / r[a] < t1:
                    t1, drop = u[a] / r[a], a
            zn = _sign(p) * _row_dot(rows, band, p // 2, z)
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
                _add(jt, rmat, q, d)
                act[q], u[q] = p, up
                q += 1
                added = True
                break
            _drop(jt, rmat, q, drop, act, u)
            q -= 1
        if not added:
            return -1
    return -1


@njit(cache=True)
def _certified(h, f, rows, band, rows_t, upper, lower, act, q, x, u):
    """KKT to the tolerance: every constraint met, u ≥ 0, H x + f = N_A u."""
    n, m = x.size, rows.shape[0]
    rx = np.empty(m)
    _all_rows(rows_t, x, rx)
    for i in range(m):
        acc = rx[i]
        if acc > upper[i] + KKT_TOL * (1 + abs(upper[i])):
            return False
        if acc < lower[i] - KKT_TOL * (1 + abs(lower[i])):
            return False
    grad = h @ x + f
    size = 1.0
    for k in range(n):
        size = max(size, abs(f[k]))
    for a in range(q):
        if u[a] < -KKT_TOL * (1 + abs(u[a])):
            return False
        i, sign = act[a] // 2, _sign(act[a])
        for k in range(band[i, 0], band[i, 1]):
            grad[k] -= u[a] * (sign * rows[i, k])
    for k in range(n):
        if abs(grad[k]) > KKT_TOL * size:
            return False
    return True


@njit(cache=True)
def _pin(jt, rmat, tj, pj, yj, u, mu, pins, j):
    """Pin joint j if its set fixes its plan (N constraints) and stays optimal for every larger μ:
    H_μx + f_μ = Hx + f + μg with g = 2TᵀPy, so the multipliers are u + (μ′ − μ)s with N_A s = g,
    s = R⁻¹Jᵀg; s ≥ 0 keeps them nonnegative (then x also minimises the terminal level)."""
    n = jt.shape[0]
    g = 2.0 * (tj.T @ (pj @ yj))
    d = jt @ g
    slope = pins[2][j]
    _back(rmat, n, d, slope)
    pins[0][j] = slope.min() >= 0.0
    pins[1][j] = u[:n]
    pins[3][j] = mu


@njit(cache=True)
def _floor(jt, rmat, q, act, rows, band, upper, lower, tj, cj, cholj, yj):
    """A lower bound of the least terminal level of one joint over its feasible plans (module
    docstring), from its plan's terminal error y and active set act[:q] with factors J, R (any
    μ: the feasible set does not depend on it)."""
    n = jt.shape[0]
    w0 = cholj[0, 0] * yj[0] + cholj[1, 0] * yj[1]
    w1 = cholj[0, 1] * yj[0] + cholj[1, 1] * yj[1]
    norm = np.hypot(w0, w1)
    if norm == 0.0:
        return 0.0
    e0 = (cholj[0, 0] * w0 + cholj[0, 1] * w1) / norm
    e1 = (cholj[1, 0] * w0 + cholj[1, 1] * w1) / norm
    grad = e0 * tj[0] + e1 * tj[1]
    phi = e0 * cj[0] + e1 * cj[1]
    d = jt @ grad
    s = np.empty(n)
    _back(rmat, q, d, s)  # N_A s = grad when q = N; its projection on the active normals else
    for a in range(q):
        i = act[a] // 2
        if i < n or s[a] <= 0.0:
            continue  # the input box is kept whole below
        sign = _sign(act[a])
        for k in range(band[i, 0], band[i, 1]):
            grad[k] -= s[a] * sign * rows[i, k]
        phi += s[a] * _rhs(upper, lower, act[a])
    for k in range(n):
        phi += min(grad[k] * lower[k], grad[k] * upper[k])
    return phi * phi if phi > 0.0 else 0.0


@njit(cache=True)
def no_pins(joints, n):
    """The record of pinned joints for :func:`_at` with none pinned: (pinned, u, s, μ)."""
    return (
        np.zeros(joints, np.bool_),
        np.zeros((joints, n)),
        np.zeros((joints, n)),
        np.zeros(joints),
    )


@njit(cache=True)
def _at(mu, problem, work, bound):
    """Every joint's QP at μ from its set (updated): plans x, terminal errors y, S per joint,
    and, with ``bound``, the largest lower bound of its least terminal level so far (``floors``,
    :func:`_floor`); False if a QP fails or is not certified. ``problem`` = (H, Jᵀ, TᵀPT, T, P,
    C, f, c, rows, upper, lower, scale) as :func:`solve_joints` takes them; ``work`` = (sets,
    counts, x, y, S, cache, pins, floors), updated. At μ = 0 the factors of warm sets are
    cached. A joint pinned at an earlier μ (:func:`_pin`, ``pins`` = (pinned, u, s, μ)) keeps
    its plan, with the multipliers moved along s, where they certify it."""
    h0, j0, tpt, t, p, chol, f0, c, rows, upper, lower, scale = problem
    sets, counts, x, y, s_mat, cache, pins, floors = work
    joints, n = f0.shape
    u = np.empty(n)
    rmat = np.zeros((n, n))
    keys, sizes, acts, jts, rs, meta, bands, rows_t = cache[:8]
    for j in range(joints):
        band, con_t = bands[j], rows_t[j]
        if mu == 0.0:
            h = h0[j]
            f = f0[j].copy()
        else:
            h = h0[j] + 2 * mu * tpt[j]
            f = f0[j] + 2 * mu * (t[j].T @ (p[j] @ c[j]))
        if pins[0][j]:
            u[:] = pins[1][j] + (mu - pins[3][j]) * pins[2][j]
            if _certified(h, f, rows[j], band, con_t, upper[j], lower[j], sets[j], n, x[j], u):
                continue  # its plan, terminal error and S (zero) are those of the earlier μ
            pins[0][j] = False
        if mu == 0.0:
            jt = j0[j].copy()
            held = (keys[j], sizes[j], acts[j], jts[j], rs[j], meta[j])
        else:
            jt = inverse_factor(h)
            held = (keys[j], sizes[j], acts[j], jts[j], rs[j], meta[j, :0])
        q = _qp(
            jt,
            rmat,
            f,
            rows[j],
            band,
            con_t,
            upper[j],
            lower[j],
            scale[j],
            sets[j],
            counts[j],
            x[j],
            u,
            held,
        )
        if q < 0 or not _certified(
            h, f, rows[j], band, con_t, upper[j], lower[j], sets[j], q, x[j], u
        ):
            return False
        counts[j] = q
        tj = t[j]
        for a in range(2):
            acc = c[j, a]
            for k in range(n):
                acc += tj[a, k] * x[j, k]
            y[j, a] = acc
        s00 = s01 = s11 = 0.0
        for i in range(q, n):
            t0 = 0.0
            t1 = 0.0
            for k in range(n):
                t0 += tj[0, k] * jt[i, k]
                t1 += tj[1, k] * jt[i, k]
            s00 += t0 * t0
            s01 += t0 * t1
            s11 += t1 * t1
        s_mat[j, 0, 0], s_mat[j, 0, 1], s_mat[j, 1, 0], s_mat[j, 1, 1] = s00, s01, s01, s11
        if bound:
            floor = _floor(
                jt, rmat, q, sets[j], rows[j], band, upper[j], lower[j], tj, c[j], chol[j], y[j]
            )
            floors[j] = max(floors[j], floor)
        if q == n:
            _pin(jt, rmat, tj, p[j], y[j], u, mu, pins, j)
    return True


@njit(cache=True)
def _level(p, y):
    total = 0.0
    for j in range(y.shape[0]):
        for a in range(2):
            for b in range(2):
                total += y[j, a] * p[j, a, b] * y[j, b]
    return total


@njit(cache=True)
def _secular(chol, s_mat, y, alpha, mu, lo, hi, zero_tried):
    """The μ′ at which the terminal level of the current sets is α (module docstring), kept
    inside the bracket (lo, hi); 0 if these sets reach it without the multiplier and μ = 0 is
    not ``zero_tried``; −1 if no μ′ reaches α with these sets."""
    joints = y.shape[0]
    lam = np.empty(2 * joints)
    beta = np.empty(2 * joints)
    for j in range(joints):
        ct = chol[j].T
        g = ct @ s_mat[j] @ chol[j]
        w = ct @ y[j]
        a, b, d = g[0, 0], g[0, 1], g[1, 1]
        root = np.hypot(0.5 * (a - d), b)
        l0, l1 = 0.5 * (a + d) + root, 0.5 * (a + d) - root
        if b != 0.0:
            e0, e1 = l0 - d, b
            norm = np.hypot(e0, e1)
            e0, e1 = e0 / norm, e1 / norm
        elif a >= d:
            e0, e1 = 1.0, 0.0
        else:
            e0, e1 = 0.0, 1.0
        lam[2 * j], lam[2 * j + 1] = max(l0, 0.0), max(l1, 0.0)
        beta[2 * j] = (e0 * w[0] + e1 * w[1]) ** 2
        beta[2 * j + 1] = (-e1 * w[0] + e0 * w[1]) ** 2
    top = lam.max()
    floor = 0.0
    for i in range(lam.size):
        if lam[i] <= 1e-12 * top:
            floor += beta[i]
    if floor >= alpha:
        return -1.0
    at_zero = 0.0
    for i in range(lam.size):
        inv = 1.0 / (1.0 + 2.0 * (0.0 - mu) * lam[i])
        at_zero += beta[i] * inv * inv
    if not zero_tried and at_zero <= alpha:
        return 0.0  # these sets reach Ω_α without the multiplier: try μ = 0 itself
    # Newton on level^(-1/2), from μ, within the model's own bracket
    m_lo, m_hi = max(lo, 0.0), min(hi, MU_MAX)
    m_lo_model, m_hi_model = 0.0, MU_MAX
    x = mu
    for _ in range(100):
        level = 0.0
        slope = 0.0
        for i in range(lam.size):
            inv = 1.0 / (1.0 + 2.0 * (x - mu) * lam[i])
            term = beta[i] * inv * inv
            level += term
            slope -= 4.0 * lam[i] * term * inv
        if abs(level - alpha) <= 1e-14 * alpha:
            break
        if level > alpha:
            m_lo_model = x
        else:
            m_hi_model = x
        step = (level**-0.5 - alpha**-0.5) / (-0.5 * level**-1.5 * slope)
        nxt = x - step
        if not m_lo_model < nxt < m_hi_model:
            nxt = 0.5 * (m_lo_model + m_hi_model)
        x = nxt
    if m_lo < x < m_hi:
        return x
    if m_hi >= MU_MAX:
        return max(10.0 * m_lo, 1.0)
    return 0.5 * (m_lo + m_hi)


@njit(cache=True)
def solve_joints(
    h0,
    j0,
    tpt,
    t,
    f0,
    c,
    p,
    chol,
    rows,
    upper,
    lower,
    scale,
    alpha,
    terminal,
    mu,
    sets,
    counts,
    cache,
):
    """The MPC's optimum with state bounds (module docstring). Per joint j: H (N, N), its
    factor Jᵀ = L⁻¹ (:func:`inverse_factor`), TᵀPT (N, N), T (2, N), f (N), c (2), P and its
    Cholesky factor C (2, 2); constraint rows (M, N) with bounds ``upper``, ``lower`` (M) and
    row norms ``scale``; the active sets ``sets`` (7, 2M) of ``counts`` constraints, the warm
    start, updated in place. ``mu`` is the first guess of μ; ``cache`` holds factors of warm
    sets at μ = 0 (:func:`new_cache`). Returns (outcome, plans (7, N), μ); with RELAXED the
    plans and the sets are those of the μ = 0 solve."""
    joints, n = f0.shape
    sizes, acts, bands, grams = cache[1], cache[2], cache[6], cache[8]
    for j in range(joints):
        runs = (sizes[j], acts[j], grams[j])
        counts[j] = _tail_start(
            j0[j], f0[j], rows[j], bands[j], upper[j], lower[j], scale[j], sets[j], counts[j], runs
        )
    x = np.zeros((joints, n))
    y = np.zeros((joints, 2))
    s_mat = np.zeros((joints, 2, 2))
    if not terminal:
        mu = 0.0
    lo, hi = 0.0, np.inf
    zero_tried = False
    free = (x.copy(), sets.copy(), counts.copy())  # the μ = 0 solve: dual mode's optimum
    problem = (h0, j0, tpt, t, p, chol, f0, c, rows, upper, lower, scale)
    floors = np.zeros(joints)
    work = (sets, counts, x, y, s_mat, cache, no_pins(joints, n), floors)
    for _ in range(_OUTER):
        if not _at(mu, problem, work, terminal):
            return FAILED, x, mu
        level = _level(p, y)
        if not terminal or (mu == 0.0 and level <= alpha):
            return CONVERGED, x, 0.0
        if mu == 0.0 and not zero_tried:
            free[0][:], free[1][:], free[2][:] = x, sets, counts
            zero_tried = True
        if mu > 0.0 and abs(level - alpha) <= 1e-10 * alpha:
            return CONVERGED, x, mu
        if level > alpha:
            lo = max(lo, mu)
        else:
            hi = min(hi, mu)
        if lo >= MU_MAX or floors.sum() > alpha * (1 + 1e-10):
            if zero_tried:
                sets[:], counts[:] = free[1], free[2]
                return RELAXED, free[0], 0.0
            return UNREACHABLE, x, mu
        nxt = _secular(chol, s_mat, y, alpha, mu, lo, hi, zero_tried)
        if nxt < 0:
            nxt = MU_MAX if hi == np.inf else 0.5 * (lo + hi)  # these sets never reach α
        if hi == np.inf and nxt > MU_MAX:
            nxt = MU_MAX
        mu = nxt
    return FAILED, x, mu


@njit(cache=True)
def problem_data(u, margin, data):
    """The vectors (f, c, upper, lower) of :func:`solve_joints` from u = [z₀, z_d, (D), 1] per
    joint (:func:`~marsecli.control.kernels.pack`) and the maps in ``data`` (as
    :func:`state_bounded` takes it) of :class:`~marsecli.control.mpc.TubeMpc`: f = F u and
    c = C u (F and C stored u-major, (7, width, rows), so that the inner loop runs over their
    rows, each sum still in the order of u), and the bounds of the rows: the input box, then the
    state box, whose bounds depend on u through z₀ alone (``bz_lin`` (7, 4N, 3): each bound's
    coefficients of (z₀, 1), upper rows then lower), less the cautious ``margin``."""
    f_map, c_map, bz_lin, v_lo, v_hi = data[8:]
    joints, width, n = f_map.shape
    f = np.zeros((joints, n))
    c = np.zeros((joints, 2))
    upper = np.empty((joints, 3 * n))
    lower = np.empty((joints, 3 * n))
    for j in range(joints):
        for i in range(width):
            uj = u[j, i]
            for k in range(n):
                f[j, k] += f_map[j, i, k] * uj
            c[j, 0] += c_map[j, i, 0] * uj
            c[j, 1] += c_map[j, i, 1] * uj
        for k in range(n):
            upper[j, k], lower[j, k] = v_hi[j, k], v_lo[j, k]
        z0, z1 = u[j, 0], u[j, 1]
        for r in range(2 * n):
            upper[j, n + r] = box_bound(bz_lin[j, r], z0, z1) - margin[j, r]
            lower[j, n + r] = -(box_bound(bz_lin[j, 2 * n + r], z0, z1) - margin[j, 2 * n + r])
    return f, c, upper, lower


def new_cache(j0: np.ndarray, rows: np.ndarray, scale: np.ndarray, slots: int = 32) -> tuple:
    """The cache of factored sets at μ = 0 for :func:`solve_joints`, from every joint's Jᵀ at
    μ = 0, constraint rows and row norms: the rows' bands and transpose (:func:`_bands`), the
    factors of the 2N tail runs of velocity bounds (:func:`_fill_runs`, kept for good) with
    the maps from their residuals to their multipliers, and a ring of ``slots`` warm sets after
    them."""
    joints, n = j0.shape[:2]
    total = 2 * n + slots
    cache = (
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
    _fill_runs(j0, rows, scale, cache)
    return cache


@njit(cache=True)
def _run(n, side, k0, act):
    """Tail run (``side`` 0: upper bounds, 1: lower) of the velocity bounds of steps k0 + 1…N
    into act, the last step's first: its size. Rows are the N inputs, then two a step (z̄'s
    position, velocity)."""
    for k in range(n - 1, k0 - 1, -1):
        act[n - 1 - k] = 2 * (n + 2 * k + 1) + side
    return n - k0


@njit(cache=True)
def _fill_runs(j0, rows, scale, cache):
    """Each joint's bands (:func:`_bands`) and the factors of its tail runs (:func:`_run`) into
    the cache's first 2N slots (side s, first step k0 at slot sN + k0; the ring follows), and
    each run's map (N_AᵀH⁻¹N_A)⁻¹ = R⁻¹R⁻ᵀ from the residuals b_A − N_Aᵀx to the multipliers of
    its equality-constrained plan from x (:func:`_tail_start`)."""
    keys, sizes, acts, jts, rs, meta, bands, rows_t, grams = cache
    joints, n = j0.shape[:2]
    act = np.empty(n, np.int64)
    for j in range(joints):
        _bands(rows[j], bands[j], rows_t[j])
        for side in range(2):
            for k0 in range(n):
                q = _run(n, side, k0, act)
                jt, rmat = j0[j].copy(), np.zeros((n, n))
                _warm(
                    jt,
                    rmat,
                    rows[j],
                    bands[j],
                    scale[j],
                    act,
                    q,
                    keys[j],
                    sizes[j],
                    acts[j],
                    jts[j],
                    rs[j],
                    meta[j],
                )
                inv = np.linalg.inv(rmat[:q, :q])
                grams[j, side * n + k0, :q, :q] = inv @ inv.T
        meta[j, 2] = meta[j, 1] = 2 * n


@njit(cache=True)
def _free_plan(j0, f):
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
def _tail_start(j0, f, rows, band, upper, lower, scale, act, q, runs):
    """The start set of a joint whose start set ``act[:q]`` holds no state bound: the tail run
    of velocity bounds (:func:`_run`) its unconstrained plan x₀ = −H⁻¹f breaks at the horizon's
    end, from its first broken step on, shortened to the longest run whose multipliers
    (N_AᵀH⁻¹N_A)⁻¹(b_A − N_Aᵀx₀) are all nonnegative (the run from the first broken step, else
    bisection on the run's first step; ``runs`` = (sizes, acts, those maps) from the cache);
    ``act[:q]`` as it is when x₀ keeps the last step's velocity bounds or a state bound is
    already in the set. Returns the start set's size. Only a start: the active-set method then
    drops and adds what it must."""
    n = j0.shape[0]
    for a in range(q):
        if act[a] // 2 >= n:
            return q
    x0 = _free_plan(j0, f)
    last = 3 * n - 1  # the last step's velocity row
    value = _row_dot(rows, band, last, x0)
    if _violation(value, upper, lower, scale, 2 * last) < 0.0:
        side = 0
    elif _violation(value, upper, lower, scale, 2 * last + 1) < 0.0:
        side = 1
    else:
        return q
    sizes, acts, grams = runs
    whole = acts[side * n]  # the run of every step on that side, the last step's first
    residual = np.empty(n)  # b − nᵀx₀ of each of its bounds, in its order
    first = n - 1
    for a in range(n):
        c = whole[a]
        residual[a] = _rhs(upper, lower, c) - _sign(c) * _row_dot(rows, band, c // 2, x0)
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


@njit(cache=True)
def state_bounded(vectors, terminal_first, relax, least, alpha, data, sets, counts, cache, state):
    """The problem with every bound (:func:`solve_joints`) for the vectors of
    :func:`problem_data`, warm-started from ``sets``:
    (found, with the terminal constraint, plans (7, N), μ). With the terminal constraint first
    if ``terminal_first``; if no plan reaches Ω_α (or the solve fails where the least terminal
    level ``least`` is beyond α), without it in dual mode (``relax``). ``data`` holds the
    problem's matrices (H, Jᵀ, TᵀPT, T, P, C, rows, row norms, and the maps of
    :func:`problem_data`); ``state`` = [μ of the last solve, a state bound was active in it],
    updated."""
    h0, j0, tpt, t, p, chol, rows, scale = data[:8]
    f, c, upper, lower = vectors
    n = f.shape[1]
    v = np.zeros_like(f)
    for attempt in range(0 if terminal_first else 1, 2):
        terminal = attempt == 0
        if not terminal and not relax:
            break
        outcome, v, mu = solve_joints(
            h0,
            j0,
            tpt,
            t,
            f,
            c,
            p,
            chol,
            rows,
            upper,
            lower,
            scale,
            alpha,
            terminal,
            state[0],
            sets,
            counts,
            cache,
        )
        if outcome == RELAXED and relax:
            outcome, terminal = CONVERGED, False
        if outcome == CONVERGED:
            if mu > 0:
                state[0] = mu
            state[1] = 1.0 if shift_sets(sets, counts, n) else 0.0
            return True, terminal, v, mu
        sets[:] = 0
        counts[:] = 0
        if outcome == FAILED and least <= alpha:
            break  # Ω_α is within reach: a failed solve is not a reason for dual mode
    state[1] = 0.0
    return False, terminal_first, v, 0.0
