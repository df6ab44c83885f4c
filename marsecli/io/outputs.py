"""Where marse writes: one output layer for every command (docs/files.md).

Its promises, each kept here and nowhere else:

1. **An output is never an input.** Readers note the files they read (:func:`note_input`); an
   output that is one of them, by resolved path or by inode, is refused before anything is
   written.
2. **Nothing marse did not write is deleted or replaced.** A file is written beside its target
   and renamed over it only when complete. A folder output is built beside its target and
   swapped in; an existing folder is replaced only if it is empty or marse wrote it (it holds
   marse's manifest, :data:`MANIFEST`, written last), else the command is refused.
3. **Non-regular targets are never replaced.** A device, FIFO or socket at the output path is
   refused; a symbolic link is written through (its target file is replaced, the link stays).
4. **Several files are one unit** (:func:`atomic_files`): all are written to temporary names,
   then a journal naming them is written and the renames done with signals held; a run that
   dies in between leaves the journal, and the next write to any of the files completes the
   unit first. Temporary files of dead runs beside an output are removed by the next run.
5. **Modes**: a new file gets ``0666 & ~umask`` (folders ``0777 & ~umask``); a replaced file
   keeps its mode.
6. **Errors name the user's path**, never a temporary one (:class:`OutputError`).
7. **SIGINT and SIGTERM** abandon a write in progress (the old output stays as it was) and the
   command ends with one line and exit status 130 or 143; a signal that arrives while the renames
   are done waits until they are done (:mod:`marsecli.io.signals`). A file-size limit (SIGXFSZ)
   becomes an error, not a crash.
"""

import contextlib
import errno
import fcntl
import json
import os
import secrets
import shutil
import stat
from collections.abc import Iterator, Mapping
from pathlib import Path

from marsecli.errors import MarseError
from marsecli.io.signals import Stopped, held_signals, install_signal_handlers
from marsecli.io.signals import raise_if_stopped as _raise_if_stopped
from marsecli.testpoint import pause

__all__ = [
    "MANIFEST",
    "OutputError",
    "Stopped",
    "atomic_dir",
    "atomic_files",
    "atomic_path",
    "command_scope",
    "current_arm",
    "install_signal_handlers",
    "note_input",
    "sync",
    "use_arm",
]

#: The file marking a folder as marse's own output (JSON: what wrote it, and its files).
MANIFEST = ".marse-manifest.json"
_TAG = "marse"


class OutputError(MarseError):
    """An output that cannot be written where the user asked, said with the user's path."""


_inputs: list[tuple[Path, tuple[int, int]]] | None = None
_arm: list[dict[str, str]] = []


@contextlib.contextmanager
def command_scope() -> Iterator[None]:
    """One command's life: the inputs it notes, the outputs checked against them, and the arm
    it works for (:func:`use_arm`)."""
    global _inputs
    previous, _inputs = _inputs, []
    depth = len(_arm)
    try:
        yield
    finally:
        _inputs = previous
        del _arm[depth:]


def use_arm(name: str, fingerprint: str) -> None:
    """Record the arm the running command works for (no-op outside a command): artifacts it
    writes carry it, and artifacts it reads that were made for another arm are refused."""
    if _inputs is not None:
        _arm.append({"name": name, "fingerprint": fingerprint})


def current_arm() -> dict[str, str] | None:
    """The running command's arm (``name``, ``fingerprint``), or None."""
    return _arm[-1] if _arm and _inputs is not None else None


def note_input(path: Path) -> None:
    """Remember that the running command reads ``path`` (no-op outside a command)."""
    if _inputs is None:
        return
    with contextlib.suppress(OSError):
        info = os.stat(path)
        _inputs.append((Path(path).resolve(), (info.st_dev, info.st_ino)))


def _check_not_input(path: Path, shown: Path) -> None:
    if not _inputs:
        return
    resolved = path.resolve()
    try:
        info = os.stat(path)
        inode = (info.st_dev, info.st_ino)
    except OSError:
        inode = None
    for source, source_inode in _inputs:
        if source == resolved or source_inode == inode:
            raise OutputError(
                f"{shown}: is also an input of this command ({source}); write the output elsewhere"
            )


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _target(path: Path) -> Path:
    """The regular file that ``path`` names (a symlink's target), or refuse a special file."""
    real = path.resolve() if path.is_symlink() else path
    try:
        mode = os.stat(real).st_mode
    except FileNotFoundError:
        return real
    if stat.S_ISDIR(mode):
        raise OutputError(f"{path}: is a folder; give a file name")
    if not stat.S_ISREG(mode):
        raise OutputError(
            f"{path}: is not a regular file (a device, FIFO or socket); marse writes only "
            "regular files and never replaces another kind"
        )
    return real


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _is_own_temp(path: Path) -> bool:
    """Whether ``path`` is a temporary file of this process's output layer."""
    return (
        path.name.startswith(".")
        and f".{_TAG}-{os.getpid()}-" in path.name
        and (path.name.endswith(".part"))
    )


def _temp_name(path: Path, kind: str) -> Path:
    return path.with_name(f".{path.name}.{_TAG}-{os.getpid()}-{secrets.token_hex(4)}.{kind}")


def _leftovers(path: Path, kind: str) -> list[Path]:
    """Temporary files (or folders) of ``kind`` beside ``path`` whose run has ended."""
    prefix = f".{path.name}.{_TAG}-"
    found = []
    with contextlib.suppress(FileNotFoundError):
        for entry in path.parent.iterdir():
            name = entry.name
            if name.startswith(prefix) and name.endswith(f".{kind}"):
                pid = name[len(prefix) :].split("-", 1)[0]
                if pid.isdigit() and not _alive(int(pid)):
                    found.append(entry)
    return found


def _clean(path: Path) -> None:
    """Finish a unit a dead run left half renamed, then remove that run's temporary files."""
    for journal in _leftovers(path, "unit"):
        with contextlib.suppress(OSError, ValueError):
            for tmp, final in json.loads(journal.read_text()):
                if Path(tmp).exists():
                    os.replace(tmp, final)
        journal.unlink(missing_ok=True)
    for old in _leftovers(path, "old"):
        moved = old / path.name
        if moved.exists() and not path.exists():
            os.replace(moved, path)  # the swap died between its two renames: put it back
        shutil.rmtree(old, ignore_errors=True)
    for part in _leftovers(path, "part"):
        if part.is_dir():
            shutil.rmtree(part, ignore_errors=True)
        else:
            part.unlink(missing_ok=True)


@contextlib.contextmanager
def _committing(folder: Path) -> Iterator[None]:
    """The renames of one commit: signals held (:func:`held_signals`) and the folder locked, so
    that two runs writing the same outputs cannot interleave their renames."""
    with held_signals():
        fd = os.open(folder, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            pause("commit")
            yield
        finally:
            os.close(fd)


def sync(path: Path) -> None:
    """Flush a file's (or a folder's entries') data to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _wrap(error: OSError, shown: Path) -> OutputError:
    """The user's path and the system's reason, never a temporary file's name."""
    reason = {
        errno.ENOSPC: "no space left on the device",
        errno.EDQUOT: "the disk quota is exceeded",
        errno.EFBIG: "the file is larger than this system's file-size limit",
        errno.EROFS: "the file system is read-only",
        errno.EACCES: "permission denied",
        errno.EPERM: "permission denied",
        errno.ENAMETOOLONG: "the name is too long for the file system",
    }.get(error.errno)
    if reason is None:
        reason = os.strerror(error.errno).lower() if error.errno else "the system refused it"
    return OutputError(f"{shown}: cannot write: {reason}")


def _prepare(path: Path) -> tuple[Path, int]:
    """Check an output file, clean what dead runs left, and give the file to replace and the
    mode the new one gets."""
    path = Path(path)
    target = _target(path)
    _check_not_input(target, path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _wrap(exc, path) from None
    _clean(target)
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mode = 0o666 & ~_umask()
    return target, mode


@contextlib.contextmanager
def atomic_files(paths: Mapping[str, Path]) -> Iterator[dict[str, Path]]:
    """Yield a temporary path per output; on success all are renamed over their targets as one
    unit (module docstring, 4); on failure or a signal none is, and the temporaries go."""
    own = {key for key, p in paths.items() if _is_own_temp(Path(p))}
    if own:  # a temporary of an enclosing unit of this run: written in place, renamed by it
        yield {key: Path(p) for key, p in paths.items()}
        return
    prepared = {key: _prepare(Path(p)) for key, p in paths.items()}
    temps = {key: _temp_name(target, "part") for key, (target, _) in prepared.items()}
    shown = {key: Path(p) for key, p in paths.items()}
    try:
        yield temps
        _raise_if_stopped()
        for key, (_, mode) in prepared.items():
            if not temps[key].exists():
                raise OutputError(f"{shown[key]}: nothing was written")
            os.chmod(temps[key], mode)
            sync(temps[key])  # on the disk before it is renamed over the old output
        first = next(iter(prepared.values()))[0]
        journal = _temp_name(first, "unit")
        pairs = [[str(temps[k]), str(prepared[k][0])] for k in prepared]
        with _committing(first.parent):
            if len(pairs) > 1:
                journal.write_text(json.dumps(pairs))
            for tmp, final in pairs:
                os.replace(tmp, final)
            journal.unlink(missing_ok=True)
            sync(first.parent)
        pause("committed")
    except OSError as exc:
        key = next((k for k, t in temps.items() if exc.filename in (str(t), t)), None)
        raise _wrap(exc, shown[key] if key else next(iter(shown.values()))) from None
    finally:
        for tmp in temps.values():
            with contextlib.suppress(OSError):  # gone, or never made (read-only, too long)
                tmp.unlink()


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; it replaces ``path`` only when the block ends
    without an error or a signal (module docstring)."""
    with atomic_files({"out": path}) as temps:
        yield temps["out"]


def _check_folder(path: Path) -> None:
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        raise OutputError(f"{path}: exists and is not a folder; give a folder name")
    if path.is_dir() and any(path.iterdir()) and not (path / MANIFEST).is_file():
        raise OutputError(
            f"{path}: a folder that marse did not write (it has no {MANIFEST}); give a new or "
            "empty folder, or move its content away"
        )


@contextlib.contextmanager
def atomic_dir(path: Path) -> Iterator[Path]:
    """Yield a new temporary folder beside ``path``; on success its manifest is written last and
    it replaces ``path`` (which must be new, empty or marse's own); else it is removed."""
    path = Path(path)
    _check_not_input(path, path)
    inside = [src for src, _ in _inputs or () if src.is_relative_to(path.resolve())]
    if inside:
        raise OutputError(f"{path}: holds an input of this command ({inside[0]}); write elsewhere")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _wrap(exc, path) from None
    _clean(path)
    _check_folder(path)
    tmp = _temp_name(path, "part")
    try:
        tmp.mkdir(mode=0o777 & ~_umask())
        yield tmp
        _raise_if_stopped()
        files = sorted(str(p.relative_to(tmp)) for p in tmp.rglob("*") if p.is_file())
        (tmp / MANIFEST).write_text(json.dumps({"written_by": "marse", "files": files}))
        for name in files:
            sync(tmp / name)
        old = _temp_name(path, "old")
        with _committing(path.parent):
            if path.exists():
                old.mkdir()
                os.replace(path, old / path.name)
            os.replace(tmp, path)
        shutil.rmtree(old, ignore_errors=True)
    except OSError as exc:
        raise _wrap(exc, path) from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
