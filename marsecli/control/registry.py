"""The controllers by name: every name a trial accepts (:class:`ControllerName`), what a name
says (:class:`ControllerSpec`, parsed once here and nowhere else), and the factory that builds
a :class:`~marsecli.control.protocol.Controller` from it with its thesis parameters.

* ``smc``, ``smc-erl`` — the sliding-mode family: conventional SMC (T3.5 gains) and SMC with
  the exponential reaching law (T4.3 gains), :class:`~marsecli.control.controllers.
  SlidingModeController`;
* ``mpc``, ``mpc-ism`` — the robust MPC (3.76)–(3.82) alone and with the ISM (3.61)–(3.68),
  T3.5 gains; ``lbmpc``, ``lbmpc-ism`` — the learning-based MPC (4.34)–(4.40) on a trained GP
  disturbance model, alone and with the ISM (4.11)–(4.16), T4.3 gains:
  :class:`~marsecli.control.controllers.MpcController`;
* ``fxt-sta-ppc`` — the fixed-time super-twisting-like law with prescribed performance
  (5.41)–(5.57), :class:`~marsecli.control.fixed_time.FixedTimeController`.
"""

import dataclasses
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.control.controllers import (
    DEFAULTS,
    ISM_GAINS,
    ISM_GAINS_CH4,
    ControlSettings,
    MpcController,
    SlidingModeController,
)
from marsecli.control.fixed_time import SIMULATION, FixedTimeController, FixedTimeSettings
from marsecli.control.mpc import MpcProblem, TubeMpc
from marsecli.control.protocol import Controller
from marsecli.control.sliding import ErlGains
from marsecli.disturbance.model import DisturbanceGP
from marsecli.errors import InputError
from marsecli.settings import did_you_mean

__all__ = ["ControllerName", "ControllerSpec", "Family", "ism_gains", "make_controller"]


class ControllerName(StrEnum):
    """Every controller a trial can run, by the name the command line takes."""

    SMC = "smc"
    SMC_ERL = "smc-erl"
    MPC = "mpc"
    MPC_ISM = "mpc-ism"
    LBMPC = "lbmpc"
    LBMPC_ISM = "lbmpc-ism"
    FXT_STA_PPC = "fxt-sta-ppc"


class Family(StrEnum):
    """The control law a controller is built on."""

    SLIDING = "sliding-mode"
    MPC = "mpc"
    FIXED_TIME = "fixed-time"


@dataclass(frozen=True)
class ControllerSpec:
    """What a controller's name says: its ``family``, whether an ISM adds to it (``ism``) and
    whether it predicts with a learned disturbance model (``learned``)."""

    name: ControllerName
    family: Family
    ism: bool = False
    learned: bool = False

    @classmethod
    def parse(cls, name: str) -> "ControllerSpec":
        """The spec of a controller's name; an unknown name is refused with the nearest."""
        try:
            return _SPECS[ControllerName(name)]
        except ValueError:
            names = [n.value for n in ControllerName]
            raise InputError(
                f"unknown controller '{name}'{did_you_mean(str(name), names)} "
                f"(available: {', '.join(names)})"
            ) from None

    @property
    def uses_mpc(self) -> bool:
        """Whether the controller solves an MPC (it needs a tuned one, ``marse tune-mpc``)."""
        return self.family is Family.MPC


_SPECS = {
    spec.name: spec
    for spec in (
        ControllerSpec(ControllerName.SMC, Family.SLIDING),
        ControllerSpec(ControllerName.SMC_ERL, Family.SLIDING),
        ControllerSpec(ControllerName.MPC, Family.MPC),
        ControllerSpec(ControllerName.MPC_ISM, Family.MPC, ism=True),
        ControllerSpec(ControllerName.LBMPC, Family.MPC, learned=True),
        ControllerSpec(ControllerName.LBMPC_ISM, Family.MPC, ism=True, learned=True),
        ControllerSpec(ControllerName.FXT_STA_PPC, Family.FIXED_TIME),
    )
}


#: The ``[control]`` settings of a config without that section.
_CONTROL = ControlSettings()


def ism_gains(spec: ControllerSpec, given: ErlGains | None = None) -> ErlGains | None:
    """The ISM gains of a controller with an ISM: ``given``, else chapter 4's (T4.3) for the
    learned one and chapter 3's (T3.5) for the others; None without an ISM."""
    if not spec.ism:
        return None
    return given or (ISM_GAINS_CH4 if spec.learned else ISM_GAINS)


def make_controller(
    controller: ControllerSpec | str,
    model: pin.Model,
    reference: Reference,
    problem: MpcProblem | None = None,
    torque_limits: tuple[NDArray, NDArray] | None = None,
    *,
    ism: ErlGains | None = None,
    disturbance: DisturbanceGP | None = None,
    cautious: float = 0.0,
    fixed_time: FixedTimeSettings = SIMULATION,
    control: ControlSettings = _CONTROL,
    mpc: TubeMpc | None = None,
) -> Controller:
    """A controller by spec or name with its thesis parameters; the MPC ones need the
    ``problem`` of a tuned MPC (:func:`~marsecli.control.tuned.mpc_problem`) and the
    torque limits (min, max), the learned ones a trained disturbance model (and, with
    ``cautious`` = k > 0, tighten the state constraints by k standard deviations of the
    learned prediction); ``ism`` replaces the default ISM gains; ``fxt-sta-ppc`` takes
    ``fixed_time`` (§5.5.2's by default); ``control`` chooses how the switching terms of the
    sliding modes are discretised (implicit by default) and every controller's estimator and
    the drive it assumes (:meth:`~marsecli.control.controllers.ControlSettings.knowing` gives
    it the plant's delay and lag; without, none); ``mpc`` is ``problem``'s MPC when it is
    already built (reset by the controller)."""
    spec = controller
    if not isinstance(spec, ControllerSpec):
        spec = ControllerSpec.parse(spec)
    name = spec.name.value
    discretisation = control.discretisation
    limits = None
    if torque_limits is not None:
        limits = (np.asarray(torque_limits[0], float), np.asarray(torque_limits[1], float))
    if spec.family is Family.SLIDING:
        settings = dataclasses.replace(
            DEFAULTS[name], discretisation=discretisation, control=control
        )
        return SlidingModeController(model, settings, reference, limits)
    if spec.family is Family.FIXED_TIME:
        return FixedTimeController(model, fixed_time, reference, control, limits)
    if problem is None:
        raise InputError(f"controller '{name}' needs a tuned MPC", remedy="mpc")
    if limits is None:
        raise InputError(f"controller '{name}' needs the torque limits")
    if spec.learned and disturbance is None:
        raise InputError(f"controller '{name}' needs a disturbance model", remedy="disturbance")
    learned = disturbance if spec.learned else None
    if cautious < 0 or (cautious > 0 and not spec.learned):
        raise InputError("cautious k >= 0 applies to the learning-based MPC only")
    return MpcController(
        model,
        problem,
        reference,
        limits,
        ism_gains(spec, ism),
        learned,
        cautious,
        discretisation,
        control,
        built=mpc,
    )
