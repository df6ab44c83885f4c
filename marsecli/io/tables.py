"""CSV tables of task-space targets and joint trajectories (SPEC §3), and their HDF5 twin.

Targets: columns ``t,wx,wy,wz,alpha,beta,gamma`` (s, m in the base frame, rad; Euler order of
(3.24)), optionally ``psi`` (rad) and any other columns. Joint trajectories: ``t,q1,…,q7`` (rad),
as CSV or as a ``marse.joints/1`` HDF5 artifact. Readers accept ``\\r\\n`` line ends and a UTF-8
byte-order mark, and refuse, naming the file and line, a missing column, a non-number, NaN or
infinity, and times that do not increase.
"""

import csv
import io
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.io.artifacts import Artifact, atomic_path, read_artifact, require, write_artifact
from marsecli.trajectories import TaskTrajectory

__all__ = [
    "JOINTS_SCHEMA",
    "JOINT_COLUMNS",
    "TARGET_COLUMNS",
    "read_joints",
    "read_table",
    "read_targets",
    "write_joints",
    "write_table",
    "write_targets",
]

TARGET_COLUMNS = ("t", "wx", "wy", "wz", "alpha", "beta", "gamma")
JOINT_COLUMNS = ("t", *(f"q{i}" for i in range(1, 8)))
JOINTS_SCHEMA = "marse.joints/1"


def read_table(path: Path, required: Sequence[str]) -> dict[str, NDArray[np.float64]]:
    """Read a numeric CSV with a header line; every column is returned as a float array."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text CSV file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder, not a CSV file") from None
    rows = list(csv.reader(io.StringIO(text)))
    while rows and not rows[-1]:
        rows.pop()
    if not rows:
        raise InputError(f"{path}: empty file; expected a header line {','.join(required)}")
    header = [name.strip() for name in rows[0]]
    if len(set(header)) != len(header):
        raise InputError(f"{path}: repeated column names in the header")
    missing = [name for name in required if name not in header]
    if missing:
        raise InputError(
            f"{path}: missing column(s) {', '.join(missing)}; the header must include "
            f"{','.join(required)}"
        )
    if len(rows) < 2:
        raise InputError(f"{path}: no data rows after the header")
    values = np.empty((len(rows) - 1, len(header)))
    for n, row in enumerate(rows[1:]):
        line = n + 2
        if len(row) != len(header):
            raise InputError(f"{path}: line {line} has {len(row)} fields, the header {len(header)}")
        try:
            values[n] = [float(x) for x in row]
        except ValueError:
            raise InputError(f"{path}: line {line} holds a value that is not a number") from None
    bad = ~np.isfinite(values)
    if bad.any():
        n, k = np.argwhere(bad)[0]
        raise InputError(f"{path}: line {n + 2}, column '{header[k]}' is NaN or infinite")
    table = {name: values[:, k].copy() for k, name in enumerate(header)}
    if "t" in table and np.any(np.diff(table["t"]) <= 0):
        n = int(np.flatnonzero(np.diff(table["t"]) <= 0)[0])
        raise InputError(f"{path}: line {n + 3}: time does not increase (t must rise strictly)")
    return table


def write_table(path: Path, columns: Mapping[str, NDArray]) -> None:
    """Write equal-length columns as CSV (17 significant digits), atomically."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[name], float) for name in names])
    with atomic_path(Path(path)) as tmp:
        np.savetxt(tmp, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")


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


def _is_hdf5(path: Path) -> bool:
    return Path(path).suffix.lower() in {".h5", ".hdf5"}


def read_joints(path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Times ``(T,)`` s and joint angles ``(T, 7)`` rad from CSV or a ``marse.joints/1`` file."""
    if _is_hdf5(path):
        artifact = read_artifact(path, JOINTS_SCHEMA)
        return require(artifact, "t"), require(artifact, "q", (7,))
    table = read_table(path, JOINT_COLUMNS)
    return table["t"], np.column_stack([table[f"q{i}"] for i in range(1, 8)])


def write_joints(
    path: Path,
    t: NDArray,
    q: NDArray,
    *,
    config: str = "",
    inputs: Sequence[Mapping[str, str]] = (),
    attrs: Mapping | None = None,
) -> None:
    """Write a joint trajectory as CSV, or as HDF5 with provenance when ``path`` ends in .h5."""
    if _is_hdf5(path):
        artifact = Artifact(
            schema=JOINTS_SCHEMA,
            data={"t": t, "q": q},
            units={"t": "s", "q": "rad"},
            attrs=attrs or {},
            config=config,
            inputs=inputs,
        )
        write_artifact(path, artifact)
    else:
        write_table(path, {"t": t, **{f"q{i + 1}": q[:, i] for i in range(7)}})
