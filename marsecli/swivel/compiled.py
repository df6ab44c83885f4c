"""Compiled single-target arithmetic of the online baselines, by Numba: the Newton–Raphson of
:class:`~marsecli.swivel.jacobian.JacobianIK` (3.39)–(3.41) and the discomfort descent of
:class:`~marsecli.swivel.discomfort.DiscomfortIK` (3.42)–(3.46), on the arm's kinematics for
one target at a time (:mod:`marsecli.robot.compiled_kinematics`). Same iterations, tolerances
and branches as the batched kinematics of :mod:`marsecli.robot` (equal to 1e-12, tested).
Compiled once per machine.

The arm enters as its mDH ``table`` (4, 7): rows α, a, d and the θ offsets.
"""

import math

import numpy as np
from numba import njit

from marsecli.robot.arm import N_JOINTS
from marsecli.robot.compiled_kinematics import frames, hik_one, target_rotation, wrist_position

__all__ = ["ELBOW_WEIGHT", "THETA_M", "descend", "newton"]

#: θ_m of (3.43) and m_e g of (3.44): m_e = 5 kg (§3.6), g = 9.81 m/s².
THETA_M = np.radians([5.0, 5.0, 0.0, 90.0, 0.0, 0.0, 0.0])
ELBOW_WEIGHT = 5.0 * 9.81


@njit(cache=True)
def _solve3(m, b):
    """``m⁻¹ b`` for a 3×3 ``m`` by Gaussian elimination with partial pivoting (m, b kept)."""
    a = m.copy()
    x = b.copy()
    for k in range(3):
        p = k
        for r in range(k + 1, 3):
            if abs(a[r, k]) > abs(a[p, k]):
                p = r
        if p != k:
            for c in range(3):
                a[k, c], a[p, c] = a[p, c], a[k, c]
            x[k], x[p] = x[p], x[k]
        for r in range(k + 1, 3):
            f = a[r, k] / a[k, k]
            for c in range(k, 3):
                a[r, c] -= f * a[k, c]
            x[r] -= f * x[k]
    for k in range(2, -1, -1):
        s = x[k]
        for c in range(k + 1, 3):
            s -= a[k, c] * x[c]
        x[k] = s / a[k, k]
    return x


@njit(cache=True)
def newton(table, q14, target, gain, tolerance, max_iterations):
    """θ₁…θ₄ for the wrist ``target`` from ``q14``: ``θ ← θ + α_w Jᵀ(JJᵀ)⁻¹(w_d − w(θ))``
    (3.39)–(3.41) until ``‖e_w‖ < tolerance`` or ``max_iterations``; J column i is
    ``z_i × (w − p_i)`` from the mDH frames (θ₅…θ₇ = 0)."""
    q = q14.copy()
    w, error = np.empty(3), np.empty(3)
    rot, pos = np.empty((5, 3, 3)), np.empty((5, 3))
    jac, jjt = np.empty((3, 4)), np.empty((3, 3))
    for _ in range(max_iterations):
        wrist_position(table, q, w)
        for r in range(3):
            error[r] = target[r] - w[r]
        if math.sqrt(error[0] ** 2 + error[1] ** 2 + error[2] ** 2) < tolerance:
            break
        frames(table, q, 5, rot, pos)  # θ₅ = 0: frame 5's origin is the wrist
        for i in range(4):
            rx, ry, rz = pos[4, 0] - pos[i, 0], pos[4, 1] - pos[i, 1], pos[4, 2] - pos[i, 2]
            zx, zy, zz = rot[i, 0, 2], rot[i, 1, 2], rot[i, 2, 2]
            jac[0, i] = zy * rz - zz * ry
            jac[1, i] = zz * rx - zx * rz
            jac[2, i] = zx * ry - zy * rx
        for r in range(3):
            for c in range(3):
                jjt[r, c] = jac[r, 0] * jac[c, 0] + jac[r, 1] * jac[c, 1]
                jjt[r, c] += jac[r, 2] * jac[c, 2] + jac[r, 3] * jac[c, 3]
        y = _solve3(jjt, error)
        for i in range(4):
            step = gain * jac[0, i] * y[0] + gain * jac[1, i] * y[1] + gain * jac[2, i] * y[2]
            q[i] = q[i] + step
    return q


@njit(cache=True)
def _discomfort(table, weights, wrist, rotation, psi, q):
    """f_dis (3.42) at swivel ψ for one target; NaN where the HIK fails."""
    if not hik_one(table, wrist, rotation, psi, q):
        return np.nan
    value = 0.0
    for j in range(N_JOINTS):
        value += weights[j] * (q[j] - THETA_M[j]) ** 2
    height = -(table[2, 0] + table[2, 2] * math.cos(q[1]))  # (3.44)
    e2, e3, psi_n = weights[N_JOINTS], weights[N_JOINTS + 1], weights[N_JOINTS + 2]
    return value + e2 * (ELBOW_WEIGHT * height) + e3 * (psi_n - psi) ** 2


@njit(cache=True)
def descend(table, weights, h, psi, step, tolerance, max_iterations, delta):
    """ψ for target ``h (6,)`` from ``psi``: ``ψ ← wrap(ψ − α_ψ f'(ψ))`` (3.46), f' by central
    differences over ±``delta``, until the step is below ``tolerance`` or ``max_iterations``;
    stops where f cannot be evaluated. ``weights`` (10,) = [E₁, E₂, E₃, ψ_n]."""
    rotation = np.empty((3, 3))
    target_rotation(h[3], h[4], h[5], rotation)
    wrist = h[:3]
    q = np.empty(N_JOINTS)
    for _ in range(max_iterations):
        lo = _discomfort(table, weights, wrist, rotation, psi - delta, q)
        hi = _discomfort(table, weights, wrist, rotation, psi + delta, q)
        if math.isnan(lo) or math.isnan(hi):
            break
        move = step * (hi - lo) / (2 * delta)
        angle = psi - move
        psi = math.atan2(math.sin(angle), math.cos(angle))
        if abs(move) < tolerance:
            break
    return psi
