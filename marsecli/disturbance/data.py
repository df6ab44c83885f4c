"""Disturbance data of a trial (4.25)–(4.26): the measured model uncertainty against its regressor.

For each control period k the regressor is ζₖ = [zₖ, v_mpc,ₖ] (4.26), with zₖ = [qₖ, q̇ₖ] the
measured state the controller saw and v_mpc,ₖ the MPC's virtual control, and the target is the
measured uncertainty (4.25) ξₖ = żₖ − (A zₖ + B v_mpc,ₖ), i.e. [q̇ − q̇ₖ, q̈ − v_mpc,ₖ] per joint.

Differentiation. ż comes from the encoder's positions by a Savitzky–Golay filter (a cubic fitted
over ``window`` samples, 21 ms by default: SciPy's ``savgol_filter``, first and second
derivative), which keeps the 18-bit quantisation from reaching q̈ (noise about 0.1 rad/s²). The
acceleration that follows v_mpc,ₖ reaches the measurements ``lead`` periods later (the sensor
delay plus the period over which the command acts), so q̈ is read at k + lead. Finally ξ itself
is smoothed over ``smooth`` samples (41 ms; a quadratic Savitzky–Golay fit, zero phase): the
integral sliding mode chatters at hundreds of hertz, which no 10 ms prediction can use, and what
remains is the disturbance the ISM leaves. Samples within half a window of either end are dropped
(the filters' edge fits).
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS

__all__ = ["WINDOW", "DisturbanceData", "disturbance_data", "one_step"]

#: Savitzky–Golay windows (samples) of the derivatives and of ξ, and the derivatives' order.
WINDOW, SMOOTH, ORDER = 21, 41, 3


@dataclass(frozen=True)
class DisturbanceData:
    """Regressors ζ (T, 21) and targets ξ (T, 14) = [position part (7), velocity part (7)]."""

    zeta: NDArray
    xi: NDArray

    def __post_init__(self) -> None:
        n = len(self.zeta)
        if self.zeta.shape[1:] != (3 * N_JOINTS,) or self.xi.shape != (n, 2 * N_JOINTS):
            raise InputError("disturbance data need ζ (T, 21) and ξ (T, 14)")

    @classmethod
    def concatenate(cls, parts: list["DisturbanceData"]) -> "DisturbanceData":
        return cls(np.concatenate([p.zeta for p in parts]), np.concatenate([p.xi for p in parts]))


def disturbance_data(
    q: NDArray,
    dq: NDArray,
    v_mpc: NDArray,
    dt: float,
    lead: int,
    window: int = WINDOW,
    smooth: int = SMOOTH,
) -> DisturbanceData:
    """ζ and ξ (module docstring) from measured q, q̇ and the logged v_mpc, each (T, 7)."""
    from scipy.signal import savgol_filter  # here: a second of start-up

    if not (q.shape == dq.shape == v_mpc.shape and q.shape[1:] == (N_JOINTS,)):
        raise InputError("disturbance data need q, dq and v_mpc of the same shape (T, 7)")
    if window % 2 == 0 or window <= ORDER or smooth % 2 == 0 or smooth <= 2:
        raise InputError(f"the filter windows must be odd and above {ORDER}")
    if len(q) < window + lead + 2 * smooth:
        raise InputError(f"a trial of {len(q)} steps is too short to differentiate")
    velocity = savgol_filter(q, window, ORDER, deriv=1, delta=dt, axis=0)
    acceleration = savgol_filter(q, window, ORDER, deriv=2, delta=dt, axis=0)
    k = np.arange(window // 2, len(q) - window // 2 - lead)
    xi = np.concatenate([velocity[k] - dq[k], acceleration[k + lead] - v_mpc[k]], 1)
    edge = slice(smooth // 2, len(k) - smooth // 2)
    xi, k = savgol_filter(xi, smooth, 2, axis=0)[edge], k[edge]
    return DisturbanceData(np.concatenate([q[k], dq[k], v_mpc[k]], 1), xi)


def one_step(xi: NDArray, dt: float) -> NDArray:
    """The state change (T, 7, 2) over one period Δt that a constant uncertainty ξ (T, 14) adds to
    the double integrators, ∫₀^Δt e^{Aτ} dτ ξ = [Δt ξ_q + ½Δt² ξ_q̇, Δt ξ_q̇] per joint."""
    position, velocity = xi[:, :N_JOINTS], xi[:, N_JOINTS:]
    return np.stack([dt * position + 0.5 * dt * dt * velocity, dt * velocity], -1)
