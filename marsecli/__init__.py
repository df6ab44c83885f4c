"""marse: learning-based upper-limb robotic rehabilitation for 7-DoF exoskeletons.

The library is importable on its own; the ``marse`` command line (``marsecli.cli``) is a
thin layer over it.
"""

from importlib.metadata import PackageNotFoundError, version

from marsecli import compiled_cache

compiled_cache.configure()  # before anything imports Numba

try:
    __version__ = version("marse")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
