"""What an output path names, for the output layer (:mod:`marsecli.io.outputs`): the regular file
or the folder it will replace, checked so that nothing is written outside the paths given and
nothing marse did not write is replaced (docs/files.md).

These checks raise :class:`OutputError` in the user's words; a system error while checking is
left to the caller, which says it with the user's path.
"""

import contextlib
import os
import stat
from pathlib import Path

from marsecli.errors import MarseError
from marsecli.io.manifest import foreign_entry
from marsecli.io.units import is_own_temp

__all__ = [
    "Key",
    "OutputError",
    "check_distinct",
    "check_folder",
    "check_folder_place",
    "check_not_input",
    "file_named",
    "file_target",
    "folder_target",
    "in_temp",
    "inode",
    "make_parents",
    "resolved",
    "unmake",
]


class OutputError(MarseError):
    """An output that cannot be written where the user asked, said with the user's path."""


#: A file as the checks compare it: its resolved path and its inode (None if it is not there).
Key = tuple[Path, tuple[int, int] | None]


def resolved(path: Path, shown: Path) -> Path:
    """``path`` absolute with every link followed, or one line for a link loop."""
    try:
        return Path(path).resolve()
    except RuntimeError:
        raise OutputError(f"{shown}: a symbolic link loop; give another path") from None
    except OSError as exc:
        raise OutputError(f"{shown}: cannot follow it: {exc.strerror or exc}") from None


def inode(path: Path) -> tuple[int, int] | None:
    """The (device, inode) of the file ``path`` names, or None if there is none."""
    try:
        info = os.stat(path)
    except (OSError, ValueError):
        return None
    return info.st_dev, info.st_ino


def file_target(path: Path) -> Path:
    """The regular file that ``path`` names (a symlink's target), or refuse a folder, a special
    file, a link loop and a link into a folder that does not exist (no folder is made for it)."""
    real = path
    if path.is_symlink():
        real = resolved(path, path)
        if not real.parent.is_dir():
            raise OutputError(
                f"{path}: a symbolic link to {real}, in a folder that does not exist; marse makes "
                "no folder for a link: give another path"
            )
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


def file_named(path: Path) -> Path:
    """``path``, an output file that side outputs are named after (``T.h5``: ``T.png``), or one
    line when it names no file (``.``, ``..``, ``/``)."""
    path = Path(path)
    if path.name in ("", ".."):
        raise OutputError(f"{path}: is a folder; give a file name")
    return path


def folder_target(path: Path) -> Path:
    """The folder that ``path`` names, absolute (``.`` and ``..`` taken as the folders they are
    now), its last part unresolved so that a link there is refused, not followed."""
    full = Path(path).absolute()
    if full.name in ("", ".."):
        full = resolved(full, path)
    if full == full.parent:
        raise OutputError(f"{path}: is the root folder; give a folder to write")
    return full


def make_parents(path: Path, shown: Path) -> list[Path]:
    """Make the folders ``path`` lies in that are missing, but none a link points to: a link to
    a missing folder on the way is refused. Returns the folders made; if one cannot be made,
    those made before it are removed."""
    missing, folder = [], Path(path).parent
    while not os.path.lexists(folder):
        missing.append(folder)
        folder = folder.parent
    if folder.is_symlink() and not folder.exists():
        raise OutputError(
            f"{shown}: {folder} is a symbolic link to a missing folder; marse makes no folder "
            "for a link: give another path"
        )
    made: list[Path] = []
    try:
        for each in reversed(missing):
            with contextlib.suppress(FileExistsError):  # made meanwhile by another run
                each.mkdir()
                made.append(each)
    except OSError:
        unmake(made)
        raise
    return made


def unmake(folders: list[Path]) -> None:
    """Remove the ``folders`` :func:`make_parents` made, deepest first, each only if empty."""
    for folder in reversed(folders):
        with contextlib.suppress(OSError):
            folder.rmdir()


def in_temp(path: Path) -> bool:
    """Whether ``path`` lies in a folder output this process is building."""
    return any(is_own_temp(parent) for parent in Path(path).parents)


def check_not_input(path: Path, shown: Path, inputs: list[Key]) -> None:
    """Refuse an output ``path`` that is one of the command's ``inputs``, by path or inode."""
    if not inputs:
        return
    full, node = resolved(path, shown), inode(path)
    for source, source_node in inputs:
        if source == full or (node is not None and source_node == node):
            raise OutputError(
                f"{shown}: is also an input of this command ({source}); write the output elsewhere"
            )


def check_folder_place(path: Path, shown: Path, inputs: list[Key]) -> None:
    """Refuse a folder output ``path`` that is or holds the current folder, or is or holds one
    of the command's ``inputs``."""
    full = resolved(path, shown)
    if Path.cwd().resolve().is_relative_to(full):
        raise OutputError(
            f"{shown}: is the current folder or holds it, and marse replaces an output folder "
            "whole; run marse from another folder or give another folder"
        )
    check_not_input(path, shown, inputs)
    inside = [source for source, _ in inputs if source.is_relative_to(full)]
    if inside:
        raise OutputError(f"{shown}: holds an input of this command ({inside[0]}); write elsewhere")


def check_folder(path: Path, shown: Path) -> None:
    """Refuse a folder output ``path`` that exists and is not marse's own as it is now: empty,
    or exactly what its manifest lists (:func:`~marsecli.io.manifest.foreign_entry`)."""
    if path.is_symlink():
        raise OutputError(
            f"{shown}: is a symbolic link; marse replaces a folder output whole, never through "
            "a link: give the folder itself or a new one"
        )
    if path.exists() and not path.is_dir():
        raise OutputError(f"{shown}: exists and is not a folder; give a folder name")
    why = foreign_entry(path) if path.is_dir() else None
    if why:
        raise OutputError(
            f"{shown}: a folder that marse did not write ({why}); give a new or empty folder, "
            "or move its content away"
        )


def _place(path: Path) -> tuple | None:
    """Where a file not yet there will be: its folder's (device, inode) and its name, the same
    for one folder reached by two paths (a bind mount)."""
    folder = inode(Path(path).parent)
    return None if folder is None else (*folder, Path(path).name)


def check_distinct(outputs: list[tuple[Path, Path, bool]]) -> None:
    """Refuse two ``outputs`` (target, the user's path, whether a folder) that are one path or
    one file, or one inside a folder output."""
    seen: list[tuple[Path, tuple | None, Path, bool]] = []
    for target, shown, folder in outputs:
        path, node = resolved(target, shown), inode(target) or _place(target)
        for other, other_node, other_shown, other_folder in seen:
            same = other == path or (node is not None and other_node == node)
            inside = (other_folder and path.is_relative_to(other)) or (
                folder and other.is_relative_to(path)
            )
            if same or inside:
                what = f"{'is also' if same else 'overlaps'} {other_shown}, another output"
                if shown == other_shown:
                    what = "is given for two outputs"
                raise OutputError(f"{shown}: {what} of this command; give each output its own path")
        seen.append((path, node, shown, folder))
