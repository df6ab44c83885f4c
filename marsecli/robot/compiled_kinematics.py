"""The arm's kinematics for one target at a time, compiled by Numba: the mDH chain (3.1)–(3.3),
the wrist position (3.9), the swivel angle of a posture (3.31)–(3.34) and the HIK (3.10)–(3.30),
written out in scalars for the online baselines (:mod:`marsecli.swivel.compiled`). Same
branches as the batched kinematics of :mod:`marsecli.robot.kinematics` and
:mod:`marsecli.robot.hik` (equal to 1e-12, tested). Compiled once per machine.

The arm enters as its mDH ``table`` (4, 7): rows α, a, d and the θ offsets.
"""

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from marsecli.robot.arm import Arm
from marsecli.robot.hik import SINGULAR_TOL

__all__ = ["frames", "hik_one", "mdh_table", "posture_swivel", "target_rotation", "wrist_position"]


def mdh_table(arm: Arm) -> NDArray[np.float64]:
    """The arm's mDH rows α, a, d and θ offsets, (4, 7)."""
    return np.array([arm.alpha, arm.a, arm.d, arm.theta_offset], float)


@njit(cache=True)
def frames(table, q, count, rot, pos):
    """Orientations ``rot (count, 3, 3)`` and origins ``pos (count, 3)`` of frames 1…count in
    the base frame: the products of the mDH transforms (3.1)–(3.3)."""
    r, p = np.eye(3), np.zeros(3)
    for i in range(count):
        ct, st = math.cos(q[i] + table[3, i]), math.sin(q[i] + table[3, i])
        ca, sa = math.cos(table[0, i]), math.sin(table[0, i])
        a, d = table[1, i], table[2, i]
        for k in range(3):
            x, y, z = r[k, 0], r[k, 1], r[k, 2]
            p[k] += x * a + y * (-d * sa) + z * (d * ca)
            r[k, 0] = x * ct + y * (ca * st) + z * (sa * st)
            r[k, 1] = x * -st + y * (ca * ct) + z * (sa * ct)
            r[k, 2] = y * -sa + z * ca
        rot[i] = r
        pos[i] = p


@njit(cache=True)
def wrist_position(table, q, out):
    """Wrist position w (3.9) from θ₁…θ₄ into ``out (3,)``."""
    c1, c2, c3, c4 = math.cos(q[0]), math.cos(q[1]), math.cos(q[2]), math.cos(q[3])
    s1, s2, s3, s4 = math.sin(q[0]), math.sin(q[1]), math.sin(q[2]), math.sin(q[3])
    ds, de, dw = table[2, 0], table[2, 2], table[2, 4]
    out[0] = -dw * (s4 * (-c1 * c2 * c3 + s1 * s3) - c1 * s2 * c4) + de * c1 * s2
    out[1] = dw * (s4 * (c1 * s3 + s1 * c2 * c3) + s1 * s2 * c4) + de * s1 * s2
    out[2] = ds + dw * (c2 * c4 - s2 * c3 * s4) + de * c2


@njit(cache=True)
def posture_swivel(table, q):
    """Swivel angle (3.31)–(3.34) of the posture θ₁…θ₄ ``q``, as
    :func:`marsecli.robot.hik.swivel_angle` of its elbow (3.8) and wrist (3.9); NaN where it is
    undefined (the wrist on the shoulder or on the vertical through it)."""
    ds, de = table[2, 0], table[2, 2]
    w = np.empty(3)
    wrist_position(table, q, w)
    c1, s1, c2, s2 = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
    rx, ry, rz = de * c1 * s2, de * s1 * s2, ds + de * c2 - ds  # elbow − shoulder
    sx, sy, sz = w[0], w[1], w[2] - ds
    dist = math.sqrt(sx * sx + sy * sy + sz * sz)
    if dist < SINGULAR_TOL:
        return np.nan
    ex, ey, ez = sx / dist, sy / dist, sz / dist
    px, py, pz = -ez * ex, -ez * ey, 1.0 - ez * ez
    norm = math.sqrt(px * px + py * py + pz * pz)
    if norm < SINGULAR_TOL:
        return np.nan
    ux, uy, uz = px / norm, py / norm, pz / norm
    vx, vy, vz = ey * uz - ez * uy, ez * ux - ex * uz, ex * uy - ey * ux
    along = rx * ex + ry * ey + rz * ez
    nx, ny, nz = rx - along * ex, ry - along * ey, rz - along * ez
    return math.atan2(nx * vx + ny * vy + nz * vz, nx * ux + ny * uy + nz * uz)


@njit(cache=True)
def target_rotation(alpha, beta, gamma, out):
    """``O_d = R_z(γ) R_y(β) R_x(α)`` (3.24) into ``out (3, 3)``."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    cb, sb = math.cos(beta), math.sin(beta)
    cg, sg = math.cos(gamma), math.sin(gamma)
    out[0, 0], out[0, 1], out[0, 2] = cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa
    out[1, 0], out[1, 1], out[1, 2] = sg * cb, sg * sb * sa + cg * ca, sg * sb * ca - cg * sa
    out[2, 0], out[2, 1], out[2, 2] = -sb, cb * sa, cb * ca


@njit(cache=True)
def hik_one(table, wrist, rotation, psi, q):
    """Joint angles ``q (7,)`` of the HIK (3.17)–(3.30) for one target at swivel ψ, with the
    branches of :func:`marsecli.robot.hik.hik`; False where it raises (unreachable, singular,
    not finite)."""
    ds, de, dw = table[2, 0], table[2, 2], table[2, 4]
    if not (np.isfinite(psi) and np.all(np.isfinite(wrist)) and np.all(np.isfinite(rotation))):
        return False
    sx, sy, sz = wrist[0], wrist[1], wrist[2] - ds
    dist = math.sqrt(sx * sx + sy * sy + sz * sz)
    if dist < SINGULAR_TOL:
        return False
    ex, ey, ez = sx / dist, sy / dist, sz / dist  # η (3.10)
    px, py, pz = -ez * ex, -ez * ey, 1.0 - ez * ez  # ẑ − (η·ẑ)η
    norm = math.sqrt(px * px + py * py + pz * pz)
    if norm < SINGULAR_TOL:
        return False
    if dist > (de + dw) * (1 + 1e-12) or dist < abs(de - dw) * (1 - 1e-12):
        return False
    ux, uy, uz = px / norm, py / norm, pz / norm
    vx, vy, vz = ey * uz - ez * uy, ez * ux - ex * uz, ex * uy - ey * ux
    cos_alpha = min(max((dw**2 - de**2 - dist**2) / (-2 * de * dist), -1.0), 1.0)  # (3.15)
    radius = math.sqrt(1.0 - cos_alpha**2) * de  # (3.16)
    cp, sp = math.cos(psi), math.sin(psi)
    elbow_x = cos_alpha * de * ex + radius * (cp * ux + sp * vx)  # (3.14), (3.17)
    elbow_y = cos_alpha * de * ey + radius * (cp * uy + sp * vy)
    elbow_z = cos_alpha * de * ez + ds + radius * (cp * uz + sp * vz)
    q[0] = math.atan2(elbow_y, elbow_x)  # (3.19)
    q[1] = math.atan2(math.hypot(elbow_x, elbow_y), elbow_z - ds)  # (3.20)
    c1, s1, c2, s2 = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
    wx, wy, wz = wrist[0], wrist[1], wrist[2]
    q[2] = math.atan2(-wx * s1 + wy * c1, wx * c1 * c2 + wy * s1 * c2 - wz * s2 + ds * s2)
    dist2 = sx * sx + sy * sy + sz * sz
    cos_in = min(max((dw**2 + de**2 - dist2) / (2 * de * dw), -1.0), 1.0)
    q[3] = math.pi - math.acos(cos_in)  # (3.23)
    rot, pos = np.empty((4, 3, 3)), np.empty((4, 3))
    frames(table, q, 4, rot, pos)
    o = rot[3].T @ rotation  # (3.28)
    q[4] = math.atan2(o[2, 2], o[0, 2])  # (3.30)
    q[5] = math.atan2(o[1, 2], math.hypot(o[0, 2], o[2, 2]))
    q[6] = math.atan2(o[1, 1], -o[1, 0])
    return True
