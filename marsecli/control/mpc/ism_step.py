"""The nominal MPC + ISM step's torque on the MPC's first input, compiled by Numba."""

import numpy as np
from numba import njit

from marsecli.control.sliding import ism, ism_delivered

__all__ = ["IsmLaw", "IsmStep", "ism_command", "share_torque"]


#: What :func:`ism_command` keeps over a trial, in this order: the ISM's ``state``
#: (:func:`~marsecli.control.sliding.ism`, advanced in place), its ``gains`` table, the control
#: period ``dt`` (s), ``implicit`` (the backward-Euler switching term), the drive's ``lag`` (s),
#: the ``horizon`` (s) the implicit term looks ahead and the torque ``limits`` (2, n: rows min,
#: max). A plain tuple, not a NamedTuple: it crosses into compiled code at every step, where
#: Numba unboxes a named tuple some 3 µs slower than a plain one.
IsmLaw = tuple[np.ndarray, np.ndarray, float, bool, float, float, np.ndarray]
#: What :func:`ism_command` is given at a control step, in this order: the nominal ``mass``
#: matrix M (n, n) and ``bias`` h (n,), the measured velocity ``dq`` (n,), the reference's
#: ``rates`` (q̇_d, q̈_d) (T, 2, n), held after its end, the step ``k`` and the ``row`` (5, n)
#: of the step's signals, written. A plain tuple, as :data:`IsmLaw`.
IsmStep = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, np.ndarray]


@njit(cache=True)
def ism_command(v_mpc, step, law, code):
    """The torque of v_mpc, M v_mpc + h (3.58) from the nominal ``mass`` and ``bias`` (of the
    :data:`IsmStep` ``step``; the :data:`IsmLaw` ``law`` holds the rest), plus the
    ISM (:func:`~marsecli.control.sliding.ism` on the velocity error dq − q̇_d, its ``state``
    advanced in place; ``implicit``: the backward-Euler switching term looking ``horizon`` (s)
    ahead through the drive's ``lag``, s) shared within ``limits`` (rows min, max) by
    :func:`share_torque`. The reference's (q̇_d, q̈_d) at step ``k`` are ``rates[k]`` (T, 2, n),
    held at the last sample after its end. The step's signals go into ``row`` (5, n): v_mpc,
    the MPC status ``code``, the applied ν_ISM, ς and ν = v_mpc + ν_ISM."""
    mass, bias, dq, rates, k, row = step
    state, gains, dt, implicit, lag, horizon, limits = law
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
