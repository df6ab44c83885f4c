"""Myo recordings as recorders write them → raw EMG and IMU streams on their sample clocks,
labels, and EMG windows (chapter 5).

A recording is found from a path (:func:`read_recordings`):

* a folder with ``upperarm/`` and/or ``forearm/`` (marse's two-armband session), each holding
  one armband's files; or a folder of one armband's files, taken as the **forearm**'s (every real
  recording found has one armband; it trains the wrist classifier, while the mirror loop needs
  both armbands and says so);
* a folder may hold several sessions (Myo Data Capture names files by their start in Unix
  seconds): ``session`` picks one, else the ingest refuses with the list. A folder of a
  layout with ``sessions = "all"`` (a gesture recorder's, a gesture data set's) holds one
  recording per EMG file, all read; the recorder's other files (``[myo] ignore``) are listed as
  ignored with the recording whose name they start with;
* a single file stands for its session.

Layouts and streams are recognised from the content (:mod:`marsecli.ingest.myo_layouts`:
built-in layout descriptions, or the user's ``layout`` tried first).
Each stream keeps its samples exactly as written, in file order, on the clock of
:mod:`marsecli.ingest.myo_clock` (the index at 200 Hz for EMG, 50 Hz for the IMU, anchored to the
stamps, gaps split it into segments). EMG is never interpolated or reordered: windows and their
features (MAV (5.17), WL (5.18)) are computed on the raw samples of one segment, never across a
gap (:func:`segment_windows`). Only the mirror loop puts the two armbands' orientations on a
common 50 Hz clock (:func:`common_orientations`, slerp), refusing an orientation gap longer than
:data:`MAX_ORIENTATION_GAP_S`.

Labels (:mod:`marsecli.ingest.myo_labels`): ``labels.csv``, a label column, or one gesture per
file, mapped to the seven movements (or to the user's own classes). Checks, each refused with
``file:line``, the column and the value: EMG outside the int8 range or not whole, quaternion
norms off 1 by more than :data:`QUATERNION_TOLERANCE`, stamps that go back, gaps beyond
``max_gap``, labels that do not cover the EMG, unknown movement names. EMG on the int8 rails is
kept and measured (:func:`~marsecli.wrist.emg.saturated_seconds`).
"""

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from marsecli.errors import InputError
from marsecli.human.armbands import ArmbandRecording
from marsecli.ingest.layout import Layout, builtin_layouts
from marsecli.ingest.myo_labels import LEFT_OUT, check_gestures, read_labels, session_labels
from marsecli.ingest.myo_layouts import (
    TEXT_SUFFIXES,
    MyoFile,
    ignored_by,
    no_emg,
    recognise,
    unknown_layout,
)
from marsecli.ingest.myo_streams import (
    EMG_RATE,
    IMU_RATE,
    QUATERNION_TOLERANCE,
    ArmbandStream,
    read_armband_files,
)
from marsecli.ingest.myo_windows import emg_windows, segment_windows
from marsecli.io.csvtable import read_csv
from marsecli.io.paths import files_in, is_file, is_folder
from marsecli.wrist.emg import MOVEMENTS

__all__ = [
    "BANDS",
    "EMG_RATE",
    "IMU_RATE",
    "MAX_ORIENTATION_GAP_S",
    "QUATERNION_TOLERANCE",
    "ArmbandStream",
    "MyoSession",
    "common_orientations",
    "describe_myo",
    "emg_windows",
    "read_labels",
    "read_recordings",
    "read_session",
    "segment_windows",
]

BANDS = ("upperarm", "forearm")
#: Longest orientation gap the mirror loop slerps across, s.
MAX_ORIENTATION_GAP_S = 0.2


@dataclass(frozen=True)
class MyoSession:
    """One recording: its armbands (``forearm`` and/or ``upperarm``), labels as (start s,
    end s, class) arrays and where they came from (``label_source``: ``labels.csv``, ``label
    column`` or the file's gesture), the files read and those ignored (with the reason).

    Each armband of ``bands`` holds its raw EMG ``emg`` ``(N, 8)`` (int8 counts) on
    ``emg_clock`` (200 Hz) and its orientations ``quat`` ``(M, 4)`` (x, y, z, w) on
    ``imu_clock`` (50 Hz); :attr:`emg` gathers the EMG, :attr:`imu_t` and :attr:`quat` the
    orientations on one common clock."""

    folder: Path
    key: str
    layout: str
    bands: dict[str, ArmbandStream]
    labels: tuple[NDArray, NDArray, NDArray] | None
    files: tuple[Path, ...]
    ignored: tuple[tuple[str, str], ...] = ()
    meta: dict[str, str] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    label_source: str = ""

    @property
    def emg(self) -> dict[str, NDArray[np.float64]]:
        """Raw EMG per armband."""
        return {name: band.emg for name, band in self.bands.items()}

    @property
    def left_out(self) -> bool:
        """Whether ``--gestures`` maps none of this recording's gesture (ingest leaves it out)."""
        return self.label_source == LEFT_OUT

    @property
    def name(self) -> str:
        return f"{self.folder}" + (f" (session {self.key})" if self.key else "")

    @cached_property
    def _orientations(self) -> tuple[NDArray, dict[str, NDArray]]:
        return common_orientations(self)

    @property
    def imu_t(self) -> NDArray[np.float64]:
        """The common 50 Hz clock of the orientations (:func:`common_orientations`)."""
        return self._orientations[0]

    @property
    def quat(self) -> dict[str, NDArray[np.float64]]:
        """Each armband's unit quaternions (x, y, z, w) on :attr:`imu_t`."""
        return self._orientations[1]

    def armbands(self) -> ArmbandRecording:
        """The recording as the mirror loop reads it: both armbands' orientations on their
        common clock, the forearm's EMG on its own; refused unless it has both armbands."""
        if set(self.bands) != set(BANDS):
            raise InputError(
                f"{self.name}: the mirror loop needs two armbands, upperarm/ and forearm/; this "
                f"recording has {', '.join(self.bands)}"
            )
        fore = self.bands["forearm"]
        clock = fore.emg_clock
        return ArmbandRecording(
            self.name, self.imu_t, self.quat, fore.emg, fore.emg_t, clock.starts, clock.rate
        )


def _band_folders(folder: Path) -> dict[str, Path]:
    present = {b: folder / b for b in BANDS if is_folder(folder / b)}
    return present or {"forearm": folder}


def _sessions(
    folder: Path, layout: Layout | None = None
) -> tuple[dict[str, dict[str, MyoFile]], list[MyoFile]]:
    """The recognised files of one armband folder grouped by session, and the other files
    (labels, ignored: those the recognised recorders write beside their streams, by name).
    Refuses a text file of no known layout."""
    groups: dict[str, dict[str, MyoFile]] = {}
    loose, other, unknown = [], [], []
    found = [(path, recognise(path, layout)) for path in files_in(folder)]
    writers = [f.spec for _, f in found if f is not None and f.spec is not None]
    writers += [k for k in builtin_layouts("myo") if k.device_spec.ignore]
    for path, f in found:
        # A file a recorder writes beside its streams is ignored, even where a layout of its
        # own shape would read it (a segmenter's _b.txt is 8 EMG columns, repetitions joined).
        if f is not None and (why := ignored_by(path, [s for s in writers if s is not f.spec])):
            other.append(MyoFile(path, "", "extra", "", (), why))
            continue
        if f is None:
            if path.suffix.lower() in TEXT_SUFFIXES:
                unknown.append(path)
            continue
        if f.stream in ("labels", "index", "euler", "meta"):
            other.append(f)
        elif f.session:
            _add(groups.setdefault(f.session, {}), f)
        else:
            loose.append(f)
    known = [f.spec for g in groups.values() for f in g.values()] + [f.spec for f in loose]
    for path in unknown:
        why = ignored_by(path, [s for s in known if s is not None])
        if not why and path.suffix.lower() == ".csv":
            read_csv(path)  # an empty or non-text file is refused as such
            raise unknown_layout(path)
        why = why or "not a file of a Myo layout"
        other.append(MyoFile(path, "", "extra", "", (), why))
    if loose:
        if len(groups) > 1:
            raise InputError(
                f"{loose[0].path}: its name does not say which of the sessions "
                f"{', '.join(sorted(groups))} it belongs to; rename it as the recorder does"
            )
        target = groups.setdefault(next(iter(groups), ""), {})
        for f in loose:
            _add(target, f)
    return {k: v for k, v in groups.items() if "emg" in v}, other


def _add(session: dict[str, MyoFile], f: MyoFile) -> None:
    """File ``f`` as its session's ``f.stream``; refuse a second file of one stream (two
    armbands' files in one folder, or two recordings the names do not tell apart)."""
    first = session.get(f.stream)
    if first is not None:
        raise InputError(
            f"{f.path}: a second {f.stream} file of one recording beside {first.path.name} "
            "(their names give no session to tell them apart); put each armband's files in "
            "its own upperarm/ and forearm/ folder, or each recording in a folder of its own"
        )
    session[f.stream] = f


def read_recordings(
    path: Path,
    *,
    session: str | None = None,
    need: tuple[str, ...] = (),
    max_gap: float = 1.0,
    gestures: dict[str, str] | None = None,
    classes: tuple[str, ...] = MOVEMENTS,
    layout: Layout | None = None,
) -> list[MyoSession]:
    """Every recording at ``path`` (module docstring); ``need`` lists the armbands that must be
    there; ``gestures`` maps a gesture recorder's names to ``classes``; ``layout`` is a user's
    layout description, tried before the built-in ones."""
    check_gestures(gestures, classes)
    path = Path(path)
    if is_file(path):
        f = recognise(path, layout)
        if f is None or not (f.session or f.stream == "emg"):
            raise InputError(f"{path}: not a Myo recording (unknown header or file name)")
        path, session = path.parent, session or f.session
    if not is_folder(path):
        raise InputError(f"{path}: no such recording folder")
    folders = _band_folders(path)
    missing = [b for b in need if b not in folders]
    if missing:
        has = (
            ", ".join(folders)
            if len(folders) > 1 or is_folder(path / "forearm")
            else ("one armband (taken as the forearm)")
        )
        raise InputError(
            f"{path}: the mirror loop needs two armbands, upperarm/ and forearm/; this recording "
            f"has {has}"
        )
    grouped = {band: _sessions(folder, layout) for band, folder in folders.items()}
    keys = {band: sorted(g[0]) for band, g in grouped.items()}
    each = all(  # every file a recording of its own (a gesture recorder's folder)
        f.spec.device_spec.sessions == "all"
        for g in grouped.values()
        for s in g[0].values()
        for f in s.values()
        if f.stream == "emg"
    )
    for band, available in keys.items():
        if not available:
            raise no_emg(folders[band], layout)
        if session is not None and session not in available:
            raise InputError(
                f"{folders[band]}: no session '{session}'; sessions here: {', '.join(available)}"
            )
        if session is None and len(available) > 1 and not each:
            raise InputError(
                f"{folders[band]}: {len(available)} sessions ({', '.join(available)})",
                remedy="session",
            )
    chosen = [session] if session is not None else keys[next(iter(keys))]
    out = []
    for key in chosen:
        bands, ignored = {}, []
        for band, (groups, other) in grouped.items():
            files = (
                groups.get(key) if len(groups) > 1 or key in groups else next(iter(groups.values()))
            )
            if files is None:
                raise InputError(f"{folders[band]}: no session '{key}'")
            bands[band] = read_armband_files(files, str(folders[band]), max_gap)
            ignored += [
                (str(f.path), f.ignored)
                for f in other
                if f.ignored and (not each or f.stream != "extra" or _belongs(f.path, key, groups))
            ]
            ignored += [
                (str(f.path), f"another session ({s})")
                for s, g in groups.items()
                if s != key and not each
                for f in g.values()
            ]
        out.append(_with_labels(path, key, bands, tuple(ignored), gestures, classes))
    return out


def _belongs(path: Path, key: str, groups: dict) -> bool:
    """Whether a recorder's extra file of a folder of one recording per file goes with the
    recording ``key``: its name starts with the key (else it goes with the first)."""
    owner = max((k for k in groups if path.name.startswith(k)), key=len, default=None)
    return owner == key or (owner is None and key == next(iter(sorted(groups)), None))


def read_session(path: Path, **options) -> MyoSession:
    """The one Myo recording at ``path`` (``marse ingest myo`` reads each so).

    Parameters
    ----------
    path
        A session folder (``upperarm/`` and/or ``forearm/``, or one armband's files, taken as
        the forearm's) or one file of any layout marse knows (docs/formats.md).
    **options
        ``session`` (which one, when the folder holds several), ``need`` (armbands that must
        be there), ``max_gap`` (s, the longest gap in a stream), ``gestures`` (a recorder's
        gesture names mapped to ``classes``), ``layout`` (a user's layout description).

    Returns
    -------
    MyoSession
        Each armband's raw EMG and IMU streams on their sample clocks, and the labels.

    Raises
    ------
    InputError
        The folder holds several recordings (``session`` picks one), or a file cannot be read.
    """
    sessions = read_recordings(path, **options)
    if len(sessions) > 1:
        raise InputError(
            f"{path}: {len(sessions)} recordings ({', '.join(s.key for s in sessions)})",
            remedy="session",
        )
    return sessions[0]


def _with_labels(folder, key, bands, ignored, gestures, classes) -> MyoSession:
    """The recording with its labels (:func:`marsecli.ingest.myo_labels.session_labels`)."""
    fore = bands.get("forearm") or next(iter(bands.values()))
    files = [f for b in bands.values() for f in b.files]
    meta = {k: v for b in bands.values() for k, v in b.meta.items()}
    labels, read, more, source, notes = session_labels(folder, key, fore, gestures, classes)
    return MyoSession(
        folder,
        key,
        fore.layout,
        bands,
        labels,
        tuple(files + read),
        ignored,
        {**meta, **more},
        tuple(notes),
        source,
    )


def common_orientations(session: MyoSession) -> tuple[NDArray, dict[str, NDArray]]:
    """Both armbands' orientations slerped onto one 50 Hz clock over the time all streams cover;
    refuse an armband without orientation or a gap longer than :data:`MAX_ORIENTATION_GAP_S`."""
    bands = session.bands
    for name, band in bands.items():
        if band.quat is None:
            raise InputError(f"{session.name}: no orientation file for the {name} armband")
        t = band.imu_clock.t
        gaps = np.flatnonzero(np.diff(t) > MAX_ORIENTATION_GAP_S)
        if len(gaps):
            k = int(gaps[0])
            raise InputError(
                f"{band.files[1]}: the orientation stream stops for {t[k + 1] - t[k]:.2f} s "
                f"(more than {MAX_ORIENTATION_GAP_S:g} s); re-record, or cut the session "
                "before the gap"
            )
    start = max(max(b.emg_t[0], b.imu_clock.t[0]) for b in bands.values())
    stop = min(min(b.emg_t[-1], b.imu_clock.t[-1]) for b in bands.values())
    if not stop - start > 1.0:
        raise InputError(f"{session.name}: the armbands overlap for less than 1 s; check clocks")
    imu_t = start + np.arange(int((stop - start) * IMU_RATE) + 1) / IMU_RATE
    quat = {
        name: Slerp(band.imu_clock.t, Rotation.from_quat(band.quat))(imu_t).as_quat()
        for name, band in bands.items()
    }
    return imu_t, quat


def describe_myo(path: Path):
    """What ``marse inspect`` says of a Myo recording at ``path``, or None if it is not one
    (:func:`marsecli.ingest.myo_describe.describe_myo`)."""
    from marsecli.ingest.myo_describe import describe_myo as describe

    return describe(path)
