"""Two-armband Myo sessions → EMG windows, features and labels, and IMU orientations (chapter 5).

A session is a folder with one sub-folder per armband, ``upperarm/`` and ``forearm/``, each in
either layout of FORMATS.md (recognised from the headers, never from file names alone):

* Myo Data Capture: ``emg-*.csv`` (``timestamp,emg1…emg8``) and ``orientation-*.csv``
  (``timestamp,x,y,z,w``), optional ``accelerometer-*.csv`` and ``gyro-*.csv``;
* myo_raw: ``timestamp,emg1…emg8[,moving]`` and
  ``timestamp,ori_w,ori_x,ori_y,ori_z,accel_1…3,gyro_1…3``.

and, for classifier training, ``labels.csv`` (``start_us,end_us,movement``) at its root. Lines
starting with ``#`` are comments. The quaternion's component order is read from the header.

Timestamps are converted to seconds from their spacing (µs in the Myo SDK; ms or s accepted, as
some recorders write them). EMG samples that share a timestamp (the SDK delivers them in pairs)
are spread back over the preceding sample periods. Both armbands are then put on one clock: EMG
linearly interpolated at 200 Hz and orientations slerped at 50 Hz over the time both cover.

Checks, each refused with ``file:line``: EMG values outside the int8 range, quaternions whose
norm differs from 1 by more than 0.01 (the SDK streams normalised floats; 0.01 is far above float
and int16-quantisation error), timestamps that go back, a label file that does not cover the
forearm EMG (more than one window uncovered at either end), unknown movement names, labels
whose end is not after their start, and a stream that stops for longer than :data:`MAX_GAP_S`
(0.1 s of EMG, 0.2 s of orientation). EMG that sits on the int8 rails is kept but measured
(:func:`~marsecli.emg.saturated_seconds`) and reported.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from marsecli.emg import MOVEMENTS, feature_pairs, window_features
from marsecli.errors import InputError
from marsecli.io.csvstream import NumericChunk, open_text, read_numeric

#: Longest interruption of a stream that is interpolated across, s.
MAX_GAP_S = {"EMG": 0.1, "orientation": 0.2}

__all__ = [
    "EMG_RATE",
    "IMU_RATE",
    "MAX_GAP_S",
    "QUATERNION_TOLERANCE",
    "ArmbandStream",
    "MyoSession",
    "emg_windows",
    "read_armband",
    "read_labels",
    "read_session",
]

EMG_RATE, IMU_RATE = 200.0, 50.0
QUATERNION_TOLERANCE = 0.01
_EMG_COLUMNS = tuple(f"emg{i}" for i in range(1, 9))
_QUAT_NAMES = (("x", "y", "z", "w"), ("ori_x", "ori_y", "ori_z", "ori_w"), ("qx", "qy", "qz", "qw"))


@dataclass(frozen=True)
class ArmbandStream:
    """One armband's streams in seconds: EMG ``(N, 8)`` at ``emg_t``, quaternions ``(M, 4)``
    (x, y, z, w) at ``imu_t``, and optional accelerometer / gyroscope ``(K, 3)`` at ``imu_t``."""

    emg_t: NDArray[np.float64]
    emg: NDArray[np.float64]
    imu_t: NDArray[np.float64]
    quat: NDArray[np.float64]
    accel: NDArray[np.float64] | None
    gyro: NDArray[np.float64] | None
    files: tuple[Path, ...]
    meta: dict[str, str]


def _read_csv(path: Path) -> tuple[list[str], NumericChunk, dict[str, str]]:
    """Header (lower case) and rows of a Myo CSV; ``#`` comment lines give ``key : value`` meta."""
    meta: dict[str, str] = {}
    with open_text(path) as handle:
        line_no, line = 0, ""
        while True:
            line = handle.readline()
            line_no += 1
            if not line:
                raise InputError(f"{path}:{line_no}: empty file, no header")
            if line.lstrip().startswith("#"):
                for part in line.lstrip("# ").split(","):
                    key, sep, value = part.partition(":")
                    if sep:
                        meta[key.strip()] = value.strip()
                continue
            if line.strip():
                break
        header = [name.strip().lower() for name in line.strip().split(",")]
        chunk = read_numeric(handle, path, len(header), line_no + 1)
    if len(chunk.values) == 0:
        raise InputError(f"{path}:{line_no + 1}: no data rows after the header")
    return header, chunk, meta


def _seconds(path: Path, stamps: NDArray, lines: NDArray, nominal_period: float) -> NDArray:
    """Timestamps to seconds, choosing µs / ms / s from their spacing; refuse backward steps."""
    back = np.flatnonzero(np.diff(stamps) < 0)
    if len(back):
        raise InputError(f"{path}:{lines[back[0] + 1]}: timestamp goes back")
    span = (stamps[-1] - stamps[0]) / max(len(stamps) - 1, 1)
    for scale in (1e-6, 1e-3, 1.0):
        if 0.2 * nominal_period <= span * scale <= 5 * nominal_period:
            return stamps * scale
    if len(stamps) < 3:
        return stamps * 1e-6
    raise InputError(
        f"{path}:{lines[0]}: timestamps advance {span:g} units per sample; expected µs (Myo SDK), "
        "ms or s at the device rate"
    )


def _spread_duplicates(t: NDArray) -> NDArray:
    """Samples sharing a timestamp (Myo EMG packets) spread back over preceding sample periods."""
    out = t.copy()
    starts = np.r_[0, np.flatnonzero(np.diff(t) > 0) + 1]
    sizes = np.diff(np.r_[starts, len(t)])
    position = np.arange(len(t)) - np.repeat(starts, sizes)
    return out - (np.repeat(sizes, sizes) - 1 - position) / EMG_RATE


def _quaternions(path: Path, header: list[str], chunk: NumericChunk) -> NDArray:
    for names in _QUAT_NAMES:
        if all(name in header for name in names):
            quat = chunk.values[:, [header.index(n) for n in names]]
            break
    else:
        raise InputError(f"{path}:{chunk.lines[0] - 1}: no quaternion columns (x,y,z,w or ori_w,…)")
    norm = np.linalg.norm(quat, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > QUATERNION_TOLERANCE)
    if len(bad):
        raise InputError(
            f"{path}:{chunk.lines[bad[0]]}: quaternion norm {norm[bad[0]]:.4f} is not 1 "
            f"(tolerance {QUATERNION_TOLERANCE}); the file is corrupt or not an orientation stream"
        )
    return quat / norm[:, None]


def _no_gaps(path: Path, t: NDArray, lines: NDArray, limit: float, stream: str) -> None:
    """Refuse a stream that stops for longer than ``limit`` seconds (interpolating across it
    would invent the motion or the muscle activity)."""
    gaps = np.flatnonzero(np.diff(t) > limit)
    if len(gaps):
        k = gaps[0]
        raise InputError(
            f"{path}:{lines[k + 1]}: the {stream} stream stops for {t[k + 1] - t[k]:.2f} s "
            f"(more than {limit:g} s); re-record, or cut the session before the gap"
        )


def read_armband(folder: Path) -> ArmbandStream:
    """Read one armband's folder in either layout (module docstring)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: no such armband folder (expected upperarm/ and forearm/)")
    emg = imu = accel = gyro = None
    meta: dict[str, str] = {}
    files = []
    for path in sorted(folder.glob("*.csv")):
        header, chunk, file_meta = _read_csv(path)
        meta.update(file_meta)
        files.append(path)
        has_emg = all(c in header for c in _EMG_COLUMNS)
        has_quat = any(all(n in header for n in names) for names in _QUAT_NAMES)
        if header[0] != "timestamp":
            raise InputError(f"{path}:{chunk.lines[0] - 1}: the first column must be 'timestamp'")
        if has_emg:
            values = chunk.values[:, [header.index(c) for c in _EMG_COLUMNS]]
            bad = np.flatnonzero(
                np.any((values < -128) | (values > 127) | (values != np.rint(values)), axis=1)
            )
            if len(bad):
                raise InputError(
                    f"{path}:{chunk.lines[bad[0]]}: EMG value outside the int8 range -128…127"
                )
            t = _spread_duplicates(_seconds(path, chunk.values[:, 0], chunk.lines, 1 / EMG_RATE))
            _no_gaps(path, t, chunk.lines, MAX_GAP_S["EMG"], "EMG")
            emg = (t, values)
        elif has_quat:
            t = _seconds(path, chunk.values[:, 0], chunk.lines, 1 / IMU_RATE)
            _no_gaps(path, t, chunk.lines, MAX_GAP_S["orientation"], "orientation")
            imu = (t, _quaternions(path, header, chunk))
            if all(f"accel_{i}" in header for i in (1, 2, 3)):
                accel = (t, chunk.values[:, [header.index(f"accel_{i}") for i in (1, 2, 3)]])
                gyro = (t, chunk.values[:, [header.index(f"gyro_{i}") for i in (1, 2, 3)]])
        elif header == ["timestamp", "x", "y", "z"]:
            t = _seconds(path, chunk.values[:, 0], chunk.lines, 1 / IMU_RATE)
            if path.name.startswith("accelerometer"):
                accel = (t, chunk.values[:, 1:])
            elif path.name.startswith("gyro"):
                gyro = (t, chunk.values[:, 1:])
        else:
            raise InputError(
                f"{path}:{chunk.lines[0] - 1}: unknown layout; expected an EMG header "
                "timestamp,emg1…emg8 or an orientation header timestamp,x,y,z,w / timestamp,ori_w,…"
            )
    if emg is None or imu is None:
        missing = "EMG" if emg is None else "orientation"
        raise InputError(f"{folder}: no {missing} file in this armband folder")
    return ArmbandStream(
        emg[0],
        emg[1],
        imu[0],
        imu[1],
        None if accel is None else _on(accel, imu[0]),
        None if gyro is None else _on(gyro, imu[0]),
        tuple(files),
        meta,
    )


def _on(stream: tuple[NDArray, NDArray], t: NDArray) -> NDArray:
    """Linear interpolation of every column of a ``(times, values)`` stream at ``t``."""
    times, values = stream
    return np.column_stack([np.interp(t, times, values[:, k]) for k in range(values.shape[1])])


def read_labels(path: Path) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """``labels.csv`` → start and end (s), class indices, file lines; refuse bad rows."""
    with open_text(path) as handle:
        lines = handle.read().splitlines()
    rows = [
        (k + 1, line)
        for k, line in enumerate(lines)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not rows or [c.strip() for c in rows[0][1].split(",")] != ["start_us", "end_us", "movement"]:
        raise InputError(
            f"{path}:{rows[0][0] if rows else 1}: expected the header start_us,end_us,movement"
        )
    starts, ends, classes, where = [], [], [], []
    for line_no, line in rows[1:]:
        fields = [f.strip() for f in line.split(",")]
        if len(fields) != 3:
            raise InputError(f"{path}:{line_no}: expected start_us,end_us,movement")
        try:
            start, end = float(fields[0]), float(fields[1])
        except ValueError:
            raise InputError(f"{path}:{line_no}: start_us and end_us must be numbers") from None
        if fields[2] not in MOVEMENTS:
            raise InputError(
                f"{path}:{line_no}: unknown movement '{fields[2]}'; "
                f"use one of {', '.join(MOVEMENTS)}"
            )
        if not end > start:
            raise InputError(f"{path}:{line_no}: end_us must be after start_us")
        starts.append(start * 1e-6)
        ends.append(end * 1e-6)
        classes.append(MOVEMENTS.index(fields[2]))
        where.append(line_no)
    if not starts:
        raise InputError(f"{path}:2: no labels after the header")
    return np.array(starts), np.array(ends), np.array(classes), np.array(where)


@dataclass(frozen=True)
class MyoSession:
    """A session on common clocks: EMG ``(N, 8)`` per armband at ``emg_t`` (200 Hz), and
    quaternions ``(M, 4)`` (x, y, z, w) and, where recorded, accelerometer (g) and gyroscope
    (deg/s) ``(M, 3)`` per armband at ``imu_t`` (50 Hz), with labels."""

    emg_t: NDArray[np.float64]
    emg: dict[str, NDArray[np.float64]]
    imu_t: NDArray[np.float64]
    quat: dict[str, NDArray[np.float64]]
    accel: dict[str, NDArray[np.float64]]
    gyro: dict[str, NDArray[np.float64]]
    labels: tuple[NDArray, NDArray, NDArray] | None
    files: tuple[Path, ...]
    meta: dict[str, str]


def read_session(folder: Path) -> MyoSession:
    """Read a two-armband session folder onto common clocks (module docstring)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(
            f"{folder}: not a session folder (expected upperarm/, forearm/, labels.csv)"
        )
    bands = {name: read_armband(folder / name) for name in ("upperarm", "forearm")}
    start = max(max(b.emg_t[0], b.imu_t[0]) for b in bands.values())
    stop = min(min(b.emg_t[-1], b.imu_t[-1]) for b in bands.values())
    if not stop - start > 1.0:
        raise InputError(
            f"{folder}: the two armbands overlap for less than 1 s; check their clocks"
        )
    emg_t = start + np.arange(int((stop - start) * EMG_RATE) + 1) / EMG_RATE
    imu_t = start + np.arange(int((stop - start) * IMU_RATE) + 1) / IMU_RATE
    emg, quat, accel, gyro = {}, {}, {}, {}
    for name, band in bands.items():
        emg[name] = _on((band.emg_t, band.emg), emg_t)
        keep = np.r_[True, np.diff(band.imu_t) > 0]  # duplicated packets
        slerp = Slerp(band.imu_t[keep], Rotation.from_quat(band.quat[keep]))
        quat[name] = slerp(imu_t).as_quat()
        if band.accel is not None:
            accel[name] = _on((band.imu_t, band.accel), imu_t)
        if band.gyro is not None:
            gyro[name] = _on((band.imu_t, band.gyro), imu_t)
    files = tuple(f for b in bands.values() for f in b.files)
    labels = None
    label_file = folder / "labels.csv"
    if label_file.exists():
        starts, ends, classes, where = read_labels(label_file)
        window = 40 / EMG_RATE
        if starts.min() > emg_t[0] + window or ends.max() < emg_t[-1] - window:
            first, last = int(np.argmin(starts)), int(np.argmax(ends))
            line = where[first] if starts.min() > emg_t[0] + window else where[last]
            raise InputError(
                f"{label_file}:{line}: labels cover {starts.min():.3f}–{ends.max():.3f} s but the "
                f"EMG runs {emg_t[0]:.3f}–{emg_t[-1]:.3f} s; label the whole recording"
            )
        labels = (starts, ends, classes)
        files += (label_file,)
    meta = {**bands["upperarm"].meta, **bands["forearm"].meta}
    return MyoSession(emg_t, emg, imu_t, quat, accel, gyro, labels, files, meta)


def emg_windows(
    t: NDArray,
    emg: NDArray,
    labels: tuple[NDArray, NDArray, NDArray] | None,
    length: int,
    step: int,
) -> dict[str, NDArray]:
    """Windows of one EMG stream: end times, MAV/WL and the T5.2 pairs for windows 1…n−1, and
    each window's label (−1 when a window, or its predecessor, is not inside one label)."""
    mav, wl = window_features(emg, length, step)
    if len(mav) < 2:
        raise InputError(f"the recording is shorter than two windows of {length} samples")
    begin = t[np.arange(len(mav)) * step]
    end = t[np.arange(len(mav)) * step + length - 1]
    label = np.full(len(mav), -1)
    if labels is not None:
        starts, ends, classes = labels
        inside = (begin[:, None] >= starts[None] - 1e-9) & (end[:, None] <= ends[None] + 1e-9)
        has = inside.any(1)
        label[has] = classes[inside[has].argmax(1)]
    pair_label = np.where(label[1:] == label[:-1], label[1:], -1)
    return {
        "t": end[1:],
        "mav": mav[1:],
        "wl": wl[1:],
        "label": pair_label,
        **feature_pairs(mav, wl),
    }
