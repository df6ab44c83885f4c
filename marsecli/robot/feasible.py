"""The feasible swivel set of a wrist pose, and projection of a preferred swivel angle onto it.

For a fixed wrist position w and orientation O_d the elbow lies on the circle of (3.10)–(3.17)
and the whole arm turns rigidly about the shoulder–wrist axis η as ψ changes, so the shoulder
frame is (Shimizu et al. 2008, eqs. (20)–(22); our (3.17) with Rodrigues' formula)

    ⁰R₃(ψ) = Rot(η, ψ − ψ_r) ⁰R₃(ψ_r) = A_s sin ψ + B_s cos ψ + C_s,

with K = [η]× and ``A_s = (cos ψ_r K − sin ψ_r K²) R_r``, ``B_s = −(sin ψ_r K + cos ψ_r K²) R_r``,
``C_s = (I + K²) R_r`` (R_r = ⁰R₃ at a reference ψ_r read off :func:`~marsecli.robot.hik.hik`).
The wrist block ``O(ψ) = ³R₄ᵀ ⁰R₃(ψ)ᵀ O_d = A_w sin ψ + B_w cos ψ + C_w`` of (3.28) is linear in
(sin ψ, cos ψ, 1) too, and θ₄ (3.23) does not depend on ψ. The mDH table of T3.1 makes
⁰R₃ = R_z(θ₁) R_y(θ₂) R_z(θ₃), so with the branches :mod:`marsecli.robot.hik` takes
(θ₂ ∈ [0, π] from (3.20), c₆ ≥ 0 from (3.30)) every joint is of one of two kinds:

* θ₁ = atan2(R₁₂, R₀₂), θ₃ = atan2(R₂₁, −R₂₀) (3.19), (3.22); θ₅ = atan2(O₂₂, O₀₂),
  θ₇ = atan2(O₁₁, −O₁₀) (3.30): ``atan2(a_n sψ + b_n cψ + c_n, a_d sψ + b_d cψ + c_d)``;
* θ₂ = acos(R₂₂) (3.20), θ₆ = asin(O₁₂) (3.30): ``acos / asin(a sψ + b cψ + c)``.

A joint can only enter or leave its range [l, u] where θ(ψ) = l or u, i.e. where
``N cos l − D sin l = 0`` (atan2 kind) or ``f = cos l`` / ``sin l`` (acos / asin kind), or where
an atan2 joint is singular (N = D = 0, a subset of the roots of N = 0 and D = 0). Each is an
equation ``a sin ψ + b cos ψ + c = 0`` with at most two roots, ``ψ = atan2(a, b) ± acos(−c/√(a² +
b²))``. The ≤ 40 roots of a target cut the circle into arcs on which every joint keeps its side of
its limits; the midpoint of each arc decides it, and adjacent feasible arcs merge. The result is
exact up to the root computation: boundaries to ~1e-12 rad (~1e-8 rad at a tangency, where the
joint is stationary and its value is off by ~1e-16 rad). :func:`project_swivel` lands 1e-9 rad
inside an arc, so a projected posture is inside the limits, not on them.

Intervals are arcs ``[lower, upper]`` with ``lower ∈ [−π, π)`` and ``upper − lower ∈ (0, 2π]``
(``upper`` may exceed π: the arc crosses ψ = ±π); the whole circle is ``[−π, π]``.
"""

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS, Arm, JointLimits
from marsecli.robot.hik import SINGULAR_TOL, Z_HAT, elbow_on_circle, hik, swivel_circle
from marsecli.robot.kinematics import link_transforms
from marsecli.robot.mdh import mdh_transform

__all__ = [
    "MARGIN",
    "REASONS",
    "STRAIGHT_TOL",
    "SwivelForms",
    "SwivelIntervals",
    "SwivelPath",
    "feasible_swivel",
    "forms_joints",
    "project_path",
    "project_swivel",
    "swivel_forms",
]

TWO_PI = 2.0 * math.pi
#: How far inside an arc a projected swivel angle lands, rad.
MARGIN = 1e-9
#: Why a target has no feasible swivel angle (code → name); 0 means it has one.
REASONS = {
    0: "reachable",
    1: "out-of-reach",  # the wrist beyond the arm's reach or inside its folded length
    2: "out-of-reach",  # the elbow flexion θ₄ it needs is outside the limits
    3: "out-of-reach",  # no ψ puts θ₁…θ₃ inside the limits
    4: "wrist-orientation",  # the shoulder admits ψ, but none gives θ₅…θ₇ inside the limits
    5: "singular",  # the wrist on the vertical through the shoulder: ψ undefined
    6: "singular",  # the arm straight (θ₄ = 0): the elbow circle is a point, θ₃ and θ₅ one axis
}
#: Below this sin θ₄ the arm counts as straight (code 6 of :data:`REASONS`).
STRAIGHT_TOL = 1e-7
_CHUNK = 50_000  # targets per pass (the arc tests hold ~41 x 7 angles per target)
# Rows of SwivelForms.coef: (N₁, D₁, f₂, N₃, D₃, N₅, D₅, f₆, N₇, D₇).
_ATAN2 = ((0, 0, 1), (2, 3, 4), (4, 5, 6), (6, 8, 9))  # (joint, numerator row, denominator row)
_N_ROWS = 10


@dataclass(frozen=True)
class SwivelForms:
    """Every joint of a wrist pose as a function of ψ, through forms a sin ψ + b cos ψ + c.

    Attributes
    ----------
    coef
        ``(N, 10, 3)`` coefficients (a, b, c) of N₁, D₁, f₂, N₃, D₃, N₅, D₅, f₆, N₇, D₇ (module
        docstring): θ₁ = atan2(N₁, D₁), θ₂ = acos f₂, θ₃ = atan2(N₃, D₃), θ₅ = atan2(N₅, D₅),
        θ₆ = asin f₆, θ₇ = atan2(N₇, D₇).
    q4
        θ₄ (3.23), ``(N,)``, rad.
    """

    coef: NDArray[np.float64]
    q4: NDArray[np.float64]


def _skew(e: NDArray) -> NDArray:
    z = np.zeros(e.shape[:-1])
    x, y, w = e[..., 0], e[..., 1], e[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def _geometry(arm: Arm, wrist: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Axis η (N, 3), shoulder–wrist distance (N,) and reason codes 1 / 5 (N,)."""
    span = wrist - arm.shoulder
    dist = np.linalg.norm(span, axis=-1)
    eta = span / np.where(dist < SINGULAR_TOL, 1.0, dist)[:, None]
    proj = np.linalg.norm(Z_HAT - (eta @ Z_HAT)[:, None] * eta, axis=-1)
    reach, inner = arm.d_e + arm.d_w, abs(arm.d_e - arm.d_w)
    reason = np.zeros(len(wrist), np.int8)
    reason[(dist > reach * (1 + 1e-12)) | (dist < inner * (1 - 1e-12))] = 1
    reason[(dist < SINGULAR_TOL) | (proj < SINGULAR_TOL)] = 5
    return eta, dist, reason


def swivel_forms(arm: Arm, wrist: ArrayLike, rotation: ArrayLike) -> SwivelForms:
    """Coefficients of every joint as a function of ψ for reachable, regular wrist poses.

    Parameters
    ----------
    wrist
        Wrist positions w_d, shape ``(N, 3)``, m; each reachable and off the vertical through
        the shoulder (:func:`feasible_swivel` sorts those out).
    rotation
        Orientations O_d (3.24), shape ``(N, 3, 3)``.
    """
    wrist = np.asarray(wrist, float).reshape(-1, 3)
    rotation = np.broadcast_to(np.asarray(rotation, float), (len(wrist), 3, 3))
    eta = (wrist - arm.shoulder) / np.linalg.norm(wrist - arm.shoulder, axis=-1)[:, None]
    # Reference ψ_r: of three on the circle, the one whose elbow is farthest from the vertical
    # through the shoulder, where θ₁ and θ₃ of (3.19), (3.22) are well conditioned.
    trial = np.array([0.0, 2 * math.pi / 3, -2 * math.pi / 3])
    elbows = elbow_on_circle(swivel_circle(arm, wrist[:, None]), trial)  # (N, 3, 3)
    best = np.argmax(np.hypot(elbows[..., 0], elbows[..., 1]), axis=1)
    psi_r = trial[best]
    q_r = hik(arm, wrist, rotation, psi_r)
    r_r = link_transforms(arm, q_r)[:, 2, :3, :3]
    k = _skew(eta)
    k2 = k @ k
    cr, sr = np.cos(psi_r)[:, None, None], np.sin(psi_r)[:, None, None]
    a_s = (cr * k - sr * k2) @ r_r
    b_s = -(sr * k + cr * k2) @ r_r
    c_s = (np.eye(3) + k2) @ r_r
    r34 = mdh_transform(arm.alpha[3], arm.a[3], q_r[:, 3] + arm.theta_offset[3], arm.d[3])
    r43 = np.swapaxes(r34[:, :3, :3], -1, -2)

    def wrist_block(m: NDArray) -> NDArray:
        return r43 @ np.swapaxes(m, -1, -2) @ rotation

    a_w, b_w, c_w = (wrist_block(m) for m in (a_s, b_s, c_s))
    shoulder = np.stack([a_s, b_s, c_s], -1)  # (N, 3, 3, 3): entry (i, j), coefficient
    wrist_o = np.stack([a_w, b_w, c_w], -1)
    coef = np.stack(
        [
            shoulder[:, 1, 2],
            shoulder[:, 0, 2],
            shoulder[:, 2, 2],
            shoulder[:, 2, 1],
            -shoulder[:, 2, 0],
            wrist_o[:, 2, 2],
            wrist_o[:, 0, 2],
            wrist_o[:, 1, 2],
            wrist_o[:, 1, 1],
            -wrist_o[:, 1, 0],
        ],
        1,
    )
    return SwivelForms(coef=coef, q4=q_r[:, 3])


def forms_joints(forms: SwivelForms, psi: ArrayLike) -> NDArray[np.float64]:
    """θ₁…θ₇ at swivel angles ``psi``, shape ``(N,)`` or ``(N, K)`` → ``(..., 7)``, rad.

    The same branches as :func:`~marsecli.robot.hik.hik` (tested against it).
    """
    psi = np.asarray(psi, float)
    squeeze = psi.ndim == 1
    psi = psi.reshape(len(forms.q4), -1)
    basis = np.stack([np.sin(psi), np.cos(psi), np.ones_like(psi)], -1)  # (N, K, 3)
    v = np.swapaxes(forms.coef @ np.swapaxes(basis, -1, -2), -1, -2)  # (N, K, 10)
    q = np.empty(psi.shape + (N_JOINTS,))
    for joint, num, den in _ATAN2:
        q[..., joint] = np.arctan2(v[..., num], v[..., den])
    q[..., 1] = np.arccos(np.clip(v[..., 2], -1.0, 1.0))
    q[..., 3] = forms.q4[:, None]
    q[..., 5] = np.arcsin(np.clip(v[..., 7], -1.0, 1.0))
    return q[:, 0] if squeeze else q


def _roots(abc: NDArray) -> NDArray:
    """Roots in [−π, π) of a sin ψ + b cos ψ + c = 0 for ``abc`` (..., 3): (..., 2), NaN if none."""
    a, b, c = abc[..., 0], abc[..., 1], abc[..., 2]
    amp = np.hypot(a, b)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = -c / amp
    ok = (amp > 1e-14) & (np.abs(ratio) <= 1.0)
    phi = np.arctan2(a, b)
    half = np.arccos(np.clip(ratio, -1.0, 1.0))
    roots = np.stack([phi + half, phi - half], -1)
    roots = np.mod(roots + math.pi, TWO_PI) - math.pi
    return np.where(ok[..., None], roots, np.nan)


def _boundary_equations(forms: SwivelForms, limits: JointLimits) -> NDArray:
    """Every equation a sin ψ + b cos ψ + c = 0 where a joint may change side, (N, 24, 3)."""
    lo, hi = np.asarray(limits.lower), np.asarray(limits.upper)
    eqs = []
    for joint, num, den in _ATAN2:
        n, d = forms.coef[:, num], forms.coef[:, den]
        for bound in (lo[joint], hi[joint]):
            eqs.append(n * math.cos(bound) - d * math.sin(bound))  # θ = bound (or bound + π)
        eqs += [n, d]  # where the atan2 may be singular
    for joint, row, to_value in ((1, 2, math.cos), (5, 7, math.sin)):
        span = (0.0, math.pi) if joint == 1 else (-math.pi / 2, math.pi / 2)
        for bound in (lo[joint], hi[joint]):
            eqs.append(forms.coef[:, row] - [0.0, 0.0, to_value(np.clip(bound, *span))])
    return np.stack(eqs, 1)


def _inside(q: NDArray, lo: NDArray, hi: NDArray, joints: slice = slice(None)) -> NDArray:
    return np.all((q[..., joints] >= lo[joints]) & (q[..., joints] <= hi[joints]), -1)


@dataclass(frozen=True)
class SwivelIntervals:
    """The feasible swivel set of N targets: arcs of ψ with every joint inside ``limits``.

    Attributes
    ----------
    lower, upper
        Arc ends, ``(N, M)`` rad, NaN-padded, sorted by ``lower`` (module docstring).
    reason
        ``(N,)`` codes of :data:`REASONS`: 0 where the set is not empty.
    limits
        The joint limits the set keeps.
    distance
        Shoulder–wrist distance, ``(N,)`` m; ``q4`` the elbow angle it needs, rad (NaN when
        out of reach). Both name the reason of an empty set (:meth:`why`).
    """

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    reason: NDArray[np.int8]
    limits: JointLimits
    distance: NDArray[np.float64]
    q4: NDArray[np.float64]
    reach: tuple[float, float]

    def __len__(self) -> int:
        return len(self.reason)

    @property
    def empty(self) -> NDArray[np.bool_]:
        """Targets without a feasible swivel angle (unreachable), ``(N,)``."""
        return self.reason != 0

    @property
    def measure(self) -> NDArray[np.float64]:
        """Total width of the feasible set, ``(N,)`` rad (2π: every ψ is feasible)."""
        return np.nansum(self.upper - self.lower, -1)

    def contains(self, psi: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Whether ``psi`` ``(N,)`` lies in the set, ``tol`` rad widening every arc."""
        x = np.mod(np.asarray(psi, float)[:, None] - self.lower + tol, TWO_PI)
        with np.errstate(invalid="ignore"):
            return np.any(x <= self.upper - self.lower + 2 * tol, -1)

    def arcs(self, i: int) -> list[tuple[float, float]]:
        """The arcs of target ``i`` as (lower, upper) pairs, rad."""
        keep = np.isfinite(self.lower[i])
        return [
            (float(a), float(b))
            for a, b in zip(self.lower[i, keep], self.upper[i, keep], strict=True)
        ]

    def why(self, i: int) -> str:
        """Why target ``i`` has no feasible swivel angle (empty string when it has one)."""
        code = int(self.reason[i])
        name = self.limits.name
        if code == 1 and self.distance[i] > self.reach[1]:
            return (
                f"the wrist target is {self.distance[i]:.4f} m from the shoulder but the arm "
                f"reaches {self.reach[1]:.4f} m; bring the target closer"
            )
        if code == 1:
            return (
                f"the wrist target is {self.distance[i]:.4f} m from the shoulder, closer than "
                f"the folded arm allows ({self.reach[0]:.4f} m); move it further away"
            )
        if code == 2:
            lo, hi = math.degrees(self.limits.lower[3]), math.degrees(self.limits.upper[3])
            return (
                f"the wrist target is {self.distance[i]:.4f} m from the shoulder, which needs "
                f"the elbow at q4 = {math.degrees(self.q4[i]):.2f} deg, outside the "
                f"'{name}' range [{lo:.1f}, {hi:.1f}] deg"
            )
        if code == 3:
            return f"no swivel angle keeps joints 1-3 inside the '{name}' limits"
        if code == 4:
            return (
                "the wrist orientation is impossible: the shoulder admits swivel angles, but "
                f"none keeps joints 5-7 inside the '{name}' limits at this orientation"
            )
        if code == 5:
            return (
                "the wrist is on the vertical axis through the shoulder, where the swivel angle "
                "is undefined (elbow singular); move the target off that axis"
            )
        if code == 6:
            return (
                "the arm is straight (q4 = 0): the elbow circle is a point and joints "
                "3 and 5 turn about one axis; bring the target a little closer"
            )
        return ""

    def take(self, index: ArrayLike) -> "SwivelIntervals":
        """The sets of the targets at ``index`` (integer or boolean), in that order."""
        return SwivelIntervals(
            self.lower[index],
            self.upper[index],
            self.reason[index],
            self.limits,
            self.distance[index],
            self.q4[index],
            self.reach,
        )


def feasible_swivel(
    arm: Arm, wrist: ArrayLike, rotation: ArrayLike, limits: JointLimits
) -> SwivelIntervals:
    """The feasible swivel set of every wrist pose (module docstring).

    Parameters
    ----------
    wrist
        Wrist positions w_d in the base frame, shape ``(N, 3)``, m.
    rotation
        Wrist orientations O_d (3.24), shape ``(N, 3, 3)``.
    limits
        The joint box to stay in (``arm.limits(name)``).

    Returns
    -------
    SwivelIntervals
    """
    wrist = np.asarray(wrist, float).reshape(-1, 3)
    rotation = np.broadcast_to(np.asarray(rotation, float), (len(wrist), 3, 3))
    if not (np.all(np.isfinite(wrist)) and np.all(np.isfinite(rotation))):
        raise InputError("targets contain NaN or infinite values")
    n = len(wrist)
    _, dist, reason = _geometry(arm, wrist)
    lo, hi = np.asarray(limits.lower), np.asarray(limits.upper)
    q4 = np.full(n, np.nan)
    pieces = []
    for start in range(0, n, _CHUNK):
        part = np.arange(start, min(start + _CHUNK, n))
        ok = part[reason[part] == 0]
        if len(ok):
            arc_lo, arc_hi, reason[ok], q4[ok] = _arcs(arm, wrist[ok], rotation[ok], lo, hi, limits)
            pieces.append((ok, arc_lo, arc_hi))
    m = max([piece[1].shape[1] for piece in pieces], default=1)
    lower = np.full((n, m), np.nan)
    upper = np.full((n, m), np.nan)
    for ok, arc_lo, arc_hi in pieces:
        lower[ok, : arc_lo.shape[1]], upper[ok, : arc_hi.shape[1]] = arc_lo, arc_hi
    return SwivelIntervals(
        lower,
        upper,
        reason,
        limits,
        dist,
        q4,
        (abs(arm.d_e - arm.d_w), arm.d_e + arm.d_w),
    )


def _arcs(
    arm: Arm, wrist: NDArray, rotation: NDArray, lo: NDArray, hi: NDArray, limits: JointLimits
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Arcs (lower, upper), reason codes and θ₄ of reachable, regular wrist poses."""
    forms = swivel_forms(arm, wrist, rotation)
    roots = _roots(_boundary_equations(forms, limits)).reshape(len(wrist), -1)
    cuts = np.sort(np.where(np.isfinite(roots), roots, math.pi), -1)
    ends = np.full((len(wrist), 1), math.pi)
    cuts = np.concatenate([-ends, cuts, ends], 1)
    q_mid = forms_joints(forms, 0.5 * (cuts[:, 1:] + cuts[:, :-1]))
    shoulder_ok = _inside(q_mid, lo, hi, slice(0, 4))
    feasible = shoulder_ok & _inside(q_mid, lo, hi, slice(4, N_JOINTS))
    feasible = _fill_degenerate(feasible, np.diff(cuts, axis=1) > 1e-12)
    reason = np.zeros(len(wrist), np.int8)
    none = ~feasible.any(1)
    reason[none & ~shoulder_ok.any(1)] = 3
    reason[none & shoulder_ok.any(1)] = 4
    reason[(forms.q4 < lo[3]) | (forms.q4 > hi[3])] = 2
    reason[np.abs(np.sin(forms.q4)) < STRAIGHT_TOL] = 6
    feasible &= (reason == 0)[:, None]
    arc_lo, arc_hi = _runs(feasible, cuts)
    return arc_lo, arc_hi, reason, forms.q4


def _fill_degenerate(mask: NDArray, real: NDArray) -> NDArray:
    """``mask`` with every zero-width arc given the value of the nearest real arc to its left
    (to its right at the start): a repeated root neither splits nor creates an arc."""
    cols = np.arange(mask.shape[1])
    last = np.maximum.accumulate(np.where(real, cols, -1), axis=1)
    first = np.argmax(real, axis=1)[:, None]
    source = np.where(last >= 0, last, first)
    return np.take_along_axis(mask, source, 1)


def _runs(mask: NDArray, cuts: NDArray) -> tuple[NDArray, NDArray]:
    """Arcs (lower, upper), each ``(N, M)`` NaN-padded, of the runs of feasible pieces."""
    n = len(mask)
    before = np.concatenate([np.zeros((n, 1), bool), mask[:, :-1]], 1)
    after = np.concatenate([mask[:, 1:], np.zeros((n, 1), bool)], 1)
    starts, ends = mask & ~before, mask & ~after
    # A run touching −π and one touching +π are one arc across ψ = ±π (unless all is feasible).
    wraps = mask[:, 0] & mask[:, -1] & ~mask.all(1)
    count = starts.sum(1)
    m = max(int(count.max(initial=0)), 1)
    lower, upper = np.full((n, m), np.nan), np.full((n, m), np.nan)
    rows, s_cols = np.nonzero(starts)
    _, e_cols = np.nonzero(ends)
    rank = np.arange(len(rows)) - np.repeat(np.cumsum(count) - count, count)
    lower[rows, rank] = cuts[rows, s_cols]
    upper[rows, rank] = cuts[rows, e_cols + 1]
    w = np.flatnonzero(wraps)
    if len(w):
        last = count[w] - 1
        upper[w, last] = upper[w, 0] + TWO_PI
        lower[w, 0], upper[w, 0] = lower[w, last], upper[w, last]
        lower[w, last] = upper[w, last] = np.nan
    order = np.argsort(np.where(np.isfinite(lower), lower, np.inf), 1)
    return np.take_along_axis(lower, order, 1), np.take_along_axis(upper, order, 1)


def _arc_shifts(lower: NDArray, upper: NDArray, psi: NDArray, margin: float) -> NDArray[np.float64]:
    """Signed shift from ψ ``(N,)`` to each arc ``(N, M)``: 0 inside, else to ``margin`` inside
    its nearer end; NaN for padding."""
    width = upper - lower
    inset = np.minimum(margin, 0.5 * width)
    x = np.mod(psi[:, None] - lower, TWO_PI)
    back = x - width + inset  # to upper − inset
    fwd = TWO_PI - x + inset  # to lower + inset
    with np.errstate(invalid="ignore"):
        return np.where(x <= width, 0.0, np.where(back <= fwd, -back, fwd))


def project_swivel(
    sets: SwivelIntervals, psi: ArrayLike, margin: float = MARGIN
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """The nearest feasible swivel angle to each preferred ``psi`` ``(N,)`` rad.

    Feasible angles are returned unchanged (the projection is idempotent); others move to
    ``margin`` rad inside the nearest arc end, on the circle. The result keeps the input's turn
    (ψ + shift, not wrapped).

    Returns
    -------
    psi_projected, arc
        ``(N,)`` rad (NaN where the set is empty) and the index of the arc it lies in (−1 there).
    """
    psi = np.asarray(psi, float).reshape(-1)
    shifts = _arc_shifts(sets.lower, sets.upper, psi, margin)
    size = np.where(np.isfinite(shifts), np.abs(shifts), np.inf)
    arc = np.argmin(size, 1)
    shift = np.take_along_axis(shifts, arc[:, None], 1)[:, 0]
    empty = sets.empty
    return np.where(empty, np.nan, psi + shift), np.where(empty, -1, arc)


@dataclass(frozen=True)
class SwivelPath:
    """The swivel angles a trajectory uses, and where it had to jump.

    Attributes
    ----------
    psi
        Swivel angle used, ``(N,)`` rad (NaN for targets without a feasible set).
    shift
        ``psi`` minus the preferred angle, ``(N,)`` rad.
    jump
        Size of the discontinuity arriving at each target, ``(N,)`` rad (signed; 0 when none):
        the arc it lies in is not connected to the previous target's arc (or, with a rate
        bound, no feasible angle lies within it).
    arc
        Index of the arc of ``psi`` in each target's set, ``(N,)`` (−1 where empty).
    """

    psi: NDArray[np.float64]
    shift: NDArray[np.float64]
    jump: NDArray[np.float64]
    arc: NDArray[np.intp]


def _arcs_overlap(lo1: NDArray, hi1: NDArray, lo2: NDArray, hi2: NDArray) -> NDArray:
    """Whether arcs [lo1, hi1] and [lo2, hi2] on the circle share a point."""
    return (np.mod(lo2 - lo1, TWO_PI) <= hi1 - lo1) | (np.mod(lo1 - lo2, TWO_PI) <= hi2 - lo2)


def project_path(
    sets: SwivelIntervals,
    psi: ArrayLike,
    t: ArrayLike | None = None,
    rate_max: float | None = None,
    margin: float = MARGIN,
    *,
    return_s: float | None = None,
    closed: bool = False,
) -> SwivelPath:
    """Project a trajectory's preferred swivel angles onto its feasible sets, in order.

    Without ``rate_max`` every target takes its nearest feasible angle (:func:`project_swivel`)
    and a step between arcs that do not overlap (the feasible band in the (t, ψ) plane is left
    for another) is a discontinuity; with ``return_s`` (s, times ``t`` in s) too, a projected
    angle comes back to its preference smoothly (:func:`_smooth_shift`; ``closed``: the last
    target is the first, smoothed around) and is projected again. With ``rate_max`` (rad/s) the
    projected angle is smoothed inside the feasible set: each target takes the feasible angle
    nearest its preference within ``rate_max · Δt`` of the previous one; when there is none,
    the nearest feasible angle to the previous one, flagged as a discontinuity of its size.

    Parameters
    ----------
    psi
        Preferred swivel angles, ``(N,)`` rad.
    t
        Sample times, ``(N,)`` s (needed with ``rate_max`` or ``return_s``).
    """
    psi = np.asarray(psi, float).reshape(-1)
    if rate_max is None:
        path = _nearest_path(sets, psi, margin)
        if return_s is None or not np.any(path.shift != 0) or np.any(path.jump):
            return path
        if t is None:
            raise InputError("a smoothed return needs sample times")
        t = np.asarray(t, float).reshape(-1)
        path = _nearest_path(sets, psi + _smooth_shift(path.shift, t, return_s, closed), margin)
        return SwivelPath(path.psi, _wrapped(path.psi - psi), path.jump, path.arc)
    if t is None or not rate_max > 0:
        raise InputError("a swivel rate bound needs sample times and a positive rate (rad/s)")
    t = np.asarray(t, float).reshape(-1)
    used, arc = project_swivel(sets, psi, margin)
    jump = np.zeros(len(psi))
    prev = None
    for k in range(len(psi)):
        if sets.empty[k]:
            continue
        if prev is None:
            prev = k
            continue
        used[k], arc[k], jump[k] = _rate_step(
            sets, k, used[prev], psi[k], rate_max * abs(t[k] - t[prev]), margin
        )
        prev = k
    return SwivelPath(used, _wrapped(used - psi), jump, arc)


def _nearest_path(sets: SwivelIntervals, psi: NDArray, margin: float) -> SwivelPath:
    """Every target at its nearest feasible angle; a step between arcs that do not overlap is
    a discontinuity."""
    used, arc = project_swivel(sets, psi, margin)
    jump = np.zeros(len(psi))
    live = np.flatnonzero(~sets.empty)
    if len(live) > 1:
        a, b = live[:-1], live[1:]
        lo1, hi1 = sets.lower[a, arc[a]], sets.upper[a, arc[a]]
        lo2, hi2 = sets.lower[b, arc[b]], sets.upper[b, arc[b]]
        cut = ~_arcs_overlap(lo1, hi1, lo2, hi2)
        step = np.mod(used[b] - used[a] + math.pi, TWO_PI) - math.pi
        jump[b[cut]] = step[cut]
    return SwivelPath(used, _wrapped(used - psi), jump, arc)


def _smooth_shift(shift: NDArray, t: NDArray, span: float, closed: bool) -> NDArray:
    """A smooth swivel shift at least as large as ``shift`` (N,) rad at every sample, on the
    same side: each side's magnitude through a running maximum over ``span`` s, then a Hann
    window of the same span. Each smoothed value is a weighted mean of maxima that each bound
    the sample's own magnitude, so it bounds it too; and its second derivative is bounded, so a
    joint that rested on a limit leaves it with a continuous velocity and a bounded
    acceleration (a projection alone leaves a corner there, which a spline turns into an
    acceleration spike). A ``closed`` path (its last sample its first) is smoothed around."""
    from scipy.ndimage import convolve1d, maximum_filter1d
    from scipy.signal.windows import hann

    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    size = 2 * max(1, round(0.5 * span / dt)) + 1
    window = hann(size + 2)[1:-1]
    window /= window.sum()
    mode = "wrap" if closed else "nearest"
    sides = [np.maximum(shift, 0.0), np.maximum(-shift, 0.0)]
    if closed:  # the last sample repeats the first
        sides = [side[:-1] for side in sides]
    up, down = (
        convolve1d(maximum_filter1d(side, size, mode=mode), window, mode=mode) for side in sides
    )
    return np.r_[up - down, up[0] - down[0]] if closed else up - down


def _rate_step(
    sets: SwivelIntervals, k: int, last: float, want: float, reach: float, margin: float
) -> tuple[float, int, float]:
    """One rate-bounded step: (ψ, arc, jump) for target ``k`` from the previous ψ ``last``."""
    keep = np.isfinite(sets.lower[k])
    lows, highs = sets.lower[k, keep], sets.upper[k, keep]
    preferred = want
    want = last + (want - last + math.pi) % TWO_PI - math.pi  # the preference near ``last``
    best, best_arc, best_gap = math.nan, -1, math.inf
    for j, (lo, hi) in enumerate(zip(lows, highs, strict=True)):
        inset = min(margin, 0.5 * (hi - lo))
        # The copy of the arc nearest ``last`` and its neighbours one turn away.
        base = lo + round((last - lo - 0.5 * (hi - lo)) / TWO_PI) * TWO_PI
        for turn in (-TWO_PI, 0.0, TWO_PI):
            a, b = base + turn, base + turn + (hi - lo)
            if a <= last + reach and b >= last - reach:
                lo_w, hi_w = max(a, last - reach), min(b, last + reach)
                x = min(max(want, lo_w), hi_w)
                if not a <= x <= b:
                    continue
                if x != want:  # on an end of the arc: keep ``margin`` inside it
                    x = min(max(x, a + inset), b - inset)
                gap = abs(x - want)
                if gap < best_gap:
                    best, best_arc, best_gap = x, j, gap
    if best_arc >= 0:  # in the preference's own turn, so that an unmoved ψ is exactly itself
        return preferred + (best - want), best_arc, 0.0
    shifts = _arc_shifts(lows[None], highs[None], np.array([last]), margin)[0]
    j = int(np.argmin(np.abs(shifts)))
    return last + shifts[j], j, float(shifts[j])


def _wrapped(angle: NDArray) -> NDArray:
    """Angles in [−π, π) (0 stays exactly 0)."""
    return np.mod(angle + math.pi, TWO_PI) - math.pi
