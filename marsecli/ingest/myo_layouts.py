"""Which Myo layout a file is written in, which stream it holds and which session it belongs to.

The layouts marse knows are layout descriptions (:mod:`marsecli.ingest.layout`, package data
``layouts/myo/*.toml``, docs/formats.md, Myo); a user's ``--layout FILE.toml`` is read by the
same code. A file is recognised from its content (its header, or the width of a header-less
file: each built-in's ``[match]``), and from its name only where two streams share a header
(``[match] name``: Myo Data Capture's accelerometer and gyroscope); its name gives the session
(``file``). The first built-in whose ``[match]`` holds wins, in file-name order (of header-less
EMG layouts, one whose EMG columns hold whole int8 counts on the first line first, written as
integers or as floats such as ``-3.0``):

=========================  ============================================  ===================
layout (artifact's name)   header                                        file name
=========================  ============================================  ===================
myo-data-capture           ``timestamp,emg1,…,emg8``; ``timestamp,x,y,z,w``  ``emg-<unix s>.csv``,
                           (any order); ``timestamp,x,y,z``;              ``orientation-``,
                           ``timestamp,roll,pitch,yaw`` (ignored)        ``accelerometer-``…
myo-raw                    ``timestamp,emg1,…,emg8,moving[,…]``; IMU     ``<iso>_emg.csv``
                           ``time,e1,…,e8`` (s since the start)        ``EMG Scan <date>``
                           both without ``timestamp`` (200/50 Hz)
myo-python                 ``index,timestamp,0,…,7``; orientation        ``<name>-emg.csv``
myo-sdk-sample             ``Timestamp,Electrode 1,…,8,Marker`` (ms)     any
                           (after a title line too); IMU, Angle files
myo-python-collector       ``timestamp;ch0;…;ch7;label`` (µs)            any
myo-gesture-set            none: 8 EMG + label per row, 200 Hz           ``<gesture>.txt``
myo-python-savetxt         none: 8 EMG + quaternion per row, 200 Hz      ``<rep>-<gesture>-…``
myo-getmyoemg              none: 8 EMG + Unix s; accel, gyro, orient     ``emg.txt``, …
myo-labelled-capture       none: µs stamp, text label, 8 EMG             any
myo-python-segmenter       none: 8 EMG, 200 Hz                           ``<p>_<gesture>_a.txt``
myo-emg-only               none: 8 EMG (``-3.0`` a count), 200 Hz        any
myo-emg-64                 none: 8 samples x 8 EMG + class, 200 Hz      any
                           none: µs stamp, 8 samples x 8 EMG              any
uci-emg-gestures           ``time<tab>channel1…8<tab>class`` (volts)     any
myo-stamped-emg            none: a stamp then 8 EMG                      any
pyomyo                     ``Channel_1,…,Channel_8``; ``quat1…4,acc1…3,…``  any (no time)
=========================  ============================================  ===================
"""

import difflib
import fnmatch
from dataclasses import dataclass
from pathlib import Path

from marsecli.errors import InputError
from marsecli.ingest.layout import Layout, builtin_layouts, fold
from marsecli.ingest.myo_layout import IGNORED_STREAMS
from marsecli.io.csvtable import SEPARATORS, is_number, read_text_lines
from marsecli.io.csvtext import sniff, split
from marsecli.io.paths import files_in

__all__ = [
    "EMG8",
    "MyoFile",
    "ignored_by",
    "looks_like_myo",
    "no_emg",
    "recognise",
    "unknown_layout",
]

EMG8 = tuple(f"emg{i}" for i in range(1, 9))
#: The suffixes of the files a folder's text files are looked at (others are skipped).
TEXT_SUFFIXES = (".csv", ".txt", ".tsv", ".dat")


@dataclass(frozen=True)
class MyoFile:
    """One recognised file: ``layout`` (the recording's layout, as the artifact names it),
    ``stream`` (``emg``, ``orientation``, ``imu`` (quaternion, accelerometer, gyroscope),
    ``accelerometer``, ``gyro``, ``euler``, ``labels``, ``index``, ``meta``, or ``extra``: a
    file not read, ``evidence`` saying why), the ``session``
    key from its name (``""`` when the name gives none), how it was recognised, and the layout
    description it is read by (``spec``; None for a gesture recorder's meta.yaml)."""

    path: Path
    layout: str
    stream: str
    session: str
    header: tuple[str, ...]
    evidence: str
    spec: Layout | None = None

    @property
    def ignored(self) -> str:
        """Why the file is not read (empty when it is)."""
        if self.stream == "extra":
            return self.evidence
        if self.stream not in IGNORED_STREAMS:
            return ""
        why = self.spec.device_spec.why if self.spec is not None else ""
        return why or IGNORED_STREAMS[self.stream]


@dataclass(frozen=True)
class _Head:
    """A file's first line that is not blank or a comment, split into fields."""

    fields: tuple[str, ...]
    separator: str | None
    line: int
    comments: str

    @property
    def numeric(self) -> bool:
        return all(is_number(f) for f in self.fields if f)


def _head(path: Path, separator: str | None = None, skip: int = 0) -> _Head | None:
    """The first line of a text file that is not blank or a comment (after the ``skip`` first
    lines: a ``[text] skip``), split at ``separator`` (a ``[text] separator``; sniffed as the
    CSV reader does when None); None for a file that is not text, no fields for one without
    such a line."""
    try:
        lines = read_text_lines(path)
    except InputError:
        return None
    comments = []
    texts = [(k, t.strip().lstrip("\ufeff")) for k, t in enumerate(lines[:1000], start=1)]
    texts = [(k, t) for k, t in texts if t and k > skip]
    for n, (k, text) in enumerate(texts):
        if text.startswith("#"):
            comments.append(text)
            continue
        following = next((t for _, t in texts[n + 1 :] if not t.startswith("#")), "")
        sep = SEPARATORS[separator] if separator else sniff(text, following)
        fields = [f.strip().strip('"').strip() for f in split(text, sep)]
        if len(fields) > 1 and fields[-1] == "":
            fields.pop()  # one trailing separator
        return _Head(tuple(fields), sep, k, "\n".join(comments))
    return _Head((), ",", 0, "\n".join(comments))


def _numbers_where(layout: Layout, head: _Head) -> bool:
    """Whether a header-less layout's first line holds numbers where the layout reads them
    (its numbered columns and time column; every field when it numbers none)."""
    columns = list(layout.device_spec.numbered_columns())
    if isinstance(layout.time.column, int):
        columns.append(layout.time.column)
    if not columns:
        return head.numeric
    return all(c <= len(head.fields) and is_number(head.fields[c - 1]) for c in columns)


def _counts_where(layout: Layout, head: _Head) -> bool:
    """Whether a header-less EMG layout's EMG columns hold whole int8 counts on the first line
    (always true of other layouts)."""
    spec = layout.device_spec
    if layout.text.header_rows != 0 or layout.stream != "emg" or spec.emg_scale != 1:
        return True
    fields = [head.fields[c - 1] for c in spec.emg_columns() if isinstance(c, int)]
    return all(is_count(f) for f in fields)


def is_count(field: str) -> bool:
    """Whether a field is a raw EMG sample: a whole int8 count however written (``-3``,
    ``-3.0``, numpy's ``-3.000000000000000000e+00``)."""
    if not is_number(field):
        return False
    value = float(field.replace(",", "."))
    return -128 <= value <= 127 and value.is_integer()


def _fits(layout: Layout, path: Path, head: _Head) -> bool:
    """Whether every key of the layout's ``[match]`` holds for the file."""
    match = layout.match
    if not (match.header or match.width or match.preamble):
        return False
    if layout.text.header_rows == 0 and not _numbers_where(layout, head):
        return False
    if match.header and not match.header_matches(head.fields):
        return False
    if match.width and len(head.fields) not in match.width:
        return False
    if match.preamble and match.preamble.lower() not in head.comments.lower():
        return False
    return match.name_matches(path.name)


def _file(path: Path, layout: Layout, head: _Head, evidence: str) -> MyoFile:
    family = layout.device_spec.family or layout.name
    return MyoFile(
        path, family, layout.stream, layout.session_of(path.name) or "", head.fields, evidence,
        layout,
    )  # fmt: skip


def _said(layout: Layout, head: _Head) -> str:
    kind = "built-in layout" if layout.builtin else "layout"
    if layout.text.header_rows == 0:
        said = f"{kind} {layout.name}: no header, {len(head.fields)} fields per row"
    else:
        said = f"{kind} {layout.name}: header {','.join(head.fields)}"
    return said + (" and its name" if layout.match.name else "")


def recognise(path: Path, layout: Layout | None = None) -> MyoFile | None:
    """The layout and stream of ``path`` (module docstring), or None when it is not a Myo file.
    A user's ``layout`` is tried first: it claims a file whose name fits its ``file`` pattern
    and whose ``[match]``, when given, holds; a layout with neither claims the files no
    built-in layout recognises."""
    path = Path(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        if path.name.lower().endswith("-meta" + path.suffix.lower()):
            key = path.name[: -len("-meta" + path.suffix)]
            return MyoFile(path, "myo-python", "meta", key, (), "a …-meta.yaml beside the CSVs")
        return None
    if path.suffix.lower() not in TEXT_SUFFIXES:
        return None
    match = None if layout is None else layout.match
    if layout is not None and (layout.file or match.header or match.width or match.preamble):
        return _claimed(path, layout) or _recognised(path)
    return _recognised(path) or (None if layout is None else _claimed(path, layout))


def _claimed(path: Path, layout: Layout) -> MyoFile | None:
    """The file as a user's layout reads it, when the layout claims it (:func:`recognise`)."""
    head = _head(path, layout.text.separator, layout.text.skip)
    claims = head is not None and layout.session_of(path.name) is not None
    match = layout.match
    if claims and (match.header or match.width or match.preamble):
        claims = _fits(layout, path, head)
    return (
        _file(path, layout, head, f"{_said(layout, head)} (given with --layout)")
        if claims
        else None
    )


def _recognised(path: Path) -> MyoFile | None:
    """The file as the first built-in layout whose ``[match]`` holds reads it, or None."""
    head = _head(path)
    if head is None or not head.fields:
        return None
    named = []
    heads = {0: head}  # the file's first line after each built-in's [text] skip
    fitting = []
    for known in builtin_layouts("myo"):
        skip = known.text.skip
        if skip not in heads:
            heads[skip] = _head(path, None, skip) or _Head((), ",", 0, "")
        if heads[skip].fields and _fits(known, path, heads[skip]):
            fitting.append(known)
    # A header-less layout whose EMG columns hold counts first (a stamp is no EMG), then any.
    for known in sorted(fitting, key=lambda k: not _counts_where(k, heads[k.text.skip])):
        return _file(path, known, heads[known.text.skip], _said(known, heads[known.text.skip]))
    for known in builtin_layouts("myo"):
        if known.match.name and known.match.header_matches(head.fields):
            named.append(known)
    if named:
        raise InputError(
            f"{path}:{head.line}: header {','.join(head.fields)} is that of "
            + " and of ".join(f"{k.name} (a file named {k.match.name})" for k in named)
            + "; name the file as its recorder does (e.g. "
            + " or ".join(k.file.replace("{session}", "<stamp>") for k in named)
            + ")"
        )
    return None


def ignored_by(path: Path, layouts: list[Layout]) -> str:
    """Why a file the recorders of ``layouts`` write beside their streams is not read (its name
    fits one of their ``ignore`` patterns), or ``""``."""
    for layout in layouts:
        for pattern in layout.device_spec.ignore:
            if fnmatch.fnmatchcase(path.name.lower(), pattern.lower()):
                return f"written by {layout.recorder or layout.name} and not read by marse"
    return ""


def _nearest(head: _Head | None) -> tuple[Layout, str] | None:
    """The built-in layout whose header is nearest to ``head``'s, and the first name that
    differs (None for a header-less line)."""
    if head is None or head.numeric:
        return None
    have = [fold(f) for f in head.fields]
    best, score = None, 0.0
    for known in builtin_layouts("myo"):
        if not known.match.header:
            continue
        want = [fold(n) for n in known.match.header]
        ratio = difflib.SequenceMatcher(None, have, want).ratio()
        if ratio > score:
            best, score = known, ratio
    if best is None or score < 0.3:
        return None
    want = [fold(n) for n in best.match.header]
    k = next((i for i, (a, b) in enumerate(zip(have, want, strict=False)) if a != b), None)
    if k is None:
        k = min(len(have), len(want))
    where = (
        f"field {k + 1} is '{head.fields[k]}' where it has '{best.match.header[k]}'"
        if k < min(len(have), len(want))
        else f"it has {len(want)} names, this header {len(have)}"
    )
    return best, where


def _not_counts(head: _Head) -> str:
    """What a header-less line's numbers say against raw EMG: ``""`` when 8 of them could be
    int8 counts, else the first that cannot."""
    whole = [f for f in head.fields if is_count(f)]
    odd = next((f for f in head.fields if f not in whole), None)
    if len(whole) >= 8 or odd is None:
        return ""
    return (
        f"; and its numbers are no raw EMG ({odd} is not a whole count in -128…127: filtered, "
        "normalised or scaled values cannot give the armband's raw samples)"
    )


def looks_like_myo(path: Path) -> bool:
    """Whether a text file of no layout has a header near a Myo layout's, or no header and as
    few numbers per row as Myo files have (up to 16)."""
    head = _head(path)
    numbers = head is not None and head.numeric and 1 < len(head.fields) <= 16
    return numbers or _nearest(head) is not None


def unknown_layout(path: Path) -> InputError:
    """The refusal of a text file of no Myo layout, naming the cause (the separator, a header
    that differs from the nearest built-in layout's, a header-less width of no layout) and the
    nearest built-in layout."""
    head = _head(path)
    line = head.line if head is not None and head.line else 1
    first = ",".join(head.fields) if head is not None else ""
    cause = ""
    odd = [c for c in "|:/" if head is not None and len(head.fields) == 1 and c in first]
    if odd:
        cause = (
            f"the fields seem separated by '{odd[0]}' ({len(first.split(odd[0]))} fields), which "
            "is no separator marse reads (, ; tab or spaces); re-export the file with one; "
        )
    elif head is not None and head.numeric and head.fields:
        widths = [
            f"{k.name} ({'/'.join(map(str, k.match.width))})"
            for k in builtin_layouts("myo")
            if k.match.width and k.stream == "emg"
        ]
        cause = (
            f"{len(head.fields)} numbers per row and no header; the header-less EMG layouts "
            f"marse knows have {', '.join(widths)} fields{_not_counts(head)}; describe the "
            "file with --layout; "
        )
    elif (near := _nearest(head)) is not None:
        known, where = near
        cause = f"the nearest built-in layout is {known.name}, but {where}; "
    return InputError(
        f"{path}:{line}: unknown layout; {cause}expected a Myo header (timestamp,emg1…emg8; "
        "timestamp,x,y,z,w; timestamp,ori_w,…; index,timestamp,0…7; Timestamp,Electrode 1…8; "
        "timestamp;ch0…ch7;label; …), or describe it with --layout LAYOUT.toml (docs/formats.md), "
        "or move the file out of the recording's folder"
    )


def no_emg(folder: Path, layout: Layout | None = None) -> InputError:
    """The refusal of a folder where no EMG file was recognised, naming each file that looks
    like one (``emg`` in its name, or a text file of no layout) and why it was not read."""
    unread = []
    writers = [k for k in builtin_layouts("myo") if k.device_spec.ignore]
    for path in files_in(folder):
        if path.suffix.lower() not in TEXT_SUFFIXES:
            if "emg" in path.name.lower():
                unread.append(f"{path.name} (not a text file of a Myo layout)")
            continue
        if why := ignored_by(path, writers):
            unread.append(f"{path.name} ({why})")
            continue
        try:
            f = recognise(path, layout)
        except InputError as exc:
            unread.append(f"{path.name}: {str(exc).split(': ', 1)[-1]}")
            continue
        if f is not None and f.stream == "emg":
            continue
        if f is not None:
            if "emg" in path.name.lower():
                unread.append(f"{path.name} (its header is a {f.stream} stream's)")
            continue
        why = str(unknown_layout(path)).split(": ", 1)[-1].split("; expected")[0]
        unread.append(f"{path.name} ({why})")
    said = f"; not read: {'; '.join(unread)}" if unread else ""
    return InputError(f"{folder}: no EMG file in this armband folder{said}")
