"""A sweep's results: an append-only journal of finished rows while the sweep runs, and one
HDF5 table (``SWEEP``) built from it atomically (docs/files.md, the output layer).

The journal (``<table>.journal``, ``SWEEP_JOURNAL``) is JSON lines: the first line is the
sweep's header (its grid, what its results depend on, and their hash), every further line one
finished task's row. It is created whole (written beside, then renamed); each row is then
appended in one ``write`` and ``fsync``'ed before the task counts as done, so a run killed at
any byte leaves at most one torn last line, which :func:`read_journal` drops and counts. The
HDF5 file is never open for writing while the sweep runs: it is (re)built from the rows at the
end, as a new file renamed over the old one, after which the journal is removed.

Table columns (one dataset each, all of one length, in the grid's order): ``task`` (the task's
key), ``controller``, ``trajectory``, ``subject``, ``error`` (empty when the task ran) as
strings; ``seed``, ``violation_steps`` and ``interventions`` (the supervisor's events; -1 where
the task failed) as integers; ``mean_rms_rad``, ``chattering_index``, ``stop_s`` (the protective
stop, NaN for none) and ``elapsed_s`` as floats; ``rms_rad`` (n, 7). Attributes: ``schema``,
``marse_version``, ``simulated``, ``grid`` (JSON), ``config_text``, ``config_hash`` and
``depends`` (JSON: the hashes of what the results depend on).
"""

import contextlib
import fcntl
import json
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from marsecli import __version__
from marsecli.errors import InputError, SchemaError
from marsecli.io.contracts import SWEEP, SWEEP_JOURNAL
from marsecli.io.hdf5_file import new_hdf5
from marsecli.io.inputs import open_hdf5
from marsecli.io.jsontext import loads
from marsecli.io.outputs import OutputError, atomic_path, file_named, sync, write_error
from marsecli.io.series import N_JOINTS
from marsecli.io.signals import held_signals

__all__ = [
    "ROW_FIELDS",
    "SweepJournal",
    "SweepRow",
    "SweepTable",
    "is_journal",
    "journal_path",
    "plain_row",
    "read_journal",
]


def _column(kind: type, units: str | None = None) -> Any:
    """A column's field: its numbers' type (``str`` for text) and its unit (None for text)."""
    return field(metadata={"kind": kind, "units": units})


@dataclass(frozen=True)
class SweepRow:
    """The columns of one row of a sweep's table, journal and table alike: each field's
    metadata says its kind and its unit (text has none); ``rms_rad`` holds seven values."""

    task: str = _column(str)
    controller: str = _column(str)
    trajectory: str = _column(str)
    subject: str = _column(str)
    error: str = _column(str)
    seed: int = _column(np.int64, "1")
    violation_steps: int = _column(np.int64, "1")
    interventions: int = _column(np.int64, "1")
    mean_rms_rad: float = _column(np.float64, "rad")
    chattering_index: float = _column(np.float64, "1")
    stop_s: float = _column(np.float64, "s")
    elapsed_s: float = _column(np.float64, "s")
    rms_rad: tuple[float, ...] = _column(np.float64, "rad")


_KINDS = {f.name: f.metadata["kind"] for f in fields(SweepRow)}
_STRINGS = tuple(name for name, kind in _KINDS.items() if kind is str)
_NUMBERS = {name: kind for name, kind in _KINDS.items() if kind is not str and name != "rms_rad"}
#: The fields of one row, journal and table alike.
ROW_FIELDS = tuple(_KINDS)


def journal_path(table: Path) -> Path:
    """The journal beside the sweep table ``table``."""
    table = file_named(table)
    return table.with_name(f"{table.name}.journal")


def plain_row(row: dict) -> dict:
    """``row`` with JSON's own types (ints, floats, strings, a list of seven floats)."""
    out = {name: str(row[name]) for name in _STRINGS}
    for name, dtype in _NUMBERS.items():
        out[name] = int(row[name]) if dtype is np.int64 else float(row[name])
    rms = [float(v) for v in np.asarray(row["rms_rad"], float).ravel()]
    if len(rms) != N_JOINTS:
        raise ValueError(f"a sweep row has seven rms_rad values, not {len(rms)}")
    out["rms_rad"] = rms
    return out


def _check_row(row: object) -> bool:
    if not isinstance(row, dict) or set(row) != set(ROW_FIELDS):
        return False
    if not all(isinstance(row[name], str) for name in _STRINGS):
        return False
    ints = [name for name, kind in _NUMBERS.items() if kind is np.int64]
    if not all(isinstance(row[n], int) and not isinstance(row[n], bool) for n in ints):
        return False
    floats = [row[n] for n in _NUMBERS if n not in ints] + list(row["rms_rad"])
    return len(row["rms_rad"]) == N_JOINTS and all(isinstance(v, int | float) for v in floats)


def _is_header(line: object) -> bool:
    return isinstance(line, dict) and line.get("schema") == SWEEP_JOURNAL.schema


def is_journal(path: Path) -> bool:
    """Whether the file ``path`` begins with a sweep journal's header (marse wrote it), however
    damaged its rows are."""
    with contextlib.suppress(OSError, ValueError):
        with open(path, "rb") as handle:
            return _is_header(loads(handle.readline(1 << 24)))
    return False


def read_journal(path: Path) -> tuple[dict, list[dict], int]:
    """The header, the rows (in the order they were written) and the number of torn lines
    dropped (0 or 1: the last line of a run killed while writing it) of the journal ``path``.

    A damaged line anywhere else, or a damaged header, is refused: that is not a kill's doing.
    """
    path = Path(path)
    data = path.read_bytes()
    lines = data.split(b"\n")
    torn = 0
    if lines[-1] != b"":  # no newline at the end: the last write was cut short
        torn = 1
    lines = lines[:-1]
    parsed = []
    for number, line in enumerate(lines, start=1):
        try:
            parsed.append(loads(line, allow_nan=True))
        except (json.JSONDecodeError, UnicodeDecodeError):
            if number == 1:  # no header: not a journal
                break
            raise InputError(
                f"{path}: line {number} is damaged (not one JSON row)", remedy="restart"
            ) from None
    if not parsed or not _is_header(parsed[0]):
        raise SchemaError(
            f"{path}: not a {SWEEP_JOURNAL.schema} journal, so marse did not write it and keeps "
            "it; move it away or give another --out"
        )
    for number, row in enumerate(parsed[1:], start=2):
        if not _check_row(row):
            raise InputError(f"{path}: line {number} is not a sweep row", remedy="restart")
    return parsed[0], parsed[1:], torn


class SweepJournal:
    """The journal ``path`` written anew with ``header`` and ``rows`` (atomically: the old one
    stays until the new one is complete), then held open, locked, to append finished rows.

    A journal another running sweep holds is refused, so two runs never write one table.
    """

    def __init__(self, path: Path, header: dict, rows: Iterable[dict], *, shown: Path) -> None:
        self.path = Path(path)
        self.shown = Path(shown)
        self.fd = -1
        held = _lock(self.path, self.shown)  # a running sweep's journal is not replaced
        try:
            lines = [json.dumps(header)] + [json.dumps(plain_row(r)) for r in rows]
            with atomic_path(self.path, now=True) as tmp:  # appended to from now on
                with open(tmp, "w") as stream:
                    stream.write("\n".join(lines) + "\n")
                    stream.flush()
                    os.fsync(stream.fileno())
            _fsync_folder(self.path.parent)
            self.fd = _lock(self.path, self.shown, create=False)
        finally:
            if held >= 0:
                os.close(held)

    def append(self, row: dict) -> dict:
        """Append one finished row (made plain) and make it durable before returning it."""
        row = plain_row(row)
        line = (json.dumps(row) + "\n").encode()
        try:
            with held_signals():  # never torn by Ctrl-C
                view = memoryview(line)
                while view:
                    view = view[os.write(self.fd, view) :]
                os.fsync(self.fd)
        except OSError as exc:
            raise write_error(exc, self.shown) from None
        return row

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1

    def remove(self) -> None:
        """Remove the journal (its rows are in the table now)."""
        self.close()
        self.path.unlink(missing_ok=True)


def _lock(path: Path, shown: Path, *, create: bool = True) -> int:
    """An fd of ``path`` holding its exclusive lock (-1 if the file does not exist and
    ``create`` is true); refuse if another process holds it."""
    while True:
        try:
            fd = os.open(path, os.O_WRONLY | os.O_APPEND)
        except FileNotFoundError:
            if create:
                return -1
            raise
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputError(
                f"{shown}: another marse sweep is writing this table now; wait for it to end",
                remedy="out",
            ) from None
        with contextlib.suppress(FileNotFoundError):
            if os.stat(path).st_ino == os.fstat(fd).st_ino:
                return fd
        os.close(fd)  # replaced meanwhile: lock the new one


def _fsync_folder(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@dataclass(frozen=True)
class SweepTable:
    """A sweep's table (``SWEEP``): its ``rows`` (:func:`plain_row`) in the grid's order and
    its ``attrs`` (``grid``, ``config_text``, ``config_hash``, ``depends``: JSON text, or
    strings as they are), with :meth:`write` and :meth:`read` the only way to the file."""

    rows: list[dict]
    attrs: Mapping[str, Any] = field(default_factory=dict)

    @property
    def columns(self) -> dict[str, Any]:
        """Every column: text as lists, numbers as arrays of their kind, ``rms_rad`` (n, 7)."""
        columns: dict[str, Any] = {name: [r[name] for r in self.rows] for name in _STRINGS}
        for name, dtype in _NUMBERS.items():
            columns[name] = np.array([r[name] for r in self.rows], dtype)
        rms = np.array([r["rms_rad"] for r in self.rows], float)
        columns["rms_rad"] = rms.reshape(len(self.rows), N_JOINTS)
        return columns

    def write(self, path: Path) -> None:
        """The table into the new file ``path`` (a temporary one of the output layer,
        :func:`~marsecli.io.outputs.atomic_path`, renamed over the table when complete),
        flushed to disk; ``attrs`` values are stored as JSON (strings as they are)."""
        columns = self.columns
        with new_hdf5(path) as h5:
            h5.attrs["schema"] = SWEEP.schema
            h5.attrs["marse_version"] = __version__
            h5.attrs["simulated"] = True
            for key, value in self.attrs.items():
                h5.attrs[key] = value if isinstance(value, str) else json.dumps(value)
            for name in _STRINGS:
                h5.create_dataset(name, data=columns[name], dtype=h5py.string_dtype())
            for name in (*_NUMBERS, "rms_rad"):
                h5.create_dataset(name, data=columns[name])
            for f in fields(SweepRow):
                if f.metadata["units"] is not None:
                    h5[f.name].attrs["units"] = f.metadata["units"]
        sync(path)

    @classmethod
    def read(cls, path: Path) -> "SweepTable":
        """The table at ``path``, read through the checked opener
        (:func:`~marsecli.io.inputs.open_hdf5`: nothing kept outside the file)."""
        path = Path(path)
        with open_hdf5(path) as h5:
            if h5.attrs.get("schema") != SWEEP.schema:
                raise SchemaError(f"{path}: not a {SWEEP.schema} table")
            columns = {name: h5[name][()] for name in ROW_FIELDS}
            attrs = {k: h5.attrs[k] for k in h5.attrs}
        for name in _STRINGS:
            columns[name] = [v.decode() if isinstance(v, bytes) else v for v in columns[name]]
        n = len(columns["task"])
        rows = [plain_row({name: columns[name][k] for name in ROW_FIELDS}) for k in range(n)]
        return cls(rows, attrs)
