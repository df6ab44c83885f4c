"""Reflection across the body's sagittal plane (mirror therapy, §5.3): the healthy arm's pose
carried onto the other side.

In the robot's base frame (x forward, y to the right, z down) the sagittal plane is y = 0 about
the shoulder: a shoulder-relative position p maps to Sp, S = diag(1, −1, 1), and a frame R (its
columns the frame's axes) to SRS, which keeps it right-handed (det = +1) and maps each axis as
the positions. Both are involutions: mirroring twice is the identity.
"""

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["SAGITTAL", "mirror_frame", "mirror_point"]

SAGITTAL = np.diag([1.0, -1.0, 1.0])


def mirror_point(p: ArrayLike) -> NDArray[np.float64]:
    """Shoulder-relative positions (..., 3) reflected across the sagittal plane."""
    return np.asarray(p, float) @ SAGITTAL


def mirror_frame(rotation: ArrayLike) -> NDArray[np.float64]:
    """Frames (..., 3, 3) reflected across the sagittal plane: S R S."""
    return SAGITTAL @ np.asarray(rotation, float) @ SAGITTAL
