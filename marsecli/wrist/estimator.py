"""From classified EMG windows to the wrist's orientation: the admittance filter (5.19) and the
wrist frame (5.20).

Each class drives one rotation of the hand relative to the forearm with a unit effort τ:
pronation +τ_α and supination −τ_α, radial deviation +τ_β and ulnar −τ_β, flexion +τ_γ and
extension −τ_γ (the signs of q₅, q₆, q₇ in the synthetic recordings); rest drives none. (5.19),
δ̇ = A₁⁻¹τ − A₁⁻²A₂δ with diagonal A₁, A₂, is integrated exactly over each window increment with
τ held. With §5.5.1's A₁ = 5·I, A₂ = 0.1·I a held movement turns the wrist at 0.2 rad/s, and the
angles relax back with a time constant of A₁²/A₂ = 250 s.
"""

import numpy as np
from numpy.typing import NDArray

from marsecli.robot.mdh import rot_x, rot_y, rot_z
from marsecli.wrist.emg import MOVEMENTS

__all__ = ["A1", "A2", "EFFORT", "Admittance", "admittance", "wrist_orientation"]

A1 = (5.0, 5.0, 5.0)
A2 = (0.1, 0.1, 0.1)

#: τ = (τ_α, τ_β, τ_γ) of each class, in :data:`~marsecli.wrist.emg.MOVEMENTS` order.
EFFORT = np.array(
    [
        {
            "rest": (0, 0, 0),
            "pronation": (1, 0, 0),
            "supination": (-1, 0, 0),
            "radial_deviation": (0, 1, 0),
            "ulnar_deviation": (0, -1, 0),
            "wrist_flexion": (0, 0, 1),
            "wrist_extension": (0, 0, -1),
        }[name]
        for name in MOVEMENTS
    ],
    float,
)


class Admittance:
    """(5.19) per window: ``update(class)`` holds that class's effort τ over one window
    increment of ``step`` seconds and returns δ (3,), rad."""

    def __init__(self, step: float, a1=A1, a2=A2, delta0=None) -> None:
        a1, a2 = np.asarray(a1, float), np.asarray(a2, float)
        rate = a2 / a1**2
        self._decay = np.exp(-rate * step)
        safe = np.where(rate > 0, rate, 1.0)
        self._gain = np.where(rate > 0, (1 - self._decay) / safe, step) / a1
        self.delta = np.zeros(3) if delta0 is None else np.asarray(delta0, float).copy()

    def update(self, movement: int) -> NDArray:
        self.delta = self._decay * self.delta + self._gain * EFFORT[movement]
        return self.delta


def admittance(classes: NDArray, step: float, a1=A1, a2=A2, delta0=None) -> NDArray:
    """δ after each of a sequence of classified windows (n, 3), rad (:class:`Admittance`)."""
    law = Admittance(step, a1, a2, delta0)
    return np.array([law.update(int(c)) for c in classes]).reshape(-1, 3)


def wrist_orientation(r_f: NDArray, delta: NDArray) -> NDArray:
    """O of (5.20): the forearm's frame R_f (…, 3, 3; x along the forearm, as
    :func:`~marsecli.human.motion.segment_frames`) turned by the wrist angles δ. The rotations
    follow the ETS-MARSE's wrist joints, pronation δ_α about x, then deviation δ_β about z,
    then flexion δ_γ about y, so that δ_α, δ_β, δ_γ are q₅, q₆, q₇ exactly; (5.20) writes
    R_z(δ_γ)R_y(δ_β)R_x(δ_α) in a forearm frame whose axes are labelled differently."""
    delta = np.asarray(delta, float)
    return (
        np.asarray(r_f, float) @ rot_x(delta[..., 0]) @ rot_z(delta[..., 1]) @ rot_y(delta[..., 2])
    )
