"""The MPC's problem, its condensed form and its result (:mod:`marsecli.control.mpc.solver`)."""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from marsecli.control.base import joint_step
from marsecli.errors import InputError
from marsecli.robot.arm import N_JOINTS

__all__ = ["CondensedQp", "JointQp", "MpcProblem", "MpcSolution"]


@dataclass(frozen=True)
class MpcProblem:
    """The MPC's data, per joint j = 1…7.

    Attributes
    ----------
    horizon, dt
        N steps of Δt s.
    k
        Terminal/feedback gains (k_j1, k_j2), shape (7, 2).
    q, r
        Stage weights: diag Q per joint (7, 2) and R (7,).
    p
        Terminal penalty blocks (7, 2, 2).
    alpha
        Terminal level α.
    v_lo, v_hi
        Input box on v (7,), rad/s².
    z_lo, z_hi
        State box (7, 2): position (rad) and velocity (rad/s).
    """

    horizon: int
    dt: float
    k: NDArray
    q: NDArray
    r: NDArray
    p: NDArray
    alpha: float
    v_lo: NDArray
    v_hi: NDArray
    z_lo: NDArray
    z_hi: NDArray

    @classmethod
    def from_ingredients(
        cls, k_full, q_full, r_full, p_full, alpha, nu_max, z_lo, z_hi, horizon, dt
    ):
        """Per-joint blocks from the 14-state matrices of :mod:`marsecli.control.terminal`."""
        idx = np.arange(N_JOINTS)
        p = np.stack(
            [p_full[np.ix_([j, j + N_JOINTS], [j, j + N_JOINTS])] for j in range(N_JOINTS)]
        )
        off = np.abs(p_full).copy()
        for j in range(N_JOINTS):
            off[np.ix_([j, j + N_JOINTS], [j, j + N_JOINTS])] = 0.0
        if off.max() > 1e-9 * np.abs(p_full).max():
            raise InputError("P is not block-diagonal per joint; the MPC decomposition needs it")
        return cls(
            int(horizon),
            float(dt),
            np.column_stack([k_full[idx, idx], k_full[idx, idx + N_JOINTS]]),
            np.column_stack([np.diag(q_full)[:N_JOINTS], np.diag(q_full)[N_JOINTS:]]),
            np.diag(r_full).copy(),
            p,
            float(alpha),
            -np.asarray(nu_max, float),
            np.asarray(nu_max, float),
            np.asarray(z_lo, float),
            np.asarray(z_hi, float),
        )


@dataclass(frozen=True)
class CondensedQp:
    """One solve's problem in the inputs v (7, N) themselves, as a general solver takes it:
    minimise Σⱼ ½vⱼᵀhⱼvⱼ + fⱼᵀvⱼ + const subject to v_lo ≤ v ≤ v_hi, z_lo ≤ gⱼvⱼ ≤ z_hi (the
    predicted states z̄₁…z̄_N, position and velocity interleaved, 2N rows per joint) and, with the
    terminal constraint, Σⱼ (tⱼvⱼ + cⱼ)ᵀpⱼ(tⱼvⱼ + cⱼ) ≤ α (the terminal errors ē_N)."""

    h: NDArray
    f: NDArray
    const: float
    v_lo: NDArray
    v_hi: NDArray
    g: NDArray
    z_lo: NDArray
    z_hi: NDArray
    t: NDArray
    c: NDArray
    p: NDArray
    alpha: float


class MpcSolution:
    """First input v₀ (7,), μ, and how it was obtained: ``"optimal"`` (certified optimum of
    (3.76)), ``"relaxed"`` (outside the feasible region: the optimum without the terminal
    constraint) or ``"fallback"`` (the saturated terminal controller); the plan Π (7, N) and
    its cost are computed when asked for (the controller needs only v₀)."""

    def __init__(self, v0: NDArray, mu: float, status: str, plan, inputs=None) -> None:
        self.v0, self.mu, self.status, self._plan = v0, mu, status, plan
        self.inputs = inputs  # the planned v (7, N) when the solver has it at hand, else None

    @property
    def ok(self) -> bool:
        """True for a certified optimum of the full problem."""
        return self.status == "optimal"

    @cached_property
    def pi(self) -> NDArray:
        return self._plan()[0]

    @cached_property
    def cost(self) -> float:
        return self._plan()[1]


class JointQp:
    """One joint's condensed QP in Π: ē_k = Γ_k Π + r_k with r affine in (z₀, reference); the
    rows G of its inequalities GΠ ≤ b (:meth:`TubeMpc.data`)."""

    def __init__(self, problem: MpcProblem, j: int) -> None:
        n, dt = problem.horizon, problem.dt
        ad, bd = joint_step(dt)
        kj = problem.k[j]
        acl = ad + np.outer(bd, kj)
        # z̄_k = Φ_k z₀ + Γ_k (Π − c), c_i = K z_d,i
        self.phi = np.zeros((n + 1, 2, 2))
        self.gam = np.zeros((n + 1, 2, n))
        self.phi[0] = np.eye(2)
        for k in range(n):
            self.phi[k + 1] = acl @ self.phi[k]
            self.gam[k + 1] = acl @ self.gam[k]
            self.gam[k + 1][:, k] += bd
        self.kj, self.n, self.dt = kj, n, dt
        qd, rj, pj = np.diag(problem.q[j]), problem.r[j], problem.p[j]
        self.qd, self.rj, self.pj = qd, rj, pj
        h = dt * (np.einsum("kai,ab,kbj->ij", self.gam[:n], qd, self.gam[:n]) + rj * np.eye(n))
        self.h_base = h + self.gam[n].T @ pj @ self.gam[n]
        self.h_term = self.gam[n].T @ pj @ self.gam[n]
        # Inequalities G Π ≤ b(r): v_k box (k < N) and z̄_k box (k = 1…N).
        rows_v = np.einsum("a,kai->ki", kj, self.gam[:n]) + np.eye(n)
        rows_z = self.gam[1:].reshape(2 * n, n)
        self.g = np.vstack([rows_v, -rows_v, rows_z, -rows_z])
