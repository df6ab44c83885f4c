"""Every artifact kind marse writes or reads: its schema name, version and typed reader.

This module is the one place that spells a schema name (``marse.<kind>/<version>``); every other
module names an artifact by its :class:`Contract`. What each artifact holds, and which command
writes and reads it, is described in docs/artifacts.md (one section per contract).
"""

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from marsecli.errors import InputError, SchemaError
from marsecli.io.artifacts import Artifact, read_artifact
from marsecli.io.jsontext import MAYBE, NUMBER
from marsecli.io.jsontext import field as json_field

__all__ = [
    "CONTRACTS",
    "DISCOMFORT",
    "DISTURBANCE",
    "EMG",
    "EMG_MODEL",
    "JOINTS",
    "KINECT",
    "KINECT_TRUTH",
    "MPC",
    "MYO_TRUTH",
    "SWEEP",
    "SWEEP_JOURNAL",
    "SWIVEL_GP",
    "TRIAL",
    "TUBE",
    "Contract",
    "load_artifact",
    "read_either",
]


@dataclass(frozen=True)
class Contract:
    """One artifact kind: ``name`` and ``version`` make its schema ``marse.<name>/<version>``.

    Attributes
    ----------
    name
        The kind, e.g. ``"trial"``.
    version
        The layout's version; a reader refuses any other.
    description
        What the artifact holds, in one line.
    attributes
        The JSON kind of each attribute its readers use (``NoneType`` in a kind admits null; a
        mapping of kinds, an object whose keys have those kinds); an artifact holding one of
        another kind is refused in one line naming it.
    """

    name: str
    version: int
    description: str
    attributes: Mapping[str, Any] = field(default_factory=dict, hash=False)

    @property
    def schema(self) -> str:
        """The schema name stored in the file's ``schema`` attribute, e.g. ``marse.trial/1``."""
        return f"marse.{self.name}/{self.version}"

    def read(self, path: Path) -> Artifact:
        """Read the artifact at ``path``, refusing one of another kind or version, or one whose
        attributes are not of their kinds."""
        return read_either(path, self)


def _check_kinds(attrs: Mapping[str, Any], kinds: Mapping[str, Any], within: str = "") -> None:
    """Every key of ``kinds`` that ``attrs`` holds is of its kind; a kind that is a mapping
    means a JSON object whose keys are checked in turn (``within`` names it)."""
    for key, kind in kinds.items():
        if key in attrs:
            name, nested = within + key, isinstance(kind, Mapping)
            value = json_field({name: attrs[key]}, name, dict if nested else kind)
            if nested:
                _check_kinds(value, kind, f"{name}.")


_NULL = type(None)
#: The kinds of the attributes the readers of each artifact use (their writers are in stages/).
_SYNTHETIC = {"synthetic": bool}
_WINDOWS = {**_SYNTHETIC, "window": int, "step": int}
#: What a trial's attributes are (marsecli.stages.trials writes them; docs/artifacts.md).
_TRIAL_ATTRIBUTES: dict[str, Any] = {
    **dict.fromkeys(("controller", "trajectory", "limits", "subject"), str),
    **dict.fromkeys(("seed", "fallbacks", "relaxed", "learned_from", "funnel_exits"), int),
    **dict.fromkeys(("diverged", "simulated", "synthetic"), bool),
    **dict.fromkeys(("parameter_scale", "cautious"), NUMBER),
    **dict.fromkeys(("duration_s", "protective_stop_s"), MAYBE),
    **dict.fromkeys(("ism_gains", "compensation"), (list, _NULL)),
    **dict.fromkeys(("events", "faults", "reaching_bound_s", "settling_bound_s"), list),
    **dict.fromkeys(("control", "fixed_time", "disturbance_bounds", "arm_fingerprint"), dict),
    "plant": {"delay": int, "seed": int},
    "supervisor": {"stop_time_s": MAYBE},
    **dict.fromkeys(("emg_saturated_s", "mirror_swivel"), dict),
    "offset_deg": (int, float, list),
    "disturbance": (str, _NULL),
}
KINECT = Contract(
    "kinect", 1, "Ingested Kinect motions in the base frame, with splits.", _SYNTHETIC
)
KINECT_TRUTH = Contract("kinect-truth", 1, "The ground truth beside a synthetic Kinect recording.")
EMG = Contract(
    "emg",
    1,
    "EMG feature windows of Myo or NinaPro recordings, labelled, split.",
    {**_WINDOWS, "classes": list, "source": str},
)
MYO_TRUTH = Contract("myo-truth", 1, "The ground truth beside a synthetic Myo session.")
SWIVEL_GP = Contract("swivel-gp", 1, "The GP swivel-angle model: training set, hyperparameters.")
DISCOMFORT = Contract("discomfort", 1, "The fitted weights of the discomfort index.")
JOINTS = Contract("joints", 1, "A joint trajectory: times and angles, with per-target extras.")
EMG_MODEL = Contract(
    "emg_model",
    1,
    "The wrist EMG classifiers (CNN and baselines) and scores.",
    {**_WINDOWS, "chosen": str, "classes": list},
)
MPC = Contract(
    "mpc",
    1,
    "Tuned MPC terminal ingredients: K_mpc, eta, P, terminal level.",
    {"alpha": NUMBER, "feasible_joint": int},
)
TUBE = Contract("tube", 1, "A tube set from a trial's mismatch and the tightened constraints.")
DISTURBANCE = Contract(
    "disturbance",
    1,
    "The sparse GP disturbance model of the learning MPC.",
    {"arm": str, "dt": NUMBER, "trials": list},
)
TRIAL = Contract(
    "trial", 1, "One closed-loop trial at 1 kHz, logged step by step.", _TRIAL_ATTRIBUTES
)
LIVE = Contract("live", 1, "A live mirror-therapy session's log at 1 kHz, as the loop ran it.")
SWEEP = Contract("sweep", 2, "A sweep's table: one row of metrics per grid task.")
SWEEP_JOURNAL = Contract("sweep-journal", 2, "The JSON-lines journal of a running sweep.")

#: Every contract, in the order of the data's way from recordings to trials and sweeps.
CONTRACTS: tuple[Contract, ...] = (
    KINECT,
    KINECT_TRUTH,
    EMG,
    MYO_TRUTH,
    SWIVEL_GP,
    DISCOMFORT,
    JOINTS,
    EMG_MODEL,
    MPC,
    TUBE,
    DISTURBANCE,
    TRIAL,
    LIVE,
    SWEEP,
    SWEEP_JOURNAL,
)

#: The sweep's files, which have readers of their own (:mod:`marsecli.io.sweeptable`).
_SWEEP_FILES = (SWEEP, SWEEP_JOURNAL)


def read_either(path: Path, *contracts: Contract) -> Artifact:
    """Read the artifact at ``path`` if it is of one of ``contracts`` (kind and version),
    refusing any other, or one whose attributes are not of its contract's kinds."""
    artifact = read_artifact(path, [c.schema for c in contracts])
    contract = next(c for c in contracts if c.schema == artifact.schema)
    try:
        _check_kinds(artifact.attrs, contract.attributes)
    except InputError as exc:
        raise SchemaError(f"{path}: its attribute {exc}") from None
    return artifact


def load_artifact(path: Path) -> Artifact:
    """The marse artifact at ``path``, whatever its kind: an HDF5 file a marse command wrote
    (every artifact of docs/artifacts.md but a sweep's table and journal, which
    :mod:`marsecli.io.sweeptable` reads).

    Its ``schema`` (e.g. ``marse.trial/1``) says what it is (docs/artifacts.md), ``data`` and
    ``units`` hold its datasets, ``attrs`` what the command recorded, ``config`` and ``inputs``
    how it was made. A file that is not one, or of a layout this marse does not read, is refused
    with :class:`~marsecli.errors.SchemaError` or :class:`~marsecli.errors.InputError`.
    """
    return read_either(path, *(c for c in CONTRACTS if c not in _SWEEP_FILES))
