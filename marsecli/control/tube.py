"""The tube set of the robust MPC from a trial's measured model mismatch (2.75), Aswani et al. 2013.

The one-step mismatch ψ̄ₖ = zₖ − z̄ₖ compares the measured state with the nominal prediction
(3.77) from the previous measured state under the virtual control actually applied,
``z̄ₖ = A_d zₖ₋₁ + B_d νₖ₋₁``. Per joint the points (ē_ψ, ė_ψ) are enclosed by

* their 2-D convex hull (SciPy/Qhull): vertices and inequalities ``n·x + c ≤ 0`` (Fig. 2.17);
* or the minimum-volume enclosing ellipse {x : ‖A x + b‖ ≤ 1} (Fig. 2.18), by CVXPY + Clarabel
  on the hull's vertices (enclosing the vertices encloses the hull).

Tightening (3.76) with the hull Ω: for a box Z = [lo, hi], Z ⊖ Ω = [lo − min_Ω x, hi − max_Ω x]
coordinate-wise, and for the input box U and v = K e, U ⊖ KΩ = [ν_lo − min_Ω K x, ν_hi − max_Ω K x];
each extreme is attained at a vertex.
"""

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from marsecli.control.base import joint_step
from marsecli.errors import InputError

__all__ = ["JointTube", "enclosing_ellipse", "joint_tubes", "mismatch", "tightened"]


def mismatch(q: NDArray, dq: NDArray, nu: NDArray, dt: float) -> NDArray:
    """One-step mismatch ψ̄ (T−1, 7, 2) of measured states against the nominal prediction."""
    z = np.stack([q, dq], -1)
    ad, bd = joint_step(dt)
    return z[1:] - (z[:-1] @ ad.T + nu[:-1, :, None] * bd)


@dataclass(frozen=True)
class JointTube:
    """One joint's tube: hull vertices (V, 2), inequalities (F, 3) as n·x + c ≤ 0, ellipse A, b."""

    vertices: NDArray
    equations: NDArray
    ellipse_a: NDArray
    ellipse_b: NDArray


def enclosing_ellipse(points: NDArray) -> tuple[NDArray, NDArray]:
    """Minimum-volume ellipse {x : ‖A x + b‖ ≤ 1} around 2-D ``points`` (CVXPY + Clarabel)."""
    import cvxpy as cp

    # Solve in coordinates scaled to unit spread (position and velocity mismatches differ by
    # orders of magnitude), then map back: x = D y with D = diag(scale).
    centre = points.mean(0)
    scale = np.maximum(np.ptp(points, 0), 1e-15)
    scaled = (points - centre) / scale
    a = cp.Variable((2, 2), PSD=True)
    b = cp.Variable(2)
    constraints = [cp.norm(a @ p + b) <= 1 for p in scaled]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cp.Problem(cp.Maximize(cp.log_det(a)), constraints).solve(solver=cp.CLARABEL)
    if a.value is None:
        raise InputError("the enclosing ellipse could not be computed")
    a_x = np.asarray(a.value) / scale[None, :]
    return a_x, np.asarray(b.value) - a_x @ centre


def joint_tubes(psi: NDArray) -> list[JointTube]:
    """Hull and ellipse per joint for mismatch samples ψ̄ (T, 7, 2)."""
    if len(psi) < 3 or not np.all(np.isfinite(psi)):
        raise InputError("a tube needs at least 3 finite mismatch samples")
    tubes = []
    for j in range(psi.shape[1]):
        points = psi[:, j]
        try:
            hull = ConvexHull(points)
        except QhullError:
            raise InputError(
                f"joint {j + 1}: the mismatch samples are degenerate (collinear)"
            ) from None
        vertices = points[hull.vertices]
        a, b = enclosing_ellipse(vertices)
        tubes.append(JointTube(vertices, hull.equations, a, b))
    return tubes


def tightened(
    tubes: list[JointTube], k: NDArray, z_lo: NDArray, z_hi: NDArray, v_lo: NDArray, v_hi: NDArray
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Z ⊖ Ω_tube and U ⊖ K Ω_tube per joint (module docstring)."""
    z_lo, z_hi = np.array(z_lo, float), np.array(z_hi, float)
    v_lo, v_hi = np.array(v_lo, float), np.array(v_hi, float)
    for j, tube in enumerate(tubes):
        z_lo[j] -= tube.vertices.min(0)
        z_hi[j] -= tube.vertices.max(0)
        kv = tube.vertices @ k[j]
        v_lo[j] -= kv.min()
        v_hi[j] -= kv.max()
    if np.any(z_lo >= z_hi):
        j = int(np.flatnonzero(np.any(z_lo >= z_hi, 1))[0])
        raise InputError(
            f"the tube is larger than the constraint sets: nothing is left of joint {j + 1}'s "
            "state box after tightening"
        )
    if np.any(v_lo >= v_hi):
        j = int(np.flatnonzero(v_lo >= v_hi)[0])
        raise InputError(
            f"the tube is larger than the constraint sets: K Ω_tube of joint {j + 1} spans "
            f"{np.ptp(tubes[j].vertices @ k[j]):.3g} rad/s^2, more than its input box; the "
            "trial's model mismatch is too large for a tube MPC with these gains"
        )
    return z_lo, z_hi, v_lo, v_hi
