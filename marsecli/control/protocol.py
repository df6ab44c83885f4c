"""What a trial, a fault and a safety supervisor may ask of a controller: the
:class:`Controller` protocol every controller implements, and the :class:`MpcStatus` codes of
an MPC's step.

A wrapper (:class:`~marsecli.sim.faults.SolverCap`, :class:`~marsecli.safety.supervisor.
Supervisor`) uses only these members, never a controller's own attributes; the catalogue
(:mod:`marsecli.control.catalogue`) builds the controllers.
"""

from enum import IntEnum
from typing import Protocol, runtime_checkable

from numpy.typing import NDArray

from marsecli.errors import InputError

__all__ = ["ControlLoop", "Controller", "MpcStatus", "WithoutSolver"]


class MpcStatus(IntEnum):
    """How an MPC's step was solved, the codes of the logged ``mpc_status`` signal: the MPC
    (3.76)–(3.82) as posed, without its terminal constraint outside the feasible region (the
    dual-mode step, §3.5.5), or the saturated terminal controller after a failed solve."""

    OPTIMAL = 0
    RELAXED = 1
    FALLBACK = 2


@runtime_checkable
class ControlLoop(Protocol):
    """What a trial runs once per period (:func:`~marsecli.sim.trial.run_trial`): a controller,
    or a wrapper around one."""

    brakes: NDArray | None = None
    """The holding brakes the plant is to engage (7,) bool: one array for the whole trial,
    read after ``reset`` and updated in place by ``step``; None: never any (a controller never
    brakes; a safety supervisor does)."""

    def reset(self, steps: int) -> None:
        """Start a trial of ``steps`` periods: state, counts and signal rows back to the start."""
        ...

    def step(self, k: int, q: NDArray, dq: NDArray) -> NDArray:
        """The torque command (7,), N m, at step ``k`` from the reading q (rad), q̇ (rad/s)."""
        ...

    def signals(self, steps: int) -> dict[str, NDArray]:
        """The signals logged over the first ``steps`` steps by name, each (steps, 7)."""
        ...


@runtime_checkable
class Controller(ControlLoop, Protocol):
    """A controller: the loop's members, and what a wrapper may ask of it. Members that do not
    apply to a controller have their neutral value (:class:`WithoutSolver`; no funnel: never
    at its edge)."""

    mpc_status: MpcStatus
    """How the last step's MPC was solved."""
    fallbacks: int
    """Steps of this trial whose MPC solve failed (the terminal controller applied)."""
    relaxed: int
    """Steps of this trial solved without the terminal constraint (dual mode)."""
    funnel_exits: int
    """Steps of this trial with a joint held at the prescribed-performance funnel's edge."""

    def set_solver_cap(self, cap: int | None) -> None:
        """Allow the MPC's solver at most ``cap`` pivoting steps per solve (None: no cap); a
        controller without a solver refuses (:class:`~marsecli.errors.InputError`)."""
        ...

    def can_start(self, q0: NDArray, dq0: NDArray) -> bool:
        """Whether the controller can take over the arm at q0 (rad), q̇0 (rad/s): for an MPC,
        whether its feasible region holds that state (Fig. 3.9)."""
        ...


class WithoutSolver:
    """The solver's members of :class:`Controller` for a controller without an MPC: always
    optimal, never relaxed or fallen back, no cap to set, any start."""

    mpc_status = MpcStatus.OPTIMAL
    fallbacks = 0
    relaxed = 0

    def set_solver_cap(self, cap: int | None) -> None:
        raise InputError("a solver-cap fault needs an MPC controller (one that solves a tuned MPC)")

    def can_start(self, q0: NDArray, dq0: NDArray) -> bool:
        return True
