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
from numpy.typing import NDArray

from marsecli.errors import InputError

__all__ = ["ErlGains", "IntegralSlidingMode", "SlidingMode", "reaching_gain"]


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
    def arrays(self) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """k, δ, α and p as arrays."""
        return tuple(np.asarray(x, float) for x in (self.k, self.delta, self.alpha, self.p))


def reaching_gain(gains: ErlGains, s: NDArray) -> NDArray:
    """K(s) of (3.67), per joint."""
    k, delta, alpha, p = gains.arrays
    return k / (delta + (1 - delta) * np.exp(-alpha * np.abs(s) ** p))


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
    """The ISM of (3.63)–(3.68) with Ξ = [0, I]; call ``reset(e0)``, then ``nu(e, nu_outer)``."""

    def __init__(self, gains: ErlGains, dt: float) -> None:
        self.gains, self.dt = gains, dt

    def reset(self, e0: NDArray) -> None:
        """Start with ς(0) = 0: the surface measures departure from the nominal closed loop."""
        self.de0 = np.asarray(e0, float)[7:].copy()
        self.integral = np.zeros(7)

    def nu(self, e: NDArray, nu_outer: NDArray, ddq_d: NDArray) -> tuple[NDArray, NDArray]:
        """ν_ISM and ς at this step; the integral advances with this step's outer control.

        With Ξ = [0, I], Ξ(Az + Bν − ż_d) = ν − q̈_d, so ς = ė − ė(0) − ∫(ν_outer − q̈_d).
        """
        sigma = e[7:] - self.de0 - self.integral
        nu_ism = -reaching_gain(self.gains, sigma) * np.sign(sigma)  # (ΞB)⁻¹ = I
        self.integral = self.integral + self.dt * (nu_outer - ddq_d)
        return nu_ism, sigma
