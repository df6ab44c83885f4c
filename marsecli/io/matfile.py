"""MATLAB ``.mat`` inputs (NinaPro's files), read through the io layer's rules for inputs: a
regular file (:func:`~marsecli.io.inputs.regular_file`) whose variables declare no more than
such a file can hold (:func:`~marsecli.io.inputs.declared_limit`, checked on their headers
before any is read: a compressed variable can declare gigabytes in a few megabytes), refused in
one line when SciPy cannot read it."""

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from marsecli.errors import InputError
from marsecli.io.inputs import declared_limit, regular_file

__all__ = ["read_mat"]


def read_mat(path: Path) -> dict:
    """The variables of the MATLAB file ``path`` (version 4 to 7.2), by name."""
    import scipy.io  # here: SciPy's readers are a slow import few commands need

    path = regular_file(Path(path), "MATLAB file")
    limit = declared_limit(path)
    declared = sum(8 * math.prod(shape) for _, shape, _ in _read(scipy.io.whosmat, path))
    if declared > limit:
        raise InputError(
            f"{path}: its variables declare {declared / 2**20:.0f} MiB, more than a file of this "
            f"size can hold ({limit / 2**20:.0f} MiB); refused"
        )
    return _read(scipy.io.loadmat, path)


def _read(read: Callable[[Path], Any], path: Path) -> Any:
    try:
        return read(path)
    except Exception as exc:  # scipy.io raises many kinds on malformed files; all mean the same
        raise InputError(f"{path}: not a readable MATLAB file ({exc})") from None
