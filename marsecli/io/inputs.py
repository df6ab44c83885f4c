"""What marse reads: regular files of bounded size, and HDF5 files whose data live in them.

Every reader opens its files through these functions, so that one rule holds for all:

* only a **regular file** is read (a symbolic link is followed); a FIFO, a device (``/dev/zero``)
  or a socket is refused before it is opened, so no read can hang or run without end;
* a text file is at most :data:`MAX_TEXT_BYTES` and a line at most :data:`MAX_LINE_CHARS`;
* an HDF5 file may hold neither external or soft links, nor datasets stored outside it (external
  storage, virtual datasets), and no dataset may declare more than :data:`MAX_DATASET_BYTES`, or
  more than :data:`MAX_EXPANSION` times the file's own size, before any of it is read;
* every file read is noted as an input of the running command
  (:func:`~marsecli.io.outputs.note_input`), which its outputs may then not overwrite.
"""

import os
import stat
import tomllib
from pathlib import Path

import h5py

from marsecli.errors import InputError
from marsecli.io.outputs import note_input

__all__ = [
    "MAX_DATASET_BYTES",
    "MAX_EXPANSION",
    "MAX_LINE_CHARS",
    "MAX_TEXT_BYTES",
    "open_hdf5",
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
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({exc.strerror})") from None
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
                raise InputError(
                    f"{path}:{number}: a line of {end - start} characters is longer than the "
                    f"{MAX_LINE_CHARS} marse reads"
                )
            start = end + 1
    return text


def read_toml(path: Path, what: str = "TOML file") -> tuple[dict, str]:
    """A TOML file's tables and its text (the text goes into artifacts as their config)."""
    text = read_text(path, what)
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None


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
    except OSError as exc:
        raise InputError(f"{path}: not a readable HDF5 file ({exc})") from None
    try:
        _check_hdf5(h5, path)
    except BaseException:
        h5.close()
        raise
    return h5


def _check_hdf5(h5: h5py.File, path: Path) -> None:
    limit = min(MAX_DATASET_BYTES, MAX_EXPANSION * max(path.stat().st_size, 1 << 20))

    def visit(name: str, link: object) -> str | None:
        # Return the reason to stop the walk (raising inside h5py's callback is not safe).
        if isinstance(link, h5py.ExternalLink | h5py.SoftLink):
            return f"'{name}' is a link to data outside the file"
        obj = h5.get(name)
        if isinstance(obj, h5py.Dataset):
            if obj.is_virtual or obj.external:
                return f"dataset '{name}' keeps its data outside the file (external or virtual)"
            declared = obj.size * obj.dtype.itemsize
            if declared > limit:
                return (
                    f"dataset '{name}' declares {declared / 2**20:.0f} MiB, more than a file of "
                    f"this size can hold ({limit / 2**20:.0f} MiB)"
                )
        return None

    problem = h5.visititems_links(visit)
    if problem:
        raise InputError(f"{path}: {problem}; refused")
