"""The discomfort-index baseline of §3.4.3 (3.42)–(3.46).

For a target h = [w, o] every swivel angle ψ gives a posture θ(ψ) by the HIK (3.17)–(3.30), and

    f(ψ) = E₁ᵀ(θ(ψ) − θ_m)² + E₂ m_e g h_e(ψ) + E₃(ψ_n − ψ)²,

with θ_m = [5, 5, 0, 90, 0, 0, 0]° and m_e = 5 kg (§3.6), h_e = −(d_s + d_e cos θ₂) the elbow
height (z₀ points down), g = 9.81 m/s². Joint angles are in radians.

Offline (:func:`marsecli.swivel.discomfort_tuning.tune_discomfort`) the ten weights (E₁ ∈ ℝ⁷, E₂,
E₃, ψ_n) are fitted to measured swivel angles: f is tabulated on a 2° grid of ψ for every training
target; the estimate is the soft minimum over the grid (temperature 2 % of the target's range of
f), which makes the RMS error differentiable; 100 random weight sets are ranked by RMS, the best 4
refined by 500 Adam steps on it (torch autograd, all four at once), the final set chosen on
validation RMS with the exact grid minimum. Because the minimiser does not change when every weight
is scaled by one factor, the tuned weights are scaled so that f'' at the minimum is 1/α_ψ on the
median training target: the online step α_ψ = 0.1 of T3.3 is then a Newton step there.

Online (:class:`DiscomfortIK`): (3.46) descends f from the previous solution (the first from 0),
``ψ ← ψ − α_ψ f'(ψ)`` — (3.46) is printed with +, which would climb f — with f' by central
differences, until the step is below 10⁻⁶ rad or after 30 iterations (T3.3); compiled
(:func:`marsecli.swivel.compiled.descend`).
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from marsecli.robot.arm import N_JOINTS, Arm
from marsecli.robot.compiled_kinematics import mdh_table
from marsecli.robot.hik import hik
from marsecli.robot.kinematics import euler_to_rotation
from marsecli.swivel.compiled import ELBOW_WEIGHT, THETA_M, descend

__all__ = ["GRID", "DiscomfortIK", "DiscomfortWeights", "discomfort", "discomfort_terms"]

GRID = np.radians(np.arange(-180.0, 180.0, 2.0))


@dataclass(frozen=True)
class DiscomfortWeights:
    """E₁ (7,), E₂, E₃ and ψ_n (rad) of (3.43)–(3.45)."""

    e1: tuple[float, ...]
    e2: float
    e3: float
    psi_n: float

    def as_vector(self) -> NDArray[np.float64]:
        return np.array([*self.e1, self.e2, self.e3, self.psi_n])

    @classmethod
    def from_vector(cls, v: ArrayLike) -> "DiscomfortWeights":
        v = np.asarray(v, float)
        e1, (e2, e3, psi_n) = v[:N_JOINTS], v[N_JOINTS : N_JOINTS + 3]
        return cls(tuple(float(x) for x in e1), float(e2), float(e3), float(psi_n))


def discomfort_terms(arm: Arm, h: NDArray, psi: NDArray) -> tuple[NDArray, NDArray]:
    """Joint-displacement squares ``(…, 7)`` and elbow potential ``m_e g h_e`` ``(…)`` for targets
    ``h`` ``(…, 6)`` at swivel angles ``psi`` ``(…)``; NaN where the posture is unreachable."""
    q = hik(arm, h[..., :3], euler_to_rotation(h[..., 3], h[..., 4], h[..., 5]), psi)
    height = -(arm.d_s + arm.d_e * np.cos(q[..., 1]))  # (3.44)
    return (q - THETA_M) ** 2, ELBOW_WEIGHT * height


def discomfort(arm: Arm, weights: DiscomfortWeights, h: ArrayLike, psi: ArrayLike) -> NDArray:
    """f_dis (3.42) at targets ``h`` ``(…, 6)`` and swivel angles ``psi`` ``(…)``."""
    h, psi = np.asarray(h, float), np.asarray(psi, float)
    joint, energy = discomfort_terms(arm, h, psi)
    return (
        joint @ np.asarray(weights.e1)
        + weights.e2 * energy
        + weights.e3 * (weights.psi_n - psi) ** 2
    )


@dataclass
class DiscomfortIK:
    """Online discomfort minimisation (3.46) with the settings of T3.3."""

    arm: Arm
    weights: DiscomfortWeights
    step: float = 0.1
    tolerance: float = 1e-6
    max_iterations: int = 30
    delta: float = 1e-6

    def __post_init__(self) -> None:
        self._table = mdh_table(self.arm)
        self._weights = self.weights.as_vector()
        self.reset()

    def reset(self) -> None:
        """Forget the previous solution (the first guess is ψ = 0)."""
        self.psi = 0.0

    def swivel(self, h: ArrayLike) -> float:
        """The swivel angle for one target ``(6,)``, warm-started from the previous one."""
        self.psi = descend(
            self._table,
            self._weights,
            np.asarray(h, float),
            float(self.psi),
            self.step,
            self.tolerance,
            self.max_iterations,
            self.delta,
        )
        return self.psi
