"""A small TOML description of any other Kinect logger's CSV (``--layout LAYOUT.toml``).

Columns are named as the header writes them, or numbered from 1 in a header-less file::

    header = true                  # optional: true, false, or detected when omitted
    time = "Time"                  # optional: the time column (else frames at rate)
    time_unit = "ms"               # optional: s, ms, us, ticks or datetime (else detected)
    rate = 30                      # optional: frames per second (needed without a usable time)
    state = "levels"               # conf | levels | inferred | text | none
    position_unit = "m"            # m or mm
    [joints]                       # x, y, z[, state] of each joint of the arm ingested
    ShoulderRight = ["sx", "sy", "sz", "ss"]
    ElbowRight = ["ex", "ey", "ez", "es"]
    WristRight = ["wx", "wy", "wz", "ws"]
    HandRight = ["hx", "hy", "hz", "hs"]
"""

import difflib
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from marsecli.errors import InputError
from marsecli.ingest.kinect_sdk import ARM_JOINTS, JOINT_NAMES
from marsecli.ingest.kinect_states import ENCODINGS
from marsecli.ingest.timebase import FRAME_RATES, TIME_UNITS
from marsecli.io.csvtable import CsvTable
from marsecli.io.inputs import read_toml
from marsecli.settings import bounded, build_settings, did_you_mean

__all__ = ["KinectLayout", "load_layout"]

_SCALE = {"m": 1.0, "mm": 1e-3}


@dataclass(frozen=True)
class _LayoutTable:
    """The layout file's keys besides ``[joints]`` (module docstring), their types and bounds:
    a column is a header name or a number from 1."""

    header: bool | None = None
    time: str | int | None = bounded(None, min=1, max=1 << 20)
    time_unit: Literal[(*TIME_UNITS, "datetime")] | None = None
    rate: float | None = bounded(None, min=FRAME_RATES[0], max=FRAME_RATES[1])  # frames/s
    state: Literal[ENCODINGS] = "levels"
    position_unit: Literal[tuple(_SCALE)] = "m"


@dataclass(frozen=True)
class KinectLayout:
    """A parsed layout file: ``joints`` maps joint names to their column references."""

    source: str
    joints: dict[str, tuple[str | int, ...]]
    state: str = "levels"
    time: str | int | None = None
    time_unit: str | None = None
    rate: float | None = None
    header: bool | None = None
    position_scale: float = 1.0

    def index(self, table: CsvTable, ref: str | int) -> int:
        """The 0-based column of a reference (a header name, or a 1-based number)."""
        if isinstance(ref, int):
            if not 1 <= ref <= table.width:
                raise InputError(f"{self.source}: column {ref} is beyond the file's {table.width}")
            return ref - 1
        found = table.column(ref)
        if found is None:
            near = difflib.get_close_matches(ref, table.header, n=1)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            raise InputError(f"{self.source}: {table.path} has no column '{ref}'{hint}")
        return found


def load_layout(path: Path) -> KinectLayout:
    """Read and check a layout file (module docstring)."""
    path = Path(path)
    data, _ = read_toml(path, "layout file")
    table = build_settings(_LayoutTable, data, str(path), extra=("joints",))
    state, unit, rate, header = table.state, table.time_unit, table.rate, table.header
    joints = data.get("joints")
    if not isinstance(joints, dict) or not joints:
        raise InputError(f"{path}: needs a [joints] table: joint = [x, y, z, state] columns")
    width = 3 if state == "none" else 4
    for name, refs in joints.items():
        if name not in JOINT_NAMES:
            raise InputError(
                f"{path}: unknown joint '{name}' in [joints]{did_you_mean(name, JOINT_NAMES)}"
            )
        if not isinstance(refs, list) or len(refs) != width or not all(_column(r) for r in refs):
            raise InputError(
                f"{path}: joints.{name} needs {width} column names or numbers "
                f"(x, y, z{', state' if width == 4 else ''})"
            )
    if not any(all(f"{j}{side}" in joints for j in ARM_JOINTS) for side in ("Right", "Left")):
        raise InputError(
            f"{path}: [joints] needs Shoulder, Elbow, Wrist and Hand of one arm "
            "(e.g. ShoulderRight … HandRight)"
        )
    time = table.time
    if time is None and rate is None:
        raise InputError(f"{path}: give the time column (time = …) or the frame rate (rate = …)")
    return KinectLayout(
        source=str(path),
        joints={k: tuple(v) for k, v in joints.items()},
        state=state,
        time=time,
        time_unit=unit,
        rate=rate,
        header=header,
        position_scale=_SCALE[table.position_unit],
    )


def _column(ref: object) -> bool:
    """Whether ``ref`` names a column: a header name, or a number from 1."""
    if isinstance(ref, str):
        return bool(ref)
    return isinstance(ref, int) and not isinstance(ref, bool) and 1 <= ref <= 1 << 20
