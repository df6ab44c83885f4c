"""Numeric CSV tables and joint trajectories, and their HDF5 twin.

Joint trajectories: ``t,q1,…,q7`` (rad), as CSV or as a ``JOINTS`` HDF5 artifact;
task-space targets are :mod:`marsecli.targets`, read with :func:`read_table`. Readers accept
``\\r\\n`` line ends and a UTF-8 byte-order mark, quoted fields and decimal commas
(:mod:`marsecli.io.csvtable`), and refuse, naming the file and line, a missing column, a
non-number, NaN or infinity, and times that do not increase.
"""

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.io.artifacts import Artifact, atomic_path, require, write_artifact
from marsecli.io.contracts import JOINTS
from marsecli.io.csvtable import read_csv
from marsecli.io.textout import text_file

__all__ = [
    "JOINT_COLUMNS",
    "read_joints",
    "read_table",
    "write_joints",
    "write_table",
]

JOINT_COLUMNS = ("t", *(f"q{i}" for i in range(1, 8)))


def read_table(path: Path, required: Sequence[str]) -> dict[str, NDArray[np.float64]]:
    """Read a numeric CSV with a header line; every column is returned as a float array."""
    path = Path(path)
    try:
        table = read_csv(path, header=True)
    except InputError as exc:
        if "empty file" not in str(exc):
            raise
        raise InputError(f"{path}:1: empty file; expected a header {','.join(required)}") from None
    header = list(table.header)
    if len(set(header)) != len(header):
        raise InputError(f"{path}:{table.header_line}: repeated column names in the header")
    missing = [name for name in required if name not in header]
    if missing:
        raise InputError(
            f"{path}:{table.header_line}: missing column(s) {', '.join(missing)}; the header "
            f"must include {','.join(required)}"
        )
    if not table.rows:
        raise InputError(f"{path}:{table.header_line + 1}: no data rows after the header")
    values = table.numbers(range(len(header)))
    columns = {name: values[:, k].copy() for k, name in enumerate(header)}
    if "t" in columns and np.any(np.diff(columns["t"]) <= 0):
        row = int(np.flatnonzero(np.diff(columns["t"]) <= 0)[0]) + 1
        raise InputError(f"{table.where(row)}: time does not increase (t must rise strictly)")
    return columns


def write_table(path: Path, columns: Mapping[str, NDArray]) -> None:
    """Write equal-length columns as CSV (17 significant digits), atomically."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[name], float) for name in names])
    with atomic_path(Path(path)) as tmp, text_file(tmp) as out:
        out.cells(names)
        out.numbers(data, "%.17g")


def _is_hdf5(path: Path) -> bool:
    return Path(path).suffix.lower() in {".h5", ".hdf5"}


def read_joints(path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Times ``(T,)`` s and joint angles ``(T, 7)`` rad from CSV or a ``JOINTS`` file."""
    if _is_hdf5(path):
        artifact = JOINTS.read(path)
        return require(artifact, "t"), require(artifact, "q", (7,))
    table = read_table(path, JOINT_COLUMNS)
    return table["t"], np.column_stack([table[f"q{i}"] for i in range(1, 8)])


def write_joints(
    path: Path,
    t: NDArray,
    q: NDArray,
    *,
    extra: Mapping[str, NDArray] | None = None,
    config: str = "",
    inputs: Sequence[Mapping[str, str]] = (),
    attrs: Mapping | None = None,
) -> None:
    """Write a joint trajectory as CSV, or as HDF5 with provenance when ``path`` ends in .h5.

    ``extra`` adds per-sample columns in radians (e.g. ``psi``, ``psi_std``)."""
    extra = dict(extra or {})
    if _is_hdf5(path):
        artifact = Artifact(
            schema=JOINTS.schema,
            data={"t": t, "q": q, **extra},
            units={"t": "s", "q": "rad", **{name: "rad" for name in extra}},
            attrs=attrs or {},
            config=config,
            inputs=inputs,
        )
        write_artifact(path, artifact)
    else:
        write_table(path, {"t": t, **{f"q{i + 1}": q[:, i] for i in range(7)}, **extra})
