"""Which Myo recorder wrote a file, which stream it holds and which session it belongs to.

A file's layout is recognised from its header (docs/formats.md, Myo), never from its name alone; the
name gives the session it belongs to and, for the two headers that several streams share, the
stream:

=================  ====================================================  =====================
layout             header                                                 file name
=================  ====================================================  =====================
myo-data-capture   ``timestamp,emg1,…,emg8``                              ``emg-<unix s>.csv``
                   ``timestamp,x,y,z,w`` (any order of x, y, z, w)        ``orientation-<s>.csv``
                   ``timestamp,roll,pitch,yaw`` (ignored: derived from    ``orientationEuler-…``
                   the quaternion by the logger)
                   ``timestamp,x,y,z``                                    ``accelerometer-…``,
                                                                          ``gyro-…``
myo-raw            ``timestamp,emg1,…,emg8,moving[,characteristic_num]``  ``<iso time>_emg.csv``
                   ``timestamp,ori_w,ori_x,ori_y,ori_z,accel_1…3,         ``<iso time>_imu.csv``
                   gyro_1…3``
myo-python         ``index,timestamp,0,1,…,7``                            ``<name>-emg.csv``
                   ``index,timestamp,orientation_x…w,gyroscope_x…z,       ``<name>-orientation``
                   acceleration_x…z``                                     ``.csv``, ``-meta.yaml``
=================  ====================================================  =====================

The myo-python / gesture-recorder layout follows the layout documented in docs/formats.md; no
public recorder writing it could be found to confirm it. Also recognised and ignored:
``labels*.csv`` (``start_us,end_us,movement``, read by the ingest) and the Myo Data Capture
user's session index (``timestamp,wear,description``).
"""

import re
from dataclasses import dataclass
from pathlib import Path

from marsecli.errors import InputError
from marsecli.io.csvtable import read_text_lines
from marsecli.io.paths import files_in
from marsecli.wrist.emg import MOVEMENTS

__all__ = [
    "GESTURE_NAMES",
    "LAYOUTS",
    "MyoFile",
    "gesture_movement",
    "no_emg",
    "read_meta_yaml",
    "recognise",
    "unknown_layout",
]

LAYOUTS = ("myo-data-capture", "myo-python", "myo-raw")
EMG8 = tuple(f"emg{i}" for i in range(1, 9))
_ORIENTATION_PY = (
    "index,timestamp,orientation_x,orientation_y,orientation_z,orientation_w,"
    "gyroscope_x,gyroscope_y,gyroscope_z,acceleration_x,acceleration_y,acceleration_z"
).split(",")
_IMU_RAW = "timestamp,ori_w,ori_x,ori_y,ori_z,accel_1,accel_2,accel_3,gyro_1,gyro_2,gyro_3"
_NAMES = {
    "myo-data-capture": re.compile(
        r"^(?P<stream>emg|orientation|orientationEuler|accelerometer|gyro)-(?P<key>\d+)\.csv$"
    ),
    "myo-raw": re.compile(r"^(?P<key>.+)_(?P<stream>emg|imu)\.csv$"),
    "myo-python": re.compile(r"^(?P<key>.+)-(?P<stream>emg|orientation|meta)\.(csv|ya?ml)$"),
}
#: Gesture names of recorders → the seven movements (also the movements' own names).
GESTURE_NAMES = {
    **{m: m for m in MOVEMENTS},
    "flexion": "wrist_flexion",
    "extension": "wrist_extension",
    "radial": "radial_deviation",
    "ulnar": "ulnar_deviation",
    "relax": "rest",
    "neutral": "rest",
    "pronate": "pronation",
    "supinate": "supination",
}


@dataclass(frozen=True)
class MyoFile:
    """One recognised file: ``layout`` (of :data:`LAYOUTS`), ``stream`` (``emg``,
    ``orientation``, ``imu`` (quaternion, accelerometer, gyroscope), ``accelerometer``, ``gyro``,
    ``euler``, ``labels``, ``index``), the ``session`` key from its name (``""`` when the name
    does not give one) and how it was recognised."""

    path: Path
    layout: str
    stream: str
    session: str
    header: tuple[str, ...]
    evidence: str

    @property
    def ignored(self) -> str:
        """Why the file is not read (empty when it is)."""
        return {
            "euler": "roll/pitch/yaw that the logger derives from the quaternion, which is read",
            "index": "the user's session index",
        }.get(self.stream, "")


def peek_header(path: Path) -> tuple[str, ...] | None:
    """The header of a CSV (first line that is not blank or ``#``), lower case, quotes and
    spaces removed; None for a file that is not text."""
    try:
        lines = read_text_lines(path)
    except InputError:
        return None
    for line in lines[:50]:
        text = line.strip()
        if text and not text.startswith("#"):
            sep = ";" if text.count(";") > text.count(",") else ","
            return tuple(f.strip().strip('"').strip().lower() for f in text.split(sep))
    return ()


def _name_key(path: Path, layout: str) -> tuple[str, str]:
    match = _NAMES[layout].match(path.name)
    return (match["key"], match["stream"]) if match else ("", "")


def recognise(path: Path) -> MyoFile | None:
    """The layout and stream of ``path`` from its header (module docstring), or None when it is
    not a Myo file."""
    path = Path(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        key, stream = _name_key(path, "myo-python")
        if stream == "meta":
            return MyoFile(path, "myo-python", "meta", key, (), "a …-meta.yaml beside the CSVs")
        return None
    if path.suffix.lower() != ".csv":
        return None
    header = peek_header(path)
    if not header:
        return None
    h = list(header)
    stripped = h[:-1] if h[-1] == "" else h  # one trailing separator
    said = f"header {','.join(stripped)}"
    if stripped == ["start_us", "end_us", "movement"]:
        return MyoFile(path, "", "labels", _label_key(path), header, said)
    if stripped == ["timestamp", "wear", "description"]:
        return MyoFile(path, "myo-data-capture", "index", "", header, said)
    if stripped[:1] == ["timestamp"] and tuple(stripped[1:9]) == EMG8:
        extra = stripped[9:]
        if not extra:
            key, _ = _name_key(path, "myo-data-capture")
            if not key:
                key, _ = _name_key(path, "myo-raw")
            return MyoFile(path, "myo-data-capture", "emg", key, header, said)
        if extra in (["moving"], ["moving", "characteristic_num"]):
            key, _ = _name_key(path, "myo-raw")
            return MyoFile(path, "myo-raw", "emg", key, header, said)
        return None
    if stripped == _IMU_RAW.split(","):
        key, _ = _name_key(path, "myo-raw")
        return MyoFile(path, "myo-raw", "imu", key, header, said)
    if stripped[:2] == ["index", "timestamp"] and stripped[2:] == [str(i) for i in range(8)]:
        key, _ = _name_key(path, "myo-python")
        return MyoFile(path, "myo-python", "emg", key, header, said)
    if stripped == _ORIENTATION_PY:
        key, _ = _name_key(path, "myo-python")
        return MyoFile(path, "myo-python", "orientation", key, header, said)
    key, name_stream = _name_key(path, "myo-data-capture")
    if stripped[:1] == ["timestamp"] and sorted(stripped[1:]) == ["w", "x", "y", "z"]:
        return MyoFile(path, "myo-data-capture", "orientation", key, header, said)
    if stripped == ["timestamp", "roll", "pitch", "yaw"]:
        return MyoFile(path, "myo-data-capture", "euler", key, header, said)
    if stripped == ["timestamp", "x", "y", "z"]:
        stream = {"accelerometer": "accelerometer", "gyro": "gyro"}.get(name_stream)
        if stream is None:
            lower = path.name.lower()
            stream = "accelerometer" if "accel" in lower else "gyro" if "gyro" in lower else ""
        if not stream:
            raise InputError(
                f"{path}:1: header timestamp,x,y,z is an accelerometer or a gyroscope; name the "
                "file accelerometer-<stamp>.csv or gyro-<stamp>.csv (Myo Data Capture)"
            )
        return MyoFile(path, "myo-data-capture", stream, key, header, f"{said} and its name")
    return None


def unknown_layout(path: Path) -> InputError:
    """The refusal of a CSV of no Myo layout, naming the separator when the header's fields are
    separated by tabs or spaces."""
    lines = [t.strip() for t in read_text_lines(path) if t.strip() and not t.startswith("#")]
    first = lines[0] if lines else ""
    cause = ""
    if first and "," not in first and ";" not in first and len(first.split()) > 1:
        name = "tabs" if "\t" in first else "spaces"
        cause = (
            f"the fields are separated by {name}, not by commas ({len(first.split())} fields); "
            f"replace the {name} by commas; "
        )
    return InputError(
        f"{path}:1: unknown layout; {cause}expected a Myo header (timestamp,emg1…emg8; "
        "timestamp,x,y,z,w; timestamp,ori_w,…; index,timestamp,0…7; …), or move the file out "
        "of the recording's folder"
    )


def no_emg(folder: Path) -> InputError:
    """The refusal of a folder where no EMG file was recognised, naming each file that looks
    like one (``emg`` in its name) and why it was not read."""
    unread = []
    for path in files_in(folder):
        if "emg" not in path.name.lower():
            continue
        try:
            f = recognise(path)
        except InputError as exc:
            unread.append(f"{path.name}: {str(exc).split(': ', 1)[-1]}")
            continue
        if f is not None and f.stream == "emg":
            continue
        if path.suffix.lower() != ".csv":
            why = "not a .csv file"
        elif f is not None:
            why = f"its header is a {f.stream} stream's"
        else:
            header = peek_header(path)
            why = f"header {','.join(header[:10])} is not a Myo EMG header" if header else "empty"
        unread.append(f"{path.name} ({why})")
    said = f"; not read: {'; '.join(unread)}" if unread else ""
    return InputError(f"{folder}: no EMG file in this armband folder{said}")


def _label_key(path: Path) -> str:
    match = re.match(r"^labels-(?P<key>.+)\.csv$", path.name)
    return match["key"] if match else ""


def read_meta_yaml(path: Path) -> dict[str, str]:
    """The ``key: value`` lines of a gesture recorder's ``…-meta.yaml`` (a flat mapping of
    scalars: the subset those files use; ``#`` comments, quotes and blank lines allowed)."""
    out: dict[str, str] = {}
    for k, line in enumerate(read_text_lines(path), start=1):
        text = line.split(" #", 1)[0].rstrip()
        if not text.strip() or text.lstrip().startswith(("#", "---", "...")):
            continue
        key, sep, value = text.partition(":")
        if not sep or not key.strip() or key.startswith((" ", "\t", "-")):
            raise InputError(
                f"{path}:{k}: '{line.strip()}' is not a 'key: value' line; the meta file must "
                "be a flat mapping such as 'gesture: wrist_flexion'"
            )
        out[key.strip()] = value.strip().strip("'\"")
    return out


def gesture_movement(name: str, mapping: dict[str, str] | None = None) -> str | None:
    """The movement a gesture name stands for: through ``mapping`` (the user's own names) when
    given, else :data:`GESTURE_NAMES` (``-``, spaces and case ignored); None if unknown."""
    folded = name.strip().lower().replace("-", "_").replace(" ", "_")
    if mapping is not None:
        return mapping.get(folded)
    return GESTURE_NAMES.get(folded) or GESTURE_NAMES.get(folded.removeprefix("wrist_"))


def gesture_from_name(stem: str, mapping: dict[str, str] | None = None) -> str | None:
    """The gesture named in a file's session key: the longest run of its ``-``-separated parts
    that names a movement (``s01-wrist_flexion-3`` → ``wrist_flexion``)."""
    parts = stem.split("-")
    for size in range(len(parts), 0, -1):
        for start in range(len(parts) - size + 1):
            candidate = "-".join(parts[start : start + size])
            if gesture_movement(candidate, mapping):
                return candidate
    return None
