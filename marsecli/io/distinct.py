"""Inputs given more than once: the same file or folder named twice (by one path or by two, a
link or a hard link), which would be read and counted twice, is refused naming both."""

from collections.abc import Iterable
from pathlib import Path

from marsecli.errors import InputError
from marsecli.io.targets import inode

__all__ = ["distinct_inputs"]


def distinct_inputs(paths: Iterable[Path], what: str) -> None:
    """Refuse ``paths`` (the command's ``what``, e.g. "recording") if two are one file or folder:
    the same resolved path, or the same device and inode."""
    seen: dict[object, Path] = {}
    for path in map(Path, paths):
        keys: list[object] = [path.resolve()]
        node = inode(path)  # None for a missing input, refused by its reader, naming it
        if node is not None:
            keys.append(node)
        for key in keys:
            if key in seen:
                same = "" if str(seen[key]) == str(path) else f" (as {seen[key]})"
                raise InputError(f"{path}: the {what} is given twice{same}; give each once")
        seen.update(dict.fromkeys(keys, path))
