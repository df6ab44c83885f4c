"""The controllers by name, declared once: one :class:`ControllerEntry` per controller (its
family, a line for ``--help``, its settings, the builder that makes it, what it needs and logs,
whether it runs live and the roles the thesis gives it), :func:`register` for a module that adds
one, the lookups every reader of a controller's identity uses, and :func:`make_controller`,
which checks what an entry needs and lets the entry build.

The thesis's seven (:mod:`marsecli.control.thesis_controllers`) are registered on import:

* ``smc``, ``smc-erl`` — the sliding-mode family: conventional SMC (T3.5 gains) and SMC with
  the exponential reaching law (T4.3 gains);
* ``mpc``, ``mpc-ism`` — the robust MPC (3.76)–(3.82) alone and with the ISM (3.61)–(3.68),
  T3.5 gains; ``lbmpc``, ``lbmpc-ism`` — the learning-based MPC (4.34)–(4.40) on a trained GP
  disturbance model, alone and with the ISM (4.11)–(4.16), T4.3 gains;
* ``fxt-sta-ppc`` — the fixed-time super-twisting-like law with prescribed performance
  (5.41)–(5.57).
"""

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.control.base import Reference
from marsecli.control.controllers import ControlSettings
from marsecli.control.fixed_time import FixedTimeSettings
from marsecli.control.mpc import MpcProblem, TubeMpc
from marsecli.control.protocol import Controller
from marsecli.control.sliding import ErlGains
from marsecli.disturbance.model import DisturbanceGP
from marsecli.errors import InputError
from marsecli.settings import did_you_mean

__all__ = [
    "ControllerBuild",
    "ControllerEntry",
    "ControllerRoles",
    "Family",
    "compared",
    "defaults",
    "entries",
    "entry",
    "learning_chains",
    "live_names",
    "make_controller",
    "names",
    "proposed",
    "published",
    "ranked",
    "register",
    "unregister",
    "with_role",
]


class Family(StrEnum):
    """The control laws of the thesis's controllers (a registered one may name its own)."""

    SLIDING = "sliding-mode"
    MPC = "mpc"
    FIXED_TIME = "fixed-time"


@dataclass(frozen=True)
class ControllerBuild:
    """What a builder makes a controller from: the nominal ``model``, the ``reference``, the
    torque ``limits`` (min, max; N m) or None, the tuned MPC's ``problem`` (and its ``mpc`` if
    already built), the ISM's gains given (None: the entry's), the learned ``disturbance`` and
    its ``cautious`` tightening (std), ``[fxt]`` (None: the entry's) and ``[control]``."""

    model: pin.Model
    reference: Reference
    limits: tuple[NDArray, NDArray] | None = None
    problem: MpcProblem | None = None
    mpc: TubeMpc | None = None
    ism: ErlGains | None = None
    disturbance: DisturbanceGP | None = None
    cautious: float = 0.0
    fixed_time: FixedTimeSettings | None = None
    control: ControlSettings = field(default_factory=ControlSettings)


@dataclass(frozen=True)
class ControllerRoles:
    """What the thesis says of a controller: its name there (``label``), the chapter proposing
    it, the chapters whose tables list it, its place (0 first) in each ordering the thesis or
    the report gives (a table's ranking, ``Fig3.20``: who chatters most, ``faults``: whose trial
    shows a fault, ``bench``: the bench's order, ``live``: the live sessions' choice), the
    controller running trial T1 of its learning chain (chapter 4), its published figures by
    table, the issue's targets for it and the commands whose default it is (``simulate``, the
    lists of ``sweep`` and ``faults``)."""

    label: str
    proposed: int | None = None
    compared: tuple[int, ...] = ()
    ranks: Mapping[str, int] = field(default_factory=dict)
    learns_after: str | None = None
    published: Mapping[str, Any] = field(default_factory=dict)
    targets: Mapping[str, Any] = field(default_factory=dict)
    defaults: tuple[str, ...] = ()


@dataclass(frozen=True)
class ControllerEntry:
    """One controller: its ``name`` (what the command line takes), ``family``, a one-line
    ``description``, its ``settings`` (the thesis's gains), the ``builder`` making it from a
    :class:`ControllerBuild`, whether it solves a tuned MPC (``uses_mpc``) or learns from a
    disturbance model (``learned``), the default gains of its ISM (``ism``; None: no ISM), the
    signals it ``logs`` with their units, whether it runs ``live``, and its thesis ``roles``. Every
    controller takes the wearer's nominal model."""

    name: str
    family: str
    description: str
    settings: Any
    builder: Callable[["ControllerEntry", ControllerBuild], Controller]
    logs: Mapping[str, str]
    roles: ControllerRoles
    uses_mpc: bool = False
    learned: bool = False
    ism: ErlGains | None = None
    live: bool = False

    def ism_gains(self, given: ErlGains | None = None) -> ErlGains | None:
        """The gains of its ISM: ``given``, else its own; None without an ISM."""
        return None if self.ism is None else given or self.ism

    def build(self, build: ControllerBuild) -> Controller:
        """The controller on ``build``, what it needs checked first."""
        if self.uses_mpc and build.problem is None:
            raise InputError(f"controller '{self.name}' needs a tuned MPC", remedy="mpc")
        if self.uses_mpc and build.limits is None:
            raise InputError(f"controller '{self.name}' needs the torque limits")
        if self.learned and build.disturbance is None:
            raise InputError(
                f"controller '{self.name}' needs a disturbance model", remedy="disturbance"
            )
        if build.cautious < 0 or (build.cautious > 0 and not self.learned):
            raise InputError("cautious k >= 0 applies to the learning-based MPC only")
        return self.builder(self, build)


_ENTRIES: dict[str, ControllerEntry] = {}
#: The ``[control]`` settings of a config without that section.
_CONTROL = ControlSettings()


def register(new: ControllerEntry) -> ControllerEntry:
    """Add ``new`` to the catalogue (a name already there is refused)."""
    if new.name in _ENTRIES:
        raise ValueError(f"controller '{new.name}' is already registered")
    _ENTRIES[new.name] = new
    return new


def unregister(name: str) -> None:
    """Take ``name`` out of the catalogue."""
    del _ENTRIES[name]


def entry(name: "str | ControllerEntry") -> ControllerEntry:
    """The entry of ``name``; an unknown name is refused with the nearest."""
    if isinstance(name, ControllerEntry):
        return name
    found = _ENTRIES.get(str(name))
    if found is None:
        raise InputError(
            f"unknown controller '{name}'{did_you_mean(str(name), _ENTRIES)} "
            f"(available: {', '.join(_ENTRIES)})"
        )
    return found


def entries() -> tuple[ControllerEntry, ...]:
    """Every entry, in the order registered."""
    return tuple(_ENTRIES.values())


def names() -> tuple[str, ...]:
    """Every controller's name, in the order registered."""
    return tuple(_ENTRIES)


def with_role(keep: Callable[[ControllerEntry], bool]) -> tuple[str, ...]:
    """The names of the entries ``keep`` holds for, in the order registered."""
    return tuple(e.name for e in _ENTRIES.values() if keep(e))


def ranked(key: str) -> tuple[str, ...]:
    """The controllers placed in ordering ``key`` (:class:`ControllerRoles`), first first."""
    placed = [e for e in _ENTRIES.values() if key in e.roles.ranks]
    return tuple(e.name for e in sorted(placed, key=lambda e: e.roles.ranks[key]))


def defaults(command: str) -> tuple[str, ...]:
    """The controllers ``command`` runs when given none, in the order registered."""
    return with_role(lambda e: command in e.roles.defaults)


def live_names() -> tuple[str, ...]:
    """The controllers that run live, the default first."""
    return tuple(n for n in ranked("live") if _ENTRIES[n].live)


def proposed(chapter: int) -> str:
    """The controller chapter ``chapter`` of the thesis proposes."""
    return next(e.name for e in _ENTRIES.values() if e.roles.proposed == chapter)


def compared(chapter: int) -> tuple[str, ...]:
    """The controllers the tables of chapter ``chapter`` list, in the order registered."""
    return with_role(lambda e: chapter in e.roles.compared)


def published(table: str) -> dict[str, Any]:
    """The thesis's figures of ``table`` by controller."""
    return {e.name: e.roles.published[table] for e in entries() if table in e.roles.published}


def learning_chains() -> list[tuple[str, str]]:
    """Chapter 4's learning chains as (T1's controller, the learner), the proposed one first."""
    learners = [e for e in _ENTRIES.values() if e.roles.learns_after is not None]
    learners.sort(key=lambda e: e.roles.proposed is None)
    return [(e.roles.learns_after, e.name) for e in learners]


def make_controller(
    controller: ControllerEntry | str,
    model: pin.Model,
    reference: Reference,
    problem: MpcProblem | None = None,
    torque_limits: tuple[NDArray, NDArray] | None = None,
    *,
    ism: ErlGains | None = None,
    disturbance: DisturbanceGP | None = None,
    cautious: float = 0.0,
    fixed_time: FixedTimeSettings | None = None,
    control: ControlSettings = _CONTROL,
    mpc: TubeMpc | None = None,
) -> Controller:
    """A controller by entry or name with its thesis parameters (:class:`ControllerBuild` says
    what each argument is); the MPC ones need the ``problem`` of a tuned MPC
    (:func:`~marsecli.control.tuned.mpc_problem`) and the torque limits, the learned ones a
    trained disturbance model (``cautious`` = k > 0 tightens the state constraints by k standard
    deviations of the learned prediction); ``control`` chooses how the switching terms are
    discretised (implicit by default) and every controller's estimator and the drive it assumes
    (:meth:`~marsecli.control.controllers.ControlSettings.knowing`)."""
    limits = None
    if torque_limits is not None:
        limits = (np.asarray(torque_limits[0], float), np.asarray(torque_limits[1], float))
    build = ControllerBuild(
        model, reference, limits, problem, mpc, ism, disturbance, cautious, fixed_time, control
    )
    return entry(controller).build(build)


from marsecli.control import thesis_controllers  # noqa: E402, F401  (registers the seven)
