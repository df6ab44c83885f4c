"""marse: learning-based upper-limb robotic rehabilitation for 7-DoF exoskeletons.

The library is importable on its own; the ``marse`` command line (``marsecli.cli``) is a
thin layer over it.
"""

from marsecli.startup import quiet_start

quiet_start()  # first: a Ctrl-C while the command loads is one line, not a traceback

from marsecli import compiled_cache  # noqa: E402
from marsecli.io.package import installed_version  # noqa: E402

compiled_cache.configure()  # before anything imports Numba

#: "0.0.0+unknown" when running from a source tree that was not installed.
__version__ = installed_version("marse") or "0.0.0+unknown"

__all__ = ["__version__"]
