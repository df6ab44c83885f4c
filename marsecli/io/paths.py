"""What is at a path, asked through the io layer: a file, a folder or nothing; the files a
folder holds; whether two paths are one file; a folder made or a file removed inside an output
the output layer is building (:mod:`marsecli.io.outputs`). Reading and writing content is left
to the readers (:mod:`marsecli.io.inputs`) and writers (:mod:`marsecli.io.outputs`,
:mod:`marsecli.io.textout`)."""

import contextlib
import os
from pathlib import Path

__all__ = ["exists", "files_in", "is_file", "is_folder", "make_folder", "remove_file", "same_file"]


def exists(path: Path) -> bool:
    """Whether anything (a file, a folder, a link's target) is at ``path``."""
    return Path(path).exists()


def is_file(path: Path) -> bool:
    """Whether ``path`` names a regular file (a symbolic link followed)."""
    return Path(path).is_file()


def is_folder(path: Path) -> bool:
    """Whether ``path`` names a folder (a symbolic link followed)."""
    return Path(path).is_dir()


def files_in(folder: Path) -> list[Path]:
    """The regular files directly in ``folder``, by name."""
    return sorted(p for p in Path(folder).iterdir() if p.is_file())


def same_file(a: Path, b: Path) -> bool:
    """Whether ``a`` and ``b`` are one existing file (by device and inode: links, hard links
    and other spellings of one path included)."""
    with contextlib.suppress(OSError):
        first, second = os.stat(a), os.stat(b)
        return (first.st_dev, first.st_ino) == (second.st_dev, second.st_ino)
    return False


def make_folder(path: Path) -> Path:
    """The folder ``path``, made if missing, inside a folder output being built
    (:func:`~marsecli.io.outputs.atomic_dir`'s temporary folder)."""
    Path(path).mkdir(exist_ok=True)
    return Path(path)


def remove_file(path: Path) -> None:
    """Remove the file ``path`` marse wrote (nothing when it is gone already)."""
    Path(path).unlink(missing_ok=True)
