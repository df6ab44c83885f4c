"""A sweep's results as one HDF5 table (``marse.sweep/1``), written row by row as tasks finish
and flushed after each, so an interrupted sweep keeps what it finished and resumes from it.

Columns (one dataset each, all of one length): ``task`` (the task's key), ``controller``,
``trajectory``, ``subject``, ``error`` (empty when the task ran) as strings; ``seed`` and
``violation_steps`` as integers; ``mean_rms_rad``, ``chattering_index``, ``elapsed_s`` as floats;
``rms_rad`` (n, 7). The grid, the config and the marse version are attributes.
"""

import json
from pathlib import Path

import h5py
import numpy as np

from marsecli import __version__
from marsecli.errors import InputError, SchemaError

__all__ = ["SWEEP_SCHEMA", "SweepTable", "read_sweep"]

SWEEP_SCHEMA = "marse.sweep/1"
_STRINGS = ("task", "controller", "trajectory", "subject", "error")
_NUMBERS = {
    "seed": np.int64,
    "violation_steps": np.int64,
    "mean_rms_rad": np.float64,
    "chattering_index": np.float64,
    "elapsed_s": np.float64,
}


class SweepTable:
    """The table at ``path``, created with ``attrs`` if it does not exist, else opened to go
    on; a file of another sweep (other ``attrs["grid"]``) is refused."""

    def __init__(self, path: Path, attrs: dict) -> None:
        self.path = Path(path)
        fresh = not self.path.exists()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.h5 = h5py.File(self.path, "a")
        except OSError as exc:
            raise InputError(f"{self.path}: cannot open as a sweep table ({exc})") from None
        if fresh:
            self.h5.attrs["schema"] = SWEEP_SCHEMA
            self.h5.attrs["marse_version"] = __version__
            self.h5.attrs["simulated"] = True
            for key, value in attrs.items():
                self.h5.attrs[key] = json.dumps(value)
            text = h5py.string_dtype()
            for name in _STRINGS:
                self.h5.create_dataset(name, (0,), text, maxshape=(None,), chunks=(64,))
            for name, dtype in _NUMBERS.items():
                self.h5.create_dataset(name, (0,), dtype, maxshape=(None,), chunks=(64,))
            self.h5.create_dataset("rms_rad", (0, 7), float, maxshape=(None, 7), chunks=(64, 7))
            self.h5.flush()
        elif self.h5.attrs.get("schema") != SWEEP_SCHEMA:
            self.h5.close()
            raise SchemaError(f"{self.path}: not a {SWEEP_SCHEMA} table")
        elif json.loads(self.h5.attrs["grid"]) != attrs["grid"]:
            self.h5.close()
            raise InputError(
                f"{self.path} holds another sweep's grid: give a new --out, or the same grid"
            )

    def done(self) -> set[str]:
        """The keys of the tasks already in the table."""
        return {t.decode() if isinstance(t, bytes) else t for t in self.h5["task"][()]}

    def append(self, row: dict) -> None:
        """One finished task's row, flushed to disk."""
        n = len(self.h5["task"])
        for name in (*_STRINGS, *_NUMBERS, "rms_rad"):
            dataset = self.h5[name]
            dataset.resize(n + 1, axis=0)
            dataset[n] = row[name]
        self.h5.flush()

    def close(self) -> None:
        self.h5.close()


def read_sweep(path: Path) -> dict:
    """Every column of a sweep table (strings decoded) and its attributes."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    with h5py.File(path, "r") as h5:
        if h5.attrs.get("schema") != SWEEP_SCHEMA:
            raise SchemaError(f"{path}: not a {SWEEP_SCHEMA} table")
        columns = {name: h5[name][()] for name in (*_STRINGS, *_NUMBERS, "rms_rad")}
        for name in _STRINGS:
            columns[name] = [v.decode() if isinstance(v, bytes) else v for v in columns[name]]
        attrs = {k: h5.attrs[k] for k in h5.attrs}
    return {"columns": columns, "attrs": attrs}
