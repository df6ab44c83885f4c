"""Feedback linearisation on the nominal model (3.55)–(3.60), and the reference to track.

``Γ = M₀(q) ν + h₀(q, q̇)`` (3.58) with M₀ from Pinocchio's CRBA and h₀ = C₀q̇ + G₀ from its
``nonLinearEffects`` (RNEA with zero acceleration): the nominal arm then behaves as the double
integrators q̈ = ν + ω₀ (3.59)–(3.60).
"""

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.model import mass_matrix

__all__ = [
    "FeedbackLinearisation",
    "Reference",
    "SignalLog",
    "double_integrator",
    "joint_step",
    "state_box",
]


@dataclass(frozen=True)
class Reference:
    """Joint reference sampled every ``dt``: q_d, q̇_d, q̈_d, each ``(T, 7)`` (rad, rad/s, rad/s²)."""

    q: NDArray[np.float64]
    dq: NDArray[np.float64]
    ddq: NDArray[np.float64]
    dt: float

    def __post_init__(self) -> None:
        shape = self.q.shape
        if not (shape == self.dq.shape == self.ddq.shape and shape[1:] == (N_JOINTS,)):
            raise InputError(f"a reference needs q, dq, ddq of the same shape (T, {N_JOINTS})")

    def at(self, k: int) -> tuple[NDArray, NDArray, NDArray]:
        """The reference at step ``k`` (held at its last sample afterwards)."""
        k = min(k, len(self.q) - 1)
        return self.q[k], self.dq[k], self.ddq[k]

    def head(self, steps: int) -> "Reference":
        """The reference's first ``steps`` samples (all of it if it is shorter)."""
        return Reference(self.q[:steps], self.dq[:steps], self.ddq[:steps], self.dt)


def double_integrator(n: int = N_JOINTS) -> tuple[NDArray, NDArray]:
    """A and B of (3.60) for n joints: z = [q, q̇]."""
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    b = np.zeros((2 * n, n))
    b[n:] = np.eye(n)
    return a, b


def joint_step(dt: float) -> tuple[NDArray, NDArray]:
    """One joint's double integrator discretised exactly over ``dt``: z⁺ = A_d z + B_d ν with
    z = [q, q̇] and ν held over the step."""
    return np.array([[1.0, dt], [0.0, 1.0]]), np.array([0.5 * dt * dt, dt])


def state_box(arm: Arm, limits: str = "exercise") -> tuple[NDArray, NDArray]:
    """The state constraint set Z as per-joint bounds (7, 2): position (the ``limits`` box, rad)
    and velocity (±the velocity limit, rad/s)."""
    box = arm.limits(limits)
    velocity = np.asarray(arm.velocity_max, float)
    return np.column_stack([box.lower, -velocity]), np.column_stack([box.upper, velocity])


class FeedbackLinearisation:
    """Γ = M₀ν + h₀ (3.58) on a nominal Pinocchio model."""

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.data = model.createData()

    def terms(self, q: NDArray, dq: NDArray) -> tuple[NDArray, NDArray]:
        """M₀(q) and h₀(q, q̇)."""
        mass = mass_matrix(self.model, self.data, q)
        return mass, pin.nonLinearEffects(self.model, self.data, q, dq)

    def torque(self, q: NDArray, dq: NDArray, nu: NDArray) -> NDArray:
        mass, bias = self.terms(q, dq)
        return mass @ nu + bias


class SignalLog:
    """The signals a controller logs per step (``names``), written into preallocated rows
    ``log`` (steps, len(names), 7) by ``step``; ``reset(steps)`` makes room for a trial."""

    names: tuple[str, ...]

    def _record(self, steps: int) -> None:
        self.log = np.zeros((steps, len(self.names), N_JOINTS))

    def signals(self, steps: int) -> dict[str, NDArray]:
        """The signals of the first ``steps`` steps by name, each (steps, 7)."""
        return {name: self.log[:steps, i] for i, name in enumerate(self.names)}
