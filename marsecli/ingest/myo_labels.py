"""The labels of a Myo recording (docs/formats.md, Myo, "Labels"), from one of:

* ``labels.csv`` (``start_us,end_us,movement``; ``labels-<session>.csv`` first when a folder
  holds several sessions) at the session's root;
* a label column of the EMG file (``[myo] label``): each row's value, mapped to a movement by
  ``--gestures``, else by the layout's ``[myo.labels]``, else by its name (``wrist_flexion``,
  ``flexion``, …); with ``--classes`` a value that is one of the user's classes is kept as it
  is. Rows whose value is none of the classes stay unlabelled, said in the notes; a recording
  none of whose values is a class is refused;
* one gesture per file (``[myo] gesture = "name"``): the ``gesture:`` of its ``…-meta.yaml`` or
  its file name, mapped by ``--gestures`` first, else by its own name; with ``--gestures``, a
  file whose gesture is neither is left out (:data:`LEFT_OUT`), else refused.
"""

import re
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.io.csvtable import is_number, read_csv, read_text_lines
from marsecli.io.paths import is_file
from marsecli.wrist.emg import MOVEMENTS

__all__ = [
    "GESTURE_NAMES",
    "LEFT_OUT",
    "check_gestures",
    "gesture_from_name",
    "gesture_movement",
    "label_value",
    "read_labels",
    "read_meta_yaml",
    "row_labels",
    "session_labels",
]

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
#: The label source of a recording whose gesture ``--gestures`` does not map: left out.
LEFT_OUT = "left out"
#: The labels of a window-length before and after the EMG that need not be covered, s.
_SLACK_S = 40 / 200.0
Labels = tuple[NDArray, NDArray, NDArray]


def read_meta_yaml(path: Path) -> dict[str, str]:
    """The ``key: value`` lines of a gesture recorder's ``…-meta.yaml`` (a flat mapping of
    scalars: the subset those files use; ``#`` comments, quotes and blank lines allowed; a key
    with no value followed by ``- item`` lines, such as the recorder's ``files:``, gives its
    items joined by ``, ``)."""
    out: dict[str, str] = {}
    listing = None
    for k, line in enumerate(read_text_lines(path), start=1):
        text = line.split(" #", 1)[0].rstrip()
        if not text.strip() or text.lstrip().startswith(("#", "---", "...")):
            continue
        if listing is not None and text.lstrip().startswith("- "):
            item = text.lstrip()[2:].strip().strip("'\"")
            out[listing] = f"{out[listing]}, {item}" if out[listing] else item
            continue
        key, sep, value = text.partition(":")
        if not sep or not key.strip() or key.startswith((" ", "\t", "-")):
            raise InputError(
                f"{path}:{k}: '{line.strip()}' is not a 'key: value' line; the meta file must "
                "be a flat mapping such as 'gesture: wrist_flexion'"
            )
        out[key.strip()] = value.strip().strip("'\"")
        listing = key.strip() if not value.strip() else None
    return out


def gesture_movement(name: str, mapping: dict[str, str] | None = None) -> str | None:
    """The movement a gesture name stands for: through ``mapping`` (the user's own names) when
    given, else :data:`GESTURE_NAMES` (``-``, spaces and case ignored); None if unknown."""
    folded = name.strip().lower().replace("-", "_").replace(" ", "_")
    if mapping is not None:
        return mapping.get(folded)
    return GESTURE_NAMES.get(folded) or GESTURE_NAMES.get(folded.removeprefix("wrist_"))


def gesture_from_name(stem: str, mapping: dict[str, str] | None = None) -> str | None:
    """The gesture named in a file's session key: the longest run of its parts (separated by
    ``-`` or ``_``) that names a movement (``s01-wrist_flexion-3`` → ``wrist_flexion``,
    ``anna_fist_a`` → ``fist`` among the user's classes)."""
    parts = re.split(r"([-_])", stem)  # words at even places, their separators between
    words = len(parts) // 2 + 1
    for size in range(words, 0, -1):
        for start in range(words - size + 1):
            candidate = "".join(parts[2 * start : 2 * (start + size) - 1])
            if gesture_movement(candidate, mapping):
                return candidate
    return None


def _own(classes: tuple[str, ...]) -> dict[str, str] | None:
    return None if tuple(classes) == MOVEMENTS else {c: c for c in classes}


def _file_class(gesture: str, gestures: dict[str, str] | None, own, lookup=None) -> str | None:
    """A file's class: its gesture through the user's ``--gestures`` first, else by the
    classes' own names, each by ``lookup`` (:func:`gesture_movement` unless given, e.g.
    :func:`gesture_from_name` for a file's name)."""
    lookup = lookup or gesture_movement
    return (gestures and lookup(gesture, gestures)) or lookup(gesture, own)


def check_gestures(gestures: dict[str, str] | None, classes: tuple[str, ...]) -> None:
    """Refuse a ``--gestures`` pair whose movement is none of ``classes``."""
    for name, movement in (gestures or {}).items():
        if movement not in classes:
            raise InputError(
                f"--gestures {name}={movement}: '{movement}' is none of the classes "
                f"{', '.join(classes)}"
            )


def read_labels(
    path: Path, classes: tuple[str, ...] = MOVEMENTS
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """``labels.csv`` → start and end (s), class indices, file lines; refuse bad rows."""
    table = read_csv(path, header=True)
    if [h.strip().lower() for h in table.header] != ["start_us", "end_us", "movement"]:
        raise InputError(
            f"{path}:{max(table.header_line, 1)}: expected the header start_us,end_us,movement"
        )
    if not len(table.rows):
        raise InputError(f"{path}:{table.header_line + 1}: no labels after the header")
    times = table.numbers([0, 1])
    names = table.text(2)
    for k, name in enumerate(names):
        if name not in classes:
            raise InputError(
                f"{table.where(k)}: column movement: unknown movement '{name}'; use one of "
                f"{', '.join(classes)}"
            )
        if not times[k, 1] > times[k, 0]:
            raise InputError(f"{table.where(k)}: column end_us: end_us must be after start_us")
    classes_of = np.array([classes.index(n) for n in names])
    return times[:, 0] * 1e-6, times[:, 1] * 1e-6, classes_of, table.lines.copy()


def label_value(text: str) -> str:
    """A label value as text: a whole number written as a float (``3.0``, ``3e+00``) as ``3``."""
    text = text.strip()
    if is_number(text) and "," not in text:
        number = float(text)
        if number.is_integer():
            return str(int(number))
    return text


def _movement(value: str, names: dict[str, str], gestures, classes) -> str | None:
    """The class a row's label value stands for (module docstring), or None."""
    mapped = gesture_movement(value, gestures) if gestures else None
    if mapped:
        return mapped
    if tuple(classes) != MOVEMENTS:
        return value if value in classes else names.get(value)
    return names.get(value) or gesture_movement(value)


def row_labels(
    t: NDArray, values: list[str], names: dict[str, str], gestures, classes, where: str
) -> tuple[Labels, list[str]]:
    """A label column's rows as (start s, end s, class) runs of rows of one class over the
    sample times ``t``, and notes on the values mapped and the rows left unlabelled."""
    text = np.array([label_value(v) for v in values])
    found, inverse = np.unique(text, return_inverse=True)
    mapped = [_movement(v, names, gestures, classes) for v in found]
    index = np.array([classes.index(m) if m in classes else -1 for m in mapped])
    if not (index >= 0).any():
        raise InputError(
            f"{where}: column label: the labels {', '.join(found[:10])} are none of "
            f"{', '.join(classes)}; map them with --gestures VALUE=MOVEMENT,… or keep them as "
            "your own classes with --classes",
            remedy="gestures",
        )
    per_row = index[inverse]
    cut = np.flatnonzero(np.diff(per_row)) + 1
    starts, ends = np.r_[0, cut], np.r_[cut, len(per_row)] - 1
    keep = per_row[starts] >= 0
    counts = np.bincount(inverse, minlength=len(found))
    said = ", ".join(f"{v} → {m}" for v, m, k in zip(found, mapped, index, strict=True) if k >= 0)
    notes = [f"labels from the label column, per row: {said}"]
    notes += [
        f"label '{v}' ({int(n)} rows) is none of the classes: its rows are unlabelled"
        for v, n, k in zip(found, counts, index, strict=True)
        if k < 0
    ]
    runs = (t[starts[keep]], t[ends[keep]], per_row[starts[keep]])
    return runs, notes


def session_labels(folder: Path, key: str, fore, gestures, classes) -> tuple:
    """The labels of a recording whose forearm (or only) armband is ``fore`` (module
    docstring): ``(labels or None, files read, meta, where they came from, notes)``."""
    t0, t1 = fore.emg_t[0], fore.emg_t[-1]
    for name in (f"labels-{key}.csv", "labels.csv"):
        label_file = folder / name
        if not is_file(label_file):
            continue
        starts, ends, found, where = read_labels(label_file, classes)
        near = (ends > t0) & (starts < t1)
        if not near.any():
            if name != "labels.csv" or key == "":
                near = np.ones_like(near)
            else:
                continue
        starts, ends, found, where = starts[near], ends[near], found[near], where[near]
        if starts.min() > t0 + _SLACK_S or ends.max() < t1 - _SLACK_S:
            line = (
                where[np.argmin(starts)] if starts.min() > t0 + _SLACK_S else where[np.argmax(ends)]
            )
            raise InputError(
                f"{label_file}:{line}: labels cover {starts.min():.3f}–{ends.max():.3f} s but "
                f"the EMG runs {t0:.3f}–{t1:.3f} s; label the whole recording"
            )
        return (starts, ends, found), [label_file], {}, "labels.csv", []
    if fore.row_labels is not None:
        labels, notes = row_labels(
            fore.emg_t, fore.row_labels, fore.label_names, gestures, classes, str(fore.files[0])
        )
        return labels, [], {}, "label column", notes
    if fore.gesture_per_file:
        return _file_gesture(folder, key, fore, gestures, classes)
    return None, [], {}, "", []


def _file_gesture(folder: Path, key: str, fore, gestures, classes) -> tuple:
    """One gesture per file: from its ``<key>-meta.yaml`` (``gesture:``) or its name."""
    t0, t1 = fore.emg_t[0], fore.emg_t[-1]
    meta_file = folder / f"{key}-meta.yaml"
    meta, files, gesture = {}, [], None
    if is_file(meta_file):
        meta = read_meta_yaml(meta_file)
        files.append(meta_file)
        gesture = meta.get("gesture")
    own = _own(classes)
    named = _file_class(key, gestures, own, gesture_from_name)
    gesture = gesture or named
    movement = _file_class(gesture, gestures, own) if gesture else None
    if movement is None:
        said = f"gesture '{gesture}'" if gesture else "no gesture"
        if gestures:
            why = f"{said} is" if gesture else "its name holds no gesture that is"
            return None, files, meta, LEFT_OUT, [f"{why} neither in --gestures nor a class"]
        raise InputError(
            f"{meta_file if is_file(meta_file) else fore.files[0]}: {said}; expected one of "
            f"{', '.join(classes)} (in the file name or the meta.yaml's 'gesture:')",
            remedy="gestures",
        )
    if named and _file_class(named, gestures, own) != movement:
        raise InputError(
            f"{meta_file}: gesture '{gesture}' but the file name says '{named}'; fix one"
        )
    meta["movement"] = movement
    labels = (np.array([t0 - 1.0]), np.array([t1 + 1.0]), np.array([classes.index(movement)]))
    return labels, files, meta, movement, []
