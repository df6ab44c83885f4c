"""What a synthetic generator may replace or remove: only files it can prove it wrote
(docs/files.md). A Kinect recording and its ground truth are written together; the truth
records the recording's SHA-256, so that a real recording placed at the same path, even with an
older modification time, is never taken for a synthetic one. A synthetic Myo session is a
folder whose manifest lists exactly what it holds, its ground truth among them."""

import os
import shutil
from pathlib import Path

from marsecli.errors import MarseError
from marsecli.io.artifacts import read_artifact
from marsecli.io.contracts import KINECT_TRUTH, MYO_TRUTH
from marsecli.io.manifest import MANIFEST, file_sha256, foreign_entry
from marsecli.io.outputs import file_named, reading_outputs
from marsecli.io.targets import OutputError, file_target
from marsecli.io.units import temp_name

__all__ = [
    "RECORDING_SHA256",
    "check_own_recording",
    "remove_synthetic",
    "require_own",
    "truth_path",
]


#: The truth's attribute holding the SHA-256 of the recording written with it.
RECORDING_SHA256 = "recording_sha256"


def truth_path(recording: Path) -> Path:
    """Where the ground truth of a synthetic Kinect recording lies: ``<stem>.truth.h5``."""
    recording = file_named(recording)
    return recording.with_name(recording.stem + ".truth.h5")


def check_own_recording(recording: Path, truth: Path, schema: str) -> None:
    """Refuse, before any work, a ``recording`` or its ``truth`` that marse's generator did not
    write: an existing truth must be a ``schema`` artifact, and an existing recording must be
    the one whose SHA-256 that truth records."""
    recorded = None
    with reading_outputs():
        if os.path.lexists(truth):
            try:
                recorded = read_artifact(truth, schema).attrs.get(RECORDING_SHA256)
            except MarseError:
                require_own(truth, None)
    require_own(recording, recorded if isinstance(recorded, str) else None)


def require_own(path: Path, recorded: str | None) -> None:
    """Refuse to replace the file ``path``, if there is one, unless its content is the one
    marse recorded writing there (SHA-256 ``recorded``; None: no record)."""
    path = Path(path)
    try:
        target = file_target(path)
        foreign = target.exists() and (recorded is None or file_sha256(target) != recorded)
    except OSError as exc:
        raise OutputError(f"{path}: cannot read it: {exc.strerror or exc}") from None
    if foreign:
        raise OutputError(
            f"{path}: marse did not write this file (or it changed since), so it is kept; move "
            "it away or give another --out"
        )


def _is_myo_truth(path: Path) -> bool:
    try:
        read_artifact(path, MYO_TRUTH.schema)
    except MarseError:
        return False
    return True


def _why_kept(path: Path) -> str | None:
    """Why ``path`` is not a synthetic recording marse can prove it wrote (None: it is)."""
    if path.is_symlink():
        return "a link"
    if path.is_dir():
        why = foreign_entry(path)
        if why is None and not (path / MANIFEST).is_file():
            why = "an empty folder"
        if why is None and not any(_is_myo_truth(p) for p in path.glob("truth*.h5")):
            why = "it holds no synthetic ground truth (truth.h5)"
        return why
    truth = truth_path(path)
    try:
        recorded = read_artifact(truth, KINECT_TRUTH.schema).attrs.get(RECORDING_SHA256)
    except MarseError:
        return f"no synthetic ground truth {truth.name} beside it"
    if not isinstance(recorded, str) or file_sha256(path) != recorded:
        return f"its content is not the one {truth.name} records"
    return None


def remove_synthetic(path: Path) -> str | None:
    """Remove the synthetic recording ``path`` (a Kinect CSV with its ground truth, or a Myo
    session's folder) if marse can prove it wrote it; else keep it and say why. A folder is
    moved aside whole before it is deleted, so a stop leaves it or nothing of it."""
    path = Path(path)
    if not os.path.lexists(path):
        return "not there"
    with reading_outputs():
        why = _why_kept(path)
    if why is not None:
        return why
    if path.is_dir():
        aside = temp_name(path, "old")
        os.replace(path, aside)
        shutil.rmtree(aside)
    else:
        truth_path(path).unlink()
        path.unlink()
    return None
