"""A closed-loop trial put together from objects already loaded (``marse simulate`` loads the
files and parses the config, :mod:`marsecli.stages.trials`): the reference as the controller
receives it under the faults and the supervisor, the true plant, the controller of a
catalogue :class:`~marsecli.control.catalogue.ControllerEntry` and what wraps it.
:func:`~marsecli.sim.trial.run` runs what :func:`build_trial` builds.
"""

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.control.catalogue import ControllerEntry, make_controller
from marsecli.control.controllers import ControlSettings
from marsecli.control.fixed_time import SIMULATION, FixedTimeSettings
from marsecli.control.mpc import MpcProblem, TubeMpc
from marsecli.control.protocol import Controller, ControlLoop
from marsecli.control.sliding import ErlGains
from marsecli.disturbance.model import DisturbanceGP
from marsecli.errors import InputError
from marsecli.human.anthropometry import subject_by_name
from marsecli.robot.arm import Arm
from marsecli.robot.model import build_model
from marsecli.safety.supervisor import Event, SafetySettings, Supervisor, safe_reference
from marsecli.sim.faults import Fault, SolverCap, corrupt_reference
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.wearer import add_wearer, scale_model, with_inertias

__all__ = ["Trial", "TrialSettings", "build_trial", "knowing_plant"]


@dataclass(frozen=True)
class TrialSettings:
    """A trial's settings: the plant's, the controllers' (``[control]``, the ISM's gains,
    ``[fxt]``), the supervisor's (None: no supervisor) and the joint limits of the exercise."""

    plant: PlantSettings = field(default_factory=PlantSettings)
    control: ControlSettings = field(default_factory=ControlSettings)
    ism: ErlGains | None = None
    """The ISM's gains; None: the controller's own
    (:meth:`~marsecli.control.catalogue.ControllerEntry.ism_gains`)."""
    fixed_time: FixedTimeSettings = SIMULATION
    safety: SafetySettings | None = None
    limits: str = "exercise"


def knowing_plant(control: ControlSettings, plant: PlantSettings) -> ControlSettings:
    """What a controller knows of the drive it runs on: ``control`` with its reading delay and
    drive lag, where not given, those of ``plant`` (its ``delay`` and ``actuator_lag``); every
    trial's controller, simulated or live, is built with these."""
    return control.knowing(plant.delay, plant.actuator_lag)


@dataclass(frozen=True)
class Trial:
    """A trial ready to run: its settings, the ``controller`` and the ``loop`` the trial steps
    (the controller, under a solver cap, inside the ``supervisor``), the plant, the reference
    as the controller receives it, the start q0 (rad; at the reference's velocity), the ISM's
    gains in use, and the events of the reference's safety edits."""

    settings: TrialSettings
    entry: ControllerEntry
    controller: Controller
    loop: ControlLoop
    supervisor: Supervisor | None
    plant: Plant
    reference: Reference
    q0: NDArray
    ism_gains: ErlGains | None
    events: list[Event] = field(default_factory=list)


def build_trial(
    arm: Arm,
    entry: ControllerEntry,
    reference: Reference,
    settings: TrialSettings,
    *,
    problem: MpcProblem | None = None,
    mpc: TubeMpc | None = None,
    disturbance: DisturbanceGP | None = None,
    cautious: float = 0.0,
    faults: tuple[Fault, ...] = (),
    seed: int = 0,
    offset_deg: float | tuple[float, ...] = 0.0,
    scale: float = 1.0,
    subject: str | None = None,
    wearer_model: dict | None = None,
) -> Trial:
    """The trial of ``entry``'s controller on ``reference``: the reference corrupted by the
    reference-stream faults (the jitter drawn from ``seed``) and, with a supervisor, made safe; the
    true plant (the nominal model's link parameters × ``scale``, the ``subject``'s arm drawn from
    ``seed``, the faults); the controller on the nominal model (the MPC ones with ``problem`` and,
    if already built, its ``mpc``; the learned ones with ``disturbance`` and ``cautious``; with an
    identified ``wearer_model``, joint → inertia, the nominal model carries it), refused if it
    cannot start at the reference's start offset by ``offset_deg``; the controller knows the plant's
    delay and lag unless ``settings.control`` gives them (:func:`knowing_plant`)."""
    control = knowing_plant(settings.control, settings.plant)
    settings = dataclasses.replace(settings, control=control)
    reference = corrupt_reference(reference, faults, seed)
    safety = settings.safety
    events: list[Event] = []
    if safety is not None:
        reference, events = safe_reference(arm, reference, settings.limits, safety)
    nominal = build_model(arm)
    true_model = scale_model(nominal, scale) if scale != 1.0 else nominal
    if subject is not None:
        true_model = add_wearer(true_model, arm, subject_by_name(subject, seed))
    plant = Plant(true_model, settings.plant, arm.torque_min, arm.torque_max, faults=faults)
    if wearer_model is not None:
        nominal = with_inertias(nominal, wearer_model)
    q0 = reference.q[0] + np.radians(offset_deg)
    law = make_controller(
        entry,
        nominal,
        reference,
        problem,
        (arm.torque_min, arm.torque_max),
        ism=settings.ism,
        disturbance=disturbance,
        cautious=cautious,
        fixed_time=settings.fixed_time,
        control=settings.control,
        mpc=mpc,
    )
    if not law.can_start(q0, reference.dq[0]):
        raise InputError(
            f"the initial state (offset {offset_deg} deg) is outside the MPC's feasible "
            "region (Fig. 3.9): start closer to the reference or use a longer horizon"
        )
    capped = any(f.kind == "solver-cap" for f in faults)
    driven = SolverCap(law, faults, reference.dt) if capped else law
    supervisor = (
        None
        if safety is None
        else Supervisor(
            driven,
            nominal,
            arm,
            reference,
            settings.limits,
            safety,
            sequence=lambda: plant.sequence,
        )
    )
    return Trial(
        settings,
        entry,
        law,
        driven if supervisor is None else supervisor,
        supervisor,
        plant,
        reference,
        q0,
        entry.ism_gains(settings.ism),
        events,
    )
