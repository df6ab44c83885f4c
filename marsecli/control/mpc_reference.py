"""The reference path of the MPC: the problem of :mod:`marsecli.control.mpc` stated
independently, uncondensed (states and Π as variables, the dynamics as equalities), solved by
CVXPY + Clarabel and polished on its active set. Offline only (tests, ``marse bench``).
"""

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from marsecli.control.mpc import MpcProblem
from marsecli.errors import InputError

__all__ = ["ReferenceMpc", "polish", "reference_solve"]

_SETTINGS = (
    {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    {"static_regularization_constant": 1e-7},
    {"presolve_enable": False},
)


class ReferenceMpc:
    """The problem uncondensed in CVXPY with the measured state and the reference as parameters
    (compiled once, re-solved by Clarabel for every state); ``terminal=False`` drops the
    terminal constraint (the dual-mode problem)."""

    def __init__(self, problem: MpcProblem, *, terminal: bool = True) -> None:
        import cvxpy as cp

        self.problem, self.terminal = problem, terminal
        n, dt = problem.horizon, problem.dt
        ad = np.array([[1.0, dt], [0.0, 1.0]])
        bd = np.array([0.5 * dt * dt, dt])
        self.z0 = cp.Parameter((7, 2))
        self.zd = [cp.Parameter((n + 1, 2)) for _ in range(7)]
        self.pi = cp.Variable((7, n))
        cost, cons, level = 0, [], 0
        for j in range(7):
            # The errors are variables of their own, so that the parameters enter affinely (DPP).
            z, e = cp.Variable((n + 1, 2)), cp.Variable((n + 1, 2))
            cons += [z[0] == self.z0[j], e == z - self.zd[j]]
            kj = problem.k[j]
            for k in range(n):
                v = kj @ e[k] + self.pi[j, k]
                cons += [z[k + 1] == ad @ z[k] + bd * v]
                cons += [v <= problem.v_hi[j], v >= problem.v_lo[j]]
                cons += [z[k + 1] <= problem.z_hi[j], z[k + 1] >= problem.z_lo[j]]
                cost += dt * (
                    0.5 * cp.sum(cp.multiply(problem.q[j], cp.square(e[k])))
                    + 0.5 * problem.r[j] * cp.square(self.pi[j, k])
                )
            cost += 0.5 * cp.quad_form(e[n], problem.p[j])
            level += cp.quad_form(e[n], problem.p[j])
        if terminal:
            cons.append(level <= problem.alpha)
        # Scaled by 1/Δt for the solver's tolerances.
        self._problem = cp.Problem(cp.Minimize(cost / dt), cons)

    def solve(self, z0: NDArray, zd: NDArray) -> tuple[NDArray, float]:
        """(Π (7, N), optimal cost) for state z₀ (7, 2) and reference z_d (N+1, 7, 2), polished
        on the active set when that certifies (:func:`polish`)."""
        import cvxpy as cp

        self.z0.value = np.asarray(z0, float)
        for j, parameter in enumerate(self.zd):
            parameter.value = np.asarray(zd[:, j], float)
        for settings in _SETTINGS:  # tight first, then what gets Clarabel past a stall
            try:
                self._problem.solve(solver=cp.CLARABEL, max_iter=500, **settings)
                break
            except cp.SolverError as exc:
                failure = exc
        else:
            raise InputError(f"the reference solver failed: {failure}") from None
        if self._problem.status not in ("optimal", "optimal_inaccurate"):
            raise InputError(f"the reference solver reports {self._problem.status}")
        pi_value = np.asarray(self.pi.value)
        cost_value = float(self._problem.value) * self.problem.dt
        for tol in (1e-8, 1e-7, 1e-6, 1e-5, 1e-4):  # the first active set that certifies
            polished = polish(self.problem, z0, zd, pi_value, self.terminal, tol)
            if polished is not None:
                return polished
        return pi_value, cost_value


def reference_solve(
    problem: MpcProblem, z0: NDArray, zd: NDArray, *, terminal: bool = True
) -> tuple[NDArray, float]:
    """One solve of :class:`ReferenceMpc` (compiles the problem each call)."""
    return ReferenceMpc(problem, terminal=terminal).solve(z0, zd)


def polish(
    problem: MpcProblem,
    z0: NDArray,
    zd: NDArray,
    pi: NDArray,
    terminal: bool = True,
    tol: float = 1e-7,
) -> tuple[NDArray, float] | None:
    """Refine an interior-point plan on its active set, as OSQP's polishing does: the bounds the
    plan touches (to ``tol``, relative) become equalities and the uncondensed KKT system (states
    and Π as unknowns, dynamics as equalities) is solved exactly, the terminal multiplier μ by
    Brent's method when the ellipsoid is touched. Returns None unless the refined plan is
    feasible and its multipliers have the right signs, i.e. unless it is certified optimal.
    """
    n, dt = problem.horizon, problem.dt
    ad = np.array([[1.0, dt], [0.0, 1.0]])
    bd = np.array([0.5 * dt * dt, dt])
    m = n + 2 * (n + 1)  # unknowns per joint: Π (N), then z₀…z_N
    systems, levels = [], 0.0
    for j in range(7):
        kj = problem.k[j]
        z = [z0[j]]
        for k in range(n):
            z.append(ad @ z[k] + bd * (kj @ (z[k] - zd[k, j]) + pi[j, k]))
        rows, rhs, signs = [], [], []

        def zi(k: int, a: int) -> int:
            return n + 2 * k + a

        for a in range(2):  # z₀ = measured state
            row = np.zeros(m)
            row[zi(0, a)] = 1.0
            rows.append(row), rhs.append(z0[j, a]), signs.append(0.0)
        for k in range(n):  # z_{k+1} = A z_k + B (K(z_k − z_d,k) + Π_k)
            for a in range(2):
                row = np.zeros(m)
                row[zi(k + 1, a)] = 1.0
                row[zi(k, 0) : zi(k, 0) + 2] -= ad[a] + bd[a] * kj
                row[k] -= bd[a]
                rows.append(row), rhs.append(-bd[a] * kj @ zd[k, j]), signs.append(0.0)
        for k in range(n):  # active input bounds: K(z_k − z_d,k) + Π_k = bound
            v = kj @ (z[k] - zd[k, j]) + pi[j, k]
            for bound, sign in ((problem.v_hi[j], 1.0), (problem.v_lo[j], -1.0)):
                if abs(v - bound) <= tol * (1 + abs(bound)):
                    row = np.zeros(m)
                    row[k], row[zi(k, 0) : zi(k, 0) + 2] = 1.0, kj
                    rows.append(row), rhs.append(bound + kj @ zd[k, j]), signs.append(sign)
        for k in range(1, n + 1):  # active state bounds
            for a in range(2):
                for bound, sign in ((problem.z_hi[j, a], 1.0), (problem.z_lo[j, a], -1.0)):
                    if abs(z[k][a] - bound) <= tol * (1 + abs(bound)):
                        row = np.zeros(m)
                        row[zi(k, a)] = 1.0
                        rows.append(row), rhs.append(bound), signs.append(sign)
        hess, grad = np.zeros((m, m)), np.zeros(m)
        hess[:n, :n] = dt * problem.r[j] * np.eye(n)
        for k in range(n):
            block = slice(zi(k, 0), zi(k, 0) + 2)
            hess[block, block] += dt * np.diag(problem.q[j])
            grad[block] -= dt * problem.q[j] * zd[k, j]
        terminal_block = slice(zi(n, 0), zi(n, 0) + 2)
        systems.append((np.array(rows), np.array(rhs), np.array(signs), hess, grad, terminal_block))
        e_n = z[n] - zd[n, j]
        levels += e_n @ problem.p[j] @ e_n

    def solve(mu: float):
        plans, level, duals = [], 0.0, []
        for j, (a_eq, b_eq, signs, hess, grad, tb) in enumerate(systems):
            h, g = hess.copy(), grad.copy()
            weight = (1 + 2 * mu) * problem.p[j]
            h[tb, tb] += weight
            g[tb] -= weight @ zd[n, j]
            kkt = np.block([[h, a_eq.T], [a_eq, np.zeros((len(b_eq), len(b_eq)))]])
            sol = np.linalg.solve(kkt, np.concatenate([-g, b_eq]))
            w, lam = sol[:m], sol[m:]
            e_n = w[tb] - zd[n, j]
            level += e_n @ problem.p[j] @ e_n
            plans.append(w)
            duals.append(lam * signs)
        return plans, level, duals

    alpha = problem.alpha
    mu = 0.0
    touched = terminal and levels >= alpha * (1 - tol)
    if touched:
        try:
            mu = brentq(lambda x: solve(x)[1] - alpha, 0.0, 1e9, xtol=1e-15, rtol=1e-15)
        except ValueError:
            return None
    plans, level, duals = solve(mu)
    if terminal and level > alpha * (1 + 1e-9):
        return None
    if any(np.any(d < -1e-9 * (1 + np.abs(d).max())) for d in duals):
        return None
    refined = np.array([w[:n] for w in plans])
    for j, w in enumerate(plans):
        zs = w[n:].reshape(n + 1, 2)
        v = np.einsum("a,ka->k", problem.k[j], zs[:n] - zd[:n, j]) + refined[j]
        margin = 1e-9 * (1 + np.abs(problem.v_hi[j]))
        if np.any(v > problem.v_hi[j] + margin) or np.any(v < problem.v_lo[j] - margin):
            return None
        if np.any(zs[1:] > problem.z_hi[j] + 1e-9) or np.any(zs[1:] < problem.z_lo[j] - 1e-9):
            return None
    cost = 0.0
    for j, w in enumerate(plans):
        zs = w[n:].reshape(n + 1, 2)
        e = zs - zd[:, j]
        cost += (
            dt * 0.5 * (np.sum(problem.q[j] * e[:n] ** 2) + problem.r[j] * refined[j] @ refined[j])
        )
        cost += 0.5 * e[n] @ problem.p[j] @ e[n]
    return refined, float(cost)
