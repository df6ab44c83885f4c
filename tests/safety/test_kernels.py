"""The supervisor's compiled arithmetic (safety/kernels.py) gives NumPy's results to the bit."""

import numpy as np
import pytest

from marsecli.safety.kernels import (
    FAST,
    SLOW,
    barrier_bounds,
    fault_flags,
    maximum,
    minimum,
    residual,
    slew_box,
    track_reference,
)

EDGES = [(-0.0, 0.0), (0.0, -0.0), (np.nan, 1.0), (1.0, np.nan), (np.nan, np.nan), (2.0, 1.0)]


def _same(a, b) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.tobytes() == b.tobytes()  # signed zeros and NaN too


def test_maximum_and_minimum_keep_numpys_rules_for_nan_and_signed_zeros():
    for a, b in EDGES:
        assert _same(maximum(a, b), np.maximum(np.array([a]), np.array([b]))[0])
        assert _same(minimum(a, b), np.minimum(np.array([a]), np.array([b]))[0])


def test_barrier_bounds_are_numpys_expression():
    rng = np.random.default_rng(3)
    for _ in range(200):
        nu, q, dq = rng.normal(0, 50, 7), rng.normal(0, 1, 7), rng.normal(0, 2, 7)
        mass = np.diag(rng.uniform(0.01, 2, 7)) + 0.01
        reach, vbar = rng.uniform(1, 20, 7), rng.uniform(0.5, 3, 7)
        stop_lo, stop_hi, rate = -np.ones(7), np.ones(7), 200.0
        lo, hi, kept = np.empty(7), np.empty(7), np.empty(7)
        cut = barrier_bounds(nu, mass, q, dq, reach, stop_lo, stop_hi, vbar, rate, lo, hi, kept)
        a = reach / np.diag(mass)
        up = np.sqrt(2.0 * a * np.maximum(stop_hi - q, 0.0))
        down = np.sqrt(2.0 * a * np.maximum(q - stop_lo, 0.0))
        want_lo = -rate * (np.minimum(vbar, down) + dq)
        want_hi = rate * (np.minimum(vbar, up) - dq)
        want = np.minimum(np.maximum(nu, want_lo), want_hi)
        assert _same(lo, want_lo) and _same(hi, want_hi) and _same(kept, want)
        assert cut == bool((want != nu).any())


def test_the_reference_tracker_is_numpys_loop():
    rng = np.random.default_rng(5)
    ref_q = np.cumsum(rng.normal(0, 0.01, (300, 7)), axis=0)
    ref_dq = np.gradient(ref_q, 1e-3, axis=0)
    lo, hi, vmax, accel, dt = -0.2 * np.ones(7), 0.2 * np.ones(7), np.full(7, 1.5), 10.0, 1e-3
    q = np.empty_like(ref_q)
    q[0] = np.minimum(np.maximum(ref_q[0], lo), hi)
    v0 = np.minimum(np.maximum(ref_dq[0], -vmax), vmax)
    want, v = q.copy(), v0.copy()
    for k in range(1, len(q)):
        error = ref_q[k] - want[k - 1]
        catch = np.sqrt(2.0 * accel * np.abs(error))
        wanted = np.minimum(np.maximum(error / dt, ref_dq[k] - catch), ref_dq[k] + catch)
        v = np.minimum(np.maximum(wanted, v - accel * dt), v + accel * dt)
        v = np.minimum(np.maximum(v, -vmax), vmax)
        room = np.maximum(want[k - 1] - lo, 0.0), np.maximum(hi - want[k - 1], 0.0)
        stop = np.sqrt(2.0 * accel * room[0]), np.sqrt(2.0 * accel * room[1])
        v = np.minimum(np.maximum(v, -stop[0]), stop[1])
        want[k] = np.minimum(np.maximum(want[k - 1] + v * dt, lo), hi)
        v = (want[k] - want[k - 1]) / dt
    track_reference(ref_q, ref_dq, lo, hi, vmax, accel, dt, q, v0.copy())
    assert _same(q, want)


def test_the_slew_box_is_numpys_expression():
    rng = np.random.default_rng(7)
    tmin, tmax = -np.full(7, 10.0), np.full(7, 10.0)
    for _ in range(100):
        last, slew = rng.normal(0, 12, 7), rng.uniform(0, 3, 7)
        last[rng.integers(7)] = np.nan
        box = np.empty((2, 7))
        slew_box(last, slew, tmin, tmax, box)
        assert _same(box[0], np.maximum(tmin, last - slew))
        assert _same(box[1], np.minimum(tmax, last + slew))


def test_the_fault_flags_are_numpys_checks():
    rng = np.random.default_rng(11)
    stop_lo, stop_hi, vmax = -np.ones(7), np.ones(7), np.full(7, 2.0)
    external, mismatch, track = np.full(7, 5.0), np.full(7, 4.0), 0.3
    for _ in range(200):
        q, dq, q_d = rng.normal(0, 0.6, 7), rng.normal(0, 1.2, 7), rng.normal(0, 0.3, 7)
        fast, slow = rng.normal(0, 3, 7), rng.normal(0, 2.5, 7)
        frozen = rng.random(7) < 0.1
        q[rng.integers(7)] = np.nan
        flags = np.ones((6, 7), bool)
        found = fault_flags(
            q, dq, q_d, fast, slow, frozen, stop_lo, stop_hi, vmax, track, external, mismatch, flags
        )
        want = np.array(
            [
                (q < stop_lo) | (q > stop_hi),
                np.abs(dq) > vmax,
                np.abs(q - q_d) > track,
                frozen,
                np.abs(fast) > external,
                np.abs(slow) > mismatch,
            ]
        )
        assert (flags == want).all() and found == bool(want.any())


def test_the_residual_is_the_observers_numpy_update():
    """The momentum observer's period, as NumPy wrote it before it was compiled: started,
    advanced while trusted, re-anchored while not, armed and averaged."""
    rng = np.random.default_rng(13)
    gain, dt, smooth, arming = 50.0, 1e-3, 1e-3, 5
    work, periods = np.zeros((6, 7)), -1
    p0 = integral = r = beta = slow = None
    count = 0
    for k in range(40):
        p, ct_dq, gravity, delivered = (rng.normal(0, 1, 7) for _ in range(4))
        trusted = k % 7 != 3
        periods = residual(
            work, p, ct_dq, gravity, delivered, trusted, periods, gain, dt, smooth, arming
        )
        if p0 is None:
            p0, integral, r = p, np.zeros(7), np.zeros(7)
        elif trusted:
            integral = integral + (delivered - beta + r) * dt
            r = gain * (p - p0 - integral)
            count += 1
            if count == arming:
                slow = r.copy()
            elif count > arming:
                slow = slow + (r - slow) * smooth
        else:
            integral = p - p0 - r / gain
        beta = gravity - ct_dq
        assert periods == count
        if count >= arming:
            assert _same(work[SLOW], slow) and _same(work[FAST], r - slow)


def test_the_barrier_refuses_a_singular_mass_matrix_as_numpy_solve_does():
    """The barrier's solve skips np.linalg.solve's Python checks; a singular M₀ must still be
    refused (LinAlgError), not turned into a NaN torque for the drives."""
    from marsecli.robot.arm import ets_marse
    from marsecli.safety.barrier import Barrier
    from marsecli.safety.events import EventLog
    from marsecli.safety.settings import SafeLimits, SafetySettings

    limits = SafeLimits.of(ets_marse(), "exercise", SafetySettings(), 1e-3)
    barrier = Barrier(limits, 1e3)
    q, dq = 0.5 * (limits.lower + limits.upper), np.zeros(7)
    box = (limits.tmin, limits.tmax)
    with pytest.raises(np.linalg.LinAlgError):
        barrier.limit(0.0, np.ones(7), q, dq, np.zeros((7, 7)), np.zeros(7), box, EventLog())
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(np.zeros((7, 7)), np.ones(7))
