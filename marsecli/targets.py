"""Task-space target CSVs as :class:`~marsecli.trajectories.TaskTrajectory`.

Columns ``t,wx,wy,wz,alpha,beta,gamma`` (s, m in the base frame, rad; Euler order of (3.24)),
optionally ``psi`` (rad) and any other columns, read and refused as every table is
(:func:`marsecli.io.tables.read_table`).
"""

from pathlib import Path

import numpy as np

from marsecli.io.tables import read_table, write_table
from marsecli.trajectories import TaskTrajectory

__all__ = ["TARGET_COLUMNS", "read_targets", "write_targets"]

TARGET_COLUMNS = ("t", "wx", "wy", "wz", "alpha", "beta", "gamma")


def read_targets(path: Path, swivel_column: str | None = None) -> TaskTrajectory:
    """Task-space targets from CSV; the swivel comes from ``swivel_column`` or else ``psi``."""
    required = list(TARGET_COLUMNS) + ([swivel_column] if swivel_column else [])
    table = read_table(path, required)
    column = swivel_column or ("psi" if "psi" in table else None)
    return TaskTrajectory(
        t=table["t"],
        wrist=np.column_stack([table["wx"], table["wy"], table["wz"]]),
        euler=np.column_stack([table["alpha"], table["beta"], table["gamma"]]),
        psi=table[column] if column else None,
    )


def write_targets(path: Path, targets: TaskTrajectory) -> None:
    """Write task-space targets as CSV (with ``psi`` when present)."""
    columns = {"t": targets.t}
    columns.update(zip(TARGET_COLUMNS[1:4], targets.wrist.T, strict=True))
    columns.update(zip(TARGET_COLUMNS[4:], targets.euler.T, strict=True))
    if targets.psi is not None:
        columns["psi"] = targets.psi
    write_table(path, columns)
