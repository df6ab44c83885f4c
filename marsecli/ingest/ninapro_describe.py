"""``marse inspect`` for NinaPro DB5 ``.mat`` files: the variables that make it one, the EMG's
size and rate, the movements and repetitions it holds, the windows ``marse ingest ninapro`` would
make of each split, and that command (reads, never writes). A ``.mat`` file ingest would refuse
is refused as ingest says it (:func:`~marsecli.ingest.ninapro.read_ninapro`)."""

import shlex
from pathlib import Path

import numpy as np

from marsecli.errors import InputError
from marsecli.ingest.describe import Description
from marsecli.ingest.myo import EMG_RATE
from marsecli.ingest.ninapro import ninapro_windows, read_ninapro
from marsecli.wrist.emg import MOVEMENTS

__all__ = ["describe_ninapro", "is_ninapro_path"]


def is_ninapro_path(path: Path) -> bool:
    """Whether ``path`` names a MATLAB file (NinaPro's format; ``.mat``)."""
    return Path(path).suffix.lower() == ".mat"


def describe_ninapro(path: Path, *, window: int = 40, step: int = 10) -> Description:
    """The :class:`~marsecli.ingest.describe.Description` of a NinaPro DB5 exercise-2 file, as
    ``marse ingest ninapro`` with its defaults (armband 1, seed 0) would read it."""
    path = Path(path)
    data = read_ninapro(path)
    try:
        windows, split = ninapro_windows(data, window, step, np.random.default_rng(0))
    except ValueError as exc:  # as ingest ninapro says it
        raise InputError(f"{path}: {exc}") from None
    classes, rows = data["class"], len(data["emg"])
    facts = {
        "emg_rows": rows,
        "rate_hz": EMG_RATE,
        "duration_s": round(rows / EMG_RATE, 3),
        "label_numbering": str(data["numbering"]),
        "samples_per_class": {m: int(np.sum(classes == k)) for k, m in enumerate(MOVEMENTS)},
        "samples_left_out": int(np.sum(classes < 0)),
        "repetitions": sorted(int(r) for r in np.unique(data["repetition"]) if r > 0),
        "units": "EMG as recorded (armband 1: columns 1-8; --armband 2: columns 9-16)",
    }
    labelled = windows["label"] >= 0
    ingest = {
        "windows": len(windows["label"]),
        "labelled": int(labelled.sum()),
        **{name: len(index) for name, index in split.items()},
    }
    command = ["marse", "ingest", "ninapro", str(path), "--out", f"{path.stem}.emg.h5"]
    return Description(
        path=str(path),
        family="ninapro",
        layout="ninapro-db5",
        evidence="MATLAB variables emg, a stimulus and a repetition per EMG row",
        facts=facts,
        ingest=ingest,
        command=shlex.join(command),
    )
