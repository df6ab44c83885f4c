"""What a simulated trial is asked to be: one :class:`TrialRequest`, built by ``marse simulate``,
by a sweep's task and by a fault campaign's cell, checked once, and run by
:mod:`marsecli.stages.trials`."""

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from marsecli.control import catalogue
from marsecli.control.catalogue import ControllerEntry
from marsecli.errors import InputError
from marsecli.io.project import EMG_CNN, MPC, find_default
from marsecli.settings import MAX_SEED, number
from marsecli.sim.faults import Fault

__all__ = ["TrialRequest", "check_duration", "grid_mpc", "learned_only"]


@dataclass(frozen=True)
class TrialRequest:
    """One closed-loop trial's inputs, as given (the files are read when it runs).

    Attributes
    ----------
    controller
        A controller's name (:mod:`marsecli.control.catalogue`), parsed once into
        :attr:`entry`.
    trajectory
        A built-in exercise (``pick-and-place``, …, ``mirror``) or a task-space CSV file.
    subject
        The wearer (``subject-1``…, ``random``), or ``None`` for no wearer.
    config
        The TOML config (``[plant]``, ``[trial]``, ``[control]``, …), or ``None`` for defaults.
    seed
        The plant's and the random wearer's seed.
    offset_deg
        The initial joint offset, deg: one value for every joint, or one per joint.
    scale
        The true link parameters × this (chapter 5: 1.6).
    mpc, tube
        The tuned MPC (default :data:`~marsecli.io.project.MPC`, found by
        :func:`~marsecli.io.project.find_default`) and the tube tightening its constraints.
    disturbance, cautious
        The GP disturbance model of the learning-based MPC and its tightening, std.
    recording, emg
        A mirror trial's Myo session folder and wrist classifier (default
        :data:`~marsecli.io.project.EMG_CNN`, found as the MPC is).
    supervised
        Whether the controller runs inside the safety supervisor.
    faults
        Faults to inject.
    duration
        Keep only the exercise's first ``duration`` seconds (``None``: all of it).
    discretisation
        ``implicit`` or ``explicit`` switching terms, replacing the config's ``[control]``.
    wearer_model
        An identified wearer (``marse identify``) the controllers' nominal model carries.
    """

    controller: str
    trajectory: str
    subject: str | None = None
    config: Path | None = None
    seed: int = 0
    offset_deg: float | tuple[float, ...] = 0.0
    scale: float = 1.0
    mpc: Path | None = None
    tube: Path | None = None
    disturbance: Path | None = None
    cautious: float = 0.0
    recording: Path | None = None
    emg: Path | None = None
    supervised: bool = False
    faults: tuple[Fault, ...] = ()
    duration: float | None = None
    discretisation: str | None = None
    wearer_model: Path | None = None

    def __post_init__(self) -> None:
        entry = self.entry  # an unknown controller is refused with the nearest name
        if self.disturbance is not None and not entry.learned:
            learners = ", ".join(catalogue.with_role(lambda e: e.learned))
            raise InputError(
                f"{self.controller} learns nothing: a disturbance model is for the "
                f"learning-based controllers {learners}",
                remedy="no_disturbance",
            )
        if entry.learned and self.disturbance is None:
            raise InputError(
                f"{self.controller} needs a learned disturbance model", remedy="disturbance"
            )
        check_duration(self.duration)
        number(self.seed, "the seed", integer=True, min=0, max=MAX_SEED, remedy="seed")
        number(self.cautious, "the caution (GP std)", min=0.0, max=10.0, remedy="cautious")

    @cached_property
    def entry(self) -> ControllerEntry:
        """The requested controller's catalogue entry, looked up once."""
        return catalogue.entry(self.controller)

    @cached_property
    def mpc_file(self) -> Path:
        """The tuned MPC the trial reads (MPC controllers only): the given one, else the
        project's; refused with what to do when there is none."""
        return self.mpc or find_default(MPC)

    @cached_property
    def emg_file(self) -> Path:
        """The wrist classifier a mirror trial reads: the given one, else the project's."""
        return self.emg or find_default(EMG_CNN)


def check_duration(duration: float | None) -> None:
    """Refuse a trial length that is not a positive finite number of seconds, at most an hour
    (``None``: the whole exercise)."""
    if duration is not None:
        number(duration, "the duration (s)", above=0.0, max=3600.0, remedy="duration")


def learned_only(controller: str, disturbance: Path | None) -> Path | None:
    """The disturbance model a grid of many controllers gives ``controller``'s trial: the
    learning-based ones take it, the others none (their request would refuse it)."""
    return disturbance if catalogue.entry(controller).learned else None


def grid_mpc(controllers: list[str], mpc: Path | None) -> Path | None:
    """The tuned MPC a grid of ``controllers``' trials reads: the given one, else the project's
    when one of them is an MPC (found once, before any trial runs, so every worker reads the
    same file and a missing one is refused up front)."""
    if mpc is None and any(catalogue.entry(c).uses_mpc for c in controllers):
        return find_default(MPC)
    return mpc
