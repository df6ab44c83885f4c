"""Where Numba keeps the compiled code: a directory named by the digest of the compiled sources.

Numba checks a cached function against its own source file only. A function compiled together
with callees from other modules (the MPC's route calls the active-set method and the kernels;
the trial loop calls the plant) would keep running the old callees after only their modules
changed, an upgrade or an edit: results from code that is no longer there. Keyed by a digest of
every module that uses Numba, any such change starts a new, empty cache, and unchanged sources
share one. A ``NUMBA_CACHE_DIR`` the user sets is left as it is.
"""

import hashlib
import os
from pathlib import Path

from marsecli.io.package import source_files

__all__ = ["cache_dir", "configure"]


def cache_dir(package: Path, base: Path) -> Path:
    """``base``/<digest of the package's modules that use Numba, their paths and texts>."""
    digest = hashlib.sha256()
    for name, text in source_files(package):
        if b"numba" in text:
            digest.update(name.encode())
            digest.update(text)
    return base / digest.hexdigest()[:16]


def configure() -> None:
    """Point Numba's cache at :func:`cache_dir` under the user's cache directory, unless
    ``NUMBA_CACHE_DIR`` is set already. Called on import of :mod:`marsecli`, before Numba's."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    home = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    os.environ["NUMBA_CACHE_DIR"] = str(
        cache_dir(Path(__file__).parent, Path(home, "marse", "numba"))
    )
