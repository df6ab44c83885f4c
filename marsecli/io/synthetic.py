"""What a synthetic generator may replace: only files it can prove it wrote (docs/files.md). A
recording and its ground truth are written together; the truth records the recording's SHA-256,
so that a real recording placed at the same path, even with an older modification time, is
never taken for a synthetic one and replaced."""

import os
from pathlib import Path

from marsecli.errors import MarseError
from marsecli.io.artifacts import read_artifact
from marsecli.io.manifest import file_sha256
from marsecli.io.outputs import reading_outputs
from marsecli.io.targets import OutputError, file_target

__all__ = ["RECORDING_SHA256", "check_own_recording", "require_own"]

#: The truth's attribute holding the SHA-256 of the recording written with it.
RECORDING_SHA256 = "recording_sha256"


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
