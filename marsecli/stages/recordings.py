"""Stages of ``marse synth`` and ``marse ingest``: read → compute → write one artifact each."""

import tomllib
from pathlib import Path

import numpy as np

from marsecli.emg import MOVEMENTS, saturated_seconds
from marsecli.errors import InputError
from marsecli.human.anthropometry import subject_by_name
from marsecli.human.motion import generate_motion
from marsecli.ingest.kinect import process_frames, read_kinect
from marsecli.ingest.myo import EMG_RATE, emg_windows, read_session
from marsecli.ingest.ninapro import ninapro_windows, read_ninapro
from marsecli.ingest.split import split_indices, stratified_split
from marsecli.io.artifacts import Artifact, atomic_dir, input_records, write_artifact
from marsecli.robot.arm import Arm
from marsecli.synth import GENERATOR_VERSION
from marsecli.synth.kinect import GENERATOR as KINECT_GENERATOR
from marsecli.synth.kinect import record_kinect, write_kinect, write_truth
from marsecli.synth.myo import GENERATOR as MYO_GENERATOR
from marsecli.synth.myo import write_myo_session

__all__ = [
    "EMG_SCHEMA",
    "KINECT_SCHEMA",
    "ingest_kinect",
    "ingest_myo",
    "ingest_ninapro",
    "read_calibration",
    "synth_kinect",
    "synth_myo",
    "truth_path",
]

KINECT_SCHEMA = "marse.kinect/1"
EMG_SCHEMA = "marse.emg/1"
#: Unix time at which synthetic recordings start (2024-01-01 00:00 UTC), plus the seed in hours.
_EPOCH = 1_704_067_200.0


def synth_kinect(
    out: Path,
    *,
    subject: str,
    motion: str,
    seed: int,
    duration: float,
    layout: str = "wide",
    noise: float = 1.0,
) -> dict:
    """Write a synthetic Kinect recording and its ground truth ``<out stem>.truth.h5``."""
    if duration <= 0:
        raise InputError("--duration must be positive")
    rng = np.random.default_rng(seed)
    person = subject_by_name(subject, seed)
    arm_motion = generate_motion(person, motion, rng, duration=duration)
    if noise < 0:
        raise InputError("--noise must be >= 0 (1 is the documented Kinect v2 noise)")
    recording = record_kinect(person, arm_motion, rng, _EPOCH + 3600.0 * seed, noise)
    meta = {
        "subject": person.name,
        "arm": "right",
        "motion": motion,
        "seed": seed,
        "noise": noise,
        "generator": f"{KINECT_GENERATOR} {GENERATOR_VERSION}",
        "synthetic": "true",
    }
    truth = truth_path(out)
    write_kinect(out, recording, meta, layout)
    write_truth(truth, recording, person, meta, _config(meta))
    return {"frames": len(recording.timestamp), "out": str(out), "truth": str(truth)}


def _config(meta: dict) -> str:
    """The TOML text of a synthetic recording's settings."""
    return "[synth]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in meta.items())


def synth_myo(out: Path, *, subject: str, script: str, seed: int, repetitions: int = 9) -> dict:
    """Write a synthetic two-armband session folder (with ``labels.csv`` and ``truth.h5``)."""
    rng = np.random.default_rng(seed)
    person = subject_by_name(subject, seed)
    meta = {
        "subject": person.name,
        "script": script,
        "seed": seed,
        "repetitions": repetitions,
        "generator": f"{MYO_GENERATOR} {GENERATOR_VERSION}",
        "synthetic": "true",
    }
    start_us = int((_EPOCH + 3600.0 * seed) * 1e6)
    with atomic_dir(Path(out)) as tmp:
        summary = write_myo_session(tmp, person, script, rng, meta, start_us, repetitions)
    return {**summary, "folder": str(out)}


def read_calibration(path: Path) -> np.ndarray:
    """The camera-to-base rotation of a calibration TOML (``[camera] rotation = [[…], …]``)."""
    try:
        data = tomllib.loads(Path(path).read_text())
        rotation = np.asarray(data["camera"]["rotation"], dtype=float)
    except FileNotFoundError:
        raise InputError(f"{path}: no such calibration file") from None
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: needs [camera] rotation = 3x3 matrix ({exc})") from None
    if (
        rotation.shape != (3, 3)
        or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6)
        or (np.linalg.det(rotation) < 0)
    ):
        raise InputError(f"{path}: [camera] rotation must be a proper 3x3 rotation matrix")
    return rotation


def truth_path(recording: Path) -> Path:
    """Where the ground truth of a synthetic recording lies."""
    recording = Path(recording)
    return recording.with_name(recording.stem + ".truth.h5")


def ingest_kinect(
    files: list[Path],
    out: Path,
    robot: Arm,
    *,
    arm: str = "right",
    accept_inferred: bool = False,
    split: tuple[float, float] = (333, 300),
    seed: int = 0,
    limits: str = "exercise",
    camera_rotation: np.ndarray | None = None,
) -> dict:
    """Ingest Kinect recordings into one ``marse.kinect/1`` artifact with a seeded split."""
    if not files:
        raise InputError("give at least one Kinect recording")
    sets, metas = [], []
    for path in files:
        frames = read_kinect(path, arm)
        try:
            sets.append(
                process_frames(
                    frames,
                    robot,
                    arm=arm,
                    accept_inferred=accept_inferred,
                    camera_rotation=camera_rotation,
                    limits=limits,
                )
            )
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
        metas.append(frames.meta)
    merged = {name: np.concatenate([getattr(s, name) for s in sets]) for name in _FIELDS}
    source = np.concatenate([np.full(len(s.t), k) for k, s in enumerate(sets)])
    counts = {key: int(sum(s.counts[key] for s in sets)) for key in sets[0].counts}
    parts = split_indices(len(merged["t"]), split, np.random.default_rng(seed))
    data = {**merged, "h": np.column_stack([merged["target"], merged["o"]]), "source": source}
    data.update({f"split/{name}": idx for name, idx in parts.items()})
    units = dict(_UNITS, h="m, m, m, rad, rad, rad", source="index into inputs")
    units.update({f"split/{name}": "frame index" for name in parts})
    synthetic = all(m.get("synthetic") == "true" for m in metas)
    attrs = {
        "counts": counts,
        "arm": arm,
        "limits": limits,
        "split_seed": seed,
        "synthetic": synthetic,
        "recordings": metas,
    }
    write_artifact(
        out,
        Artifact(KINECT_SCHEMA, data, units, attrs=attrs, inputs=input_records(files)),
    )
    return {"out": str(out), **counts, **{name: len(idx) for name, idx in parts.items()}}


_FIELDS = ("t", "shoulder", "elbow", "wrist", "hand", "psi", "flexion", "target", "o", "q")
_UNITS = {
    "t": "s (Unix)",
    "shoulder": "m (base frame)",
    "elbow": "m (base frame)",
    "wrist": "m (base frame)",
    "hand": "m (base frame)",
    "psi": "rad",
    "flexion": "rad",
    "target": "m (base frame, robot wrist target)",
    "o": "rad (3.35)",
    "q": "rad (robot HIK)",
}


def _emg_artifact(
    out: Path,
    windows: list[dict],
    splits: list[dict],
    streams: dict,
    attrs: dict,
    inputs: list[Path],
) -> dict:
    """Write windows of one or more recordings (concatenated, indices shifted) as marse.emg/1."""
    offsets = np.cumsum([0] + [len(w["t"]) for w in windows])
    data = {f"windows/{key}": np.concatenate([w[key] for w in windows]) for key in windows[0]}
    data["windows/source"] = np.concatenate(
        [np.full(len(w["t"]), k) for k, w in enumerate(windows)]
    )
    for name in ("train", "val", "test"):
        data[f"split/{name}"] = np.concatenate(
            [s[name] + o for s, o in zip(splits, offsets, strict=False)]
        )
    data.update(streams)
    units = {key: _EMG_UNITS.get(key.split("/")[-1], "-") for key in data}
    write_artifact(
        out,
        Artifact(
            EMG_SCHEMA,
            data,
            units,
            attrs={**attrs, "classes": list(MOVEMENTS)},
            inputs=input_records(inputs),
        ),
    )
    label = data["windows/label"]
    return {
        "out": str(out),
        "windows": len(label),
        "labelled": int((label >= 0).sum()),
        "per_class": {MOVEMENTS[k]: int((label == k).sum()) for k in range(len(MOVEMENTS))},
        **{name: len(data[f"split/{name}"]) for name in ("train", "val", "test")},
    }


_EMG_UNITS = {
    "t": "s",
    "mav": "counts",
    "wl": "counts",
    "wl_wl": "counts",
    "mav_mav": "counts",
    "wl_mav": "counts",
    "label": "class index (-1 unlabelled)",
    "source": "index into inputs",
    "train": "window index",
    "val": "window index",
    "test": "window index",
    "forearm": "counts",
    "upperarm": "counts",
    "emg_t": "s",
    "imu_t": "s",
    "quat_forearm": "unit quaternion (x, y, z, w)",
    "quat_upperarm": "unit quaternion (x, y, z, w)",
    "accel_forearm": "g",
    "accel_upperarm": "g",
    "gyro_forearm": "deg/s",
    "gyro_upperarm": "deg/s",
}


def ingest_myo(
    folders: list[Path],
    out: Path,
    *,
    window: int = 40,
    step: int = 10,
    seed: int = 0,
    split: tuple[float, float] = (0.7, 0.15),
) -> dict:
    """Ingest two-armband sessions: forearm EMG windows with MAV/WL and T5.2 pairs, labels,
    a seeded stratified split, and each session's streams on common clocks."""
    if not folders:
        raise InputError("give at least one Myo session folder")
    rng = np.random.default_rng(seed)
    windows, splits, streams, files, metas, saturated = [], [], {}, [], [], []
    for k, folder in enumerate(folders):
        session = read_session(folder)
        try:
            w = emg_windows(session.emg_t, session.emg["forearm"], session.labels, window, step)
        except ValueError as exc:
            raise InputError(f"{folder}: {exc}") from None
        windows.append(w)
        splits.append(stratified_split(w["label"], split, rng))
        streams.update(
            {
                f"sessions/{k}/emg_t": session.emg_t,
                f"sessions/{k}/forearm": session.emg["forearm"].astype(np.float32),
                f"sessions/{k}/upperarm": session.emg["upperarm"].astype(np.float32),
                f"sessions/{k}/imu_t": session.imu_t,
                f"sessions/{k}/quat_forearm": session.quat["forearm"],
                f"sessions/{k}/quat_upperarm": session.quat["upperarm"],
                **{f"sessions/{k}/accel_{b}": v for b, v in session.accel.items()},
                **{f"sessions/{k}/gyro_{b}": v for b, v in session.gyro.items()},
            }
        )
        files += list(session.files)
        metas.append(session.meta)
        saturated.append({b: saturated_seconds(x, EMG_RATE) for b, x in session.emg.items()})
    attrs = {
        "window": window,
        "step": step,
        "split_seed": seed,
        "source": "myo",
        "synthetic": all(m.get("synthetic") == "true" for m in metas),
        "recordings": metas,
        "emg_saturated_s": saturated,
    }
    return {
        **_emg_artifact(out, windows, splits, streams, attrs, files),
        "emg_saturated_s": saturated,
    }


def ingest_ninapro(
    files: list[Path],
    out: Path,
    *,
    armband: int = 1,
    window: int = 40,
    step: int = 10,
    seed: int = 0,
) -> dict:
    """Ingest NinaPro DB5 exercise-2 files with the repetition-based split."""
    if not files:
        raise InputError("give at least one NinaPro .mat file")
    rng = np.random.default_rng(seed)
    windows, splits, numbering = [], [], []
    for path in files:
        data = read_ninapro(path, armband)
        try:
            w, sp = ninapro_windows(data, window, step, rng)
        except ValueError as exc:
            raise InputError(f"{path}: {exc}") from None
        windows.append(w)
        splits.append(sp)
        numbering.append(str(data["numbering"]))
    attrs = {
        "window": window,
        "step": step,
        "split_seed": seed,
        "source": "ninapro-db5",
        "armband": armband,
        "label_numbering": numbering,
        "synthetic": False,
    }
    return _emg_artifact(out, windows, splits, {}, attrs, list(files))
