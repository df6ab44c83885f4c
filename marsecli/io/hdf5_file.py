"""A new HDF5 file built in memory and written to its path in one plain write.

HDF5 that meets a full disk or a file-size limit while writing reports it from its
deallocators (tracebacks that Python can only print) and leaves its objects in a state where
freeing them crashes the interpreter. Built in memory, the file meets the disk only through
Python's own write, whose failure is one :class:`OSError` naming the path.
"""

import contextlib
import secrets
from collections.abc import Iterator
from pathlib import Path

import h5py

__all__ = ["new_hdf5"]


@contextlib.contextmanager
def new_hdf5(path: Path) -> Iterator[h5py.File]:
    """Yield a new, empty HDF5 file; when the block ends without an error, its bytes are written
    to ``path`` (a temporary file of the output layer, :func:`~marsecli.io.outputs.atomic_path`).
    """
    name = f"memory-{secrets.token_hex(8)}.h5"  # HDF5 refuses two open files of one name
    h5 = h5py.File(name, "w", driver="core", backing_store=False)
    try:
        yield h5
        h5.flush()
        image = h5.id.get_file_image()
    finally:
        h5.close()
    try:
        with open(path, "wb") as file:
            file.write(image)
    except OSError as exc:  # a failed write names no file: name it
        raise OSError(exc.errno, exc.strerror, str(path)) from None
