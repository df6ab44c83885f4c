"""The controllers a trial can run, each built from (nominal model, settings), with ``reset()``
and ``step(k, q, dq) -> τ`` once per period.

Implemented: ``smc`` (conventional SMC, T3.5 gains) and ``smc-erl`` (SMC with the exponential
reaching law, T4.3 gains), both on the feedback-linearised nominal model (3.58).
"""

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from marsecli.control.base import FeedbackLinearisation, Reference
from marsecli.control.sliding import ErlGains, SlidingMode
from marsecli.errors import InputError

__all__ = ["CONTROLLERS", "SlidingModeController", "SmcSettings", "make_controller"]

#: λ of the SMC surfaces (T3.5, T4.3), 1/s.
LAMBDA = (32.0, 26.0, 13.0, 38.0, 13.0, 5.0, 4.0)


@dataclass(frozen=True)
class SmcSettings:
    """Surface slopes λ (1/s) and switching gains k (rad/s²); ``erl`` adds the reaching law."""

    lam: tuple[float, ...] = LAMBDA
    k: tuple[float, ...] = (600.0, 600.0, 600.0, 200.0, 800.0, 200.0, 100.0)
    erl: ErlGains | None = None


#: Conventional SMC of T3.5 and SMC-ERL of T4.3 (δ = 0.1, α = 20, p = 1).
DEFAULTS = {
    "smc": SmcSettings(),
    "smc-erl": SmcSettings(
        k=(145.0, 155.0, 160.0, 45.0, 180.0, 55.0, 30.0),
        erl=ErlGains(k=(145.0, 155.0, 160.0, 45.0, 180.0, 55.0, 30.0)),
    ),
}
CONTROLLERS = tuple(DEFAULTS)


@dataclass
class SlidingModeController:
    """Γ = M₀ν + h₀ with ν from a sliding surface on the tracking error."""

    model: pin.Model
    settings: SmcSettings
    reference: Reference
    log: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.fl = FeedbackLinearisation(self.model)
        self.law = SlidingMode(
            np.asarray(self.settings.lam, float),
            np.asarray(self.settings.k, float),
            self.settings.erl,
        )

    def reset(self) -> None:
        """Nothing to forget: the conventional surfaces have no memory."""

    def step(self, k: int, q: NDArray, dq: NDArray) -> tuple[NDArray, dict[str, NDArray]]:
        """Torque command and the logged signals (ν, s) at step ``k``."""
        q_d, dq_d, ddq_d = self.reference.at(k)
        nu, s = self.law.nu(q - q_d, dq - dq_d, ddq_d)
        return self.fl.torque(q, dq, nu), {"nu": nu, "sigma": s}


def make_controller(name: str, model: pin.Model, reference: Reference) -> SlidingModeController:
    """A controller by name (:data:`CONTROLLERS`) with its thesis parameters."""
    if name not in DEFAULTS:
        raise InputError(f"unknown controller '{name}'; available: {', '.join(CONTROLLERS)}")
    return SlidingModeController(model, DEFAULTS[name], reference)
