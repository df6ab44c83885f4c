"""Sliding-mode virtual controls on the feedback-linearised arm.

* :class:`SlidingMode` — conventional SMC (Fallaha et al. 2011): surface s = ė + λe, virtual
  control ν = q̈_d − λė − k sign(s) (2.49)–(2.53);
* the same with the exponential reaching law (SMC-ERL, Fallaha et al. 2011): the switching gain
  k/(δ + (1 − δ)e^{−α|s|^p}) of (3.67) replaces k;
* :class:`IntegralSlidingMode` — the ISM of (3.63)–(3.68) with Ξ = [0, I]: the surface integrates
  the nominal closed loop under the outer control, ς = Ξ[e(t) − e(0) − ∫(Az + Bν_outer − ż_d)],
  and ν_ISM = (ΞB)⁻¹[−K(ς) sign(ς)] with the reaching law (3.67).

Gains (T3.5, T4.3) are in rad/s² (they act on accelerations after linearisation).
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit
from numpy.typing import NDArray

from marsecli.errors import InputError

__all__ = ["ErlGains", "IntegralSlidingMode", "SlidingMode", "ism", "reaching_gain"]


@dataclass(frozen=True)
class ErlGains:
    """k (rad/s²), δ ∈ [0, 1], α > 0 and p > 0 of the exponential reaching law (3.67), per joint."""

    k: tuple[float, ...]
    delta: tuple[float, ...] = (0.1,) * 7
    alpha: tuple[float, ...] = (20.0,) * 7
    p: tuple[float, ...] = (1.0,) * 7

    def __post_init__(self) -> None:
        arrays = [np.asarray(x, float) for x in (self.k, self.delta, self.alpha, self.p)]
        if any(a.shape != (7,) for a in arrays):
            raise InputError("reaching-law gains need 7 values each")
        k, delta, alpha, p = arrays
        if (
            np.any(k <= 0)
            or np.any((delta < 0) | (delta > 1))
            or np.any(alpha <= 0)
            or np.any(p <= 0)
        ):
            raise InputError("reaching law (3.67) needs k > 0, 0 <= delta <= 1, alpha > 0, p > 0")

    @cached_property
    def table(self) -> NDArray:
        """k, δ, α and p as the rows of one array (4, 7)."""
        return np.array([self.k, self.delta, self.alpha, self.p], float)


def reaching_gain(gains: ErlGains, s: NDArray) -> NDArray:
    """K(s) of (3.67), per joint."""
    return _reaching(np.asarray(s, float), gains.table)


@njit(cache=True)
def _reaching(s, gains):
    k, delta, alpha, p = gains[0], gains[1], gains[2], gains[3]
    gain = np.empty(s.size)
    for i in range(s.size):
        gain[i] = k[i] / (delta[i] + (1 - delta[i]) * np.exp(-alpha[i] * abs(s[i]) ** p[i]))
    return gain


@njit(cache=True)
def ism(de, state, nu_outer, ddq_d, dt, gains):
    """ς and ν_ISM of :meth:`IntegralSlidingMode.nu` from the surface's ``state`` (2, n): ė(0)
    and the integral, which advances in place; ``gains`` is :attr:`ErlGains.table`."""
    sigma = de - state[0] - state[1]
    nu = -_reaching(sigma, gains) * np.sign(sigma)  # (ΞB)⁻¹ = I
    for i in range(de.size):
        state[1, i] += dt * (nu_outer[i] - ddq_d[i])
    return nu, sigma


@dataclass
class SlidingMode:
    """Conventional SMC (``erl=None``) or SMC-ERL; ``nu(e, de, ddq_d)`` is the virtual control."""

    lam: NDArray
    k: NDArray
    erl: ErlGains | None = None

    def nu(self, e: NDArray, de: NDArray, ddq_d: NDArray) -> tuple[NDArray, NDArray]:
        s = de + self.lam * e
        gain = self.k if self.erl is None else reaching_gain(self.erl, s)
        return ddq_d - self.lam * de - gain * np.sign(s), s


class IntegralSlidingMode:
    """The ISM of (3.63)–(3.68) with Ξ = [0, I]; call ``reset(de0)``, then ``nu(de, nu_outer,
    ddq_d)`` with ``de`` the velocity error ė (Ξ picks it from e = [e, ė]). Its memory is
    ``state`` (2, 7): ė(0) and the integral of the nominal closed loop."""

    def __init__(self, gains: ErlGains, dt: float) -> None:
        self.gains, self.dt = gains, dt
        self.state = np.zeros((2, 7))

    def reset(self, de0: NDArray) -> None:
        """Start with ς(0) = 0: the surface measures departure from the nominal closed loop."""
        self.state[0] = de0
        self.state[1] = 0.0

    def nu(self, de: NDArray, nu_outer: NDArray, ddq_d: NDArray) -> tuple[NDArray, NDArray]:
        """ν_ISM and ς at this step; the integral advances with this step's outer control.

        With Ξ = [0, I], Ξ(Az + Bν − ż_d) = ν − q̈_d, so ς = ė − ė(0) − ∫(ν_outer − q̈_d).
        """
        return ism(de, self.state, nu_outer, ddq_d, self.dt, self.gains.table)
