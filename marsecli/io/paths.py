"""What is at a path, asked through the io layer: a file, a folder or nothing; the files a
folder holds; a folder made inside an output the output layer is building
(:mod:`marsecli.io.outputs`). Reading and writing content is left to the readers
(:mod:`marsecli.io.inputs`) and writers (:mod:`marsecli.io.outputs`, :mod:`marsecli.io.textout`)."""

from pathlib import Path

__all__ = ["absolute", "exists", "files_in", "folders_in", "is_file", "is_folder", "make_folder"]


def absolute(path: Path) -> Path:
    """``path`` as an absolute path, symbolic links resolved (what a record names)."""
    return Path(path).resolve()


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


def folders_in(folder: Path) -> list[Path]:
    """The folders directly in ``folder`` (links followed), by name, hidden ones left out."""
    return sorted(p for p in Path(folder).iterdir() if p.is_dir() and not p.name.startswith("."))


def make_folder(path: Path) -> Path:
    """The folder ``path``, made if missing, inside a folder output being built
    (:func:`~marsecli.io.outputs.atomic_dir`'s temporary folder)."""
    Path(path).mkdir(exist_ok=True)
    return Path(path)
