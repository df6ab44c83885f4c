"""The drive's view of a commanded torque (power above 50 Hz, slew, jumps), torque beyond its
limits and the MPC's step shares, against independent computations."""

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.sim.metrics import (
    beyond_limits,
    high_frequency_share,
    jump_share,
    mpc_shares,
    torque_metrics,
    torque_slew,
    trial_metrics,
)

DT = 1e-3
T = np.arange(10000) * DT  # 10 s at 1 kHz


@pytest.mark.parametrize(("low", "high"), [(3.0, 1.0), (1.0, 2.0), (2.0, 0.0)])
def test_the_high_frequency_share_of_two_sinusoids(low, high):
    """10 Hz + 100 Hz: the power above 50 Hz is the 100 Hz sinusoid's, A₂²/2 of A₁²/2 + A₂²/2;
    a constant offset (removed) and a column of zeros (share 0) change nothing."""
    tau = np.column_stack(
        [
            5.0 + low * np.sin(2 * np.pi * 10 * T) + high * np.sin(2 * np.pi * 100 * T + 0.3),
            np.zeros_like(T),
            np.sin(2 * np.pi * 200 * T),  # all above 50 Hz
        ]
    )
    share, total = high_frequency_share(tau, DT)
    expected = high**2 / (low**2 + high**2)
    np.testing.assert_allclose(share, [expected, 0.0, 1.0], atol=1e-3)
    # Power-weighted: (A₂²/2 + 1/2) / (A₁²/2 + A₂²/2 + 1/2).
    assert total == pytest.approx((high**2 + 1) / (low**2 + high**2 + 1), abs=1e-3)


def test_the_high_frequency_share_agrees_with_a_plain_fft():
    """White noise: the share equals the periodogram's share of the bins above 50 Hz."""
    noise = np.random.default_rng(1).normal(size=(len(T), 2))
    share, _ = high_frequency_share(noise, DT)
    spectrum = np.abs(np.fft.rfft(noise - noise.mean(0), axis=0)) ** 2
    freq = np.fft.rfftfreq(len(T), DT)
    direct = spectrum[freq > 50].sum(0) / spectrum.sum(0)
    np.testing.assert_allclose(share, direct, atol=0.01)
    assert share == pytest.approx(0.9, abs=0.01)  # 450 of 500 Hz


def test_the_slew_of_a_ramp_and_of_a_square_wave():
    ramp = 3.0 * T  # 3 N m/s = 0.003 N m per ms
    square = np.where((np.arange(len(T)) // 50) % 2, 4.0, -4.0)  # 10 Hz, ±4 N m
    slew = torque_slew(np.column_stack([ramp, square]), DT)
    assert slew["p99"][0] == pytest.approx(0.003) and slew["max"][0] == pytest.approx(0.003)
    # The square wave jumps 8 N m in one step, on 2 % of the steps: above the 99th percentile.
    assert slew["max"][1] == pytest.approx(8.0) and slew["p99"][1] == pytest.approx(8.0)
    assert slew["max_total"] == pytest.approx(8.0) and slew["p99_total"] == pytest.approx(8.0)
    rare = np.zeros(1001)
    rare[500:] = 1.0  # one step of 1 N m in 1000: the 99th percentile does not see it
    once = torque_slew(rare[:, None], DT)
    assert once["p99"] == [0.0] and once["max"] == [1.0]


def test_jumps_limits_and_the_mpc_shares():
    tau = np.array([[0.0, 0.0], [3.0, 0.5], [3.0, 9.0], [np.nan, 9.0]])
    jumps, any_jump = jump_share(tau, np.array([10.0, 10.0]))  # 20 %: jumps beyond 2 N m
    np.testing.assert_allclose(jumps, [1 / 3, 1 / 3])
    assert any_jump == pytest.approx(2 / 3)
    beyond = beyond_limits(tau, [-1.0, -1.0], [2.5, 8.0])
    assert beyond == {"steps": 3, "per_joint": [2, 2]}  # NaN (no command) is not beyond
    status = np.repeat(np.array([0, 0, 1, 2, 1, 0])[:, None], 7, 1)
    running = np.array([True, True, True, True, False, False])
    assert mpc_shares(status, running) == {
        "optimal": 0.5,
        "dual_mode": 0.25,
        "fallback": 0.25,
        "steps": 4,
    }
    with pytest.raises(InputError, match="steps, joints"):
        torque_slew(np.zeros(5), DT)


def test_trial_metrics_report_the_drive_and_both_torque_violations(arm):
    """A supervisor's request beyond the limits counts as commanded, not applied; the MPC's
    shares count only the steps it ran."""
    n = 2000
    t = np.arange(n) * DT
    q = np.tile(np.radians([30, 60, -20, 60, 10, 5, 10]), (n, 1))
    tau = np.zeros((n, 7))
    tau[:, 3] = 5.0 * np.sin(2 * np.pi * 100 * t)
    request = tau.copy()
    request[100:110, 1] = 2 * arm.torque_max[1]
    mode = np.zeros((n, 7))
    mode[1500:] = 1
    status = np.zeros((n, 7))
    status[:500] = 1
    data = {
        "t": t,
        "q": q,
        "dq": np.zeros((n, 7)),
        "q_ref": q,
        "tau": tau,
        "tau_cmd": tau,
        "step_time": np.full(n, 1e-4),
    }
    signals = {"tau_request": request, "supervisor_mode": mode, "mpc_status": status}
    metrics = trial_metrics(arm, data, "exercise", signals)
    beyond = metrics["torque_beyond_limits"]
    assert beyond["applied_steps"] == metrics["violations"]["torque_steps"] == 0
    assert beyond["commanded_steps"] == 10
    assert beyond["commanded_per_joint"] == [0, 10, 0, 0, 0, 0, 0]
    drive = metrics["drive"]
    assert drive["hf_share"][3] == pytest.approx(1.0, abs=1e-3)
    assert drive["hf_share_total"] == pytest.approx(1.0, abs=1e-3)
    # 5 sin(2π·100 t) sampled every 36° of phase: its steps are 10 sin 18° |cos((k + ½) 36°)|,
    # at most 10 sin 18° cos 18° = 5 sin 36° N m.
    assert drive["slew_max_nm_per_ms"][3] == pytest.approx(5 * np.sin(np.pi / 5), rel=1e-9)
    assert metrics["mpc"] == pytest.approx(
        {"optimal": 2 / 3, "dual_mode": 1 / 3, "fallback": 0.0, "steps": 1500}
    )
    plain = trial_metrics(arm, data)  # no signals: the request is what the plant received
    assert plain["torque_beyond_limits"]["commanded_steps"] == 0 and "mpc" not in plain
    assert torque_metrics(tau, DT, arm.torque_min, arm.torque_max) == drive


def test_a_live_log_is_measured_as_the_trial_of_the_same_series(arm):
    """evaluate's live row and a trial's metrics share one computation (run_figures): the same
    series give the same figures, to the bit, whichever kind of run they came from."""
    from marsecli.io.runs import Run
    from marsecli.stages.evaluate import _live_row

    rng = np.random.default_rng(4)
    n = 1500
    t = np.arange(n) * DT
    q_ref = np.radians([30, 60, -20, 60, 10, 5, 10]) + 0.2 * np.sin(t[:, None] + np.arange(7))
    q = q_ref + rng.normal(0, 1e-3, (n, 7))
    q[200:230, 0] = arm.limits("exercise").upper[0] + 0.01  # out of the box for 30 steps
    tau = rng.normal(0, 2.0, (n, 7))
    tau[50:60, 2] = 3 * arm.torque_max[2]
    data = {"t": t, "q": q, "dq": np.zeros((n, 7)), "q_ref": q_ref, "tau": tau, "tau_cmd": tau}
    trial = trial_metrics(arm, {**data, "step_time": np.full(n, 1e-4)})
    live = _live_row(arm, Run(data, [], {}, True), "live.h5")
    for key in ("rms_rad", "mean_rms_rad", "torque_rms_nm", "drive", "duration_s"):
        assert live[key] == trial[key], key
    assert live["violations"]["position_steps"] == trial["violations"]["position_steps"] == 30
    assert live["torque_beyond_limits"] == {
        k: trial["torque_beyond_limits"][k] for k in ("applied_steps", "applied_per_joint")
    }
