"""Where a model or config a command needs and was not given is found, whatever the current
folder: its place in the pipeline's layout (``models/mpc.h5``, …) under the current folder, else
under the project the current folder is in (the first folder up holding the pipeline's
``Makefile`` and ``pipelines/``), else under marse's own checkout (an editable install).
Every default path of the package is one :class:`Default` here."""

from dataclasses import dataclass
from pathlib import Path

from marsecli.errors import InputError

__all__ = [
    "BENCH_CONFIG",
    "DISCOMFORT",
    "EMG_CNN",
    "MPC",
    "SWIVEL_GP",
    "Default",
    "find_default",
    "is_project",
    "search_folders",
]


@dataclass(frozen=True)
class Default:
    """A file a command reads unless given another.

    Attributes
    ----------
    path
        Its place relative to the project's root, as the pipeline writes it.
    what
        What it is, for the refusal (``tuned MPC``).
    remedy
        The :class:`~marsecli.errors.MarseError` remedy key naming the option to pass and the
        command that makes it.
    """

    path: Path
    what: str
    remedy: str


#: The tuned MPC of ``marse tune-mpc`` the MPC controllers read.
MPC = Default(Path("models/mpc.h5"), "tuned MPC", remedy="mpc_default")
#: The wrist classifier of ``marse train-emg`` the mirror trials and ``live mirror`` read.
EMG_CNN = Default(Path("models/emg_cnn.h5"), "wrist classifier", remedy="emg_default")
#: The swivel GP of ``marse train-gp`` (``eval-hik``, ``live kinect``, targets without psi).
SWIVEL_GP = Default(Path("models/swivel_gp.h5"), "swivel GP", remedy="gp_default")
#: The discomfort weights of ``marse tune-discomfort`` (``eval-hik``).
DISCOMFORT = Default(Path("models/discomfort.h5"), "discomfort model", remedy="discomfort_default")
#: The pipeline config whose ``[mpc]`` section ``marse bench`` tunes.
BENCH_CONFIG = Default(Path("pipelines/chapter3.toml"), "config", remedy="bench_config_default")

#: The root of marse's own checkout when installed editable (``marsecli/io/`` is two below).
_CHECKOUT = Path(__file__).resolve().parents[2]


def is_project(folder: Path) -> bool:
    """Whether ``folder`` is a project's root: it holds the ``Makefile`` and ``pipelines/``."""
    return (folder / "Makefile").is_file() and (folder / "pipelines").is_dir()


def search_folders(start: Path | None = None) -> list[Path]:
    """The folders a default is looked for under, in order, each once: ``start`` (default the
    current folder), the project holding it, marse's own checkout."""
    here = (start or Path.cwd()).resolve()
    found = [here]
    project = next((f for f in (here, *here.parents) if is_project(f)), None)
    for folder in (project, _CHECKOUT if is_project(_CHECKOUT) else None):
        if folder is not None and folder not in found:
            found.append(folder)
    return found


def find_default(default: Default, start: Path | None = None) -> Path:
    """The absolute path of ``default`` under the first of :func:`search_folders` holding it;
    refused, with the folders looked in, when none does."""
    folders = search_folders(start)
    for folder in folders:
        if (folder / default.path).is_file():
            return folder / default.path
    raise InputError(
        f"no {default.what} given and none at {default.path} "
        f"(looked in {', '.join(str(f) for f in folders)})",
        remedy=default.remedy,
    )
