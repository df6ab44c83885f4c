"""MATLAB ``.mat`` inputs (NinaPro's files), read through the io layer's rule for inputs: a
regular file (:func:`~marsecli.io.inputs.regular_file`), refused in one line when SciPy cannot
read it."""

from pathlib import Path

from marsecli.errors import InputError
from marsecli.io.inputs import regular_file

__all__ = ["read_mat"]


def read_mat(path: Path) -> dict:
    """The variables of the MATLAB file ``path`` (version 4 to 7.2), by name."""
    import scipy.io  # here: SciPy's readers are a slow import few commands need

    path = regular_file(Path(path), "MATLAB file")
    try:
        return scipy.io.loadmat(path)
    except Exception as exc:  # scipy.io raises many kinds on malformed files; all mean the same
        raise InputError(f"{path}: not a readable MATLAB file ({exc})") from None
