"""A folder of real recordings, one subject per folder, several series each → the
:class:`~marsecli.wrist.realeval.Series` of ``marse eval-emg`` (docs/formats.md, "Real
recordings for eval-emg").

Two shapes are read as published:

* **Myo text recordings** that ``marse ingest myo`` reads (e.g. the UCI "EMG data for gestures"
  set, Lobov et al. 2018: ``NN/1_raw_data_….txt``, ``2_raw_data_….txt``): each file of a
  subject's folder is a series; its label column gives each sample's class; held rows are
  collapsed to the real samples (:mod:`marsecli.ingest.myo_held`); gaps split segments;
* **Côté-Allard et al.'s Myo data set** (2019, github UlysseCoteAllard/MyoArmbandDataset):
  ``<subject>/<series>/classe_<i>.dat``, raw little-endian int16, 8 channels interleaved, 200 Hz;
  file ``i`` holds repetition ``i div 7`` of gesture ``i mod 7`` (:data:`COTE_ALLARD_CLASSES`,
  the order of its README and loaders); each file is a segment of its own.

* **Already ingested** windows: a folder of ``marse ingest myo`` outputs (EMG window sets), one
  file per subject, each recording a series. Each sample takes the class of the labelled
  windows that hold it (``windows/start``, the ingest's window), else none; the raw EMG and its
  clock segments are the artifact's.

Series are ordered with those whose name starts with ``train`` first (the within-subject split
trains on the first).
"""

import re
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.ingest.myo import read_recordings
from marsecli.io.emg_set import EmgSet
from marsecli.io.inputs import read_int16
from marsecli.io.paths import files_in, folders_in, is_folder
from marsecli.wrist.emg import MOVEMENTS
from marsecli.wrist.realeval import Series

__all__ = [
    "CLASS_SETS",
    "COTE_ALLARD_CLASSES",
    "COTE_ALLARD_RATE",
    "MAX_GAP_S",
    "T52_CLASSES",
    "UCI_EXTRA",
    "read_real",
]

#: Côté-Allard et al.'s gestures in file order (``classe_i.dat``: gesture ``i mod 7``).
COTE_ALLARD_CLASSES = (
    "rest",
    "radial_deviation",
    "wrist_flexion",
    "ulnar_deviation",
    "wrist_extension",
    "hand_close",
    "hand_open",
)
COTE_ALLARD_RATE = 200.0
#: T5.2's classes a real set may hold: rest and the flexion/extension, radial/ulnar pairs.
T52_CLASSES = MOVEMENTS[:5]
#: The UCI set's classes beyond T5.2's, in "all" mode: its class numbers → names.
UCI_EXTRA = {"2": "fist", "7": "palm"}
CLASS_SETS = ("t52", "all")
#: Longest gap of a text recording, s: a gap only splits its segments (windows never cross it).
MAX_GAP_S = 10.0
_DAT = re.compile(r"classe_(\d+)\.dat$")


def _series_order(name: str) -> tuple[bool, str]:
    return (not name.lower().startswith("train"), name)


def _subject_folders(root: Path) -> list[Path]:
    if not is_folder(root):
        raise InputError(f"{root}: no such folder of recordings")
    folders = folders_in(root)
    if not folders:
        raise InputError(f"{root}: holds no subject folder (one folder per subject)")
    return folders


def _dat_files(folder: Path) -> list[tuple[int, Path]]:
    return sorted(
        (int(m.group(1)), p) for p in files_in(folder) if (m := _DAT.match(p.name)) is not None
    )


def _cote_allard(subject: Path, keep: tuple[str, ...]) -> list[Series]:
    folders = [subject, *folders_in(subject)]
    out = []
    for folder in sorted(folders, key=lambda p: _series_order(p.name)):
        files = _dat_files(folder)
        if not files:
            continue
        emg, label, segment, repetition = [], [], [], []
        for k, (i, path) in enumerate(files):
            values = read_int16(path, "Côté-Allard recording")
            if len(values) % 8 or not len(values):
                raise InputError(f"{path}: {len(values)} int16 values, not rows of 8 channels")
            rows = values.reshape(-1, 8).astype(float)
            name = COTE_ALLARD_CLASSES[i % len(COTE_ALLARD_CLASSES)]
            emg.append(rows)
            label.append(np.full(len(rows), keep.index(name) if name in keep else -1))
            segment.append(np.full(len(rows), k))
            repetition.append(np.full(len(rows), i // len(COTE_ALLARD_CLASSES)))
        series = folder.name if folder != subject else ""
        out.append(
            Series(
                subject.name,
                series,
                np.concatenate(emg),
                np.concatenate(label),
                np.concatenate(segment),
                np.concatenate(repetition),
            )
        )
    return out


def _sample_labels(t: NDArray, runs) -> NDArray[np.int64]:
    """Each sample's class from (start s, end s, class) runs, −1 outside them."""
    label = np.full(len(t), -1, np.int64)
    if runs is None:
        return label
    for start, end, c in zip(*runs, strict=True):
        label[(t >= start) & (t <= end)] = int(c)
    return label


def _myo_text(subject: Path, keep: tuple[str, ...], extra: dict) -> tuple[list[Series], list]:
    sessions = read_recordings(subject, classes=keep, gestures=extra or None, max_gap=MAX_GAP_S)
    out, rates = [], []
    for s in sorted(sessions, key=lambda s: _series_order(s.key)):
        band = s.bands["forearm"]
        out.append(
            Series(
                subject.name,
                s.key,
                band.emg,
                _sample_labels(band.emg_t, s.labels),
                band.emg_clock.segment,
            )
        )
        rates.append(band.emg_clock.rate)
    return out, rates


def _ingested(path: Path, class_set: str) -> tuple[list[Series], list[str], list[float]]:
    """The series of one ingested subject (module docstring), its classes and rates."""
    emg_set = EmgSet.read(path)
    streams, classes = emg_set.streams, list(emg_set.classes or ())
    keep = [c for c in classes if class_set == "all" or c in T52_CLASSES]
    window, source, start = emg_set.window, emg_set.recording, emg_set.start
    if start is None or window < 2:
        raise InputError(f"{path}: not the windows of `marse ingest myo` (no windows/start)")
    labelled = emg_set.label[emg_set.label >= 0]
    if labelled.size and labelled.max() >= len(classes):
        raise InputError(
            f"{path}: its windows' labels name no class of its attribute 'classes' "
            f"({len(classes)} named); not the windows of `marse ingest myo`"
        )
    out, rates = [], []
    for k, record in enumerate(emg_set.recordings or []):
        root = f"recordings/{k}/forearm"
        if f"{root}/emg" not in streams:
            continue
        emg = np.asarray(streams[f"{root}/emg"], float)
        label = np.full(len(emg), -1, np.int64)
        mine = (source == k) & (emg_set.label >= 0)
        for s, c in zip(start[mine], emg_set.label[mine].astype(int), strict=True):
            if classes[c] in keep:
                label[int(s) : int(s) + window] = keep.index(classes[c])
        try:
            segment = np.asarray(streams[f"{root}/emg_segment"])
            rates.append(float(record["armbands"]["forearm"]["emg_clock"]["rate_hz"]))
        except (KeyError, TypeError, ValueError):
            raise InputError(
                f"{path}: recording {k} has no EMG clock of `marse ingest myo`"
            ) from None
        out.append(Series(path.stem, str(record.get("session", k)), emg, label, segment))
    return out, keep, rates


def read_real(root: Path, class_set: str = "t52") -> dict:
    """The series of every subject folder of ``root`` (module docstring): ``series``,
    ``classes`` (the names their labels index), ``rate`` (Hz; for held text recordings the
    median of the measured rates, with their range in ``rates``) and the data set's ``kind``."""
    if class_set not in CLASS_SETS:
        raise InputError(f"class set '{class_set}': use one of {', '.join(CLASS_SETS)}")
    ingested = [p for p in files_in(root) if p.suffix == ".h5"] if is_folder(root) else []
    if ingested and not folders_in(root):
        series, rates, keep = [], [], None
        for path in ingested:
            found, classes, r = _ingested(path, class_set)
            if keep is not None and classes != keep:
                raise InputError(f"{path}: its classes {classes} are not those of {ingested[0]}")
            series, rates, keep = series + found, rates + r, classes
        return _found(root, series, keep, rates, "ingested")
    subjects = _subject_folders(Path(root))
    cote = any(_dat_files(p) or any(_dat_files(q) for q in folders_in(p)) for p in subjects)
    series, rates = [], []
    if cote:
        keep = T52_CLASSES if class_set == "t52" else COTE_ALLARD_CLASSES
        for subject in subjects:
            series += _cote_allard(subject, keep)
        rates = [COTE_ALLARD_RATE]
        kind = "cote-allard"
    else:
        keep = T52_CLASSES + (tuple(UCI_EXTRA.values()) if class_set == "all" else ())
        extra = UCI_EXTRA if class_set == "all" else {}
        for subject in subjects:
            found, r = _myo_text(subject, keep, extra)
            series += found
            rates += r
        kind = "myo-text"
    return _found(root, series, keep, rates, kind)


def _found(root: Path, series: list, keep, rates: list, kind: str) -> dict:
    if not series:
        raise InputError(f"{root}: no recording in its subject folders")
    return {
        "series": series,
        "classes": list(keep),
        "rate": float(np.median(rates)),
        "rates": [float(min(rates)), float(max(rates))],
        "kind": kind,
    }
