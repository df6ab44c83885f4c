"""Trial metrics (``marse evaluate``): tracking, effort, chattering, timing, limit violations.

* RMS tracking error per joint (rad) and the thesis's summary, the mean of the seven (T3.8, T3.9);
* torque RMS per joint (N m) and the chattering index: the torque power above 50 Hz, summed over
  joints (N² m², Welch periodogram of the commanded torque);
* Cartesian wrist error RMS (m), by FK of the true and reference joints;
* settling time (last time the error leaves 5 % of its largest value, s) and overshoot (largest
  error of the opposite sign to the initial error, % of the initial error) per joint — meaningful
  for trials started with an offset;
* limit violations (steps): true position outside the joint limits, |q̇| above the velocity
  limit, commanded torque outside the torque limits (the plant then saturates);
* controller time per step: median and 99th percentile (s);
* for a prescribed-performance trial (:func:`funnel_metrics`): the steps with an error outside
  its funnel (5.42), per joint the time from which it stays inside, and whether it stays inside
  after its settling time;
* for a trial with a protective stop (:func:`stop_metrics`): how long the true joint velocities
  took to fall under 1°/s, and whether the commanded torque stayed within its limits.
"""

import numpy as np
from numpy.typing import NDArray
from scipy.signal import welch

from marsecli.robot.arm import Arm
from marsecli.robot.kinematics import wrist_position

__all__ = ["funnel_metrics", "stop_metrics", "trial_metrics"]


def _settling(t: NDArray, error: NDArray) -> tuple[NDArray, NDArray]:
    peak = np.abs(error).max(0)
    settle = np.zeros(error.shape[1])
    overshoot = np.zeros(error.shape[1])
    for j in range(error.shape[1]):
        outside = np.flatnonzero(np.abs(error[:, j]) > 0.05 * peak[j])
        settle[j] = t[outside[-1]] if len(outside) else 0.0
        e0 = error[0, j]
        if abs(e0) > 1e-9:
            opposite = -np.sign(e0) * error[:, j]
            overshoot[j] = 100.0 * max(opposite.max(), 0.0) / abs(e0)
    return settle, overshoot


def trial_metrics(arm: Arm, data: dict[str, NDArray], limits: str = "exercise") -> dict:
    """Metrics of one trial's arrays (the datasets of a ``marse.trial/1`` artifact)."""
    t, q, dq, q_ref = data["t"], data["q"], data["dq"], data["q_ref"]
    tau_cmd, step_time = data["tau_cmd"], data["step_time"]
    error = q - q_ref
    rms = np.sqrt(np.mean(error**2, 0))
    wrist_error = np.linalg.norm(wrist_position(arm, q) - wrist_position(arm, q_ref), axis=1)
    dt = float(t[1] - t[0]) if len(t) > 1 else 1e-3
    freq, power = welch(tau_cmd, fs=1.0 / dt, axis=0, nperseg=min(1024, len(t)))
    high = freq > 50.0
    chattering = float(np.trapezoid(power[high], freq[high], axis=0).sum()) if high.any() else 0.0
    box = arm.limits(limits)
    position = np.any((q < np.asarray(box.lower)) | (q > np.asarray(box.upper)), 1)
    velocity = np.any(np.abs(dq) > np.asarray(arm.velocity_max), 1)
    torque = np.any(
        (tau_cmd < np.asarray(arm.torque_min)) | (tau_cmd > np.asarray(arm.torque_max)), 1
    )
    settle, overshoot = _settling(t, error)
    return {
        "rms_rad": rms.tolist(),
        "mean_rms_rad": float(rms.mean()),
        "torque_rms_nm": np.sqrt(np.mean(data["tau"] ** 2, 0)).tolist(),
        "chattering_index": chattering,
        "cartesian_rms_m": float(np.sqrt(np.mean(wrist_error**2))),
        "settling_time_s": settle.tolist(),
        "overshoot_percent": overshoot.tolist(),
        "margins": {  # the closest approach to a limit over the trial (negative: beyond it)
            "position_rad": float(np.min(np.minimum(q - box.lower, np.asarray(box.upper) - q))),
            "velocity_rad_s": float(np.min(np.asarray(arm.velocity_max) - np.abs(dq))),
        },
        "violations": {
            "position_steps": int(position.sum()),
            "velocity_steps": int(velocity.sum()),
            "torque_steps": int(torque.sum()),
        },
        "step_time_median_s": float(np.median(step_time)),
        "step_time_p99_s": float(np.percentile(step_time, 99)),
        "duration_s": float(t[-1] + dt),
    }


def funnel_metrics(t: NDArray, error: NDArray, eta: NDArray) -> dict:
    """Containment of the error (T, 7) in the funnel |e| < η(t) (T, 7), rad; and, for the joints
    started off their reference (|e(0)| ≥ 1 mrad), the 5 % settling time from that offset (the
    last time |e| exceeds 5 % of |e(0)|, s) and the overshoot (% of |e(0)|); None elsewhere."""
    outside = np.abs(error) >= eta
    inside_from: list[float | None] = []
    for j in range(error.shape[1]):
        out = np.flatnonzero(outside[:, j])
        if not len(out):
            inside_from.append(float(t[0]))
        else:
            inside_from.append(float(t[out[-1] + 1]) if out[-1] + 1 < len(t) else None)
    settle, _ = _settling(t, error)
    stays = [
        bool(start is not None and start <= end + 1e-12)
        for start, end in zip(inside_from, settle, strict=True)
    ]
    offset = np.abs(error[0]) >= 1e-3
    _, overshoot = _settling(t, error)
    from_offset = []
    for j in range(error.shape[1]):
        beyond = np.flatnonzero(np.abs(error[:, j]) > 0.05 * abs(error[0, j]))
        from_offset.append(float(t[beyond[-1]]) if len(beyond) else 0.0)
    return {
        "outside_steps": int(outside.any(1).sum()),
        "inside_from_s": inside_from,
        "inside_after_settling": stays,
        "offset_settling_s": [v if o else None for v, o in zip(from_offset, offset, strict=True)],
        "offset_overshoot_percent": [
            float(v) if o else None for v, o in zip(overshoot, offset, strict=True)
        ],
    }


def stop_metrics(arm: Arm, t: NDArray, dq: NDArray, tau_cmd: NDArray, stop_at: float) -> dict:
    """The protective stop started at ``stop_at`` (s): the time until every true joint velocity
    is under 1°/s (s; None if it never is), and whether the commanded torque stayed within the
    torque limits from then on."""
    after = t >= stop_at - 1e-12
    still = np.flatnonzero(after & (np.abs(dq).max(1) < np.radians(1.0)))
    torque = tau_cmd[after]
    return {
        "still_after_s": float(t[still[0]] - stop_at) if len(still) else None,
        "torque_within_limits": bool(
            np.all(torque >= np.asarray(arm.torque_min) - 1e-9)
            and np.all(torque <= np.asarray(arm.torque_max) + 1e-9)
        ),
    }
