"""The Jacobian baseline of §3.4.2: Newton–Raphson on the wrist position (3.39)–(3.41).

For each target in sequence, the first four joints iterate ``θ ← θ + α_w J⁺(θ)(w_d − w(θ))`` with
the pseudo-inverse ``J⁺ = Jᵀ(JJᵀ)⁻¹`` (3.40) of the 3×4 positional Jacobian (3.41), from the
previous target's solution (the first from [5, 5, 0, 90]°), until ``‖e_w‖ < 10⁻¹⁵`` m or 30
iterations (T3.3, α_w = 0.01). The last three joints then follow from the orientation (3.30), and
the swivel angle is read off the resulting posture (3.31)–(3.34). The iteration is compiled
(:func:`marsecli.swivel.compiled.newton`).
"""

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from marsecli.robot.arm import Arm
from marsecli.robot.compiled_kinematics import mdh_table, posture_swivel
from marsecli.robot.hik import orientation_joints, swivel_angle
from marsecli.robot.kinematics import elbow_position, wrist_position
from marsecli.swivel.compiled import newton

__all__ = ["JacobianIK"]


@dataclass
class JacobianIK:
    """Online Jacobian IK with the settings of T3.3; ``reset()`` restores the first guess."""

    arm: Arm
    gain: float = 0.01
    tolerance: float = 1e-15
    max_iterations: int = 30
    first_guess_deg: tuple[float, float, float, float] = (5.0, 5.0, 0.0, 90.0)

    def __post_init__(self) -> None:
        self._table = mdh_table(self.arm)
        self.reset()

    def reset(self) -> None:
        """Forget the previous solution."""
        self.q14 = np.radians(self.first_guess_deg)

    def solve(self, wrist: ArrayLike) -> NDArray[np.float64]:
        """θ₁…θ₄ for one wrist target ``(3,)`` m, warm-started from the previous solution."""
        target = np.asarray(wrist, float)
        self.q14 = newton(
            self._table, self.q14, target, self.gain, self.tolerance, self.max_iterations
        )
        return self.q14

    def swivel(self, h: ArrayLike) -> float:
        """The swivel angle of the posture reached for target ``h = [w, o]`` (6,); the method
        uses only the wrist position w."""
        q = self.solve(np.asarray(h, float)[:3])
        psi = posture_swivel(self._table, q)
        if math.isnan(psi):  # undefined: the batched form says where and why
            swivel_angle(
                self.arm.shoulder, elbow_position(self.arm, q), wrist_position(self.arm, q)
            )
        return psi

    def joints(self, wrist: ArrayLike, rotation: ArrayLike) -> NDArray[np.float64]:
        """All seven joints: the Newton–Raphson arm posture, then (3.30) for the wrist."""
        q14 = self.solve(wrist)
        return np.concatenate([q14, orientation_joints(self.arm, q14, rotation)])
