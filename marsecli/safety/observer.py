"""The supervisor's momentum observer on the nominal model (De Luca's residual,
r = K_O(p − p₀ − ∫(τ + Cᵀq̇ − g + r)dt), p = M₀q̇): the torque the model does not explain,
split into a fast part (r less its slow average: a spasm, a lost or saturated drive) and a
slow part (a mismatch of the parameters); armed after five of its time constants."""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.robot.arm import N_JOINTS
from marsecli.safety.settings import SafetySettings

__all__ = ["MomentumObserver", "ObserverState"]


@dataclass
class ObserverState:
    """The observer's state: the first momentum p₀, the integral ∫(τ + Cᵀq̇ − g + r)dt, the
    residual r (each (7,), N m s or N m), the trusted periods seen, the last β = g − Cᵀq̇
    and the residual's slow average (None until armed)."""

    p0: NDArray
    integral: NDArray
    r: NDArray
    periods: int = 0
    beta: NDArray | None = None
    slow: NDArray | None = None


class MomentumObserver:
    """The residual advanced once per period (:meth:`update`), held while the readings are not
    trusted."""

    def __init__(self, settings: SafetySettings, dt: float) -> None:
        self.gain, self.dt = settings.observer_gain, dt
        self._smooth = dt / settings.residual_window_s
        self._arming = max(1, round(5.0 / (settings.observer_gain * dt)))  # 5 time constants
        self._zero = np.zeros(N_JOINTS)

    def reset(self) -> None:
        """Start again at the next period's momentum."""
        self.state: ObserverState | None = None

    def update(
        self,
        dq: NDArray,
        mass: NDArray,
        coriolis: NDArray,
        gravity: NDArray,
        trusted: bool,
        delivered: NDArray,
    ) -> tuple[NDArray, NDArray]:
        """The residual's fast and slow parts (each (7,), N m; zero until armed), advanced over
        the period just measured from M₀, C₀ and g₀ at the estimate and the torque the drives
        ``delivered``; held while the readings are not ``trusted``. Once settled on what the
        model leaves out at the start (friction, the wearer's arm), that becomes the slow
        part's start."""
        beta = gravity - coriolis.T @ dq
        p = mass @ dq
        obs = self.state
        if obs is None:
            self.state = obs = ObserverState(p, np.zeros(N_JOINTS), np.zeros(N_JOINTS))
        elif trusted:
            obs.integral = obs.integral + (delivered - obs.beta + obs.r) * self.dt
            obs.r = self.gain * (p - obs.p0 - obs.integral)
            obs.periods += 1
            if obs.periods == self._arming:  # settled on what the model leaves out: armed
                obs.slow = obs.r.copy()
            elif obs.periods > self._arming:
                obs.slow = obs.slow + (obs.r - obs.slow) * self._smooth
        else:  # held: re-anchored so the residual resumes where it stopped
            obs.integral = p - obs.p0 - obs.r / self.gain
        obs.beta = beta
        if obs.periods < self._arming:
            return self._zero, self._zero
        return obs.r - obs.slow, obs.slow
