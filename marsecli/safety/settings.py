"""The safety supervisor's thresholds (:class:`SafetySettings`, a trial config's ``[safety]``
section; :mod:`marsecli.safety.supervisor` gives the defaults' reasoning) and the bounds the
supervisor derives from them and the arm (:class:`SafeLimits`)."""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.robot.arm import Arm
from marsecli.settings import bounded

__all__ = ["SafeLimits", "SafetySettings"]


@dataclass(frozen=True)
class SafetySettings:
    """Thresholds of the supervisor (module docstring for the defaults' reasoning)."""

    position_margin_deg: float = bounded(3.0, max=90.0)
    stop_margin_deg: float = 1.0
    velocity_share: float = 0.95
    barrier_share: float = 0.85
    barrier_rate: float = bounded(100.0, max=1e4)
    tracking_deg: float = bounded(15.0, max=360.0)
    reference_velocity_share: float = 0.8
    reference_acceleration: float = bounded(10.0, max=1e4)
    stale_periods: int = bounded(10, max=10_000)
    freeze_travel_deg: float = bounded(1.0, above=0.0, max=360.0)
    dropout_periods: int = bounded(3, max=10_000)
    stop_time_s: float = bounded(0.3, max=60.0)
    observer_gain: float = bounded(50.0, max=1e4)
    external_share: float = bounded(0.5, max=100.0)
    mismatch_share: float = bounded(0.5, max=100.0)
    residual_window_s: float = bounded(1.0, max=60.0)
    actuator_lag_s: float = bounded(0.003, max=1.0)
    delay_periods: int = bounded(1, max=1000)
    torque_slew_share: float = bounded(0.0, max=1e3)

    def __post_init__(self) -> None:
        if not 0 <= self.stop_margin_deg <= self.position_margin_deg:
            raise InputError("[safety] needs 0 <= stop_margin_deg <= position_margin_deg")
        if self.tracking_deg <= 0 or self.stale_periods < 2:
            raise InputError("[safety] needs tracking_deg > 0 and stale_periods >= 2")
        shares = (self.velocity_share, self.barrier_share, self.reference_velocity_share)
        if not all(0 < s <= 1 for s in shares):
            raise InputError("[safety] velocity shares must be in (0, 1]")
        positive = {
            "stop_time_s": self.stop_time_s,
            "barrier_rate": self.barrier_rate,
            "observer_gain": self.observer_gain,
            "reference_acceleration": self.reference_acceleration,
            "external_share": self.external_share,
            "mismatch_share": self.mismatch_share,
            "residual_window_s": self.residual_window_s,
        }
        wrong = [name for name, value in positive.items() if not value > 0]
        if wrong:
            raise InputError(f"[safety] {', '.join(wrong)} must be positive")
        if not self.torque_slew_share >= 0:
            raise InputError(
                "[safety] torque_slew_share (of the torque range per ms) must be >= 0; 0: no "
                "slew limit"
            )
        if self.dropout_periods < 0 or self.delay_periods < 0 or self.actuator_lag_s < 0:
            raise InputError("[safety] dropout_periods, delay_periods and actuator_lag_s >= 0")


@dataclass(frozen=True)
class SafeLimits:
    """What the supervisor checks and acts within, per joint (7,): the joint range (rad) and
    its stop margin, the velocity limit, the safe and the barrier's velocity (rad/s), the
    torque limits and the slew per period (N m; None: no slew limit), the residual thresholds
    (N m), the tracking bound and the freeze travel (rad), the torque a barrier counts on
    (N m), the stop's braking rate (1/s) and the time it hands over to the brakes (s)."""

    lower: NDArray
    upper: NDArray
    stop_lo: NDArray
    stop_hi: NDArray
    vlimit: NDArray
    vmax: NDArray
    vbar: NDArray
    tmin: NDArray
    tmax: NDArray
    slew: NDArray | None
    external: NDArray
    mismatch: NDArray
    track: float
    travel: float
    reach: NDArray
    brake: float
    handover: float

    @classmethod
    def of(cls, arm: Arm, limits: str, settings: SafetySettings, dt: float) -> "SafeLimits":
        """The bounds of ``arm`` in its ``limits`` box under ``settings``, at the period ``dt``."""
        box = arm.limits(limits)
        lower, upper = np.asarray(box.lower, float), np.asarray(box.upper, float)
        stop = np.radians(settings.stop_margin_deg)
        vlimit = np.asarray(arm.velocity_max, float)
        tmin, tmax = np.asarray(arm.torque_min), np.asarray(arm.torque_max)
        span = tmax - tmin
        share = settings.torque_slew_share
        scale = np.maximum(-tmin, tmax)
        return cls(
            lower,
            upper,
            lower + stop,
            upper - stop,
            vlimit,
            settings.velocity_share * vlimit,
            settings.barrier_share * vlimit,
            tmin,
            tmax,
            share * span * dt / 1e-3 if share > 0 else None,
            settings.external_share * scale,
            settings.mismatch_share * scale,
            np.radians(settings.tracking_deg),
            np.radians(settings.freeze_travel_deg),
            0.5 * np.minimum(-tmin, tmax),
            8.0 / settings.stop_time_s,
            2.0 * settings.stop_time_s / 3.0,
        )
