"""The EMG window set of ``marse ingest myo`` and ``marse ingest ninapro`` (``contracts.EMG``) as a
record: the windows' features, labels and split with their units, each recording's raw streams,
and what the ingest says of them, read and written here alone (docs/artifacts.md). A read
refuses, in one line naming the file, a set without windows, labels that are not whole numbers,
feature pairs that are not 16 finite values a window, and split indices that are not rows."""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import SchemaError
from marsecli.io.artifacts import require, require_indices, require_shaped
from marsecli.io.contracts import EMG
from marsecli.io.records import units, write_record

__all__ = ["STREAM_UNITS", "EmgSet"]

#: The units of a recording's raw streams (``recordings/<k>/<armband>/<stream>``), by stream.
STREAM_UNITS = {
    "emg": "counts (int8)",
    "emg_t": "s",
    "emg_segment": "segment of the sample clock",
    "imu_t": "s",
    "quat": "unit quaternion (x, y, z, w)",
    "accel": "g",
    "accel_t": "s",
    "gyro": "deg/s",
    "gyro_t": "s",
}
_COUNTS = "counts"
_INDEX = "window index"
_STREAMS = "recordings/"
#: The T5.2 feature pairs' datasets (``wrist.emg.FEATURE_PAIRS``, which io/ sits below).
_PAIRS = ("windows/wl_wl", "windows/mav_mav", "windows/wl_mav")


@dataclass(frozen=True)
class EmgSet:
    """Labelled EMG windows (one row a window) of one or more recordings, split.

    The windows: end time ``t``, MAV and WL per channel, the class ``label`` (an index into
    ``classes``, -1 unlabelled), the T5.2 pairs (16 values: a window with its predecessor),
    the first sample of each window in its recording's EMG (``start``, Myo only) and its
    recording (``recording``); the ``train``/``val``/``test`` splits as window indices; the
    raw ``streams`` by dataset name (``recordings/<k>/<armband>/<stream>``, units
    :data:`STREAM_UNITS`). Attributes: the window and its ``step`` (samples), the split's
    seed, the ``source`` (``myo``, ``ninapro-db5``), whether ``synthetic``, and the ingest's
    account: Myo's per-recording ``recordings``, ``emg_saturated_s`` and ``windows_by_cause``,
    NinaPro's ``armband`` and ``label_numbering`` (None where the source has none).
    """

    t: NDArray = field(metadata=units("s", "windows/t"))
    mav: NDArray = field(metadata=units(_COUNTS, "windows/mav"))
    wl: NDArray = field(metadata=units(_COUNTS, "windows/wl"))
    label: NDArray = field(metadata=units("class index (-1 unlabelled)", "windows/label"))
    wl_wl: NDArray = field(metadata=units(_COUNTS, "windows/wl_wl"))
    mav_mav: NDArray = field(metadata=units(_COUNTS, "windows/mav_mav"))
    wl_mav: NDArray = field(metadata=units(_COUNTS, "windows/wl_mav"))
    start: NDArray | None = field(
        metadata=units("first sample of the window in its recording's EMG", "windows/start")
    )
    recording: NDArray = field(metadata=units("index into the recordings", "windows/source"))
    train: NDArray = field(metadata=units(_INDEX, "split/train"))
    val: NDArray = field(metadata=units(_INDEX, "split/val"))
    test: NDArray = field(metadata=units(_INDEX, "split/test"))
    streams: Mapping[str, NDArray] = field(default_factory=dict)
    window: int = 0
    step: int = 0
    split_seed: int = 0
    source: str = ""
    synthetic: bool = False
    classes: tuple[str, ...] | None = None
    armband: int | None = None
    label_numbering: Sequence[str] | None = None
    recordings: Sequence[Mapping[str, Any]] | None = None
    emg_saturated_s: Sequence[Mapping[str, float]] | None = None
    windows_by_cause: Mapping[str, int] | None = None
    inputs: Sequence[Mapping[str, str]] = ()

    def write(self, path: Path) -> None:
        """Write the set to ``path`` (atomically)."""
        said = {
            "armband": self.armband,
            "label_numbering": None if self.label_numbering is None else list(self.label_numbering),
            "synthetic": self.synthetic,
            "recordings": None if self.recordings is None else list(self.recordings),
            "emg_saturated_s": None if self.emg_saturated_s is None else list(self.emg_saturated_s),
            "windows_by_cause": self.windows_by_cause,
        }
        attrs = {
            "window": self.window,
            "step": self.step,
            "split_seed": self.split_seed,
            "source": self.source,
            **{key: value for key, value in said.items() if value is not None},
            "classes": list(self.classes or ()),
        }
        streams = {
            name: (values, STREAM_UNITS.get(name.split("/")[-1], "-"))
            for name, values in self.streams.items()
        }
        write_record(path, self, EMG.schema, attrs, streams)

    @classmethod
    def read(cls, path: Path) -> "EmgSet":
        """The set at ``path`` (module docstring for what is refused)."""
        artifact = EMG.read(path)
        windows = np.shape(artifact.data.get("windows/label", ()))[:1] or (0,)
        shapes = {"windows/label": windows, **{name: (*windows, 16) for name in _PAIRS}}
        checked = require_shaped(artifact, path, shapes)
        label = checked["windows/label"]
        if not windows[0] or np.any(label != np.floor(label)):
            raise SchemaError(f"{path}: holds no window, or labels that are not whole numbers")
        splits = {
            name: require_indices(artifact, path, f"split/{name}", windows[0])
            for name in ("train", "val", "test")
        }

        def optional(name: str) -> NDArray | None:
            return require(artifact, name) if name in artifact.data else None

        attrs = artifact.attrs
        return cls(
            t=require(artifact, "windows/t"),
            mav=require(artifact, "windows/mav"),
            wl=require(artifact, "windows/wl"),
            label=label,
            **{name.split("/")[1]: checked[name] for name in _PAIRS},
            start=optional("windows/start"),
            recording=require(artifact, "windows/source"),
            **splits,
            streams={k: v for k, v in artifact.data.items() if k.startswith(_STREAMS)},
            window=attrs.get("window", 0),
            step=attrs.get("step", 0),
            split_seed=attrs.get("split_seed", 0),
            source=attrs.get("source", ""),
            synthetic=attrs.get("synthetic", False),
            classes=None if "classes" not in attrs else tuple(attrs["classes"]),
            armband=attrs.get("armband"),
            label_numbering=attrs.get("label_numbering"),
            recordings=attrs.get("recordings"),
            emg_saturated_s=attrs.get("emg_saturated_s"),
            windows_by_cause=attrs.get("windows_by_cause"),
            inputs=tuple(artifact.inputs),
        )
