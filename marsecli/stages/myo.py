"""Stages of ``marse synth myo``, ``marse ingest myo`` and ``marse ingest ninapro``."""

from pathlib import Path

import numpy as np

from marsecli.emg import MOVEMENTS, saturated_seconds
from marsecli.errors import InputError
from marsecli.human.anthropometry import subject_by_name
from marsecli.ingest.myo import EMG_RATE, emg_windows, read_session
from marsecli.ingest.ninapro import ninapro_windows, read_ninapro
from marsecli.ingest.split import stratified_split
from marsecli.io.artifacts import Artifact, atomic_dir, input_records, write_artifact
from marsecli.synth import EPOCH, GENERATOR_VERSION
from marsecli.synth.myo import GENERATOR as MYO_GENERATOR
from marsecli.synth.myo import write_myo_session

__all__ = ["EMG_SCHEMA", "ingest_myo", "ingest_ninapro", "synth_myo"]

EMG_SCHEMA = "marse.emg/1"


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
    start_us = int((EPOCH + 3600.0 * seed) * 1e6)
    with atomic_dir(Path(out)) as tmp:
        summary = write_myo_session(tmp, person, script, rng, meta, start_us, repetitions)
    return {**summary, "folder": str(out)}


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
