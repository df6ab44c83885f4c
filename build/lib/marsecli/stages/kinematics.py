"""Stages of the kinematics commands: ``marse ik``, ``marse fk`` and ``marse trajectory``."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from marsecli.errors import InputError, MarseError
from marsecli.io.artifacts import input_records
from marsecli.io.tables import read_joints, read_targets, write_joints, write_targets
from marsecli.progress import chunked
from marsecli.robot.arm import Arm
from marsecli.robot.hik import check_joint_limits, swivel_angle
from marsecli.robot.kinematics import forward_kinematics, rotation_to_euler
from marsecli.swivel.store import STD_MAX, estimate_swivel, is_column, swivel_for_targets
from marsecli.trajectories import (
    INFINITY_AS_PUBLISHED,
    INFINITY_DEFAULT,
    InfinityExercise,
    TaskTrajectory,
    infinity_exercise,
    task_to_joint,
)

__all__ = ["IkSummary", "forward", "inverse", "write_infinity"]

_CHUNK = 200_000


@dataclass(frozen=True)
class IkSummary:
    """What ``marse ik`` did: sample count, the worst FK residuals of its own output, where the
    swivel angles came from, and the targets the GP is unsure of (``psi_std`` > ``std_max``)."""

    rows: int
    max_position_error_m: float
    max_orientation_error: float
    limits: str
    swivel_source: str
    max_psi_std: float | None = None
    flagged: int = 0
    flagged_lines: tuple[int, ...] = ()


def inverse(
    arm: Arm,
    targets_path: Path,
    out: Path,
    swivel: str | None = None,
    limits: str | None = None,
    std_max: float = STD_MAX,
) -> IkSummary:
    """HIK of every target in a CSV; write ``t,q1…q7,psi[,psi_std]`` (CSV or HDF5), and check
    FK on it."""
    targets = read_targets(targets_path, swivel if is_column(swivel) else None)
    estimate = swivel_for_targets(arm, targets, swivel, targets_path)
    q = np.empty((len(targets.t), 7))
    for part in chunked(len(targets.t), _CHUNK, "inverse kinematics"):
        chunk = TaskTrajectory(
            targets.t[part], targets.wrist[part], targets.euler[part], estimate.psi[part]
        )
        try:
            q[part] = task_to_joint(arm, chunk, None, limits)
        except MarseError as exc:
            if exc.index is None:
                raise
            raise _located(exc, targets_path, part.start) from None
    pose = forward_kinematics(arm, q)
    extra = {"psi": estimate.psi}
    flagged = np.zeros(len(q), dtype=bool)
    if estimate.std is not None:
        extra["psi_std"] = estimate.std
        flagged = estimate.std > std_max
    summary = IkSummary(
        rows=len(q),
        max_position_error_m=float(np.abs(pose.wrist - targets.wrist).max()),
        max_orientation_error=float(np.abs(pose.rotation - targets.rotation).max()),
        limits=arm.limits(limits).name,
        swivel_source=estimate.source,
        max_psi_std=None if estimate.std is None else float(estimate.std.max()),
        flagged=int(flagged.sum()),
        flagged_lines=tuple(int(i) + 2 for i in np.flatnonzero(flagged)[:20]),
    )
    write_joints(
        out,
        targets.t,
        q,
        extra=extra,
        inputs=input_records([targets_path]),
        attrs={"arm": arm.name, "limits": summary.limits, "swivel": estimate.source},
    )
    return summary


def forward(arm: Arm, joints_path: Path, out: Path, limits: str | None = None) -> int:
    """FK of a joint trajectory; write the task-space CSV with the swivel angle. Returns rows.

    Where the swivel angle is undefined (wrist on the vertical through the shoulder, e.g. the
    arm hanging straight) ``psi`` is written as 0.
    """
    t, q = read_joints(joints_path)
    try:
        check_joint_limits(q, arm.limits(limits))
    except MarseError as exc:
        raise _located(exc, joints_path, 0) from None
    pose = forward_kinematics(arm, q)
    psi = swivel_angle(pose.shoulder, pose.elbow, pose.wrist, undefined=0.0)
    write_targets(out, TaskTrajectory(t, pose.wrist, rotation_to_euler(pose.rotation), psi))
    return len(t)


def write_infinity(
    arm: Arm,
    out: Path,
    period: float,
    rate: float,
    as_published: bool = False,
    limits: str | None = None,
    swivel: str | None = None,
) -> TaskTrajectory:
    """Sample the infinity exercise (2.44) at ``rate`` Hz over one period, check it fits the
    joint limits, and write it as a target CSV with its swivel angle: the exercise's own fixed
    ψ, or the one a swivel model (``gp:FILE``, ``discomfort:FILE``, ``jacobian``) chooses."""
    base: InfinityExercise = INFINITY_AS_PUBLISHED if as_published else INFINITY_DEFAULT
    exercise = InfinityExercise(
        period=period, offset=base.offset, euler=base.euler, psi=base.psi, size=base.size
    )
    if rate <= 0:
        raise InputError("--rate must be positive")
    t = np.arange(round(period * rate) + 1) / rate
    targets = infinity_exercise(t, exercise)
    if swivel is not None:
        h = np.column_stack([targets.wrist, targets.euler])
        chosen = estimate_swivel(swivel, arm, h).psi
        targets = TaskTrajectory(targets.t, targets.wrist, targets.euler, chosen)
    try:
        task_to_joint(arm, targets, None, limits)
    except MarseError as exc:
        raise type(exc)(
            f"the infinity exercise at t = {t[exc.index]:.3f} s does not fit: {exc}"
        ) from None
    write_targets(out, targets)
    return targets


def _located(exc: MarseError, path: Path, offset: int) -> MarseError:
    """``exc`` located as ``file:line`` (CSV, one header line) or ``file: sample k`` (HDF5)."""
    index = offset + (exc.index or 0)
    if path.suffix.lower() in {".h5", ".hdf5"}:
        return type(exc)(f"{path}: sample {index}: {exc}", index=index)
    return type(exc)(f"{path}:{index + 2}: {exc}", index=index)
