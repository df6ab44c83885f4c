"""Where marse writes: one output layer for every command (docs/files.md).

Its promises, each kept here and nowhere else:

1. **An output is never an input, nor another output.** Readers note the files they read
   (:func:`note_input`); a command declares at its start the outputs it writes and the inputs
   it knows (:func:`claim_outputs`). An output that is an input, or holds one (a folder), or
   that is another output of the command or lies inside it, by resolved path or by inode, is
   refused before any work, and again before anything is written.
2. **Nothing marse did not write is deleted or replaced.** A file is written beside its target
   and renamed over it only when complete. A folder output is built beside its target and
   swapped in; an existing folder is replaced only if it is empty or its manifest
   (:mod:`marsecli.io.manifest`) lists exactly what it holds, file names and content hashes,
   else the command is refused, naming what marse did not write. A synthetic generator
   replaces a file only if it can prove it wrote it (:mod:`marsecli.io.synthetic`).
3. **Nothing is written outside the paths given.** A device, FIFO or socket at the output path
   is refused; a symbolic link is written through (its target file is replaced, the link
   stays), but no folder is made for a link's target, and a link loop is refused.
4. **A command's outputs are one unit.** In a command (:func:`command_scope`) each write is
   completed under a temporary name and held; when the command ends without an error or a
   signal, all are committed together (:mod:`marsecli.io.units`), else none is. Writes that
   must land at once say so (``now=True``: a sweep's resume journal), as do writes outside a
   command and inside a folder being built.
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
import os
import stat
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from marsecli.io.manifest import MANIFEST, write_manifest
from marsecli.io.signals import Stopped, install_signal_handlers
from marsecli.io.signals import raise_if_stopped as _raise_if_stopped
from marsecli.io.targets import (
    Key,
    OutputError,
    check_distinct,
    check_folder,
    check_folder_place,
    check_not_input,
    file_named,
    file_target,
    folder_target,
    in_temp,
    inode,
    make_parents,
    unmake,
)
from marsecli.io.units import (
    Rename,
    clean,
    commit,
    is_own_temp,
    remove,
    shown_of,
    sync,
    temp_name,
    umask,
)
from marsecli.testpoint import pause

__all__ = [
    "MANIFEST",
    "OutputError",
    "Stopped",
    "atomic_dir",
    "atomic_files",
    "atomic_path",
    "claim_outputs",
    "command_scope",
    "commit_outputs",
    "current_arm",
    "discard",
    "file_named",
    "install_signal_handlers",
    "note_input",
    "reading_outputs",
    "sync",
    "use_arm",
    "write_error",
]


@dataclass
class _Command:
    """One running command: the inputs it read, the arm it works for, and its outputs written
    so far and held until it ends (module docstring, 4)."""

    arm: list[dict[str, str]]
    inputs: list[Key] = field(default_factory=list)
    renames: list[Rename] = field(default_factory=list)
    discard: list[Path] = field(default_factory=list)
    made: list[Path] = field(default_factory=list)
    checking: bool = False


_command: _Command | None = None
#: The folder outputs being built: each temporary folder and the user's path it will become.
_building: dict[Path, Path] = {}


@contextlib.contextmanager
def command_scope() -> Iterator[None]:
    """One command's life: the inputs it notes, the outputs checked against them, the arm it
    works for (:func:`use_arm`), and its outputs, committed together when it ends without an
    error or a signal (module docstring, 4); otherwise none is, and their temporaries go."""
    global _command
    previous = _command
    scope = _command = _Command(arm=list(previous.arm) if previous else [])
    try:
        yield
        commit_outputs()
    finally:
        _command = previous
        for rename in scope.renames:
            remove(rename.temp)
        unmake(scope.made)  # the folders made for outputs not committed, if still empty


def commit_outputs() -> None:
    """Commit the outputs the running command holds now, as one unit (at its end, or before it
    serves a page until stopped); a signal received meanwhile refuses them."""
    if _command is None or not (_command.renames or _command.discard):
        return
    _raise_if_stopped()
    renames, _command.renames = _command.renames, []
    discards, _command.discard = _command.discard, []
    _commit(renames, discards)
    _command.made = []


def use_arm(name: str, fingerprint: str) -> None:
    """Record the arm the running command works for (no-op outside a command): artifacts it
    writes carry it, and artifacts it reads that were made for another arm are refused."""
    if _command is not None:
        _command.arm.append({"name": name, "fingerprint": fingerprint})


def current_arm() -> dict[str, str] | None:
    """The running command's arm (``name``, ``fingerprint``), or None."""
    return _command.arm[-1] if _command is not None and _command.arm else None


def note_input(path: Path) -> None:
    """Remember that the running command reads ``path`` (no-op outside a command, or inside
    :func:`reading_outputs`)."""
    if _command is None or _command.checking:
        return
    node = inode(path)
    if node is not None:
        with contextlib.suppress(OSError, RuntimeError):
            _command.inputs.append((Path(path).resolve(), node))


@contextlib.contextmanager
def reading_outputs() -> Iterator[None]:
    """Reads inside the block look at what the command is about to replace (whether marse
    wrote it), not at its inputs: they are not noted."""
    if _command is None:
        yield
        return
    before, _command.checking = _command.checking, True
    try:
        yield
    finally:
        _command.checking = before


def _inputs() -> list[Key]:
    return _command.inputs if _command is not None else []


def _check_distinct(outputs: list[tuple[Path, Path, bool]]) -> None:
    """Refuse ``outputs`` (target, the user's path, whether a folder) that are one path or file,
    or one inside another, among themselves and with the outputs the command holds."""
    held = [(r.target, r.shown, r.old is not None) for r in (_command.renames if _command else [])]
    check_distinct([*held, *outputs])


def _users(path: Path) -> Path:
    """``path`` as the user will see it: inside a folder output being built, in that folder."""
    for temp, shown in _building.items():
        if Path(path).is_relative_to(temp):
            return shown / Path(path).relative_to(temp)
    return Path(path)


def write_error(error: OSError, shown: Path) -> OutputError:
    """The user's path and the system's reason, never a temporary file's name."""
    shown = _users(shown)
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


def _commit(renames: list[Rename], discards: list[Path]) -> None:
    """Commit ``renames`` as one unit (:func:`~marsecli.io.units.commit`), each folder checked
    again under the lock, then remove ``discards``."""
    if not renames and not discards:
        return

    def check() -> None:
        for rename in renames:
            if rename.old is not None:
                check_folder(rename.target, rename.shown)

    try:
        commit(renames, check, discards)
    except OSError as exc:
        raise write_error(exc, shown_of(exc, renames) if renames else discards[0]) from None
    pause("committed")


def _hold_or_commit(renames: list[Rename], shown: list[Path], now: bool) -> None:
    """Hold ``renames`` until the command ends, or commit them now: with ``now``, outside a
    command, and in a folder being built."""
    if now or _command is None or any(in_temp(p) for p in shown):
        _commit(renames, [])
    else:
        _command.renames.extend(renames)


@contextlib.contextmanager
def _saying(shown: Path) -> Iterator[None]:
    """A system error in the block said in one line with the user's path."""
    try:
        yield
    except OSError as exc:
        raise write_error(exc, shown) from None


def _make_room(target: Path, shown: Path) -> None:
    """Make the folders ``target`` lies in that are missing (removed again, if still empty, when
    the running command ends without committing its outputs), and clean what dead runs left
    beside it."""
    made = make_parents(target, shown)
    if _command is not None:
        _command.made.extend(made)
    clean(target)


def _prepare(path: Path) -> tuple[Path, int]:
    """Check an output file, make its missing folders, clean what dead runs left, and give the
    file to replace and the mode the new one gets."""
    path = Path(path)
    with _saying(path):
        target = file_target(path)
        check_not_input(target, path, _inputs())
        _make_room(target, path)
        exists = os.path.lexists(target)
        return target, stat.S_IMODE(os.stat(target).st_mode) if exists else 0o666 & ~umask()


@contextlib.contextmanager
def atomic_files(paths: Mapping[str, Path], *, now: bool = False) -> Iterator[dict[str, Path]]:
    """Yield a temporary path per output. When the block ends without an error or a signal they
    become the outputs: with the command's other outputs when it ends, or at once with ``now``
    (module docstring, 4); on failure or a signal none is, and the temporaries go."""
    shown = {key: Path(p) for key, p in paths.items()}
    if any(is_own_temp(p) for p in shown.values()):  # a temporary of an enclosing unit
        yield shown
        return
    prepared = {key: _prepare(p) for key, p in shown.items()}
    if not now:
        _check_distinct([(target, shown[key], False) for key, (target, _) in prepared.items()])
    temps = {key: temp_name(target, "part") for key, (target, _) in prepared.items()}
    renames = []
    try:
        yield temps
        _raise_if_stopped()
        for key, (target, mode) in prepared.items():
            if not temps[key].exists():
                raise OutputError(f"{shown[key]}: nothing was written")
            os.chmod(temps[key], mode)
            sync(temps[key])  # on the disk before it is renamed over the old output
            renames.append(Rename(temps[key], target, shown[key]))
    except OSError as exc:
        key = next((k for k, t in temps.items() if exc.filename in (str(t), t)), None)
        raise write_error(exc, shown[key] if key else next(iter(shown.values()))) from None
    finally:
        if len(renames) < len(temps):
            for tmp in temps.values():
                remove(tmp)
    _hold_or_commit(renames, list(shown.values()), now)


@contextlib.contextmanager
def atomic_path(path: Path, *, now: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; it replaces ``path`` only when the block (and the
    command, unless ``now``) ends without an error or a signal (module docstring)."""
    with atomic_files({"out": path}, now=now) as temps:
        yield temps["out"]


def claim_outputs(
    files: Iterable[Path | None] = (),
    folders: Iterable[Path | None] = (),
    inputs: Iterable[Path | None] = (),
) -> None:
    """Declare, at a command's start, the files and folders it writes and the inputs it knows
    (None entries are left out; the inputs are noted, :func:`note_input`). Refused here, before
    any work: two outputs at one path or file, an output inside a folder output, an output that
    is an input or holds one, and one that marse may not replace (module docstring, 1-3)."""
    given = [Path(p) for p in inputs if p is not None]
    for path in given:
        note_input(path)
    known = [*_inputs(), *((p.resolve(), inode(p)) for p in given if inode(p) is not None)]
    claimed = []
    for path in (Path(p) for p in files if p is not None):
        with _saying(path):
            target = file_target(path)
            check_not_input(target, path, known)
        claimed.append((target, path, False))
    for path in (Path(p) for p in folders if p is not None):
        with _saying(path):
            target = folder_target(path)
            check_folder_place(target, path, known)
            check_folder(target, path)
        claimed.append((target, path, True))
    _check_distinct(claimed)


def discard(path: Path) -> None:
    """Remove the file ``path`` once the command's outputs are committed (at once outside a
    command): a file they make obsolete, such as a sweep's resume journal."""
    if _command is None:
        Path(path).unlink(missing_ok=True)
    else:
        _command.discard.append(Path(path))


@contextlib.contextmanager
def atomic_dir(path: Path) -> Iterator[Path]:
    """Yield a new temporary folder beside ``path``; when the block (and the command) ends
    without an error or a signal, its manifest is written and it replaces ``path`` (which must
    be new, empty or marse's own); else it is removed."""
    shown = Path(path)
    with _saying(shown):
        target = folder_target(shown)
        check_folder_place(target, shown, _inputs())
        _make_room(target, shown)
        check_folder(target, shown)
    _check_distinct([(target, shown, True)])
    tmp = temp_name(target, "part")
    rename = None
    _building[tmp] = shown
    try:
        tmp.mkdir(mode=0o777 & ~umask())
        yield tmp
        _raise_if_stopped()
        for name in write_manifest(tmp):
            sync(tmp / name)
        rename = Rename(tmp, target, shown, old=temp_name(target, "old"))
    except OSError as exc:
        raise write_error(exc, shown) from None
    finally:
        del _building[tmp]
        if rename is None:
            remove(tmp)
    _hold_or_commit([rename], [shown], now=False)
