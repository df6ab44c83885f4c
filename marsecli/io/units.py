"""How the output layer (:mod:`marsecli.io.outputs`) commits a unit of outputs, and how the next
run completes or cleans what a dead run left (docs/files.md).

A unit is a list of renames: a complete temporary file over its target, or a complete temporary
folder swapped in for its target folder (the old one moved into a ``.old`` folder beside it,
then removed). All of them are written in a journal, beside every target, before the first
rename; a run that dies during the renames leaves the journals, and the next run that writes
any of the targets does the remaining renames first (:func:`clean`).
"""

import contextlib
import fcntl
import hashlib
import json
import os
import secrets
import shutil
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from marsecli.io.jsontext import loads
from marsecli.io.signals import held_signals
from marsecli.testpoint import pause

__all__ = [
    "Rename",
    "clean",
    "commit",
    "is_own_temp",
    "remove",
    "shown_of",
    "sync",
    "temp_name",
    "umask",
]

_TAG = "marse"


@dataclass(frozen=True)
class Rename:
    """One rename of a unit: ``temp`` (a complete file or folder) becomes ``target``; a folder
    swap moves the old target into ``old`` first. ``shown`` is the path the user gave."""

    temp: Path
    target: Path
    shown: Path
    old: Path | None = None

    def entry(self) -> list[str]:
        return [str(self.temp), str(self.target), *([str(self.old)] if self.old else [])]


def shown_of(error: OSError, renames: list[Rename]) -> Path:
    """The user's path of the rename ``error`` is about (the first when it names none)."""
    names = {str(error.filename), str(getattr(error, "filename2", None))}
    hit = [r for r in renames if {str(r.temp), str(r.target)} & names]
    return (hit or renames)[0].shown


#: Longest output name (in bytes) kept whole in its temporaries' names: the temporary's suffix
#: (``.marse-<pid>-<8 hex digits>.part``) must still fit in the file system's 255 bytes.
_WHOLE_NAME = 200


def _stem(path: Path) -> str:
    """What the temporaries of ``path`` are named after: its name, or the digest of a name so
    long that a temporary's suffix would not fit."""
    name = os.fsencode(path.name)
    return path.name if len(name) <= _WHOLE_NAME else hashlib.sha256(name).hexdigest()[:32]


def temp_name(path: Path, kind: str) -> Path:
    """A new temporary name of this process beside ``path``."""
    return path.with_name(f".{_stem(path)}.{_TAG}-{os.getpid()}-{secrets.token_hex(4)}.{kind}")


def is_own_temp(path: Path) -> bool:
    """Whether ``path`` is a temporary file or folder of this process's output layer."""
    name = path.name
    return name.startswith(".") and f".{_TAG}-{os.getpid()}-" in name and name.endswith(".part")


def umask() -> int:
    """The process's umask."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _leftovers(path: Path, kind: str) -> list[Path]:
    """Temporary files (or folders) of ``kind`` beside ``path`` whose run has ended."""
    prefix = f".{_stem(path)}.{_TAG}-"
    found = []
    with contextlib.suppress(FileNotFoundError, NotADirectoryError):
        for entry in path.parent.iterdir():
            name = entry.name
            if name.startswith(prefix) and name.endswith(f".{kind}"):
                pid = name[len(prefix) :].split("-", 1)[0]
                if pid.isdigit() and not _alive(int(pid)):
                    found.append(entry)
    return found


def _swap(temp: Path, target: Path, old: Path | None) -> None:
    """Rename ``temp`` over ``target``; a folder target is moved into ``old`` first."""
    if old is None or not target.exists():
        os.replace(temp, target)
        return
    old.mkdir(exist_ok=True)
    try:
        os.replace(target, old / target.name)
    except OSError:  # a mount point, say: nothing moved
        old.rmdir()
        raise
    try:
        os.replace(temp, target)
    except OSError:
        os.replace(old / target.name, target)  # put the old folder back
        raise


def _is_temp_of(temp: Path, target: Path, kind: str) -> bool:
    """Whether ``temp`` is named as a temporary of ``kind`` beside ``target`` (by any run)."""
    name = temp.name
    return (
        temp.parent == target.parent
        and name.startswith(f".{_stem(target)}.{_TAG}-")
        and name.endswith(f".{kind}")
    )


def _complete(journal: Path) -> None:
    """Do the renames a dead run's journal lists whose temporary is still there; an entry whose
    paths are not temporaries beside its target (a journal marse did not write) is left alone,
    so no other file is renamed over or removed."""
    with contextlib.suppress(OSError, ValueError, TypeError):
        for entry in loads(journal.read_text()):
            temp, target, *old = (Path(p) for p in entry)
            if not _is_temp_of(temp, target, "part") or (
                old and not _is_temp_of(old[0], target, "old")
            ):
                continue
            if temp.exists():
                _swap(temp, target, old[0] if old else None)
            if old and target.exists():
                shutil.rmtree(old[0], ignore_errors=True)  # the folder it replaced
    journal.unlink(missing_ok=True)


def clean(path: Path) -> None:
    """Finish a unit a dead run left half renamed, then remove that run's temporary files."""
    for journal in _leftovers(path, "unit"):
        _complete(journal)
    for old in _leftovers(path, "old"):
        moved = old / path.name
        if moved.exists() and not path.exists():
            os.replace(moved, path)  # the swap died between its two renames: put it back
        shutil.rmtree(old, ignore_errors=True)
    for part in _leftovers(path, "part"):
        remove(part)


def sync(path: Path) -> None:
    """Flush a file's (or a folder's entries') data to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def _committing(folders: list[Path]) -> Iterator[None]:
    """The renames of one commit: the folders locked, so that two runs writing the same outputs
    cannot interleave their renames, then SIGINT/SIGTERM held until the renames are done
    (:func:`held_signals`). A signal while waiting for a lock stops the command, nothing renamed
    yet. A folder reached by two paths (a link) is locked once: a second lock on it would wait
    for the first forever."""
    fds, locked = [], set()
    try:
        for folder in folders:
            fd = os.open(folder, os.O_RDONLY)
            fds.append(fd)
            info = os.fstat(fd)
            if (info.st_dev, info.st_ino) not in locked:
                locked.add((info.st_dev, info.st_ino))
                fcntl.flock(fd, fcntl.LOCK_EX)
        with held_signals():
            pause("commit")
            yield
    finally:
        for fd in fds:
            os.close(fd)


def remove(path: Path) -> None:
    """Remove a temporary file or folder (gone already, or never made on a read-only file system
    or under a name too long: nothing to do)."""
    with contextlib.suppress(OSError):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)


def commit(renames: list[Rename], check: Callable[[], None], discard: list[Path]) -> None:
    """Do ``renames`` as one unit (module docstring), taking over their temporaries: ``check``
    runs first under the lock (it raises to refuse the unit), the journals are written and the
    renames done, then ``discard`` is removed. A failure before the first rename removes every
    temporary and changes nothing; one after it leaves the journals and the temporaries, so
    that the next run completes the unit."""
    folders = sorted({r.target.parent for r in renames} | {p.parent for p in discard})
    journals = [temp_name(r.target, "unit") for r in renames] if len(renames) > 1 else []
    started = False
    try:
        with _committing(folders):
            check()
            text = json.dumps([r.entry() for r in renames])
            for journal in journals:
                journal.write_text(text)
                sync(journal)
            started = bool(journals)  # a lone rename that fails has changed nothing
            for rename in renames:
                _swap(rename.temp, rename.target, rename.old)
            for path in discard:
                path.unlink(missing_ok=True)
            for journal in journals:
                journal.unlink(missing_ok=True)
            for folder in folders:
                sync(folder)
    finally:
        if not started:
            for path in [*journals, *(r.temp for r in renames)]:
                remove(path)
    for rename in renames:
        if rename.old is not None:
            shutil.rmtree(rename.old, ignore_errors=True)
