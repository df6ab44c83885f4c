"""Stages of the kinematics commands: ``marse ik``, ``marse fk`` and ``marse trajectory``."""

from pathlib import Path

import numpy as np

from marsecli.errors import InputError, MarseError
from marsecli.io.artifacts import Artifact, input_records, write_artifact
from marsecli.io.contracts import JOINTS
from marsecli.io.tables import read_joints, write_joints
from marsecli.robot.arm import Arm
from marsecli.robot.feasible import REASONS
from marsecli.robot.hik import check_joint_limits, swivel_angle
from marsecli.robot.kinematics import forward_kinematics, rotation_to_euler
from marsecli.settings import number
from marsecli.stages.results.kinematics import FkResult, IkResult
from marsecli.swivel.store import STD_MAX, estimate_swivel, is_column, swivel_for_targets
from marsecli.targets import read_targets, write_targets
from marsecli.trajectories import (
    INFINITY_AS_PUBLISHED,
    INFINITY_DEFAULT,
    STATUS_FLAGS,
    HikSolution,
    InfinityExercise,
    TaskTrajectory,
    infinity_exercise,
    solve_task,
    status_names,
)

__all__ = [
    "IK_COLUMNS",
    "forward",
    "inverse",
    "target_report",
    "task_targets",
    "write_infinity",
]


#: Units of the per-target columns ``marse ik`` writes besides t and q.
IK_COLUMNS = {
    "psi": "rad (swivel angle used)",
    "psi_pref": "rad (swivel angle the source preferred)",
    "psi_shift": "rad (psi - psi_pref: the projection)",
    "psi_jump": "rad (discontinuity arriving at this target, 0 when none)",
    "status": "flags: 0 ok, 1 projected, 2 gp-uncertain, 4 discontinuity",
    "psi_std": "rad (GP standard deviation)",
}


def _where(path: Path, index: int) -> dict:
    if path.suffix.lower() in {".h5", ".hdf5"}:
        return {"sample": int(index)}
    return {"line": int(index) + 2}


def target_report(solution: HikSolution, t: np.ndarray, path: Path) -> list[dict]:
    """One entry per target that is not ``ok``
    (:class:`~marsecli.stages.results.kinematics.IkResult`)."""
    rows = []
    for i in np.flatnonzero(solution.status):
        row = {
            **_where(path, i),
            "t": float(t[i]),
            "status": status_names(int(solution.status[i])),
            "shift_rad": float(solution.shift[i]) if np.isfinite(solution.shift[i]) else None,
            "jump_rad": float(solution.jump[i]),
        }
        if solution.sets is not None and solution.sets.empty[i]:
            row["reason"] = REASONS[int(solution.sets.reason[i])]
            row["detail"] = solution.sets.why(int(i))
        rows.append(row)
    return rows


def inverse(
    arm: Arm,
    targets_path: Path,
    out: Path,
    swivel: str | None = None,
    limits: str | None = None,
    std_max: float = STD_MAX,
    on_infeasible: str = "project",
    swivel_rate: float | None = None,
) -> IkResult:
    """HIK of every target in a CSV with its swivel angle projected onto the feasible set
    (:func:`~marsecli.trajectories.solve_task`); write ``t,q1…q7`` and the columns of
    :data:`IK_COLUMNS` (CSV or HDF5), and check FK on it."""
    number(std_max, "the GP swivel std bound (rad)", above=0.0, max=10.0, remedy="std_max")
    _check_swivel_rate(swivel_rate)
    targets = read_targets(targets_path, swivel if is_column(swivel) else None)
    estimate = swivel_for_targets(arm, targets, swivel, targets_path, remedy="swivel_default")
    uncertain = None if estimate.std is None else estimate.std > std_max
    task = TaskTrajectory(targets.t, targets.wrist, targets.euler, estimate.psi)
    try:
        solution = solve_task(
            arm,
            task,
            None,
            limits,
            on_infeasible=on_infeasible,
            rate_max=swivel_rate,
            uncertain=uncertain,
        )
    except MarseError as exc:
        if exc.index is None:
            raise
        raise _located(exc, targets_path, 0) from None
    kept = solution.kept
    if not np.any(kept):
        raise InputError(f"{targets_path}: no target is left to write (every one was skipped)")
    q = solution.q[kept]
    pose = forward_kinematics(arm, q)
    extra = {
        "psi": solution.psi[kept],
        "psi_pref": solution.preferred[kept],
        "psi_shift": solution.shift[kept],
        "psi_jump": solution.jump[kept],
        "status": solution.status[kept].astype(float),
    }
    if estimate.std is not None:
        extra["psi_std"] = estimate.std[kept]
    flagged = np.zeros(len(targets.t), bool) if uncertain is None else uncertain
    counts = {
        name: int(np.count_nonzero(solution.status & bit)) for name, bit in STATUS_FLAGS.items()
    }
    counts = {"ok": int(np.count_nonzero(solution.status == 0)), **counts}
    moved = np.abs(solution.shift[kept & np.isfinite(solution.shift)])
    summary = IkResult(
        out=str(out),
        rows=len(q),
        max_position_error_m=float(np.abs(pose.wrist - targets.wrist[kept]).max()),
        max_orientation_error=float(np.abs(pose.rotation - targets.rotation[kept]).max()),
        limits=arm.limits(limits).name,
        swivel_source=estimate.source,
        max_psi_std=None if estimate.std is None else float(estimate.std.max()),
        flagged=int(flagged.sum()),
        flagged_lines=tuple(int(i) + 2 for i in np.flatnonzero(flagged)[:20]),
        on_infeasible=on_infeasible,
        swivel_rate_max=swivel_rate,
        targets_in=len(targets.t),
        status_counts=counts,
        max_shift_rad=float(moved.max(initial=0.0)),
        rms_shift_rad=float(np.sqrt(np.mean(moved**2))) if len(moved) else 0.0,
        targets=tuple(target_report(solution, targets.t, targets_path)),
    )
    attrs = {
        "arm": arm.name,
        "limits": summary.limits,
        "swivel": estimate.source,
        "on_infeasible": on_infeasible,
        "swivel_rate_max": swivel_rate,
        "status_counts": counts,
    }
    if out.suffix.lower() in {".h5", ".hdf5"}:
        data = {"t": targets.t[kept], "q": q, **extra}
        units = {"t": "s", "q": "rad", **{name: IK_COLUMNS[name] for name in extra}}
        artifact = Artifact(
            JOINTS.schema, data, units, attrs=attrs, inputs=input_records([targets_path])
        )
        write_artifact(out, artifact)
    else:
        write_joints(out, targets.t[kept], q, extra=extra)
    return summary


def forward(arm: Arm, joints_path: Path, out: Path, limits: str | None = None) -> FkResult:
    """FK of a joint trajectory; write the task-space CSV with the swivel angle.

    Where the swivel angle is undefined (wrist on the vertical through the shoulder, e.g. the
    arm hanging straight) ``psi`` is written as 0.
    """
    t, q = read_joints(joints_path)
    try:
        check_joint_limits(q, arm.limits(limits))
    except MarseError as exc:
        raise _located(exc, joints_path, 0) from None
    write_targets(out, task_targets(arm, t, q))
    return FkResult(rows=len(t), out=str(out))


def task_targets(arm: Arm, t: np.ndarray, q: np.ndarray) -> TaskTrajectory:
    """The task-space targets of joint angles ``q`` (T, 7) at times ``t``: wrist, orientation
    and swivel angle (0 where it is undefined)."""
    pose = forward_kinematics(arm, q)
    psi = swivel_angle(pose.shoulder, pose.elbow, pose.wrist, undefined=0.0)
    return TaskTrajectory(t, pose.wrist, rotation_to_euler(pose.rotation), psi)


def write_infinity(
    arm: Arm,
    out: Path,
    period: float,
    rate: float,
    as_published: bool = False,
    limits: str | None = None,
    swivel: str | None = None,
    on_infeasible: str | None = None,
    swivel_rate: float | None = None,
) -> tuple[TaskTrajectory, HikSolution]:
    """Sample the infinity exercise (2.44) at ``rate`` Hz over one period, check it fits the
    joint limits, and write it as a target CSV with its swivel angle: the exercise's own fixed
    ψ, or the one a swivel model (``gp:FILE``, ``discomfort:FILE``, ``jacobian``) prefers,
    projected onto the feasible set (:func:`~marsecli.trajectories.solve_task`).

    ``on_infeasible`` defaults to ``project`` for a model's ψ and to ``refuse`` for the
    exercise's own: that ψ is part of the exercise's definition, so an exercise that does not
    fit with it is refused (``--on-infeasible project`` projects it too). The written ``psi``
    is the angle used; with ``skip`` the samples left out are not written."""
    base: InfinityExercise = INFINITY_AS_PUBLISHED if as_published else INFINITY_DEFAULT
    exercise = InfinityExercise(
        period=period, offset=base.offset, euler=base.euler, psi=base.psi, size=base.size
    )
    number(period, "the period (s)", above=0.0, max=3600.0, remedy="period")
    number(rate, "the sample rate (Hz)", above=0.0, max=100_000.0, remedy="sample_rate")
    _check_swivel_rate(swivel_rate)
    if period * rate > 10_000_000:
        raise InputError(
            f"the period x the sample rate = {period * rate:.0f} samples; at most 10 million",
            remedy="period",
        )
    t = np.arange(round(period * rate) + 1) / rate
    targets = infinity_exercise(t, exercise)
    uncertain = None
    if swivel is not None:
        h = np.column_stack([targets.wrist, targets.euler])
        estimate = estimate_swivel(swivel, arm, h)
        uncertain = None if estimate.std is None else estimate.std > STD_MAX
        targets = TaskTrajectory(targets.t, targets.wrist, targets.euler, estimate.psi)
    mode = on_infeasible or ("refuse" if swivel is None else "project")
    try:
        solution = solve_task(
            arm,
            targets,
            None,
            limits,
            on_infeasible=mode,
            rate_max=swivel_rate,
            uncertain=uncertain,
        )
    except MarseError as exc:
        if exc.index is None:
            raise
        raise type(exc)(
            f"the infinity exercise at t = {t[exc.index]:.3f} s does not fit: {exc}",
            remedy=exc.remedy,
        ) from None
    keep = solution.kept
    written = TaskTrajectory(
        targets.t[keep], targets.wrist[keep], targets.euler[keep], solution.psi[keep]
    )
    write_targets(out, written)
    return written, solution


def _located(exc: MarseError, path: Path, offset: int) -> MarseError:
    """``exc`` located as ``file:line`` (CSV, one header line) or ``file: sample k`` (HDF5)."""
    index = offset + (exc.index or 0)
    if path.suffix.lower() in {".h5", ".hdf5"}:
        return type(exc)(f"{path}: sample {index}: {exc}", index=index, remedy=exc.remedy)
    return type(exc)(f"{path}:{index + 2}: {exc}", index=index, remedy=exc.remedy)


def _check_swivel_rate(rate: float | None) -> None:
    """Refuse a swivel-rate bound (rad/s) that is not a positive finite number."""
    if rate is not None:
        number(rate, "the swivel rate (rad/s)", above=0.0, max=1e4, remedy="swivel_rate_value")
