"""A trial's config (``marse simulate --config``): its file read and checked, and its sections
parsed into :class:`~marsecli.sim.build.TrialSettings`."""

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.control.controllers import ControlSettings
from marsecli.control.fixed_time import REAL_TIME, SIMULATION, FixedTimeSettings
from marsecli.control.sliding import ErlGains
from marsecli.errors import InputError
from marsecli.ingest.myo import MyoSession
from marsecli.io.inputs import read_toml
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.safety.supervisor import SafetySettings
from marsecli.settings import build_settings, check_sections, number
from marsecli.sim.build import TrialSettings
from marsecli.sim.plant import PlantSettings
from marsecli.sim.references import TRAJECTORIES, default_limits, make_reference
from marsecli.stages.mpc import MpcSettings
from marsecli.swivel.store import swivel_for_targets
from marsecli.targets import read_targets
from marsecli.trajectories import TaskTrajectory

if TYPE_CHECKING:  # it imports torch: only the mirror trajectory loads it
    from marsecli.wrist.stream import WristClassifier

__all__ = ["CONFIG_SECTIONS", "read_config", "trial_limits", "trial_reference", "trial_settings"]

#: The sections a trial's config may have (each is checked key by key where it is read).
CONFIG_SECTIONS = ("plant", "trial", "mpc", "ism", "control", "safety", "fxt")


@dataclasses.dataclass(frozen=True)
class _TrialTable:
    """``[trial]``: the joint limits the trial is checked against (the arm's named box)."""

    limits: str = "exercise"


def read_config(path: Path | None) -> tuple[dict, str]:
    """A trial config's tables and text; an unknown section is refused with the nearest, and
    so is a section that is not a table, or an unknown key of ``[trial]`` or ``[mpc]``."""
    if path is None:
        return {}, ""
    data, text = read_toml(Path(path), "config file")
    check_sections(data, CONFIG_SECTIONS, str(path))
    for name, section in data.items():
        if not isinstance(section, dict):
            raise InputError(f"{path}: [{name}] must be a table, not {section!r:.40}")
    build_settings(_TrialTable, data.get("trial", {}), f"{path}: [trial]")
    if "mpc" in data:  # read by tune-mpc; checked here too, so that no command ignores it
        build_settings(MpcSettings, data["mpc"], f"{path}: [mpc]")
    return data, text


def _plant_settings(section: dict, subject_given: bool, seed: int) -> PlantSettings:
    """``[plant]`` checked key by key (marsecli.settings); the wearer's force only with a
    wearer (10 N unless set)."""
    settings = build_settings(PlantSettings, {"seed": seed, **section}, "[plant]")
    force = section.get("wearer_force", 10.0) if subject_given else 0.0
    return dataclasses.replace(settings, wearer_force=float(force))


def _ism_gains(section: dict | None) -> ErlGains | None:
    """The ``[ism]`` section's reaching-law gains (k, and optionally delta, alpha, p), or None
    for the controller's own defaults."""
    return None if section is None else build_settings(ErlGains, section, "[ism]")


def _fixed_time(section: dict | None) -> tuple[FixedTimeSettings, NDArray, NDArray]:
    """The ``[fxt]`` section: ``preset`` ("simulation", §5.5.2, or "real-time", §5.5.4), any
    field of :class:`FixedTimeSettings` to override, and the disturbance bounds ``w`` (|ẇ|) and
    ``w0`` (|w(0)|) for the fixed-time bound (5.56) (0 by default: the nominal bound)."""
    section = dict(section or {})
    presets = {"simulation": SIMULATION, "real-time": REAL_TIME}
    preset = section.pop("preset", "simulation")
    if not isinstance(preset, str) or preset not in presets:
        raise InputError(f"[fxt] preset must be one of {', '.join(presets)}, not {preset!r}")
    bounds = []
    for key in ("w", "w0"):
        given = section.pop(key, 0.0)
        values = given if isinstance(given, list) else [given]
        if len(values) not in (1, N_JOINTS):
            raise InputError(f"[fxt] {key} needs one value or seven")
        bounds.append(np.array([number(v, f"[fxt] {key}", min=0.0) for v in values]))
    settings = build_settings(FixedTimeSettings, section, "[fxt]", base=presets[preset])
    return settings, bounds[0], bounds[1]


def _safety(section: dict, plant: PlantSettings) -> SafetySettings:
    """The ``[safety]`` section: any field of :class:`SafetySettings` (defaults documented in
    :mod:`marsecli.safety.supervisor`); the drive's slew limit, unless given, is the plant's
    (``[plant] torque_slew_share``: the drive's specification)."""
    values = {"torque_slew_share": plant.torque_slew_share, **section}
    return build_settings(SafetySettings, values, "[safety]")


def trial_settings(
    cfg: dict,
    trajectory: str,
    *,
    subject_given: bool,
    seed: int,
    supervised: bool,
    discretisation: str | None,
) -> tuple[TrialSettings, NDArray, NDArray]:
    """A trial config's settings (``discretisation`` replaces its ``[control]`` one), and the
    fixed-time bound's disturbance bounds w, w0 (:func:`_fixed_time`)."""
    ism = _ism_gains(cfg.get("ism"))
    control_section = cfg.get("control", {})
    if discretisation is not None:
        control_section = {**control_section, "discretisation": discretisation}
    control = build_settings(ControlSettings, control_section, "[control]")
    plant = _plant_settings(cfg.get("plant", {}), subject_given, seed)
    limits = trial_limits(cfg, trajectory)
    safety = _safety(cfg.get("safety", {}), plant) if supervised else None
    fixed_time, w, w0 = _fixed_time(cfg.get("fxt"))
    return TrialSettings(plant, control, ism, fixed_time, safety, limits), w, w0


def trial_limits(cfg: dict, trajectory: str) -> str:
    """The joint limits a trial of ``trajectory`` keeps: the config's ``[trial] limits``, else
    the trajectory's own (:func:`~marsecli.sim.references.default_limits`)."""
    return cfg.get("trial", {}).get("limits", default_limits(trajectory))


def trial_reference(
    arm: Arm,
    trajectory: str,
    *,
    limits: str | None = None,
    recording: MyoSession | None = None,
    wrist: "WristClassifier | None" = None,
    swivel: str | None = None,
) -> Reference:
    """The joint reference of ``trajectory`` (:func:`~marsecli.sim.references.make_reference`)
    with its files read here: a task-space CSV's targets and their swivel angles (its ``psi``
    column, else ``swivel``, else the project's GP), and the mirror's Myo ``recording`` as the
    armbands the loop reads."""
    task = None
    if trajectory not in TRAJECTORIES and Path(trajectory).suffix.lower() == ".csv":
        path = Path(trajectory)
        targets = read_targets(path)
        psi = swivel_for_targets(arm, targets, swivel, path, remedy="psi_default").psi
        task = TaskTrajectory(targets.t, targets.wrist, targets.euler, psi)
    armbands = None if recording is None else recording.armbands()
    return make_reference(
        arm, trajectory, limits=limits, recording=armbands, wrist=wrist, task=task
    )
