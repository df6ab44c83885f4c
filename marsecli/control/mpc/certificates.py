"""What the active-set method certifies of a joint's plan, compiled by Numba.

A plan is returned only when certified (:func:`kkt_certified`): every constraint met and the
multipliers nonnegative to the KKT tolerance, stationarity ``H_μv + f_μ = N_A u`` to it.

A joint whose N active constraints fix its plan is pinned when the gradient g = 2TᵀPy of its
terminal level lies in the cone of their normals (N_A s = g, s ≥ 0; :func:`pin_joint`): its
multipliers at any larger μ are u + (μ′ − μ)s, so its plan stays optimal and is only certified
again, not solved.

Ω_α is out of reach once a lower bound of the least terminal level over the feasible plans
exceeds α (:func:`level_floor`). Per joint, with w = Cᵀy its terminal error in the level's
metric (P = CCᵀ) and e = Cw/‖w‖, every feasible plan's level is at least φ² for
φ = min eᵀ(Tv + c) ≥ 0 over the feasible plans (Cauchy–Schwarz); φ, a linear program, is bounded
below by its Lagrangian with the multipliers of the current active set on the state rows and the
input box kept (a closed form). The bound holds for any multipliers; it is tight at the plan of
least level, so a vertex near it (the μ = 0 solve, most often) decides.
"""

import numpy as np
from numba import njit

from marsecli.control.mpc.constraints import all_rows, back_substitute, bound_of, normal_sign
from marsecli.control.mpc.tolerances import KKT_TOL

__all__ = ["kkt_certified", "level_floor", "no_pins", "pin_joint"]


@njit(cache=True)
def kkt_certified(h, f, cons, act, q, x, u):
    """KKT to the tolerance on the constraints ``cons``
    (:class:`~marsecli.control.mpc.constraints.JointRows`): every constraint met, u ≥ 0,
    H x + f = N_A u."""
    rows, band, rows_t, upper, lower = cons.rows, cons.band, cons.rows_t, cons.upper, cons.lower
    n, m = x.size, rows.shape[0]
    rx = np.empty(m)
    all_rows(rows_t, x, rx)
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
        i, sign = act[a] // 2, normal_sign(act[a])
        for k in range(band[i, 0], band[i, 1]):
            grad[k] -= u[a] * (sign * rows[i, k])
    for k in range(n):
        if abs(grad[k]) > KKT_TOL * size:
            return False
    return True


@njit(cache=True)
def pin_joint(jt, rmat, tj, pj, yj, u, mu, pins, j):
    """Pin joint j if its set fixes its plan (N constraints) and stays optimal for every larger μ:
    H_μx + f_μ = Hx + f + μg with g = 2TᵀPy, so the multipliers are u + (μ′ − μ)s with N_A s = g,
    s = R⁻¹Jᵀg; s ≥ 0 keeps them nonnegative (then x also minimises the terminal level)."""
    n = jt.shape[0]
    g = 2.0 * (tj.T @ (pj @ yj))
    d = jt @ g
    slope = pins[2][j]
    back_substitute(rmat, n, d, slope)
    pins[0][j] = slope.min() >= 0.0
    pins[1][j] = u[:n]
    pins[3][j] = mu


@njit(cache=True)
def level_floor(jt, rmat, q, act, cons, tj, cj, cholj, yj):
    """A lower bound of the least terminal level of one joint over its feasible plans (module
    docstring), from its plan's terminal error y and active set act[:q] with factors J, R (any
    μ: the feasible set does not depend on it), on its constraints ``cons``
    (:class:`~marsecli.control.mpc.constraints.JointRows`)."""
    rows, band, upper, lower = cons.rows, cons.band, cons.upper, cons.lower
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
    back_substitute(
        rmat, q, d, s
    )  # N_A s = grad when q = N; its projection on the active normals else
    for a in range(q):
        i = act[a] // 2
        if i < n or s[a] <= 0.0:
            continue  # the input box is kept whole below
        sign = normal_sign(act[a])
        for k in range(band[i, 0], band[i, 1]):
            grad[k] -= s[a] * sign * rows[i, k]
        phi += s[a] * bound_of(upper, lower, act[a])
    for k in range(n):
        phi += min(grad[k] * lower[k], grad[k] * upper[k])
    return phi * phi if phi > 0.0 else 0.0


@njit(cache=True)
def no_pins(joints, n):
    """The record of pinned joints for
    :func:`~marsecli.control.mpc.state_bounded.solve_at_mu` with none pinned: (pinned, u, s, μ)."""
    return (
        np.zeros(joints, np.bool_),
        np.zeros((joints, n)),
        np.zeros((joints, n)),
        np.zeros(joints),
    )
