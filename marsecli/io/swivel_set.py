"""The swivel training set of ``marse ingest kinect`` (``contracts.KINECT``: Kinect motions in the
robot's base frame) as a record: each frame's joints, swivel angle, wrist target and HIK with
their units, a seeded split, and what the ingest says of each recording, read and written here
alone (docs/artifacts.md). A read refuses, in one line naming the file, a set without frames,
targets ``h`` or swivel angles that are not finite or not one row a frame, and split indices
that are not frames."""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import SchemaError
from marsecli.io.artifacts import require, require_indices, require_shaped
from marsecli.io.contracts import KINECT
from marsecli.io.records import dataset_units, units, write_record

__all__ = ["FRAME_FIELDS", "SwivelSet"]

_BASE = "m (base frame)"
_FRAME = "frame index"


@dataclass(frozen=True)
class SwivelSet:
    """Kinect frames kept by the ingest, one row a frame (of every recording, in order).

    Each frame: its time ``t``, the shoulder, elbow, wrist and hand positions, the swivel angle
    ``psi`` (3.31) and the elbow's ``flexion``, the robot's wrist ``target`` and orientation
    ``o`` (3.35), the robot's joints ``q`` by HIK, the ``line`` it was read from, the GP's input
    ``h`` (target and orientation) and its recording (``source``, an index into ``inputs``);
    the ``train``/``val``/``test`` splits as frame indices. Attributes: the frames ``counts``
    by cause, the ``arm`` (side) and joint ``limits`` used, the split's seed, whether
    ``synthetic``, and each recording's account (``recordings``).
    """

    t: NDArray = field(
        metadata=units("s (Unix, or from the recording's start: see recordings[k].clock.origin)")
    )
    shoulder: NDArray = field(metadata=units(_BASE))
    elbow: NDArray = field(metadata=units(_BASE))
    wrist: NDArray = field(metadata=units(_BASE))
    hand: NDArray = field(metadata=units(_BASE))
    psi: NDArray = field(metadata=units("rad"))
    flexion: NDArray = field(metadata=units("rad"))
    target: NDArray = field(metadata=units("m (base frame, robot wrist target)"))
    o: NDArray = field(metadata=units("rad (3.35)"))
    q: NDArray = field(metadata=units("rad (robot HIK)"))
    line: NDArray = field(metadata=units("line of the frame in its recording"))
    h: NDArray = field(metadata=units("m, m, m, rad, rad, rad"))
    source: NDArray = field(metadata=units("index into inputs"))
    train: NDArray = field(metadata=units(_FRAME, "split/train"))
    val: NDArray = field(metadata=units(_FRAME, "split/val"))
    test: NDArray = field(metadata=units(_FRAME, "split/test"))
    counts: Mapping[str, int] = field(default_factory=dict)
    arm: str = ""
    limits: str = ""
    split_seed: int = 0
    synthetic: bool = False
    recordings: Sequence[Mapping[str, Any]] = ()
    inputs: Sequence[Mapping[str, str]] = ()

    def write(self, path: Path) -> None:
        """Write the set to ``path`` (atomically)."""
        attrs = {
            "counts": dict(self.counts),
            "arm": self.arm,
            "limits": self.limits,
            "split_seed": self.split_seed,
            "synthetic": self.synthetic,
            "recordings": list(self.recordings),
        }
        write_record(path, self, KINECT.schema, attrs)

    @classmethod
    def read(cls, path: Path) -> "SwivelSet":
        """The set at ``path`` (module docstring for what is refused)."""
        artifact = KINECT.read(path)
        frames = np.shape(artifact.data.get("psi", ()))[:1] or (0,)
        checked = require_shaped(artifact, path, {"h": (*frames, 6), "psi": frames})
        if not frames[0]:
            raise SchemaError(f"{path}: holds no frame")
        rows = {
            name: require(artifact, name)
            for name in dataset_units(cls)
            if name not in checked and not name.startswith("split/")
        }
        splits = {
            name: require_indices(artifact, path, f"split/{name}", frames[0])
            for name in ("train", "val", "test")
        }
        attrs = artifact.attrs
        return cls(
            **rows,
            **checked,
            **splits,
            counts=attrs.get("counts", {}),
            arm=attrs.get("arm", ""),
            limits=attrs.get("limits", ""),
            split_seed=attrs.get("split_seed", 0),
            synthetic=attrs.get("synthetic", False),
            recordings=attrs.get("recordings", ()),
            inputs=tuple(artifact.inputs),
        )


#: The datasets of each frame as a recording gives them (every one before the GP's input ``h``),
#: in order.
_DATASETS = tuple(dataset_units(SwivelSet))
FRAME_FIELDS = _DATASETS[: _DATASETS.index("h")]
