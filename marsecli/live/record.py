"""A live session's armband streams written in the Myo Data Capture layout (docs/formats.md,
Myo): ``upperarm/`` and ``forearm/``, each with ``emg-<s>.csv`` (``timestamp,emg1…emg8``) and
``orientation-<s>.csv`` (``timestamp,x,y,z,w``), stamps in Unix µs, so that ``marse ingest
myo`` and ``simulate --trajectory mirror --recording`` read it. The folder appears whole or
not at all (:func:`~marsecli.io.outputs.atomic_dir`)."""

from pathlib import Path

import numpy as np

from marsecli.errors import InputError
from marsecli.io.outputs import atomic_dir
from marsecli.live.myo_input import Received

__all__ = ["write_capture"]

_COMMENT = "# generator : marse live mirror"


def write_capture(folder: Path, streams: dict[tuple[str, str], Received], unix_offset: float):
    """Write every stream's samples (``(band, kind)`` → what it delivered) into ``folder``;
    stamps on LSL's clock are moved to Unix time by ``unix_offset`` s. Returns the files'
    relative paths."""
    unix = {
        key: np.asarray(got.t) + (0.0 if got.unix else unix_offset) for key, got in streams.items()
    }
    if any(not len(t) for t in unix.values()):
        empty = [got.spec.name for key, got in streams.items() if not len(unix[key])]
        raise InputError(f"nothing to record: no sample came on {', '.join(empty)}")
    stamp = int(min(float(t[0]) for t in unix.values()))
    written = []
    with atomic_dir(Path(folder)) as tmp:
        for (band, kind), got in streams.items():
            _, values = got.arrays()
            us = np.rint(unix[(band, kind)] * 1e6).astype(np.int64)
            sub = tmp / band
            sub.mkdir(exist_ok=True)
            if kind == "EMG":
                name, header = (
                    f"emg-{stamp}.csv",
                    "timestamp," + ",".join(f"emg{i}" for i in range(1, 9)),
                )
                rows, fmt = np.column_stack([us, np.rint(values)]), "%d"
            else:
                name, header = f"orientation-{stamp}.csv", "timestamp,x,y,z,w"
                rows, fmt = np.column_stack([us, values]), ["%d"] + ["%.9g"] * 4
            with open(sub / name, "w", newline="") as out:
                out.write(f"{_COMMENT}\n{header}\n")
                np.savetxt(out, rows, delimiter=",", fmt=fmt)
            written.append(f"{band}/{name}")
    return written
