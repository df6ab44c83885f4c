"""What marse reads: regular files of bounded size, and HDF5 files whose data live in them.

Every reader opens its files through these functions, so that one rule holds for all:

* only a **regular file** is read (a symbolic link is followed); a FIFO, a device (``/dev/zero``)
  or a socket is refused before it is opened, so no read can hang or run without end;
* a text file is at most :data:`MAX_TEXT_BYTES` and a line at most :data:`MAX_LINE_CHARS`;
* a TOML file is at most :data:`MAX_TOML_BYTES`, and its tables and lists nest at most
  :data:`~marsecli.io.jsontext.MAX_DEPTH` deep (checked on the text before it is parsed);
* an HDF5 file may hold neither external or soft links, nor datasets stored outside it (external
  storage, virtual datasets), and its datasets may not declare more than :data:`MAX_DATASET_BYTES`,
  or more than :data:`MAX_EXPANSION` times the file's own size, one by one or all together,
  before any of it is read; a file too damaged to walk is refused in one line;
* every file read is noted as an input of the running command
  (:func:`~marsecli.io.outputs.note_input`), which its outputs may then not overwrite.
"""

import os
import re
import stat
import tomllib
from pathlib import Path

import h5py
import numpy as np

from marsecli.errors import InputError
from marsecli.io.jsontext import MAX_DEPTH, depth
from marsecli.io.outputs import note_input

__all__ = [
    "HDF5_DAMAGE",
    "MAX_DATASET_BYTES",
    "MAX_EXPANSION",
    "MAX_LINE_CHARS",
    "MAX_TEXT_BYTES",
    "MAX_TOML_BYTES",
    "declared_limit",
    "open_hdf5",
    "read_int16",
    "read_text",
    "read_toml",
    "regular_file",
]

#: Largest text file read (a 1-hour Kinect recording is 80 MB).
MAX_TEXT_BYTES = 2 << 30
#: Longest line of a text file (a 101-column Kinect row is about 1.3 kB).
MAX_LINE_CHARS = 1 << 20
#: Largest dataset an HDF5 input may declare, and how much larger than the file it may be
#: (compression of smooth signals stays far below).
MAX_DATASET_BYTES = 4 << 30
MAX_EXPANSION = 1000
#: Largest TOML file read (configs, robot and layout files are a few kB).
MAX_TOML_BYTES = 1 << 20
#: What h5py raises on a damaged file while it walks or reads it.
HDF5_DAMAGE = (OSError, RuntimeError, KeyError, ValueError, TypeError, SystemError)

# TOML strings (replaced by one key-like character) and comments (dropped) before the depth
# scan, so that brackets and dots inside them do not count.
_TOML_STRINGS = re.compile(
    r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'|#[^\n]*'
)
_TOML_DOTTED = re.compile(r"(?<![\w-])[\w-]++(?:[ \t]*+\.[ \t]*+[\w-]++){" + str(MAX_DEPTH) + ",}")


def regular_file(path: Path, what: str = "file") -> Path:
    """``path`` if it names a regular file (links followed), noted as an input; else refused."""
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({exc.strerror})") from None
    if stat.S_ISDIR(mode):
        raise InputError(f"{path}: is a folder, not a {what}")
    if not stat.S_ISREG(mode):
        raise InputError(
            f"{path}: is not a regular file (a FIFO, device or socket); marse reads only files"
        )
    note_input(path)
    return path


def read_text(path: Path, what: str = "file") -> str:
    """A UTF-8 text file (BOM tolerated) within the size and line-length bounds."""
    path = regular_file(path, what)
    size = path.stat().st_size
    if size > MAX_TEXT_BYTES:
        raise InputError(
            f"{path}: {size / 2**30:.1f} GiB is larger than the {MAX_TEXT_BYTES >> 30} GiB "
            "marse reads as text"
        )
    raw = _bytes(path)
    if b"\0" in raw[: 1 << 16]:
        raise InputError(f"{path}: not a text file")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InputError(f"{path}:{line}: not UTF-8 text (byte {raw[exc.start]:#04x})") from None
    if len(text) > MAX_LINE_CHARS:
        start = 0
        for number, end in enumerate(_line_ends(text), start=1):
            if end - start > MAX_LINE_CHARS:
                json = (
                    " (the file is JSON, not a table of lines)"
                    if text.lstrip()[:1] in ("[", "{")
                    else ""
                )
                raise InputError(
                    f"{path}:{number}: a line of {end - start} characters is longer than the "
                    f"{MAX_LINE_CHARS} marse reads{json}"
                )
            start = end + 1
    return text


def read_int16(path: Path, what: str = "file") -> np.ndarray:
    """The little-endian int16 values of a binary file of at most :data:`MAX_TEXT_BYTES`
    (an odd size is refused)."""
    path = regular_file(path, what)
    size = path.stat().st_size
    if size > MAX_TEXT_BYTES or size % 2:
        raise InputError(f"{path}: {size} bytes is not a file of int16 values")
    return np.frombuffer(_bytes(path), dtype="<i2").copy()


def _bytes(path: Path) -> bytes:
    """The bytes of the regular file ``path``, its read's failure said in one line."""
    try:
        return path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({exc.strerror})") from None


def read_toml(path: Path, what: str = "TOML file") -> tuple[dict, str]:
    """A TOML file's tables and its text (the text goes into artifacts as their config), within
    :data:`MAX_TOML_BYTES` and nested at most :data:`~marsecli.io.jsontext.MAX_DEPTH` deep."""
    path = regular_file(path, what)
    size = path.stat().st_size
    if size > MAX_TOML_BYTES:
        raise InputError(
            f"{path}: {size / 2**20:.1f} MiB is larger than the {MAX_TOML_BYTES >> 20} MiB "
            f"marse reads as a {what}"
        )
    text = read_text(path, what)
    if _toml_depth(text) > MAX_DEPTH:
        raise InputError(_too_deep(path))
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
    except RecursionError:
        raise InputError(_too_deep(path)) from None
    if depth(data) > MAX_DEPTH:
        raise InputError(_too_deep(path))
    return data, text


def _too_deep(path: Path) -> str:
    return f"{path}: tables and lists nest deeper than the {MAX_DEPTH} levels marse reads"


def _toml_depth(text: str) -> int:
    """An upper estimate of a TOML text's nesting: its longest dotted key, or its deepest
    brackets and braces, outside strings and comments (tomllib recurses on both, and a
    100 000-part dotted key costs it gigabytes)."""
    bare = _TOML_STRINGS.sub(lambda m: "" if m.group().startswith("#") else "s", text)
    if _TOML_DOTTED.search(bare):
        return MAX_DEPTH + 1
    level = deepest = 0
    for char in re.sub(r"[^\[\]{}]+", "", bare):
        level = level + 1 if char in "[{" else max(level - 1, 0)
        deepest = max(deepest, level)
    return deepest


def _line_ends(text: str):
    position = text.find("\n")
    while position != -1:
        yield position
        position = text.find("\n", position + 1)
    yield len(text)


def open_hdf5(path: Path) -> h5py.File:
    """Open an HDF5 input for reading after checking that everything it holds lives in it."""
    path = regular_file(path, "HDF5 file")
    try:
        h5 = h5py.File(path, "r")
    except HDF5_DAMAGE as exc:
        raise InputError(f"{path}: not a readable HDF5 file ({exc})") from None
    try:
        _check_hdf5(h5, path)
    except BaseException:
        h5.close()
        raise
    return h5


def declared_limit(path: Path) -> int:
    """The most bytes the data of the file ``path`` may declare: :data:`MAX_DATASET_BYTES`, and
    :data:`MAX_EXPANSION` times its size (at least 1 MiB)."""
    return min(MAX_DATASET_BYTES, MAX_EXPANSION * max(path.stat().st_size, 1 << 20))


def _check_hdf5(h5: h5py.File, path: Path) -> None:
    limit = declared_limit(path)
    total = 0

    def check(name: str, link: object) -> str | None:
        nonlocal total
        if isinstance(link, h5py.ExternalLink | h5py.SoftLink):
            return f"'{name}' is a link to data outside the file"
        obj = h5.get(name)
        if isinstance(obj, h5py.Dataset):
            if obj.is_virtual or obj.external:
                return f"dataset '{name}' keeps its data outside the file (external or virtual)"
            declared = obj.size * obj.dtype.itemsize
            total += declared
            if declared > limit:
                return (
                    f"dataset '{name}' declares {declared / 2**20:.0f} MiB, more than a file of "
                    f"this size can hold ({limit / 2**20:.0f} MiB)"
                )
            if total > limit:
                return (
                    f"its datasets declare {total / 2**20:.0f} MiB together (at '{name}'), more "
                    f"than a file of this size can hold ({limit / 2**20:.0f} MiB)"
                )
        return None

    def visit(name: str, link: object) -> str | None:
        # Return the reason to stop the walk (raising inside h5py's callback is not safe).
        try:
            return check(name, link)
        except HDF5_DAMAGE as exc:
            return f"'{name}' is damaged ({exc})"

    try:
        problem = h5.visititems_links(visit)
    except HDF5_DAMAGE as exc:
        problem = f"it is damaged ({exc})"
    if problem:
        raise InputError(f"{path}: {problem}; refused")
