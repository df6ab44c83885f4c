"""The learned prediction of the learning-based MPC (4.24), (4.34): the offsets D it adds to the
nominal prediction along the horizon.

The learned model is z̃ₖ₊₁ = A_d z̃ₖ + B_d vₖ + dₖ with dₖ the exact one-period effect of ω_μ(ζₖ)
(:func:`~marsecli.disturbance.data.one_step`); with the same inputs as the nominal model,
z̃ₖ = z̄ₖ + Dₖ, D₀ = 0, Dₖ₊₁ = A_d Dₖ + dₖ. ω_μ depends on the predicted state and input, which the
solve is choosing; as in real-time iterations, it is evaluated along the previous period's plan
shifted by one step (its learned states and inputs), which makes each period's problem a QP with
D as data. The model varies on a scale of tens of milliseconds (its data are smoothed over 41 ms,
:mod:`~marsecli.disturbance.data`), so within the 10 ms horizon it is evaluated at the first and
the last step and interpolated linearly in between (two queries instead of N). The variance
(4.33) is propagated the same way (independent periods, per coordinate), for the cautious
tightening of the state constraints.
"""

import numpy as np
from numba import njit
from numpy.typing import NDArray

from marsecli.disturbance.model import DisturbanceGP
from marsecli.robot.arm import N_JOINTS

__all__ = [
    "LearnedPrediction",
    "accumulate",
    "accumulate_variance",
    "learned_states",
]


@njit(cache=True)
def accumulate(omega, dt):
    """D₁…D_N (N, 7, 2) of a constant-per-period uncertainty ω (N, 14) on the double integrators:
    Dₖ₊₁ = A_d Dₖ + [Δt ω_q + ½Δt² ω_q̇, Δt ω_q̇]."""
    n, joints = omega.shape[0], omega.shape[1] // 2
    out = np.empty((n, joints, 2))
    for j in range(joints):
        d0 = d1 = 0.0
        for k in range(n):
            d0 = d0 + dt * d1 + dt * omega[k, j] + 0.5 * dt * dt * omega[k, joints + j]
            d1 = d1 + dt * omega[k, joints + j]
            out[k, j, 0], out[k, j, 1] = d0, d1
    return out


@njit(cache=True)
def accumulate_variance(var, dt):
    """The variance of D (N, 7, 2) for independent periods of variance ``var`` (N, 14), per
    coordinate (the covariance between a joint's position and velocity is left out)."""
    n, joints = var.shape[0], var.shape[1] // 2
    out = np.empty((n, joints, 2))
    for j in range(joints):
        v0 = v1 = 0.0
        for k in range(n):
            v0 = v0 + dt * dt * v1 + dt * dt * var[k, j] + 0.25 * dt**4 * var[k, joints + j]
            v1 = v1 + dt * dt * var[k, joints + j]
            out[k, j, 0], out[k, j, 1] = v0, v1
    return out


@njit(cache=True)
def learned_states(z0, v, dd, dt):
    """z̃₀…z̃_N (N + 1, 7, 2): the nominal double integrators from z₀ (7, 2) under the inputs
    v (7, N), plus the learned offsets D (N, 7, 2)."""
    joints, n = v.shape
    out = np.empty((n + 1, joints, 2))
    for j in range(joints):
        q, dq = z0[j, 0], z0[j, 1]
        out[0, j, 0], out[0, j, 1] = q, dq
        for k in range(n):
            q, dq = q + dt * dq + 0.5 * dt * dt * v[j, k], dq + dt * v[j, k]
            out[k + 1, j, 0], out[k + 1, j, 1] = q + dd[k, j, 0], dq + dd[k, j, 1]
    return out


class LearnedPrediction:
    """D₁…D_N (N, 7, 2) for each period from the previous plan; ``reset()`` between trials."""

    def __init__(self, model: DisturbanceGP, horizon: int, dt: float) -> None:
        self.model, self.n, self.dt = model, horizon, dt
        self._ramp = (np.arange(horizon) / max(horizon - 1, 1))[:, None]
        self.reset()

    def reset(self) -> None:
        """No previous plan: the first period evaluates ω_μ at the measured state, inputs 0."""
        self._states = None
        self._inputs = np.zeros((N_JOINTS, self.n))

    def offsets(self, z0: NDArray, variance: bool = False) -> tuple[NDArray, NDArray | None]:
        """(D (N, 7, 2), its standard deviation (N, 7, 2) if ``variance``) at measured z₀ (7, 2)."""
        last = z0 if self._states is None else self._states[self.n]
        v = self._inputs
        zeta = np.stack(
            [np.concatenate([z0[:, 0], z0[:, 1], v[:, 0]]), np.concatenate([*last.T, v[:, -1]])]
        )
        predicted = self.model.predict(zeta, return_var=variance)
        mean, var = predicted if variance else (predicted, None)
        self._dd = accumulate(mean[0] + self._ramp * (mean[1] - mean[0]), self.dt)
        if var is None:
            return self._dd, None
        return self._dd, np.sqrt(
            accumulate_variance(var[0] + self._ramp * (var[1] - var[0]), self.dt)
        )

    def advance(self, z0: NDArray, inputs: NDArray | None, v0: NDArray) -> None:
        """Keep this period's plan (inputs (7, N), or v₀ held when the solver has no plan) and
        its learned states for the next period."""
        v = np.repeat(v0[:, None], self.n, 1) if inputs is None else inputs
        self._states = learned_states(z0, v, self._dd, self.dt)
        self._inputs = np.concatenate([v[:, 1:], v[:, -1:]], 1)
