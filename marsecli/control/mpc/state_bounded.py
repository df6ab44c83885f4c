"""The MPC with its state bounds (3.76): the joints' active-set solves coupled by the terminal
multiplier μ, found by the secular equation of their active sets, compiled by Numba.

The joints are coupled by μ only. For fixed active sets the terminal errors follow
``y(μ′) = (I + 2(μ′ − μ)SP)⁻¹ y(μ)`` with ``S = TJ₂J₂ᵀTᵀ`` (J₂ the null-space columns of J), so μ
solves a scalar secular equation (:func:`secular_mu`); the QPs are solved again at that μ from
their sets (:func:`solve_at_mu`), until the sets no longer change and the terminal level is α (or
μ = 0 and the level is below it), the root kept inside a bracket of μ where the level is known to
be above and below α.

Ω_α is out of reach once the lower bound of the least terminal level
(:func:`~marsecli.control.mpc.certificates.level_floor`) exceeds α, or the level at μ = MU_MAX
does; the μ = 0 solve met on the way (the terminal constraint inactive) is then dual mode's
optimum. The result is certified before it is returned: each joint's plan by
:func:`~marsecli.control.mpc.certificates.kkt_certified`, the terminal level ≤ α(1 + 1e-9) and
equal to α when μ > 0.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from marsecli.control.mpc.active_set import goldfarb_idnani
from marsecli.control.mpc.certificates import kkt_certified, level_floor, no_pins, pin_joint
from marsecli.control.mpc.constraints import JointRows, inverse_factor
from marsecli.control.mpc.packing import box_bound
from marsecli.control.mpc.start import shift_sets, tail_start
from marsecli.control.mpc.tolerances import MU_MAX

__all__ = [
    "CONVERGED",
    "FAILED",
    "RELAXED",
    "UNREACHABLE",
    "BoundedData",
    "Vectors",
    "WarmSets",
    "problem_data",
    "solve_joints",
    "state_bounded",
]

#: Outcomes of :func:`solve_joints` (RELAXED: Ω_α is out of reach, and the plan is the optimum
#: without the terminal constraint, the μ = 0 solve met on the way).
CONVERGED, UNREACHABLE, FAILED, RELAXED = 0, 1, 2, 3
_MU_STEPS = 60  # μ iterations


class BoundedData(NamedTuple):
    """The state-bounded problem's matrices, per joint j (7 joints, N inputs, M = 3N rows), as
    :class:`~marsecli.control.mpc.TubeMpc` sets them up once."""

    h: np.ndarray  #: (7, N, N) the Hessian H in the inputs v
    j0: np.ndarray  #: (7, N, N) its factor Jᵀ = L⁻¹ (:func:`~.constraints.inverse_factor`)
    tpt: np.ndarray  #: (7, N, N) TᵀPT
    t: np.ndarray  #: (7, 2, N) the terminal error's map ē_N = Tv + c
    p: np.ndarray  #: (7, 2, 2) the terminal penalty blocks
    chol: np.ndarray  #: (7, 2, 2) their Cholesky factors C, P = CCᵀ
    rows: np.ndarray  #: (7, M, N) the constraint rows: the inputs, then z̄₁…z̄_N
    scale: np.ndarray  #: (7, M) the rows' norms
    f_map: np.ndarray  #: (7, width, N) f = F u, stored u-major
    c_map: np.ndarray  #: (7, width, 2) c = C u, stored u-major
    bz_lin: np.ndarray  #: (7, 4N, 3) each state bound's coefficients of (z₀, 1), upper then lower
    v_lo: np.ndarray  #: (7, N) the input box
    v_hi: np.ndarray  #: (7, N)


class Vectors(NamedTuple):
    """One solve's vectors (:func:`problem_data`), per joint."""

    f: np.ndarray  #: (7, N) the linear term
    c: np.ndarray  #: (7, 2) the terminal error of v = 0
    upper: np.ndarray  #: (7, M) the rows' upper bounds
    lower: np.ndarray  #: (7, M) and lower bounds


class WarmSets(NamedTuple):
    """What the state-bounded solve keeps from one solve to the next, updated in place."""

    sets: np.ndarray  #: (7, 2M) each joint's active set, the warm start
    counts: np.ndarray  #: (7,) its size
    cache: tuple  #: factors of warm sets at μ = 0 (:class:`~marsecli.control.mpc.start.SetCache`)
    state: np.ndarray  #: [μ of the last plan, a state bound was active in it, a plan was made]


@njit(cache=True)
def solve_at_mu(mu, data, vectors, work, bound):
    """Every joint's QP at μ from its set (updated): plans x, terminal errors y, S per joint,
    and, with ``bound``, the largest lower bound of its least terminal level so far (``floors``,
    :func:`~marsecli.control.mpc.certificates.level_floor`); False if a QP fails or is not
    certified. ``data`` (:class:`BoundedData`) and ``vectors`` (:class:`Vectors`) as
    :func:`solve_joints` takes them; ``work`` = (sets, counts, x, y, S, cache, pins, floors),
    updated. At μ = 0 the factors of warm sets are cached. A joint pinned at an earlier μ
    (:func:`~marsecli.control.mpc.certificates.pin_joint`, ``pins`` = (pinned, u, s, μ)) keeps
    its plan, with the multipliers moved along s, where they certify it."""
    h0, j0, tpt, t, p, chol, rows = data.h, data.j0, data.tpt, data.t, data.p, data.chol, data.rows
    f0, c, upper, lower = vectors
    scale = data.scale
    sets, counts, x, y, s_mat, cache, pins, floors = work
    joints, n = f0.shape
    u = np.empty(n)
    rmat = np.zeros((n, n))
    keys, sizes, acts, jts, rs, meta = (
        cache.keys,
        cache.sizes,
        cache.acts,
        cache.jts,
        cache.rs,
        cache.meta,
    )
    bands, rows_t = cache.bands, cache.rows_t
    for j in range(joints):
        cons = JointRows(rows[j], bands[j], rows_t[j], upper[j], lower[j], scale[j])
        if mu == 0.0:
            h = h0[j]
            f = f0[j].copy()
        else:
            h = h0[j] + 2 * mu * tpt[j]
            f = f0[j] + 2 * mu * (t[j].T @ (p[j] @ c[j]))
        if pins[0][j]:
            u[:] = pins[1][j] + (mu - pins[3][j]) * pins[2][j]
            if kkt_certified(h, f, cons, sets[j], n, x[j], u):
                continue  # its plan, terminal error and S (zero) are those of the earlier μ
            pins[0][j] = False
        if mu == 0.0:
            jt = j0[j].copy()
            held = (keys[j], sizes[j], acts[j], jts[j], rs[j], meta[j])
        else:
            jt = inverse_factor(h)
            held = (keys[j], sizes[j], acts[j], jts[j], rs[j], meta[j, :0])
        q = goldfarb_idnani(jt, rmat, f, cons, sets[j], counts[j], x[j], u, held)
        if q < 0 or not kkt_certified(h, f, cons, sets[j], q, x[j], u):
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
            floor = level_floor(jt, rmat, q, sets[j], cons, tj, c[j], chol[j], y[j])
            floors[j] = max(floors[j], floor)
        if q == n:
            pin_joint(jt, rmat, tj, p[j], y[j], u, mu, pins, j)
    return True


@njit(cache=True)
def terminal_level(p, y):
    """Σⱼ yⱼᵀPⱼyⱼ, the terminal level of the terminal errors y (7, 2)."""
    total = 0.0
    for j in range(y.shape[0]):
        for a in range(2):
            for b in range(2):
                total += y[j, a] * p[j, a, b] * y[j, b]
    return total


@njit(cache=True)
def secular_mu(chol, s_mat, y, alpha, mu, lo, hi, zero_tried):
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
def solve_joints(data, vectors, alpha, terminal, mu, sets, counts, cache):
    """The MPC's optimum with state bounds (module docstring), for the problem's matrices
    ``data`` (:class:`BoundedData`) and this solve's ``vectors`` (:class:`Vectors`); the active
    sets ``sets`` (7, 2M) of ``counts`` constraints, the warm
    start, updated in place. ``mu`` is the first guess of μ; ``cache`` holds factors of warm
    sets at μ = 0 (:func:`~marsecli.control.mpc.start.new_cache`). Returns (outcome, plans
    (7, N), μ); with RELAXED the plans and the sets are those of the μ = 0 solve."""
    j0, p, chol, rows, scale = data.j0, data.p, data.chol, data.rows, data.scale
    f0, upper, lower = vectors.f, vectors.upper, vectors.lower
    joints, n = f0.shape
    sizes, acts, bands, rows_t, grams = (
        cache.sizes,
        cache.acts,
        cache.bands,
        cache.rows_t,
        cache.grams,
    )
    for j in range(joints):
        runs = (sizes[j], acts[j], grams[j])
        cons = JointRows(rows[j], bands[j], rows_t[j], upper[j], lower[j], scale[j])
        counts[j] = tail_start(j0[j], f0[j], cons, sets[j], counts[j], runs)
    x = np.zeros((joints, n))
    y = np.zeros((joints, 2))
    s_mat = np.zeros((joints, 2, 2))
    if not terminal:
        mu = 0.0
    lo, hi = 0.0, np.inf
    zero_tried = False
    free = (x.copy(), sets.copy(), counts.copy())  # the μ = 0 solve: dual mode's optimum
    floors = np.zeros(joints)
    work = (sets, counts, x, y, s_mat, cache, no_pins(joints, n), floors)
    for _ in range(_MU_STEPS):
        if not solve_at_mu(mu, data, vectors, work, terminal):
            return FAILED, x, mu
        level = terminal_level(p, y)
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
        nxt = secular_mu(chol, s_mat, y, alpha, mu, lo, hi, zero_tried)
        if nxt < 0:
            nxt = MU_MAX if hi == np.inf else 0.5 * (lo + hi)  # these sets never reach α
        if hi == np.inf and nxt > MU_MAX:
            nxt = MU_MAX
        mu = nxt
    return FAILED, x, mu


@njit(cache=True)
def problem_data(u, margin, data):
    """The :class:`Vectors` of :func:`solve_joints` from u = [z₀, z_d, (D), 1] per joint
    (:func:`~marsecli.control.mpc.packing.pack`) and the maps in ``data`` (:class:`BoundedData`)
    of :class:`~marsecli.control.mpc.TubeMpc`: f = F u and c = C u (F and C stored u-major, (7,
    width, rows), so that the inner loop runs over their rows, each sum still in the order of u),
    and the bounds of the rows: the input box, then the state box, whose bounds depend on u through
    z₀ alone (``bz_lin`` (7, 4N, 3): each bound's coefficients of (z₀, 1), upper rows then lower),
    less the cautious ``margin``."""
    f_map, c_map, bz_lin, v_lo, v_hi = data.f_map, data.c_map, data.bz_lin, data.v_lo, data.v_hi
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
    return Vectors(f, c, upper, lower)


@njit(cache=True)
def state_bounded(vectors, terminal_first, relax, least, alpha, data, warm):
    """The problem with every bound (:func:`solve_joints`) for the vectors of
    :func:`problem_data`, warm-started from ``warm`` (:class:`WarmSets`):
    (found, with the terminal constraint, plans (7, N), μ). With the terminal constraint first
    if ``terminal_first``; if no plan reaches Ω_α (or the solve fails where the least terminal
    level ``least`` is beyond α), without it in dual mode (``relax``). ``data`` holds the
    problem's matrices (:class:`BoundedData`); ``warm.state`` = [μ of the last solve, a state
    bound was active in it, …], updated."""
    sets, counts, cache, state = warm
    f = vectors.f
    n = f.shape[1]
    v = np.zeros_like(f)
    for attempt in range(0 if terminal_first else 1, 2):
        terminal = attempt == 0
        if not terminal and not relax:
            break
        outcome, v, mu = solve_joints(data, vectors, alpha, terminal, state[0], sets, counts, cache)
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
