"""Numeric CSV read in chunks: fast (NumPy's C parser), bounded memory, exact error locations.

Each chunk of lines is parsed by :func:`numpy.loadtxt`; only when a chunk fails are its lines
parsed one by one, to name the first offending line and the reason. Locations are written
``file:line`` with lines counted from 1, as an editor shows them.
"""

import io
import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError

__all__ = ["NumericChunk", "iter_numeric_chunks", "open_text", "read_numeric"]

CHUNK_LINES = 20_000


@dataclass(frozen=True)
class NumericChunk:
    """Parsed rows ``values`` ``(n, ncols)`` and the file line of each row, ``lines`` ``(n,)``."""

    values: NDArray[np.float64]
    lines: NDArray[np.int64]


def open_text(path: Path) -> TextIO:
    """Open a text file (UTF-8, BOM tolerated, any line end) or refuse it with one clear line."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not a file")
    try:
        handle = open(path, encoding="utf-8-sig", newline=None)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    try:
        handle.read(1 << 16)
        handle.seek(0)
    except UnicodeDecodeError:
        handle.close()
        raise InputError(f"{path}: not a text file") from None
    return handle


def _explain(path: Path, text: str, line: int, ncols: int) -> InputError | None:
    fields = text.strip().split(",")
    if len(fields) != ncols:
        return InputError(f"{path}:{line}: {len(fields)} fields where the header has {ncols}")
    try:
        [float(x) for x in fields]
    except ValueError:
        return InputError(f"{path}:{line}: a value is not a number")
    return None


def iter_numeric_chunks(
    handle: TextIO,
    path: Path,
    ncols: int,
    first_line: int,
    chunk_lines: int = CHUNK_LINES,
) -> Iterator[NumericChunk]:
    """Parse the rest of ``handle`` as rows of ``ncols`` comma-separated finite numbers.

    Blank lines are skipped; NaN and infinite values are refused with their line.

    Parameters
    ----------
    handle
        Open text file positioned at the first data line, which is file line ``first_line``.
    path
        The file's name, for messages.
    """
    line_no = first_line
    while True:
        block = list(itertools.islice(handle, chunk_lines))
        if not block:
            return
        numbers = [line_no + k for k, text in enumerate(block) if text.strip()]
        texts = [text for text in block if text.strip()]
        line_no += len(block)
        if not texts:
            continue
        try:
            values = np.loadtxt(io.StringIO("".join(texts)), delimiter=",", ndmin=2, dtype=float)
            ok = values.shape == (len(texts), ncols)
        except ValueError:
            ok = False
        if not ok:
            for line, text in zip(numbers, texts, strict=True):
                error = _explain(path, text, line, ncols)
                if error:
                    raise error
            raise InputError(f"{path}:{numbers[0]}: these rows cannot be read as numbers")
        bad = ~np.isfinite(values)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            raise InputError(f"{path}:{numbers[row]}: column {col + 1} is NaN or infinite")
        yield NumericChunk(values, np.asarray(numbers))


def read_numeric(handle: TextIO, path: Path, ncols: int, first_line: int) -> NumericChunk:
    """All remaining rows of ``handle`` as one chunk (see :func:`iter_numeric_chunks`)."""
    chunks = list(iter_numeric_chunks(handle, path, ncols, first_line))
    if not chunks:
        return NumericChunk(np.empty((0, ncols)), np.empty(0, dtype=np.int64))
    return NumericChunk(
        np.concatenate([c.values for c in chunks]), np.concatenate([c.lines for c in chunks])
    )
