"""A live session's streams recorded in layouts ingest reads (docs/formats.md), into the
temporary folder or file of the command's outputs (:mod:`marsecli.io.outputs`), which the
command commits with its other outputs.

* The armbands (:func:`write_capture`): the Myo Data Capture layout, ``upperarm/`` and
  ``forearm/``, each with ``emg-<s>.csv`` (``timestamp,emg1…emg8``) and ``orientation-<s>.csv``
  (``timestamp,x,y,z,w``), stamps in Unix µs, so that ``marse ingest myo`` and ``simulate
  --trajectory mirror --recording`` read it.
* The skeleton (:func:`write_skeleton`): LSL-Kinect's own CSV (the ``lsl-kinect`` layout), its
  preamble with the nominal rate, ``TimeSpan`` (the stream's Unix-time channel, ms) and every
  other channel under its label, one row per sample as it came, so that ``marse ingest kinect``
  reads the frames the loop read.
"""

from pathlib import Path

import numpy as np

from marsecli.errors import InputError
from marsecli.io.textout import text_file, write_csv
from marsecli.live.lsl_input import Received

__all__ = ["write_capture", "write_skeleton"]

_COMMENT = "generator : marse live mirror"


def write_capture(
    folder: Path,
    streams: dict[tuple[str, str], Received],
    unix_offset: float,
    order: list[int],
) -> list[str]:
    """Write every stream's samples (``(band, kind)`` → what it delivered) into ``folder``,
    orientations taken in ``order`` (the indices of x, y, z, w in the stream); stamps on
    LSL's clock are moved to Unix time by ``unix_offset`` s. Returns the files' relative
    paths."""
    unix = {
        key: np.asarray(got.t) + (0.0 if got.unix else unix_offset) for key, got in streams.items()
    }
    if any(not len(t) for t in unix.values()):
        empty = [got.spec.name for key, got in streams.items() if not len(unix[key])]
        raise InputError(f"nothing to record: no sample came on {', '.join(empty)}")
    stamp = int(min(float(t[0]) for t in unix.values()))
    written = []
    for (band, kind), got in streams.items():
        _, values = got.arrays()
        us = np.rint(unix[(band, kind)] * 1e6).astype(np.int64)
        if kind == "EMG":
            name, header = (
                f"emg-{stamp}.csv",
                "timestamp," + ",".join(f"emg{i}" for i in range(1, 9)),
            )
            rows, fmt = np.column_stack([us, np.rint(values)]), "%d"
        else:
            name, header = f"orientation-{stamp}.csv", "timestamp,x,y,z,w"
            rows, fmt = np.column_stack([us, values[:, order]]), ["%d"] + ["%.9g"] * 4
        write_csv(Path(folder) / band / name, header, rows, fmt, _COMMENT)
        written.append(f"{band}/{name}")
    return written


def write_skeleton(path: Path, got: Received, labels: list[str] | None) -> list[str]:
    """Write the skeleton stream's samples (``labels`` its channels', LSL-Kinect's when None)
    to the CSV ``path``. Returns the files written (none but ``path``)."""
    from marsecli.live.kinect_stream import skeleton_labels

    _, values = got.arrays()
    if not len(values):
        raise InputError(f"nothing to record: no sample came on {got.spec.name}")
    header = ["TimeSpan", *(labels or skeleton_labels())[1:]]
    preamble = (
        "Software : LSL_Kinect",
        f"Stream nominal rate : {got.spec.rate:g}",
        f"Sequence Name : {got.spec.name}",
        "generator : marse live kinect",
    )
    with text_file(Path(path), "\r\n") as out:
        out.cells(preamble)
        out.write("\r\n")
        out.cells(header)  # the stream's own labels: made inert (io/textout.py)
        out.numbers(values, ["%.6f"] + ["%.9g"] * (values.shape[1] - 1))
    return []
