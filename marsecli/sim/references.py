"""Joint references for trials: the chapter-3 motions, the infinity exercise, or a task-space CSV.

* ``pick-and-place``, ``diagonal-reaching``, ``elbow-flexion`` — the waypoint postures of Fig. 3.11
  (:data:`marsecli.human.motion.TEST_MOTIONS`) joined by rest-to-rest quintics (2.42)–(2.43):
  q, q̇ and q̈ are exact;
* ``infinity`` — the 16 s exercise (2.44) (our T4.1 adaptation, docs/deviations.md) through the HIK;
* ``rest`` — elbow-flexion's first posture held for 3 s: a regulation task, for trials started
  off the reference (settling time and overshoot);
* a CSV of task-space targets (docs/commands.md, ik) through the HIK, ψ from its ``psi`` or the GP;
* ``mirror`` — a two-armband Myo session of the left arm mirrored onto the right (§5.3), its
  swivel angle projected where the mirrored posture leaves the limits (:func:`mirror_reference`).

Task-space references are interpolated by a cubic spline per joint (periodic for a closed path)
through the HIK solutions at the file's (or exercise's) sample times, which gives a
twice-differentiable q_d with q̇_d, q̈_d.
Every reference is checked against the joint and velocity limits before a trial starts.
"""

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from scipy.interpolate import CubicSpline

from marsecli.control.base import Reference
from marsecli.errors import InputError, JointLimitError, MarseError, UnreachableError
from marsecli.human.armbands import ArmbandRecording
from marsecli.human.motion import TEST_MOTIONS
from marsecli.robot.arm import Arm, JointLimits
from marsecli.robot.hik import check_joint_limits
from marsecli.trajectories import (
    INFINITY_DEFAULT,
    TaskTrajectory,
    infinity_exercise,
    piecewise,
    solve_task,
    task_to_joint,
)

if TYPE_CHECKING:  # both import torch: only the mirror trajectory loads them
    from marsecli.sim.mirror import MirrorSwivel
    from marsecli.wrist.stream import WristClassifier

__all__ = [
    "TRAJECTORIES",
    "MirrorReference",
    "default_limits",
    "make_reference",
    "mirror_reference",
]

TRAJECTORIES = (*TEST_MOTIONS, "infinity", "rest", "mirror")
#: How far inside the limits projected task-space references stay, rad (0.06 deg).
_SPLINE_MARGIN = 1e-3
#: Over how long a projected swivel angle comes back to the preferred one, s
#: (:func:`~marsecli.robot.feasible.project_path`'s ``return_s``).
_RETURN_S = 0.25
_REST_SECONDS = 3.0


def _spline(t: np.ndarray, q: np.ndarray, dt: float) -> Reference:
    """Periodic spline when the path closes (the infinity exercise), else not-a-knot: a clamped
    end would force q̇_d = 0 onto a path that is moving there."""
    grid = np.arange(0.0, t[-1] - t[0] + 0.5 * dt, dt)
    closed = np.allclose(q[0], q[-1], atol=1e-9)
    if closed:
        q = np.concatenate([q[:-1], q[:1]])
    spline = CubicSpline(t - t[0], q, axis=0, bc_type="periodic" if closed else "not-a-knot")
    return Reference(spline(grid), spline(grid, 1), spline(grid, 2), dt)


def _inset(box: JointLimits) -> JointLimits:
    """``box`` narrowed by :data:`_SPLINE_MARGIN` on every side."""
    return JointLimits(
        f"{box.name}, {np.degrees(_SPLINE_MARGIN):.2f} deg inside",
        tuple(v + _SPLINE_MARGIN for v in box.lower),
        tuple(v - _SPLINE_MARGIN for v in box.upper),
    )


def _projected_joints(arm: Arm, task: TaskTrajectory, limits: str, path: Path) -> np.ndarray:
    """HIK of a task-space file with each preferred swivel angle projected onto its feasible
    set (:func:`~marsecli.trajectories.solve_task`) of limits :data:`_SPLINE_MARGIN` inside
    ``limits`` (the spline between the samples bends past a joint that rests on its limit),
    each projected angle brought back to its preference over :data:`_RETURN_S`; a jump between
    feasible bands, which the spline would turn into a joint-space leap, is refused by time and
    size."""
    inner = _inset(arm.limits(limits))
    inset = replace(arm, joint_limits=(inner, *arm.joint_limits))
    try:
        solution = solve_task(arm=inset, targets=task, limits_name=inner.name, return_s=_RETURN_S)
    except MarseError as exc:
        if exc.index is None:
            raise
        raise type(exc)(
            f"{path}:{exc.index + 2}: {exc}", index=exc.index, remedy=exc.remedy
        ) from None
    jumps = np.flatnonzero(solution.jump)
    if len(jumps):
        k = int(jumps[0])
        raise InputError(
            f"{path}: the swivel angle jumps between feasible bands at t = {task.t[k]:.3f} s "
            f"(by {solution.jump[k]:.3f} rad, {len(jumps)} jumps in all) to keep the joints "
            f"inside the '{limits}' limits; smooth it within the feasible set and use its psi "
            "column, or choose another swivel source",
            remedy="swivel_rate",
        )
    return solution.q


def default_limits(trajectory: str) -> str:
    """The joint limits a trajectory is checked against: chapter 4's workspace (T4.1) for the
    infinity exercise, chapter 3's exercise limits otherwise."""
    return "workspace" if trajectory == "infinity" else "exercise"


@dataclass(frozen=True)
class MirrorReference(Reference):
    """The ``mirror`` trajectory's reference, with where its swivel angle was projected
    (:class:`~marsecli.sim.mirror.MirrorSwivel`) at the armbands' sample times ``swivel_t`` (s from
    the recording's start; the reference lags them by the latency)."""

    swivel: "MirrorSwivel | None" = None
    swivel_t: np.ndarray | None = None


def mirror_reference(
    arm: Arm,
    recording: ArmbandRecording,
    wrist: "WristClassifier",
    dt: float,
    limits: str = "exercise",
) -> MirrorReference:
    """The ``mirror`` trajectory: the right arm's joints mirroring a two-armband ``recording``
    of the left arm (:func:`~marsecli.sim.mirror.mirror_joints`, the wrist from the ``wrist`` CNN),
    smoothed by a zero-phase 4th-order Butterworth low-pass at 3 Hz (the armbands' 50 Hz angles
    carry their orientation noise), kept inside ``limits`` by projecting the swivel angle of
    every smoothed posture that leaves them onto the feasible set of its wrist pose,
    :data:`_SPLINE_MARGIN` inside (:func:`~marsecli.sim.mirror.project_mirrored`; after the filter,
    whose overshoot would carry a joint resting on its limit past it), made twice
    differentiable by a cubic spline and delayed by the Myo's latency (the reference holds its
    first pose meanwhile). A pose no swivel angle brings inside is refused by time and reason."""
    from scipy.signal import butter, sosfiltfilt

    from marsecli.sim.mirror import mirror_joints, project_mirrored

    motion = mirror_joints(arm, recording, wrist.model, wrist.pair, wrist.window, wrist.step)
    rate = 1.0 / float(np.median(np.diff(motion.t)))
    smooth = sosfiltfilt(butter(4, 3.0, fs=rate, output="sos"), np.unwrap(motion.q, axis=0), axis=0)
    try:
        smooth, swivel = project_mirrored(arm, smooth, motion.t, _inset(arm.limits(limits)))
    except UnreachableError as exc:
        raise UnreachableError(f"{recording.name}: {exc}", index=exc.index) from None
    lag = np.arange(0.0, motion.latency, 1.0 / rate)
    t = np.concatenate([lag, motion.t + motion.latency])
    q = np.concatenate([np.repeat(smooth[:1], len(lag), 0), smooth])
    spline = _spline(t, q, dt)
    return MirrorReference(spline.q, spline.dq, spline.ddq, dt, swivel, motion.t)


def make_reference(
    arm: Arm,
    trajectory: str,
    dt: float = 1e-3,
    limits: str | None = None,
    recording: ArmbandRecording | None = None,
    wrist: "WristClassifier | None" = None,
    task: TaskTrajectory | None = None,
) -> Reference:
    """The joint reference of ``trajectory`` (a name of :data:`TRAJECTORIES` or a CSV path;
    ``mirror`` needs a two-armband ``recording`` (a Myo session's
    :meth:`~marsecli.ingest.myo.MyoSession.armbands`) and the ``wrist`` classifier
    (:class:`~marsecli.wrist.stream.WristClassifier`), a CSV path the ``task`` its file holds,
    with a swivel angle for every target, read by the stage
    (:func:`~marsecli.stages.trial_config.trial_reference`))."""
    limits = limits or default_limits(trajectory)
    if trajectory == "mirror":
        if recording is None:
            raise InputError("the mirror exercise needs a Myo session", remedy="recording")
        if wrist is None:
            raise InputError("the mirror exercise needs the wrist classifier", remedy="emg")
        reference = mirror_reference(arm, recording, wrist, dt, limits)
    elif trajectory in TEST_MOTIONS:
        postures, spans = TEST_MOTIONS[trajectory]
        times = np.r_[0.0, np.cumsum(spans)]
        t = np.arange(0.0, times[-1] + 0.5 * dt, dt)
        q, dq, ddq = piecewise(times, np.radians(np.asarray(postures, float)), t)
        reference = Reference(q, dq, ddq, dt)
    elif trajectory == "rest":
        posture = np.radians(np.asarray(TEST_MOTIONS["elbow-flexion"][0][0], float))
        steps = round(_REST_SECONDS / dt) + 1
        q = np.repeat(posture[None], steps, 0)
        reference = Reference(q, np.zeros_like(q), np.zeros_like(q), dt)
    elif trajectory == "infinity":
        t = np.arange(0.0, INFINITY_DEFAULT.period + 0.5 * 0.01, 0.01)
        targets = infinity_exercise(t, INFINITY_DEFAULT)
        reference = _spline(t, task_to_joint(arm, targets, None, limits), dt)
    elif task is None:
        raise InputError(
            f"unknown trajectory '{trajectory}'; use one of {', '.join(TRAJECTORIES)} or a "
            "task-space CSV"
        )
    else:
        reference = _spline(task.t, _projected_joints(arm, task, limits, Path(trajectory)), dt)
    try:
        check_joint_limits(reference.q, arm.limits(limits))
    except JointLimitError as exc:
        raise InputError(f"trajectory '{trajectory}' leaves the joint limits: {exc}") from None
    excess = np.abs(reference.dq).max(0) / np.asarray(arm.velocity_max, float)
    if np.any(excess > 1):
        j = int(np.argmax(excess))
        raise InputError(
            f"trajectory '{trajectory}' exceeds the velocity limit of joint {j + 1}: "
            f"{np.degrees(np.abs(reference.dq[:, j]).max()):.0f} deg/s > "
            f"{np.degrees(arm.velocity_max[j]):.0f} deg/s"
        )
    return reference
