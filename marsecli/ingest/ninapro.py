"""NinaPro DB5 exercise-2 files → EMG windows of the seven wrist classes (docs/formats.md, NinaPro).

DB5 records 16 EMG channels at 200 Hz from two Myo armbands on the forearm (columns 1–8 the first,
9–16 the second, tilted 22.5°). Exercise 2 holds the wrist movements; within the exercise they are
numbered 9–16, in DB5's global numbering 21–28 (the global number is the exercise number plus 12).
Which numbering a file uses is read from its labels: a label above 17 can only be global. The
mapping to our classes: 9/11 (21/23) supination, 10/12 (22/24) pronation, 13 (25) flexion,
14 (26) extension, 15 (27) radial and 16 (28) ulnar deviation, 0 rest; other movements are
left out. ``restimulus`` and ``rerepetition`` (refined) are used when present.

Split by repetition (the usual DB5 protocol trains on 1, 3, 4, 6 and tests on 2, 5): training
1, 3, 4, validation 6, test 2, 5. Rest windows have no repetition and are split 70/15/15, seeded.
"""

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.ingest.myo import EMG_RATE, emg_windows
from marsecli.io.matfile import read_mat
from marsecli.wrist.emg import MOVEMENTS

__all__ = ["LOCAL_TO_CLASS", "REPETITION_SPLIT", "ninapro_windows", "read_ninapro"]

#: Exercise-2 local label → our class name.
LOCAL_TO_CLASS = {
    9: "supination",
    10: "pronation",
    11: "supination",
    12: "pronation",
    13: "wrist_flexion",
    14: "wrist_extension",
    15: "radial_deviation",
    16: "ulnar_deviation",
}
REPETITION_SPLIT = {"train": (1, 3, 4), "val": (6,), "test": (2, 5)}
_GLOBAL_OFFSET = 12
#: The largest movement label or repetition a DB5 file may hold (it has 52 and 6).
_MAX_INDEX = 1000


def _numeric(mat: dict, name: str, path: Path) -> np.ndarray:
    """A MATLAB variable as a float array, refused when it holds text or cells."""
    value = mat[name]
    if not isinstance(value, np.ndarray) or value.dtype.kind not in "biuf":
        raise InputError(
            f"{path}: variable '{name}' holds {getattr(value, 'dtype', type(value))}, not numbers"
        )
    return value.astype(float)


def read_ninapro(path: Path, armband: int = 1) -> dict[str, NDArray]:
    """Read a DB5 ``.mat``: EMG of one armband ``(N, 8)``, our class per sample (−1 for movements
    we do not use) and the repetition per sample."""
    path = Path(path)
    if armband not in (1, 2):
        raise InputError(
            "the armband must be 1 (columns 1–8) or 2 (columns 9–16)", remedy="armband"
        )
    mat = read_mat(path)
    if "emg" not in mat:
        raise InputError(f"{path}: no variable 'emg' (is this a NinaPro DB5 file?)")
    emg = _numeric(mat, "emg", path)
    if emg.ndim != 2 or emg.shape[1] not in (8, 16):
        raise InputError(f"{path}: 'emg' has shape {emg.shape}; DB5 has N×16 (or N×8)")
    if armband == 2 and emg.shape[1] < 16:
        raise InputError(f"{path}: armband 2 needs 16 EMG columns")
    label_name = "restimulus" if "restimulus" in mat else "stimulus"
    rep_name = "rerepetition" if "rerepetition" in mat else "repetition"
    for name in (label_name, rep_name):
        if name not in mat:
            raise InputError(f"{path}: no variable '{name}'")
    raw = _numeric(mat, label_name, path).reshape(-1)
    rep = _numeric(mat, rep_name, path).reshape(-1)
    if len(raw) != len(emg) or len(rep) != len(emg):
        raise InputError(f"{path}: '{label_name}' and '{rep_name}' must have one value per EMG row")
    for name, values in ((label_name, raw), (rep_name, rep)):
        whole = np.isfinite(values) & (values == np.round(values))
        bad = np.flatnonzero(~whole | (values < 0) | (values > _MAX_INDEX))
        if len(bad):
            raise InputError(
                f"{path}: '{name}' row {bad[0] + 1} is {values[bad[0]]:g}; it must be a whole "
                f"number from 0 to {_MAX_INDEX}"
            )
    if not np.all(np.isfinite(emg)):
        row = int(np.flatnonzero(~np.isfinite(emg).all(1))[0])
        raise InputError(f"{path}: emg row {row + 1} is NaN or infinite")
    present = np.unique(raw)
    offset = _GLOBAL_OFFSET if present.max() > 17 else 0
    classes = np.full(len(raw), -1)
    classes[raw == 0] = 0
    for local, name in LOCAL_TO_CLASS.items():
        classes[raw == local + offset] = MOVEMENTS.index(name)
    if not np.any(classes > 0):
        raise InputError(
            f"{path}: no wrist movements of exercise 2 among labels {present.astype(int).tolist()}"
        )
    columns = slice(0, 8) if armband == 1 else slice(8, 16)
    return {
        "emg": emg[:, columns],
        "class": classes,
        "repetition": rep.astype(int),
        "numbering": np.array("global" if offset else "exercise"),
    }


def ninapro_windows(
    data: dict[str, NDArray], length: int, step: int, rng: np.random.Generator
) -> tuple[dict[str, NDArray], dict[str, NDArray[np.int64]]]:
    """Windows and the repetition-based split (module docstring) of one DB5 recording."""
    t = np.arange(len(data["emg"])) / EMG_RATE
    cls, rep = data["class"], data["repetition"]
    change = np.flatnonzero(np.diff(cls) | np.diff(rep)) + 1
    starts, ends = t[np.r_[0, change]], np.r_[t[change], t[-1] + 1 / EMG_RATE]
    segment_class = cls[np.r_[0, change]]
    labels = (starts, ends - 1e-9, segment_class)
    windows = emg_windows(t, data["emg"], labels, length, step)
    end_index = np.rint(windows["t"] * EMG_RATE).astype(int)
    window_rep = rep[end_index]
    label = windows["label"]
    split = {name: [] for name in REPETITION_SPLIT}
    moving = np.flatnonzero(label > 0)
    for name, reps in REPETITION_SPLIT.items():
        split[name] = moving[np.isin(window_rep[moving], reps)]
    rest = rng.permutation(np.flatnonzero(label == 0))
    a, b = round(0.7 * len(rest)), round(0.85 * len(rest))
    split["train"] = np.sort(np.r_[split["train"], rest[:a]])
    split["val"] = np.sort(np.r_[split["val"], rest[a:b]])
    split["test"] = np.sort(np.r_[split["test"], rest[b:]])
    return windows, {k: np.asarray(v, dtype=np.int64) for k, v in split.items()}
