"""The servo drive between a command and the joint torque (:class:`marsecli.sim.plant.Plant`), by
Numba: the drive's current (torque) loop with its rate limit, then the plant's first-order
actuator lag, solved exactly under a command held over the step.

Per joint, with the command c saturated at the torque limits, the current-loop torque τ_i and
the delivered torque τ_m:

    dτ_i/dt = clip((c − τ_i) / T_c, −S, S),        dτ_m/dt = (τ_i − τ_m) / T_a,

a first-order current loop of time constant T_c = 1 / (2π f_c) (its closed-loop bandwidth f_c)
whose rate is limited to the slew S (N m/s; the drive's current ramp, or bus voltage over the
winding's inductance), and the lag T_a (``actuator_lag``). T_c = 0 is an ideal loop (τ_i = c
at once, at most at the slew), S = ∞ no limit, T_a = 0 no lag (τ_m = τ_i). Under a held c the
loop first ramps at ±S while |c − τ_i| > S T_c and then decays exponentially; τ_m follows each
phase in closed form (a lag's response to a ramp, and to an exponential), so the torques at a
step's start, middle and end (the RK4 stages) are exact.
"""

import numpy as np
from numba import njit

__all__ = ["advance", "torques"]


@njit(cache=True)
def _lag_of_ramp(m, u0, rate, t, lag):
    """The lag's output after t from m under the input u0 + rate·s."""
    if lag == 0.0:
        return u0 + rate * t
    return u0 + rate * (t - lag) + (m - u0 + rate * lag) * np.exp(-t / lag)


@njit(cache=True)
def _lag_of_decay(m, c, e, t, tc, lag):
    """The lag's output after t from m under the input c + e·exp(−s/tc) (tc > 0)."""
    decay = np.exp(-t / tc)
    if lag == 0.0:
        return c + e * decay
    settle = np.exp(-t / lag)
    if abs(tc - lag) <= 1e-9 * lag:  # the limit tc → lag of the general solution
        coupled = e * (t / lag) * settle
    else:
        coupled = e * tc / (tc - lag) * (decay - settle)
    return c + (m - c) * settle + coupled


@njit(cache=True)
def advance(current, motor, command, t, tc, slew, lag):
    """(τ_i, τ_m) after ``t`` s from (``current``, ``motor``) under the held ``command``: the
    current loop of time constant ``tc`` (s; 0 ideal) at most at ``slew`` (N m/s; ∞ none),
    through the lag ``lag`` (s; 0 none) — the module docstring's equations, solved exactly."""
    e = current - command
    if slew < np.inf and abs(e) > slew * tc:  # the loop asks for more than the slew: a ramp
        ramp = min(t, (abs(e) - slew * tc) / slew)
        rate = -slew if e > 0 else slew
        motor = _lag_of_ramp(motor, current, rate, ramp, lag)
        current = current + rate * ramp
        t = t - ramp
        e = current - command
    if t > 0.0:
        if tc > 0.0:
            motor = _lag_of_decay(motor, command, e, t, tc, lag)
            current = command + e * np.exp(-t / tc)
        else:
            current = command
            motor = command + (motor - command) * np.exp(-t / lag) if lag > 0.0 else command
    return current, motor


@njit(cache=True)
def torques(tau_cmd, limits, current, motor, tc, slew, lag, h, external, out):
    """The command saturated at ``limits`` (rows lower, upper) through the drive over a step of
    ``h`` s: the delivered torque at the step's start, middle and end, each plus the
    ``external`` torque, into the rows of ``out`` (3, n); the drive's state ``current`` and
    ``motor`` (n,) advanced to the step's end in place. ``slew`` (n,) is per joint (N m/s)."""
    half = 0.5 * h
    for i in range(tau_cmd.size):
        command = min(max(tau_cmd[i], limits[0, i]), limits[1, i])
        out[0, i] = motor[i] + external[i]
        c, m = advance(current[i], motor[i], command, half, tc, slew[i], lag)
        out[1, i] = m + external[i]
        c, m = advance(c, m, command, half, tc, slew[i], lag)
        current[i], motor[i] = c, m
        out[2, i] = m + external[i]
