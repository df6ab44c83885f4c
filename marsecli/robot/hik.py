"""Human-like inverse kinematics by the swivel angle, batched (3.10)–(3.35).

The redundancy of the 7-DoF arm is one angle: the swivel ψ of the elbow about the
shoulder–wrist axis. Conventions are those of chapter 3 (3.10)–(3.17): the axis η points from the
shoulder to the wrist, ψ = 0 puts the elbow at its lowest point (ẑ = +z₀ points down), and a
natural right elbow, out to the side (+y₀), has ψ < 0. The chapter-2 convention (2.23)–(2.29),
whose axis points from the wrist to the shoulder, is its mirror: ψ₂ = −ψ (tested).

Branches. Of the ± choices the closed form offers we take, for every target:

* (3.20) the ``+`` root, θ₂ ∈ [0, π] — the ``−`` root puts θ₂ < 0, outside T4.1's [0°, 140°];
* (3.23) ``θ₄ = π − acos(…)`` ∈ [0, π] — the ``+`` sign gives θ₄ > π, a backward elbow;
* (3.30) ``c₆ = +√(o₁₃² + o₃₃²)``, θ₆ ∈ [−π/2, π/2] (Remark 1 of chapter 5); T4.1 allows
  θ₆ ∈ [−30°, 20°].

Singular and unreachable targets raise :class:`~marsecli.errors.UnreachableError` with the index
of the first offending sample: the wrist beyond the arm's reach or inside its inner limit, and the
wrist on the vertical axis through the shoulder, where the reference direction ẑ of (3.12) is
parallel to η and ψ is undefined.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from marsecli.errors import InputError, JointLimitError, UnreachableError
from marsecli.robot.arm import N_JOINTS, Arm, JointLimits
from marsecli.robot.kinematics import link_transforms

__all__ = [
    "SwivelCircle",
    "check_joint_limits",
    "elbow_on_circle",
    "hik",
    "kinect_orientation",
    "limit_excess",
    "orientation_joints",
    "position_joints",
    "swivel_angle",
    "swivel_circle",
]

#: ẑ of (3.13): the elbow is lowest (z₀ points down) at ψ = 0.
Z_HAT = np.array([0.0, 0.0, 1.0])
#: Below this norm of ẑ's projection on the elbow plane the swivel angle is undefined.
SINGULAR_TOL = 1e-9


@dataclass(frozen=True)
class SwivelCircle:
    """The circle the elbow may occupy for a given wrist position (3.10)–(3.16).

    Attributes
    ----------
    eta, u, v
        Unit axis (shoulder → wrist) and the in-plane basis, shape ``(..., 3)``.
    center
        Centre d of the circle, shape ``(..., 3)``, m.
    radius
        r = d_e sin α, shape ``(...)``, m.
    """

    eta: NDArray[np.float64]
    u: NDArray[np.float64]
    v: NDArray[np.float64]
    center: NDArray[np.float64]
    radius: NDArray[np.float64]


def _first(mask: NDArray[np.bool_]) -> int:
    return int(np.flatnonzero(mask.reshape(-1))[0])


def _axis_frame(
    shoulder: NDArray[np.float64], wrist: NDArray[np.float64], strict: bool = True
) -> tuple[NDArray[np.float64], ...]:
    """η, û, v̂ of (3.10)–(3.13), the shoulder–wrist distance and the singular mask.

    With ``strict`` a singular axis raises; otherwise û is set to x₀ there and flagged.
    """
    span = wrist - shoulder
    dist = np.linalg.norm(span, axis=-1)
    on_shoulder = dist < SINGULAR_TOL
    if strict and np.any(on_shoulder):
        raise UnreachableError(
            "the wrist is on the shoulder; move the target away from it",
            index=_first(on_shoulder),
        )
    eta = span / np.where(on_shoulder, 1.0, dist)[..., None]
    proj = Z_HAT - (eta @ Z_HAT)[..., None] * eta
    proj_norm = np.linalg.norm(proj, axis=-1)
    singular = on_shoulder | (proj_norm < SINGULAR_TOL)
    if strict and np.any(singular):
        raise UnreachableError(
            "the wrist is on the vertical axis through the shoulder, where the swivel angle is "
            "undefined (elbow singular); move the target off that axis",
            index=_first(singular),
        )
    proj = np.where(singular[..., None], [1.0, 0.0, 0.0], proj)
    u = proj / np.linalg.norm(proj, axis=-1)[..., None]
    v = np.cross(eta, u)
    return eta, u, v, dist, singular


def swivel_circle(arm: Arm, wrist: ArrayLike) -> SwivelCircle:
    """Elbow circle for wrist positions ``wrist``, shape ``(..., 3)`` m (3.10)–(3.16)."""
    wrist = np.asarray(wrist, dtype=float)
    eta, u, v, dist, _ = _axis_frame(arm.shoulder, wrist)
    de, dw = arm.d_e, arm.d_w
    reach, inner = de + dw, abs(de - dw)
    far = dist > reach * (1 + 1e-12)
    if np.any(far):
        i = _first(far)
        raise UnreachableError(
            f"the wrist target is {dist.reshape(-1)[i]:.4f} m from the shoulder but the arm "
            f"reaches {reach:.4f} m; bring the target closer",
            index=i,
        )
    near = dist < inner * (1 - 1e-12)
    if np.any(near):
        i = _first(near)
        raise UnreachableError(
            f"the wrist target is {dist.reshape(-1)[i]:.4f} m from the shoulder, closer than "
            f"the folded arm allows ({inner:.4f} m); move it further away",
            index=i,
        )
    cos_alpha = np.clip((dw**2 - de**2 - dist**2) / (-2 * de * dist), -1.0, 1.0)  # (3.15)
    center = cos_alpha[..., None] * de * eta + arm.shoulder  # (3.14)
    radius = np.sqrt(1.0 - cos_alpha**2) * de  # (3.16)
    return SwivelCircle(eta=eta, u=u, v=v, center=center, radius=radius)


def elbow_on_circle(circle: SwivelCircle, psi: ArrayLike) -> NDArray[np.float64]:
    """Elbow position e(ψ) = d + r(cos ψ û + sin ψ v̂) of (3.17), shape ``(..., 3)``, m."""
    psi = np.asarray(psi, dtype=float)[..., None]
    return circle.center + circle.radius[..., None] * (
        np.cos(psi) * circle.u + np.sin(psi) * circle.v
    )


def swivel_angle(
    shoulder: ArrayLike, elbow: ArrayLike, wrist: ArrayLike, undefined: float | None = None
) -> NDArray[np.float64]:
    """Swivel angle of a measured arm (3.31)–(3.34), shape ``(...)``, rad.

    Where the swivel angle is undefined (wrist on the vertical through the shoulder) this raises
    :class:`UnreachableError`, or returns ``undefined`` there when that is given.

    (3.33)–(3.34) reduce to ``ψ = atan2(û′·v̂, û′·û)`` with û′ the direction from the circle's
    centre to the elbow; since the centre lies on η only the elbow's component normal to η
    matters, so the result does not depend on the segment lengths (measured arms differ from the
    robot's).
    """
    shoulder, elbow = np.asarray(shoulder, float), np.asarray(elbow, float)
    eta, u, v, _, singular = _axis_frame(shoulder, np.asarray(wrist, float), undefined is None)
    rel = elbow - shoulder
    normal = rel - np.sum(rel * eta, -1)[..., None] * eta
    psi = np.arctan2(np.sum(normal * v, -1), np.sum(normal * u, -1))
    return psi if undefined is None else np.where(singular, undefined, psi)


def kinect_orientation(wrist: ArrayLike, hand: ArrayLike) -> NDArray[np.float64]:
    """Wrist-orientation angles ``(α, β, γ)`` from wrist and hand points as published (3.35), rad.

    With κ = (m − w)/‖m − w‖: γ = atan2(κ_y, κ_x), β = atan2(κ_z, κ_x), α = π. This is the input
    feature o of the swivel models (3.36)–(3.37); only the hand direction is measured.
    """
    kappa = np.asarray(hand, float) - np.asarray(wrist, float)
    norm = np.linalg.norm(kappa, axis=-1)
    if np.any(norm < SINGULAR_TOL):
        raise InputError(
            "hand and wrist coincide; the wrist orientation is undefined",
            index=_first(norm < SINGULAR_TOL),
        )
    kappa = kappa / norm[..., None]
    gamma = np.arctan2(kappa[..., 1], kappa[..., 0])
    beta = np.arctan2(kappa[..., 2], kappa[..., 0])
    return np.stack([np.full_like(gamma, np.pi), beta, gamma], -1)


def position_joints(arm: Arm, elbow: ArrayLike, wrist: ArrayLike) -> NDArray[np.float64]:
    """θ₁…θ₄ from elbow and wrist positions (3.19)–(3.23), shape ``(..., 4)``, rad."""
    e, w = np.asarray(elbow, float), np.asarray(wrist, float)
    ex, ey, ez = e[..., 0], e[..., 1], e[..., 2]
    th1 = np.arctan2(ey, ex)  # (3.19)
    th2 = np.arctan2(np.hypot(ex, ey), ez - arm.d_s)  # (3.20), + root
    c1, s1, c2, s2 = np.cos(th1), np.sin(th1), np.cos(th2), np.sin(th2)
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    s3 = -wx * s1 + wy * c1  # (3.22)
    c3 = wx * c1 * c2 + wy * s1 * c2 - wz * s2 + arm.d_s * s2
    th3 = np.arctan2(s3, c3)
    dist2 = np.sum((w - arm.shoulder) ** 2, -1)
    cos_in = np.clip((arm.d_w**2 + arm.d_e**2 - dist2) / (2 * arm.d_e * arm.d_w), -1.0, 1.0)
    th4 = np.pi - np.arccos(cos_in)  # (3.23), − sign
    return np.stack([th1, th2, th3, th4], -1)


def orientation_joints(arm: Arm, q14: ArrayLike, rotation: ArrayLike) -> NDArray[np.float64]:
    """θ₅…θ₇ that give the wrist frame ``rotation`` (3.24)–(3.30), shape ``(..., 3)``, rad.

    Parameters
    ----------
    q14
        θ₁…θ₄, shape ``(..., 4)``.
    rotation
        Desired orientation O_d of frame 7 in the base frame, shape ``(..., 3, 3)``.
    """
    q14 = np.asarray(q14, float)
    q = np.zeros(q14.shape[:-1] + (N_JOINTS,))
    q[..., :4] = q14
    r04 = link_transforms(arm, q)[..., 3, :3, :3]
    o = np.swapaxes(r04, -1, -2) @ np.asarray(rotation, float)  # rotation part of (3.28)
    c6 = np.hypot(o[..., 0, 2], o[..., 2, 2])
    th5 = np.arctan2(o[..., 2, 2], o[..., 0, 2])  # (3.30)
    th6 = np.arctan2(o[..., 1, 2], c6)
    th7 = np.arctan2(o[..., 1, 1], -o[..., 1, 0])
    return np.stack([th5, th6, th7], -1)


def limit_excess(q: ArrayLike, limits: JointLimits) -> NDArray[np.float64]:
    """How far each joint is beyond ``limits`` (0 inside), shape ``(..., 7)``, rad."""
    q = np.asarray(q, float)
    return np.maximum(np.asarray(limits.lower) - q, 0.0) + np.maximum(
        q - np.asarray(limits.upper), 0.0
    )


def check_joint_limits(q: ArrayLike, limits: JointLimits, tol: float = 1e-9) -> None:
    """Raise :class:`JointLimitError` naming the first sample and joint beyond ``limits``."""
    q = np.asarray(q, float)
    excess = limit_excess(q, limits).reshape(-1, N_JOINTS)
    bad = excess > tol
    if np.any(bad):
        row = int(np.flatnonzero(bad.any(-1))[0])
        joint = int(np.flatnonzero(bad[row])[0])
        value = np.degrees(q.reshape(-1, N_JOINTS)[row, joint])
        lo, hi = np.degrees(limits.lower[joint]), np.degrees(limits.upper[joint])
        raise JointLimitError(
            f"joint {joint + 1} = {value:.2f} deg is {np.degrees(excess[row, joint]):.2f} deg "
            f"outside the '{limits.name}' range [{lo:.1f}, {hi:.1f}] deg; change the target, "
            "its swivel angle or orientation",
            index=row,
        )


def hik(
    arm: Arm,
    wrist: ArrayLike,
    rotation: ArrayLike,
    psi: ArrayLike,
    limits: JointLimits | None = None,
) -> NDArray[np.float64]:
    """Joint angles that put the wrist at ``wrist`` with orientation ``rotation`` and swivel ψ.

    The human-like inverse kinematics of (3.17)–(3.30): elbow from the swivel circle, θ₁…θ₄ from
    elbow and wrist, θ₅…θ₇ from the orientation.

    Parameters
    ----------
    wrist
        Wrist targets w_d in the base frame, shape ``(..., 3)``, m.
    rotation
        Wrist orientations O_d (3.24), shape ``(..., 3, 3)``.
    psi
        Swivel angles, shape ``(...)``, rad (chapter-3 convention).
    limits
        When given, raise :class:`JointLimitError` if a solution leaves them.

    Returns
    -------
    ndarray, shape ``(..., 7)``, rad
    """
    wrist = np.asarray(wrist, float)
    if not (
        np.all(np.isfinite(wrist)) and np.all(np.isfinite(rotation)) and np.all(np.isfinite(psi))
    ):
        raise InputError("targets contain NaN or infinite values")
    elbow = elbow_on_circle(swivel_circle(arm, wrist), psi)
    q14 = position_joints(arm, elbow, wrist)
    q = np.concatenate([q14, orientation_joints(arm, q14, rotation)], -1)
    if limits is not None:
        check_joint_limits(q, limits)
    return q
