"""One Myo armband's files → its raw streams: EMG as written (int8 counts, file order) and the
IMU (unit quaternion x, y, z, w; accelerometer g; gyroscope deg/s), each on its sample clock
(:mod:`marsecli.ingest.myo_clock`). Values are refused with ``file:line``, the column and the
value: EMG that is not whole int8 counts, quaternion norms off 1 by more than
:data:`QUATERNION_TOLERANCE`. myo_raw writes its IMU in raw int16 (quaternion ×16384,
accelerometer ×2048 per g, gyroscope ×16 per deg/s); whether a file is raw or already scaled is
told from the quaternion's norm (16384 or 1) and said in the stream's notes."""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.ingest.myo_clock import SampleClock, sample_clock, stamp_seconds
from marsecli.ingest.myo_layouts import EMG8, MyoFile
from marsecli.io.csvtable import CsvTable, read_csv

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
    and gyroscope (deg/s) ``(K, 3)`` on their clocks, where recorded."""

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

    @property
    def emg_t(self) -> NDArray[np.float64]:
        return self.emg_clock.t


def _table(f: MyoFile) -> CsvTable:
    table = read_csv(f.path, header=True)
    if tuple(h.lower() for h in table.header) != tuple(h for h in f.header if h):
        raise InputError(f"{f.path}:{table.header_line}: the header changed while reading")
    if not len(table.rows):
        raise InputError(f"{table.where()}: no data rows after the header")
    return table


def _stamps(table: CsvTable, rate: float) -> NDArray:
    column = table.column("timestamp")
    stamps = table.numbers([column])[:, 0]
    return stamp_seconds(table.path, stamps, table.lines, rate)[0]


def read_emg(f: MyoFile, max_gap: float = 1.0) -> tuple[NDArray, SampleClock, dict]:
    """Raw EMG ``(N, 8)`` of an EMG file, its clock and its comment meta (synthetic files say
    their generator and seed there); refuse values that are not int8."""
    table = _table(f)
    names = [str(i) for i in range(8)] if f.layout == "myo-python" else list(EMG8)
    columns = [table.column(n) for n in names]
    values = table.numbers(columns)
    bad = np.argwhere((values < -128) | (values > 127) | (values != np.rint(values)))
    if len(bad):
        row, col = bad[0]
        hint = (
            "; myo_raw's smoothed EMG mode writes such values: record raw EMG"
            if f.layout == "myo-raw"
            else ""
        )
        raise InputError(
            f"{table.where(int(row))}: column {table.name(columns[col])}: {values[row, col]:g} "
            f"is not raw EMG (whole counts in -128…127){hint}"
        )
    index = table.numbers([table.column("index")])[:, 0] if f.layout == "myo-python" else None
    clock = sample_clock(
        _stamps(table, EMG_RATE),
        EMG_RATE,
        stream="EMG",
        lines=table.lines,
        path=f.path,
        index=index,
        max_gap=max_gap,
    )
    return values, clock, table.meta()


def read_imu(f: MyoFile) -> tuple[SampleClock, dict[str, NDArray], str]:
    """An IMU file's clock and its ``quat`` (x, y, z, w), ``accel`` (g), ``gyro`` (deg/s) (those
    it holds), and notes on the units (myo_raw: raw int16 or already scaled) and on the
    quaternions' renormalisation to unit norm, with its largest change to a component."""
    table = _table(f)
    names = {
        "myo-raw": {
            "quat": ("ori_x", "ori_y", "ori_z", "ori_w"),
            "accel": ("accel_1", "accel_2", "accel_3"),
            "gyro": ("gyro_1", "gyro_2", "gyro_3"),
        },
        "myo-python": {
            "quat": tuple(f"orientation_{c}" for c in "xyzw"),
            "accel": tuple(f"acceleration_{c}" for c in "xyz"),
            "gyro": tuple(f"gyroscope_{c}" for c in "xyz"),
        },
    }.get(f.layout)
    if names is None:  # Myo Data Capture: one quantity per file, order from the header
        names = {"quat": tuple("xyzw")} if f.stream == "orientation" else {f.stream: tuple("xyz")}
    out, notes = {}, []
    for quantity, cols in names.items():
        columns = [table.column(c) for c in cols]
        out[quantity] = table.numbers(columns)
    if "quat" in out:
        norm = np.linalg.norm(out["quat"], axis=1)
        raw = f.layout == "myo-raw" and abs(np.median(norm) / _RAW_SCALE["quat"] - 1) < 0.05
        if raw:
            out = {k: v / _RAW_SCALE[k] for k, v in out.items()}
            norm = norm / _RAW_SCALE["quat"]
            notes.append(
                "IMU in raw int16 (quaternion /16384, accelerometer /2048 g, gyro /16 deg/s)"
            )
        elif f.layout == "myo-raw":
            notes.append("IMU already scaled (quaternion norm 1)")
        bad = np.flatnonzero(np.abs(norm - 1.0) > QUATERNION_TOLERANCE)
        if len(bad):
            k = int(bad[0])
            raise InputError(
                f"{table.where(k)}: quaternion norm {norm[k]:.4f} is not 1 (columns "
                f"{','.join(names['quat'])}, tolerance {QUATERNION_TOLERANCE}); the file is "
                "corrupt or not an orientation stream"
            )
        unit = out["quat"] / norm[:, None]
        change = float(np.abs(unit - out["quat"]).max())
        if change > 0:
            notes.append(
                f"{f.path.name}: quaternions renormalised to unit norm (largest change to a "
                f"component {change:.2g}; norms {norm.min():.6f}-{norm.max():.6f})"
            )
        out["quat"] = unit
    clock = sample_clock(
        _stamps(table, IMU_RATE),
        IMU_RATE,
        stream="IMU",
        lines=table.lines,
        path=f.path,
        max_gap=np.inf,
    )
    return clock, out, "; ".join(notes)


def read_armband_files(files: dict[str, MyoFile], where: str, max_gap: float) -> ArmbandStream:
    if "emg" not in files:
        raise InputError(f"{where}: no EMG file in this armband folder")
    emg, emg_clock, meta = read_emg(files["emg"], max_gap)
    read = [files["emg"].path]
    quat = imu_clock = accel = gyro = None
    notes = []
    for stream in ("orientation", "imu"):
        if stream in files:
            imu_clock, values, note = read_imu(files[stream])
            read.append(files[stream].path)
            quat = values["quat"]
            if "accel" in values:
                accel, gyro = (imu_clock, values["accel"]), (imu_clock, values["gyro"])
            notes += [note] if note else []
    for stream in ("accelerometer", "gyro"):
        if stream in files:
            clock, values, _ = read_imu(files[stream])
            read.append(files[stream].path)
            if stream == "accelerometer":
                accel = (clock, values["accelerometer"])
            else:
                gyro = (clock, values["gyro"])
    return ArmbandStream(
        emg,
        emg_clock,
        quat,
        imu_clock,
        accel,
        gyro,
        files["emg"].layout,
        tuple(read),
        tuple(notes),
        meta,
    )
