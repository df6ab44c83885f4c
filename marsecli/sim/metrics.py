"""Trial metrics (``marse evaluate``): tracking, effort, chattering, timing, limit violations.

* RMS tracking error per joint (rad) and the thesis's summary, the mean of the seven (T3.8, T3.9);
* torque RMS per joint (N m) and the chattering index: the torque power above 50 Hz, summed over
  joints (N² m², Welch periodogram of the commanded torque);
* the commanded torque as a drive sees it (:func:`torque_metrics`): its power share above 50 Hz
  (:func:`high_frequency_share`), its slew, p99 and largest, N m per ms (:func:`torque_slew`),
  the share of steps where it jumps by more than a fifth of the joint's torque range in one
  step (:func:`jump_share`), per joint and in total;
* the MPC's shares of optimal, dual-mode (relaxed: terminal constraint dropped) and fallback
  steps (:func:`mpc_shares`), over the steps it ran;
* Cartesian wrist error RMS (m), by FK of the true and reference joints;
* settling time (last time the error leaves 5 % of its largest value, s) and overshoot (largest
  error of the opposite sign to the initial error, % of the initial error) per joint — meaningful
  for trials started with an offset;
* limit violations (steps): true position outside the joint limits, |q̇| above the velocity
  limit, commanded torque outside the torque limits (the plant then saturates); and apart from
  them (``torque_beyond_limits``) the torque steps outside the limits as the plant received it
  (applied, ``torque_steps`` above) and as the controller asked for it before a safety
  supervisor clamped it (commanded; the same without a supervisor), each also per joint
  (:func:`beyond_limits`);
* controller time per step: median and 99th percentile (s);
* for a prescribed-performance trial (:func:`funnel_metrics`): the steps with an error outside
  its funnel (5.42), per joint the time from which it stays inside, and whether it stays inside
  after its settling time;
* for a trial with a protective stop (:func:`stop_metrics`): how long the true joint velocities
  took to fall under 1°/s, and whether the commanded torque stayed within its limits.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.robot.arm import Arm
from marsecli.robot.kinematics import wrist_position

__all__ = [
    "HF_CUTOFF_HZ",
    "RunFigures",
    "beyond_limits",
    "funnel_metrics",
    "high_frequency_share",
    "jump_share",
    "mpc_shares",
    "run_figures",
    "spectrum_shares",
    "stop_metrics",
    "torque_metrics",
    "torque_slew",
    "torque_spectrum",
    "trial_metrics",
]

#: The MPC's step codes (``signals/mpc_status``: 0 optimal, 1 relaxed, 2 fallback), as reported.
MPC_SHARES = ("optimal", "dual_mode", "fallback")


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


@dataclass(frozen=True)
class RunFigures:
    """What a trial and a live session's log are both measured by (:func:`run_figures`)."""

    rms: NDArray  #: tracking RMS per joint, rad
    dt: float  #: the sample period, s
    position: NDArray  #: per step, whether a joint is outside the limits' box
    applied: dict  #: the commanded torque beyond the torque limits (:func:`beyond_limits`)
    drive: dict  #: the commanded torque as a drive sees it (:func:`torque_metrics`)
    duration_s: float


def run_figures(
    arm: Arm, t: NDArray, q: NDArray, q_ref: NDArray, tau_cmd: NDArray, limits: str
) -> RunFigures:
    """The figures of a run's tracking and commanded torque, simulated or live."""
    rms = np.sqrt(np.mean((q - q_ref) ** 2, 0))
    dt = float(t[1] - t[0]) if len(t) > 1 else 1e-3
    box = arm.limits(limits)
    position = np.any((q < np.asarray(box.lower)) | (q > np.asarray(box.upper)), 1)
    applied = beyond_limits(tau_cmd, arm.torque_min, arm.torque_max)
    drive = torque_metrics(tau_cmd, dt, arm.torque_min, arm.torque_max)
    return RunFigures(rms, dt, position, applied, drive, float(t[-1] + dt))


def trial_metrics(
    arm: Arm,
    data: dict[str, NDArray],
    limits: str = "exercise",
    signals: dict[str, NDArray] | None = None,
) -> dict:
    """Metrics of one trial's arrays (the datasets of a ``TRIAL`` artifact) and, when
    given, of its logged ``signals`` (without the ``signals/`` prefix): a supervisor's
    ``tau_request`` (the controller's command before it, NaN where the controller did not run)
    and ``supervisor_mode``, an MPC's ``mpc_status``."""
    from scipy.signal import welch  # here: a second of start-up

    t, q, dq, q_ref = data["t"], data["q"], data["dq"], data["q_ref"]
    tau_cmd, step_time = data["tau_cmd"], data["step_time"]
    signals = signals or {}
    error = q - q_ref
    common = run_figures(arm, t, q, q_ref, tau_cmd, limits)
    rms, dt, position, applied = common.rms, common.dt, common.position, common.applied
    wrist_error = np.linalg.norm(wrist_position(arm, q) - wrist_position(arm, q_ref), axis=1)
    freq, power = welch(tau_cmd, fs=1.0 / dt, axis=0, nperseg=min(1024, len(t)))
    high = freq > 50.0
    chattering = float(np.trapezoid(power[high], freq[high], axis=0).sum()) if high.any() else 0.0
    box = arm.limits(limits)
    velocity = np.any(np.abs(dq) > np.asarray(arm.velocity_max), 1)
    commanded = beyond_limits(signals.get("tau_request", tau_cmd), arm.torque_min, arm.torque_max)
    settle, overshoot = _settling(t, error)
    out = {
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
            "torque_steps": applied["steps"],
        },
        "torque_beyond_limits": {  # steps: as the plant received it, as the controller asked
            "applied_steps": applied["steps"],
            "applied_per_joint": applied["per_joint"],
            "commanded_steps": commanded["steps"],
            "commanded_per_joint": commanded["per_joint"],
        },
        "drive": common.drive,
        "step_time_median_s": float(np.median(step_time)),
        "step_time_p99_s": float(np.percentile(step_time, 99)),
        "duration_s": common.duration_s,
    }
    if "mpc_status" in signals:
        mode = signals.get("supervisor_mode")
        out["mpc"] = mpc_shares(signals["mpc_status"], None if mode is None else mode[:, 0] == 0)
    return out


#: Where a drive's "high frequency" starts, Hz: the band the torque metrics and figures count.
HF_CUTOFF_HZ = 50.0


def torque_spectrum(tau: NDArray, dt: float) -> tuple[NDArray, NDArray]:
    """The one-sided Welch periodogram of each column of ``tau`` (T, n) less its mean: Hann
    windows of min(1024, T) samples, half overlapping, sample period ``dt`` s. Returns the
    frequencies (F,), Hz, and the power (F, n), (unit of ``tau``)²/Hz."""
    from scipy.signal import welch  # here: a second of start-up

    tau = _series(tau, "tau")
    return welch(tau - tau.mean(0), fs=1.0 / dt, axis=0, nperseg=min(1024, len(tau)))


def high_frequency_share(
    tau: NDArray, dt: float, cutoff: float = HF_CUTOFF_HZ
) -> tuple[NDArray, float]:
    """The share of each column's power above ``cutoff`` (Hz), and of all columns together.

    With P_j(f) the one-sided Welch periodogram of column j of ``tau`` (T, n) less its mean
    (Hann windows of min(1024, T) samples, half overlapping, each window's mean removed; sample
    period ``dt``, s), the share is Σ_{f > cutoff} P_j(f) / Σ_f P_j(f) (sums over the bins: the
    power, by Parseval), 0 for a constant column; the total is Σ_j Σ_{f > cutoff} P_j /
    Σ_j Σ_f P_j, the joints' shares weighted by their power.

    Returns
    -------
    share : ndarray (n,)
        Per column, in [0, 1].
    total : float
        Over all columns, in [0, 1].
    """
    return spectrum_shares(*torque_spectrum(tau, dt), cutoff)


def spectrum_shares(
    freq: NDArray, power: NDArray, cutoff: float = HF_CUTOFF_HZ
) -> tuple[NDArray, float]:
    """:func:`high_frequency_share` of a spectrum already computed (:func:`torque_spectrum`)."""
    high, every = power[freq > cutoff].sum(0), power.sum(0)
    share = np.divide(high, every, out=np.zeros_like(high), where=every > 0)
    total = float(high.sum() / every.sum()) if every.sum() > 0 else 0.0
    return share, total


def torque_slew(tau: NDArray, dt: float, percentile: float = 99.0) -> dict:
    """The slew of ``tau`` (T, n), N m, sampled every ``dt`` s: |τ_k − τ_{k−1}| / Δt in N m per
    ms over the T − 1 steps; per column its ``percentile`` (linear interpolation, NumPy's
    default) and its largest value, and the same of the largest column's slew at each step
    (``*_total``: the worst joint, step by step). Keys ``p99``, ``max`` (lists, n), ``p99_total``,
    ``max_total`` (floats); all 0 for a single sample."""
    tau = _series(tau, "tau")
    if len(tau) < 2:
        zero = [0.0] * tau.shape[1]
        return {"p99": zero, "max": zero, "p99_total": 0.0, "max_total": 0.0}
    rate = np.abs(np.diff(tau, axis=0)) / (dt * 1e3)
    worst = rate.max(1)
    return {
        "p99": np.percentile(rate, percentile, axis=0).tolist(),
        "max": rate.max(0).tolist(),
        "p99_total": float(np.percentile(worst, percentile)),
        "max_total": float(worst.max()),
    }


def jump_share(tau: NDArray, span: NDArray, share: float = 0.2) -> tuple[NDArray, float]:
    """The share of the T − 1 steps of ``tau`` (T, n) in which a column changes by more than
    ``share`` of its ``span`` (n,) (a joint's torque range τ_max − τ_min): per column, and for
    any column (total)."""
    tau = _series(tau, "tau")
    if len(tau) < 2:
        return np.zeros(tau.shape[1]), 0.0
    jumps = np.abs(np.diff(tau, axis=0)) > share * np.asarray(span, float)
    return jumps.mean(0), float(jumps.any(1).mean())


def beyond_limits(tau: NDArray, lower: NDArray, upper: NDArray) -> dict:
    """The steps (rows of ``tau`` (T, n)) outside [``lower``, ``upper``] (n,): per column
    (``per_joint``) and in any column (``steps``); NaN entries (no command) count as inside."""
    tau = _series(tau, "tau")
    with np.errstate(invalid="ignore"):
        outside = (tau < np.asarray(lower)) | (tau > np.asarray(upper))
    return {"steps": int(outside.any(1).sum()), "per_joint": outside.sum(0).tolist()}


def torque_metrics(tau: NDArray, dt: float, torque_min: NDArray, torque_max: NDArray) -> dict:
    """The commanded torque ``tau`` (T, 7), N m, every ``dt`` s, as a drive sees it: its power
    share above 50 Hz (:func:`high_frequency_share`), its slew in N m per ms
    (:func:`torque_slew`) and the share of steps jumping by more than 20 % of the joint's range
    τ_max − τ_min (:func:`jump_share`), per joint and in total."""
    share, total = high_frequency_share(tau, dt)
    slew = torque_slew(tau, dt)
    span = np.asarray(torque_max, float) - np.asarray(torque_min, float)
    jumps, any_jump = jump_share(tau, span)
    return {
        "hf_share": share.tolist(),
        "hf_share_total": total,
        "slew_p99_nm_per_ms": slew["p99"],
        "slew_max_nm_per_ms": slew["max"],
        "slew_p99_total_nm_per_ms": slew["p99_total"],
        "slew_max_total_nm_per_ms": slew["max_total"],
        "jump_share": jumps.tolist(),
        "jump_share_total": any_jump,
    }


def mpc_shares(status: NDArray, running: NDArray | None = None) -> dict:
    """The MPC's steps by code (``status`` (T,) or (T, n) with equal columns: 0 optimal, 1 dual
    mode — solved without its terminal constraint —, 2 fallback to the terminal controller), as
    shares of the steps it ran (``running`` (T,), all by default; a supervisor's stop does not
    run it), with their number ``steps``."""
    codes = np.asarray(status)
    codes = codes[:, 0] if codes.ndim == 2 else codes
    if running is not None:
        codes = codes[np.asarray(running, bool)]
    n = len(codes)
    shares = {name: float((codes == c).mean()) if n else 0.0 for c, name in enumerate(MPC_SHARES)}
    return {**shares, "steps": n}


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


def _series(values: NDArray, name: str) -> NDArray:
    """``values`` as a float array (T, n), T >= 1 (a NaN, as of a diverged trial, propagates)."""
    array = np.asarray(values, float)
    if array.ndim != 2 or len(array) < 1:
        raise InputError(f"{name} must be an array (steps, joints), not of shape {array.shape}")
    return array
