"""Compiled arithmetic of the supervisor (by Numba, ``cache=True``): the per-joint loops that
NumPy would spend a call per operation on for seven numbers. Each does, element by element and
in the same order, what the NumPy expression in its docstring does, so the results are the same
to the bit; :func:`maximum` and :func:`minimum` keep NumPy's rules (NaN propagates, a tie gives
the second argument)."""

import numpy as np
from numba import njit

__all__ = [
    "EXTERNAL",
    "MISMATCH",
    "POSITION",
    "STALE",
    "TRACKING",
    "VELOCITY",
    "barrier_bounds",
    "fault_flags",
    "lagged",
    "maximum",
    "minimum",
    "predict",
    "reading_counts",
    "residual",
    "shaped",
    "slew_box",
    "track_reference",
    "trusted_estimate",
    "within",
]


@njit(cache=True)
def maximum(a, b):
    """``np.maximum(a, b)`` of two floats."""
    return a if (a > b or a != a) else b


@njit(cache=True)
def minimum(a, b):
    """``np.minimum(a, b)`` of two floats."""
    return a if (a < b or a != a) else b


@njit(cache=True)
def track_reference(ref_q, ref_dq, lo, hi, vmax, accel, dt, q, v):
    """The causal tracker of :func:`marsecli.safety.reference.safe_reference` into ``q`` (n, 7),
    whose first row is set, from the velocity ``v`` (7,) (changed in place)."""
    for k in range(1, q.shape[0]):
        for j in range(q.shape[1]):
            error = ref_q[k, j] - q[k - 1, j]
            catch = np.sqrt(2.0 * accel * abs(error))
            rate = ref_dq[k, j]
            wanted = minimum(maximum(error / dt, rate - catch), rate + catch)
            vj = minimum(maximum(wanted, v[j] - accel * dt), v[j] + accel * dt)
            vj = minimum(maximum(vj, -vmax[j]), vmax[j])
            below = np.sqrt(2.0 * accel * maximum(q[k - 1, j] - lo[j], 0.0))
            above = np.sqrt(2.0 * accel * maximum(hi[j] - q[k - 1, j], 0.0))
            vj = minimum(maximum(vj, -below), above)
            q[k, j] = minimum(maximum(q[k - 1, j] + vj * dt, lo[j]), hi[j])
            v[j] = (q[k, j] - q[k - 1, j]) / dt


#: The rows of :func:`fault_flags`' flags, in the order the stop logs their causes.
POSITION, VELOCITY, TRACKING, STALE, EXTERNAL, MISMATCH = range(6)


@njit(cache=True)
def fault_flags(
    q, dq, q_d, fast, slow, frozen, stop_lo, stop_hi, vmax, track, external, mismatch, flags
):
    """Into ``flags`` (6, 7) which joints are beyond their stop margin, their safe velocity or
    the tracking bound, frozen, or have a fast or slow residual beyond its threshold (the rows
    :data:`POSITION` … :data:`MISMATCH`, the per-joint checks of
    :meth:`marsecli.safety.modes.ModeMachine.faults`); whether any is."""
    found = False
    for j in range(q.size):
        flags[POSITION, j] = q[j] < stop_lo[j] or q[j] > stop_hi[j]
        flags[VELOCITY, j] = abs(dq[j]) > vmax[j]
        flags[TRACKING, j] = abs(q[j] - q_d[j]) > track
        flags[STALE, j] = frozen[j]
        flags[EXTERNAL, j] = abs(fast[j]) > external[j]
        flags[MISMATCH, j] = abs(slow[j]) > mismatch[j]
        for row in range(6):
            found |= flags[row, j]
    return found


@njit(cache=True)
def barrier_bounds(nu, mass, q, dq, reach, stop_lo, stop_hi, vbar, rate, lo, hi, kept):
    """The barrier's bounds on the acceleration into ``lo`` and ``hi`` and ``nu`` within them
    into ``kept`` (each (7,)), as :meth:`marsecli.safety.barrier.Barrier.limit` states them;
    whether any joint was cut."""
    cut = False
    for j in range(nu.size):
        a = reach[j] / mass[j, j]
        up = np.sqrt(2.0 * a * maximum(stop_hi[j] - q[j], 0.0))
        down = np.sqrt(2.0 * a * maximum(q[j] - stop_lo[j], 0.0))
        lo[j] = -rate * (minimum(vbar[j], down) + dq[j])
        hi[j] = rate * (minimum(vbar[j], up) - dq[j])
        kept[j] = minimum(maximum(nu[j], lo[j]), hi[j])
        cut |= kept[j] != nu[j]
    return cut


@njit(cache=True)
def reading_counts(q, dq, fresh, compare, q_d, running, travel, stale, counts, since, last, flags):
    """The counts of a reading (:meth:`marsecli.safety.estimation.StateEstimator.estimate`) in
    place: ``counts`` rows same (periods of an unchanged reading) and replaced, ``since`` (the
    reference when each reading last changed), ``last`` (a fresh reading, compared with it when
    ``compare``) and ``flags`` (3, 7) rows stuck (kept between periods), finite and frozen."""
    for j in range(q.size):
        if compare:
            if q[j] != last[j]:
                counts[0, j] = 0
                since[j] = q_d[j]
            else:
                counts[0, j] += 1
        if fresh:
            last[j] = q[j]
        moving = running and abs(q_d[j] - since[j]) > travel
        flags[0, j] = counts[0, j] >= stale and (flags[0, j] or moving)
        flags[1, j] = np.isfinite(q[j]) and np.isfinite(dq[j])
        flags[2, j] = flags[0, j] or counts[1, j] > stale


@njit(cache=True)
def trusted_estimate(q, dq, fresh, finite, frozen, vlimit, dt, anchor, age, replaced, pred, out):
    """The rest of :meth:`~marsecli.safety.estimation.StateEstimator.estimate` after the first
    reading: the implausible readings (a jump from the ``anchor``, the last trusted reading
    ``age`` periods old, or a velocity beyond three times ``vlimit``), the ``replaced`` count,
    ``anchor`` and ``age`` updated in place; into ``out`` (5, 7) rows the estimate (q, q̇), the
    reading as logged (NaN where not finite), and (1 or 0) which readings are implausible and
    which are trusted; ``pred`` (2, 7) the prediction."""
    for j in range(q.size):
        limit = 3.0 * vlimit[j]
        jump = abs(q[j] - anchor[j]) > limit * dt * (age[j] + 1)
        wild = fresh and finite[j] and (jump or abs(dq[j]) > limit)
        trusted = finite[j] and not wild and not frozen[j] and fresh
        replaced[j] = replaced[j] + 1 if wild else 0
        out[2, j] = q[j] if finite[j] else np.nan
        out[3, j], out[4, j] = wild, trusted
        if trusted:
            anchor[j], age[j] = q[j], 0
            out[0, j], out[1, j] = q[j], dq[j]
        else:
            age[j] += 1
            out[0, j], out[1, j] = pred[0, j], pred[1, j]


@njit(cache=True)
def lagged(tau, motor, half, decay, delivered):
    """The drives' torque through the lag (:meth:`~marsecli.safety.estimation.StateEstimator.
    advance`): into ``delivered`` τ + (m − τ)·``half``, over the period just commanded, and
    ``motor`` m advanced to τ + (m − τ)·``decay`` in place."""
    for j in range(tau.size):
        delivered[j] = tau[j] + (motor[j] - tau[j]) * half
        motor[j] = tau[j] + (motor[j] - tau[j]) * decay


@njit(cache=True)
def predict(q, dq, acc, brakes, dt, dt2, out):
    """Into ``out`` (2, 7) the next reading, q + q̇ Δt + ½ q̈ Δt² (``dt2`` = Δt²) and q̇ + q̈ Δt,
    a joint whose brake is engaged staying where it is, at rest."""
    for j in range(q.size):
        if brakes[j]:
            out[0, j], out[1, j] = q[j], 0.0
        else:
            out[0, j] = q[j] + dq[j] * dt + 0.5 * acc[j] * dt2
            out[1, j] = dq[j] + acc[j] * dt


@njit(cache=True)
def within(x, lo, hi):
    """``np.minimum(np.maximum(x, lo), hi)`` of (7,) arrays, a new array."""
    out = np.empty(x.size)
    for j in range(x.size):
        out[j] = minimum(maximum(x[j], lo[j]), hi[j])
    return out


@njit(cache=True)
def shaped(tau, tmin, tmax, lo, hi, last, out):
    """The command ``tau`` within the torque limits and then within the step's box (``lo``,
    ``hi``): into ``out`` (5, 7) rows the limited and the reached torque, (1 or 0) where each
    changed it, and the limited torque less the ``last`` command."""
    for j in range(tau.size):
        limited = minimum(maximum(tau[j], tmin[j]), tmax[j])
        reached = minimum(maximum(limited, lo[j]), hi[j])
        out[0, j], out[1, j] = limited, reached
        out[2, j], out[3, j] = limited != tau[j], reached != limited
        out[4, j] = limited - last[j]


@njit(cache=True)
def slew_box(last, slew, tmin, tmax, box):
    """Into ``box`` (2, 7) the step's torque box, ``np.maximum(tmin, last − slew)`` and
    ``np.minimum(tmax, last + slew)``: what the drives reach from the ``last`` command."""
    for j in range(last.size):
        box[0, j] = maximum(tmin[j], last[j] - slew[j])
        box[1, j] = minimum(tmax[j], last[j] + slew[j])


#: The rows of :func:`residual`'s workspace.
P0, INTEGRAL, R, BETA, SLOW, FAST = range(6)


@njit(cache=True)
def residual(work, p, ct_dq, gravity, delivered, trusted, periods, gain, dt, smooth, arming):
    """The momentum observer's period (:meth:`marsecli.safety.observer.MomentumObserver.
    update`) in ``work`` (6, 7), rows :data:`P0` … :data:`FAST`, from the momentum ``p`` = M₀q̇,
    ``ct_dq`` = C₀ᵀq̇ and g₀ (β = g₀ − C₀ᵀq̇) and the torque ``delivered``: started at
    ``periods`` < 0, advanced while ``trusted``, else re-anchored; the trusted ``periods`` seen
    after it (returned), the slow part set at ``arming`` and averaged by ``smooth`` after."""
    started = periods < 0
    counted = trusted and not started
    periods = 0 if started else periods + counted
    for j in range(p.size):
        if started:
            work[P0, j], work[INTEGRAL, j], work[R, j] = p[j], 0.0, 0.0
        elif trusted:
            work[INTEGRAL, j] = work[INTEGRAL, j] + (delivered[j] - work[BETA, j] + work[R, j]) * dt
            work[R, j] = gain * (p[j] - work[P0, j] - work[INTEGRAL, j])
        else:
            work[INTEGRAL, j] = p[j] - work[P0, j] - work[R, j] / gain
        work[BETA, j] = gravity[j] - ct_dq[j]
        if counted and periods == arming:
            work[SLOW, j] = work[R, j]
        elif counted and periods > arming:
            work[SLOW, j] = work[SLOW, j] + (work[R, j] - work[SLOW, j]) * smooth
        work[FAST, j] = work[R, j] - work[SLOW, j]
    return periods
