"""One Myo armband's files → its raw streams: EMG as written (int8 counts, file order) and the
IMU (unit quaternion x, y, z, w; accelerometer g; gyroscope deg/s), each on its sample clock
(:mod:`marsecli.ingest.myo_clock`), read through each file's layout description (the columns
of its ``[myo]`` table, its ``[time]``). Values are refused with ``file:line``, the column and
the value: EMG that is not whole int8 counts, quaternion norms off 1 by more than
:data:`QUATERNION_TOLERANCE`. myo_raw writes its IMU in raw int16 (quaternion ×16384,
accelerometer ×2048 per g, gyroscope ×16 per deg/s): ``imu_scale = "auto"`` tells raw from
scaled by the quaternion's norm (16384 or 1), and the stream's notes say which. The columns of
a file that its layout does not read are named in the notes."""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.ingest.layout import Column, fold
from marsecli.ingest.myo_clock import UNIT_SECONDS, SampleClock, sample_clock, stamp_seconds
from marsecli.ingest.myo_held import Hold, find_hold
from marsecli.ingest.myo_layouts import MyoFile
from marsecli.io.csvtable import CsvTable, read_csv
from marsecli.settings import did_you_mean

__all__ = [
    "EMG_RATE",
    "IMU_RATE",
    "QUATERNION_TOLERANCE",
    "ArmbandStream",
    "read_armband_files",
    "read_emg",
    "read_imu",
]

EMG_RATE, IMU_RATE = 200.0, 50.0
#: Largest |‖q‖ − 1| of a float quaternion (the SDK streams normalised floats; 0.01 is far above
#: float and int16 quantisation error).
QUATERNION_TOLERANCE = 0.01
_RAW_SCALE = {"quat": 16384.0, "accel": 2048.0, "gyro": 16.0}  # myo_raw's int16 → 1, g, deg/s


@dataclass(frozen=True)
class ArmbandStream:
    """One armband: raw EMG ``(N, 8)`` (int8 counts, as written, in file order) on
    ``emg_clock``; unit quaternions ``(M, 4)`` (x, y, z, w) on ``imu_clock``; accelerometer (g)
    and gyroscope (deg/s) ``(K, 3)`` on their clocks, where recorded; the EMG file's label per
    row (``row_labels``, with its layout's ``label_names``) where it has a label column, and
    whether each file holds one gesture (``gesture_per_file``)."""

    emg: NDArray[np.float64]
    emg_clock: SampleClock
    quat: NDArray[np.float64] | None
    imu_clock: SampleClock | None
    accel: tuple[SampleClock, NDArray] | None
    gyro: tuple[SampleClock, NDArray] | None
    layout: str
    files: tuple[Path, ...]
    notes: tuple[str, ...] = ()
    meta: dict[str, str] = field(default_factory=dict)
    row_labels: list[str] | None = None
    label_names: dict[str, str] = field(default_factory=dict)
    gesture_per_file: bool = False

    @property
    def emg_t(self) -> NDArray[np.float64]:
        return self.emg_clock.t


def _table(f: MyoFile) -> CsvTable:
    header = f.spec.text.header_rows != 0
    table = read_csv(f.path, header=header, text=f.spec.text)
    if header and tuple(fold(h) for h in table.header) != tuple(fold(h) for h in f.header):
        raise InputError(f"{f.path}:{table.header_line}: the header changed while reading")
    if not len(table.rows):
        raise InputError(f"{table.where()}: no data rows after the header")
    return table


def _column(table: CsvTable, ref: Column, f: MyoFile) -> int:
    """The 0-based column of a layout's reference (a header name, or a number from 1)."""
    if isinstance(ref, int):
        if ref > table.width:
            raise InputError(
                f"{table.where()}: column {ref} of layout {f.spec.name} is beyond the file's "
                f"{table.width} fields"
            )
        return ref - 1
    folded = [fold(h) for h in table.header]
    if fold(ref) not in folded:
        raise InputError(
            f"{f.path}:{max(table.header_line, 1)}: no column '{ref}' (layout {f.spec.name})"
            + did_you_mean(ref, table.header)
        )
    return folded.index(fold(ref))


def _said(table: CsvTable, used: set[int]) -> list[str]:
    """The notes on a file: what the reader mended to read it, the columns not read."""
    rest = [table.name(c) for c in range(table.width) if c not in used]
    notes = [f"{table.path.name}: {table.recovered}"] if table.recovered else []
    return notes + ([f"{table.path.name}: columns not read: {', '.join(rest)}"] if rest else [])


def _written_stamps(table: CsvTable, f: MyoFile) -> NDArray | None:
    """The time column's numbers as written, parsed once (None: the layout has none)."""
    ref = f.spec.time.column
    return None if ref is None else table.numbers([_column(table, ref, f)])[:, 0]


def _held(f: MyoFile, values: NDArray, written: NDArray | None, rate: float) -> Hold | None:
    """The sample-and-hold of a file with a time column (``written``) in a stated unit
    (:mod:`marsecli.ingest.myo_held`), or None."""
    unit = f.spec.time.unit
    if written is None or unit not in UNIT_SECONDS or f.spec.device_spec.samples_per_row != 1:
        return None
    return find_hold(values, written * UNIT_SECONDS[unit], rate)


def _stamps(
    table: CsvTable,
    f: MyoFile,
    rate: float,
    per_row: int = 1,
    written: NDArray | None = None,
    lines: NDArray | None = None,
) -> tuple[NDArray, int | None, str]:
    """Sample times from the time column (s) and its unit, or the index at ``rate`` when the
    layout has no time column (``[time] rate``). With ``per_row`` samples on each row, a row's
    stamp is its first sample's and the others follow at ``rate``; ``written``: the column
    already parsed, and ``lines`` its rows' lines (both cut to a hold's real samples; default
    the table's)."""
    ref = f.spec.time.column
    if ref is None:
        return np.arange(len(table.rows) * per_row) / rate, None, ""
    column = _column(table, ref, f)
    stamps = table.numbers([column])[:, 0] if written is None else written
    lines = table.lines if lines is None else lines
    seconds, unit = stamp_seconds(
        table.path,
        stamps,
        lines,
        rate / per_row,
        f.spec.time.unit,
        table.name(column),
        run=max(1, 20 // per_row),
    )
    if per_row > 1:
        seconds = (seconds[:, None] + np.arange(per_row) / rate).ravel()
    return seconds, column, unit


def read_emg(f: MyoFile, max_gap: float = 1.0) -> tuple[NDArray, SampleClock, dict, dict]:
    """Raw EMG ``(N, 8)`` of an EMG file, its clock, its comment meta (synthetic files say
    their generator and seed there), and ``extra``: its ``labels`` per row (None without a
    label column) and ``notes``; refuse values that are not int8."""
    spec = f.spec.device_spec
    table = _table(f)
    columns = [_column(table, ref, f) for ref in spec.emg_columns()]
    written = table.numbers(columns)
    values = written / spec.emg_scale
    if spec.emg_scale != 1.0:  # 1e-05 / 1e-05 is 1 within rounding: a whole count
        near = np.abs(values - np.rint(values)) < 1e-6
        values = np.where(near, np.rint(values), values)
    bad = np.argwhere((values < -128) | (values > 127) | (values != np.rint(values)))
    if len(bad):
        row, col = bad[0]
        hint = (
            "; myo_raw's smoothed EMG mode writes such values: record raw EMG"
            if f.layout == "myo-raw"
            else f" (layout {f.spec.name}: its columns {', '.join(map(str, spec.emg_columns()))}"
            + (f", divided by emg_scale {spec.emg_scale:g})" if spec.emg_scale != 1 else ")")
        )
        raise InputError(
            f"{table.where(int(row))}: column {table.name(columns[col])}: "
            f"{written[row, col]:g} is not raw EMG (whole counts in -128…127){hint}"
        )
    per_row = spec.samples_per_row
    values = values.reshape(-1, 8)
    used = set(columns)
    index = None
    if spec.index is not None:
        used.add(at := _column(table, spec.index, f))
        index = table.numbers([at])[:, 0]
    labels = None
    if spec.label is not None:
        used.add(at := _column(table, spec.label, f))
        labels = [v for v in table.text(at) for _ in range(per_row)]
    rate = f.spec.time.rate or EMG_RATE
    lines = table.lines if per_row == 1 else np.repeat(table.lines, per_row)
    notes = []
    written = _written_stamps(table, f)
    hold = _held(f, values, written, rate)
    if hold is not None:  # one sample a row: the real samples' rows, cut once
        keep = hold.keep
        values, lines, written = values[keep], lines[keep], written[keep]
        if labels is not None:
            labels = [v for v, k in zip(labels, keep, strict=True) if k]
        if index is not None:
            index = index[keep]
        notes.append(hold.note(table.path.name))
        rate = hold.rate
    held_lines = None if hold is None else lines
    stamps, time_column, unit = _stamps(table, f, rate, per_row, written, held_lines)
    used |= {time_column} - {None}
    clock = sample_clock(
        stamps,
        rate,
        stream="EMG",
        lines=lines,
        path=f.path,
        index=index,
        max_gap=max_gap,
        unit=unit,
    )
    notes += _said(table, used)
    return values, clock, table.meta(), {"labels": labels, "notes": notes}


def _imu_columns(f: MyoFile) -> dict[str, tuple[Column, ...]]:
    spec = f.spec.device_spec
    named = {"quat": spec.quaternion, "accel": spec.accelerometer, "gyro": spec.gyroscope}
    wanted = {
        "orientation": ("quat",),
        "imu": ("quat", "accel", "gyro"),
        "accelerometer": ("accel",),
        "gyro": ("gyro",),
    }[f.stream]
    return {k: named[k] for k in wanted if named[k] is not None}


def read_imu(f: MyoFile) -> tuple[SampleClock, dict[str, NDArray], str]:
    """An IMU file's clock and its ``quat`` (x, y, z, w), ``accel`` (g), ``gyro`` (deg/s) (those
    it holds), and notes on the units (raw int16 or already scaled) and on the quaternions'
    renormalisation to unit norm, with its largest change to a component."""
    table = _table(f)
    names = _imu_columns(f)
    out, notes, used = {}, [], set()
    for quantity, cols in names.items():
        columns = [_column(table, c, f) for c in cols]
        used |= set(columns)
        out[quantity] = table.numbers(columns)
    scale = f.spec.device_spec.imu_scale
    if "quat" in out:
        norm = np.linalg.norm(out["quat"], axis=1)
        raw = scale == "raw" or (
            scale == "auto" and abs(np.median(norm) / _RAW_SCALE["quat"] - 1) < 0.05
        )
        if raw:
            out = {k: v / _RAW_SCALE[k] for k, v in out.items()}
            norm = norm / _RAW_SCALE["quat"]
            notes.append(
                "IMU in raw int16 (quaternion /16384, accelerometer /2048 g, gyro /16 deg/s)"
            )
        elif scale == "auto":
            notes.append("IMU already scaled (quaternion norm 1)")
        bad = np.flatnonzero(np.abs(norm - 1.0) > QUATERNION_TOLERANCE)
        if len(bad):
            k = int(bad[0])
            raise InputError(
                f"{table.where(k)}: quaternion norm {norm[k]:.4f} is not 1 (columns "
                f"{','.join(map(str, names['quat']))}, tolerance {QUATERNION_TOLERANCE}); the "
                "file is corrupt or not an orientation stream"
            )
        unit = out["quat"] / norm[:, None]
        change = float(np.abs(unit - out["quat"]).max())
        if change > 0:
            notes.append(
                f"{f.path.name}: quaternions renormalised to unit norm (largest change to a "
                f"component {change:.2g}; norms {norm.min():.6f}-{norm.max():.6f})"
            )
        out["quat"] = unit
    elif scale == "raw":
        out = {k: v / _RAW_SCALE[k] for k, v in out.items()}
    rate = f.spec.time.rate or IMU_RATE
    stamps, time_column, unit = _stamps(table, f, rate)
    used |= {time_column} - {None}
    clock = sample_clock(
        stamps, rate, stream="IMU", lines=table.lines, path=f.path, max_gap=np.inf, unit=unit
    )
    notes += _said(table, used)
    return clock, out, "; ".join(notes)


def read_armband_files(files: dict[str, MyoFile], where: str, max_gap: float) -> ArmbandStream:
    if "emg" not in files:
        raise InputError(f"{where}: no EMG file in this armband folder")
    emg_file = files["emg"]
    emg, emg_clock, meta, extra = read_emg(emg_file, max_gap)
    read = [emg_file.path]
    quat = imu_clock = accel = gyro = None
    notes = []
    for stream in ("orientation", "imu"):
        if stream in files:
            imu_clock, values, note = read_imu(files[stream])
            read.append(files[stream].path)
            quat = values["quat"]
            if "accel" in values:
                accel = (imu_clock, values["accel"])
            if "gyro" in values:
                gyro = (imu_clock, values["gyro"])
            notes += [note] if note else []
    for stream, key in (("accelerometer", "accel"), ("gyro", "gyro")):
        if stream in files:
            clock, values, note = read_imu(files[stream])
            read.append(files[stream].path)
            if key == "accel":
                accel = (clock, values[key])
            else:
                gyro = (clock, values[key])
            notes += [note] if note else []
    notes += extra["notes"]
    spec = emg_file.spec.device_spec
    return ArmbandStream(
        emg,
        emg_clock,
        quat,
        imu_clock,
        accel,
        gyro,
        emg_file.layout,
        tuple(read),
        tuple(notes),
        meta,
        extra["labels"],
        dict(spec.labels),
        spec.gesture == "name",
    )
