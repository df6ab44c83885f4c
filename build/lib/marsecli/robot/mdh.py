"""Homogeneous transforms of the modified Denavit–Hartenberg convention, batched.

Pure functions of arrays: (3.1)–(3.2), i.e. (2.13)–(2.14).
"""

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["mdh_transform", "rot_x", "rot_y", "rot_z"]


def mdh_transform(alpha: float, a: float, theta: ArrayLike, d: float) -> NDArray[np.float64]:
    """Transform ``{i-1}T_i = R_x(α) D(a,0,0) R_z(θ) D(0,0,d)`` of (3.1), expanded as (2.14).

    Parameters
    ----------
    alpha, a, d
        Link twist α_{i-1} (rad), link length a_{i-1} (m) and offset d_i (m).
    theta
        Joint angle θ_i (rad), any shape ``S``.

    Returns
    -------
    ndarray, shape ``S + (4, 4)``
    """
    theta = np.asarray(theta, dtype=float)
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    out = np.zeros(theta.shape + (4, 4))
    out[..., 0, 0] = ct
    out[..., 0, 1] = -st
    out[..., 0, 3] = a
    out[..., 1, 0] = ca * st
    out[..., 1, 1] = ca * ct
    out[..., 1, 2] = -sa
    out[..., 1, 3] = -d * sa
    out[..., 2, 0] = sa * st
    out[..., 2, 1] = sa * ct
    out[..., 2, 2] = ca
    out[..., 2, 3] = d * ca
    out[..., 3, 3] = 1.0
    return out


def rot_x(angle: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices about x, shape ``S + (3, 3)`` (3.2)."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack(
        [np.stack([one, zero, zero], -1), np.stack([zero, c, -s], -1), np.stack([zero, s, c], -1)],
        -2,
    )


def rot_y(angle: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices about y, shape ``S + (3, 3)`` (3.25)."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack(
        [np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)],
        -2,
    )


def rot_z(angle: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices about z, shape ``S + (3, 3)`` (3.2)."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack(
        [np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)],
        -2,
    )
