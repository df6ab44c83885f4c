"""The supervisor's momentum observer on the nominal model (De Luca's residual,
r = K_O(p − p₀ − ∫(τ + Cᵀq̇ − g + r)dt), p = M₀q̇): the torque the model does not explain,
split into a fast part (r less its slow average: a spasm, a lost or saturated drive) and a
slow part (a mismatch of the parameters); armed after five of its time constants."""

import numpy as np
from numpy.typing import NDArray

from marsecli.robot.arm import N_JOINTS
from marsecli.safety.kernels import FAST, SLOW, residual
from marsecli.safety.settings import SafetySettings

__all__ = ["MomentumObserver"]


class MomentumObserver:
    """The residual advanced once per period (:meth:`update`), held while the readings are not
    trusted. Its state, one workspace (:func:`~marsecli.safety.kernels.residual`'s rows): the
    first momentum p₀, the integral ∫(τ + Cᵀq̇ − g + r)dt, the residual r, the last
    β = g − Cᵀq̇, the residual's slow average and its fast part; and the trusted periods seen."""

    def __init__(self, settings: SafetySettings, dt: float) -> None:
        self.gain, self.dt = settings.observer_gain, dt
        self._smooth = dt / settings.residual_window_s
        self._arming = max(1, round(5.0 / (settings.observer_gain * dt)))  # 5 time constants
        self._zero = np.zeros(N_JOINTS)
        self._work = np.zeros((6, N_JOINTS))

    def reset(self) -> None:
        """Start again at the next period's momentum."""
        self._periods = -1
        self._work[:] = 0.0

    def update(
        self,
        dq: NDArray,
        mass: NDArray,
        coriolis: NDArray,
        gravity: NDArray,
        trusted: bool,
        delivered: NDArray,
    ) -> tuple[NDArray, NDArray]:
        """The residual's fast and slow parts (each (7,), N m; zero until armed; the next call
        overwrites them), advanced over the period just measured from M₀, C₀ and g₀ at the
        estimate and the torque the drives ``delivered``; held while the readings are not
        ``trusted``. Once settled on what the model leaves out at the start (friction, the
        wearer's arm), that becomes the slow part's start."""
        work = self._work
        self._periods = residual(
            work,
            mass @ dq,
            coriolis.T @ dq,
            gravity,
            delivered,
            trusted,
            self._periods,
            self.gain,
            self.dt,
            self._smooth,
            self._arming,
        )
        if self._periods < self._arming:
            return self._zero, self._zero
        return work[FAST], work[SLOW]
