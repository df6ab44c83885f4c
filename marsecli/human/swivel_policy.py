"""The swivel angle a person chooses: a smooth, subject-dependent function plus motor noise.

People do not pick the elbow's swivel at random: it follows regularities of the task (Kim et al.
2012; Zanchettin et al. 2013). The synthetic subjects therefore choose

    ψ*(w, κ) = ψ₀ + a₁ŵ_y + a₂ŵ_z + a₃ŵ_x + a₄ŵ_yŵ_z + a₅ sin γ_κ + a₆ β_κ

with ŵ = (w − s)/(d_e + d_w) the wrist position relative to the shoulder in arm lengths (base-frame
axes: x forward, y right, z down), and γ_κ, β_κ the azimuth and elevation of the hand direction
κ. Lifting the wrist (ŵ_z < 0) or the hand raises the elbow (more negative ψ, elbow out), as
people do; the product term makes the map non-linear. Each subject's coefficients are the
population values below times a factor drawn once per subject (log-normal, 25 %), and ψ₀ varies by
±10°. The motion adds motor noise: an Ornstein–Uhlenbeck process (time constant 0.3 s, 3°).

A linear-in-features model cannot fit ψ* exactly (the product and sine terms), nor can a
discomfort index with fixed weights fit every subject; a Gaussian process can learn it.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["POPULATION", "SwivelPolicy", "ou_noise"]

#: Population coefficients (ψ₀, a₁ … a₆), deg.
POPULATION = (-35.0, 15.0, 40.0, -10.0, 20.0, -15.0, 10.0)


@dataclass(frozen=True)
class SwivelPolicy:
    """A subject's swivel choice ψ*(w, κ) (module docstring). ``coeffs`` = (ψ₀, a₁…a₆), deg."""

    coeffs: tuple[float, ...]
    reach: float

    @classmethod
    def for_subject(cls, rng: np.random.Generator, reach: float) -> "SwivelPolicy":
        """Draw a subject's coefficients around :data:`POPULATION`."""
        psi0 = POPULATION[0] + rng.uniform(-10.0, 10.0)
        scale = np.exp(rng.normal(0.0, 0.25, len(POPULATION) - 1))
        return cls(
            (psi0, *(float(a * f) for a, f in zip(POPULATION[1:], scale, strict=True))), reach
        )

    def __call__(self, relative_wrist: ArrayLike, hand_direction: ArrayLike) -> NDArray[np.float64]:
        """ψ* in rad for wrist positions relative to the shoulder ``(..., 3)`` m and unit hand
        directions ``(..., 3)``."""
        w = np.asarray(relative_wrist, float) / self.reach
        k = np.asarray(hand_direction, float)
        gamma = np.arctan2(k[..., 1], k[..., 0])
        beta = np.arctan2(-k[..., 2], np.hypot(k[..., 0], k[..., 1]))
        psi0, a1, a2, a3, a4, a5, a6 = self.coeffs
        deg = (
            psi0
            + a1 * w[..., 1]
            + a2 * w[..., 2]
            + a3 * w[..., 0]
            + a4 * w[..., 1] * w[..., 2]
            + a5 * np.sin(gamma)
            + a6 * beta
        )
        return np.radians(deg)


def ou_noise(
    rng: np.random.Generator, n: int, dt: float, tau: float = 0.3, sigma: float = np.radians(3.0)
) -> NDArray[np.float64]:
    """Stationary Ornstein–Uhlenbeck samples (time constant ``tau`` s, std ``sigma``), exact
    discretisation at step ``dt`` s."""
    from scipy.signal import lfilter  # here: a second of start-up

    phi = np.exp(-dt / tau)
    shocks = rng.normal(0.0, sigma * np.sqrt(1 - phi**2), n)
    shocks[0] = rng.normal(0.0, sigma)
    return lfilter([1.0], [1.0, -phi], shocks)
